//! TRPO for the diagonal Gaussian policy ([`GaussianShape`], continuous actions).
//!
//! The step is [`crate::rl::trpo`]'s with the Gaussian's pieces from
//! [`crate::grad::gaussian`]: the surrogate `mean(exp(log p_new(a|s) - log p_old(a|s)) A)`
//! and its gradient at the old parameters `mean(A d log p / d theta)`, the Fisher-vector
//! product `J^T J v / sigma^2` (and `2 v` for `log_std`), conjugate gradient on the damped
//! Fisher, the step `sqrt(2 delta / x^T F x) x` and the same backtracking line search on
//! the analytic mean `KL(old || new)`. The log-probabilities are of the actions as drawn
//! (unclipped), as in rllab and SB3.
//!
//! The entropy bonus `beta H` (`entropy_coef`) is state independent for this head:
//! `H = sum_i log_std_i + action_dim (1/2 + ln(2 pi) / 2)`, so its gradient is `beta` on
//! each `log_std`. Every sum runs per chunk of [`par::CHUNK`] samples, combined in chunk
//! order: the same bits for any thread count.

use crate::grad::gaussian::{GaussianGrad, diag_gaussian_kl};
use crate::grad::policy::{PolicyChunk, dot, forward_batch};
use crate::par;
use crate::rl::trpo::{TrpoConfig, TrpoStats, conjugate_gradient, line_search};
use crate::timing::{IterTimes, Laps};
use core::cell::Cell;
use gairl_core::gaussian::{GaussianShape, HALF_LN_2PI, log_density};
use std::time::Instant;

/// The data of one Gaussian policy update.
#[derive(Debug, Clone, Default)]
pub struct GaussianBatch {
    /// Observations where actions were taken, row-major `[N][obs_dim]`.
    pub obs: Vec<f32>,
    /// Actions taken (as drawn, unclipped), row-major `[N][action_dim]`.
    pub actions: Vec<f32>,
    /// Advantages (already centred and scaled if wanted).
    pub advantages: Vec<f64>,
}

impl GaussianBatch {
    /// Number of samples.
    pub fn len(&self) -> usize {
        self.advantages.len()
    }

    /// `true` without samples.
    pub fn is_empty(&self) -> bool {
        self.advantages.is_empty()
    }
}

/// Entropy of a diagonal Gaussian with these log-stds, in nats.
pub fn gaussian_entropy(log_std: &[f32]) -> f64 {
    let mut h = 0.0;
    for &ls in log_std {
        h += f64::from(ls) + 0.5 + HALF_LN_2PI;
    }
    h
}

/// The batch's samples `idx` (all if `None`) in chunks of [`par::CHUNK`], with their
/// actions, prepared by `gg`.
fn prepare(
    gg: &GaussianGrad,
    batch: &GaussianBatch,
    [d, a_n]: [usize; 2],
    idx: Option<&[usize]>,
) -> Vec<(PolicyChunk, Vec<f32>)> {
    let n = idx.map_or(batch.len(), <[usize]>::len);
    par::map_indexed(n.div_ceil(par::CHUNK), |c| {
        let range = c * par::CHUNK..((c + 1) * par::CHUNK).min(n);
        let rows: Vec<usize> = match idx {
            None => range.collect(),
            Some(idx) => idx[range].to_vec(),
        };
        let (mut obs, mut act) = (Vec::new(), Vec::new());
        for &i in &rows {
            obs.extend_from_slice(&batch.obs[i * d..(i + 1) * d]);
            act.extend_from_slice(&batch.actions[i * a_n..(i + 1) * a_n]);
        }
        (gg.chunk(&obs), act)
    })
}

/// One TRPO update of the Gaussian policy `params` on `batch`, and the wall time of its
/// parts; on rejection `params` are exactly the old ones. A batch of the wrong sizes is
/// rejected without a step.
pub fn update_timed(
    shape: &GaussianShape,
    params: &mut [f32],
    batch: &GaussianBatch,
    cfg: &TrpoConfig,
) -> (TrpoStats, IterTimes) {
    let mut times = IterTimes::default();
    let mut laps = Laps::start();
    let (d, a_n, np) = (shape.obs_dim, shape.action_dim, shape.param_count());
    let n = batch.len();
    let off = shape.log_std_offset();
    let rejected = TrpoStats::rejected(cfg, gaussian_entropy(params.get(off..).unwrap_or(&[])));
    if n == 0 || batch.obs.len() != n * d || batch.actions.len() != n * a_n || params.len() != np {
        return (rejected, times);
    }
    let gg = GaussianGrad::new(shape, params);
    let chunks = prepare(&gg, batch, [d, a_n], None);
    let g = surrogate_gradient(&gg, &chunks, batch, np, cfg.entropy_coef);
    times.policy_grad_s = laps.lap();

    let sub: Option<Vec<(PolicyChunk, Vec<f32>)>> = (cfg.fvp_subsample > 1).then(|| {
        let idx: Vec<usize> = (0..n).step_by(cfg.fvp_subsample).collect();
        prepare(&gg, batch, [d, a_n], Some(&idx))
    });
    let fisher_chunks = sub.as_deref().unwrap_or(&chunks);
    let sub_n: usize = fisher_chunks.iter().map(|(c, _)| c.len()).sum();
    let (fvps, fvp_s) = (Cell::new(0u64), Cell::new(0.0f64));
    let apply = |v: &[f64]| {
        let t0 = Instant::now();
        fvps.set(fvps.get() + 1);
        let sum = par::chunked_sum(sub_n, np, |range| {
            let mut grad = vec![0.0; np];
            gg.fvp(&fisher_chunks[range.start / par::CHUNK].0, v, &mut grad);
            grad
        });
        let inv = 1.0 / sub_n as f64;
        let out = sum
            .iter()
            .zip(v)
            .map(|(f, vi)| f * inv + cfg.damping * vi)
            .collect::<Vec<f64>>();
        fvp_s.set(fvp_s.get() + t0.elapsed().as_secs_f64());
        out
    };
    let x = conjugate_gradient(&apply, &g, cfg.cg_iters);
    let xfx = dot(&x, &apply(&x));
    (times.cg_s, times.fvp_s, times.fvps) = (laps.lap(), fvp_s.get(), fvps.get());
    if !(xfx.is_finite() && xfx > 0.0) || x.iter().any(|v| !v.is_finite()) {
        return (rejected, times);
    }
    let scale = libm::sqrt(2.0 * cfg.max_kl / xfx);
    let full_step: Vec<f64> = x.iter().map(|v| v * scale).collect();
    let search = Search {
        shape,
        gg: &gg,
        batch,
        chunks: &chunks,
        beta: cfg.entropy_coef,
    };
    let stats = search.run(params, &full_step, cfg).unwrap_or(rejected);
    times.line_search_s = laps.lap();
    (
        TrpoStats {
            entropy: rejected.entropy,
            ..stats
        },
        times,
    )
}

/// `mean(A d log p / d theta)` at the old parameters, plus `beta` on each `log_std`.
fn surrogate_gradient(
    gg: &GaussianGrad,
    chunks: &[(PolicyChunk, Vec<f32>)],
    batch: &GaussianBatch,
    np: usize,
    beta: f64,
) -> Vec<f64> {
    let n = batch.len();
    let sum = par::chunked_sum(n, np, |range| {
        let (chunk, actions) = &chunks[range.start / par::CHUNK];
        let mut grad = vec![0.0; np];
        gg.log_prob_backward(chunk, actions, &batch.advantages[range], &mut grad);
        grad
    });
    let inv_n = 1.0 / n as f64;
    let off = np - gg.log_std().len();
    sum.iter()
        .enumerate()
        .map(|(i, g)| g * inv_n + if i >= off { beta } else { 0.0 })
        .collect()
}

/// The backtracking line search over the batch's chunks.
struct Search<'a> {
    shape: &'a GaussianShape,
    gg: &'a GaussianGrad,
    batch: &'a GaussianBatch,
    chunks: &'a [(PolicyChunk, Vec<f32>)],
    beta: f64,
}

impl Search<'_> {
    /// Mean surrogate (with the entropy bonus) and mean KL(old || cand), per-sample terms
    /// in sample order.
    fn evaluate(&self, cand: &[f32], old_logp: &[Vec<f64>]) -> (f64, f64) {
        let (a_n, off) = (self.shape.action_dim, self.shape.log_std_offset());
        let net = self.shape.mean_net();
        let (ls_old, ls_new) = (self.gg.log_std(), &cand[off..]);
        let n = self.batch.len();
        let sums = par::chunked_sum(n, 2, |range| {
            let c = range.start / par::CHUNK;
            let (chunk, actions) = &self.chunks[c];
            let new = forward_batch(&net, &cand[..off], chunk.obs());
            let old_means = chunk.forward().logits.chunks_exact(a_n);
            let mut acc = vec![0.0; 2];
            for ((((i, m_new), m_old), a), lp_old) in range
                .zip(new.logits.chunks_exact(a_n))
                .zip(old_means)
                .zip(actions.chunks_exact(a_n))
                .zip(&old_logp[c])
            {
                let lp_new = log_density(a, m_new, ls_new.iter().copied());
                acc[0] += libm::exp(lp_new - lp_old) * self.batch.advantages[i];
                acc[1] += diag_gaussian_kl(m_old, ls_old, m_new, ls_new);
            }
            acc
        });
        let inv_n = 1.0 / n as f64;
        let bonus = if self.beta != 0.0 {
            self.beta * gaussian_entropy(ls_new)
        } else {
            0.0
        };
        (sums[0] * inv_n + bonus, sums[1] * inv_n)
    }

    /// TRPO's [`line_search`] with [`Search::evaluate`] against the old log-probabilities.
    fn run(&self, params: &mut [f32], full_step: &[f64], cfg: &TrpoConfig) -> Option<TrpoStats> {
        let old: Vec<f32> = params.to_vec();
        let old_logp: Vec<Vec<f64>> = self
            .chunks
            .iter()
            .map(|(chunk, actions)| self.gg.log_probs(chunk, actions))
            .collect();
        let evaluate = |cand: Option<&[f32]>| self.evaluate(cand.unwrap_or(&old), &old_logp);
        line_search(params, full_step, cfg, &evaluate)
    }
}
