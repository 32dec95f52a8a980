//! `gairl experiment policy-options` (issue 18, item 4): its plan is Table 1's OptionGan
//! runs plus the same runs with policy options, each run equals `gairl train` with the
//! same flags, `--quick` writes the report and the state maps, and a rerun trains nothing.

use gairl_core::env::EnvId;
use gairl_trainer::adversarial::PolicyOptions;
use gairl_trainer::experiment::{self, JobKind, Name, Options, Scale, plan};
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::Command;

fn tmp(name: &str) -> PathBuf {
    let p = std::env::temp_dir().join(format!("gairl-popt-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&p);
    p
}

#[test]
fn the_plan_is_table_1s_optiongan_runs_and_the_same_runs_with_each_layout() {
    let scale = Scale::default_scale(5, 1);
    let jobs = plan::jobs(Name::PolicyOptions, &scale);
    let table1 = plan::jobs(Name::Table1, &scale);
    assert_eq!(jobs.len(), 2 * 5 * 3);
    assert_eq!(
        Name::PolicyOptions.experts(&scale),
        Name::Table1.experts(&scale)
    );
    for task in [EnvId::CartPoleV0, EnvId::MountainCarV0] {
        for seed in 1..=5 {
            let source = table1
                .iter()
                .find(|j| j.group == plan::table1_group(task, "optiongan") && j.seed == seed)
                .unwrap();
            let mine: Vec<_> = jobs
                .iter()
                .filter(|j| j.env() == task && j.seed == seed)
                .collect();
            // Table 1's run itself (so a finished one is reused), then each layout.
            assert_eq!(mine[0].name, source.name);
            assert_eq!(
                (&mine[0].kind, mine[0].expert),
                (&source.kind, source.expert)
            );
            for (j, layout) in mine[1..].iter().zip(plan::POLICY_OPTIONS) {
                let (JobKind::Irl(c), JobKind::Irl(s)) = (&j.kind, &source.kind) else {
                    panic!("{}: not adversarial", j.name);
                };
                assert_eq!(c.policy_options, Some(layout));
                let plain = gairl_trainer::adversarial::TrainConfig {
                    policy_options: None,
                    ..c.clone()
                };
                assert_eq!(&plain, s, "{}", j.name);
                assert_eq!(j.expert, source.expert);
            }
        }
    }
}

/// `v` without the wall times a run records (`elapsed_s`, `wall_time_s`, `time`,
/// `train_time_s`), at any depth.
fn without_times(mut v: Value) -> Value {
    fn strip(v: &mut Value) {
        match v {
            Value::Object(m) => {
                for k in ["elapsed_s", "wall_time_s", "time", "train_time_s"] {
                    m.remove(k);
                }
                m.values_mut().for_each(strip);
            }
            Value::Array(a) => a.iter_mut().for_each(strip),
            _ => {}
        }
    }
    strip(&mut v);
    v
}

fn json(p: &Path) -> Value {
    let text = std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
    serde_json::from_str(&text).unwrap()
}

fn jsonl(p: &Path) -> Vec<Value> {
    let text = std::fs::read_to_string(p).unwrap();
    text.lines()
        .map(|l| without_times(serde_json::from_str(l).unwrap()))
        .collect()
}

/// config.toml without its comment lines (where the demonstrations came from).
fn settings(p: &Path) -> String {
    let text = std::fs::read_to_string(p.join("config.toml")).unwrap();
    text.lines()
        .filter(|l| !l.starts_with('#'))
        .collect::<Vec<_>>()
        .join("\n")
}

/// The run `name` of the experiment and the same run by `gairl train` with `flags`: the
/// same settings, checkpoint, log and summary, wall times aside.
fn same_as_cli(exp: &Path, name: &str, demos: &Path, flags: &[&str], cli: &Path) {
    let cfg = cli.with_extension("toml");
    // `gairl train` has no flag for the evaluation episodes; a config file gives them.
    std::fs::write(&cfg, "eval_episodes = 3\n").unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_gairl"))
        .args(["train", "--algo", "optiongan", "--demos"])
        .arg(demos)
        .args(flags)
        .arg("--config")
        .arg(&cfg)
        .arg("--out")
        .arg(cli)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let run = exp.join(name);
    assert_eq!(settings(&run), settings(cli), "{name}");
    for f in ["checkpoint.json", "summary.json"] {
        let (a, b) = (json(&run.join(f)), json(&cli.join(f)));
        assert_eq!(without_times(a), without_times(b), "{name}/{f}");
    }
    assert_eq!(
        jsonl(&run.join("log.jsonl")),
        jsonl(&cli.join("log.jsonl")),
        "{name}/log.jsonl"
    );
}

#[test]
fn quick_policy_options_writes_its_report_equals_the_cli_and_skips_when_done() {
    let out = tmp("quick");
    let opts = Options {
        out: out.clone(),
        scale: Scale::quick(2, 1),
        jobs: 0,
        plan_only: false,
        command: "test".into(),
        unit: experiment::Unit::Queue,
    };
    let r = experiment::run(Name::PolicyOptions, &opts)
        .unwrap()
        .remove(0);
    // The 12 runs, then (b) for each of them in each variant.
    let variants = gairl_trainer::experiment::transfer::task_variants();
    assert_eq!(
        (r.total, r.ran),
        (2 * 2 * 3, 2 * 2 * 3 + variants.len() * 2 * 3)
    );
    let dir = out.join("policy-options");
    let md = std::fs::read_to_string(dir.join("policy-options.md")).unwrap();
    assert!(!md.contains("NaN"), "{md}");
    // Both tasks, each with its three methods; the maps on MountainCar-v0.
    let (cp, mc) = (
        md.find("## CartPole-v0").unwrap(),
        md.find("## MountainCar-v0").unwrap(),
    );
    assert!(cp < mc);
    for m in [
        "| OptionGan |",
        "| OptionGan, separate |",
        "| OptionGan, shared |",
    ] {
        assert_eq!(md.matches(m).count(), 2, "{m}");
    }
    for layout in [PolicyOptions::Separate, PolicyOptions::Shared] {
        let file = format!("state-map-mountaincar-v0-{}.svg", layout.name());
        assert!(md[mc..].contains(&file), "{file}");
        let svg = std::fs::read_to_string(dir.join(&file)).unwrap();
        assert!(svg.starts_with("<svg ") && svg.trim_end().ends_with("</svg>"));
        // A 12 x 12 grid per panel, two panels (head, action) per seed, a path on each.
        assert_eq!(
            svg.matches("<rect").count() - 1,
            2 * 2 * (144 + 1) + 2 * 4 + 2 * 3
        );
        assert_eq!(svg.matches("<polyline").count(), 2 * 2 * 2);
        assert!(
            svg.contains("Window") && svg.contains("repeated"),
            "no window caption"
        );
    }
    let csv = std::fs::read_to_string(dir.join("policy-options.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 2 * 3 * 2);
    for line in csv
        .lines()
        .filter(|l| l.contains("-separate,") || l.contains("-shared,"))
    {
        let shares: f64 = line
            .rsplit(',')
            .next()
            .unwrap()
            .split(' ')
            .map(|s| s.parse::<f64>().unwrap())
            .sum();
        assert!((shares - 1.0).abs() < 1e-9, "{line}");
    }
    // The transfer protocol on the three methods: per variant (b) and (c) of each, and no
    // baseline rows (the transfer experiment has them).
    let transfer = std::fs::read_to_string(dir.join("transfer.md")).unwrap();
    assert!(md.contains("[transfer.md](transfer.md)"));
    assert!(
        !transfer.contains("NaN") && !transfer.contains("| (a"),
        "{transfer}"
    );
    for m in ["OptionGan", "OptionGan, separate", "OptionGan, shared"] {
        for row in [
            format!("| (b) {m} reward |"),
            format!("| (c) {m} policy, unchanged |"),
        ] {
            assert_eq!(transfer.matches(&row).count(), variants.len(), "{row}");
        }
    }
    for (task, v) in &variants {
        assert!(
            transfer.contains(&format!("### {}.{v}\n", task.name())),
            "{v}"
        );
    }
    let rows = std::fs::read_to_string(dir.join("transfer.csv")).unwrap();
    // Per seed: 3 originals per task, 6 rows per variant.
    assert_eq!(rows.lines().count(), 1 + 2 * (2 * 3 + variants.len() * 6));
    assert!(dir.join("transfer-curves.svg").exists());
    // (c) of an options model is `gairl eval --transfer` in the variant.
    let model = dir.join("mountaincar-optiongan-separate-s1/model.gairl");
    let eval = Command::new(env!("CARGO_BIN_EXE_gairl"))
        .args(["eval", "--variant", "weak-engine", "--transfer", "--json"])
        .args(["--episodes", "3", "--seed", "1", "--model"])
        .arg(&model)
        .output()
        .unwrap();
    assert!(
        eval.status.success(),
        "{}",
        String::from_utf8_lossy(&eval.stderr)
    );
    let mean = serde_json::from_slice::<Value>(&eval.stdout).unwrap()["mean"]
        .as_f64()
        .unwrap();
    let prefix = "mountaincar-v0.weak-engine,\"(c) OptionGan, separate policy, unchanged\",1,";
    let row = rows
        .lines()
        .find(|l| l.starts_with(prefix))
        .unwrap_or_else(|| panic!("no {prefix} row: {rows}"));
    let csv_mean: f64 = row.rsplit(',').nth(2).unwrap().parse().unwrap();
    assert_eq!(mean, csv_mean, "{row}");
    let grid = std::fs::read_to_string(dir.join("state-map.csv")).unwrap();
    assert_eq!(grid.lines().count(), 1 + 2 * 2 * 4);
    for f in [
        "policy-options-curves.svg",
        "curves.csv",
        "runs.csv",
        "meta.json",
    ] {
        assert!(dir.join(f).exists(), "{f}");
    }
    // Each kind of run is `gairl train` with the same flags.
    let demos = out.join("experts/mountaincar-v0-s1-quick/demos.json");
    let flags = |seed: &'static str, layout: Option<&'static str>| {
        let mut f = vec![
            "--env",
            "mountaincar-v0",
            "--seed",
            seed,
            "--iterations",
            "7",
            "--batch-steps",
            "1000",
            "--n-demos",
            "5",
            "--importance",
            "0.25",
        ];
        if let Some(l) = layout {
            f.extend(["--policy-options", l]);
        }
        f
    };
    let cli = out.join("cli");
    std::fs::create_dir_all(&cli).unwrap();
    same_as_cli(
        &dir,
        "mountaincar-optiongan-shared-s2",
        &demos,
        &flags("2", Some("shared")),
        &cli.join("shared"),
    );
    same_as_cli(
        &dir,
        "mountaincar-optiongan-separate-s1",
        &demos,
        &flags("1", Some("separate")),
        &cli.join("separate"),
    );
    // Run again: nothing is trained, the report is the same.
    let summary = dir.join("mountaincar-optiongan-separate-s1/summary.json");
    let before = std::fs::metadata(&summary).unwrap().modified().unwrap();
    let again = experiment::run(Name::PolicyOptions, &opts)
        .unwrap()
        .remove(0);
    assert_eq!((again.ran, again.skipped), (0, 12));
    assert_eq!(
        std::fs::metadata(&summary).unwrap().modified().unwrap(),
        before
    );
    let md2 = std::fs::read_to_string(dir.join("policy-options.md")).unwrap();
    assert_eq!(md, md2);
    std::fs::remove_dir_all(&out).unwrap();
}
