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
    let nan_obs = gairl_trainer::npz::NpyArray {
        shape: vec![2, 4],
        data: gairl_trainer::npz::NpyData::F32(vec![0.0, 0.0, 0.0, 0.0, 0.0, f32::NAN, 0.0, 0.0]),
    };
    let acts = gairl_trainer::npz::NpyArray {
        shape: vec![1],
        data: gairl_trainer::npz::NpyData::I64(vec![0]),
    };
    let lens = gairl_trainer::npz::NpyArray {
        shape: vec![1],
        data: gairl_trainer::npz::NpyData::I64(vec![1]),
    };
    gairl_trainer::npz::write_npz(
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
        &["mountaincar-v0", "cartpole-v0"],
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
