//! The `gairl` binary on hostile input (issue 19, sections 2 and 5): absurd counts, crafted
//! files, endless files and models that overflow get one clear line, exit 1, and write
//! nothing; never a panic (101), an abort (134) or a machine out of memory.

use std::path::{Path, PathBuf};
use std::process::Command;

fn tmp(name: &str) -> PathBuf {
    let p = std::env::temp_dir().join(format!("gairl-limits-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&p);
    std::fs::create_dir_all(&p).unwrap();
    p
}

/// Exits with 1 and a one-line error that mentions every `needle`, and leaves `out` absent.
fn refused(args: &[&str], needles: &[&str], out: &Path) {
    let r = Command::new(env!("CARGO_BIN_EXE_gairl"))
        .args(args)
        .output()
        .expect("run gairl");
    let err = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(1), "{args:?}: {err}");
    let lines: Vec<&str> = err.lines().filter(|l| !l.trim().is_empty()).collect();
    assert_eq!(lines.len(), 1, "{args:?}: expected one line, got {err:?}");
    assert!(lines[0].starts_with("error: "), "{err}");
    for n in needles {
        assert!(lines[0].contains(n), "{args:?}: '{}' lacks '{n}'", lines[0]);
    }
    assert!(!out.exists(), "{args:?} wrote {}", out.display());
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

const EXPERT: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../fixtures/cartpole-v0-expert.gairl"
);

#[test]
fn absurd_counts_are_refused_before_any_work() {
    let d = tmp("counts");
    let out = d.join("out");
    let o = s(&out);
    let max = u64::MAX.to_string();
    for n in [max.as_str(), "1000000000"] {
        refused(
            &["eval", "--model", EXPERT, "--episodes", n],
            &["--episodes", n, "limit"],
            &out,
        );
        let json = d.join("demos.json");
        refused(
            &[
                "demos",
                "--model",
                EXPERT,
                "--episodes",
                n,
                "--out",
                s(&json),
            ],
            &["--episodes", "limit"],
            &json,
        );
    }
    refused(
        &["expert", "--eval-episodes", "1000000000000", "--out", o],
        &["eval_episodes", "limit"],
        &out,
    );
    for n in ["1000000000", "1000000000000"] {
        refused(
            &["expert", "--batch-steps", n, "--out", o],
            &["batch_steps", "budget"],
            &out,
        );
    }
    let demos = d.join("d.json");
    let obs = ["0"; 8].join(",");
    std::fs::write(
        &demos,
        format!(
            r#"{{"format":"gairl-demos","version":1,"env":"cartpole-v0","obs_dim":4,"n_actions":2,"episodes":[{{"obs":[{obs}],"actions":[0],"return":1.0}}]}}"#
        ),
    )
    .unwrap();
    for (name, toml) in [
        ("noise.toml", "noise_paths = 1000000000\n"),
        ("batch.toml", "batch_steps = 1000000000000\n"),
        ("eval.toml", "eval_episodes = 1000000000000\n"),
    ] {
        let cfg = d.join(name);
        std::fs::write(&cfg, toml).unwrap();
        let key = toml.split(' ').next().unwrap();
        refused(
            &[
                "train",
                "--demos",
                s(&demos),
                "--config",
                s(&cfg),
                "--out",
                o,
            ],
            &[key],
            &out,
        );
    }
    refused(
        &[
            "bc",
            "--demos",
            s(&demos),
            "--eval-episodes",
            &max,
            "--out",
            o,
        ],
        &["--eval-episodes", "limit"],
        &out,
    );
    std::fs::remove_dir_all(d).unwrap();
}

#[test]
fn thousands_of_threads_are_refused() {
    let t = std::time::Instant::now();
    refused(
        &["--threads", "100000", "inspect", EXPERT],
        &["--threads", "256"],
        Path::new("/nonexistent"),
    );
    assert!(t.elapsed().as_secs() < 5);
}
