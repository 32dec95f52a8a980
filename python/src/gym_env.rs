//! A user's `gymnasium.Env` as a gairl [`Environment`]: the trainer's rollouts call the
//! Python environment's `reset` and `step` (taking the GIL for each call), so TRPO, GAIRL,
//! MixGan and OptionGan train on it as on any user environment.
//!
//! The Python side (`gairl/train.py`) reads the spaces and sizes and refuses what the
//! learners cannot use; [`GymSource`] carries them here with the environments. A run's
//! episodes take environments from a [`Pool`]: the one passed (episodes then run one at a
//! time) or as many as the threads need, built by the user's callable and reused.
//!
//! Determinism: every episode starts with `env.reset(seed=s)`, `s` the first double of the
//! episode's seeded gairl stream times 2^53 (an integer below 2^53), so an episode depends
//! only on its stream and not on which pooled environment or thread runs it (for an
//! environment whose `reset(seed=)` reseeds all of its randomness, as Gymnasium asks).
//!
//! An exception raised by the environment ends its episode with an [`EnvError`]; the pool
//! keeps the first one, and the training call raises it instead of the trainer's message.

use std::sync::{Arc, Condvar, Mutex};

use gairl_core::env::{Action, EnvError, Environment, Space, Step};
use numpy::{PyArrayDyn, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

/// Seeds below 2^53: the uniform double's 53 bits, exactly.
const SEED_SCALE: f64 = 9_007_199_254_740_992.0;

/// A Gymnasium environment (or a callable building them) and what `gairl/train.py` read
/// of its spaces.
#[pyclass(module = "gairl._gairl", frozen)]
pub struct GymSource {
    pub(crate) first: Py<PyAny>,
    pub(crate) factory: Option<Py<PyAny>>,
    pub(crate) name: String,
    pub(crate) obs_dim: usize,
    pub(crate) n_actions: usize,
    pub(crate) action_start: i64,
    pub(crate) max_episode_steps: u32,
    pub(crate) step_reward_bound: f64,
    pub(crate) reward_threshold: Option<f64>,
}

#[pymethods]
impl GymSource {
    /// `first` is an environment (the only one when `factory` is None); `factory` builds
    /// more; `action_start` is the `Discrete` space's `start`.
    #[new]
    #[pyo3(signature = (first, factory, name, obs_dim, n_actions, action_start, max_episode_steps, step_reward_bound, reward_threshold=None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        first: Py<PyAny>,
        factory: Option<Py<PyAny>>,
        name: String,
        obs_dim: usize,
        n_actions: usize,
        action_start: i64,
        max_episode_steps: u32,
        step_reward_bound: f64,
        reward_threshold: Option<f64>,
    ) -> GymSource {
        GymSource {
            first,
            factory,
            name,
            obs_dim,
            n_actions,
            action_start,
            max_episode_steps,
            step_reward_bound,
            reward_threshold,
        }
    }

    /// The name the model file records.
    #[getter]
    fn name(&self) -> &str {
        &self.name
    }
}

/// The Python environments of one run and the first exception any of them raised.
pub struct Pool {
    idle: Mutex<Vec<Py<PyAny>>>,
    returned: Condvar,
    factory: Option<Py<PyAny>>,
    /// Environments the factory built (closed when the run ends).
    built: Mutex<Vec<Py<PyAny>>>,
    error: Mutex<Option<PyErr>>,
    obs_dim: usize,
    n_actions: usize,
    action_start: i64,
    max_steps: u32,
}

impl Pool {
    /// A pool holding `source`'s first environment.
    pub fn new(py: Python<'_>, source: &GymSource) -> Arc<Pool> {
        Arc::new(Pool {
            idle: Mutex::new(vec![source.first.clone_ref(py)]),
            returned: Condvar::new(),
            factory: source.factory.as_ref().map(|f| f.clone_ref(py)),
            // With a factory, the first environment is gairl's too.
            built: Mutex::new(match source.factory {
                Some(_) => vec![source.first.clone_ref(py)],
                None => Vec::new(),
            }),
            error: Mutex::new(None),
            obs_dim: source.obs_dim,
            n_actions: source.n_actions,
            action_start: source.action_start,
            max_steps: source.max_episode_steps,
        })
    }

    /// An environment for one episode: an idle one, a new one from the factory, or (with
    /// a single environment) the one in use once its episode ends.
    pub fn take(self: &Arc<Pool>) -> GymEnv {
        let mut idle = self.idle.lock().unwrap_or_else(|e| e.into_inner());
        loop {
            if let Some(env) = idle.pop() {
                return GymEnv::new(self.clone(), Some(env));
            }
            if let Some(factory) = &self.factory {
                drop(idle);
                let built = Python::attach(|py| {
                    factory
                        .bind(py)
                        .call0()
                        .map(|e| (e.clone().unbind(), e.unbind()))
                });
                return match built {
                    Ok((env, copy)) => {
                        self.lock_built().push(copy);
                        GymEnv::new(self.clone(), Some(env))
                    }
                    Err(e) => {
                        self.fail(e);
                        GymEnv::new(self.clone(), None)
                    }
                };
            }
            idle = self.returned.wait(idle).unwrap_or_else(|e| e.into_inner());
        }
    }

    fn lock_built(&self) -> std::sync::MutexGuard<'_, Vec<Py<PyAny>>> {
        self.built.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// Keeps the first exception; returns the error that ends the episode.
    fn fail(&self, e: PyErr) -> EnvError {
        let mut slot = self.error.lock().unwrap_or_else(|e| e.into_inner());
        slot.get_or_insert(e);
        EnvError::NotReset
    }

    /// The first exception an environment raised, if any (taken: asked once per run).
    pub fn take_error(&self) -> Option<PyErr> {
        self.error.lock().unwrap_or_else(|e| e.into_inner()).take()
    }

    /// Closes the environments the factory built and lets go of all of them (a user's own
    /// environment is left open).
    pub fn close(&self, py: Python<'_>) {
        let built = std::mem::take(&mut *self.lock_built());
        for env in &built {
            // A failing close must not hide the run's result.
            let _ = env.bind(py).call_method0("close");
        }
        self.idle.lock().unwrap_or_else(|e| e.into_inner()).clear();
    }
}

/// One episode's Python environment (back into the pool when dropped).
pub struct GymEnv {
    pool: Arc<Pool>,
    env: Option<Py<PyAny>>,
    obs: Vec<f32>,
    steps: u32,
    reset: bool,
    over: bool,
}

impl GymEnv {
    fn new(pool: Arc<Pool>, env: Option<Py<PyAny>>) -> GymEnv {
        let obs = vec![0.0; pool.obs_dim];
        GymEnv {
            pool,
            env,
            obs,
            steps: 0,
            reset: false,
            over: false,
        }
    }

    fn py_reset(&mut self, seed: u64) -> PyResult<()> {
        let (Some(env), obs) = (&self.env, &mut self.obs) else {
            return Err(PyValueError::new_err("the environment could not be built"));
        };
        Python::attach(|py| {
            let kwargs = pyo3::types::PyDict::new(py);
            kwargs.set_item("seed", seed)?;
            let out = env.bind(py).call_method("reset", (), Some(&kwargs))?;
            read_obs(&out.get_item(0)?, obs)
        })
    }

    fn py_step(&mut self, action: usize) -> PyResult<(f64, bool, bool)> {
        let (Some(env), obs) = (&self.env, &mut self.obs) else {
            return Err(PyValueError::new_err("the environment could not be built"));
        };
        let a = self.pool.action_start + action as i64;
        Python::attach(|py| {
            let out = env.bind(py).call_method1("step", (a,))?;
            read_obs(&out.get_item(0)?, obs)?;
            let reward: f64 = out.get_item(1)?.extract()?;
            let terminated = out.get_item(2)?.is_truthy()?;
            let truncated = out.get_item(3)?.is_truthy()?;
            Ok((reward, terminated, truncated))
        })
    }
}

/// Copies a Python observation (an array of any shape holding `out.len()` values, or
/// anything `numpy.asarray` turns into one) into `out` as float32.
fn read_obs(obs: &Bound<'_, PyAny>, out: &mut [f32]) -> PyResult<()> {
    let array = match obs.cast::<PyArrayDyn<f32>>() {
        Ok(a) if a.is_contiguous() => a.clone(),
        _ => obs
            .py()
            .import("numpy")?
            .call_method1("ascontiguousarray", (obs, "float32"))?
            .cast_into::<PyArrayDyn<f32>>()?,
    };
    let values = array.readonly();
    let values = values
        .as_slice()
        .map_err(|e| PyValueError::new_err(e.to_string()))?;
    if values.len() != out.len() {
        return Err(PyValueError::new_err(format!(
            "the environment returned an observation of {} values, its observation space has {}",
            values.len(),
            out.len()
        )));
    }
    out.copy_from_slice(values);
    Ok(())
}

impl Drop for GymEnv {
    fn drop(&mut self) {
        if let Some(env) = self.env.take() {
            let mut idle = self.pool.idle.lock().unwrap_or_else(|e| e.into_inner());
            idle.push(env);
            self.pool.returned.notify_one();
        }
    }
}

impl Environment for GymEnv {
    fn obs_dim(&self) -> usize {
        self.pool.obs_dim
    }

    fn action_space(&self) -> Space<'_> {
        Space::Discrete(self.pool.n_actions)
    }

    fn max_episode_steps(&self) -> u32 {
        self.pool.max_steps
    }

    fn reset_with(&mut self, sampler: &mut dyn FnMut() -> f64) {
        let seed = (sampler() * SEED_SCALE) as u64;
        self.steps = 0;
        self.over = false;
        self.reset = match self.py_reset(seed) {
            Ok(()) => true,
            Err(e) => {
                self.pool.fail(e);
                false
            }
        };
    }

    fn reset_to_state(&mut self, _: &[f64]) -> Result<(), EnvError> {
        Err(EnvError::NoState)
    }

    fn step(&mut self, action: Action<'_>, obs_out: &mut [f32]) -> Result<Step, EnvError> {
        if !self.reset {
            return Err(EnvError::NotReset);
        }
        if self.over {
            return Err(EnvError::EpisodeOver);
        }
        if obs_out.len() != self.obs.len() {
            return Err(EnvError::ObsBufferLen {
                expected: self.obs.len(),
                got: obs_out.len(),
            });
        }
        self.action_space().check(action)?;
        let Action::Discrete(a) = action else {
            return Err(EnvError::ActionKind);
        };
        let (reward, terminated, truncated) = match self.py_step(a) {
            Ok(s) => s,
            Err(e) => {
                self.reset = false;
                return Err(self.pool.fail(e));
            }
        };
        self.steps += 1;
        // The time limit holds even for an environment made without one.
        let truncated = truncated || self.steps >= self.pool.max_steps;
        self.over = terminated || truncated;
        obs_out.copy_from_slice(&self.obs);
        Ok(Step {
            reward,
            terminated,
            truncated,
        })
    }

    fn observe(&self, obs_out: &mut [f32]) -> Result<(), EnvError> {
        if !self.reset {
            return Err(EnvError::NotReset);
        }
        if obs_out.len() != self.obs.len() {
            return Err(EnvError::ObsBufferLen {
                expected: self.obs.len(),
                got: obs_out.len(),
            });
        }
        obs_out.copy_from_slice(&self.obs);
        Ok(())
    }

    fn state(&self) -> &[f64] {
        &[]
    }

    fn elapsed_steps(&self) -> u32 {
        self.steps
    }

    fn episode_over(&self) -> bool {
        self.over
    }
}
