//! The discriminator's part of one iteration: the epochs the schedule asks for, and what
//! they changed.

use super::{DiscData, RewardLearner, TrainConfig, path_windows, score_paths};
use crate::adversarial::schedule::{RewardDist, Schedule};
use crate::data::rollout::{self, Actor, BatchSize, Path};
use crate::grad::reward_loss::Diagnostics;
use crate::rng::{Purpose, Streams};
use anyhow::{Context, Result};
use gairl_core::env::EnvId;

/// What the discriminator updates of one iteration did.
pub(super) struct DiscPhase {
    /// Epochs run (0 when the schedule asked for none).
    pub(super) epochs: usize,
    /// Their mean loss.
    pub(super) loss: Option<f64>,
    /// Diagnostics after the update.
    pub(super) diag: Option<Diagnostics>,
    /// Reward shift the policy caused since its phase began (adaptive schedule).
    pub(super) policy_shift: f64,
    /// Reward shift the updates caused.
    pub(super) disc_shift: f64,
}

/// Runs the discriminator updates the schedule asks for at iteration `it` on the batch
/// `paths`.
pub(super) fn discriminator_phase(
    config: &TrainConfig,
    reward: &mut RewardLearner,
    paths: &[Path],
    expert_windows: &[f32],
    len: usize,
    it: u64,
    streams: &Streams,
) -> Result<DiscPhase> {
    let env = EnvId::parse(&config.env).context("environment")?;
    let build = || {
        let noise = rollout::collect(
            env,
            Actor::Uniform,
            streams,
            Purpose::Noise,
            it,
            BatchSize::Episodes(config.noise_paths),
        );
        let mut novice = path_windows(paths, env.obs_dim(), config.window);
        novice.extend(path_windows(&noise, env.obs_dim(), config.window));
        DiscData::new(
            expert_windows,
            &novice,
            len,
            config.class_weighting,
            config.oversample,
        )
    };
    let rewards_now = |r: &RewardLearner| {
        let (rw, _) = score_paths(&r.shape, &r.params, paths);
        RewardDist::fit(&rw.into_iter().flatten().collect::<Vec<_>>())
    };
    let mut epochs = 0;
    let mut loss_sum = 0.0;
    let mut diag = None;
    let mut policy_shift = 0.0;
    let mut disc_shift = 0.0;
    match config.schedule {
        Schedule::Fixed { epochs: k, every } => {
            if it.is_multiple_of(every) {
                let data = build();
                let before = rewards_now(reward);
                for _ in 0..k {
                    loss_sum += reward
                        .epoch(&data, &config.loss, config.minibatch, streams)?
                        .loss;
                    epochs += 1;
                }
                disc_shift = before.kl(&rewards_now(reward));
                diag = Some(reward.diagnose(&data, &config.loss)?);
            }
        }
        Schedule::Adaptive {
            xi_policy,
            xi_disc,
            initial_policy_kl,
            initial_disc_kl,
            max_disc_epochs,
            max_policy_iters,
        } => {
            let now = rewards_now(reward);
            let st = &mut reward.adaptive;
            let switch = match st.phase_start {
                None => true,
                Some(start) => {
                    policy_shift = start.kl(&now);
                    let budget = st
                        .last_disc_shift
                        .map_or(initial_policy_kl, |s| xi_policy * s);
                    policy_shift > budget || st.policy_iters >= max_policy_iters
                }
            };
            if switch {
                if st.phase_start.is_some() {
                    st.last_policy_shift = Some(policy_shift);
                }
                let budget = st
                    .last_policy_shift
                    .map_or(initial_disc_kl, |s| xi_disc * s);
                let data = build();
                while epochs < max_disc_epochs {
                    loss_sum += reward
                        .epoch(&data, &config.loss, config.minibatch, streams)?
                        .loss;
                    epochs += 1;
                    disc_shift = now.kl(&rewards_now(reward));
                    if disc_shift > budget {
                        break;
                    }
                }
                diag = Some(reward.diagnose(&data, &config.loss)?);
                let start = rewards_now(reward);
                let st = &mut reward.adaptive;
                st.last_disc_shift = Some(disc_shift.max(1e-9));
                st.phase_start = Some(start);
                st.policy_iters = 0;
            }
            reward.adaptive.policy_iters += 1;
        }
    }
    let loss = (epochs > 0).then(|| loss_sum / epochs as f64);
    Ok(DiscPhase {
        epochs,
        loss,
        diag,
        policy_shift,
        disc_shift,
    })
}
