//! A model's learned reward: online (`reset`/`observe`/`value`, the window of the last `n`
//! states kept inside) or over a whole path (`score`). Windows are built as the core's
//! `StateWindow` and `path_window` build them (the first state fills the missing rows) and
//! evaluated by `gairl_core::reward::RewardShape::forward`.

use std::sync::Arc;

use gairl_core::reward::RewardShape;
use gairl_core::window::path_window;
use numpy::PyArray1;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;

use crate::arrays;

/// The reward model of a model file, with its own window of recent states.
#[pyclass(module = "gairl._gairl")]
pub struct Reward {
    shape: RewardShape,
    weights: Arc<[f32]>,
    /// Gymnasium id of a built-in task, or a user environment's name.
    env: Arc<str>,
    window: Vec<f32>,
    filled: bool,
    scratch: Vec<f32>,
}

/// The reward model's output for one window.
#[pyclass(module = "gairl._gairl", frozen, get_all)]
pub struct RewardValue {
    /// The reward the policy is given.
    pub reward: f32,
    /// The option the gate ranks first (0 without a gate).
    pub top_option: usize,
    /// The gate's probabilities, `(options,)` float32 (`[1.0]` without a gate).
    pub gate: Py<PyArray1<f32>>,
    /// The options' discriminator logits, `(options,)` float32.
    pub logits: Py<PyArray1<f32>>,
}

#[pymethods]
impl RewardValue {
    fn __repr__(&self) -> String {
        format!(
            "RewardValue(reward={}, top_option={})",
            self.reward, self.top_option
        )
    }
}

/// One evaluation's outputs: reward, top option, logits, gate.
type Eval = (f32, usize, Vec<f32>, Vec<f32>);

impl Reward {
    /// A reward model whose shape and weights `gairl_runtime::load` has checked.
    pub fn new(shape: RewardShape, weights: Arc<[f32]>, env: Arc<str>) -> Reward {
        Reward {
            shape,
            weights,
            env,
            window: vec![0.0; shape.disc.input_len()],
            filled: false,
            scratch: vec![0.0; shape.scratch_len()],
        }
    }

    /// Evaluates one window with the core (sizes checked there too).
    fn eval(&mut self, window: &[f32]) -> PyResult<Eval> {
        let v = self
            .shape
            .forward(&self.weights[..], window, &mut self.scratch)
            .map_err(|e| PyValueError::new_err(format!("reward: {e}")))?;
        let (logits, gate) = self
            .shape
            .logits_and_gate(&self.scratch)
            .ok_or_else(|| PyRuntimeError::new_err("reward: scratch too small"))?;
        Ok((v.reward, v.top_option, logits.to_vec(), gate.to_vec()))
    }
}

#[pymethods]
impl Reward {
    /// Observation length.
    #[getter]
    fn obs_dim(&self) -> usize {
        self.shape.disc.obs_dim
    }

    /// Window length `n`: states per evaluation.
    #[getter]
    fn window(&self) -> usize {
        self.shape.disc.window
    }

    /// Number of reward options (1 for GAIRL).
    #[getter]
    fn options(&self) -> usize {
        self.shape.options
    }

    /// Gymnasium id of the model's environment.
    #[getter]
    fn env_id(&self) -> &str {
        &self.env
    }

    /// True after `reset()` until the first `observe`.
    #[getter]
    fn is_empty(&self) -> bool {
        !self.filled
    }

    /// An independent reward model with the same weights and an empty window.
    fn copy(&self) -> Reward {
        Reward::new(self.shape, self.weights.clone(), self.env.clone())
    }

    /// Empties the window: call at every episode start.
    fn reset(&mut self) {
        self.filled = false;
    }

    /// Appends the newest observation (`(obs_dim,)` float32, finite) to the window; the
    /// first one after `reset()` fills the whole window. A refused call changes nothing.
    fn observe(&mut self, obs: &Bound<'_, PyAny>) -> PyResult<()> {
        let d = self.shape.disc.obs_dim;
        let rows = arrays::rows(obs, d, false, "observe: obs")?;
        if self.filled {
            self.window.copy_within(d.., 0);
            let start = self.window.len() - d;
            self.window[start..].copy_from_slice(&rows.data);
        } else {
            for row in self.window.chunks_exact_mut(d) {
                row.copy_from_slice(&rows.data);
            }
            self.filled = true;
        }
        Ok(())
    }

    /// The reward of the window ending at the latest observation. The reward of the step
    /// into state `s_t` is the value after observing `s_t`.
    fn value(&mut self, py: Python<'_>) -> PyResult<RewardValue> {
        if !self.filled {
            return Err(PyRuntimeError::new_err(
                "value: no observation since reset(); call observe(obs) first",
            ));
        }
        let window = self.window.clone();
        let (reward, top_option, logits, gate) = self.eval(&window)?;
        Ok(RewardValue {
            reward,
            top_option,
            gate: PyArray1::from_vec(py, gate).unbind(),
            logits: PyArray1::from_vec(py, logits).unbind(),
        })
    }

    /// A whole path of states `(T, obs_dim)` float32: for each `t`, the value after
    /// observing `s_0 .. s_t` from an empty window. Returns `(rewards (T,) float32,
    /// gates (T, options) float32, top_options (T,) int64)`. Leaves the online window as
    /// it was.
    #[allow(clippy::type_complexity)]
    fn score<'py>(
        &mut self,
        py: Python<'py>,
        states: &Bound<'py, PyAny>,
    ) -> PyResult<(
        Bound<'py, PyArray1<f32>>,
        Bound<'py, numpy::PyArray2<f32>>,
        Bound<'py, PyArray1<i64>>,
    )> {
        let d = self.shape.disc.obs_dim;
        let rows = arrays::rows(states, d, true, "score: states")?;
        let n = self.shape.disc.window;
        let options = self.shape.options;
        let mut window = vec![0.0f32; self.window.len()];
        let (mut rewards, mut gates, mut tops) = (Vec::new(), Vec::new(), Vec::new());
        for t in 0..rows.n {
            path_window(&rows.data, d, n, t, &mut window)
                .map_err(|e| PyValueError::new_err(format!("score: {e}")))?;
            let (r, top, _, gate) = self.eval(&window)?;
            rewards.push(r);
            tops.push(top as i64);
            gates.extend_from_slice(&gate);
        }
        Ok((
            PyArray1::from_vec(py, rewards),
            arrays::matrix(py, gates, rows.n, options)?,
            PyArray1::from_vec(py, tops),
        ))
    }

    fn __repr__(&self) -> String {
        format!(
            "<gairl.Reward window {} options {} for {}>",
            self.shape.disc.window, self.shape.options, self.env
        )
    }
}
