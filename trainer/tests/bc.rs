//! Behavioural cloning from 20 demonstrations of the fixture expert solves CartPole-v0.

use gairl_core::env::EnvId;
use gairl_trainer::bc::{self, BcConfig, BcLoss};
use gairl_trainer::data::{demos, eval};
use gairl_trainer::formats::model;

#[test]
fn bc_from_20_expert_demos_reaches_200() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../fixtures/cartpole-v0-expert.gairl");
    let (_, p) = model::load_policy(&path, Some(EnvId::CartPoleV0)).unwrap();
    let d = demos::record(
        EnvId::CartPoleV0,
        &p.shape,
        &p.weights,
        20,
        5,
        false,
        "fixture expert".into(),
    )
    .unwrap();
    let (expert_mean, _) = d.return_stats();
    assert_eq!(expert_mean, 200.0, "the fixture expert should be solved");
    for loss in [BcLoss::CrossEntropy, BcLoss::MseOneHot] {
        let r = bc::train(
            &d,
            &BcConfig {
                loss,
                ..BcConfig::default()
            },
        )
        .unwrap();
        let ev = eval::evaluate(EnvId::CartPoleV0, &r.shape, &r.params, 20, 1, true).unwrap();
        // The expert samples its actions, so even a perfect clone agrees with ~70% of them.
        assert!(
            r.train_accuracy > 0.6,
            "{loss:?}: accuracy {}",
            r.train_accuracy
        );
        println!("{loss:?}: train accuracy {:.3}, {ev}", r.train_accuracy);
        if loss == BcLoss::CrossEntropy {
            assert_eq!(ev.mean, 200.0, "{loss:?}: {ev}");
        }
    }
}

/// A Gaussian teacher (random mean network, `log_std` -1) demonstrates Pendulum-v1 with
/// sampled actions; the clone's mean must come close to the teacher's actions and its spread
/// to the teacher's (the likelihood's optimum).
#[test]
fn bc_clones_a_gaussian_teacher_on_pendulum() {
    use gairl_trainer::rl::pg::{PolicyConfig, PolicyLearner};
    use gairl_trainer::rng::{Purpose, Streams};
    let env = EnvId::PendulumV1;
    let policy = PolicyConfig {
        hidden: [16, 16],
        init_log_std: Some(-1.0),
        ..PolicyConfig::default()
    };
    let teacher = PolicyLearner::new(env, policy, &mut Streams::new(3).get(Purpose::Init, 0, 0));
    let g = teacher.gaussian.unwrap();
    let d =
        demos::record_gaussian(env, &g, &teacher.params, 5, 2, false, "teacher".into()).unwrap();
    let cfg = |steps| BcConfig {
        steps,
        policy: PolicyConfig {
            init_log_std: None,
            ..policy
        },
        adam: gairl_trainer::rl::adam::AdamConfig {
            lr: 3e-3,
            ..Default::default()
        },
        ..BcConfig::default()
    };
    let untrained = bc::train_gaussian(&d, &cfg(1)).unwrap();
    let r = bc::train_gaussian(&d, &cfg(3000)).unwrap();
    let log_std = r.params[r.params.len() - 1];
    assert!(
        r.train_mse < 0.5 * untrained.train_mse,
        "mse {} -> {}",
        untrained.train_mse,
        r.train_mse
    );
    assert!((log_std + 1.0).abs() < 0.25, "log_std {log_std}");
    let first = r.curve.first().unwrap().1;
    let last = r.curve.last().unwrap().1;
    assert!(last < first, "nll {first} -> {last}");
    // Deterministic, and discrete demonstrations are refused by name.
    assert_eq!(bc::train_gaussian(&d, &cfg(3000)).unwrap().params, r.params);
    let err = bc::train(&d, &cfg(10)).unwrap_err().to_string();
    assert!(err.contains("train_gaussian"), "{err}");
}
