//! What the trainer knows of the environment it trains on: a registered [`EnvId`], or a
//! user's own [`Environment`] (any [`gairl_core::env::Task`] in a
//! [`gairl_core::env::TimeLimit`]) with a name. [`EnvSource`] is the one value every run
//! function takes, so that a user's crate trains on its own dynamics without touching
//! gairl's source.
//!
//! A user environment is built fresh for every episode by a plain `fn` (so episodes run in
//! parallel without sharing state), or by a capturing factory with an owned name
//! ([`SharedUserEnv`], e.g. the Python bindings' Gymnasium environments), and probed once
//! when the source is made: its
//! observation size, action space and time limit are read from it, never declared twice,
//! and refused here with a clear error when the discrete learners cannot use them.

use crate::data::rollout::{self, Actor, Path};
use crate::limits;
use crate::rng::Rng32;
use anyhow::{Result, bail};
use gairl_core::env::{EnvId, Environment, Space};
use gairl_runtime::ModelEnvSpec;
use std::sync::Arc;

/// A user's environment, as its crate describes it to the trainer.
///
/// ```
/// use gairl_core::env::{Action, EnvError, Environment, Space, Step, Task, TimeLimit};
/// use gairl_trainer::env_source::{EnvSource, UserEnv};
///
/// /// A task that pays 1 per step for action 1, 0 for action 0, for 10 steps.
/// #[derive(Default)]
/// struct Coin;
/// impl Task for Coin {
///     fn obs_dim(&self) -> usize { 1 }
///     fn action_space(&self) -> Space<'_> { Space::Discrete(2) }
///     fn reset_with(&mut self, _: &mut dyn FnMut() -> f64) {}
///     fn step(&mut self, a: Action<'_>) -> Result<Step, EnvError> {
///         let reward = if a == Action::Discrete(1) { 1.0 } else { 0.0 };
///         Ok(Step { reward, terminated: false, truncated: false })
///     }
///     fn observe(&self, obs: &mut [f32]) { obs.fill(0.0) }
/// }
///
/// let source = EnvSource::user(UserEnv {
///     name: "coin-v0",
///     make: || Box::new(TimeLimit::new(Coin, 10)),
///     step_reward_bound: 1.0,
///     reward_threshold: Some(10.0),
/// })?;
/// assert_eq!((source.obs_dim(), source.n_actions(), source.max_episode_steps()), (1, 2, 10));
/// # Ok::<(), anyhow::Error>(())
/// ```
#[derive(Clone, Copy)]
pub struct UserEnv {
    /// The name a model file records: 1 to 64 ASCII letters, digits, `-`, `_`, `.`, and no
    /// registered environment's name.
    pub name: &'static str,
    /// Builds the environment for one episode (it is reset before its first step).
    pub make: fn() -> Box<dyn Environment>,
    /// The largest `|reward|` one step can pay: demonstrations claiming a larger return
    /// per step are refused as not of this environment.
    pub step_reward_bound: f64,
    /// The mean return counted as solved, drawn on the expert's curve (none: no line).
    pub reward_threshold: Option<f64>,
}

impl std::fmt::Debug for UserEnv {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("UserEnv")
            .field("name", &self.name)
            .field("step_reward_bound", &self.step_reward_bound)
            .field("reward_threshold", &self.reward_threshold)
            .finish_non_exhaustive()
    }
}

/// A capturing environment factory (shared by the threads that run episodes).
pub type EnvFactory = Arc<dyn Fn() -> Box<dyn Environment> + Send + Sync>;

/// A user environment built by a capturing factory and named at run time (a [`UserEnv`]
/// needs a plain `fn` and a `&'static str`). [`EnvSource::user_shared`] keeps the name and
/// the factory for the rest of the process (a source is `Copy`), so make one per run, not
/// one per episode; a factory holding big resources should let them go once its run ends.
#[derive(Clone)]
pub struct SharedUserEnv {
    /// The name a model file records (the rules of [`UserEnv::name`]).
    pub name: String,
    /// Builds the environment for one episode (it is reset before its first step).
    pub make: EnvFactory,
    /// As [`UserEnv::step_reward_bound`].
    pub step_reward_bound: f64,
    /// As [`UserEnv::reward_threshold`].
    pub reward_threshold: Option<f64>,
}

/// How a user environment is built: a [`UserEnv`]'s `fn` or a [`SharedUserEnv`]'s
/// factory, kept for the process so that the source stays `Copy`.
#[derive(Clone, Copy)]
enum Make {
    Plain(fn() -> Box<dyn Environment>),
    Shared(&'static EnvFactory),
}

impl Make {
    fn make(self) -> Box<dyn Environment> {
        match self {
            Make::Plain(f) => f(),
            Make::Shared(f) => f(),
        }
    }
}

impl std::fmt::Debug for Make {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Make::Plain(_) => "Plain",
            Make::Shared(_) => "Shared",
        })
    }
}

/// A user environment with the sizes its probe read.
#[derive(Clone, Copy, Debug)]
struct Probed {
    name: &'static str,
    make: Make,
    step_reward_bound: f64,
    reward_threshold: Option<f64>,
    obs_dim: usize,
    n_actions: usize,
    max_episode_steps: u32,
}

#[derive(Clone, Copy, Debug)]
enum Kind {
    Registered(EnvId),
    User(Probed),
}

/// The environment a run trains, records or evaluates on (see the module docs).
#[derive(Clone, Copy, Debug)]
pub struct EnvSource {
    kind: Kind,
}

/// Most observation values of a user environment (the policy's first layer is
/// `obs_dim * hidden` weights; 4096 is far beyond any control task).
pub const MAX_USER_OBS_DIM: usize = 4096;

/// Most discrete actions of a user environment.
pub const MAX_USER_ACTIONS: usize = 4096;

/// Uniformly random episodes a new user environment must run cleanly.
pub const PROBE_EPISODES: u64 = 3;

/// The `Other` stream (major index) of the probe's episodes.
const PROBE_STREAM: u64 = 0x7072_6f62_6521; // "probe!"

impl EnvSource {
    /// A registered environment.
    pub fn registered(id: EnvId) -> EnvSource {
        EnvSource {
            kind: Kind::Registered(id),
        }
    }

    /// A user's environment, probed once: refuses a bad name, a non-discrete action space
    /// (the learners are discrete until continuous actions land), sizes beyond the limits,
    /// a time limit of 0 or above [`limits::MAX_EPISODE_STEPS`], a reward bound that is
    /// not positive and finite, and an environment whose random episodes break (see
    /// [`rollout::run_episode_checked`]).
    pub fn user(user: UserEnv) -> Result<EnvSource> {
        EnvSource::probed(
            user.name,
            Make::Plain(user.make),
            user.step_reward_bound,
            user.reward_threshold,
        )
    }

    /// [`EnvSource::user`] for a [`SharedUserEnv`]: the same checks and probe.
    pub fn user_shared(user: SharedUserEnv) -> Result<EnvSource> {
        // Checked before anything is kept for the process.
        check_name(&user.name)?;
        let name: &'static str = Box::leak(user.name.into_boxed_str());
        let make: &'static EnvFactory = Box::leak(Box::new(user.make));
        EnvSource::probed(
            name,
            Make::Shared(make),
            user.step_reward_bound,
            user.reward_threshold,
        )
    }

    /// Checks and probes a user environment (see [`EnvSource::user`]).
    fn probed(
        name: &'static str,
        make: Make,
        step_reward_bound: f64,
        reward_threshold: Option<f64>,
    ) -> Result<EnvSource> {
        check_name(name)?;
        let env = make.make();
        let n_actions = match env.action_space() {
            Space::Discrete(n) if n >= 1 => n,
            Space::Discrete(_) => bail!("{name}: the action space has no actions"),
            Space::Box { .. } => bail!(
                "{name}: the action space is continuous (Box); the learners (TRPO, BC, GAIRL, MixGan, OptionGan) take discrete actions only for now"
            ),
        };
        let obs_dim = env.obs_dim();
        if obs_dim == 0 {
            bail!("{name}: the observation has no values");
        }
        limits::check_count(&format!("{name}: obs_dim"), obs_dim, MAX_USER_OBS_DIM)?;
        limits::check_count(&format!("{name}: actions"), n_actions, MAX_USER_ACTIONS)?;
        let max_episode_steps = env.max_episode_steps();
        if max_episode_steps == 0 {
            bail!("{name}: max_episode_steps is 0");
        }
        limits::check_count(
            &format!("{name}: max_episode_steps"),
            max_episode_steps as usize,
            limits::MAX_EPISODE_STEPS,
        )?;
        // The probe builds its own environments (a factory may hand out one at a time).
        drop(env);
        if !(step_reward_bound > 0.0 && step_reward_bound.is_finite()) {
            bail!("{name}: step_reward_bound must be positive and finite, got {step_reward_bound}");
        }
        if reward_threshold.is_some_and(|t| !t.is_finite()) {
            bail!("{name}: reward_threshold must be finite");
        }
        let source = EnvSource {
            kind: Kind::User(Probed {
                name,
                make,
                step_reward_bound,
                reward_threshold,
                obs_dim,
                n_actions,
                max_episode_steps,
            }),
        };
        source.probe()?;
        Ok(source)
    }

    /// Runs [`PROBE_EPISODES`] uniformly random episodes of a new user environment, so that
    /// one which breaks at once (a NaN, an observation of another size, an episode that
    /// never ends) is refused before any run writes a file. Their streams are `Other`
    /// streams of seed 0, which no run draws from: training is unchanged by the probe.
    fn probe(&self) -> Result<()> {
        let streams = crate::rng::Streams::new(0);
        for k in 0..PROBE_EPISODES {
            let rng = &mut streams.get(crate::rng::Purpose::Other, PROBE_STREAM, k);
            self.run_unnamed(Actor::Uniform, rng).map_err(|e| {
                anyhow::anyhow!("{}: random episode {k} of the probe: {e}", self.name())
            })?;
        }
        Ok(())
    }

    /// The registered environment, `None` for a user's.
    pub fn id(&self) -> Option<EnvId> {
        match self.kind {
            Kind::Registered(id) => Some(id),
            Kind::User(_) => None,
        }
    }

    /// gairl's name of a registered environment, or the user's name.
    pub fn name(&self) -> &'static str {
        match self.kind {
            Kind::Registered(id) => id.name(),
            Kind::User(p) => p.name,
        }
    }

    /// Length of the observation.
    pub fn obs_dim(&self) -> usize {
        match self.kind {
            Kind::Registered(id) => id.obs_dim(),
            Kind::User(p) => p.obs_dim,
        }
    }

    /// Number of discrete actions (0 for a continuous action space).
    pub fn n_actions(&self) -> usize {
        match self.kind {
            Kind::Registered(id) => id.n_actions(),
            Kind::User(p) => p.n_actions,
        }
    }

    /// Dimensions of a continuous action (`None` for discrete actions; user environments
    /// are discrete).
    pub fn action_dim(&self) -> Option<usize> {
        self.id().and_then(|id| id.action_dim())
    }

    /// `true` for a continuous action space.
    pub fn is_continuous(&self) -> bool {
        self.action_dim().is_some()
    }

    /// Where `TimeLimit` truncates.
    pub fn max_episode_steps(&self) -> u32 {
        match self.kind {
            Kind::Registered(id) => id.max_episode_steps(),
            Kind::User(p) => p.max_episode_steps,
        }
    }

    /// The mean return counted as solved, where there is one.
    pub fn reward_threshold(&self) -> Option<f64> {
        match self.kind {
            Kind::Registered(id) => Some(id.reward_threshold()),
            Kind::User(p) => p.reward_threshold,
        }
    }

    /// The largest `|reward|` of one step (the registered tasks pay a constant).
    pub fn step_reward_bound(&self) -> f64 {
        use gairl_core::env::{acrobot, cartpole, mountaincar, pendulum};
        match self.kind {
            Kind::Registered(EnvId::MountainCarV0) => libm::fabs(mountaincar::REWARD),
            Kind::Registered(EnvId::AcrobotV1) => libm::fabs(acrobot::REWARD),
            // The largest cost: an angle of pi, the speed limit and the torque limit.
            Kind::Registered(EnvId::PendulumV1) => {
                let pi = core::f64::consts::PI;
                pi * pi + 0.1 * pendulum::MAX_SPEED * pendulum::MAX_SPEED + 0.001 * 4.0
            }
            // Unbounded: the action cost is of the unclipped action.
            Kind::Registered(EnvId::MountainCarContinuousV0) => f64::INFINITY,
            Kind::Registered(_) => libm::fabs(cartpole::REWARD),
            Kind::User(p) => p.step_reward_bound,
        }
    }

    /// What a model file records of this environment (a user's: version 3's descriptor).
    pub fn model_env(&self) -> ModelEnvSpec {
        match self.kind {
            Kind::Registered(id) => ModelEnvSpec::Registered(id),
            Kind::User(p) => ModelEnvSpec::User {
                name: p.name.to_string(),
                obs_dim: p.obs_dim,
                n_actions: p.n_actions,
            },
        }
    }

    /// Whether a model trained on `env` is one of this environment: the same registered
    /// id, or a user environment of the same name and sizes.
    pub fn is_model_env(&self, env: &ModelEnvSpec) -> bool {
        match (self.kind, env) {
            (Kind::Registered(id), ModelEnvSpec::Registered(m)) => id == *m,
            (Kind::User(_), ModelEnvSpec::User { .. }) => self.model_env() == *env,
            _ => false,
        }
    }

    /// Runs one episode from a reset drawn from `rng`. A registered environment runs
    /// exactly as [`rollout::run_episode`]; a user's is checked at every step (see
    /// [`rollout::run_episode_checked`]).
    pub fn run_episode(&self, actor: Actor<'_>, rng: &mut Rng32) -> Result<Path, String> {
        self.run_unnamed(actor, rng)
            .map_err(|e| format!("{}: {e}", self.name()))
    }

    /// [`EnvSource::run_episode`] with errors that do not name the environment.
    fn run_unnamed(&self, actor: Actor<'_>, rng: &mut Rng32) -> Result<Path, String> {
        match self.kind {
            Kind::Registered(id) => Ok(rollout::run_episode(id, actor, rng)),
            Kind::User(p) => {
                let mut env = p.make.make();
                let limit = rollout::EpisodeLimits {
                    obs_dim: p.obs_dim,
                    n_actions: p.n_actions,
                    max_steps: p.max_episode_steps,
                };
                rollout::run_episode_checked(&mut *env, limit, actor, rng)
            }
        }
    }
}

/// Refuses a user environment's name that a model file cannot record.
fn check_name(name: &str) -> Result<()> {
    gairl_runtime::env_desc::check_env_name(name).map_err(|_| {
        anyhow::anyhow!(
            "user environment name '{name}' is not 1 to {} ASCII letters, digits, '-', '_' or '.' or is a registered environment's name",
            gairl_runtime::env_desc::MAX_ENV_NAME_LEN
        )
    })
}

impl From<EnvId> for EnvSource {
    fn from(id: EnvId) -> Self {
        EnvSource::registered(id)
    }
}

/// The same registered id, or user environments of the same name and sizes.
impl PartialEq for EnvSource {
    fn eq(&self, other: &EnvSource) -> bool {
        self.is_model_env(&other.model_env())
    }
}

impl PartialEq<EnvId> for EnvSource {
    fn eq(&self, other: &EnvId) -> bool {
        self.id() == Some(*other)
    }
}

impl std::fmt::Display for EnvSource {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use gairl_core::env::{Action, Env, EnvError, Step, Task, TimeLimit};

    /// A one-value task that never ends, with a continuous action (`Torque(true)`) or
    /// two discrete ones.
    struct Torque(bool);
    impl Task for Torque {
        fn obs_dim(&self) -> usize {
            1
        }
        fn action_space(&self) -> Space<'_> {
            if self.0 {
                Space::Box {
                    low: &[-1.0],
                    high: &[1.0],
                }
            } else {
                Space::Discrete(2)
            }
        }
        fn reset_with(&mut self, _: &mut dyn FnMut() -> f64) {}
        fn step(&mut self, _: Action<'_>) -> Result<Step, EnvError> {
            Ok(Step {
                reward: 0.0,
                terminated: false,
                truncated: false,
            })
        }
        fn observe(&self, obs: &mut [f32]) {
            obs.fill(0.0);
        }
    }

    fn user(name: &'static str, make: fn() -> Box<dyn Environment>) -> UserEnv {
        UserEnv {
            name,
            make,
            step_reward_bound: 1.0,
            reward_threshold: None,
        }
    }

    #[test]
    fn registered_sources_report_the_registry() {
        for id in EnvId::ALL {
            let s = EnvSource::from(id);
            assert_eq!(s.id(), Some(id));
            assert_eq!(
                (s.name(), s.obs_dim(), s.n_actions()),
                (id.name(), id.obs_dim(), id.n_actions())
            );
            assert_eq!(s.max_episode_steps(), id.max_episode_steps());
            assert_eq!(s.reward_threshold(), Some(id.reward_threshold()));
            let bound = match id {
                // pi^2 + 0.1 * 8^2 + 0.001 * 2^2: the largest cost of one step.
                EnvId::PendulumV1 => 16.273_604_401_089_36,
                EnvId::MountainCarContinuousV0 => f64::INFINITY,
                _ => 1.0,
            };
            assert_eq!(s.step_reward_bound(), bound);
            assert_eq!(s.action_dim(), id.action_dim());
            assert_eq!(s, id);
            assert!(s.is_model_env(&ModelEnvSpec::Registered(id)));
        }
    }

    #[test]
    fn unusable_user_environments_are_refused_by_name() {
        let e = EnvSource::user(user("torque", || {
            Box::new(TimeLimit::new(Torque(true), 10))
        }))
        .unwrap_err()
        .to_string();
        assert!(
            e.starts_with("torque: the action space is continuous"),
            "{e}"
        );
        let e = EnvSource::user(user("cartpole-v1", || {
            Box::new(Env::new(EnvId::CartPoleV1))
        }))
        .unwrap_err()
        .to_string();
        assert!(e.contains("registered environment's name"), "{e}");
        let e = EnvSource::user(user("endless", || {
            Box::new(TimeLimit::new(Torque(false), u32::MAX))
        }))
        .unwrap_err()
        .to_string();
        assert!(
            e.starts_with("endless: max_episode_steps is 4294967295, more than the limit"),
            "{e}"
        );
        let mut bad = user("cp", || Box::new(Env::new(EnvId::CartPoleV1)));
        bad.step_reward_bound = f64::NAN;
        let e = EnvSource::user(bad).unwrap_err().to_string();
        assert!(e.contains("step_reward_bound"), "{e}");
    }

    #[test]
    fn a_shared_factory_is_probed_and_runs_the_episodes_of_a_plain_one() {
        use std::sync::atomic::{AtomicUsize, Ordering};
        let built = Arc::new(AtomicUsize::new(0));
        let counter = built.clone();
        let make: EnvFactory = Arc::new(move || {
            counter.fetch_add(1, Ordering::SeqCst);
            Box::new(Env::new(EnvId::CartPoleV0))
        });
        let shared = EnvSource::user_shared(SharedUserEnv {
            name: format!("cp-{}", 7),
            make,
            step_reward_bound: 1.0,
            reward_threshold: Some(195.0),
        })
        .unwrap();
        assert_eq!(
            (shared.name(), shared.reward_threshold()),
            ("cp-7", Some(195.0))
        );
        // One environment for the sizes, one per probe episode.
        assert_eq!(built.load(Ordering::SeqCst), 1 + PROBE_EPISODES as usize);
        let plain =
            EnvSource::user(user("cp-7", || Box::new(Env::new(EnvId::CartPoleV0)))).unwrap();
        assert!(shared == plain);
        let streams = crate::rng::Streams::new(3);
        for k in 0..3 {
            let run = |s: &EnvSource| {
                let rng = &mut streams.get(crate::rng::Purpose::Eval, 0, k);
                s.run_episode(Actor::Uniform, rng).unwrap()
            };
            assert_eq!(run(&shared), run(&plain));
        }
        let e = EnvSource::user_shared(SharedUserEnv {
            name: "no spaces".into(),
            make: Arc::new(|| Box::new(Env::new(EnvId::CartPoleV0))),
            step_reward_bound: 1.0,
            reward_threshold: None,
        })
        .unwrap_err()
        .to_string();
        assert!(e.starts_with("user environment name 'no spaces'"), "{e}");
    }

    #[test]
    fn a_user_source_is_its_environment_by_name_and_sizes() {
        let s = EnvSource::user(user("cp", || Box::new(Env::new(EnvId::CartPoleV0)))).unwrap();
        assert_eq!(
            (s.obs_dim(), s.n_actions(), s.max_episode_steps()),
            (4, 2, 200)
        );
        assert_eq!(s.id(), None);
        assert!(s != EnvId::CartPoleV0);
        let spec = s.model_env();
        assert!(s.is_model_env(&spec));
        assert!(!s.is_model_env(&ModelEnvSpec::Registered(EnvId::CartPoleV0)));
        let other = ModelEnvSpec::User {
            name: "cp".into(),
            obs_dim: 4,
            n_actions: 3,
        };
        assert!(!s.is_model_env(&other));
    }
}
