//! The `gairl` binary on bad input: one clear line naming the file and the problem, a
//! non-zero exit, and no output written.

use std::path::{Path, PathBuf};
use std::process::Command;

fn gairl(args: &[&str]) -> (bool, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_gairl"))
        .args(args)
        .output()
        .expect("run gairl");
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn tmp(name: &str) -> PathBuf {
    let p = std::env::temp_dir().join(format!("gairl-cli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&p);
    std::fs::create_dir_all(&p).unwrap();
    p
}

/// Fails with a one-line error that mentions every `needle`, and leaves `out` absent.
fn refused(args: &[&str], needles: &[&str], out: &Path) {
    let (ok, _, err) = gairl(args);
    assert!(!ok, "{args:?} succeeded");
    let lines: Vec<&str> = err.lines().filter(|l| !l.trim().is_empty()).collect();
    assert_eq!(lines.len(), 1, "{args:?}: expected one line, got {err:?}");
    assert!(lines[0].starts_with("error: "), "{err}");
    for n in needles {
        assert!(
            lines[0].contains(n),
            "{args:?}: '{}' does not mention '{n}'",
            lines[0]
        );
    }
    assert!(!out.exists(), "{args:?} wrote {}", out.display());
}

fn demo_json(env: &str, obs: &str) -> String {
    format!(
        r#"{{"format":"gairl-demos","version":1,"env":"{env}","obs_dim":4,"n_actions":2,"episodes":[{{"obs":{obs},"actions":[0],"return":1.0}}]}}"#
    )
}

#[test]
fn bad_inputs_are_refused_cleanly() {
    let d = tmp("bad");
    let out = d.join("out");
    let o = out.to_str().unwrap();
    let p = |name: &str| d.join(name).to_str().unwrap().to_string();

    // Models.
    refused(
        &["eval", "--model", &p("missing.gairl")],
        &["missing.gairl", "cannot read"],
        &out,
    );
    std::fs::write(d.join("garbage.gairl"), b"definitely not a model").unwrap();
    refused(
        &["eval", "--model", &p("garbage.gairl")],
        &["garbage.gairl"],
        &out,
    );
    refused(
        &[
            "demos",
            "--model",
            &p("garbage.gairl"),
            "--out",
            &format!("{o}.json"),
        ],
        &["garbage.gairl"],
        Path::new(&format!("{o}.json")),
    );

    // Demonstrations.
    std::fs::write(
        d.join("nan.json"),
        demo_json("cartpole-v0", "[0,0,0,0,0,NaN,0,0]"),
    )
    .unwrap();
    // JSON has no NaN literal; a huge exponent parses to infinity, which must be refused too.
    std::fs::write(
        d.join("inf.json"),
        demo_json("cartpole-v0", "[0,0,0,0,0,1e999,0,0]"),
    )
    .unwrap();
    // Binary demonstrations can hold NaN: NumPy files must be checked value by value.
    let nan_obs = gairl_trainer::formats::npz::NpyArray {
        shape: vec![2, 4],
        data: gairl_trainer::formats::npz::NpyData::F32(vec![
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
            f32::NAN,
            0.0,
            0.0,
        ]),
    };
    let acts = gairl_trainer::formats::npz::NpyArray {
        shape: vec![1],
        data: gairl_trainer::formats::npz::NpyData::I64(vec![0]),
    };
    let lens = gairl_trainer::formats::npz::NpyArray {
        shape: vec![1],
        data: gairl_trainer::formats::npz::NpyData::I64(vec![1]),
    };
    gairl_trainer::formats::npz::write_npz(
        &d.join("nan.npz"),
        &[("obs", &nan_obs), ("acts", &acts), ("ep_lengths", &lens)],
    )
    .unwrap();
    std::fs::write(
        d.join("short.json"),
        demo_json("cartpole-v0", "[0,0,0,0,0,0,0]"),
    )
    .unwrap();
    std::fs::write(d.join("empty.json"), r#"{"format":"gairl-demos","version":1,"env":"cartpole-v0","obs_dim":4,"n_actions":2,"episodes":[]}"#).unwrap();
    std::fs::write(d.join("mc.json"), r#"{"format":"gairl-demos","version":1,"env":"mountaincar-v0","obs_dim":2,"n_actions":3,"episodes":[{"obs":[0,0,0,0],"actions":[0],"return":-1.0}]}"#).unwrap();
    // Names quoted from the file may hold a line break: the error stays on one line.
    std::fs::write(
        d.join("newline-key.json"),
        r#"{"format":"gairl-demos","x\ny":1}"#,
    )
    .unwrap();
    for (f, needles) in [
        (
            "newline-key.json",
            vec!["newline-key.json", "unknown field `x\\ny`"],
        ),
        ("nan.json", vec!["nan.json"]),
        ("inf.json", vec!["inf.json", "out of range"]),
        ("nan.npz", vec!["nan.npz", "not finite"]),
        ("short.json", vec!["short.json", "observation values"]),
        ("empty.json", vec!["empty.json", "no episodes"]),
        ("missing.json", vec!["missing.json", "cannot read"]),
    ] {
        refused(&["bc", "--demos", &p(f), "--out", o], &needles, &out);
        refused(&["train", "--demos", &p(f), "--out", o], &needles, &out);
    }
    // Observation size that does not fit the environment.
    refused(
        &[
            "train",
            "--demos",
            &p("mc.json"),
            "--env",
            "cartpole-v0",
            "--out",
            o,
        ],
        &["mc.json", "mountaincar-v0", "cartpole-v0"],
        &out,
    );

    // Unknown environment, bad values, bad config files.
    refused(
        &["expert", "--env", "pong", "--out", o],
        &["unknown environment 'pong'"],
        &out,
    );
    refused(
        &["expert", "--iterations", "0", "--out", o],
        &["iterations"],
        &out,
    );
    std::fs::write(d.join("bad.toml"), "batch_steps = \"many\"\n").unwrap();
    refused(
        &["expert", "--config", &p("bad.toml"), "--out", o],
        &["bad.toml", "batch_steps"],
        &out,
    );
    std::fs::write(d.join("typo.toml"), "iteratons = 3\n").unwrap();
    refused(
        &["expert", "--config", &p("typo.toml"), "--out", o],
        &["typo.toml", "iteratons"],
        &out,
    );
    std::fs::write(d.join("kl.toml"), "[policy.trpo]\nmax_kl = -1.0\n").unwrap();
    refused(
        &["expert", "--config", &p("kl.toml"), "--out", o],
        &["max_kl"],
        &out,
    );
    refused(
        &[
            "train",
            "--demos",
            &p("short.json"),
            "--window",
            "0",
            "--out",
            o,
        ],
        &["window"],
        &out,
    );
    refused(
        &["expert", "--resume", "--out", o],
        &["no checkpoint"],
        &out,
    );
    // Network sizes of `gairl bc` (a zero-unit layer panicked, a huge one aborted).
    let ok_demos = demo_json("cartpole-v0", "[0,0,0,0,0,0,0,0]");
    std::fs::write(d.join("ok.json"), ok_demos).unwrap();
    for hidden in ["[0, 3]", "[100000, 100000]"] {
        std::fs::write(d.join("bc.toml"), format!("[policy]\nhidden = {hidden}\n")).unwrap();
        refused(
            &[
                "bc",
                "--demos",
                &p("ok.json"),
                "--config",
                &p("bc.toml"),
                "--out",
                o,
            ],
            &["policy.hidden"],
            &out,
        );
    }
    std::fs::remove_dir_all(d).unwrap();
}

#[test]
fn every_command_has_help() {
    for cmd in [
        vec!["--help"],
        vec!["expert", "--help"],
        vec!["demos", "--help"],
        vec!["bc", "--help"],
        vec!["eval", "--help"],
        vec!["train", "--help"],
        vec!["export", "--help"],
        vec!["inspect", "--help"],
    ] {
        let (ok, out, _) = gairl(&cmd);
        assert!(ok && out.contains("Usage"), "{cmd:?}");
    }
}

#[test]
fn expert_demos_bc_eval_export_end_to_end() {
    let d = tmp("e2e");
    let s = |p: &str| d.join(p).to_str().unwrap().to_string();
    let (ok, out, err) = gairl(&[
        "expert",
        "--iterations",
        "3",
        "--batch-steps",
        "500",
        "--eval-episodes",
        "2",
        "--out",
        &s("exp"),
    ]);
    assert!(ok, "{err}");
    assert!(out.contains("mean return"));
    for f in [
        "policy.gairl",
        "log.csv",
        "log.jsonl",
        "curve.svg",
        "summary.json",
        "config.toml",
        "checkpoint.json",
    ] {
        assert!(d.join("exp").join(f).exists(), "missing {f}");
    }
    let csv = std::fs::read_to_string(d.join("exp/log.csv")).unwrap();
    assert_eq!(csv.lines().count(), 4, "header + 3 iterations");
    let (ok, _, err) = gairl(&[
        "demos",
        "--model",
        &s("exp/policy.gairl"),
        "--episodes",
        "3",
        "--out",
        &s("demos.npz"),
    ]);
    assert!(ok, "{err}");
    let (ok, _, err) = gairl(&[
        "demos",
        "--from",
        &s("demos.npz"),
        "--out",
        &s("demos.json"),
    ]);
    assert!(ok, "{err}");
    let (ok, out, err) = gairl(&[
        "bc",
        "--demos",
        &s("demos.json"),
        "--steps",
        "50",
        "--eval-episodes",
        "2",
        "--out",
        &s("bc"),
    ]);
    assert!(ok, "{err}");
    assert!(out.contains("train accuracy"));
    let (ok, out, err) = gairl(&[
        "eval",
        "--model",
        &s("bc/policy.gairl"),
        "--episodes",
        "3",
        "--json",
    ]);
    assert!(ok, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["returns"].as_array().unwrap().len(), 3);
    let (ok, _, err) = gairl(&[
        "export",
        "--model",
        &s("exp/policy.gairl"),
        "--c-header",
        &s("m.h"),
        "--rust",
        &s("m.rs"),
    ]);
    assert!(ok, "{err}");
    let h = std::fs::read_to_string(d.join("m.h")).unwrap();
    assert!(h.contains("static const uint8_t GAIRL_MODEL["));
    let (ok, out, _) = gairl(&["inspect", &s("exp/policy.gairl")]);
    assert!(ok && out.contains("policy: 4 -> 100 -> 100 -> 2"), "{out}");
    std::fs::remove_dir_all(d).unwrap();
}

#[test]
fn a_closed_stdout_ends_the_command_quietly() {
    // `gairl experiment ... --plan | head`: thousands of lines into a pipe nobody reads.
    let out = tmp("pipe");
    let mut child = Command::new(env!("CARGO_BIN_EXE_gairl"))
        .args(["experiment", "table1", "--plan", "--seeds", "3000", "--out"])
        .arg(&out)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let r = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(141), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    let _ = std::fs::remove_dir_all(out);
}

#[test]
fn expert_defaults_follow_the_environment() {
    // MountainCar's expert gets its own recipe (an entropy bonus, longer runs) under any
    // flags and file keys laid over it; CartPole keeps the plain defaults.
    let d = tmp("expert-defaults");
    let resolved = |name: &str, args: &[&str]| -> toml::Table {
        let out = d.join(name);
        let mut all = vec!["--threads", "1", "expert", "--eval-episodes", "1"];
        all.extend_from_slice(args);
        all.extend_from_slice(&["--out", out.to_str().unwrap()]);
        let (ok, _, err) = gairl(&all);
        assert!(ok, "{args:?}: {err}");
        toml::from_str(&std::fs::read_to_string(out.join("config.toml")).unwrap()).unwrap()
    };
    let entropy = |t: &toml::Table| t["policy"]["trpo"]["entropy_coef"].as_float().unwrap();
    let short = ["--iterations", "1", "--batch-steps", "200"];

    let mut args = vec!["--env", "mountaincar-v0"];
    args.extend_from_slice(&short);
    let flags = resolved("flags", &args);
    assert_eq!(entropy(&flags), 0.01);
    assert_eq!(flags["iterations"].as_integer(), Some(1));

    let file = d.join("mc.toml");
    std::fs::write(
        &file,
        "env = \"mountaincar-v0\"\niterations = 1\n[policy.trpo]\nmax_kl = 0.02\n",
    )
    .unwrap();
    let f = file.to_str().unwrap();
    let from_file = resolved("file", &["--config", f, "--batch-steps", "200"]);
    assert_eq!(entropy(&from_file), 0.01);
    assert_eq!(from_file["policy"]["trpo"]["max_kl"].as_float(), Some(0.02));
    assert_eq!(from_file["iterations"].as_integer(), Some(1));

    let mut args = vec!["--config", f, "--entropy-coef", "0"];
    args.extend_from_slice(&short);
    assert_eq!(entropy(&resolved("flag-wins", &args)), 0.0);

    let mut args = vec!["--config", f, "--env", "cartpole-v0"];
    args.extend_from_slice(&short);
    let cartpole = resolved("cartpole", &args);
    assert_eq!(entropy(&cartpole), 0.0);
    assert_eq!(cartpole["env"].as_str(), Some("cartpole-v0"));
    assert_eq!(cartpole["policy"]["trpo"]["max_kl"].as_float(), Some(0.02));
}

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../fixtures")
        .join(name)
}

#[test]
fn no_command_writes_over_its_input_or_one_output_over_another() {
    let d = tmp("clobber");
    let m = d.join("m.gairl");
    std::fs::copy(fixture("cartpole-v0-expert.gairl"), &m).unwrap();
    let original = std::fs::read(&m).unwrap();
    let ms = m.to_str().unwrap();
    let same = d.join("sub/../m.gairl");
    let (ok, _, err) = gairl(&["export", "--model", ms, "--c-header", ms]);
    assert!(
        !ok && err.contains("--c-header") && err.contains("--model"),
        "{err}"
    );
    std::fs::create_dir_all(d.join("sub")).unwrap();
    let (ok, _, err) = gairl(&["demos", "--model", ms, "--out", same.to_str().unwrap()]);
    assert!(
        !ok && err.contains("--out") && err.contains("--model"),
        "{err}"
    );
    std::fs::hard_link(&m, d.join("link.gairl")).unwrap();
    let (ok, _, err) = gairl(&[
        "demos",
        "--from",
        d.join("link.gairl").to_str().unwrap(),
        "--out",
        ms,
    ]);
    assert!(!ok && err.contains("--from"), "{err}");
    assert_eq!(
        std::fs::read(&m).unwrap(),
        original,
        "the model was damaged"
    );
    let h = d.join("m.h");
    let hs = h.to_str().unwrap();
    refused(
        &["export", "--model", ms, "--c-header", hs, "--rust", hs],
        &["m.h", "--rust", "--c-header"],
        &h,
    );
    // The demonstrations of bc and train are not files of their run folder.
    let out = d.join("run");
    std::fs::create_dir_all(&out).unwrap();
    let demos = out.join("config.toml");
    let (ok, _, err) = gairl(&[
        "demos",
        "--model",
        ms,
        "--episodes",
        "1",
        "--out",
        d.join("demos.json").to_str().unwrap(),
    ]);
    assert!(ok, "{err}");
    std::fs::copy(d.join("demos.json"), &demos).unwrap();
    for cmd in ["bc", "train"] {
        let (ok, _, err) = gairl(&[
            cmd,
            "--demos",
            demos.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(!ok && err.contains("--demos"), "{cmd}: {err}");
    }
    std::fs::remove_dir_all(d).unwrap();
}

#[test]
fn bc_refuses_to_overwrite_a_run() {
    let d = tmp("bc-twice");
    let demos = d.join("demos.json");
    let (ok, _, err) = gairl(&[
        "demos",
        "--model",
        fixture("cartpole-v0-expert.gairl").to_str().unwrap(),
        "--episodes",
        "2",
        "--out",
        demos.to_str().unwrap(),
    ]);
    assert!(ok, "{err}");
    let out = d.join("bc");
    let bc = |seed: &str| {
        gairl(&[
            "bc",
            "--demos",
            demos.to_str().unwrap(),
            "--steps",
            "5",
            "--eval-episodes",
            "1",
            "--seed",
            seed,
            "--out",
            out.to_str().unwrap(),
        ])
    };
    let (ok, _, err) = bc("1");
    assert!(ok, "{err}");
    let first = std::fs::read(out.join("policy.gairl")).unwrap();
    let (ok, _, err) = bc("2");
    assert!(!ok && err.contains("already holds a run"), "{err}");
    assert_eq!(std::fs::read(out.join("policy.gairl")).unwrap(), first);
    std::fs::remove_dir_all(d).unwrap();
}

#[test]
fn a_run_folder_in_use_is_refused_and_a_killed_run_leaves_it_usable() {
    let d = tmp("lock");
    let out = d.join("run");
    let o = out.to_str().unwrap();
    // Another process holding the folder: here, this test.
    std::fs::create_dir_all(&out).unwrap();
    let held = std::fs::File::create(out.join(".lock")).unwrap();
    held.try_lock().unwrap();
    let short = [
        "--iterations",
        "2",
        "--batch-steps",
        "100",
        "--eval-episodes",
        "1",
    ];
    let mut args = vec!["expert", "--seed", "2"];
    args.extend_from_slice(&short);
    args.extend_from_slice(&["--out", o]);
    let (ok, _, err) = gairl(&args);
    assert!(
        !ok && err.contains("another gairl run") && err.contains(o),
        "{err}"
    );
    assert!(
        !out.join("config.toml").exists(),
        "the refused run wrote into the folder"
    );
    drop(held);

    // A run killed mid-write: its lock dies with it and its temporaries are cleaned.
    let mut child = Command::new(env!("CARGO_BIN_EXE_gairl"))
        .args([
            "expert",
            "--iterations",
            "100000",
            "--batch-steps",
            "100",
            "--out",
            o,
        ])
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    while !out.join(CHECKPOINT).exists() {
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    let stale = out.join(".checkpoint.json.tmp-4000000");
    std::fs::write(&stale, b"half a checkpoint").unwrap();
    // Resuming with other settings is refused, but for that reason, not the dead lock;
    // the folder was locked and cleaned first.
    // (`--iterations` alone would continue it: see `--resume`.)
    let (ok, _, err) = gairl(&["expert", "--seed", "7", "--resume", "--out", o]);
    assert!(!ok && err.contains("different configuration"), "{err}");
    assert!(!stale.exists(), "stale temporary left behind");
    std::fs::remove_dir_all(d).unwrap();
}

const CHECKPOINT: &str = "checkpoint.json";

#[test]
fn eval_and_demos_share_one_rule_for_the_environment() {
    // A CartPole-v0 policy may act in v1 (same dynamics, longer time limit) in both
    // commands, and in MountainCar in neither.
    let d = tmp("env-rule");
    let m = fixture("cartpole-v0-expert.gairl");
    let m = m.to_str().unwrap();
    let out = d.join("v1.json");
    let (ok, _, err) = gairl(&[
        "demos",
        "--model",
        m,
        "--env",
        "cartpole-v1",
        "--episodes",
        "1",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(ok, "{err}");
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    assert_eq!(v["env"], "cartpole-v1");
    let (ok, _, err) = gairl(&[
        "eval",
        "--model",
        m,
        "--env",
        "cartpole-v1",
        "--episodes",
        "1",
    ]);
    assert!(ok, "{err}");
    let mc = d.join("mc.json");
    let refusal = [m, "cartpole-v0", "cannot act in mountaincar-v0"];
    refused(
        &[
            "eval",
            "--model",
            m,
            "--env",
            "mountaincar-v0",
            "--episodes",
            "1",
        ],
        &refusal,
        &mc,
    );
    refused(
        &[
            "demos",
            "--model",
            m,
            "--env",
            "mountaincar-v0",
            "--out",
            mc.to_str().unwrap(),
        ],
        &refusal,
        &mc,
    );
    std::fs::remove_dir_all(d).unwrap();
}

/// Starts `gairl expert` into `out` with `batch_steps` per iteration, once its Ctrl-C
/// handler is in place (it is installed before config.toml is written).
fn start_expert(out: &Path, batch_steps: &str) -> std::process::Child {
    let child = Command::new(env!("CARGO_BIN_EXE_gairl"))
        .args([
            "--threads",
            "1",
            "expert",
            "--iterations",
            "100000",
            "--batch-steps",
            batch_steps,
        ])
        .arg("--out")
        .arg(out)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let mut child = child;
    while !out.join("config.toml").exists() {
        // A run refused at the start would leave this loop waiting for ever.
        if let Some(status) = child.try_wait().unwrap() {
            let mut err = String::new();
            let _ = std::io::Read::read_to_string(child.stderr.as_mut().unwrap(), &mut err);
            panic!("gairl expert exited ({status}) before starting: {err}");
        }
        std::thread::sleep(std::time::Duration::from_millis(10));
    }
    child
}

fn ctrl_c(child: &std::process::Child) {
    let ok = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap()
        .success();
    assert!(ok, "kill -INT failed");
}

#[test]
fn ctrl_c_is_acknowledged_and_a_second_one_stops_at_once() {
    let d = tmp("ctrl-c");
    // Once: one line says what happens, the iteration ends, the checkpoint is saved, and
    // the error line starts a line of its own.
    let child = start_expert(&d.join("once"), "200");
    ctrl_c(&child);
    let r = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(1), "{err}");
    let lines: Vec<&str> = err.lines().collect();
    assert_eq!(lines.len(), 2, "{err:?}");
    assert_eq!(
        lines[0],
        "stopping after this iteration; Ctrl-C again to stop now"
    );
    assert!(
        lines[1].starts_with("error: interrupted after iteration"),
        "{err:?}"
    );
    assert!(d.join("once").join("checkpoint.json").exists());

    // Twice, in the middle of a long iteration: exit 130 at once.
    // (500,000 steps: a long iteration, within the batch memory budget.)
    let child = start_expert(&d.join("twice"), "500000");
    ctrl_c(&child);
    std::thread::sleep(std::time::Duration::from_millis(200));
    ctrl_c(&child);
    let t = std::time::Instant::now();
    let r = child.wait_with_output().unwrap();
    assert_eq!(r.status.code(), Some(130));
    assert!(
        t.elapsed().as_secs() < 5,
        "the second Ctrl-C did not stop the run"
    );
    std::fs::remove_dir_all(d).unwrap();
}

/// Records `episodes` demonstrations of the CartPole fixture expert with `seed` into `out`.
fn record_demos(out: &Path, episodes: &str, seed: &str) {
    let m = fixture("cartpole-v0-expert.gairl");
    let (ok, _, err) = gairl(&[
        "demos",
        "--model",
        m.to_str().unwrap(),
        "--episodes",
        episodes,
        "--seed",
        seed,
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(ok, "{err}");
}

const SHORT_TRAIN: [&str; 8] = [
    "--iterations",
    "2",
    "--batch-steps",
    "100",
    "--n-demos",
    "2",
    "--seed",
    "3",
];

#[test]
fn resume_refuses_other_demonstrations() {
    let d = tmp("resume-demos");
    let demos = d.join("demos.json");
    record_demos(&demos, "2", "0");
    let out = d.join("run");
    let train = |extra: &[&str]| {
        let mut args = vec!["train", "--demos", demos.to_str().unwrap()];
        args.extend_from_slice(&SHORT_TRAIN);
        args.extend_from_slice(&["--out", out.to_str().unwrap()]);
        args.extend_from_slice(extra);
        gairl(&args)
    };
    let (ok, _, err) = train(&[]);
    assert!(ok, "{err}");
    let config = std::fs::read_to_string(out.join("config.toml")).unwrap();
    assert!(
        config.starts_with("# demonstrations: 2 episodes of cartpole-v0, content fnv1a-64 0x"),
        "{config}"
    );
    assert!(
        config
            .lines()
            .next()
            .unwrap()
            .contains(demos.to_str().unwrap()),
        "{config}"
    );
    // The same demonstrations as .npz are the same content: accepted.
    let npz = d.join("demos.npz");
    let (ok, _, err) = gairl(&[
        "demos",
        "--from",
        demos.to_str().unwrap(),
        "--out",
        npz.to_str().unwrap(),
    ]);
    assert!(ok, "{err}");
    let (ok, _, err) = train(&["--resume"]);
    assert!(ok, "{err}");
    // Other episodes under the same name: refused, as a plain resume and as a continuation
    // to more iterations, and the refusal leaves the run's files as they were.
    record_demos(&demos, "2", "1");
    let files = [
        "config.toml",
        "summary.json",
        "checkpoint.json",
        "model.gairl",
    ];
    let read = || files.map(|f| std::fs::read(out.join(f)).unwrap());
    let before = read();
    let (ok, _, err) = train(&["--resume"]);
    assert!(!ok && err.contains("demonstrations changed"), "{err}");
    let mut longer = vec!["train", "--demos", demos.to_str().unwrap()];
    longer.extend_from_slice(&SHORT_TRAIN);
    longer[4] = "4"; // the value of SHORT_TRAIN's --iterations
    longer.extend_from_slice(&["--out", out.to_str().unwrap(), "--resume"]);
    let (ok, _, err) = gairl(&longer);
    assert!(!ok && err.contains("demonstrations changed"), "{err}");
    assert!(before == read(), "a refused resume changed the run's files");
    std::fs::remove_dir_all(d).unwrap();
}

#[test]
fn resume_refuses_a_damaged_checkpoint() {
    let d = tmp("resume-damaged");
    let demos = d.join("demos.json");
    record_demos(&demos, "2", "0");
    let out = d.join("run");
    let o = out.to_str().unwrap();
    let mut args = vec!["train", "--demos", demos.to_str().unwrap()];
    args.extend_from_slice(&SHORT_TRAIN);
    args.extend_from_slice(&["--out", o]);
    let (ok, _, err) = gairl(&args);
    assert!(ok, "{err}");
    let ckpt = out.join("checkpoint.json");
    let good: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&ckpt).unwrap()).unwrap();
    args.push("--resume");
    let (ok, _, err) = gairl(&args);
    assert!(ok, "the undamaged checkpoint resumes: {err}");
    type Damage = fn(&mut serde_json::Value);
    let damages: [(&str, Damage, &str); 6] = [
        (
            "policy params",
            |c| {
                c["state"]["policy"]["params"]
                    .as_array_mut()
                    .unwrap()
                    .truncate(10)
            },
            "policy holds 10 parameters",
        ),
        (
            "reward params",
            |c| {
                c["state"]["reward"]["params"]
                    .as_array_mut()
                    .unwrap()
                    .truncate(10)
            },
            "reward model holds 10 parameters",
        ),
        (
            "adam",
            |c| {
                c["state"]["reward"]["adam"]["v"]
                    .as_array_mut()
                    .unwrap()
                    .truncate(3)
            },
            "Adam moments",
        ),
        (
            "baseline",
            |c| {
                c["state"]["policy"]["baseline"]["coeffs"]
                    .as_array_mut()
                    .unwrap()
                    .truncate(3)
            },
            "linear baseline holds 3",
        ),
        (
            "log",
            |c| c["state"]["log"].as_array_mut().unwrap().truncate(1),
            "1 log rows after 2 iterations",
        ),
        (
            "iteration",
            |c| c["iteration"] = 9.into(),
            "past the run's 2 iterations",
        ),
    ];
    for (what, damage, needle) in damages {
        let mut c = good.clone();
        damage(&mut c);
        std::fs::write(&ckpt, serde_json::to_string(&c).unwrap()).unwrap();
        let (ok, _, err) = gairl(&args);
        assert!(!ok, "{what}: resumed");
        assert!(
            err.contains("checkpoint.json") && err.contains(needle),
            "{what}: {err}"
        );
        assert_eq!(err.lines().count(), 1, "{err}");
    }

    // The expert's checkpoint too, and its best iterate.
    let e = d.join("expert");
    let mut args = vec![
        "expert",
        "--iterations",
        "2",
        "--batch-steps",
        "100",
        "--eval-episodes",
        "1",
    ];
    args.extend_from_slice(&["--out", e.to_str().unwrap()]);
    let (ok, _, err) = gairl(&args);
    assert!(ok, "{err}");
    args.push("--resume");
    let ckpt = e.join("checkpoint.json");
    let good: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&ckpt).unwrap()).unwrap();
    let damages: [(&str, Damage, &str); 2] = [
        (
            "params",
            |c| {
                c["state"]["learner"]["params"]
                    .as_array_mut()
                    .unwrap()
                    .truncate(10)
            },
            "policy holds 10 parameters",
        ),
        (
            "best",
            |c| c["state"]["best"][2].as_array_mut().unwrap().truncate(10),
            "best iterate",
        ),
    ];
    for (what, damage, needle) in damages {
        let mut c = good.clone();
        damage(&mut c);
        std::fs::write(&ckpt, serde_json::to_string(&c).unwrap()).unwrap();
        let (ok, _, err) = gairl(&args);
        assert!(!ok && err.contains(needle), "expert {what}: {err}");
    }
    std::fs::remove_dir_all(d).unwrap();
}

#[test]
fn messages_name_the_file_and_speak_toml() {
    let d = tmp("messages");
    let out = d.join("out");
    let o = out.to_str().unwrap();
    let p = |name: &str| d.join(name).to_str().unwrap().to_string();
    let demos = d.join("demos.json");
    record_demos(&demos, "1", "0");
    let ds = demos.to_str().unwrap();

    // A bad value from a file names the file; the same value from a flag does not.
    std::fs::write(d.join("zero.toml"), "iterations = 0\n").unwrap();
    std::fs::write(d.join("ok.toml"), "iterations = 3\n").unwrap();
    refused(
        &["expert", "--config", &p("zero.toml"), "--out", o],
        &["zero.toml", "iterations"],
        &out,
    );
    refused(
        &[
            "train",
            "--config",
            &p("zero.toml"),
            "--demos",
            ds,
            "--out",
            o,
        ],
        &["zero.toml", "iterations"],
        &out,
    );
    std::fs::write(d.join("bc.toml"), "steps = 0\n").unwrap();
    refused(
        &["bc", "--config", &p("bc.toml"), "--demos", ds, "--out", o],
        &["bc.toml", "steps"],
        &out,
    );
    let (ok, _, err) = gairl(&[
        "expert",
        "--config",
        &p("ok.toml"),
        "--iterations",
        "0",
        "--out",
        o,
    ]);
    assert!(
        !ok && err.contains("iterations") && !err.contains("ok.toml"),
        "{err}"
    );

    // [policy.value] problems in TOML's words, not a Rust struct dump.
    std::fs::write(d.join("value.toml"), "[policy.value]\nhidden = 0\n").unwrap();
    refused(
        &["expert", "--config", &p("value.toml"), "--out", o],
        &["value.toml", "policy.value.hidden", "got 0"],
        &out,
    );
    std::fs::write(d.join("table.toml"), "[policy]\nvalue = 3\n").unwrap();
    refused(
        &["expert", "--config", &p("table.toml"), "--out", o],
        &["table.toml", "expected a table"],
        &out,
    );
    for f in ["value.toml", "table.toml"] {
        let (_, _, err) = gairl(&["expert", "--config", &p(f), "--out", o]);
        assert!(!err.contains("ValueConfig"), "{err}");
    }

    // A broken .npz is named once.
    std::fs::write(d.join("broken.npz"), b"not a zip").unwrap();
    let (ok, _, err) = gairl(&["train", "--demos", &p("broken.npz"), "--out", o]);
    assert!(!ok && err.matches("broken.npz").count() == 1, "{err}");

    // Symbols that do not compile in C or Rust.
    let m = fixture("cartpole-v0-expert.gairl");
    let h = d.join("m.h");
    for name in [
        "fn", "int", "static", "self", "_", "while", "__x", "_Bool", "9lives", "a-b", "",
    ] {
        refused(
            &[
                "export",
                "--model",
                m.to_str().unwrap(),
                "--c-header",
                h.to_str().unwrap(),
                "--name",
                name,
            ],
            &["--name"],
            &h,
        );
    }
    let (ok, _, err) = gairl(&[
        "export",
        "--model",
        m.to_str().unwrap(),
        "--c-header",
        h.to_str().unwrap(),
        "--name",
        "_model_2",
    ]);
    assert!(ok, "{err}");
    std::fs::remove_dir_all(d).unwrap();
}

#[test]
fn a_damaged_checkpoint_is_refused_on_resume() {
    // A checkpoint whose policy lost a parameter (as a hand edit or a bad disk might leave
    // it) used to be trusted: the resumed run trained on it, and wrote a model or failed
    // only at the end.
    let d = tmp("damaged-checkpoint");
    let out = d.join("run");
    let o = out.to_str().unwrap();
    let expert = |resume: bool| {
        let mut args = vec!["--threads", "1", "expert", "--iterations", "2"];
        args.extend_from_slice(&["--batch-steps", "50", "--eval-episodes", "1", "--out", o]);
        if resume {
            args.push("--resume");
        }
        gairl(&args)
    };
    let (ok, _, err) = expert(false);
    assert!(ok, "{err}");
    // Back to after iteration 1, one parameter short.
    let ckpt = out.join("checkpoint.json");
    let mut c: serde_json::Value = serde_json::from_slice(&std::fs::read(&ckpt).unwrap()).unwrap();
    c["iteration"] = 1.into();
    c["state"]["log"].as_array_mut().unwrap().pop();
    let params = &mut c["state"]["learner"]["params"];
    params.as_array_mut().unwrap().pop();
    let damaged = serde_json::to_vec_pretty(&c).unwrap();
    std::fs::write(&ckpt, &damaged).unwrap();
    let policy = std::fs::read(out.join("policy.gairl")).unwrap();

    let (ok, _, err) = expert(true);
    assert!(!ok);
    let lines: Vec<&str> = err.lines().filter(|l| !l.trim().is_empty()).collect();
    assert_eq!(lines.len(), 1, "{err}");
    for needle in ["checkpoint.json", "damaged checkpoint", "parameters"] {
        assert!(lines[0].contains(needle), "{needle}: {err}");
    }
    assert_eq!(std::fs::read(&ckpt).unwrap(), damaged);
    assert_eq!(std::fs::read(out.join("policy.gairl")).unwrap(), policy);
    std::fs::remove_dir_all(d).unwrap();
}

#[test]
fn inspect_reads_int8_files_and_names_their_damage() {
    let fixture = Path::new(env!("CARGO_MANIFEST_DIR")).join("../fixtures/int8/gairl-n4.gairl");
    let (ok, out, err) = gairl(&["inspect", fixture.to_str().unwrap()]);
    assert!(ok, "{err}");
    assert!(out.contains("format version 2 (int8 weights)"), "{out}");
    assert!(out.contains("policy: 4 -> 100 -> 100 -> 2"), "{out}");
    assert!(out.contains("reward: 1 option(s)"), "{out}");
    // One flipped payload byte: the int8 loader's checksum error, not "version 2 unsupported".
    let d = tmp("inspect-int8");
    let mut bytes = std::fs::read(&fixture).unwrap();
    *bytes.last_mut().unwrap() ^= 1;
    let bad = d.join("bad.gairl");
    std::fs::write(&bad, bytes).unwrap();
    let (ok, _, err) = gairl(&["inspect", bad.to_str().unwrap()]);
    assert!(
        !ok && err.contains("checksum") && err.contains("bad.gairl"),
        "{err}"
    );
    std::fs::remove_dir_all(d).unwrap();
}
