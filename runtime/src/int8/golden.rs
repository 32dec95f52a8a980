//! Replaying a `.golden` file (`fixtures/README.md`) against an int8 model: the same
//! records as the float fixtures, where `probs` are the f32 softmax of the int8 policy's
//! dequantised logits, `greedy` its first largest logit, and the reward, top option and
//! gate the int8 reward model's.

use gairl_core::env::{Action, Env, Environment, MAX_OBS};

use super::load::QModel;
use super::runner::{PaperQPolicyRunner, PaperQRewardRunner};
use crate::golden::{Golden, GoldenError, Quantity, Report, sat32};

/// Replays `golden` against the loaded int8 `model` with the paper presets' buffers.
pub fn verify(model: &QModel<'_>, golden: &[u8]) -> Result<Report, GoldenError> {
    let golden = Golden::parse(golden)?;
    let h = *golden.header();
    if model.env != h.env {
        return Err(GoldenError::ModelMismatch);
    }
    let policy = model.policy.ok_or(GoldenError::NoPolicy)?;
    let mut pi = PaperQPolicyRunner::new(policy).map_err(GoldenError::Eval)?;
    let mut rr = match (model.reward, h.options) {
        (None, 0) => None,
        (Some(r), o) if o == r.shape.options => {
            Some(PaperQRewardRunner::new(r).map_err(GoldenError::Eval)?)
        }
        _ => return Err(GoldenError::ModelMismatch),
    };
    let d = h.obs_dim;
    let mut report = Report::default();
    let (mut state, mut env_obs, mut obs) =
        ([0.0f64; MAX_OBS], [0.0f32; MAX_OBS], [0.0f32; MAX_OBS]);
    for (e, episode) in golden.episodes().enumerate() {
        let e = sat32(e);
        report.episodes = report.episodes.saturating_add(1);
        state
            .iter_mut()
            .zip(episode.initial_state.iter())
            .for_each(|(s, v)| *s = v);
        let mut env = Env::new(h.env);
        let env_obs = env_obs.get_mut(..d).unwrap_or(&mut []);
        let obs = obs.get_mut(..d).unwrap_or(&mut []);
        let mut env_ok = env
            .reset_to_state(state.get(..d).unwrap_or(&[]))
            .and_then(|()| env.observe(env_obs))
            .is_ok();
        let mut prev: Option<usize> = None;
        for (t, rec) in episode.records().enumerate() {
            let at = (e, sat32(t));
            report.records = report.records.saturating_add(1);
            obs.iter_mut().zip(rec.obs.iter()).for_each(|(o, v)| *o = v);
            if let Some(a) = prev {
                env_ok = env_ok && env.step(Action::Discrete(a), env_obs).is_ok();
            }
            if env_ok {
                report.compare_f32s(at, Quantity::Obs, rec.obs, env_obs);
                let over = t as u64 == u64::from(episode.steps);
                report.compare(
                    at,
                    Quantity::EpisodeOver,
                    0,
                    over.into(),
                    env.episode_over().into(),
                );
            } else {
                report.failed(at, d + 1);
            }
            prev = Some(rec.sampled as usize);
            match pi.probs(obs) {
                Ok(p) => report.compare_f32s(at, Quantity::Probs, rec.probs, p),
                Err(_) => report.failed(at, rec.probs.len()),
            }
            match pi.act(obs) {
                Ok(a) => report.compare(at, Quantity::Greedy, 0, rec.greedy, sat32(a)),
                Err(_) => report.failed(at, 1),
            }
            match pi.act_sampled(obs, rec.u) {
                Ok(a) => report.compare(at, Quantity::Sampled, 0, rec.sampled, sat32(a)),
                Err(_) => report.failed(at, 1),
            }
            if let (Some(rr), Some(want)) = (rr.as_mut(), rec.reward) {
                if t == 0 {
                    rr.reset();
                }
                match rr.observe(obs).and_then(|()| rr.value()) {
                    Ok(v) => {
                        report.compare_f32(at, Quantity::Reward, 0, want.reward, v.reward);
                        report.compare(at, Quantity::TopOption, 0, want.top, sat32(v.top_option));
                        report.compare_f32s(at, Quantity::Gate, want.gate, rr.logits_and_gate().1);
                    }
                    Err(_) => report.failed(at, 2 + want.gate.len()),
                }
            }
        }
    }
    Ok(report)
}
