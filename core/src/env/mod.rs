//! Environments bit-identical to Gymnasium's `gymnasium.make(ID)`, behind one interface.
//!
//! [`Environment`] is what every caller steps; [`Task`] is the raw dynamics, which
//! [`TimeLimit`] wraps into an [`Environment`] (action checking, the order "reset before
//! step", truncation, seeded resets through [`Pcg64`]). [`CartPole`], [`MountainCar`] and
//! [`Acrobot`] are the raw float64 dynamics of the registered [`EnvId`]s, which [`Env`] builds.
//! [`Pendulum`] and [`MountainCarContinuous`] are continuous-action [`Task`]s
//! (`Space::Box`), each with its Gymnasium time limit (`Pendulum::v1`,
//! `MountainCarContinuous::v0`), registered as [`EnvId::PendulumV1`] and
//! [`EnvId::MountainCarContinuousV0`]. [`variant`] holds the registered discrete tasks with
//! other constants (e.g. `cartpole-v0.long-pole`).
//! Observations are written into a caller's `&mut [f32]`, so nothing allocates.

pub mod acrobot;
pub mod cartpole;
mod environment;
pub mod mountaincar;
pub mod mountaincar_continuous;
pub mod pendulum;
pub mod seeding;
mod time_limit;
pub mod variant;

pub use acrobot::Acrobot;
pub use cartpole::CartPole;
pub use environment::{Action, EnvError, Environment, Space, Step, Task};
pub use mountaincar::{MountainCar, Push};
pub use mountaincar_continuous::MountainCarContinuous;
pub use pendulum::Pendulum;
pub use seeding::{Pcg64, SeedSequence};
pub use time_limit::TimeLimit;

/// Longest observation of any [`EnvId`] (Acrobot's 6).
pub const MAX_OBS: usize = 6;

/// A registered Gymnasium environment.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum EnvId {
    /// `CartPole-v0`: 200-step limit, solved at 195.
    CartPoleV0,
    /// `CartPole-v1`: 500-step limit, solved at 475.
    CartPoleV1,
    /// `MountainCar-v0`: 200-step limit, solved at -110.
    MountainCarV0,
    /// `Acrobot-v1`: 500-step limit, solved at -100.
    AcrobotV1,
    /// `Pendulum-v1`: one continuous torque in `[-2, 2]`, 200-step limit, no registered
    /// threshold.
    PendulumV1,
    /// `MountainCarContinuous-v0`: one continuous force in `[-1, 1]`, 999-step limit,
    /// solved at 90.
    MountainCarContinuousV0,
}

impl EnvId {
    /// Every environment, in declaration order.
    pub const ALL: [EnvId; 6] = [
        EnvId::CartPoleV0,
        EnvId::CartPoleV1,
        EnvId::MountainCarV0,
        EnvId::AcrobotV1,
        EnvId::PendulumV1,
        EnvId::MountainCarContinuousV0,
    ];

    /// The environments with discrete actions, in declaration order.
    pub const DISCRETE: [EnvId; 4] = [
        EnvId::CartPoleV0,
        EnvId::CartPoleV1,
        EnvId::MountainCarV0,
        EnvId::AcrobotV1,
    ];

    /// gairl's lower-case name: `"cartpole-v0"`, `"cartpole-v1"`, `"mountaincar-v0"`,
    /// `"acrobot-v1"`, `"pendulum-v1"` or `"mountaincar-continuous-v0"`.
    pub fn name(&self) -> &'static str {
        match self {
            EnvId::CartPoleV0 => "cartpole-v0",
            EnvId::CartPoleV1 => "cartpole-v1",
            EnvId::MountainCarV0 => "mountaincar-v0",
            EnvId::AcrobotV1 => "acrobot-v1",
            EnvId::PendulumV1 => "pendulum-v1",
            EnvId::MountainCarContinuousV0 => "mountaincar-continuous-v0",
        }
    }

    /// Gymnasium's id: `"CartPole-v0"`, `"CartPole-v1"`, `"MountainCar-v0"`, `"Acrobot-v1"`,
    /// `"Pendulum-v1"` or `"MountainCarContinuous-v0"`.
    pub fn gym_id(&self) -> &'static str {
        match self {
            EnvId::CartPoleV0 => "CartPole-v0",
            EnvId::CartPoleV1 => "CartPole-v1",
            EnvId::MountainCarV0 => "MountainCar-v0",
            EnvId::AcrobotV1 => "Acrobot-v1",
            EnvId::PendulumV1 => "Pendulum-v1",
            EnvId::MountainCarContinuousV0 => "MountainCarContinuous-v0",
        }
    }

    /// The environment named `s`, ignoring ASCII case; accepts both [`EnvId::name`] and
    /// [`EnvId::gym_id`] (they differ in case, and MountainCarContinuous's also in the
    /// hyphen gairl's name adds).
    pub fn parse(s: &str) -> Option<EnvId> {
        EnvId::ALL
            .into_iter()
            .find(|id| s.eq_ignore_ascii_case(id.name()) || s.eq_ignore_ascii_case(id.gym_id()))
    }

    /// `true` for a continuous (`Space::Box`) action space.
    pub fn is_continuous(&self) -> bool {
        self.action_dim().is_some()
    }

    /// Dimensions of a continuous action (`None` for discrete actions).
    pub fn action_dim(&self) -> Option<usize> {
        match self {
            EnvId::PendulumV1 => Some(pendulum::ACTION_DIM),
            EnvId::MountainCarContinuousV0 => Some(mountaincar_continuous::ACTION_DIM),
            _ => None,
        }
    }

    /// The bounds `(low, high)` of a continuous action, one value per dimension, as the
    /// environment's `action_space` gives them (`None` for discrete actions).
    pub fn action_bounds(&self) -> Option<(&'static [f32], &'static [f32])> {
        match self {
            EnvId::PendulumV1 => Some((&pendulum::ACTION_LOW, &pendulum::ACTION_HIGH)),
            EnvId::MountainCarContinuousV0 => Some((
                &mountaincar_continuous::ACTION_LOW,
                &mountaincar_continuous::ACTION_HIGH,
            )),
            _ => None,
        }
    }

    /// Length of the observation vector (4, 2, 6 or 3; Acrobot's float64 state has 4,
    /// Pendulum's 2).
    pub fn obs_dim(&self) -> usize {
        match self {
            EnvId::CartPoleV0 | EnvId::CartPoleV1 => cartpole::OBS_DIM,
            EnvId::MountainCarV0 => mountaincar::OBS_DIM,
            EnvId::AcrobotV1 => acrobot::OBS_DIM,
            EnvId::PendulumV1 => pendulum::OBS_DIM,
            EnvId::MountainCarContinuousV0 => mountaincar_continuous::OBS_DIM,
        }
    }

    /// Number of discrete actions (2 or 3; 0 for a continuous action space, see
    /// [`EnvId::action_dim`]).
    pub fn n_actions(&self) -> usize {
        match self {
            EnvId::CartPoleV0 | EnvId::CartPoleV1 => cartpole::N_ACTIONS,
            EnvId::MountainCarV0 => mountaincar::N_ACTIONS,
            EnvId::AcrobotV1 => acrobot::N_ACTIONS,
            EnvId::PendulumV1 | EnvId::MountainCarContinuousV0 => 0,
        }
    }

    /// The registered `max_episode_steps`, where `TimeLimit` truncates.
    pub fn max_episode_steps(&self) -> u32 {
        match self {
            EnvId::CartPoleV0 => 200,
            EnvId::CartPoleV1 => 500,
            EnvId::MountainCarV0 => 200,
            EnvId::AcrobotV1 => acrobot::MAX_EPISODE_STEPS,
            EnvId::PendulumV1 => pendulum::MAX_EPISODE_STEPS,
            EnvId::MountainCarContinuousV0 => mountaincar_continuous::MAX_EPISODE_STEPS,
        }
    }

    /// The registered `reward_threshold` (mean return counted as solved). Pendulum-v1
    /// registers none; its value here, -200, is the target gairl's issue 13 sets (the
    /// rl-baselines3-zoo TRPO agent scores -174.6).
    pub fn reward_threshold(&self) -> f64 {
        match self {
            EnvId::CartPoleV0 => 195.0,
            EnvId::CartPoleV1 => 475.0,
            EnvId::MountainCarV0 => -110.0,
            EnvId::AcrobotV1 => acrobot::REWARD_THRESHOLD,
            EnvId::PendulumV1 => -200.0,
            EnvId::MountainCarContinuousV0 => mountaincar_continuous::REWARD_THRESHOLD,
        }
    }
}

/// The sine, cosine and power the dynamics call (the power for `x**2`: Acrobot's, Pendulum's
/// costs and MountainCarContinuous's reward).
///
/// [`Trig::LIBM`] (the default) gives the same bits on every target, which is what the
/// trainer and the firmware use. Gymnasium calls the platform's libm (glibc on Linux), whose
/// results differ from `libm`'s by one ulp on a few percent of inputs and also vary with
/// the CPU (glibc picks an FMA or a plain code path at run time); glibc's `pow(x, 2)` is not
/// always `x * x` either. A std program that wants Gymnasium's trajectories seed for seed
/// on its own machine passes the platform's functions, e.g.
/// `Trig { sin: f64::sin, cos: f64::cos, pow: f64::powf }` (keep the compiler from turning
/// `powf(x, 2.0)` into `x * x`, e.g. with `std::hint::black_box` on the exponent).
#[derive(Clone, Copy, Debug)]
pub struct Trig {
    /// Sine.
    pub sin: fn(f64) -> f64,
    /// Cosine.
    pub cos: fn(f64) -> f64,
    /// `pow(x, y)`; called with `y = 2` only.
    pub pow: fn(f64, f64) -> f64,
}

impl Trig {
    /// The `libm` crate's `sin`, `cos` and `pow`: bit-identical on every target
    /// (`libm::pow(x, 2.0)` is exactly `x * x`).
    pub const LIBM: Trig = Trig {
        sin: libm::sin,
        cos: libm::cos,
        pow: libm::pow,
    };
}

impl Default for Trig {
    fn default() -> Self {
        Trig::LIBM
    }
}

/// The dynamics of a registered environment, as one [`Task`].
#[derive(Clone, Copy, Debug)]
enum Dynamics {
    CartPole(CartPole),
    MountainCar(MountainCar),
    /// Acrobot carries its own [`Trig`]; its observation is not its state.
    Acrobot(Acrobot),
    /// Continuous torque; carries its own [`Trig`]; its observation is not its state.
    Pendulum(Pendulum),
    /// Continuous force; carries its own [`Trig`].
    MountainCarContinuous(MountainCarContinuous),
}

impl Dynamics {
    /// The dynamics that are their own [`Task`] (everything but CartPole and MountainCar,
    /// which `Builtin` steps with its [`Trig`]).
    fn as_task(&mut self) -> Option<&mut dyn Task> {
        match self {
            Dynamics::Acrobot(a) => Some(a),
            Dynamics::Pendulum(p) => Some(p),
            Dynamics::MountainCarContinuous(m) => Some(m),
            Dynamics::CartPole(_) | Dynamics::MountainCar(_) => None,
        }
    }
}

/// A registered environment's dynamics with the trigonometry they call.
#[derive(Clone, Copy, Debug)]
struct Builtin {
    dynamics: Dynamics,
    trig: Trig,
}

impl Task for Builtin {
    fn obs_dim(&self) -> usize {
        match self.dynamics {
            Dynamics::CartPole(_) => cartpole::OBS_DIM,
            Dynamics::MountainCar(_) => mountaincar::OBS_DIM,
            Dynamics::Acrobot(_) => acrobot::OBS_DIM,
            Dynamics::Pendulum(_) => pendulum::OBS_DIM,
            Dynamics::MountainCarContinuous(_) => mountaincar_continuous::OBS_DIM,
        }
    }

    fn action_space(&self) -> Space<'_> {
        match &self.dynamics {
            Dynamics::CartPole(_) => Space::Discrete(cartpole::N_ACTIONS),
            Dynamics::MountainCar(_) => Space::Discrete(mountaincar::N_ACTIONS),
            Dynamics::Acrobot(_) => Space::Discrete(acrobot::N_ACTIONS),
            Dynamics::Pendulum(p) => p.action_space(),
            Dynamics::MountainCarContinuous(m) => m.action_space(),
        }
    }

    fn reset_with(&mut self, sampler: &mut dyn FnMut() -> f64) {
        if let Some(task) = self.dynamics.as_task() {
            return task.reset_with(sampler);
        }
        self.dynamics = match self.dynamics {
            Dynamics::CartPole(_) => Dynamics::CartPole(CartPole::reset_with(sampler)),
            Dynamics::MountainCar(_) => Dynamics::MountainCar(MountainCar::reset_with(sampler)),
            other => other,
        };
    }

    fn step(&mut self, action: Action<'_>) -> Result<Step, EnvError> {
        self.action_space().check(action)?;
        if let Some(task) = self.dynamics.as_task() {
            return task.step(action);
        }
        let index = match action {
            Action::Discrete(a) => a,
            Action::Continuous(_) => return Err(EnvError::ActionKind),
        };
        let (reward, terminated) = match &mut self.dynamics {
            Dynamics::CartPole(cp) => (cartpole::REWARD, cp.step_with(index == 1, self.trig)),
            Dynamics::MountainCar(mc) => {
                let push = Push::from_index(index).ok_or(EnvError::BadAction {
                    action: index,
                    n_actions: mountaincar::N_ACTIONS,
                })?;
                (mountaincar::REWARD, mc.step_with(push, self.trig))
            }
            _ => return Err(EnvError::ActionKind),
        };
        Ok(Step {
            reward,
            terminated,
            truncated: false,
        })
    }

    fn observe(&self, obs_out: &mut [f32]) {
        match &self.dynamics {
            Dynamics::Acrobot(a) => a.observe(obs_out),
            Dynamics::Pendulum(p) => p.observe(obs_out),
            Dynamics::MountainCarContinuous(m) => m.observe(obs_out),
            Dynamics::CartPole(_) | Dynamics::MountainCar(_) => {
                for (o, &s) in obs_out.iter_mut().zip(self.state()) {
                    // Round to nearest, as numpy's float64 -> float32 cast.
                    *o = s as f32;
                }
            }
        }
    }

    fn state(&self) -> &[f64] {
        match &self.dynamics {
            Dynamics::CartPole(cp) => &cp.state,
            Dynamics::MountainCar(mc) => &mc.state,
            Dynamics::Acrobot(a) => &a.state,
            Dynamics::Pendulum(p) => &p.state,
            Dynamics::MountainCarContinuous(m) => &m.state,
        }
    }

    fn set_state(&mut self, state: &[f64]) -> Result<(), EnvError> {
        let bad_len = EnvError::StateLen {
            expected: self.obs_dim(),
            got: state.len(),
        };
        if let Some(task) = self.dynamics.as_task() {
            return task.set_state(state);
        }
        match &mut self.dynamics {
            Dynamics::CartPole(cp) => cp.state = state.try_into().map_err(|_| bad_len)?,
            Dynamics::MountainCar(mc) => mc.state = state.try_into().map_err(|_| bad_len)?,
            _ => {}
        }
        Ok(())
    }
}

/// A registered environment as `gymnasium.make(id)` builds it: an [`Environment`] over
/// the id's dynamics with its `TimeLimit`.
#[derive(Clone, Copy, Debug)]
pub struct Env {
    id: EnvId,
    inner: TimeLimit<Builtin>,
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
            EnvId::AcrobotV1 => Dynamics::Acrobot(Acrobot::new([0.0; acrobot::STATE_DIM], trig)),
            EnvId::PendulumV1 => {
                Dynamics::Pendulum(Pendulum::new([0.0; pendulum::STATE_DIM], trig))
            }
            EnvId::MountainCarContinuousV0 => Dynamics::MountainCarContinuous(
                MountainCarContinuous::new([0.0; mountaincar_continuous::OBS_DIM], trig),
            ),
        };
        let task = Builtin { dynamics, trig };
        Env {
            id,
            inner: TimeLimit::new(task, id.max_episode_steps()),
        }
    }

    /// Which environment this is.
    pub fn id(&self) -> EnvId {
        self.id
    }
}

/// Every call goes to the [`TimeLimit`] around the id's dynamics.
impl Environment for Env {
    fn obs_dim(&self) -> usize {
        self.inner.obs_dim()
    }

    fn action_space(&self) -> Space<'_> {
        self.inner.action_space()
    }

    fn max_episode_steps(&self) -> u32 {
        self.inner.max_episode_steps()
    }

    fn reset_with(&mut self, sampler: &mut dyn FnMut() -> f64) {
        self.inner.reset_with(sampler);
    }

    fn reset_to_state(&mut self, state: &[f64]) -> Result<(), EnvError> {
        self.inner.reset_to_state(state)
    }

    fn step(&mut self, action: Action<'_>, obs_out: &mut [f32]) -> Result<Step, EnvError> {
        self.inner.step(action, obs_out)
    }

    fn observe(&self, obs_out: &mut [f32]) -> Result<(), EnvError> {
        self.inner.observe(obs_out)
    }

    fn state(&self) -> &[f64] {
        self.inner.state()
    }

    fn elapsed_steps(&self) -> u32 {
        self.inner.elapsed_steps()
    }

    fn episode_over(&self) -> bool {
        self.inner.episode_over()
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

    fn same_bits(a: &[f64], b: &[f64]) -> bool {
        a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits())
    }

    #[test]
    fn registered_acrobot_is_the_acrobot_task() {
        // Env(AcrobotV1) and Acrobot::v1 step in lockstep, bit for bit, through an episode.
        let mut env = Env::new(EnvId::AcrobotV1);
        let mut task = Acrobot::v1(Trig::LIBM);
        env.reset_seeded(3);
        task.reset_seeded(3);
        let (mut a, mut b) = ([0.0f32; 6], [0.0f32; 6]);
        assert_eq!(env.observe(&mut a), task.observe(&mut b));
        for t in 0..500usize {
            let action = Action::Discrete(if env.state()[3] > 0.0 { 2 } else { t % 3 });
            let (sa, sb) = (env.step(action, &mut a), task.step(action, &mut b));
            assert_eq!(sa, sb);
            assert_eq!(a.map(f32::to_bits), b.map(f32::to_bits));
            assert!(same_bits(env.state(), task.state()));
            if sa.unwrap().done() {
                break;
            }
        }
        assert_eq!(env.obs_dim(), MAX_OBS);
        assert_eq!(
            env.reset_to_state(&[0.0; 6]),
            Err(EnvError::StateLen {
                expected: 4,
                got: 6
            })
        );
    }

    #[test]
    fn step_before_reset_is_refused() {
        let mut env = Env::new(EnvId::CartPoleV1);
        assert_eq!(
            env.step(Action::Discrete(0), &mut [0.0; 4]),
            Err(EnvError::NotReset)
        );
    }

    #[test]
    fn bad_action_is_refused_and_changes_nothing() {
        for id in [EnvId::PendulumV1, EnvId::MountainCarContinuousV0] {
            let mut env = Env::new(id);
            env.reset_seeded(0);
            let before = env;
            let mut obs = [0.0; MAX_OBS];
            let obs = obs.get_mut(..id.obs_dim()).unwrap();
            let kind = env.step(Action::Discrete(0), obs);
            assert_eq!(kind, Err(EnvError::ActionKind));
            let len = env.step(Action::Continuous(&[0.0, 0.0]), obs);
            assert!(matches!(len, Err(EnvError::ActionLen { .. })), "{len:?}");
            assert!(same_env(&env, &before));
        }
        for id in EnvId::DISCRETE {
            let mut env = Env::new(id);
            env.reset_seeded(0);
            let before = env;
            let n = id.n_actions();
            let mut obs = [0.0; MAX_OBS];
            let obs = obs.get_mut(..id.obs_dim()).unwrap();
            for action in [n, n + 1, usize::MAX] {
                assert_eq!(
                    env.step(Action::Discrete(action), obs),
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
        assert_eq!(env.step(Action::Discrete(1), &mut [0.0; 4]), Err(want));
        assert_eq!(env.observe(&mut [0.0; 4]), Err(want));
        assert_eq!(
            env.observe(&mut []),
            Err(EnvError::ObsBufferLen {
                expected: 2,
                got: 0
            })
        );
        assert!(same_env(&env, &before));
        assert!(env.step(Action::Discrete(1), &mut [0.0; 2]).is_ok());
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
        assert_eq!(
            env.step(Action::Discrete(0), &mut [0.0; 4]),
            Err(EnvError::NotReset)
        );
    }

    #[test]
    fn step_after_episode_end_is_refused() {
        // Termination: a CartPole started past the angle threshold.
        let mut env = Env::new(EnvId::CartPoleV1);
        env.reset_to_state(&[0.0, 0.0, 0.3, 0.0]).unwrap();
        let mut obs = [0.0; 4];
        let s = env.step(Action::Discrete(1), &mut obs).unwrap();
        assert!(s.terminated && !s.truncated && s.reward == 1.0);
        assert_eq!(
            env.step(Action::Discrete(1), &mut obs),
            Err(EnvError::EpisodeOver)
        );
        // Truncation: MountainCar never reaches the goal by coasting.
        let mut env = Env::new(EnvId::MountainCarV0);
        env.reset_seeded(0);
        let mut obs = [0.0; 2];
        for t in 1..=200 {
            let s = env.step(Action::Discrete(1), &mut obs).unwrap();
            assert_eq!(s.truncated, t == 200);
            assert!(!s.terminated);
        }
        assert!(env.episode_over());
        assert_eq!(
            env.step(Action::Discrete(1), &mut obs),
            Err(EnvError::EpisodeOver)
        );
        env.reset_seeded(0);
        assert_eq!(env.elapsed_steps(), 0);
        assert!(env.step(Action::Discrete(1), &mut obs).is_ok());
    }
}
