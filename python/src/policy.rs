//! A model's policy: probabilities and actions for one observation or a batch, computed by
//! `gairl_core::policy::PolicyShape::forward`, the function the runtime and trainer call.

use std::sync::Arc;

use gairl_core::policy::{self, PolicyShape};
use numpy::PyArray1;
use pyo3::IntoPyObjectExt;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::IntoPyDict;

use crate::arrays::{self, Rows};

/// The categorical MLP policy of a model file (stateless: every call evaluates the
/// observations it is given).
#[pyclass(module = "gairl._gairl", frozen)]
pub struct Policy {
    shape: PolicyShape,
    weights: Arc<[f32]>,
    /// Gymnasium id of a built-in task, or a user environment's name.
    env: Arc<str>,
}

impl Policy {
    /// A policy whose shape and weights `gairl_runtime::load` has checked.
    pub fn new(shape: PolicyShape, weights: Arc<[f32]>, env: Arc<str>) -> Policy {
        Policy {
            shape,
            weights,
            env,
        }
    }

    /// The probabilities of every row, row-major (`n * n_actions`).
    fn probs_rows(&self, rows: &Rows) -> PyResult<Vec<f32>> {
        let a = self.shape.n_actions;
        let d = self.shape.obs_dim;
        let mut scratch = vec![0.0f32; self.shape.scratch_len()];
        self.shape
            .check(&self.weights[..], scratch.len())
            .map_err(|e| PyValueError::new_err(format!("policy: {e}")))?;
        let mut out = vec![0.0f32; rows.n * a];
        let start = scratch.len() - a;
        for (obs, p) in rows.data.chunks_exact(d).zip(out.chunks_exact_mut(a)) {
            self.shape
                .forward_unchecked(&self.weights[..], obs, &mut scratch);
            p.copy_from_slice(&scratch[start..]);
        }
        Ok(out)
    }

    /// The uniform numbers of a sampled `act`: `u` as given, or drawn from `rng`.
    fn uniforms(
        py: Python<'_>,
        n: usize,
        rng: Option<&Bound<'_, PyAny>>,
        u: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Option<Vec<f32>>> {
        let values = match (rng, u) {
            (None, None) => return Ok(None),
            (Some(_), Some(_)) => {
                return Err(PyValueError::new_err("act: pass rng or u, not both"));
            }
            (None, Some(u)) => {
                // A Python float for one row; arrays are checked as arrays (never squeezed).
                let is_array = u.cast::<numpy::PyUntypedArray>().is_ok();
                match (is_array, n) {
                    (false, 1) => match u.extract::<f32>() {
                        Ok(v) => vec![v],
                        Err(_) => arrays::rows(u, n, false, "act: u")?.data,
                    },
                    _ => arrays::rows(u, n, false, "act: u")?.data,
                }
            }
            (Some(rng), None) => {
                let np = py.import("numpy")?;
                let generator = np.getattr("random")?.call_method1("default_rng", (rng,))?;
                let kwargs = [("dtype", np.getattr("float32")?)].into_py_dict(py)?;
                let drawn = generator.call_method("random", (n,), Some(&kwargs))?;
                arrays::rows(&drawn, n, false, "act: rng")?.data
            }
        };
        if let Some(bad) = values.iter().find(|v| !(0.0..1.0).contains(*v)) {
            return Err(PyValueError::new_err(format!(
                "act: u = {bad} is not in [0, 1)"
            )));
        }
        Ok(Some(values))
    }
}

#[pymethods]
impl Policy {
    /// Observation length.
    #[getter]
    fn obs_dim(&self) -> usize {
        self.shape.obs_dim
    }

    /// Number of actions.
    #[getter]
    fn n_actions(&self) -> usize {
        self.shape.n_actions
    }

    /// Hidden layer sizes.
    #[getter]
    fn hidden(&self) -> (usize, usize) {
        (self.shape.hidden[0], self.shape.hidden[1])
    }

    /// Gymnasium id of the model's environment.
    #[getter]
    fn env_id(&self) -> &str {
        &self.env
    }

    /// Activation of the hidden layers: `"tanh"` or `"relu"`.
    #[getter]
    fn activation(&self) -> String {
        format!("{:?}", self.shape.activation).to_lowercase()
    }

    /// A copy of the weights, float32 in file order: per layer the `(in, out)` matrix
    /// row-major (input-major, so a layer is `x @ W + b`), then its `out` biases.
    fn weights<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f32>> {
        PyArray1::from_slice(py, &self.weights)
    }

    /// Action probabilities: `(n_actions,)` float32 for an `(obs_dim,)` observation,
    /// `(N, n_actions)` for an `(N, obs_dim)` batch.
    fn probs<'py>(&self, py: Python<'py>, obs: &Bound<'py, PyAny>) -> PyResult<Py<PyAny>> {
        let rows = arrays::rows(obs, self.shape.obs_dim, true, "probs: obs")?;
        let p = self.probs_rows(&rows)?;
        if rows.single {
            return PyArray1::from_vec(py, p).into_py_any(py);
        }
        arrays::matrix(py, p, rows.n, self.shape.n_actions)?.into_py_any(py)
    }

    /// Actions: the most likely one (first on ties), or, with `rng` (a seed or a
    /// `numpy.random.Generator`) or `u` (uniform numbers in [0, 1), one per row), one drawn
    /// by inverting the cumulative distribution. An int for an `(obs_dim,)` observation,
    /// an `(N,)` int64 array for an `(N, obs_dim)` batch.
    #[pyo3(signature = (obs, *, rng=None, u=None))]
    fn act<'py>(
        &self,
        py: Python<'py>,
        obs: &Bound<'py, PyAny>,
        rng: Option<&Bound<'py, PyAny>>,
        u: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Py<PyAny>> {
        let rows = arrays::rows(obs, self.shape.obs_dim, true, "act: obs")?;
        let uniforms = Policy::uniforms(py, rows.n, rng, u)?;
        let p = self.probs_rows(&rows)?;
        let a = self.shape.n_actions;
        let actions: Vec<i64> = p
            .chunks_exact(a)
            .enumerate()
            .map(|(i, probs)| match &uniforms {
                Some(u) => policy::sample(probs, u[i]) as i64,
                None => policy::greedy(probs) as i64,
            })
            .collect();
        if rows.single {
            return actions[0].into_py_any(py);
        }
        PyArray1::from_vec(py, actions).into_py_any(py)
    }

    fn __repr__(&self) -> String {
        let [h1, h2] = self.shape.hidden;
        format!(
            "<gairl.Policy {}-{h1}-{h2}-{} for {}>",
            self.shape.obs_dim, self.shape.n_actions, self.env
        )
    }
}
