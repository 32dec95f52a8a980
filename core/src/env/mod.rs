//! CartPole and MountainCar, bit-identical to Gymnasium's `gymnasium.make(ID)`.
//!
//! [`CartPole`] and [`MountainCar`] are the raw float64 dynamics. [`Env`] adds what
//! `gymnasium.make` wraps around them: action checking, the order "reset before step", the
//! `TimeLimit` truncation and seeded resets through [`Pcg64`]. Observations are written into
//! a caller's `&mut [f32]` of length [`EnvId::obs_dim`], so nothing allocates.

pub mod cartpole;
pub mod mountaincar;
pub mod seeding;

pub use cartpole::CartPole;
pub use mountaincar::{MountainCar, Push};
pub use seeding::{Pcg64, SeedSequence};

/// Longest observation of any environment here (CartPole's 4).
pub const MAX_OBS: usize = 4;

/// A registered Gymnasium environment.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum EnvId {
    /// `CartPole-v0`: 200-step limit, solved at 195.
    CartPoleV0,
    /// `CartPole-v1`: 500-step limit, solved at 475.
    CartPoleV1,
    /// `MountainCar-v0`: 200-step limit, solved at -110.
    MountainCarV0,
}

impl EnvId {
    /// Every environment, in declaration order.
    pub const ALL: [EnvId; 3] = [EnvId::CartPoleV0, EnvId::CartPoleV1, EnvId::MountainCarV0];

    /// gairl's lower-case name: `"cartpole-v0"`, `"cartpole-v1"` or `"mountaincar-v0"`.
    pub fn name(&self) -> &'static str {
        match self {
            EnvId::CartPoleV0 => "cartpole-v0",
            EnvId::CartPoleV1 => "cartpole-v1",
            EnvId::MountainCarV0 => "mountaincar-v0",
        }
    }

    /// Gymnasium's id: `"CartPole-v0"`, `"CartPole-v1"` or `"MountainCar-v0"`.
    pub fn gym_id(&self) -> &'static str {
        match self {
            EnvId::CartPoleV0 => "CartPole-v0",
            EnvId::CartPoleV1 => "CartPole-v1",
            EnvId::MountainCarV0 => "MountainCar-v0",
        }
    }

    /// The environment named `s`, ignoring ASCII case; accepts both [`EnvId::name`] and
    /// [`EnvId::gym_id`] (they differ only in case).
    pub fn parse(s: &str) -> Option<EnvId> {
        EnvId::ALL
            .into_iter()
            .find(|id| s.eq_ignore_ascii_case(id.name()))
    }

    /// Length of the state and observation vectors (4 or 2).
    pub fn obs_dim(&self) -> usize {
        match self {
            EnvId::CartPoleV0 | EnvId::CartPoleV1 => cartpole::OBS_DIM,
            EnvId::MountainCarV0 => mountaincar::OBS_DIM,
        }
    }

    /// Number of discrete actions (2 or 3).
    pub fn n_actions(&self) -> usize {
        match self {
            EnvId::CartPoleV0 | EnvId::CartPoleV1 => cartpole::N_ACTIONS,
            EnvId::MountainCarV0 => mountaincar::N_ACTIONS,
        }
    }

    /// The registered `max_episode_steps`, where `TimeLimit` truncates.
    pub fn max_episode_steps(&self) -> u32 {
        match self {
            EnvId::CartPoleV0 => 200,
            EnvId::CartPoleV1 => 500,
            EnvId::MountainCarV0 => 200,
        }
    }

    /// The registered `reward_threshold` (mean return counted as solved).
    pub fn reward_threshold(&self) -> f64 {
        match self {
            EnvId::CartPoleV0 => 195.0,
            EnvId::CartPoleV1 => 475.0,
            EnvId::MountainCarV0 => -110.0,
        }
    }
}

/// Why an [`Env`] call was refused. A refused call leaves the environment unchanged.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum EnvError {
    /// The action index is not below [`EnvId::n_actions`].
    BadAction {
        /// The action passed.
        action: usize,
        /// Number of valid actions.
        n_actions: usize,
    },
    /// The observation buffer's length is not [`EnvId::obs_dim`].
    ObsBufferLen {
        /// Required length.
        expected: usize,
        /// Length passed.
        got: usize,
    },
    /// The state passed to [`Env::reset_to_state`] is not [`EnvId::obs_dim`] long.
    StateLen {
        /// Required length.
        expected: usize,
        /// Length passed.
        got: usize,
    },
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
            EnvError::ObsBufferLen { expected, got } => {
                write!(
                    f,
                    "observation buffer has length {got}, expected {expected}"
                )
            }
            EnvError::StateLen { expected, got } => {
                write!(f, "state has length {got}, expected {expected}")
            }
            EnvError::NotReset => f.write_str("step called before reset"),
            EnvError::EpisodeOver => {
                f.write_str("step called after the episode ended; call reset first")
            }
        }
    }
}

impl core::error::Error for EnvError {}

/// What one [`Env::step`] returns besides the observation.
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

/// The dynamics behind an [`Env`].
#[derive(Clone, Copy, Debug, PartialEq)]
enum Dynamics {
    CartPole(CartPole),
    MountainCar(MountainCar),
}

/// Where an [`Env`] is in its episode.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Phase {
    NotReset,
    Running,
    Over,
}

/// An environment as `gymnasium.make(id)` builds it: dynamics plus `TimeLimit` and
/// the reset-before-step order.
#[derive(Clone, Copy, Debug)]
pub struct Env {
    id: EnvId,
    dynamics: Dynamics,
    elapsed: u32,
    phase: Phase,
    trig: Trig,
}

/// The sine and cosine the dynamics call.
///
/// [`Trig::LIBM`] (the default) gives the same bits on every target, which is what the
/// trainer and the firmware use. Gymnasium calls the platform's libm (glibc on Linux), whose
/// results differ from `libm`'s by one ulp on a few percent of inputs and also vary with
/// the CPU (glibc picks an FMA or a plain code path at run time). A std program that wants
/// Gymnasium's trajectories seed for seed on its own machine passes the platform's
/// functions, e.g. `Trig { sin: f64::sin, cos: f64::cos }`.
#[derive(Clone, Copy, Debug)]
pub struct Trig {
    /// Sine.
    pub sin: fn(f64) -> f64,
    /// Cosine.
    pub cos: fn(f64) -> f64,
}

impl Trig {
    /// The `libm` crate's `sin` and `cos`: bit-identical on every target.
    pub const LIBM: Trig = Trig {
        sin: libm::sin,
        cos: libm::cos,
    };
}

impl Default for Trig {
    fn default() -> Self {
        Trig::LIBM
    }
}

impl Env {
    /// A new environment with an all-zero state; it must be reset before `step`.
    pub fn new(id: EnvId) -> Env {
        Env::with_trig(id, Trig::LIBM)
    }

    /// [`Env::new`] with the given sine and cosine (see [`Trig`]).
    pub fn with_trig(id: EnvId, trig: Trig) -> Env {
        let dynamics = match id {
            EnvId::CartPoleV0 | EnvId::CartPoleV1 => Dynamics::CartPole(CartPole::default()),
            EnvId::MountainCarV0 => Dynamics::MountainCar(MountainCar::default()),
        };
        Env {
            id,
            dynamics,
            elapsed: 0,
            phase: Phase::NotReset,
            trig,
        }
    }

    /// Which environment this is.
    pub fn id(&self) -> EnvId {
        self.id
    }

    /// Starts an episode at an exact float64 state of length [`EnvId::obs_dim`].
    pub fn reset_to_state(&mut self, state: &[f64]) -> Result<(), EnvError> {
        let bad_len = EnvError::StateLen {
            expected: self.id.obs_dim(),
            got: state.len(),
        };
        match &mut self.dynamics {
            Dynamics::CartPole(cp) => cp.state = state.try_into().map_err(|_| bad_len)?,
            Dynamics::MountainCar(mc) => mc.state = state.try_into().map_err(|_| bad_len)?,
        }
        self.start();
        Ok(())
    }

    /// Starts an episode with Gymnasium's reset draw, taking doubles in [0, 1) from
    /// `sampler` exactly as numpy's `Generator.random()` would give them (4 for CartPole,
    /// 1 for MountainCar). Keep a [`Pcg64`] and pass its `next_f64` here to emulate
    /// Gymnasium's later `reset()` calls without a seed.
    pub fn reset_with(&mut self, sampler: &mut impl FnMut() -> f64) {
        self.dynamics = match self.dynamics {
            Dynamics::CartPole(_) => Dynamics::CartPole(CartPole::reset_with(sampler)),
            Dynamics::MountainCar(_) => Dynamics::MountainCar(MountainCar::reset_with(sampler)),
        };
        self.start();
    }

    /// Gymnasium's `env.reset(seed=seed)`. Returns the env's generator after the draw,
    /// so that `reset_with(&mut || rng.next_f64())` continues as `env.reset()` would.
    pub fn reset_seeded(&mut self, seed: u64) -> Pcg64 {
        let mut rng = Pcg64::from_seed_sequence(seed);
        self.reset_with(&mut || rng.next_f64());
        rng
    }

    /// Clears the `TimeLimit` counter and opens the episode.
    fn start(&mut self) {
        self.elapsed = 0;
        self.phase = Phase::Running;
    }

    /// Applies `action`, writes the new observation into `obs_out` and reports reward and
    /// episode end. Errors (checked in this order: episode state, buffer length, action)
    /// leave the environment unchanged.
    pub fn step(&mut self, action: usize, obs_out: &mut [f32]) -> Result<Step, EnvError> {
        match self.phase {
            Phase::NotReset => return Err(EnvError::NotReset),
            Phase::Over => return Err(EnvError::EpisodeOver),
            Phase::Running => {}
        }
        let bad_action = EnvError::BadAction {
            action,
            n_actions: self.id.n_actions(),
        };
        self.check_obs_len(obs_out)?;
        let (reward, terminated) = match &mut self.dynamics {
            Dynamics::CartPole(cp) => {
                let push_right = match action {
                    0 => false,
                    1 => true,
                    _ => return Err(bad_action),
                };
                (cartpole::REWARD, cp.step_with(push_right, self.trig))
            }
            Dynamics::MountainCar(mc) => {
                let push = Push::from_index(action).ok_or(bad_action)?;
                (mountaincar::REWARD, mc.step_with(push, self.trig))
            }
        };
        // TimeLimit: count after the step, truncate at the limit whatever `terminated` is.
        self.elapsed = self.elapsed.saturating_add(1);
        let truncated = self.elapsed >= self.id.max_episode_steps();
        if terminated || truncated {
            self.phase = Phase::Over;
        }
        self.observe(obs_out)?;
        Ok(Step {
            reward,
            terminated,
            truncated,
        })
    }

    /// The float64 state (`env.unwrapped.state`), [`EnvId::obs_dim`] values long.
    pub fn state(&self) -> &[f64] {
        match &self.dynamics {
            Dynamics::CartPole(cp) => &cp.state,
            Dynamics::MountainCar(mc) => &mc.state,
        }
    }

    /// Writes the current float32 observation into `obs_out` (length [`EnvId::obs_dim`]).
    pub fn observe(&self, obs_out: &mut [f32]) -> Result<(), EnvError> {
        self.check_obs_len(obs_out)?;
        for (o, &s) in obs_out.iter_mut().zip(self.state()) {
            // Round to nearest, as numpy's float64 -> float32 cast.
            *o = s as f32;
        }
        Ok(())
    }

    /// Steps taken since the last reset (`TimeLimit._elapsed_steps`).
    pub fn elapsed_steps(&self) -> u32 {
        self.elapsed
    }

    /// True once the episode has terminated or been truncated, until the next reset.
    pub fn episode_over(&self) -> bool {
        self.phase == Phase::Over
    }

    /// Refuses an observation buffer of the wrong length.
    fn check_obs_len(&self, obs_out: &[f32]) -> Result<(), EnvError> {
        let expected = self.id.obs_dim();
        if obs_out.len() == expected {
            Ok(())
        } else {
            Err(EnvError::ObsBufferLen {
                expected,
                got: obs_out.len(),
            })
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two environments in the same observable condition, bit for bit.
    fn same_env(a: &Env, b: &Env) -> bool {
        a.id() == b.id()
            && a.elapsed_steps() == b.elapsed_steps()
            && a.episode_over() == b.episode_over()
            && a.state()
                .iter()
                .zip(b.state())
                .all(|(x, y)| x.to_bits() == y.to_bits())
    }

    #[test]
    fn names_parse_back() {
        for id in EnvId::ALL {
            assert_eq!(EnvId::parse(id.name()), Some(id));
            assert_eq!(EnvId::parse(id.gym_id()), Some(id));
        }
        assert_eq!(EnvId::parse("CARTPOLE-V1"), Some(EnvId::CartPoleV1));
        assert_eq!(EnvId::parse("cartpole"), None);
        assert_eq!(EnvId::parse(""), None);
    }

    #[test]
    fn specs_match_registration() {
        assert_eq!(EnvId::CartPoleV0.max_episode_steps(), 200);
        assert_eq!(EnvId::CartPoleV1.max_episode_steps(), 500);
        assert_eq!(EnvId::MountainCarV0.max_episode_steps(), 200);
        assert_eq!(EnvId::MountainCarV0.obs_dim(), 2);
        assert_eq!(EnvId::MountainCarV0.n_actions(), 3);
        assert!(EnvId::ALL.iter().all(|id| id.obs_dim() <= MAX_OBS));
    }

    #[test]
    fn step_before_reset_is_refused() {
        let mut env = Env::new(EnvId::CartPoleV1);
        assert_eq!(env.step(0, &mut [0.0; 4]), Err(EnvError::NotReset));
    }

    #[test]
    fn bad_action_is_refused_and_changes_nothing() {
        for id in EnvId::ALL {
            let mut env = Env::new(id);
            env.reset_seeded(0);
            let before = env;
            let n = id.n_actions();
            let mut obs = [0.0; MAX_OBS];
            let obs = obs.get_mut(..id.obs_dim()).unwrap();
            for action in [n, n + 1, usize::MAX] {
                assert_eq!(
                    env.step(action, obs),
                    Err(EnvError::BadAction {
                        action,
                        n_actions: n
                    })
                );
            }
            assert!(same_env(&env, &before));
        }
    }

    #[test]
    fn obs_buffer_length_is_checked() {
        let mut env = Env::new(EnvId::MountainCarV0);
        env.reset_seeded(1);
        let before = env;
        let want = EnvError::ObsBufferLen {
            expected: 2,
            got: 4,
        };
        assert_eq!(env.step(1, &mut [0.0; 4]), Err(want));
        assert_eq!(env.observe(&mut [0.0; 4]), Err(want));
        assert_eq!(
            env.observe(&mut []),
            Err(EnvError::ObsBufferLen {
                expected: 2,
                got: 0
            })
        );
        assert!(same_env(&env, &before));
        assert!(env.step(1, &mut [0.0; 2]).is_ok());
    }

    #[test]
    fn state_length_is_checked() {
        let mut env = Env::new(EnvId::CartPoleV0);
        assert_eq!(
            env.reset_to_state(&[0.0; 2]),
            Err(EnvError::StateLen {
                expected: 4,
                got: 2
            })
        );
        assert_eq!(env.step(0, &mut [0.0; 4]), Err(EnvError::NotReset));
    }

    #[test]
    fn step_after_episode_end_is_refused() {
        // Termination: a CartPole started past the angle threshold.
        let mut env = Env::new(EnvId::CartPoleV1);
        env.reset_to_state(&[0.0, 0.0, 0.3, 0.0]).unwrap();
        let mut obs = [0.0; 4];
        let s = env.step(1, &mut obs).unwrap();
        assert!(s.terminated && !s.truncated && s.reward == 1.0);
        assert_eq!(env.step(1, &mut obs), Err(EnvError::EpisodeOver));
        // Truncation: MountainCar never reaches the goal by coasting.
        let mut env = Env::new(EnvId::MountainCarV0);
        env.reset_seeded(0);
        let mut obs = [0.0; 2];
        for t in 1..=200 {
            let s = env.step(1, &mut obs).unwrap();
            assert_eq!(s.truncated, t == 200);
            assert!(!s.terminated);
        }
        assert!(env.episode_over());
        assert_eq!(env.step(1, &mut obs), Err(EnvError::EpisodeOver));
        env.reset_seeded(0);
        assert_eq!(env.elapsed_steps(), 0);
        assert!(env.step(1, &mut obs).is_ok());
    }

    #[test]
    fn truncated_even_when_terminated() {
        // A state that terminates on the 200th step of CartPole-v0: both flags are set.
        let mut env = Env::new(EnvId::CartPoleV0);
        env.reset_to_state(&[3.0, 0.0, 0.0, 0.0]).unwrap();
        env.elapsed = 199;
        let s = env.step(0, &mut [0.0; 4]).unwrap();
        assert!(s.terminated && s.truncated);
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
            EnvError::ObsBufferLen {
                expected: 4,
                got: 2,
            },
            EnvError::StateLen {
                expected: 2,
                got: 4,
            },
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
