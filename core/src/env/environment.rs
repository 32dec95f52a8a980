//! The environment interface: [`Environment`] is what the trainer, the golden replay and
//! firmware call; [`Task`] is the raw dynamics a user writes, which [`super::TimeLimit`]
//! turns into an [`Environment`] with Gymnasium's `TimeLimit` and reset-before-step order.
//!
//! Both traits are object safe (`&mut dyn Environment` works without `alloc`) and total:
//! a refused call returns an [`EnvError`] and leaves the environment unchanged.

use super::Pcg64;

/// The actions an environment accepts (Gymnasium's `action_space`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Space<'a> {
    /// `Discrete(n)`: the actions `0 .. n`.
    Discrete(usize),
    /// `Box(low, high)` of float32, one bound pair per dimension. As in Gymnasium, an action
    /// outside the bounds is the task's to clip, not an error; its length must match.
    Box {
        /// Lower bound of each dimension.
        low: &'a [f32],
        /// Upper bound of each dimension.
        high: &'a [f32],
    },
}

impl Space<'_> {
    /// Number of discrete actions, `None` for a continuous space.
    pub fn n_actions(&self) -> Option<usize> {
        match *self {
            Space::Discrete(n) => Some(n),
            Space::Box { .. } => None,
        }
    }

    /// Refuses an action of the wrong kind, a discrete index `>= n` or a continuous action
    /// of the wrong length.
    pub fn check(&self, action: Action<'_>) -> Result<(), EnvError> {
        match (*self, action) {
            (Space::Discrete(n), Action::Discrete(a)) if a < n => Ok(()),
            (Space::Discrete(n), Action::Discrete(a)) => Err(EnvError::BadAction {
                action: a,
                n_actions: n,
            }),
            (Space::Box { low, .. }, Action::Continuous(v)) if v.len() == low.len() => Ok(()),
            (Space::Box { low, .. }, Action::Continuous(v)) => Err(EnvError::ActionLen {
                expected: low.len(),
                got: v.len(),
            }),
            _ => Err(EnvError::ActionKind),
        }
    }
}

/// One action, of the kind the environment's [`Space`] names.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Action<'a> {
    /// An index into a [`Space::Discrete`].
    Discrete(usize),
    /// A float32 vector for a [`Space::Box`].
    Continuous(&'a [f32]),
}

/// What one step returns besides the observation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Step {
    /// Gymnasium's reward: 1.0 per CartPole step, -1.0 per MountainCar step.
    pub reward: f64,
    /// The dynamics reached a terminal state.
    pub terminated: bool,
    /// `TimeLimit` cut the episode: the step count reached `max_episode_steps`
    /// (set even when `terminated` is also true, as in Gymnasium).
    pub truncated: bool,
}

impl Step {
    /// The episode is over (`terminated || truncated`).
    pub fn done(&self) -> bool {
        self.terminated || self.truncated
    }
}

/// Why an environment call was refused. A refused call leaves the environment unchanged.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum EnvError {
    /// The action index is not below the number of discrete actions.
    BadAction {
        /// The action passed.
        action: usize,
        /// Number of valid actions.
        n_actions: usize,
    },
    /// A continuous action of the wrong length.
    ActionLen {
        /// Required length.
        expected: usize,
        /// Length passed.
        got: usize,
    },
    /// A discrete action for a continuous space, or the other way round.
    ActionKind,
    /// The observation buffer's length is not the environment's `obs_dim`.
    ObsBufferLen {
        /// Required length.
        expected: usize,
        /// Length passed.
        got: usize,
    },
    /// The state passed to `reset_to_state` has the wrong length.
    StateLen {
        /// Required length.
        expected: usize,
        /// Length passed.
        got: usize,
    },
    /// `reset_to_state` on a task without a float64 state.
    NoState,
    /// `step` before the first reset (Gymnasium's `ResetNeeded`).
    NotReset,
    /// `step` after the episode terminated or was truncated (Gymnasium only warns; we refuse).
    EpisodeOver,
}

impl core::fmt::Display for EnvError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            EnvError::BadAction { action, n_actions } => {
                write!(
                    f,
                    "action {action} is out of range (expected < {n_actions})"
                )
            }
            EnvError::ActionLen { expected, got } => {
                write!(f, "action has length {got}, expected {expected}")
            }
            EnvError::ActionKind => f.write_str("action is not of the kind the action space holds"),
            EnvError::ObsBufferLen { expected, got } => {
                write!(
                    f,
                    "observation buffer has length {got}, expected {expected}"
                )
            }
            EnvError::StateLen { expected, got } => {
                write!(f, "state has length {got}, expected {expected}")
            }
            EnvError::NoState => f.write_str("this environment has no float64 state to set"),
            EnvError::NotReset => f.write_str("step called before reset"),
            EnvError::EpisodeOver => {
                f.write_str("step called after the episode ended; call reset first")
            }
        }
    }
}

impl core::error::Error for EnvError {}

/// An environment as `gymnasium.make(id)` builds it: dynamics, `TimeLimit` truncation and
/// the order "reset before step". Observations go into a caller's `&mut [f32]` of length
/// [`Environment::obs_dim`], so nothing allocates.
///
/// A user's own environment is a [`Task`] wrapped in [`super::TimeLimit`]. Here a motor
/// whose speed follows the commanded voltage, rewarded for staying near a target speed,
/// 100 steps per episode:
///
/// ```
/// use gairl_core::env::{Action, EnvError, Environment, Space, Step, Task, TimeLimit};
///
/// /// First-order motor model: `w' = w + dt * (k * u - w) / tau`, `u` in {-1, 0, +1} volts.
/// #[derive(Clone, Copy, Default)]
/// struct Motor {
///     state: [f64; 1],
/// }
///
/// impl Task for Motor {
///     fn obs_dim(&self) -> usize {
///         1
///     }
///     fn action_space(&self) -> Space<'_> {
///         Space::Discrete(3)
///     }
///     fn reset_with(&mut self, sampler: &mut dyn FnMut() -> f64) {
///         self.state = [-1.0 + 2.0 * sampler()];
///     }
///     fn step(&mut self, action: Action<'_>) -> Result<Step, EnvError> {
///         let Action::Discrete(a) = action else {
///             return Err(EnvError::ActionKind);
///         };
///         let u = a.min(2) as f64 - 1.0; // TimeLimit has checked a < 3
///         let [w] = self.state;
///         let w = w + 0.01 * (2.0 * u - w) / 0.05;
///         self.state = [w];
///         let error = w - 0.5;
///         Ok(Step { reward: -(error * error), terminated: false, truncated: false })
///     }
///     fn observe(&self, obs_out: &mut [f32]) {
///         obs_out.iter_mut().zip(self.state).for_each(|(o, s)| *o = s as f32);
///     }
///     fn state(&self) -> &[f64] {
///         &self.state
///     }
///     fn set_state(&mut self, state: &[f64]) -> Result<(), EnvError> {
///         self.state = state
///             .try_into()
///             .map_err(|_| EnvError::StateLen { expected: 1, got: state.len() })?;
///         Ok(())
///     }
/// }
///
/// let mut env = TimeLimit::new(Motor::default(), 100);
/// let mut rng = env.reset_seeded(7); // Gymnasium's reset(seed=7) draw
/// let mut obs = [0.0f32; 1];
/// let mut steps = 0;
/// loop {
///     let push = if obs[0] < 0.5 { 2 } else { 0 };
///     let step = env.step(Action::Discrete(push), &mut obs)?;
///     steps += 1;
///     if step.done() {
///         assert!(step.truncated && !step.terminated);
///         break;
///     }
/// }
/// assert_eq!(steps, 100);
/// assert_eq!(env.step(Action::Discrete(1), &mut obs), Err(EnvError::EpisodeOver));
/// env.reset_with(&mut || rng.next_f64()); // Gymnasium's next reset() without a seed
/// # Ok::<(), EnvError>(())
/// ```
pub trait Environment {
    /// Length of the float32 observation.
    fn obs_dim(&self) -> usize;

    /// The actions [`Environment::step`] accepts.
    fn action_space(&self) -> Space<'_>;

    /// The registered `max_episode_steps`, where `TimeLimit` truncates.
    fn max_episode_steps(&self) -> u32;

    /// Starts an episode with the task's reset draw, taking doubles in [0, 1) from
    /// `sampler` exactly as numpy's `Generator.random()` gives them.
    fn reset_with(&mut self, sampler: &mut dyn FnMut() -> f64);

    /// Gymnasium's `env.reset(seed=seed)`. Returns the env's generator after the draw, so
    /// that `reset_with(&mut || rng.next_f64())` continues as `env.reset()` would.
    fn reset_seeded(&mut self, seed: u64) -> Pcg64 {
        let mut rng = Pcg64::from_seed_sequence(seed);
        self.reset_with(&mut || rng.next_f64());
        rng
    }

    /// Starts an episode at an exact float64 state (`env.unwrapped.state`).
    fn reset_to_state(&mut self, state: &[f64]) -> Result<(), EnvError>;

    /// Applies `action`, writes the new observation into `obs_out` and reports reward and
    /// episode end. Errors (checked in this order: episode state, buffer length, action)
    /// leave the environment unchanged.
    fn step(&mut self, action: Action<'_>, obs_out: &mut [f32]) -> Result<Step, EnvError>;

    /// Writes the current observation into `obs_out` (length [`Environment::obs_dim`]).
    fn observe(&self, obs_out: &mut [f32]) -> Result<(), EnvError>;

    /// The float64 state (`env.unwrapped.state`); empty for a task without one.
    fn state(&self) -> &[f64];

    /// Steps taken since the last reset (`TimeLimit._elapsed_steps`).
    fn elapsed_steps(&self) -> u32;

    /// True once the episode has terminated or been truncated, until the next reset.
    fn episode_over(&self) -> bool;
}

/// The raw dynamics of a task, Gymnasium's unwrapped env: no time limit, no episode order.
/// [`super::TimeLimit`] adds both, checks buffer lengths and actions against
/// [`Task::action_space`] before calling in, and so makes any `Task` an [`Environment`].
pub trait Task {
    /// Length of the float32 observation.
    fn obs_dim(&self) -> usize;

    /// The actions [`Task::step`] accepts.
    fn action_space(&self) -> Space<'_>;

    /// Draws a start state from doubles in [0, 1) given by `sampler`.
    fn reset_with(&mut self, sampler: &mut dyn FnMut() -> f64);

    /// One step of the dynamics with an action that fits [`Task::action_space`]; reports
    /// `truncated` only if the task itself truncates (Gymnasium's classic tasks never do).
    /// May still refuse an action, leaving the task unchanged; must not panic.
    fn step(&mut self, action: Action<'_>) -> Result<Step, EnvError>;

    /// Writes the observation into `obs_out`, which is [`Task::obs_dim`] long.
    fn observe(&self, obs_out: &mut [f32]);

    /// The float64 state, where the task has one.
    fn state(&self) -> &[f64] {
        &[]
    }

    /// Sets the float64 state, refusing a wrong length (and leaving the task unchanged).
    fn set_state(&mut self, state: &[f64]) -> Result<(), EnvError> {
        let _ = state;
        Err(EnvError::NoState)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn space_checks_kind_index_and_length() {
        let d = Space::Discrete(3);
        assert_eq!(d.n_actions(), Some(3));
        assert_eq!(d.check(Action::Discrete(2)), Ok(()));
        assert_eq!(
            d.check(Action::Discrete(3)),
            Err(EnvError::BadAction {
                action: 3,
                n_actions: 3
            })
        );
        assert_eq!(
            d.check(Action::Continuous(&[0.0])),
            Err(EnvError::ActionKind)
        );
        let b = Space::Box {
            low: &[-2.0],
            high: &[2.0],
        };
        assert_eq!(b.n_actions(), None);
        // Out of bounds is the task's to clip; only the length is checked.
        assert_eq!(b.check(Action::Continuous(&[9.0])), Ok(()));
        assert_eq!(
            b.check(Action::Continuous(&[0.0, 0.0])),
            Err(EnvError::ActionLen {
                expected: 1,
                got: 2
            })
        );
        assert_eq!(b.check(Action::Discrete(0)), Err(EnvError::ActionKind));
    }

    #[test]
    fn error_messages_are_nonempty() {
        use core::fmt::Write;
        struct Len(usize);
        impl Write for Len {
            fn write_str(&mut self, s: &str) -> core::fmt::Result {
                self.0 += s.len();
                Ok(())
            }
        }
        let errors = [
            EnvError::BadAction {
                action: 2,
                n_actions: 2,
            },
            EnvError::ActionLen {
                expected: 1,
                got: 2,
            },
            EnvError::ActionKind,
            EnvError::ObsBufferLen {
                expected: 4,
                got: 2,
            },
            EnvError::StateLen {
                expected: 2,
                got: 4,
            },
            EnvError::NoState,
            EnvError::NotReset,
            EnvError::EpisodeOver,
        ];
        for e in errors {
            let mut n = Len(0);
            write!(n, "{e}").unwrap();
            assert!(n.0 > 10);
        }
    }
}
