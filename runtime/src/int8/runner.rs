//! Evaluating int8 models with fixed buffers: no allocation, nothing to pass.

use gairl_core::int8::{self, QPolicy, Scratch};
use gairl_core::policy;
use gairl_core::reward::RewardValue;
use gairl_core::window::StateWindow;

use super::load::QReward;
use crate::error::EvalError;
use crate::policy::check_obs;

fn fits(needed: [usize; 3], caps: [usize; 3]) -> Result<(), EvalError> {
    for (needed, capacity) in needed.into_iter().zip(caps) {
        if capacity < needed {
            return Err(EvalError::ScratchTooSmall { needed, capacity });
        }
    }
    Ok(())
}

/// An int8 policy with its own buffers: `I8` int8 values, `ACC` int32 accumulators and
/// `F32` floats ([`int8::policy::scratch_lens`]).
#[derive(Debug, Clone)]
pub struct QPolicyRunner<'a, const I8: usize, const ACC: usize, const F32: usize> {
    policy: QPolicy<'a>,
    i8s: [i8; I8],
    acc: [i32; ACC],
    f32s: [f32; F32],
}

impl<'a, const I8: usize, const ACC: usize, const F32: usize> QPolicyRunner<'a, I8, ACC, F32> {
    /// A runner for `policy`; fails if a buffer is too small for it.
    pub fn new(policy: QPolicy<'a>) -> Result<Self, EvalError> {
        fits(int8::policy::scratch_lens(&policy.shape), [I8, ACC, F32])?;
        Ok(QPolicyRunner {
            policy,
            i8s: [0; I8],
            acc: [0; ACC],
            f32s: [0.0; F32],
        })
    }

    fn scratch(&mut self) -> Scratch<'_> {
        Scratch {
            i8s: &mut self.i8s,
            acc: &mut self.acc,
            f32s: &mut self.f32s,
        }
    }

    /// The dequantised logits for `obs`.
    pub fn logits(&mut self, obs: &[f32]) -> Result<&[f32], EvalError> {
        check_obs(obs, self.policy.shape.obs_dim)?;
        let p = self.policy;
        Ok(p.logits(obs, self.scratch())?)
    }

    /// The greedy action: the first largest logit.
    pub fn act(&mut self, obs: &[f32]) -> Result<usize, EvalError> {
        check_obs(obs, self.policy.shape.obs_dim)?;
        let p = self.policy;
        Ok(p.greedy(obs, self.scratch())?)
    }

    /// The action probabilities (f32 softmax of the logits).
    pub fn probs(&mut self, obs: &[f32]) -> Result<&[f32], EvalError> {
        check_obs(obs, self.policy.shape.obs_dim)?;
        let p = self.policy;
        Ok(p.probs(obs, self.scratch())?)
    }

    /// An action drawn with the caller's uniform `u` in `[0, 1)` (inverse CDF, as the
    /// float path).
    pub fn act_sampled(&mut self, obs: &[f32], u: f32) -> Result<usize, EvalError> {
        if !(0.0..1.0).contains(&u) {
            return Err(EvalError::BadUniform);
        }
        Ok(policy::sample(self.probs(obs)?, u))
    }
}

/// An int8 reward model with its window (`CAP` f32 values) and buffers
/// ([`int8::reward::scratch_lens`]); the same state machine as [`crate::RewardRunner`].
#[derive(Debug, Clone)]
pub struct QRewardRunner<'a, const CAP: usize, const I8: usize, const ACC: usize, const F32: usize>
{
    reward: QReward<'a>,
    window: StateWindow<CAP>,
    i8s: [i8; I8],
    acc: [i32; ACC],
    f32s: [f32; F32],
}

impl<'a, const CAP: usize, const I8: usize, const ACC: usize, const F32: usize>
    QRewardRunner<'a, CAP, I8, ACC, F32>
{
    /// A runner for `reward`, empty; fails if a buffer is too small.
    pub fn new(reward: QReward<'a>) -> Result<Self, EvalError> {
        fits(int8::reward::scratch_lens(&reward.shape), [I8, ACC, F32])?;
        let d = &reward.shape.disc;
        let window =
            StateWindow::new(d.window, d.obs_dim).map_err(|_| EvalError::WindowTooSmall {
                needed: d.input_len(),
                capacity: CAP,
            })?;
        Ok(QRewardRunner {
            reward,
            window,
            i8s: [0; I8],
            acc: [0; ACC],
            f32s: [0.0; F32],
        })
    }

    /// Back to empty: call at every episode start.
    pub fn reset(&mut self) {
        self.window.reset();
    }

    /// Appends the newest observation to the window.
    pub fn observe(&mut self, obs: &[f32]) -> Result<(), EvalError> {
        check_obs(obs, self.reward.shape.disc.obs_dim)?;
        Ok(self.window.push(obs)?)
    }

    /// The reward of the current window; [`EvalError::NoObservation`] when empty.
    pub fn value(&mut self) -> Result<RewardValue, EvalError> {
        let window = self.window.window().ok_or(EvalError::NoObservation)?;
        let r = self.reward;
        let s = Scratch {
            i8s: &mut self.i8s,
            acc: &mut self.acc,
            f32s: &mut self.f32s,
        };
        Ok(int8::reward::evaluate(
            &r.shape,
            &r.input,
            |k| r.net(k),
            window,
            s,
        )?)
    }

    /// The options' logits `z` and the gate `g` of the last [`QRewardRunner::value`].
    pub fn logits_and_gate(&self) -> (&[f32], &[f32]) {
        let o = self.reward.shape.options;
        let tail = self.f32s.get(o..3 * o).unwrap_or(&[]);
        tail.split_at(o.min(tail.len()))
    }
}

/// The paper's policies (obs <= 4, 100-100, up to 3 actions).
pub type PaperQPolicyRunner<'a> = QPolicyRunner<'a, 204, 100, 6>;

/// The paper's reward models (window <= 8, obs <= 4, filters 5-5, 128 hidden, Ω <= 8).
pub type PaperQRewardRunner<'a> = QRewardRunner<'a, 32, 240, 128, 24>;
