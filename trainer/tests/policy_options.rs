//! Policy options in an OptionGan run (`docs/policy-options.md`): the rollout records the
//! head the gate picked at every step, a run gives the same bits on one and two threads
//! and when resumed, the config refuses the methods without a top-1 gate, and a run
//! without policy options writes the same config as before.

use gairl_core::env::EnvId;
use gairl_core::window::path_window;
use gairl_trainer::adversarial::schedule::Schedule;
use gairl_trainer::adversarial::{self, Algo, PolicyOptions, TrainConfig, TrainState};
use gairl_trainer::data::demos::{self, Demos};
use gairl_trainer::data::rollout::{self, Actor};
use gairl_trainer::formats::model;
use gairl_trainer::par;
use gairl_trainer::rng::{Purpose, Streams};
use gairl_trainer::run::Checkpoint;
use std::path::{Path, PathBuf};

fn tmp(name: &str) -> PathBuf {
    let p = std::env::temp_dir().join(format!("gairl-popt-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&p);
    p
}

/// Demonstrations of the committed fixture expert.
fn expert_demos() -> Demos {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../fixtures/cartpole-v0-expert.gairl");
    let (_, p) = model::load_policy(&path, Some(EnvId::CartPoleV0)).unwrap();
    demos::record(
        EnvId::CartPoleV0,
        &p.shape,
        &p.weights,
        20,
        1,
        false,
        "fixture expert".into(),
    )
    .unwrap()
}

fn small(layout: Option<PolicyOptions>) -> TrainConfig {
    TrainConfig {
        algo: Algo::Optiongan,
        iterations: 3,
        batch_steps: 800,
        n_demos: 10,
        window: 2,
        options: 3,
        schedule: Schedule::Fixed {
            epochs: 3,
            every: 1,
        },
        eval_episodes: 2,
        policy_options: layout,
        ..TrainConfig::default()
    }
}

fn state(dir: &Path) -> TrainState {
    let c: Checkpoint<TrainConfig, TrainState> =
        gairl_trainer::formats::fsio::read_json(&dir.join("checkpoint.json")).unwrap();
    c.state
}

fn bits(v: &[f32]) -> Vec<u32> {
    v.iter().map(|x| x.to_bits()).collect()
}

#[test]
fn runs_are_deterministic_resumable_and_record_the_gates_heads() {
    let d = expert_demos();
    for layout in [PolicyOptions::Separate, PolicyOptions::Shared] {
        let c = small(Some(layout));
        let name = format!("{layout:?}");
        let (a, b, r) = (
            tmp(&(name.clone() + "a")),
            tmp(&(name.clone() + "b")),
            tmp(&name),
        );
        let s = par::with_threads(1, || adversarial::run(&a, &c, &d, false)).unwrap();
        let s2 = par::with_threads(2, || adversarial::run(&b, &c, &d, false)).unwrap();
        assert!(adversarial::run_until(&r, &c, &d, false, Some(2)).is_err());
        let s3 = adversarial::run(&r, &c, &d, true).unwrap();
        let (sa, sb, sr) = (state(&a), state(&b), state(&r));
        assert_eq!(
            bits(&sa.policy.params),
            bits(&sb.policy.params),
            "{name}: threads"
        );
        assert_eq!(
            bits(&sa.policy.params),
            bits(&sr.policy.params),
            "{name}: resumed"
        );
        assert_eq!(s.eval.returns, s2.eval.returns);
        assert_eq!(s.eval.returns, s3.eval.returns);
        let o = sa.policy.options.expect("an options policy");
        assert_eq!((o.heads, o.layout), (3, layout.layout()));
        assert_eq!(sa.policy.params.len(), o.param_count());
        file_is_the_trained_policy_and_evaluates_the_same(&a, &sa, &s.eval, c.seed);
        let toml = std::fs::read_to_string(a.join("config.toml")).unwrap();
        let line = format!("policy_options = \"{}\"", name.to_lowercase());
        assert!(toml.contains(&line), "{toml}");

        // A rollout of the trained policy: every step's head is the gate's argmax on the
        // window ending at the state it acted in, and the probabilities are that head's.
        let actor = Actor::Options {
            shape: &o,
            params: &sa.policy.params,
            reward: (&sa.reward.shape, &sa.reward.params),
            greedy: false,
        };
        let mut rng = Streams::new(9).get(Purpose::Rollout, 0, 0);
        let path = rollout::run_episode(EnvId::CartPoleV0, actor, &mut rng);
        assert_eq!(path.heads.len(), path.len());
        let (rs, n) = (&sa.reward.shape, sa.reward.shape.disc.window);
        let mut w = vec![0.0; n * 4];
        let mut scratch = vec![0.0; o.scratch_len(rs)];
        for t in 0..path.len() {
            path_window(&path.obs, 4, n, t, &mut w).unwrap();
            let obs = &path.obs[t * 4..(t + 1) * 4];
            let (k, p) = o
                .forward(
                    &sa.policy.params[..],
                    (rs, &sa.reward.params[..]),
                    (&w, obs),
                    &mut scratch,
                )
                .unwrap();
            assert_eq!(path.heads[t] as usize, k);
            assert_eq!(bits(p), bits(&path.probs[t * 2..(t + 1) * 2]));
        }
        for p in [a, b, r] {
            std::fs::remove_dir_all(p).unwrap();
        }
    }
}

/// The run's `model.gairl` (format version 5) holds the trained heads and reward bit for
/// bit; evaluating the file as `gairl eval` does gives the run's summary, and the
/// in-trainer evaluation of the checkpoint's policy (what a run reported before the file
/// existed) gives the same numbers; the runtime's runner picks the same heads with the
/// same probabilities on a rollout's states.
fn file_is_the_trained_policy_and_evaluates_the_same(
    dir: &Path,
    st: &TrainState,
    summary: &gairl_trainer::data::eval::EvalResult,
    seed: u64,
) {
    use gairl_trainer::data::eval;
    let file = dir.join("model.gairl");
    let bytes = std::fs::read(&file).unwrap();
    let m = gairl_runtime::load(&bytes).unwrap();
    assert_eq!(m.header().version, gairl_runtime::VERSION_OPTIONS);
    let (env, (o, r)) = model::load_options_policy(&file, None).unwrap().unwrap();
    assert_eq!(env, EnvId::CartPoleV0);
    assert_eq!(Some(o.shape), st.policy.options);
    assert_eq!(bits(&o.weights), bits(&st.policy.params));
    assert_eq!(bits(&r.weights), bits(&st.reward.params));
    let n = summary.returns.len();
    let from_file = eval::evaluate_options(
        env,
        &o.shape,
        &o.weights,
        (&r.shape, &r.weights),
        (n, seed, false),
    )
    .unwrap();
    let shape = st.policy.options.unwrap();
    let reward = (&st.reward.shape, &st.reward.params[..]);
    let in_trainer =
        eval::evaluate_options(env, &shape, &st.policy.params, reward, (n, seed, false)).unwrap();
    assert_eq!(from_file.returns, summary.returns);
    assert_eq!(in_trainer.returns, summary.returns);
    assert_eq!(in_trainer.mean_length, from_file.mean_length);
    // The runtime on the file: the rollout's heads and probabilities.
    let actor = Actor::Options {
        shape: &shape,
        params: &st.policy.params,
        reward,
        greedy: false,
    };
    let mut rng = Streams::new(5).get(Purpose::Rollout, 0, 0);
    let path = rollout::run_episode(EnvId::CartPoleV0, actor, &mut rng);
    let mut runner = gairl_runtime::OptionsRunner::<64, 256>::new(m.options().unwrap()).unwrap();
    for t in 0..path.len() {
        runner.observe(&path.obs[t * 4..(t + 1) * 4]).unwrap();
        let got = runner.probs().unwrap();
        assert_eq!(got.head, path.heads[t] as usize, "step {t}");
        assert_eq!(bits(got.probs), bits(&path.probs[t * 2..(t + 1) * 2]));
    }
}

#[test]
fn only_optiongan_takes_policy_options_and_plain_configs_are_unchanged() {
    for algo in [Algo::Gairl, Algo::Mixgan] {
        let c = TrainConfig {
            algo,
            ..small(Some(PolicyOptions::Shared))
        };
        let e = c.validate().unwrap_err().to_string();
        assert!(e.contains("needs algo = \"optiongan\""), "{e}");
    }
    let c = TrainConfig {
        obs_norm: true,
        ..small(Some(PolicyOptions::Separate))
    };
    assert!(c.validate().is_err());
    let c = TrainConfig {
        env: EnvId::PendulumV1.into(),
        ..small(Some(PolicyOptions::Separate))
    };
    assert!(c.validate().is_err());
    small(Some(PolicyOptions::Separate)).validate().unwrap();
    // Off, the field is not written: existing runs' config.toml stay as they were.
    for c in [TrainConfig::default(), small(None)] {
        let text = toml::to_string(&c).unwrap();
        assert!(!text.contains("policy_options"), "{text}");
        let back: TrainConfig = toml::from_str(&text).unwrap();
        assert_eq!(back, c);
    }
    let on = small(Some(PolicyOptions::Shared));
    let back: TrainConfig = toml::from_str(&toml::to_string(&on).unwrap()).unwrap();
    assert_eq!(back, on);
}
