//! `.golden` records of an int8 model (`fixtures/README.md`): the float fixtures' format
//! and episodes (`(Eval, 0, k)` streams of the seed), every value computed by the
//! runtime's int8 runners.

use crate::fixtures::GOLDEN_MAGIC;
use crate::rng::{Purpose, Streams};
use anyhow::{Result, bail};
use gairl_core::env::{Action, Env, Environment};
use gairl_runtime::int8::{PaperQPolicyRunner, PaperQRewardRunner, QModel};

/// The golden file of `model` over `episodes` sampled episodes from the streams of `seed`.
pub fn golden(model: &QModel<'_>, episodes: usize, seed: u64) -> Result<Vec<u8>> {
    let Some(p) = model.policy else {
        bail!("a golden file needs a model with a policy")
    };
    let env_id = model.env;
    let d = env_id.obs_dim();
    let options = model.reward.map_or(0, |r| r.shape.options);
    let mut out = GOLDEN_MAGIC.to_vec();
    let put = |out: &mut Vec<u8>, v: u32| out.extend_from_slice(&v.to_le_bytes());
    let tag = u32::from(gairl_runtime::schema::env_tag(env_id));
    for v in [
        1,
        tag,
        d as u32,
        env_id.n_actions() as u32,
        options as u32,
        episodes as u32,
    ] {
        put(&mut out, v);
    }
    let streams = Streams::new(seed);
    let mut pi = PaperQPolicyRunner::new(p)?;
    let mut rr = model.reward.map(PaperQRewardRunner::new).transpose()?;
    for k in 0..episodes {
        let mut rng = streams.get(Purpose::Eval, 0, k as u64);
        let mut env = Env::new(env_id);
        env.reset_with(&mut || rng.uniform_f64());
        let state: Vec<f64> = env.state().to_vec();
        let mut obs = vec![0.0f32; d];
        env.observe(&mut obs)?;
        if let Some(r) = rr.as_mut() {
            r.reset();
        }
        let (mut rec, mut steps) = (Vec::new(), 0u32);
        let f = |rec: &mut Vec<u8>, v: f32| rec.extend_from_slice(&v.to_le_bytes());
        loop {
            let u = rng.uniform_f32();
            let probs = pi.probs(&obs)?.to_vec();
            let greedy = pi.act(&obs)?;
            let sampled = pi.act_sampled(&obs, u)?;
            obs.iter().for_each(|&v| f(&mut rec, v));
            f(&mut rec, u);
            probs.iter().for_each(|&v| f(&mut rec, v));
            rec.extend_from_slice(&(greedy as u32).to_le_bytes());
            rec.extend_from_slice(&(sampled as u32).to_le_bytes());
            if let Some(r) = rr.as_mut() {
                r.observe(&obs)?;
                let v = r.value()?;
                f(&mut rec, v.reward);
                rec.extend_from_slice(&(v.top_option as u32).to_le_bytes());
                r.logits_and_gate().1.iter().for_each(|&g| f(&mut rec, g));
            }
            if env.episode_over() {
                break;
            }
            env.step(Action::Discrete(sampled), &mut obs)?;
            steps += 1;
        }
        put(&mut out, steps);
        state
            .iter()
            .for_each(|v| out.extend_from_slice(&v.to_le_bytes()));
        out.extend_from_slice(&rec);
    }
    Ok(out)
}
