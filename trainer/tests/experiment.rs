//! `gairl experiment`: every experiment at `--quick` scale writes well-formed CSV, SVG and
//! Markdown, lists its runs with their settings, resumes an interrupted run bit for bit, and
//! skips finished runs when invoked again.

use gairl_core::env::EnvId;
use gairl_trainer::adversarial::{self, TrainConfig};
use gairl_trainer::experiment::{self, JobKind, Name, Options, Scale, plan};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::SystemTime;

fn tmp(name: &str) -> PathBuf {
    let p = std::env::temp_dir().join(format!("gairl-exp-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&p);
    p
}

/// The checkout's commit, as `git rev-parse HEAD` says; "unknown" without git.
fn git_head() -> String {
    Command::new("git")
        .args(["-C", env!("CARGO_MANIFEST_DIR"), "rev-parse", "HEAD"])
        .output()
        .ok()
        .filter(|o| o.status.success())
        .map_or("unknown".into(), |o| {
            String::from_utf8_lossy(&o.stdout).trim().to_string()
        })
}

fn quick(out: &Path) -> Options {
    Options {
        out: out.to_path_buf(),
        scale: Scale::quick(2, 1),
        jobs: 0,
        plan_only: false,
        command: "test".into(),
        unit: experiment::Unit::Queue,
    }
}

/// Every line has as many fields as the header, and there is at least one data line.
fn check_csv(path: &Path) {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut lines = text.lines();
    let header = lines.next().expect("header");
    let fields = header.split(',').count();
    assert!(fields >= 2, "{}: header {header:?}", path.display());
    let mut rows = 0;
    for (k, l) in lines.enumerate() {
        assert_eq!(
            l.split(',').count(),
            fields,
            "{} line {}: {l:?}",
            path.display(),
            k + 2
        );
        assert!(
            !l.contains("NaN") && !l.contains("inf"),
            "{}: {l}",
            path.display()
        );
        rows += 1;
    }
    assert!(rows > 0, "{}: no data", path.display());
}

fn check_svg(path: &Path) {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert!(text.starts_with("<svg "), "{}", path.display());
    assert!(text.trim_end().ends_with("</svg>"), "{}", path.display());
    assert!(
        text.contains("<path") || text.contains("<polyline"),
        "{}: no lines drawn",
        path.display()
    );
    assert!(!text.contains("NaN"), "{}: NaN in the plot", path.display());
    // Legends and axis labels.
    assert!(text.contains("iteration") || text.contains("cart position"));
}

fn check_md(path: &Path) {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert!(text.contains("\n# "), "{}: no title", path.display());
    let table: Vec<&str> = text.lines().filter(|l| l.starts_with('|')).collect();
    assert!(table.len() >= 3, "{}: no table", path.display());
    assert!(table.iter().any(|l| l.starts_with("|---|")));
    assert!(
        !text.contains("NaN"),
        "{}: NaN in the table",
        path.display()
    );
}

fn mtime(p: &Path) -> SystemTime {
    std::fs::metadata(p).unwrap().modified().unwrap()
}

#[test]
fn every_quick_experiment_writes_its_outputs_resumes_and_skips_finished_runs() {
    let root = tmp("all");
    let opts = quick(&root);
    // An interrupted run inside the table1 folder, to be resumed by the experiment.
    let key = opts.scale.expert_key(EnvId::CartPoleV0);
    let cp = experiment::ensure_expert(&root, key, &opts.scale).unwrap();
    assert_eq!(cp.demos.episodes.len(), opts.scale.recorded_demos);
    let jobs = plan::jobs(Name::Table1, &opts.scale);
    let job = jobs
        .iter()
        .find(|j| j.name == "cartpole-mixgan-s2")
        .unwrap()
        .clone();
    let JobKind::Irl(cfg) = &job.kind else {
        panic!("not an adversarial run")
    };
    let partial = root.join("table1").join(&job.name);
    assert!(adversarial::run_until(&partial, cfg, &cp.demos, false, Some(3)).is_err());
    assert_eq!(
        experiment::status(&root, Name::Table1, &job).unwrap(),
        experiment::Status::Partial
    );
    // A run finished on a smaller budget, to be trained on to the plan's.
    let short_job = jobs.iter().find(|j| j.name == "cartpole-gairl-s1").unwrap();
    let JobKind::Irl(short_cfg) = &short_job.kind else {
        panic!("not an adversarial run")
    };
    let short = root.join("table1").join(&short_job.name);
    let budget = TrainConfig {
        iterations: 2,
        ..short_cfg.clone()
    };
    adversarial::run(&short, &budget, &cp.demos, false).unwrap();
    assert_eq!(
        experiment::status(&root, Name::Table1, short_job).unwrap(),
        experiment::Status::Partial
    );

    let reports = experiment::run(Name::All, &opts).unwrap();
    assert_eq!(reports.len(), 7);
    let expected: [(&str, &[&str]); 7] = [
        (
            "table1",
            &["table1.md", "table1.csv", "curves.csv", "table1-curves.svg"],
        ),
        (
            "mountaincar",
            &["mountaincar.md", "curves.csv", "fig7-mountaincar.svg"],
        ),
        (
            "frames",
            &[
                "frames.md",
                "frames.csv",
                "curves.csv",
                "fig2-gairl.svg",
                "fig3-mixgan.svg",
                "fig4-optiongan.svg",
            ],
        ),
        (
            "importance",
            &[
                "importance.md",
                "importance.csv",
                "curves.csv",
                "fig5-mixgan.svg",
                "fig6-optiongan.svg",
            ],
        ),
        (
            "options",
            &[
                "options.md",
                "options.csv",
                "fig8-mixgan-s1.svg",
                "fig8-optiongan-s2.svg",
            ],
        ),
        (
            "schedule",
            &[
                "schedule.md",
                "schedule.csv",
                "curves.csv",
                "schedule-curves.svg",
            ],
        ),
        (
            "acrobot",
            &[
                "acrobot.md",
                "acrobot.csv",
                "reach.csv",
                "curves.csv",
                "acrobot-curves.svg",
            ],
        ),
    ];
    for ((name, files), rep) in expected.iter().zip(&reports) {
        assert_eq!(&rep.name, name);
        assert!(rep.total > 0);
        assert_eq!(rep.ran + rep.skipped + rep.reused, rep.total, "{rep:?}");
        let dir = root.join(name);
        for f in files.iter().chain(&["runs.csv"]) {
            assert!(rep.files.iter().any(|g| g == f), "{name}: {f} not reported");
            let p = dir.join(f);
            match p.extension().and_then(|e| e.to_str()) {
                Some("csv") => check_csv(&p),
                Some("svg") => check_svg(&p),
                Some("md") => check_md(&p),
                _ => unreachable!(),
            }
        }
        // The manifest lists every run with its settings and seed.
        let manifest: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join("runs.json")).unwrap()).unwrap();
        let runs = manifest["runs"].as_array().unwrap();
        assert_eq!(runs.len(), rep.total);
        for r in runs {
            assert!(r["seed"].as_u64().is_some(), "{r}");
            assert!(r["config"].is_object(), "{r}");
            let st = r["status"].as_str().unwrap();
            assert!(st == "done" || st == "reused", "{name}: {r}");
            assert!(r["demo_indices"].is_array(), "{r}");
        }
        assert!(!manifest["experts"].as_array().unwrap().is_empty());
        // The commit comes from the build: the checkout's HEAD, or "unknown" outside git.
        let meta: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join("meta.json")).unwrap()).unwrap();
        let commit = meta["commit"].as_str().unwrap_or_default();
        let expected = git_head();
        assert!(
            commit.trim_end_matches("-dirty") == expected,
            "{name}: meta.json commit {commit:?}, checkout at {expected:?}"
        );
    }
    // Table 1 has a row per task next to the paper's.
    let t1 = std::fs::read_to_string(root.join("table1/table1.md")).unwrap();
    assert!(t1.contains("| CartPole-v0 |") && t1.contains("| MountainCar-v0 |"));
    assert!(t1.contains("-121.68 ± 11.1"));
    // Acrobot: an expert per seed, each run learning from its own seed's.
    let acro: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(root.join("acrobot/runs.json")).unwrap())
            .unwrap();
    let seeds: Vec<u64> = acro["experts"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| e["seed"].as_u64().unwrap())
        .collect();
    assert_eq!(seeds, [1, 2]);
    for s in seeds {
        let demos = root.join(format!("experts/acrobot-v1-s{s}-quick/demos.json"));
        let d = gairl_trainer::data::demos::Demos::load(&demos).unwrap();
        assert_eq!(d.episodes.len(), opts.scale.acrobot.n_demos);
    }
    let md = std::fs::read_to_string(root.join("acrobot/acrobot.md")).unwrap();
    assert!(
        md.contains("Experts at ≥ -85: ") && md.contains(" of 2."),
        "{md}"
    );
    assert!(
        md.contains("| GAIRL |") && md.contains("| TRPO expert |"),
        "{md}"
    );
    // Identical settings in two experiments are trained once.
    assert!(reports[1].reused > 0, "mountaincar reuses table1's runs");

    // The interrupted run was resumed and ended as an uninterrupted one does, and the
    // shorter run was trained on to the bits of one started with the plan's budget.
    let is_a_fresh_run = |cfg: &TrainConfig, dir: &Path| {
        let fresh = tmp("fresh");
        adversarial::run(&fresh, cfg, &cp.demos, false).unwrap();
        let same = std::fs::read(fresh.join("model.gairl")).unwrap()
            == std::fs::read(dir.join("model.gairl")).unwrap();
        std::fs::remove_dir_all(&fresh).unwrap();
        same
    };
    assert!(
        is_a_fresh_run(cfg, &partial),
        "the resumed run differs from an uninterrupted one"
    );
    assert!(
        is_a_fresh_run(short_cfg, &short),
        "the run trained on from a smaller budget differs from one started with the plan's"
    );

    // A second invocation (through the binary) trains nothing and leaves the runs alone.
    let summary = partial.join("summary.json");
    let before = mtime(&summary);
    let out = Command::new(env!("CARGO_BIN_EXE_gairl"))
        .args(["experiment", "all", "--quick", "--out"])
        .arg(&root)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{stdout}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(
        stdout.matches("(0 trained now").count(),
        7,
        "second invocation trained something:\n{stdout}"
    );
    assert_eq!(mtime(&summary), before);
    std::fs::remove_dir_all(&root).unwrap();
}

/// The acrobot experiment plans the CLI's recipes: its experts are `gairl expert --env
/// acrobot-v1`'s (the committed experiment's seed-1 config.toml, and the CLI recipe with 100
/// evaluation episodes), 20 demonstrations recorded with the run's seed, and adversarial
/// runs with `gairl train --env acrobot-v1`'s recipe (200 iterations of 5000 steps; the
/// committed seed-1 configs); so a folder of CLI runs in the experiment's layout is its own.
#[test]
fn the_acrobot_plan_is_the_cli_recipe() {
    use gairl_trainer::adversarial::TrainConfig;
    use gairl_trainer::rl::expert::ExpertConfig;
    let results = Path::new(env!("CARGO_MANIFEST_DIR")).join("../results/acrobot-v1");
    let read = |f: &str| std::fs::read_to_string(results.join(f)).unwrap();
    let scale = Scale::default_scale(5, 1);
    let env = EnvId::AcrobotV1;
    let committed: ExpertConfig =
        toml::from_str(&read("experiment/expert-s1-config.toml")).unwrap();
    let planned = scale.expert(experiment::ExpertKey::new(env, 1));
    assert_eq!(planned, committed);
    let cli = ExpertConfig {
        eval_episodes: 100,
        ..ExpertConfig::for_env(env)
    };
    assert_eq!(planned, cli);
    let jobs = plan::jobs(Name::Acrobot, &scale);
    assert_eq!(jobs.len(), 15);
    for a in gairl_trainer::adversarial::Algo::ALL {
        let algo = a.name();
        let committed: TrainConfig =
            toml::from_str(&read(&format!("experiment/{algo}-s1-config.toml"))).unwrap();
        let job = jobs
            .iter()
            .find(|j| j.name == format!("{algo}-s1"))
            .unwrap();
        assert_eq!(job.kind, JobKind::Irl(committed.clone()), "{algo}");
        let mut cli = TrainConfig {
            n_demos: 20,
            eval_episodes: 20,
            seed: 1,
            ..TrainConfig::recipe(env, a)
        };
        cli.loss.importance_weight = 0.25;
        assert_eq!(committed, cli, "{algo}");
    }
    // Seed by seed, each from its own seed's expert, whose 20 demonstrations it all uses.
    for (k, j) in jobs.iter().enumerate() {
        assert_eq!(j.seed, k as u64 / 3 + 1, "{}", j.name);
        assert_eq!(j.expert, experiment::ExpertKey::new(env, j.seed));
        assert_eq!(scale.demo_seed(j.expert), j.seed);
    }
    assert_eq!(scale.recorded(env), 20);
    assert_eq!(Name::Acrobot.experts(&scale).len(), 5);
}
