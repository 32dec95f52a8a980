//! `gairl experiment continuous` (issue 13): it plans the CLI's recipe of each task
//! (`results/issue13/continuous/run.sh`), its runs are the CLI's to the bit, and at
//! `--quick` scale it writes its report, and a second invocation trains nothing and
//! writes the same report.

use clap::Parser;
use gairl_core::env::EnvId;
use gairl_trainer::cli::{BcArgs, ExpertArgs, TrainArgs};
use gairl_trainer::data::demos::Demos;
use gairl_trainer::experiment::{self, ExpertKey, JobKind, Name, Options, Scale, plan};
use std::path::{Path, PathBuf};
use std::process::Command;

fn tmp(name: &str) -> PathBuf {
    let p = std::env::temp_dir().join(format!("gairl-expc-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&p);
    std::fs::create_dir_all(&p).unwrap();
    p
}

#[derive(Parser)]
struct Expert {
    #[command(flatten)]
    a: ExpertArgs,
}

#[derive(Parser)]
struct Train {
    #[command(flatten)]
    a: TrainArgs,
}

#[derive(Parser)]
struct Bc {
    #[command(flatten)]
    a: BcArgs,
}

/// The `T.toml` of `results/issue13/continuous/run.sh`: the task and 100 evaluation episodes
/// (`episodes` at quick scale).
fn task_toml(dir: &Path, env: EnvId, episodes: usize) -> PathBuf {
    let p = dir.join(format!("{}.toml", env.name()));
    let text = format!("env = \"{}\"\neval_episodes = {episodes}\n", env.name());
    std::fs::write(&p, text).unwrap();
    p
}

/// At the default scale, every run of seed 1 (and 3) is what the CLI commands of
/// `results/issue13/continuous/run.sh` resolve to now (their `for_env` recipes, whatever
/// they are): the expert of `gairl expert --env E --seed S --eval-episodes 100`, all 20
/// demonstrations recorded with the seed, `gairl bc --env E --demos D --seed S
/// --eval-episodes 100` and `gairl train --config T.toml --algo A --demos D --n-demos 20
/// --seed S`.
#[test]
fn the_continuous_plan_is_the_cli_recipe() {
    let dir = tmp("plan");
    let scale = Scale::default_scale(5, 1);
    let jobs = plan::jobs(Name::Continuous, &scale);
    assert_eq!(jobs.len(), 2 * 5 * 4);
    assert_eq!(Name::Continuous.experts(&scale).len(), 10);
    for env in plan::CONTINUOUS {
        let toml = task_toml(&dir, env, 100);
        for seed in [1u64, 3] {
            let s = seed.to_string();
            let key = ExpertKey::new(env, seed);
            // `--env E --seed S --eval-episodes 100`, and `more`.
            let flags = |more: &[&str]| {
                let mut v = vec!["x", "--env", env.name(), "--seed", &s];
                v.extend(["--eval-episodes", "100", "--out", "o"]);
                v.extend(more);
                v.into_iter().map(String::from).collect::<Vec<_>>()
            };
            let cli = Expert::parse_from(flags(&[]));
            assert_eq!(scale.expert(key), cli.a.config().unwrap(), "{env:?} {seed}");
            assert_eq!(scale.demo_seed(key), seed);
            assert_eq!(scale.recorded(env), 20);
            let of_seed: Vec<_> = jobs
                .iter()
                .filter(|j| j.env() == env && j.seed == seed)
                .collect();
            assert_eq!(of_seed.len(), 4);
            for job in of_seed {
                assert_eq!(job.expert, key, "{}", job.name);
                match &job.kind {
                    JobKind::Bc(b) => {
                        let cli = Bc::parse_from(flags(&["--demos", "d.json"]));
                        assert_eq!(b.bc, cli.a.config().unwrap());
                        assert_eq!(b.eval_episodes, 100);
                        // All of them: the CLI gave no --n-demos.
                        assert_eq!(b.n_demos, scale.recorded(env));
                    }
                    JobKind::Irl(c) => {
                        let cli = Train::parse_from([
                            "x",
                            "--config",
                            toml.to_str().unwrap(),
                            "--algo",
                            c.algo.name(),
                            "--demos",
                            "d.json",
                            "--n-demos",
                            "20",
                            "--seed",
                            &s,
                            "--out",
                            "o",
                        ]);
                        assert_eq!(c, &cli.a.config().unwrap(), "{}", job.name);
                    }
                }
            }
        }
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

fn gairl(args: &[&str]) {
    let out = Command::new(env!("CARGO_BIN_EXE_gairl"))
        .args(args)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "gairl {args:?}: {}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
}

fn bytes(p: &Path) -> Vec<u8> {
    std::fs::read(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// The lines of a CSV after its header, checked to have the header's field count.
fn csv_rows(p: &Path) -> Vec<String> {
    let text = String::from_utf8(bytes(p)).unwrap();
    let mut lines = text.lines();
    let fields = lines.next().unwrap().split(',').count();
    let rows: Vec<String> = lines.map(String::from).collect();
    for l in &rows {
        assert_eq!(l.split(',').count(), fields, "{}: {l}", p.display());
        assert!(!l.contains("NaN") && !l.contains("inf"), "{l}");
    }
    rows
}

const REPORT: [&str; 8] = [
    "runs.csv",
    "continuous.md",
    "continuous.csv",
    "continuous-summary.csv",
    "pendulum-v1-curves.svg",
    "mountaincar-continuous-v0-curves.svg",
    "curves.csv",
    "runs.json",
];

/// `continuous --quick`: the report's files and rows; the seed-1 Pendulum runs give the
/// bits of the CLI commands at the same settings (expert, demonstrations' content, BC
/// policy, each adversarial model); a second invocation trains nothing and writes the
/// same bytes.
#[test]
fn continuous_quick_writes_its_report_is_the_cli_and_reruns_to_the_same_bytes() {
    let root = tmp("quick");
    let opts = Options {
        out: root.clone(),
        scale: Scale::quick(2, 1),
        jobs: 0,
        plan_only: false,
        command: "test".into(),
        unit: experiment::Unit::Queue,
    };
    let rep = experiment::run(Name::Continuous, &opts).unwrap().remove(0);
    assert_eq!((rep.total, rep.ran), (16, 16), "{rep:?}");
    let dir = root.join("continuous");
    for f in REPORT {
        assert!(
            rep.files.iter().any(|g| g == f) || f == "runs.json",
            "{f} not reported"
        );
        assert!(dir.join(f).exists(), "{f}");
    }
    // A line per task, seed and policy (expert, BC and the three methods); per task and
    // method in the summary.
    assert_eq!(csv_rows(&dir.join("continuous.csv")).len(), 2 * 2 * 5);
    assert_eq!(csv_rows(&dir.join("continuous-summary.csv")).len(), 2 * 4);
    let groups: Vec<String> = csv_rows(&dir.join("curves.csv"))
        .iter()
        .map(|l| l.split(',').next().unwrap().to_string())
        .collect();
    assert!(groups.iter().any(|g| g == "pendulum-v1/expert"));
    assert!(
        groups
            .iter()
            .any(|g| g == "mountaincar-continuous-v0/optiongan")
    );
    let md = String::from_utf8(bytes(&dir.join("continuous.md"))).unwrap();
    for env in plan::CONTINUOUS {
        assert!(md.contains(&format!("## {}, 2 seeds", env.name())), "{md}");
    }
    assert_eq!(
        md.matches("| Within 10% of the expert (mean action) |")
            .count(),
        2
    );
    assert_eq!(md.matches("| Mean of (run / expert) |").count(), 2);
    assert!(md.contains("\n| 2 | ") && !md.contains("NaN"), "{md}");
    for svg in [
        "pendulum-v1-curves.svg",
        "mountaincar-continuous-v0-curves.svg",
    ] {
        let text = String::from_utf8(bytes(&dir.join(svg))).unwrap();
        assert!(text.contains("TRPO expert") && text.contains("OptionGan"));
        assert!(text.contains("<path") || text.contains("<polyline"));
    }
    the_seed_1_pendulum_runs_are_the_clis(&root, &opts.scale);

    // Again, through the binary: nothing trained, the same report.
    let before: Vec<Vec<u8>> = REPORT[..7].iter().map(|f| bytes(&dir.join(f))).collect();
    let model = dir.join("pend-mixgan-s1/model.gairl");
    let mtime = |p: &Path| std::fs::metadata(p).unwrap().modified().unwrap();
    let t = mtime(&model);
    let out = Command::new(env!("CARGO_BIN_EXE_gairl"))
        .args(["experiment", "continuous", "--quick", "--out"])
        .arg(&root)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{stdout}");
    assert!(
        stdout.contains("16 runs (0 trained now, 16 already done"),
        "{stdout}"
    );
    assert_eq!(mtime(&model), t);
    for (f, b) in REPORT[..7].iter().zip(&before) {
        assert!(&bytes(&dir.join(f)) == b, "{f} changed on the rerun");
    }
    std::fs::remove_dir_all(&root).unwrap();
}

/// The CLI commands of `results/issue13/continuous/run.sh` at the quick scale's settings
/// (iterations, batches, demonstrations, episodes, BC steps given as flags) write the same
/// expert, demonstrations, BC policy and models as the experiment did in `root`.
fn the_seed_1_pendulum_runs_are_the_clis(root: &Path, scale: &Scale) {
    let env = EnvId::PendulumV1;
    let t = scale.task(env);
    let cli = root.join("cli");
    std::fs::create_dir_all(&cli).unwrap();
    let p = |s: &str| cli.join(s).to_str().unwrap().to_string();
    let n = |v: usize| v.to_string();
    let expert_dir = root
        .join("experts")
        .join(scale.expert_dir(ExpertKey::new(env, 1)));
    gairl(&[
        "expert",
        "--env",
        env.name(),
        "--seed",
        "1",
        "--eval-episodes",
        &n(t.expert.eval_episodes),
        "--iterations",
        &t.expert.iterations.to_string(),
        "--batch-steps",
        &n(t.expert.batch_steps),
        "--out",
        &p("expert"),
    ]);
    assert!(bytes(&cli.join("expert/policy.gairl")) == bytes(&expert_dir.join("policy.gairl")));
    gairl(&[
        "demos",
        "--model",
        &p("expert/policy.gairl"),
        "--episodes",
        &n(t.n_demos),
        "--seed",
        "1",
        "--out",
        &p("demos.json"),
    ]);
    let ours = Demos::load(&expert_dir.join("demos.json")).unwrap();
    let theirs = Demos::load(&cli.join("demos.json")).unwrap();
    assert_eq!(ours.fingerprint(), theirs.fingerprint());
    assert_eq!(ours.episodes.len(), t.n_demos);
    let runs = root.join("continuous");
    gairl(&[
        "bc",
        "--env",
        env.name(),
        "--demos",
        &p("demos.json"),
        "--seed",
        "1",
        "--eval-episodes",
        &n(t.eval_episodes),
        "--steps",
        &n(scale.bc_steps),
        "--out",
        &p("bc"),
    ]);
    assert!(bytes(&cli.join("bc/policy.gairl")) == bytes(&runs.join("pend-bc-s1/policy.gairl")));
    let toml = task_toml(&cli, env, t.eval_episodes);
    for algo in ["gairl", "mixgan", "optiongan"] {
        let out = p(algo);
        gairl(&[
            "--threads",
            "1",
            "train",
            "--config",
            toml.to_str().unwrap(),
            "--algo",
            algo,
            "--demos",
            &p("demos.json"),
            "--n-demos",
            &n(t.n_demos),
            "--seed",
            "1",
            "--iterations",
            &t.iterations.to_string(),
            "--batch-steps",
            &n(t.batch_steps),
            "--out",
            &out,
        ]);
        let ours = runs.join(format!("pend-{algo}-s1/model.gairl"));
        assert!(
            bytes(&cli.join(algo).join("model.gairl")) == bytes(&ours),
            "{algo}: the experiment's model differs from the CLI's"
        );
    }
}
