//! Acrobot-v1 through the `gairl` binary: its recipe, a version-3 model file, and the
//! errors of a model used for another environment.

use std::path::PathBuf;
use std::process::Command;

fn gairl(args: &[&str]) -> (bool, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_gairl"))
        .args(args)
        .output()
        .expect("run gairl");
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn tmp(name: &str) -> PathBuf {
    let p = std::env::temp_dir().join(format!("gairl-acrobot-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&p);
    std::fs::create_dir_all(&p).unwrap();
    p
}

#[test]
fn acrobot_expert_demos_train_and_wrong_environment_errors() {
    let d = tmp("run");
    let p = |name: &str| d.join(name).to_str().unwrap().to_string();
    let (ok, err) = gairl(&[
        "--threads",
        "1",
        "expert",
        "--env",
        "Acrobot-v1",
        "--iterations",
        "1",
        "--batch-steps",
        "600",
        "--eval-episodes",
        "1",
        "--out",
        &p("expert"),
    ]);
    assert!(ok, "{err}");
    // Acrobot's recipe, under the spelling the flag gave.
    let config: toml::Table =
        toml::from_str(&std::fs::read_to_string(d.join("expert/config.toml")).unwrap()).unwrap();
    assert_eq!(config["env"].as_str(), Some("Acrobot-v1"));
    let defaults =
        gairl_trainer::rl::expert::ExpertConfig::for_env(gairl_core::env::EnvId::AcrobotV1);
    assert_eq!((defaults.iterations, defaults.batch_steps), (200, 5000));

    // The policy file is format version 3 and names Acrobot-v1.
    let bytes = std::fs::read(d.join("expert/policy.gairl")).unwrap();
    assert_eq!(
        u16::from_le_bytes([bytes[8], bytes[9]]),
        gairl_runtime::VERSION_ENV
    );
    let model = gairl_runtime::load(&bytes).unwrap();
    assert_eq!(model.env_id(), Some(gairl_core::env::EnvId::AcrobotV1));

    let policy = p("expert/policy.gairl");
    let (ok, err) = gairl(&[
        "--threads",
        "1",
        "demos",
        "--model",
        &policy,
        "--episodes",
        "20",
        "--out",
        &p("demos.json"),
    ]);
    assert!(ok, "{err}");
    let (ok, err) = gairl(&[
        "--threads",
        "1",
        "train",
        "--env",
        "acrobot-v1",
        "--algo",
        "gairl",
        "--demos",
        &p("demos.json"),
        "--iterations",
        "1",
        "--batch-steps",
        "600",
        "--out",
        &p("gairl"),
    ]);
    assert!(ok, "{err}");
    let trained = std::fs::read(d.join("gairl/model.gairl")).unwrap();
    assert_eq!(
        u16::from_le_bytes([trained[8], trained[9]]),
        gairl_runtime::VERSION_ENV
    );

    // Another environment's model or demonstrations: one clear line, nothing written.
    let refused = |args: &[&str], needles: &[&str], out: &str| {
        let (ok, err) = gairl(args);
        assert!(!ok, "{args:?} succeeded");
        for n in needles {
            assert!(err.contains(n), "{args:?}: {err}");
        }
        assert!(!std::path::Path::new(out).exists(), "{args:?} wrote {out}");
    };
    refused(
        &[
            "demos",
            "--model",
            &policy,
            "--env",
            "cartpole-v1",
            "--out",
            &p("x.json"),
        ],
        &["acrobot-v1", "cannot act in cartpole-v1"],
        &p("x.json"),
    );
    refused(
        &[
            "train",
            "--env",
            "mountaincar-v0",
            "--demos",
            &p("demos.json"),
            "--out",
            &p("y"),
        ],
        &["acrobot-v1", "mountaincar-v0"],
        &p("y"),
    );
    refused(
        &[
            "quantize",
            "--model",
            &p("gairl/model.gairl"),
            "--demos",
            &p("demos.json"),
            "--out",
            &p("q.gairl"),
        ],
        &["int8", "acrobot-v1"],
        &p("q.gairl"),
    );
}
