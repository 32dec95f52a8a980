//! The runtime (weights read in place from the file's bytes, windows kept step by step)
//! against what the trainer does (the core's forward passes on `&[f32]`, windows cut from
//! the recorded path by `path_window`), over full episodes: every probability, action,
//! reward, logit and gate value compared with `to_bits()`.

mod common;

use common::*;
use gairl_core::env::{Action, Env, EnvId, Environment};
use gairl_core::math::Activation;
use gairl_core::policy::{self, PolicyShape};
use gairl_core::reward::{Combine, RewardForm, RewardShape};
use gairl_core::window::path_window;
use gairl_runtime::{ModelSpec, PaperPolicyRunner, PaperRewardRunner, encode, load};

fn bits(v: &[f32]) -> Vec<u32> {
    v.iter().map(|x| x.to_bits()).collect()
}

/// Steps counted over all episodes of one model.
struct Totals {
    steps: usize,
    episodes: usize,
}

/// Runs `episodes` full episodes of `spec.env`, acting with the runtime (sampled when
/// `sampled`, else greedy) and checking every output against the core.
fn compare(spec: &ModelSpec, episodes: u64, sampled: bool) -> Totals {
    let file = encode(spec).unwrap();
    let model = load(&file).unwrap();
    let p_spec = spec.policy.as_ref().unwrap();
    let r_spec = spec.reward.as_ref().unwrap();
    let ps: PolicyShape = p_spec.shape;
    let rs: RewardShape = r_spec.shape;
    let (pw, rw) = (&p_spec.weights[..], &r_spec.weights[..]);
    let mut pi = PaperPolicyRunner::new(model.policy().unwrap()).unwrap();
    let mut rr = PaperRewardRunner::new(model.reward().unwrap()).unwrap();
    let d = spec.env.obs_dim();
    let n = rs.disc.window;
    let mut p_scratch = vec![0.0f32; ps.scratch_len()];
    let mut r_scratch = vec![0.0f32; rs.scratch_len()];
    let mut win = vec![0.0f32; rs.disc.input_len()];
    let mut u_gen = Gen(1234);
    let mut totals = Totals {
        steps: 0,
        episodes: 0,
    };
    for seed in 0..episodes {
        let mut env = Env::new(spec.env.id().unwrap());
        env.reset_seeded(seed);
        let mut obs = vec![0.0f32; d];
        env.observe(&mut obs).unwrap();
        let mut path: Vec<f32> = Vec::new();
        rr.reset();
        for t in 0.. {
            path.extend_from_slice(&obs);
            // Policy.
            let want = ps.forward(pw, &obs, &mut p_scratch).unwrap().to_vec();
            let got = pi.probs(&obs).unwrap();
            assert_eq!(bits(got), bits(&want), "probs, episode {seed} step {t}");
            let u = u_gen.unit();
            let action = if sampled {
                let a = pi.act_sampled(&obs, u).unwrap();
                assert_eq!(a, policy::sample(&want, u));
                a
            } else {
                let a = pi.act(&obs).unwrap();
                assert_eq!(a, policy::greedy(&want));
                a
            };
            // Reward of the window ending at this state.
            path_window(&path, d, n, t, &mut win).unwrap();
            let want = rs.forward(rw, &win, &mut r_scratch).unwrap();
            let (z, g) = rs.logits_and_gate(&r_scratch).unwrap();
            rr.observe(&obs).unwrap();
            let got = rr.value().unwrap();
            assert_eq!(
                got.reward.to_bits(),
                want.reward.to_bits(),
                "reward {seed}/{t}"
            );
            assert_eq!(got.top_option, want.top_option);
            assert_eq!(bits(got.logits), bits(z));
            assert_eq!(bits(got.gate), bits(g));
            totals.steps += 1;
            if env.step(Action::Discrete(action), &mut obs).unwrap().done() {
                break;
            }
        }
        totals.episodes += 1;
    }
    totals
}

fn spec(env: EnvId, reward: RewardShape, seed: u64) -> ModelSpec {
    ModelSpec {
        options: None,
        gaussian: None,
        env: env.into(),
        policy: Some(policy_spec(env, [100, 100], Activation::Tanh, seed)),
        reward: Some(reward_spec(reward, seed + 100)),
        meta: meta(),
    }
}

#[test]
fn cartpole_gairl_single_discriminator() {
    let env = EnvId::CartPoleV1;
    let r = reward_shape(env, 4, 1, Combine::Single, RewardForm::D);
    let t = compare(&spec(env, r, 1), 8, true);
    assert_eq!(t.episodes, 8);
    assert!(t.steps > 50, "{} steps", t.steps);
    let t = compare(&spec(env, r, 2), 4, false);
    assert!(t.steps >= 4 * 8);
}

#[test]
fn cartpole_mixgan_and_optiongan() {
    let env = EnvId::CartPoleV0;
    let mut mix = reward_shape(env, 8, 8, Combine::Mixture, RewardForm::NegLogOneMinusD);
    mix.disc.conv_activation = Activation::Relu;
    compare(&spec(env, mix, 3), 4, true);
    let top1 = reward_shape(env, 3, 4, Combine::Top1, RewardForm::LogD);
    compare(&spec(env, top1, 4), 4, true);
    let mixed = reward_shape(env, 2, 2, Combine::MixedLogit, RewardForm::DMinusOne);
    compare(&spec(env, mixed, 5), 4, true);
}

#[test]
fn mountaincar_full_time_limit_episodes() {
    // A random policy never reaches the flag: every episode runs the full 200 steps.
    let env = EnvId::MountainCarV0;
    let r = reward_shape(env, 5, 3, Combine::Mixture, RewardForm::DMinusOne);
    let t = compare(&spec(env, r, 6), 2, true);
    assert_eq!(t.steps, 2 * 200);
}
