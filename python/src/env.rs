//! One of the core's environments, stepped from Python. Resets take their uniform numbers
//! from the caller (the Gymnasium env's own `np_random`), so seeding is Gymnasium's.

use gairl_core::env::{Acrobot, Action, Env, EnvError, EnvId, Environment, Space, TimeLimit, Trig};
use numpy::PyArray1;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;

/// The Gymnasium ids this module can build (the first four discrete, the last two
/// continuous).
pub const ENV_IDS: [&str; 6] = [
    "CartPole-v0",
    "CartPole-v1",
    "MountainCar-v0",
    "Acrobot-v1",
    "Pendulum-v1",
    "MountainCarContinuous-v0",
];

/// The platform's `sin`, `cos` and `pow` (glibc on Linux): the functions Gymnasium's
/// Python and NumPy call, so trajectories match `gymnasium.make(id)` on this machine.
#[allow(clippy::disallowed_methods)]
pub fn platform_trig() -> Trig {
    fn sin(x: f64) -> f64 {
        x.sin()
    }
    fn cos(x: f64) -> f64 {
        x.cos()
    }
    fn pow(x: f64, y: f64) -> f64 {
        // black_box: the compiler must not turn powf(x, 2.0) into x * x.
        x.powf(std::hint::black_box(y))
    }
    Trig { sin, cos, pow }
}

/// `"platform"` (Gymnasium's bits on this machine) or `"libm"` (the trainer's and
/// firmware's bits on every target).
pub fn parse_trig(trig: &str) -> PyResult<Trig> {
    match trig {
        "platform" => Ok(platform_trig()),
        "libm" => Ok(Trig::LIBM),
        _ => Err(PyValueError::new_err(format!(
            "trig: expected \"platform\" or \"libm\", got {trig:?}"
        ))),
    }
}

/// A built-in environment or the core's Acrobot-v1.
#[derive(Clone, Copy, Debug)]
pub enum AnyEnv {
    /// CartPole-v0/v1, MountainCar-v0, Pendulum-v1, MountainCarContinuous-v0.
    Builtin(Env),
    /// Acrobot-v1 (a core `Task` in its 500-step `TimeLimit`).
    Acrobot(TimeLimit<Acrobot>),
}

impl AnyEnv {
    /// The environment `id` names (Gymnasium's id, any case), or a `ValueError` listing them.
    pub fn new(id: &str, trig: Trig) -> PyResult<AnyEnv> {
        if id.eq_ignore_ascii_case("Acrobot-v1") {
            return Ok(AnyEnv::Acrobot(Acrobot::v1(trig)));
        }
        match EnvId::parse(id) {
            Some(e) => Ok(AnyEnv::Builtin(Env::with_trig(e, trig))),
            None => Err(PyValueError::new_err(format!(
                "unknown environment {id:?}; gairl has {}",
                ENV_IDS.join(", ")
            ))),
        }
    }

    /// The environment as the core's interface.
    pub fn as_env(&mut self) -> &mut dyn Environment {
        match self {
            AnyEnv::Builtin(e) => e,
            AnyEnv::Acrobot(e) => e,
        }
    }

    /// The same, read-only.
    pub fn env(&self) -> &dyn Environment {
        match self {
            AnyEnv::Builtin(e) => e,
            AnyEnv::Acrobot(e) => e,
        }
    }

    /// Number of discrete actions (0 for a continuous action space).
    pub fn n_actions(&self) -> usize {
        self.env().action_space().n_actions().unwrap_or(0)
    }

    /// Length of a continuous action (0 for a discrete action space).
    pub fn action_dim(&self) -> usize {
        match self.env().action_space() {
            Space::Box { low, .. } => low.len(),
            Space::Discrete(_) => 0,
        }
    }

    /// How many uniform numbers one reset draws (counted on a copy).
    pub fn reset_draws(&self) -> usize {
        let mut copy = *self;
        let mut n = 0;
        copy.as_env().reset_with(&mut || {
            n += 1;
            0.5
        });
        n
    }
}

/// A core error as a Python one: stepping out of order is a `RuntimeError`, anything
/// about the arguments a `ValueError`.
pub fn env_err(e: EnvError) -> PyErr {
    match e {
        EnvError::NotReset | EnvError::EpisodeOver => PyRuntimeError::new_err(e.to_string()),
        _ => PyValueError::new_err(e.to_string()),
    }
}

/// One environment; `gairl.envs.GairlEnv` is the Gymnasium class around it.
#[pyclass(module = "gairl._gairl")]
pub struct CoreEnv {
    env: AnyEnv,
    obs: Vec<f32>,
}

#[pymethods]
impl CoreEnv {
    /// The environment `env_id` (see `ENV_IDS`) with `trig` `"platform"` or `"libm"`.
    #[new]
    #[pyo3(signature = (env_id, trig="platform"))]
    fn py_new(env_id: &str, trig: &str) -> PyResult<CoreEnv> {
        let env = AnyEnv::new(env_id, parse_trig(trig)?)?;
        let obs = vec![0.0; env.env().obs_dim()];
        Ok(CoreEnv { env, obs })
    }

    /// Observation length.
    #[getter]
    fn obs_dim(&self) -> usize {
        self.obs.len()
    }

    /// Number of discrete actions (0 for a continuous action space).
    #[getter]
    fn n_actions(&self) -> usize {
        self.env.n_actions()
    }

    /// Length of a continuous action (0 for a discrete action space).
    #[getter]
    fn action_dim(&self) -> usize {
        self.env.action_dim()
    }

    /// The time limit.
    #[getter]
    fn max_episode_steps(&self) -> u32 {
        self.env.env().max_episode_steps()
    }

    /// Uniform numbers in [0, 1) one reset takes.
    #[getter]
    fn reset_draws(&self) -> usize {
        self.env.reset_draws()
    }

    /// Steps since the last reset.
    #[getter]
    fn elapsed_steps(&self) -> u32 {
        self.env.env().elapsed_steps()
    }

    /// The float64 state (`env.unwrapped.state` in Gymnasium).
    #[getter]
    fn state<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.env.env().state())
    }

    /// Starts an episode from `reset_draws` uniform numbers (float64, as
    /// `Generator.random()` gives them); returns the first observation.
    fn reset<'py>(
        &mut self,
        py: Python<'py>,
        uniforms: Vec<f64>,
    ) -> PyResult<Bound<'py, PyArray1<f32>>> {
        let need = self.env.reset_draws();
        if uniforms.len() != need || uniforms.iter().any(|u| !(0.0..1.0).contains(u)) {
            return Err(PyValueError::new_err(format!(
                "reset: expected {need} uniform numbers in [0, 1), got {uniforms:?}"
            )));
        }
        let mut next = uniforms.into_iter();
        self.env
            .as_env()
            .reset_with(&mut || next.next().unwrap_or(0.0));
        self.env.env().observe(&mut self.obs).map_err(env_err)?;
        Ok(PyArray1::from_slice(py, &self.obs))
    }

    /// Starts an episode at an exact float64 state.
    fn reset_to_state<'py>(
        &mut self,
        py: Python<'py>,
        state: Vec<f64>,
    ) -> PyResult<Bound<'py, PyArray1<f32>>> {
        if state.iter().any(|s| !s.is_finite()) {
            return Err(PyValueError::new_err("reset_to_state: state is not finite"));
        }
        self.env.as_env().reset_to_state(&state).map_err(env_err)?;
        self.env.env().observe(&mut self.obs).map_err(env_err)?;
        Ok(PyArray1::from_slice(py, &self.obs))
    }

    /// One step: `(obs, reward, terminated, truncated)`. A discrete action is an integer;
    /// a continuous one an `(action_dim,)` array of finite numbers, taken as float32.
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        action: &Bound<'py, PyAny>,
    ) -> PyResult<(Bound<'py, PyArray1<f32>>, f64, bool, bool)> {
        let dim = self.env.action_dim();
        let values;
        let action = if dim > 0 {
            values = continuous_actions(action, &[dim], "action")?;
            Action::Continuous(&values)
        } else {
            Action::Discrete(action_index(action, self.env.n_actions())?)
        };
        let s = self
            .env
            .as_env()
            .step(action, &mut self.obs)
            .map_err(env_err)?;
        Ok((
            PyArray1::from_slice(py, &self.obs),
            s.reward,
            s.terminated,
            s.truncated,
        ))
    }
}

/// A discrete action from a Python int or NumPy integer, refused outside `0 .. n`.
pub fn action_index(action: &Bound<'_, PyAny>, n: usize) -> PyResult<usize> {
    let bad = || {
        PyValueError::new_err(format!(
            "action: expected an integer in 0..{n}, got {}",
            action
                .repr()
                .map(|r| r.to_string())
                .unwrap_or_else(|_| "?".into())
        ))
    };
    if action.is_instance_of::<pyo3::types::PyBool>() {
        return Err(bad());
    }
    // Python ints and NumPy integer scalars (and 0-d integer arrays) convert; floats do not.
    let a: i64 = action
        .call_method0("__index__")
        .and_then(|i| i.extract())
        .map_err(|_| bad())?;
    usize::try_from(a).ok().filter(|&a| a < n).ok_or_else(bad)
}

/// Continuous actions: anything `numpy.asarray` turns into a real (integer or float, not
/// bool) array of exactly `shape`, rounded to float32 as Gymnasium's float32 `Box` holds
/// them; refused if a value is not finite (Gymnasium would step a NaN into the state).
pub fn continuous_actions(
    obj: &Bound<'_, PyAny>,
    shape: &[usize],
    what: &str,
) -> PyResult<Vec<f32>> {
    let expected = || match shape {
        [d] => format!("({d},)"),
        _ => format!("{shape:?}").replace('[', "(").replace(']', ")"),
    };
    let np = obj.py().import("numpy")?;
    let array = np.call_method1("asarray", (obj,)).map_err(|_| {
        PyValueError::new_err(format!(
            "{what}: expected a float32 array of shape {}, got {}",
            expected(),
            describe(obj)
        ))
    })?;
    let kind: String = array.getattr("dtype")?.getattr("kind")?.extract()?;
    let got: Vec<usize> = array.getattr("shape")?.extract()?;
    if !matches!(kind.as_str(), "f" | "i" | "u") || got != shape {
        return Err(PyValueError::new_err(format!(
            "{what}: expected a float32 array of shape {}, got {}",
            expected(),
            describe(obj)
        )));
    }
    let values: Vec<f32> = array
        .call_method1("astype", ("float32",))?
        .call_method0("ravel")?
        .call_method0("tolist")?
        .extract()?;
    let dim = shape.last().copied().unwrap_or(1);
    crate::arrays::check_finite(&values, dim, what)?;
    Ok(values)
}

/// What was passed instead of an action, for errors: its repr, or a NumPy array's dtype
/// and shape.
fn describe(obj: &Bound<'_, PyAny>) -> String {
    match (obj.getattr("dtype"), obj.getattr("shape")) {
        (Ok(d), Ok(s)) => format!("an array of dtype {d} and shape {s}"),
        _ => obj
            .repr()
            .map(|r| r.to_string())
            .unwrap_or_else(|_| "?".into()),
    }
}
