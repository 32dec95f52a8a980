//! The `gairl` binary on hostile input (issue 19, sections 2 and 5): absurd counts, crafted
//! files, endless files and models that overflow get one clear line, exit 1, and write
//! nothing; never a panic (101), an abort (134) or a machine out of memory.

use gairl_core::env::EnvId;
use gairl_core::policy::PolicyShape;
use gairl_trainer::formats::npz::{NpyArray, NpyData, write_npz};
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

fn i64s(v: Vec<i64>) -> NpyArray {
    NpyArray::new(vec![v.len()], NpyData::I64(v)).unwrap()
}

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
            "--steps",
            "1000000000000",
            "--out",
            o,
        ],
        &["steps", "limit"],
        &out,
    );
    refused(
        &[
            "experiment",
            "table1",
            "--plan",
            "--seeds",
            "1000000000000",
            "--out",
            o,
        ],
        &["--seeds", "limit"],
        &out,
    );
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

#[test]
fn crafted_npz_demonstrations_are_refused() {
    let d = tmp("npz");
    let out = d.join("out.json");
    let obs =
        |rows: usize| NpyArray::new(vec![rows, 4], NpyData::F32(vec![0.0; rows * 4])).unwrap();
    let n = 3;
    // Lengths whose i64 sum wraps around to len(acts): 2 (2^63 - 1) + (n + 2) = n mod 2^64.
    let wrap = d.join("wrap.npz");
    let lens = i64s(vec![i64::MAX, i64::MAX, n as i64 + 2]);
    let acts = i64s(vec![0; n]);
    write_npz(
        &wrap,
        &[("obs", &obs(n + 3)), ("acts", &acts), ("ep_lengths", &lens)],
    )
    .unwrap();
    refused(
        &["demos", "--from", s(&wrap), "--out", s(&out)],
        &["wrap.npz", "ep_lengths"],
        &out,
    );
    // Two episodes but one return: returns must not be mixed or made up.
    let short = d.join("short-returns.npz");
    let returns = NpyArray::new(vec![1], NpyData::F64(vec![1.0])).unwrap();
    write_npz(
        &short,
        &[
            ("obs", &obs(4)),
            ("acts", &i64s(vec![0, 1])),
            ("ep_lengths", &i64s(vec![1, 1])),
            ("returns", &returns),
        ],
    )
    .unwrap();
    refused(
        &["demos", "--from", s(&short), "--out", s(&out)],
        &["short-returns.npz", "'returns' has 1 entries", "2 episodes"],
        &out,
    );
    std::fs::remove_dir_all(d).unwrap();
}

#[test]
fn an_npz_member_claiming_more_than_the_limit_is_refused() {
    let d = tmp("npz-huge");
    let out = d.join("out.json");
    // A member whose header claims more than an archive may hold: refused before reading.
    let huge = d.join("huge.npz");
    let mut w = zip::ZipWriter::new(std::io::Cursor::new(Vec::new()));
    let deflated = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated);
    w.start_file("obs.npy", deflated).unwrap();
    let header = "{'descr': '<f8', 'fortran_order': False, 'shape': (1000000000, 4), }\n";
    let mut npy = b"\x93NUMPY\x01\x00".to_vec();
    npy.extend_from_slice(&(header.len() as u16).to_le_bytes());
    npy.extend_from_slice(header.as_bytes());
    std::io::Write::write_all(&mut w, &npy).unwrap();
    std::io::Write::write_all(&mut w, &vec![0u8; 1 << 20]).unwrap();
    std::fs::write(&huge, w.finish().unwrap().into_inner()).unwrap();
    refused(
        &["demos", "--from", s(&huge), "--out", s(&out)],
        &["huge.npz", "obs.npy", "needs", "limit"],
        &out,
    );
    std::fs::remove_dir_all(d).unwrap();
}

fn episode_json(steps: usize, ret: &str) -> String {
    let obs = vec!["0"; (steps + 1) * 4].join(",");
    let acts = vec!["0"; steps].join(",");
    format!(
        r#"{{"format":"gairl-demos","version":1,"env":"cartpole-v0","obs_dim":4,"n_actions":2,"episodes":[{{"obs":[{obs}],"actions":[{acts}],"return":{ret}}}]}}"#
    )
}

#[test]
fn demonstrations_the_environment_cannot_produce_are_refused() {
    let d = tmp("impossible");
    let out = d.join("out");
    for (name, text, needles) in [
        (
            "long.json",
            episode_json(201, "201"),
            vec!["long.json", "201 steps", "200", "time limit"],
        ),
        (
            "rich.json",
            episode_json(3, "1e308"),
            vec!["rich.json", "return", "impossible"],
        ),
    ] {
        let f = d.join(name);
        std::fs::write(&f, text).unwrap();
        refused(
            &["train", "--demos", s(&f), "--out", s(&out)],
            &needles,
            &out,
        );
        refused(&["bc", "--demos", s(&f), "--out", s(&out)], &needles, &out);
    }
    std::fs::remove_dir_all(d).unwrap();
}

#[test]
fn endless_and_oversized_files_are_refused_without_reading_them() {
    let d = tmp("endless");
    let out = d.join("out");
    let r = Command::new(env!("CARGO_BIN_EXE_gairl"))
        .args(["inspect", "/dev/zero"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(1), "{err}");
    assert!(
        err.trim().lines().count() == 1 && err.contains("/dev/zero"),
        "{err}"
    );
    // A config file of more than 1 MiB (of comments) is refused by its size, before its
    // (bad) setting is even parsed.
    let cfg = d.join("big.toml");
    std::fs::write(&cfg, format!("{}\niterations = 0\n", "#".repeat(1 << 20))).unwrap();
    refused(
        &["expert", "--config", s(&cfg), "--out", s(&out)],
        &["big.toml", "limit"],
        &out,
    );
    std::fs::remove_dir_all(d).unwrap();
}

#[test]
fn a_model_whose_outputs_overflow_is_refused() {
    let d = tmp("overflow");
    let model = d.join("huge-weights.gairl");
    let shape = PolicyShape::paper(4, 2);
    let weights = vec![3e38f32; shape.param_count()];
    let meta = gairl_trainer::formats::model::meta("test", 0, 0);
    gairl_trainer::formats::model::save_policy(&model, EnvId::CartPoleV0, shape, &weights, meta)
        .unwrap();
    let out = d.join("demos.json");
    refused(
        &["eval", "--model", s(&model)],
        &["huge-weights.gairl", "not finite"],
        &out,
    );
    refused(
        &["demos", "--model", s(&model), "--out", s(&out)],
        &["huge-weights.gairl", "not finite"],
        &out,
    );
    std::fs::remove_dir_all(d).unwrap();
}

#[test]
fn a_minibatch_larger_than_the_data_is_the_whole_data() {
    // It used to reserve `minibatch * window` floats up front: a panic on overflow.
    let d = tmp("minibatch");
    let demos = d.join("demos.json");
    let out = d.join("run");
    let cfg = d.join("mb.toml");
    std::fs::write(&cfg, "minibatch = 1000000000000\neval_episodes = 1\n").unwrap();
    let run = |args: &[&str]| {
        let r = Command::new(env!("CARGO_BIN_EXE_gairl"))
            .args(args)
            .output()
            .unwrap();
        assert!(
            r.status.success(),
            "{args:?}: {}",
            String::from_utf8_lossy(&r.stderr)
        );
    };
    run(&[
        "demos",
        "--model",
        EXPERT,
        "--episodes",
        "2",
        "--out",
        s(&demos),
    ]);
    run(&[
        "train",
        "--demos",
        s(&demos),
        "--n-demos",
        "2",
        "--iterations",
        "1",
        "--batch-steps",
        "200",
        "--config",
        s(&cfg),
        "--out",
        s(&out),
    ]);
    assert!(out.join("model.gairl").exists());
    std::fs::remove_dir_all(d).unwrap();
}
