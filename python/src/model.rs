//! `load(path)` / `loads(bytes)`: a model file checked by `gairl_runtime::load` (header,
//! checksum, schema, every size and weight), then held as owned shapes and weights.
//!
//! The runtime borrows the file's bytes; a Python object must own them, so the weights are
//! decoded once into `f32`s. The core's forward passes give the same bits on `&[f32]` as
//! on the file's little-endian bytes (the trainer evaluates `&[f32]`, the firmware bytes).

use std::sync::Arc;

use gairl_core::params::LeBytes;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyBytes;

use crate::gaussian::GaussianPolicy;
use crate::policy::Policy;
use crate::reward::Reward;

/// Largest model file read (far above the format's networks; a guard against reading a
/// wrong multi-gigabyte file whole).
const MAX_FILE: u64 = 256 << 20;

/// A gairl model file: a policy, a learned reward model, or both, for one environment.
#[pyclass(module = "gairl._gairl", frozen)]
pub struct Model {
    bytes: Vec<u8>,
    /// Gymnasium id of a built-in task, or a user environment's name.
    env: Arc<str>,
    obs_dim: usize,
    n_actions: usize,
    action_dim: Option<usize>,
    algorithm: String,
    trainer_version: String,
    seed: u64,
    iterations: u64,
    /// A `Policy` or a `GaussianPolicy`.
    policy: Option<Py<PyAny>>,
    reward: Option<Py<Reward>>,
}

/// The weights as `f32`s, in file order.
fn decode(w: LeBytes<'_>) -> Arc<[f32]> {
    w.bytes()
        .chunks_exact(4)
        .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
        .collect()
}

/// Checks `bytes` with the runtime's loader; `source` names them in errors.
fn parse(py: Python<'_>, bytes: Vec<u8>, source: &str) -> PyResult<Model> {
    let m = gairl_runtime::load(&bytes)
        .map_err(|e| PyValueError::new_err(format!("{source}: not a valid gairl model: {e}")))?;
    let desc = m.env();
    let env: Arc<str> = match desc.id() {
        Some(id) => id.gym_id().into(),
        None => desc.name().into(),
    };
    let policy = match (m.policy(), m.gaussian()) {
        (Some(p), _) => {
            let p = Policy::new(*p.shape(), decode(p.weights()), env.clone());
            Some(Py::new(py, p)?.into_any())
        }
        (None, Some(g)) => {
            let k = g.action_dim();
            let (low, high) = (0..k).filter_map(|i| g.bounds(i)).unzip();
            let g = GaussianPolicy::new(*g.shape(), decode(g.weights()), (low, high), env.clone());
            Some(Py::new(py, g)?.into_any())
        }
        (None, None) => None,
    };
    let action_dim = m.gaussian().map(|g| g.action_dim());
    let reward = match m.reward() {
        Some(r) => Some(Py::new(
            py,
            Reward::new(*r.shape(), decode(r.weights()), env.clone()),
        )?),
        None => None,
    };
    let meta = *m.meta();
    Ok(Model {
        env,
        obs_dim: desc.obs_dim(),
        n_actions: desc.n_actions(),
        action_dim,
        algorithm: meta.algorithm.to_string(),
        trainer_version: meta.trainer_version.to_string(),
        seed: meta.seed,
        iterations: meta.iterations,
        policy,
        reward,
        bytes,
    })
}

/// Loads and checks a model file (`.gairl`). Raises `ValueError` naming the file for a
/// corrupt or invalid model, `OSError` if it cannot be read.
#[pyfunction]
pub fn load(py: Python<'_>, path: std::path::PathBuf) -> PyResult<Model> {
    let shown = path.display().to_string();
    let len = std::fs::metadata(&path)
        .map_err(|e| pyo3::exceptions::PyOSError::new_err(format!("{shown}: {e}")))?
        .len();
    if len > MAX_FILE {
        return Err(PyValueError::new_err(format!(
            "{shown}: {len} bytes is larger than any gairl model (at most {MAX_FILE})"
        )));
    }
    let bytes = std::fs::read(&path)
        .map_err(|e| pyo3::exceptions::PyOSError::new_err(format!("{shown}: {e}")))?;
    parse(py, bytes, &shown)
}

/// Loads and checks a model from the bytes of a model file.
#[pyfunction]
pub fn loads(py: Python<'_>, data: &[u8]) -> PyResult<Model> {
    parse(py, data.to_vec(), "model bytes")
}

#[pymethods]
impl Model {
    /// The Gymnasium id of the environment it was trained on, e.g. `"CartPole-v1"`, or a
    /// user environment's name (`"gym.CartPole-v1"` for `gymnasium.make("CartPole-v1")`).
    #[getter]
    fn env_id(&self) -> &str {
        &self.env
    }

    /// Observation length.
    #[getter]
    fn obs_dim(&self) -> usize {
        self.obs_dim
    }

    /// Number of discrete actions (0 for continuous actions).
    #[getter]
    fn n_actions(&self) -> usize {
        self.n_actions
    }

    /// Length of a continuous action (a Gaussian policy's), `None` for discrete actions.
    #[getter]
    fn action_dim(&self) -> Option<usize> {
        self.action_dim
    }

    /// Training algorithm recorded in the file (`"gairl"`, `"mixgan"`, `"trpo"`, ...).
    #[getter]
    fn algorithm(&self) -> &str {
        &self.algorithm
    }

    /// Version of the program that wrote the file.
    #[getter]
    fn trainer_version(&self) -> &str {
        &self.trainer_version
    }

    /// The training seed.
    #[getter]
    fn seed(&self) -> u64 {
        self.seed
    }

    /// Training iterations done.
    #[getter]
    fn iterations(&self) -> u64 {
        self.iterations
    }

    /// The policy (a `Policy` for discrete actions, a `GaussianPolicy` for continuous
    /// ones), or `None` if the file holds only a reward model.
    #[getter]
    fn policy(&self, py: Python<'_>) -> Option<Py<PyAny>> {
        self.policy.as_ref().map(|p| p.clone_ref(py))
    }

    /// The reward model, or `None` if the file holds only a policy.
    #[getter]
    fn reward(&self, py: Python<'_>) -> Option<Py<Reward>> {
        self.reward.as_ref().map(|r| r.clone_ref(py))
    }

    /// The file's bytes, exactly as loaded (`gairl.loads(m.to_bytes())` is the same model).
    fn to_bytes<'py>(&self, py: Python<'py>) -> Bound<'py, PyBytes> {
        PyBytes::new(py, &self.bytes)
    }

    fn __repr__(&self) -> String {
        format!(
            "<gairl.Model {} for {} (policy: {}, reward: {})>",
            self.algorithm,
            &*self.env,
            if self.policy.is_some() { "yes" } else { "no" },
            if self.reward.is_some() { "yes" } else { "no" },
        )
    }
}
