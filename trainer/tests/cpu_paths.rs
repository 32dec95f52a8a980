//! The kernels' CPU paths end to end: a short `gairl expert` and a short `gairl train
//! --algo mixgan` write byte-identical models and logs (times aside) with
//! `GAIRL_CPU=portable` and `GAIRL_CPU=avx2`, and each summary names its path.

use std::path::{Path, PathBuf};
use std::process::Command;

/// Runs `gairl args` with `GAIRL_CPU=cpu` (unset if `None`): success, stdout, stderr.
fn gairl(cpu: Option<&str>, args: &[&str]) -> (bool, String, String) {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_gairl"));
    cmd.args(args);
    match cpu {
        Some(c) => cmd.env("GAIRL_CPU", c),
        None => cmd.env_remove("GAIRL_CPU"),
    };
    let out = cmd.output().expect("run gairl");
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn tmp(name: &str) -> PathBuf {
    let p = std::env::temp_dir().join(format!("gairl-cpu-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&p);
    std::fs::create_dir_all(&p).unwrap();
    p
}

fn avx2() -> bool {
    #[cfg(any(target_arch = "x86_64", target_arch = "x86"))]
    {
        std::is_x86_feature_detected!("avx2")
    }
    #[cfg(not(any(target_arch = "x86_64", target_arch = "x86")))]
    {
        false
    }
}

/// `log.jsonl` without its wall times (`wall_time_s`, `time`), which differ run to run.
fn log_without_times(dir: &Path) -> Vec<serde_json::Value> {
    let text = std::fs::read_to_string(dir.join("log.jsonl")).unwrap();
    text.lines()
        .map(|l| {
            let mut row: serde_json::Value = serde_json::from_str(l).unwrap();
            let obj = row.as_object_mut().unwrap();
            assert!(obj.remove("wall_time_s").is_some(), "{l}");
            assert!(obj.remove("time").is_some(), "{l}");
            row
        })
        .collect()
}

/// Runs `args` (which end in `--out`) into `dir/<path>` for both paths and checks that the
/// `models` and the logs are the same bytes and values, and that each summary names its
/// path.
fn same_bits_both_ways(dir: &Path, args: &[&str], models: &[&str]) {
    if !avx2() {
        println!("note: this CPU lacks AVX2; the avx2 half of the comparison is skipped");
        return;
    }
    let mut runs = Vec::new();
    for path in ["portable", "avx2"] {
        let out = dir.join(path);
        let mut all = args.to_vec();
        all.push(out.to_str().unwrap());
        let (ok, _, err) = gairl(Some(path), &all);
        assert!(ok, "{path}: {err}");
        let summary: serde_json::Value =
            serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
        assert_eq!(summary["time"]["cpu"], path, "{summary}");
        runs.push(out);
    }
    for m in models {
        let a = std::fs::read(runs[0].join(m)).unwrap();
        let b = std::fs::read(runs[1].join(m)).unwrap();
        assert!(a == b, "{m} differs between the portable and avx2 paths");
    }
    assert_eq!(log_without_times(&runs[0]), log_without_times(&runs[1]));
}

#[test]
fn expert_and_mixgan_write_the_same_bytes_on_both_paths() {
    let d = tmp("e2e");
    let expert = d.join("expert");
    let run = [
        "--threads",
        "2",
        "expert",
        "--env",
        "cartpole-v0",
        "--iterations",
        "3",
        "--batch-steps",
        "1000",
        "--eval-episodes",
        "2",
        "--out",
    ];
    same_bits_both_ways(&expert, &run, &["policy.gairl"]);

    let fixture =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../fixtures/cartpole-v0-expert.gairl");
    let demos = d.join("demos.npz");
    let (ok, _, err) = gairl(
        None,
        &[
            "demos",
            "--model",
            fixture.to_str().unwrap(),
            "--episodes",
            "10",
            "--out",
            demos.to_str().unwrap(),
        ],
    );
    assert!(ok, "{err}");
    let train = [
        "--threads",
        "2",
        "train",
        "--algo",
        "mixgan",
        "--demos",
        demos.to_str().unwrap(),
        "--iterations",
        "3",
        "--batch-steps",
        "1000",
        "--out",
    ];
    same_bits_both_ways(&d.join("mixgan"), &train, &["model.gairl"]);
}

#[test]
fn a_bad_cpu_path_is_refused_in_one_line_and_nothing_is_written() {
    let d = tmp("bad");
    let out = d.join("out");
    let o = out.to_str().unwrap();
    let run = [
        "expert",
        "--iterations",
        "1",
        "--batch-steps",
        "200",
        "--out",
        o,
    ];
    let (ok, _, err) = gairl(Some("avx512"), &run);
    assert!(!ok);
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert!(
        err.starts_with("error: GAIRL_CPU: unknown CPU path"),
        "{err}"
    );
    assert!(!out.exists());
    let mut flagged = vec!["--cpu", "sse9"];
    flagged.extend(run);
    let (ok, _, err) = gairl(None, &flagged);
    assert!(!ok && err.contains("sse9"), "{err}");
    assert!(!out.exists());
    if !avx2() {
        let (ok, _, err) = gairl(Some("avx2"), &run);
        assert!(!ok && err.contains("cannot run the avx2 path"), "{err}");
        assert!(!out.exists());
    }
}
