//! A model's diagonal Gaussian policy (format version 4, continuous actions): the mean and
//! actions for one observation or a batch, computed by `gairl_core::gaussian::GaussianShape`
//! (the functions the runtime and the trainer call) and clipped to the file's bounds as
//! `gairl_runtime::GaussianRunner` clips them.

use std::sync::Arc;

use gairl_core::gaussian::{GaussianShape, clip_value};
use numpy::PyArray1;
use pyo3::IntoPyObjectExt;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::IntoPyDict;

use crate::arrays::{self, Rows};

/// The Gaussian MLP policy of a model file (stateless: every call evaluates the
/// observations it is given).
#[pyclass(module = "gairl._gairl", frozen)]
pub struct GaussianPolicy {
    shape: GaussianShape,
    weights: Arc<[f32]>,
    low: Vec<f32>,
    high: Vec<f32>,
    /// Gymnasium id of a built-in task, or a user environment's name.
    env: Arc<str>,
}

impl GaussianPolicy {
    /// A policy whose shape, weights and bounds `gairl_runtime::load` has checked.
    pub fn new(
        shape: GaussianShape,
        weights: Arc<[f32]>,
        bounds: (Vec<f32>, Vec<f32>),
        env: Arc<str>,
    ) -> GaussianPolicy {
        GaussianPolicy {
            shape,
            weights,
            low: bounds.0,
            high: bounds.1,
            env,
        }
    }

    /// Every row's unclipped mean, or with `z` (`action_dim` draws per row) its sample
    /// `mean + expf(log_std) * z`, row-major (`n * action_dim`).
    fn rows_out(&self, rows: &Rows, z: Option<&[f32]>) -> PyResult<Vec<f32>> {
        let (d, k) = (self.shape.obs_dim, self.shape.action_dim);
        let mut scratch = vec![0.0f32; self.shape.scratch_len()];
        let mut out = vec![0.0f32; rows.n * k];
        let err = |e: gairl_core::Error| PyValueError::new_err(format!("policy: {e}"));
        for (i, (obs, a)) in rows
            .data
            .chunks_exact(d)
            .zip(out.chunks_exact_mut(k))
            .enumerate()
        {
            match z {
                Some(z) => {
                    let zi = &z[i * k..(i + 1) * k];
                    self.shape
                        .sample(&self.weights[..], obs, zi, &mut scratch, a)
                        .map_err(err)?;
                }
                None => {
                    let mean = self.shape.mean(&self.weights[..], obs, &mut scratch);
                    a.copy_from_slice(mean.map_err(err)?);
                }
            }
        }
        Ok(out)
    }

    /// Clips every action to the file's bounds (`numpy.clip`'s rule, as the runtime does).
    fn clip(&self, actions: &mut [f32]) {
        let k = self.shape.action_dim;
        for a in actions.chunks_exact_mut(k) {
            for (i, v) in a.iter_mut().enumerate() {
                *v = clip_value(*v, self.low[i], self.high[i]);
            }
        }
    }

    /// The standard-normal draws of a sampled `act`: `z` as given (`(action_dim,)` or
    /// `(N, action_dim)`), or drawn from `rng` as float32.
    fn normals(
        &self,
        py: Python<'_>,
        n: usize,
        single: bool,
        rng: Option<&Bound<'_, PyAny>>,
        z: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Option<Vec<f32>>> {
        let k = self.shape.action_dim;
        let values = match (rng, z) {
            (None, None) => return Ok(None),
            (Some(_), Some(_)) => {
                return Err(PyValueError::new_err("act: pass rng or z, not both"));
            }
            (None, Some(z)) => arrays::rows(z, k, !single, "act: z")?,
            (Some(rng), None) => {
                let np = py.import("numpy")?;
                let generator = np.getattr("random")?.call_method1("default_rng", (rng,))?;
                let kwargs = [("dtype", np.getattr("float32")?)].into_py_dict(py)?;
                let drawn = generator.call_method("standard_normal", ((n, k),), Some(&kwargs))?;
                arrays::rows(&drawn, k, true, "act: rng")?
            }
        };
        if values.n != n {
            return Err(PyValueError::new_err(format!(
                "act: z has {} rows for {n} observations",
                values.n
            )));
        }
        Ok(Some(values.data))
    }

    /// `data` (`n` rows of `action_dim`) as `(action_dim,)` for a single observation or
    /// `(N, action_dim)`.
    fn shaped(&self, py: Python<'_>, data: Vec<f32>, rows: &Rows) -> PyResult<Py<PyAny>> {
        if rows.single {
            return PyArray1::from_vec(py, data).into_py_any(py);
        }
        arrays::matrix(py, data, rows.n, self.shape.action_dim)?.into_py_any(py)
    }
}

#[pymethods]
impl GaussianPolicy {
    /// Observation length.
    #[getter]
    fn obs_dim(&self) -> usize {
        self.shape.obs_dim
    }

    /// Length of an action.
    #[getter]
    fn action_dim(&self) -> usize {
        self.shape.action_dim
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

    /// The state-independent log standard deviations, `(action_dim,)` float32.
    #[getter]
    fn log_std<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f32>> {
        let ls: Vec<f32> = (0..self.shape.action_dim)
            .map(|i| self.shape.log_std(&self.weights[..], i))
            .collect();
        PyArray1::from_vec(py, ls)
    }

    /// The action bounds the file holds: `(low, high)`, each `(action_dim,)` float32.
    #[getter]
    fn bounds<'py>(
        &self,
        py: Python<'py>,
    ) -> (Bound<'py, PyArray1<f32>>, Bound<'py, PyArray1<f32>>) {
        (
            PyArray1::from_slice(py, &self.low),
            PyArray1::from_slice(py, &self.high),
        )
    }

    /// A copy of the parameters, float32 in file order: the mean network's layers (per
    /// layer the `(in, out)` matrix row-major, then its biases), then `log_std`.
    fn weights<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f32>> {
        PyArray1::from_slice(py, &self.weights)
    }

    /// The unclipped mean: `(action_dim,)` float32 for an `(obs_dim,)` observation,
    /// `(N, action_dim)` for an `(N, obs_dim)` batch.
    fn mean<'py>(&self, py: Python<'py>, obs: &Bound<'py, PyAny>) -> PyResult<Py<PyAny>> {
        let rows = arrays::rows(obs, self.shape.obs_dim, true, "mean: obs")?;
        let out = self.rows_out(&rows, None)?;
        self.shaped(py, out, &rows)
    }

    /// Actions, clipped to the bounds: the mean (deterministic), or, with `rng` (a seed or
    /// a `numpy.random.Generator`, drawing float32 standard normals) or `z` (standard-normal
    /// draws, one row of `action_dim` per observation), `mean + exp(log_std) * z`.
    /// `(action_dim,)` float32 for an `(obs_dim,)` observation, `(N, action_dim)` for a batch.
    #[pyo3(signature = (obs, *, rng=None, z=None))]
    fn act<'py>(
        &self,
        py: Python<'py>,
        obs: &Bound<'py, PyAny>,
        rng: Option<&Bound<'py, PyAny>>,
        z: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Py<PyAny>> {
        let rows = arrays::rows(obs, self.shape.obs_dim, true, "act: obs")?;
        let z = self.normals(py, rows.n, rows.single, rng, z)?;
        let mut out = self.rows_out(&rows, z.as_deref())?;
        self.clip(&mut out);
        self.shaped(py, out, &rows)
    }

    fn __repr__(&self) -> String {
        let [h1, h2] = self.shape.hidden;
        format!(
            "<gairl.GaussianPolicy {}-{h1}-{h2}-{} for {}>",
            self.shape.obs_dim, self.shape.action_dim, self.env
        )
    }
}
