//! Figure 8: how a gated reward model shares the state space among its options.
//!
//! The gate is evaluated on every point of a regular grid over a box of states (`points`
//! values per dimension, `points^d` states). For each dimension and each of its grid values,
//! each option's gate probability is summed over the grid of the other dimensions (the
//! paper's "sum all activations across the mesh of all possible values for the other
//! dimensions"); we also report the average (the sum divided by `points^(d-1)`) and the
//! share of those states for which the option is the gate's first choice (the option
//! OptionGan rewards with).
//!
//! A window of `n > 1` states is filled with `n` copies of the grid state (a state held
//! still, as at the start of a path).

use anyhow::{Result, bail};
use gairl_core::reward::RewardShape;

/// Gate activations over a grid.
#[derive(Debug, Clone, PartialEq)]
pub struct GateMesh {
    /// Grid values of each dimension: `grid[dim][i]`.
    pub grid: Vec<Vec<f64>>,
    /// `sum[dim][i][option]`: the option's gate probability summed over the other
    /// dimensions' grid, with dimension `dim` at `grid[dim][i]`.
    pub sum: Vec<Vec<Vec<f64>>>,
    /// `top1[dim][i][option]`: the fraction of those states whose first choice it is.
    pub top1: Vec<Vec<Vec<f64>>>,
    /// States per (dimension, value) cell: `points^(d-1)`.
    pub cell: usize,
}

impl GateMesh {
    /// The average gate probability, `sum / cell`.
    pub fn mean(&self, dim: usize, i: usize, option: usize) -> f64 {
        self.sum[dim][i][option] / self.cell as f64
    }

    /// Each option's mean gate probability over the whole grid.
    pub fn overall(&self) -> Vec<f64> {
        let omega = self.sum[0][0].len();
        let n = self.grid[0].len();
        (0..omega)
            .map(|k| (0..n).map(|i| self.sum[0][i][k]).sum::<f64>() / (n * self.cell) as f64)
            .collect()
    }

    /// Each option's share of first choices over the whole grid.
    pub fn overall_top1(&self) -> Vec<f64> {
        let omega = self.top1[0][0].len();
        let n = self.grid[0].len();
        (0..omega)
            .map(|k| (0..n).map(|i| self.top1[0][i][k]).sum::<f64>() / n as f64)
            .collect()
    }
}

/// Evaluates the gate of `shape` (with `params`) over `points` values per dimension, evenly
/// spaced from `lo[d]` to `hi[d]`.
pub fn gate_mesh(
    shape: &RewardShape,
    params: &[f32],
    lo: &[f64],
    hi: &[f64],
    points: usize,
) -> Result<GateMesh> {
    let d = shape.disc.obs_dim;
    if !shape.has_gate() {
        bail!("the reward model has no gate (one option)");
    }
    if lo.len() != d || hi.len() != d || points < 2 {
        bail!("the mesh needs {d} bounds per side and at least 2 points");
    }
    if params.len() != shape.param_count() {
        bail!(
            "{} parameters for a reward model of {}",
            params.len(),
            shape.param_count()
        );
    }
    let omega = shape.options;
    let n = shape.disc.window;
    let grid: Vec<Vec<f64>> = (0..d)
        .map(|k| {
            (0..points)
                .map(|i| lo[k] + (hi[k] - lo[k]) * i as f64 / (points - 1) as f64)
                .collect()
        })
        .collect();
    let total = points.pow(d as u32);
    let mut sum = vec![vec![vec![0.0; omega]; points]; d];
    let mut top = vec![vec![vec![0.0; omega]; points]; d];
    let mut scratch = vec![0.0f32; shape.scratch_len()];
    let mut window = vec![0.0f32; n * d];
    let mut idx = vec![0usize; d];
    for flat in 0..total {
        let mut r = flat;
        for (k, slot) in idx.iter_mut().enumerate() {
            *slot = r % points;
            r /= points;
            for t in 0..n {
                window[t * d + k] = grid[k][*slot] as f32;
            }
        }
        let v = shape.forward(params, &window, &mut scratch)?;
        let Some((_, g)) = shape.logits_and_gate(&scratch) else {
            bail!("no gate output");
        };
        for (k, &i) in idx.iter().enumerate() {
            for (o, &gi) in g.iter().enumerate() {
                sum[k][i][o] += gi as f64;
            }
            top[k][i][v.top_option] += 1.0;
        }
    }
    let cell = total / points;
    for cells in &mut top {
        for c in cells.iter_mut() {
            c.iter_mut().for_each(|v| *v /= cell as f64);
        }
    }
    Ok(GateMesh {
        grid,
        sum,
        top1: top,
        cell,
    })
}
