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
