//! Golden fixtures: small trained models and the exact outputs they must produce on every
//! target (`fixtures/README.md` specifies the `.golden` format).
//!
//! Everything here is deterministic: the same code gives the same bytes, which a test
//! checks by regenerating the fixtures and comparing them with the committed ones. Outputs
//! are computed with the core's forward passes on the trainer's `f32` weights; the runtime
//! tests then check that the runtime, reading the model file, reproduces them.

use crate::adversarial::schedule::Schedule;
use crate::adversarial::{self, Algo, PolicyOptions, TrainConfig};
use crate::data::demos;
use crate::formats::fsio;
use crate::formats::model::{self, ModelSpec};
use crate::grad::reward_loss::LossKind;
use crate::rl::expert::{self, ExpertConfig};
use crate::rng::{Purpose, Streams};
use anyhow::{Result, bail};
use gairl_core::env::{Action, Env, EnvId, Environment};
use gairl_core::gaussian::clip_action;
use gairl_core::math::Activation;
use gairl_core::policy;
use gairl_core::reward::RewardForm;
use gairl_core::window::StateWindow;
use std::path::Path;

/// Magic bytes of a golden file.
pub const GOLDEN_MAGIC: &[u8; 8] = b"GAIRLGLD";

/// Golden format version of continuous-action (Gaussian policy) files (version 1 records
/// discrete ones); `gairl_runtime::golden_gaussian` reads it.
pub const GAUSSIAN_GOLDEN_VERSION: u32 = 2;

/// Golden format version of options-policy files (model format version 5): version 1's
/// records with the selected head after `sampled`; `gairl_runtime::golden` reads it.
pub const OPTIONS_GOLDEN_VERSION: u32 = 3;

/// Episodes per golden file.
pub const GOLDEN_EPISODES: usize = 3;

/// Writes the golden records of `spec` over `episodes` sampled episodes from the
/// `(Eval, 0, k)` streams of `seed`: version 1 for a plain policy, version 3 (each record
/// with the selected head) for an options policy.
pub fn golden(spec: &ModelSpec, episodes: usize, seed: u64) -> Result<Vec<u8>> {
    let (version, policy_scratch) = match (&spec.policy, &spec.options, &spec.reward) {
        (Some(p), ..) => (1, p.shape.scratch_len()),
        (_, Some(o), Some(r)) => (OPTIONS_GOLDEN_VERSION, o.shape.scratch_len(&r.shape)),
        _ => bail!("a golden file needs a model with a categorical or options policy"),
    };
    let env_id = spec
        .env
        .id()
        .ok_or_else(|| anyhow::anyhow!("a golden file needs a registered environment"))?;
    let options = spec.reward.as_ref().map_or(0, |r| r.shape.options);
    let mut out = Vec::new();
    out.extend_from_slice(GOLDEN_MAGIC);
    for v in [
        version,
        gairl_runtime::schema::env_tag(env_id) as u32,
        env_id.obs_dim() as u32,
        env_id.n_actions() as u32,
        options as u32,
        episodes as u32,
    ] {
        out.extend_from_slice(&v.to_le_bytes());
    }
    let streams = Streams::new(seed);
    let mut scratch = GoldenScratch {
        policy: vec![0.0f32; policy_scratch],
        reward: vec![0.0f32; spec.reward.as_ref().map_or(0, |r| r.shape.scratch_len())],
    };
    for k in 0..episodes {
        let mut rng = streams.get(Purpose::Eval, 0, k as u64);
        golden_episode(spec, env_id, &mut rng, &mut scratch, &mut out)?;
    }
    Ok(out)
}

/// The forward passes' scratch buffers, reused across episodes.
struct GoldenScratch {
    policy: Vec<f32>,
    reward: Vec<f32>,
}

/// A fresh window of `r`'s length over states of `d` values.
fn reward_window(r: &model::RewardSpec, d: usize) -> Result<StateWindow<64>> {
    StateWindow::<64>::new(r.shape.disc.window, d).map_err(|e| anyhow::anyhow!("{e}"))
}

/// Appends one episode drawn from `rng`: its step count, its initial state, then a record
/// per observation (the policy's outputs, an options policy's head, and with a reward
/// model the reward's).
fn golden_episode(
    spec: &ModelSpec,
    env_id: EnvId,
    rng: &mut crate::rng::Rng32,
    scratch: &mut GoldenScratch,
    out: &mut Vec<u8>,
) -> Result<()> {
    let d = env_id.obs_dim();
    let mut env = Env::new(env_id);
    env.reset_with(&mut || rng.uniform_f64());
    let state: Vec<f64> = env.state().to_vec();
    let mut obs = vec![0.0f32; d];
    env.observe(&mut obs)?;
    let window = |r: &Option<model::RewardSpec>| r.as_ref().map(|r| reward_window(r, d));
    let mut window = window(&spec.reward).transpose()?;
    // An options policy selects with a window of its own, the same as the reward's.
    let mut heads_window = spec.options.as_ref().and(window.clone());
    let mut records = Vec::new();
    let mut steps = 0u32;
    loop {
        let u = rng.uniform_f32();
        let sampled = match (&spec.policy, &spec.options, &spec.reward, &mut heads_window) {
            (Some(p), ..) => golden_policy_record(p, &obs, u, &mut scratch.policy, &mut records)?,
            (_, Some(o), Some(r), Some(w)) => {
                w.push(&obs).map_err(|e| anyhow::anyhow!("{e}"))?;
                let win = w.window().unwrap_or(&[]);
                let reward = (&r.shape, &r.weights[..]);
                let (k, probs) = o
                    .shape
                    .forward(&o.weights[..], reward, (win, &obs), &mut scratch.policy)
                    .map_err(|e| anyhow::anyhow!("{e}"))?;
                let probs = probs.to_vec();
                let a = probs_record(&obs, u, &probs, &mut records);
                records.extend_from_slice(&(k as u32).to_le_bytes());
                a
            }
            _ => bail!("a golden file needs a policy"),
        };
        if let (Some(r), Some(w)) = (&spec.reward, window.as_mut()) {
            golden_reward_record(r, w, &obs, &mut scratch.reward, &mut records)?;
        }
        if env.episode_over() {
            break;
        }
        env.step(Action::Discrete(sampled), &mut obs)?;
        steps += 1;
    }
    out.extend_from_slice(&steps.to_le_bytes());
    state
        .iter()
        .for_each(|v| out.extend_from_slice(&v.to_le_bytes()));
    out.extend_from_slice(&records);
    Ok(())
}

/// Appends the reward's part of a record (both golden versions): pushes `obs` into the
/// episode's `window`, then the reward model's value on it, the gate's top option and the
/// gate's probabilities.
fn golden_reward_record(
    r: &model::RewardSpec,
    window: &mut StateWindow<64>,
    obs: &[f32],
    scratch: &mut [f32],
    records: &mut Vec<u8>,
) -> Result<()> {
    window.push(obs).map_err(|e| anyhow::anyhow!("{e}"))?;
    let win = window.window().unwrap_or(&[]);
    let v = r
        .shape
        .forward(&r.weights[..], win, scratch)
        .map_err(|e| anyhow::anyhow!("{e}"))?;
    let (_, g) = r.shape.logits_and_gate(scratch).unwrap_or((&[], &[]));
    records.extend_from_slice(&v.reward.to_le_bytes());
    records.extend_from_slice(&(v.top_option as u32).to_le_bytes());
    g.iter()
        .for_each(|x| records.extend_from_slice(&x.to_le_bytes()));
    Ok(())
}

/// Appends the policy's part of a record on `obs` with the uniform draw `u` (the
/// observation, `u`, the probabilities, the greedy and the sampled action); returns the
/// sampled action.
fn golden_policy_record(
    p: &model::PolicySpec,
    obs: &[f32],
    u: f32,
    scratch: &mut [f32],
    records: &mut Vec<u8>,
) -> Result<usize> {
    let probs = p
        .shape
        .forward(&p.weights[..], obs, scratch)
        .map_err(|e| anyhow::anyhow!("{e}"))?
        .to_vec();
    Ok(probs_record(obs, u, &probs, records))
}

/// Appends the observation, `u`, the probabilities, the greedy and the sampled action;
/// returns the sampled action.
fn probs_record(obs: &[f32], u: f32, probs: &[f32], records: &mut Vec<u8>) -> usize {
    let greedy = policy::greedy(probs);
    let sampled = policy::sample(probs, u);
    obs.iter()
        .for_each(|v| records.extend_from_slice(&v.to_le_bytes()));
    records.extend_from_slice(&u.to_le_bytes());
    probs
        .iter()
        .for_each(|v| records.extend_from_slice(&v.to_le_bytes()));
    records.extend_from_slice(&(greedy as u32).to_le_bytes());
    records.extend_from_slice(&(sampled as u32).to_le_bytes());
    sampled
}

/// The expert of the fixtures: a solved CartPole-v0 (its demonstrations feed the tests of
/// behavioural cloning and the adversarial methods), trained in seconds.
pub(crate) fn expert_config() -> ExpertConfig {
    ExpertConfig {
        env: EnvId::CartPoleV0.into(),
        seed: 1,
        iterations: 60,
        batch_steps: 4000,
        eval_episodes: 20,
        ..ExpertConfig::default()
    }
}

/// The three adversarial fixtures: (file stem, configuration).
pub(crate) fn irl_configs() -> Vec<(&'static str, TrainConfig)> {
    let base = TrainConfig {
        env: EnvId::CartPoleV0.into(),
        seed: 7,
        iterations: 6,
        batch_steps: 1000,
        n_demos: 10,
        schedule: Schedule::Fixed {
            epochs: 2,
            every: 3,
        },
        eval_episodes: 5,
        ..TrainConfig::default()
    };
    vec![
        (
            "gairl-n4",
            TrainConfig {
                algo: Algo::Gairl,
                window: 4,
                ..base.clone()
            },
        ),
        (
            "mixgan",
            TrainConfig {
                algo: Algo::Mixgan,
                window: 2,
                options: 4,
                ..base.clone()
            },
        ),
        (
            "optiongan",
            TrainConfig {
                algo: Algo::Optiongan,
                window: 1,
                options: 4,
                conv_activation: Activation::Relu,
                ..base
            },
        ),
    ]
}

/// The fixtures that cover what the first four do not: the mixed-logit combine, the reward
/// forms `log D`, `-log(1 - D)` and `D - 1`, the sigmoid activation, CartPole-v1 and
/// MountainCar-v0. (file stem, configuration); small networks (16-16 policies, 32 hidden
/// discriminator units), so that they train in a second and fit the 256 KiB flash parts.
/// The CartPole-v1 run learns from demonstrations recorded in CartPole-v1, the MountainCar
/// run from those of [`mountaincar_expert_config`]'s expert.
pub(crate) fn coverage_configs() -> Vec<(&'static str, TrainConfig)> {
    let mut base = TrainConfig {
        env: EnvId::CartPoleV0.into(),
        seed: 13,
        iterations: 3,
        batch_steps: 1000,
        n_demos: 10,
        disc_hidden: 32,
        schedule: Schedule::Fixed {
            epochs: 2,
            every: 3,
        },
        eval_episodes: 3,
        ..TrainConfig::default()
    };
    base.policy.hidden = [16, 16];
    let mut sigmoid = TrainConfig {
        algo: Algo::Gairl,
        window: 3,
        reward_form: Some(RewardForm::NegLogOneMinusD),
        ..base.clone()
    };
    sigmoid.policy.activation = Activation::Sigmoid;
    let mut mixed = TrainConfig {
        algo: Algo::Mixgan,
        window: 2,
        options: 3,
        reward_form: Some(RewardForm::LogD),
        ..base.clone()
    };
    mixed.loss.kind = LossKind::MixedLogit;
    vec![
        ("mixed-logit-log-d", mixed),
        ("sigmoid-neg-log", sigmoid),
        (
            "cartpole-v1-gairl",
            TrainConfig {
                env: EnvId::CartPoleV1.into(),
                window: 2,
                ..base.clone()
            },
        ),
        (
            "mountaincar-gairl",
            TrainConfig {
                env: EnvId::MountainCarV0.into(),
                window: 2,
                reward_form: Some(RewardForm::DMinusOne),
                batch_steps: 800,
                ..base
            },
        ),
    ]
}

/// The policy-options fixtures (model format version 5, golden version 3): OptionGan in
/// CartPole-v0 with 3 options, window 2, 8-8 heads and 16 hidden discriminator units (a
/// few KB, for the 256 KiB flash parts), 3 iterations from the expert's demonstrations:
/// one `separate` and one `shared` options policy. (file stem, configuration).
pub(crate) fn options_configs() -> Vec<(&'static str, TrainConfig)> {
    let mut base = TrainConfig {
        env: EnvId::CartPoleV0.into(),
        algo: Algo::Optiongan,
        seed: 19,
        iterations: 3,
        batch_steps: 1000,
        n_demos: 10,
        window: 2,
        options: 3,
        disc_hidden: 16,
        schedule: Schedule::Fixed {
            epochs: 2,
            every: 3,
        },
        eval_episodes: 3,
        ..TrainConfig::default()
    };
    base.policy.hidden = [8, 8];
    let with = |layout| TrainConfig {
        policy_options: Some(layout),
        ..base.clone()
    };
    vec![
        ("options-separate", with(PolicyOptions::Separate)),
        ("options-shared", with(PolicyOptions::Shared)),
    ]
}

/// The MountainCar expert the MountainCar fixture learns from: a few iterations of the
/// recipe's shaping and entropy bonus on a 16-16 policy (a fixture needs bits, not skill).
pub fn mountaincar_expert_config() -> ExpertConfig {
    let mut c = ExpertConfig::for_env(EnvId::MountainCarV0);
    c.seed = 2;
    c.iterations = 3;
    c.batch_steps = 1000;
    c.eval_episodes = 2;
    c.policy.hidden = [16, 16];
    c
}

/// The Pendulum-v1 expert of the Gaussian fixture: a few iterations of the recipe on a
/// 16-16 policy (a fixture needs bits, not skill).
pub fn pendulum_expert_config() -> ExpertConfig {
    let mut c = ExpertConfig::for_env(EnvId::PendulumV1);
    c.seed = 3;
    c.iterations = 3;
    c.batch_steps = 1000;
    c.eval_episodes = 2;
    c.policy.hidden = [16, 16];
    c
}

/// The policy-and-reward fixture of Pendulum-v1: (file stem, configuration). OptionGan with
/// 3 options, so that the gate and the mixture combine run on a continuous task, window 2,
/// 16-16 policy and 32 hidden discriminator units (small enough for the 256 KiB flash
/// parts), 3 iterations from the demonstrations of [`pendulum_expert_config`]'s expert
/// (a fixture needs bits, not skill).
pub(crate) fn pendulum_irl_config() -> (&'static str, TrainConfig) {
    let mut c = TrainConfig::for_env(EnvId::PendulumV1);
    c.algo = Algo::Optiongan;
    c.seed = 17;
    c.iterations = 3;
    c.batch_steps = 1000;
    c.n_demos = 10;
    c.window = 2;
    c.options = 3;
    c.disc_hidden = 32;
    c.schedule = Schedule::Fixed {
        epochs: 2,
        every: 3,
    };
    c.eval_episodes = 2;
    c.policy.hidden = [16, 16];
    ("pendulum-v1-optiongan", c)
}

/// The golden records (format version 2, continuous actions) of a model holding a Gaussian
/// policy, over `episodes` sampled episodes from the `(Eval, 0, k)` streams of `seed`. With
/// a reward model the header's `options` field holds its gate outputs (1 without a gate)
/// and every record ends with the reward's part, as in version 1; without one it is 0.
pub fn golden_gaussian(spec: &ModelSpec, episodes: usize, seed: u64) -> Result<Vec<u8>> {
    let Some(g) = &spec.gaussian else {
        bail!("a Gaussian golden file needs a model with a Gaussian policy")
    };
    let Some(env_id) = spec.env.id().filter(EnvId::is_continuous) else {
        bail!("a Gaussian golden file needs a registered continuous environment")
    };
    let options = spec.reward.as_ref().map_or(0, |r| r.shape.options);
    let mut out = Vec::new();
    out.extend_from_slice(GOLDEN_MAGIC);
    for v in [
        GAUSSIAN_GOLDEN_VERSION,
        gairl_runtime::schema::env_tag(env_id) as u32,
        env_id.obs_dim() as u32,
        g.shape.action_dim as u32,
        options as u32,
        episodes as u32,
    ] {
        out.extend_from_slice(&v.to_le_bytes());
    }
    let streams = Streams::new(seed);
    let mut scratch = GoldenScratch {
        policy: vec![0.0f32; g.shape.scratch_len()],
        reward: vec![0.0f32; spec.reward.as_ref().map_or(0, |r| r.shape.scratch_len())],
    };
    for k in 0..episodes {
        let mut rng = streams.get(Purpose::Eval, 0, k as u64);
        golden_gaussian_episode(spec, env_id, g, &mut rng, &mut scratch, &mut out)?;
    }
    Ok(out)
}

/// Appends one Gaussian episode drawn from `rng`: its step count, its initial state, then
/// per observation `obs`, the draws `z`, the mean, the clipped mean and the clipped sample
/// (the action taken), and with a reward model the reward's part.
fn golden_gaussian_episode(
    spec: &ModelSpec,
    env_id: EnvId,
    g: &model::GaussianSpec,
    rng: &mut crate::rng::Rng32,
    scratch: &mut GoldenScratch,
    out: &mut Vec<u8>,
) -> Result<()> {
    let err = |e: gairl_core::Error| anyhow::anyhow!("{e}");
    let (s, w) = (&g.shape, &g.weights[..]);
    let mut env = Env::new(env_id);
    env.reset_with(&mut || rng.uniform_f64());
    let state: Vec<f64> = env.state().to_vec();
    let mut obs = vec![0.0f32; env_id.obs_dim()];
    env.observe(&mut obs)?;
    let mut window = spec
        .reward
        .as_ref()
        .map(|r| StateWindow::<64>::new(r.shape.disc.window, env_id.obs_dim()))
        .transpose()
        .map_err(err)?;
    let mut records = Vec::new();
    let mut steps = 0u32;
    let mut sampled = vec![0.0f32; s.action_dim];
    loop {
        let z: Vec<f32> = (0..s.action_dim).map(|_| rng.normal() as f32).collect();
        let mean = s.mean(w, &obs, &mut scratch.policy).map_err(err)?.to_vec();
        let mut act = mean.clone();
        clip_action(&mut act, &g.low, &g.high).map_err(err)?;
        s.sample(w, &obs, &z, &mut scratch.policy, &mut sampled)
            .map_err(err)?;
        clip_action(&mut sampled, &g.low, &g.high).map_err(err)?;
        for part in [&obs, &z, &mean, &act, &sampled] {
            part.iter()
                .for_each(|v| records.extend_from_slice(&v.to_le_bytes()));
        }
        if let (Some(r), Some(win)) = (&spec.reward, window.as_mut()) {
            golden_reward_record(r, win, &obs, &mut scratch.reward, &mut records)?;
        }
        if env.episode_over() {
            break;
        }
        env.step(Action::Continuous(&sampled), &mut obs)?;
        steps += 1;
    }
    out.extend_from_slice(&steps.to_le_bytes());
    state
        .iter()
        .for_each(|v| out.extend_from_slice(&v.to_le_bytes()));
    out.extend_from_slice(&records);
    Ok(())
}

/// Trains every fixture model into a scratch folder and writes models and golden files
/// into `out`. Returns the files written.
pub fn generate(out: &Path) -> Result<Vec<String>> {
    let work = std::env::temp_dir().join(format!("gairl-fixtures-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&work);
    let mut written = Vec::new();
    let mut save = |name: &str, bytes: &[u8]| -> Result<()> {
        fsio::write_atomic(&out.join(name), bytes)?;
        written.push(name.to_string());
        Ok(())
    };
    let ec = expert_config();
    expert::run(&work.join("expert"), &ec, false)?;
    let expert_bytes = std::fs::read(work.join("expert/policy.gairl"))?;
    let expert_spec = model::load(&work.join("expert/policy.gairl"))?;
    save("cartpole-v0-expert.gairl", &expert_bytes)?;
    save(
        "cartpole-v0-expert.golden",
        &golden(&expert_spec, GOLDEN_EPISODES, 11)?,
    )?;
    let p = expert_spec.policy.as_ref().expect("expert has a policy");
    let demos = demos::record(
        EnvId::CartPoleV0,
        &p.shape,
        &p.weights,
        20,
        3,
        false,
        "fixtures expert".into(),
    )?;
    let mc_config = mountaincar_expert_config();
    expert::run(&work.join("mc-expert"), &mc_config, false)?;
    let mc_spec = model::load(&work.join("mc-expert/policy.gairl"))?;
    let mc = mc_spec.policy.as_ref().expect("expert has a policy");
    let mc_demos = demos::record(
        EnvId::MountainCarV0,
        &mc.shape,
        &mc.weights,
        10,
        3,
        false,
        "fixtures mountaincar expert".into(),
    )?;
    let v1_demos = demos::record(
        EnvId::CartPoleV1,
        &p.shape,
        &p.weights,
        10,
        3,
        false,
        "fixtures expert in cartpole-v1".into(),
    )?;
    let runs = irl_configs()
        .into_iter()
        .chain(coverage_configs())
        .chain(options_configs());
    for (stem, cfg) in runs {
        let dir = work.join(stem);
        let d = match cfg.env.as_str() {
            "mountaincar-v0" => &mc_demos,
            "cartpole-v1" => &v1_demos,
            _ => &demos,
        };
        adversarial::run(&dir, &cfg, d, false)?;
        let bytes = std::fs::read(dir.join("model.gairl"))?;
        let spec = model::load(&dir.join("model.gairl"))?;
        save(&format!("{stem}.gairl"), &bytes)?;
        save(
            &format!("{stem}.golden"),
            &golden(&spec, GOLDEN_EPISODES, 11)?,
        )?;
    }
    let pc = pendulum_expert_config();
    expert::run(&work.join("pendulum-expert"), &pc, false)?;
    let path = work.join("pendulum-expert/policy.gairl");
    let pendulum_spec = model::load(&path)?;
    save("pendulum-v1-expert.gairl", &std::fs::read(&path)?)?;
    save(
        "pendulum-v1-expert.golden",
        &golden_gaussian(&pendulum_spec, GOLDEN_EPISODES, 11)?,
    )?;
    let pg = pendulum_spec
        .gaussian
        .as_ref()
        .expect("expert has a policy");
    let pendulum_demos = demos::record_gaussian(
        EnvId::PendulumV1,
        &pg.shape,
        &pg.weights,
        10,
        3,
        false,
        "fixtures pendulum expert".into(),
    )?;
    let (stem, cfg) = pendulum_irl_config();
    let dir = work.join(stem);
    adversarial::run(&dir, &cfg, &pendulum_demos, false)?;
    save(
        &format!("{stem}.gairl"),
        &std::fs::read(dir.join("model.gairl"))?,
    )?;
    save(
        &format!("{stem}.golden"),
        &golden_gaussian(&model::load(&dir.join("model.gairl"))?, GOLDEN_EPISODES, 11)?,
    )?;
    let _ = std::fs::remove_dir_all(&work);
    Ok(written)
}
