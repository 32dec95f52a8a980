//! Many copies of one environment stepped in a single call, with Gymnasium 1.x's
//! next-step autoreset: a copy whose episode ended on the previous `step` is reset on this
//! one (observation of the new episode, reward 0, not terminated, not truncated) instead
//! of stepped. Each copy keeps its own seeded generator, as `SyncVectorEnv`'s copies do.

use gairl_core::env::{Action, Pcg64};
use numpy::{PyArray1, PyArray2, PyArrayDyn, PyArrayMethods};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;

use crate::arrays;
use crate::env::{AnyEnv, continuous_actions, env_err, parse_trig};

/// Most copies one vector env holds (far beyond any use; keeps allocations bounded).
const MAX_ENVS: usize = 1 << 20;

/// `num_envs` copies of one environment; `gairl.envs.GairlVectorEnv` is the Gymnasium
/// `VectorEnv` around it.
#[pyclass(module = "gairl._gairl")]
pub struct CoreVecEnv {
    envs: Vec<AnyEnv>,
    rngs: Vec<Option<Pcg64>>,
    autoreset: Vec<bool>,
    obs_dim: usize,
    n_actions: usize,
    /// Length of one copy's continuous action (0: discrete actions).
    action_dim: usize,
    obs: Vec<f32>,
    rewards: Vec<f64>,
    terminated: Vec<bool>,
    truncated: Vec<bool>,
}

/// The actions of one `step`, checked: one index per copy, or `action_dim` float32
/// values per copy (row-major).
enum Actions {
    Discrete(Vec<usize>),
    Continuous(Vec<f32>),
}

/// The actions of one `step`: an `(num_envs,)` int64 or int32 array, each in `0 .. n`.
fn actions(obj: &Bound<'_, PyAny>, num_envs: usize, n: usize) -> PyResult<Vec<usize>> {
    let expected = format!("an int64 array of shape ({num_envs},)");
    let values: Vec<i64> = if let Ok(a) = obj.cast::<PyArrayDyn<i64>>() {
        a.readonly().as_array().iter().copied().collect()
    } else if let Ok(a) = obj.cast::<PyArrayDyn<i32>>() {
        a.readonly()
            .as_array()
            .iter()
            .map(|&v| i64::from(v))
            .collect()
    } else {
        return Err(PyValueError::new_err(format!(
            "step: actions: expected {expected}, got {}",
            obj.get_type().name()?
        )));
    };
    let shape = obj.getattr("shape")?.extract::<Vec<usize>>()?;
    if shape != [num_envs] {
        return Err(PyValueError::new_err(format!(
            "step: actions: expected {expected}, got shape {shape:?}"
        )));
    }
    values
        .iter()
        .map(|&a| {
            usize::try_from(a)
                .ok()
                .filter(|&a| a < n)
                .ok_or_else(|| PyValueError::new_err(format!("step: action {a} is not in 0..{n}")))
        })
        .collect()
}

impl CoreVecEnv {
    /// Resets copy `i` from its generator and writes its observation.
    fn reset_one(&mut self, i: usize) -> PyResult<()> {
        let d = self.obs_dim;
        let rng = self.rngs[i]
            .as_mut()
            .ok_or_else(|| PyRuntimeError::new_err("reset: copy has no seed"))?;
        let env = self.envs[i].as_env();
        env.reset_with(&mut || rng.next_f64());
        env.observe(&mut self.obs[i * d..(i + 1) * d])
            .map_err(env_err)
    }

    /// Steps (or autoresets) every copy; the results land in the buffers.
    fn step_all(&mut self, actions: &Actions) -> PyResult<()> {
        let d = self.obs_dim;
        let k = self.action_dim;
        for i in 0..self.envs.len() {
            let a = match actions {
                Actions::Discrete(a) => Action::Discrete(a[i]),
                Actions::Continuous(v) => Action::Continuous(&v[i * k..(i + 1) * k]),
            };
            if self.autoreset[i] {
                self.reset_one(i)?;
                self.rewards[i] = 0.0;
                self.terminated[i] = false;
                self.truncated[i] = false;
            } else {
                let s = self.envs[i]
                    .as_env()
                    .step(a, &mut self.obs[i * d..(i + 1) * d])
                    .map_err(env_err)?;
                self.rewards[i] = s.reward;
                self.terminated[i] = s.terminated;
                self.truncated[i] = s.truncated;
            }
            self.autoreset[i] = self.terminated[i] || self.truncated[i];
        }
        Ok(())
    }
}

#[pymethods]
impl CoreVecEnv {
    /// `num_envs` copies of `env_id` with `trig` `"platform"` or `"libm"`.
    #[new]
    #[pyo3(signature = (env_id, num_envs, trig="platform"))]
    fn py_new(env_id: &str, num_envs: usize, trig: &str) -> PyResult<CoreVecEnv> {
        if num_envs == 0 || num_envs > MAX_ENVS {
            return Err(PyValueError::new_err(format!(
                "num_envs: expected 1..={MAX_ENVS}, got {num_envs}"
            )));
        }
        let env = AnyEnv::new(env_id, parse_trig(trig)?)?;
        let obs_dim = env.env().obs_dim();
        Ok(CoreVecEnv {
            envs: vec![env; num_envs],
            rngs: vec![None; num_envs],
            autoreset: vec![false; num_envs],
            obs_dim,
            n_actions: env.n_actions(),
            action_dim: env.action_dim(),
            obs: vec![0.0; num_envs * obs_dim],
            rewards: vec![0.0; num_envs],
            terminated: vec![false; num_envs],
            truncated: vec![false; num_envs],
        })
    }

    /// Number of copies.
    #[getter]
    fn num_envs(&self) -> usize {
        self.envs.len()
    }

    /// Observation length of one copy.
    #[getter]
    fn obs_dim(&self) -> usize {
        self.obs_dim
    }

    /// Number of discrete actions of one copy (0 for a continuous action space).
    #[getter]
    fn n_actions(&self) -> usize {
        self.n_actions
    }

    /// Length of one copy's continuous action (0 for a discrete action space).
    #[getter]
    fn action_dim(&self) -> usize {
        self.action_dim
    }

    /// Resets every copy (or those where `mask` is true): copy `i` with `seeds[i]` as
    /// `env.reset(seed=seeds[i])` would, or, where it is `None`, from its own generator as
    /// `env.reset()` would. Returns the `(num_envs, obs_dim)` float32 observations (a copy
    /// left out by `mask` keeps its current one).
    #[pyo3(signature = (seeds, mask=None))]
    fn reset<'py>(
        &mut self,
        py: Python<'py>,
        seeds: Vec<Option<u64>>,
        mask: Option<Vec<bool>>,
    ) -> PyResult<Bound<'py, PyArray2<f32>>> {
        let n = self.envs.len();
        let mask = mask.unwrap_or_else(|| vec![true; n]);
        if seeds.len() != n || mask.len() != n {
            return Err(PyValueError::new_err(format!(
                "reset: expected {n} seeds and mask values, got {} and {}",
                seeds.len(),
                mask.len()
            )));
        }
        let unseeded = |i: usize| mask[i] && seeds[i].is_none() && self.rngs[i].is_none();
        if let Some(i) = (0..n).find(|&i| unseeded(i)) {
            return Err(PyValueError::new_err(format!(
                "reset: copy {i} was never seeded; pass a seed for it"
            )));
        }
        for (i, s) in seeds.into_iter().enumerate().filter(|&(i, _)| mask[i]) {
            if let Some(s) = s {
                self.rngs[i] = Some(Pcg64::from_seed_sequence(s));
            }
            self.reset_one(i)?;
            self.autoreset[i] = false;
        }
        arrays::matrix(py, self.obs.clone(), n, self.obs_dim)
    }

    /// Steps every copy with `actions` (`(num_envs,)` integers, or `(num_envs,
    /// action_dim)` finite numbers taken as float32 for a continuous space), autoresetting the copies
    /// whose episode ended on the previous step. Returns `(obs (num_envs, obs_dim)
    /// float32, rewards float64, terminations bool, truncations bool)`.
    #[allow(clippy::type_complexity)]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        actions_in: &Bound<'py, PyAny>,
    ) -> PyResult<(
        Bound<'py, PyArray2<f32>>,
        Bound<'py, PyArray1<f64>>,
        Bound<'py, PyArray1<bool>>,
        Bound<'py, PyArray1<bool>>,
    )> {
        let n = self.envs.len();
        let a = if self.action_dim > 0 {
            let shape = [n, self.action_dim];
            Actions::Continuous(continuous_actions(actions_in, &shape, "step: actions")?)
        } else {
            Actions::Discrete(actions(actions_in, n, self.n_actions)?)
        };
        py.detach(|| self.step_all(&a))?;
        Ok((
            arrays::matrix(py, self.obs.clone(), n, self.obs_dim)?,
            PyArray1::from_slice(py, &self.rewards),
            PyArray1::from_slice(py, &self.terminated),
            PyArray1::from_slice(py, &self.truncated),
        ))
    }
}
