//! Trust Region Policy Optimisation (Schulman et al. 2015), as rllab ran it for the paper.
//!
//! Maximise the surrogate `L(θ) = mean(π_θ(a|s) / π_old(a|s) * A)` subject to the mean
//! `KL(π_old || π_θ) <= δ`: the natural gradient direction `x = (F + λI)^-1 g` by conjugate
//! gradient with exact Fisher-vector products (forward-mode `J v`, the categorical Fisher
//! `diag(p) - p p^T`, then the backward pass `J^T`), the step `sqrt(2δ / x^T F x) x`, and a
//! backtracking line search that takes the first step improving the surrogate within the
//! KL bound, or else restores the old parameters.
//!
//! An optional entropy bonus (`entropy_coef`, the stabiliser the paper's conclusion lists)
//! adds `β mean H(π_θ(·|s))` to the surrogate, so the step also keeps the policy from
//! collapsing early; at `β = 0` (the default) the update is bit for bit the plain one.

use crate::grad::policy::{BatchGrad, PolicyChunk, dot, forward_batch};
use crate::par;
use crate::timing::{IterTimes, Laps};
use core::cell::Cell;
use gairl_core::policy::PolicyShape;
use serde::{Deserialize, Serialize};
use std::time::Instant;

/// TRPO's settings (rllab's defaults, which the paper used).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TrpoConfig {
    /// Trust region: the largest mean KL of a step.
    pub max_kl: f64,
    /// Conjugate-gradient iterations.
    pub cg_iters: usize,
    /// Damping `λ` added to the Fisher matrix.
    pub damping: f64,
    /// Line search shrink factor per backtrack.
    pub backtrack_ratio: f64,
    /// Line search steps before giving up.
    pub max_backtracks: usize,
    /// Use every k-th sample for Fisher-vector products (1 = all; baselines uses 5).
    pub fvp_subsample: usize,
    /// Weight `β` of the mean policy entropy added to the surrogate (0 = none).
    pub entropy_coef: f64,
}

impl Default for TrpoConfig {
    fn default() -> Self {
        TrpoConfig {
            max_kl: 0.01,
            cg_iters: 10,
            damping: 1e-5,
            backtrack_ratio: 0.8,
            max_backtracks: 15,
            fvp_subsample: 1,
            entropy_coef: 0.0,
        }
    }
}

impl TrpoConfig {
    /// Checks that every setting is usable.
    pub fn validate(&self) -> Result<(), String> {
        if !(self.max_kl > 0.0 && self.max_kl.is_finite()) {
            return Err(format!("trpo.max_kl must be positive, got {}", self.max_kl));
        }
        if self.cg_iters == 0 {
            return Err("trpo.cg_iters must be at least 1".into());
        }
        if !(self.damping >= 0.0 && self.damping.is_finite()) {
            return Err(format!("trpo.damping must be >= 0, got {}", self.damping));
        }
        if !(self.backtrack_ratio > 0.0 && self.backtrack_ratio < 1.0) {
            return Err(format!(
                "trpo.backtrack_ratio must be in (0, 1), got {}",
                self.backtrack_ratio
            ));
        }
        if self.fvp_subsample == 0 {
            return Err("trpo.fvp_subsample must be at least 1".into());
        }
        if !(self.entropy_coef >= 0.0 && self.entropy_coef.is_finite()) {
            return Err(format!(
                "trpo.entropy_coef must be >= 0, got {}",
                self.entropy_coef
            ));
        }
        Ok(())
    }
}

/// The data of one policy update.
#[derive(Debug, Clone, Default)]
pub struct PolicyBatch {
    /// Observations where actions were taken, row-major `[N][obs_dim]`.
    pub obs: Vec<f32>,
    /// Actions taken.
    pub actions: Vec<u32>,
    /// Advantages (already centred and scaled if wanted).
    pub advantages: Vec<f64>,
}

impl PolicyBatch {
    /// Number of samples.
    pub fn len(&self) -> usize {
        self.actions.len()
    }

    /// `true` without samples.
    pub fn is_empty(&self) -> bool {
        self.actions.is_empty()
    }
}

/// What one TRPO update did.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TrpoStats {
    /// Mean KL(π_old || π_new) of the accepted step (0 if rejected).
    pub kl: f64,
    /// Surrogate improvement of the accepted step (0 if rejected).
    pub surrogate_gain: f64,
    /// Backtracks before acceptance (`max_backtracks` if none was accepted).
    pub backtracks: usize,
    /// Whether the parameters changed.
    pub accepted: bool,
    /// Mean entropy (nats) of the policy the batch was sampled with.
    pub entropy: f64,
}

impl TrpoStats {
    /// An update that left the parameters as they were: no step accepted after
    /// `max_backtracks`, with the batch policy's mean `entropy`.
    pub fn rejected(cfg: &TrpoConfig, entropy: f64) -> TrpoStats {
        TrpoStats {
            kl: 0.0,
            surrogate_gain: 0.0,
            backtracks: cfg.max_backtracks,
            accepted: false,
            entropy,
        }
    }
}

/// Entropy `H(p) = -Σ p log p` of one distribution, in nats (zero probabilities add 0).
pub fn entropy(p: &[f32]) -> f64 {
    let mut h = 0.0;
    for &pj in p {
        if pj > 0.0 {
            h -= pj as f64 * libm::log(pj as f64);
        }
    }
    h
}

/// Adds `β dH/dz` to `dl`, the gradient with respect to the logits `z` of a softmax `p`
/// of entropy `h`: `dH/dz_j = -p_j (log p_j + h)`.
fn add_entropy_grad(p: &[f32], h: f64, beta: f64, dl: &mut [f64]) {
    for (dj, &pj) in dl.iter_mut().zip(p) {
        if pj > 0.0 {
            let pj = pj as f64;
            *dj -= beta * pj * (libm::log(pj) + h);
        }
    }
}

/// The samples `idx` of `batch` in chunks of [`par::CHUNK`] (the chunks
/// [`par::chunked_sum`] hands out over `0..idx.len()`), each prepared by `bg`.
pub(crate) fn prepare_chunks(
    bg: &BatchGrad,
    batch: &PolicyBatch,
    d: usize,
    idx: Option<&[usize]>,
) -> Vec<PolicyChunk> {
    let n = idx.map_or(batch.len(), <[usize]>::len);
    par::map_indexed(n.div_ceil(par::CHUNK), |c| {
        let range = c * par::CHUNK..((c + 1) * par::CHUNK).min(n);
        match idx {
            None => bg.chunk(&batch.obs[range.start * d..range.end * d]),
            Some(idx) => {
                let mut obs = Vec::with_capacity(range.len() * d);
                for &i in &idx[range] {
                    obs.extend_from_slice(&batch.obs[i * d..(i + 1) * d]);
                }
                bg.chunk(&obs)
            }
        }
    })
}

/// One TRPO update of `params` on `batch`. Returns what happened; on rejection `params`
/// are exactly the old ones.
///
/// The work runs per chunk of [`par::CHUNK`] samples with matrix-matrix products
/// ([`BatchGrad`]): the forward passes are the core's bit for bit, and every sum has a fixed
/// order, so the result is the same for any thread count.
pub fn update(
    shape: &PolicyShape,
    params: &mut [f32],
    batch: &PolicyBatch,
    cfg: &TrpoConfig,
) -> TrpoStats {
    update_timed(shape, params, batch, cfg).0
}

/// [`update`], and the wall time of its parts (gradient, CG with its Fisher-vector
/// products, line search). Timing reads a clock only: the stats and parameters are
/// [`update`]'s bit for bit.
pub fn update_timed(
    shape: &PolicyShape,
    params: &mut [f32],
    batch: &PolicyBatch,
    cfg: &TrpoConfig,
) -> (TrpoStats, IterTimes) {
    let mut times = IterTimes::default();
    let mut laps = Laps::start();
    let mut rejected = TrpoStats::rejected(cfg, 0.0);
    let n = batch.len();
    if n == 0
        || batch.obs.len() != n * shape.obs_dim
        || batch.advantages.len() != n
        || params.len() != shape.param_count()
    {
        return (rejected, times);
    }
    let bg = BatchGrad::new(shape, params);
    let chunks = prepare_chunks(&bg, batch, shape.obs_dim, None);
    let np = params.len();
    let (g, entropy) = surrogate_gradient(&bg, &chunks, batch, [shape.n_actions, np], cfg);
    rejected.entropy = entropy;
    times.policy_grad_s = laps.lap();

    let fvp = Fisher::new(&bg, &chunks, batch, [shape.obs_dim, np], cfg);
    let apply = |v: &[f64]| fvp.apply(v);
    let x = conjugate_gradient(&apply, &g, cfg.cg_iters);
    let xfx = dot(&x, &fvp.apply(&x));
    (times.cg_s, times.fvp_s, times.fvps) = (laps.lap(), fvp.seconds.get(), fvp.count.get());
    if !(xfx.is_finite() && xfx > 0.0) || x.iter().any(|v| !v.is_finite()) {
        return (rejected, times);
    }
    let scale = libm::sqrt(2.0 * cfg.max_kl / xfx);
    let full_step: Vec<f64> = x.iter().map(|v| v * scale).collect();
    let search = LineSearch {
        shape,
        batch,
        chunks: &chunks,
        beta: cfg.entropy_coef,
    };
    let stats = search
        .run(params, &full_step, cfg)
        .map_or(rejected, |s| TrpoStats { entropy, ..s });
    times.line_search_s = laps.lap();
    (stats, times)
}

/// Surrogate gradient at θ_old: mean A (onehot(a) - p) back through the network, plus the
/// entropy bonus's gradient; and the batch's mean entropy.
fn surrogate_gradient(
    bg: &BatchGrad,
    chunks: &[PolicyChunk],
    batch: &PolicyBatch,
    [a_n, np]: [usize; 2],
    cfg: &TrpoConfig,
) -> (Vec<f64>, f64) {
    let inv_n = 1.0 / batch.len() as f64;
    let g = surrogate_sums(bg, chunks, batch, [a_n, np], cfg.entropy_coef);
    let entropy = g[np] * inv_n;
    (g[..np].iter().map(|v| v * inv_n).collect(), entropy)
}

/// The sums behind [`surrogate_gradient`]: `sum_i J_i^T (A_i (onehot(a_i) - p_i) + beta
/// dH_i/dz)` over the batch in chunk order, then the entropies' sum in the extra last slot.
pub(crate) fn surrogate_sums(
    bg: &BatchGrad,
    chunks: &[PolicyChunk],
    batch: &PolicyBatch,
    [a_n, np]: [usize; 2],
    beta: f64,
) -> Vec<f64> {
    let n = batch.len();
    // The extra last slot sums the policy's entropy.
    par::chunked_sum(n, np + 1, |range| {
        let chunk = &chunks[range.start / par::CHUNK];
        debug_assert_eq!(chunk.len(), range.len());
        let mut grad = vec![0.0; np + 1];
        let mut dl = vec![0.0; range.len() * a_n];
        let mut h_sum = 0.0;
        for ((i, p), dl) in range
            .zip(chunk.forward().probs.chunks_exact(a_n))
            .zip(dl.chunks_exact_mut(a_n))
        {
            let adv = batch.advantages[i];
            for (j, dj) in dl.iter_mut().enumerate() {
                let onehot = if j as u32 == batch.actions[i] {
                    1.0
                } else {
                    0.0
                };
                *dj = adv * (onehot - p[j] as f64);
            }
            let h = entropy(p);
            h_sum += h;
            if beta != 0.0 {
                add_entropy_grad(p, h, beta, dl);
            }
        }
        bg.backward(chunk, &dl, &mut grad[..np]);
        grad[np] = h_sum;
        grad
    })
}

/// `sum_s J_s^T F(p_s) J_s v` over the `n` samples of `chunks`, in chunk order.
pub(crate) fn fvp_sum(
    bg: &BatchGrad,
    chunks: &[PolicyChunk],
    n: usize,
    np: usize,
    v: &[f64],
) -> Vec<f64> {
    par::chunked_sum(n, np, |range| {
        let chunk = &chunks[range.start / par::CHUNK];
        debug_assert_eq!(chunk.len(), range.len());
        let mut grad = vec![0.0; np];
        bg.fvp(chunk, v, &mut grad);
        grad
    })
}

/// Damped Fisher-vector products on every `fvp_subsample`-th sample, counted and timed.
struct Fisher<'a> {
    bg: &'a BatchGrad,
    /// The subsample's chunks (`None`: the batch's own).
    own: Option<Vec<PolicyChunk>>,
    all: &'a [PolicyChunk],
    sub_n: usize,
    np: usize,
    damping: f64,
    count: Cell<u64>,
    seconds: Cell<f64>,
}

impl<'a> Fisher<'a> {
    fn new(
        bg: &'a BatchGrad,
        all: &'a [PolicyChunk],
        batch: &PolicyBatch,
        [d, np]: [usize; 2],
        cfg: &TrpoConfig,
    ) -> Fisher<'a> {
        let (own, sub_n) = if cfg.fvp_subsample <= 1 {
            (None, batch.len())
        } else {
            let idx: Vec<usize> = (0..batch.len()).step_by(cfg.fvp_subsample).collect();
            (Some(prepare_chunks(bg, batch, d, Some(&idx))), idx.len())
        };
        Fisher {
            bg,
            own,
            all,
            sub_n,
            np,
            damping: cfg.damping,
            count: Cell::new(0),
            seconds: Cell::new(0.0),
        }
    }

    /// `(F + λI) v`, `F` the mean over the subsample.
    fn apply(&self, v: &[f64]) -> Vec<f64> {
        let t0 = Instant::now();
        let sub = self.own.as_deref().unwrap_or(self.all);
        let np = self.np;
        let inv_sub = 1.0 / self.sub_n as f64;
        let sum = fvp_sum(self.bg, sub, self.sub_n, np, v);
        let out = sum
            .iter()
            .zip(v)
            .map(|(f, vi)| f * inv_sub + self.damping * vi)
            .collect();
        self.count.set(self.count.get() + 1);
        self.seconds
            .set(self.seconds.get() + t0.elapsed().as_secs_f64());
        out
    }
}

/// The backtracking line search over the batch's chunks.
struct LineSearch<'a> {
    shape: &'a PolicyShape,
    batch: &'a PolicyBatch,
    chunks: &'a [PolicyChunk],
    beta: f64,
}

impl LineSearch<'_> {
    /// Mean surrogate and mean KL at candidate parameters (batched forward passes,
    /// bit-identical to the core's; the per-sample terms added in sample order). `None`
    /// evaluates at the old parameters: their forward pass is the chunks' own (the same
    /// bits a new forward pass would give), so it is not recomputed.
    fn evaluate(&self, cand: Option<&[f32]>) -> (f64, f64) {
        let inv_n = 1.0 / self.batch.len() as f64;
        let sums = surrogate_kl_sums(self.shape, self.batch, self.chunks, cand, self.beta);
        (sums[0] * inv_n, sums[1] * inv_n)
    }

    /// [`line_search`] with [`LineSearch::evaluate`].
    fn run(&self, params: &mut [f32], full_step: &[f64], cfg: &TrpoConfig) -> Option<TrpoStats> {
        line_search(params, full_step, cfg, &|cand| self.evaluate(cand))
    }
}

/// The sums behind [`LineSearch::evaluate`]: `[sum_i ratio_i A_i (+ beta H_i), sum_i
/// KL_i]` over `batch` in chunk order, at candidate parameters `cand` (`None`: the old
/// ones, the chunks' own forward pass).
pub(crate) fn surrogate_kl_sums(
    shape: &PolicyShape,
    batch: &PolicyBatch,
    chunks: &[PolicyChunk],
    cand: Option<&[f32]>,
    beta: f64,
) -> Vec<f64> {
    let a_n = shape.n_actions;
    par::chunked_sum(batch.len(), 2, |range| {
        let chunk = &chunks[range.start / par::CHUNK];
        debug_assert_eq!(chunk.len(), range.len());
        let new = cand.map(|p| forward_batch(shape, p, chunk.obs()));
        let new_probs = new.as_ref().map_or(&chunk.forward().probs, |f| &f.probs);
        let mut acc = vec![0.0; 2];
        for ((i, p_new), p_old) in range
            .zip(new_probs.chunks_exact(a_n))
            .zip(chunk.forward().probs.chunks_exact(a_n))
        {
            let a = batch.actions[i] as usize;
            acc[0] += (p_new[a] as f64 / p_old[a] as f64) * batch.advantages[i];
            if beta != 0.0 {
                acc[0] += beta * entropy(p_new);
            }
            let mut kl = 0.0;
            for (&po, &pn) in p_old.iter().zip(p_new) {
                if po > 0.0 {
                    kl += po as f64 * (libm::log(po as f64) - libm::log((pn as f64).max(1e-300)));
                }
            }
            acc[1] += kl;
        }
        acc
    })
}

/// The mean surrogate and mean KL at candidate parameters (`None`: the old ones).
pub(crate) type Evaluate<'a> = dyn Fn(Option<&[f32]>) -> (f64, f64) + 'a;

/// Takes the first step `ratio * full_step` (ratio shrinking by `backtrack_ratio`) that
/// improves the mean surrogate within the KL bound, `evaluate(cand)` giving both (`None`:
/// at the old parameters); `None` (and the old `params`) if no step does. The stats'
/// entropy is left to the caller.
pub(crate) fn line_search(
    params: &mut [f32],
    full_step: &[f64],
    cfg: &TrpoConfig,
    evaluate: &Evaluate<'_>,
) -> Option<TrpoStats> {
    let old: Vec<f32> = params.to_vec();
    let (surr_old, _) = evaluate(None);
    let mut ratio = 1.0;
    for k in 0..cfg.max_backtracks {
        for ((p, &o), &s) in params.iter_mut().zip(&old).zip(full_step) {
            *p = (o as f64 + ratio * s) as f32;
        }
        let (surr, kl) = evaluate(Some(params));
        if surr.is_finite() && kl.is_finite() && surr > surr_old && kl <= cfg.max_kl {
            return Some(TrpoStats {
                kl,
                surrogate_gain: surr - surr_old,
                backtracks: k,
                accepted: true,
                entropy: 0.0,
            });
        }
        ratio *= cfg.backtrack_ratio;
    }
    params.copy_from_slice(&old);
    None
}

/// Solves `A x = b` by `iters` conjugate-gradient iterations from `x = 0` (rllab's CG,
/// stopping early when the residual is below 1e-10).
pub fn conjugate_gradient(a: &dyn Fn(&[f64]) -> Vec<f64>, b: &[f64], iters: usize) -> Vec<f64> {
    let mut x = vec![0.0; b.len()];
    let mut r = b.to_vec();
    let mut p = b.to_vec();
    let mut rr = dot(&r, &r);
    for _ in 0..iters {
        if rr < 1e-10 {
            break;
        }
        let ap = a(&p);
        let alpha = rr / dot(&p, &ap);
        for ((xi, ri), (&pi, &api)) in x.iter_mut().zip(&mut r).zip(p.iter().zip(&ap)) {
            *xi += alpha * pi;
            *ri -= alpha * api;
        }
        let rr_new = dot(&r, &r);
        let beta = rr_new / rr;
        for (pi, &ri) in p.iter_mut().zip(&r) {
            *pi = ri + beta * *pi;
        }
        rr = rr_new;
    }
    x
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A small CartPole-like batch for a policy of `shape`.
    fn toy_batch(shape: &PolicyShape, n: usize) -> (Vec<f32>, PolicyBatch) {
        let params = (0..shape.param_count())
            .map(|i| libm::sinf(i as f32 * 0.377 + 0.1) * 0.3)
            .collect();
        let obs = (0..n * shape.obs_dim)
            .map(|i| libm::cosf(i as f32 * 1.91) * 0.5)
            .collect();
        let actions = (0..n)
            .map(|i| ((i * 7 + i / 3) % shape.n_actions) as u32)
            .collect();
        let advantages = (0..n).map(|i| libm::sin(i as f64 * 0.37)).collect();
        (
            params,
            PolicyBatch {
                obs,
                actions,
                advantages,
            },
        )
    }

    #[test]
    fn update_is_bit_identical_for_any_thread_count() {
        let shape = PolicyShape::paper(4, 2);
        // More than two chunks, the last one partial.
        let (params, batch) = toy_batch(&shape, 2 * par::CHUNK + 77);
        for (sub, beta) in [(1, 0.0), (3, 0.0), (1, 0.01)] {
            let cfg = TrpoConfig {
                fvp_subsample: sub,
                entropy_coef: beta,
                ..TrpoConfig::default()
            };
            let run = |threads| {
                let mut p = params.clone();
                let stats = par::with_threads(threads, || update(&shape, &mut p, &batch, &cfg));
                (p, stats)
            };
            let (p1, s1) = run(1);
            let (p2, s2) = run(2);
            assert!(s1.accepted, "{s1:?}");
            assert_eq!(s1, s2);
            let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&p1), bits(&p2));
            assert_ne!(bits(&p1), bits(&params));
        }
    }

    #[test]
    fn entropy_gradient_matches_central_differences() {
        // dH/dz of a softmax, against differences of H(softmax(z)) in f64.
        let softmax = |z: &[f64]| {
            let m = z.iter().fold(f64::MIN, |m, &v| m.max(v));
            let e: Vec<f64> = z.iter().map(|v| libm::exp(v - m)).collect();
            let s: f64 = e.iter().sum();
            e.iter().map(|v| v / s).collect::<Vec<f64>>()
        };
        let h = |z: &[f64]| -softmax(z).iter().map(|p| p * libm::log(*p)).sum::<f64>();
        for z in [[0.3, -1.2, 0.7], [2.5, 0.0, -3.0], [0.0, 0.0, 0.0]] {
            let p: Vec<f32> = softmax(&z).iter().map(|&v| v as f32).collect();
            let mut dl = [0.0; 3];
            add_entropy_grad(&p, entropy(&p), 2.0, &mut dl);
            for j in 0..3 {
                let (mut up, mut down) = (z, z);
                up[j] += 1e-5;
                down[j] -= 1e-5;
                let num = 2.0 * (h(&up) - h(&down)) / 2e-5;
                assert!(
                    (dl[j] - num).abs() < 1e-5,
                    "z {z:?} j {j}: {} vs {num}",
                    dl[j]
                );
            }
        }
        assert_eq!(entropy(&[1.0, 0.0]), 0.0);
        assert!((entropy(&[0.5, 0.5]) - core::f64::consts::LN_2).abs() < 1e-12);
    }

    #[test]
    fn the_entropy_bonus_raises_entropy_and_is_off_by_default() {
        let shape = PolicyShape::paper(4, 2);
        let (params, mut batch) = toy_batch(&shape, par::CHUNK + 77);
        // No advantage at all: the plain surrogate cannot improve, so the step is rejected...
        batch.advantages.iter_mut().for_each(|a| *a = 0.0);
        let mut p0 = params.clone();
        let plain = update(&shape, &mut p0, &batch, &TrpoConfig::default());
        assert!(!plain.accepted, "{plain:?}");
        assert_eq!(p0, params);
        assert!(plain.entropy > 0.0 && plain.entropy < core::f64::consts::LN_2);
        // ...while the entropy bonus alone moves the policy towards uniform actions.
        let cfg = TrpoConfig {
            entropy_coef: 0.1,
            ..TrpoConfig::default()
        };
        let mut p1 = params.clone();
        let s1 = update(&shape, &mut p1, &batch, &cfg);
        assert!(s1.accepted, "{s1:?}");
        assert_eq!(s1.entropy, plain.entropy);
        let after = update(&shape, &mut p1.clone(), &batch, &TrpoConfig::default());
        assert!(
            after.entropy > s1.entropy,
            "{} -> {}",
            s1.entropy,
            after.entropy
        );
        // The surrogate gain is β times the entropy gained.
        let gained = after.entropy - s1.entropy;
        assert!((s1.surrogate_gain - 0.1 * gained).abs() < 1e-9 * (1.0 + gained));
        // And with advantages, β = 0 is the plain update bit for bit.
        let (_, batch) = toy_batch(&shape, par::CHUNK + 77);
        let (mut a, mut b) = (params.clone(), params.clone());
        let explicit = TrpoConfig {
            entropy_coef: 0.0,
            ..TrpoConfig::default()
        };
        assert_eq!(
            update(&shape, &mut a, &batch, &TrpoConfig::default()),
            update(&shape, &mut b, &batch, &explicit)
        );
        assert_eq!(a, b);
        assert!(
            TrpoConfig {
                entropy_coef: -0.1,
                ..TrpoConfig::default()
            }
            .validate()
            .is_err()
        );
        assert!(
            TrpoConfig {
                entropy_coef: f64::NAN,
                ..TrpoConfig::default()
            }
            .validate()
            .is_err()
        );
    }

    #[test]
    fn update_matches_the_per_sample_reference() {
        // The natural-gradient direction from batched passes against one from the
        // per-sample passes (the pre-batching implementation), on an odd-sized policy.
        use crate::grad::policy::{PolicyGrad, categorical_fisher};
        use gairl_core::math::Activation;
        let shape = PolicyShape {
            obs_dim: 3,
            hidden: [9, 11],
            n_actions: 3,
            activation: Activation::Tanh,
        };
        let (params, batch) = toy_batch(&shape, par::CHUNK + 40);
        let n = batch.len();
        let (d, a_n, np) = (shape.obs_dim, shape.n_actions, params.len());
        let sl = shape.scratch_len();
        let mut scratch = vec![0.0f32; n * sl];
        for (i, s) in scratch.chunks_exact_mut(sl).enumerate() {
            shape.forward_unchecked(&params[..], &batch.obs[i * d..(i + 1) * d], s);
        }
        let mut pg = PolicyGrad::new(&shape, &params);
        let fvp_ref = |v: &[f64]| {
            let mut pg = PolicyGrad::new(&shape, &params);
            let mut f = vec![0.0; np];
            let mut u = vec![0.0; a_n];
            for i in 0..n {
                let s = &scratch[i * sl..(i + 1) * sl];
                let o = &batch.obs[i * d..(i + 1) * d];
                let t = pg.tangent(o, s, v).to_vec();
                categorical_fisher(&s[sl - a_n..], &t, &mut u);
                pg.backward(o, s, &u, &mut f);
            }
            f.iter()
                .zip(v)
                .map(|(f, v)| f / n as f64 + 1e-5 * v)
                .collect::<Vec<f64>>()
        };
        let bg = BatchGrad::new(&shape, &params);
        let chunks = prepare_chunks(&bg, &batch, d, None);
        let fvp_new = |v: &[f64]| {
            let sum = par::chunked_sum(n, np, |range| {
                let mut g = vec![0.0; np];
                bg.fvp(&chunks[range.start / par::CHUNK], v, &mut g);
                g
            });
            sum.iter()
                .zip(v)
                .map(|(f, v)| f / n as f64 + 1e-5 * v)
                .collect::<Vec<f64>>()
        };
        let mut g = vec![0.0; np];
        let mut dl = vec![0.0; a_n];
        for i in 0..n {
            let s = &scratch[i * sl..(i + 1) * sl];
            for (j, dj) in dl.iter_mut().enumerate() {
                let onehot = if j as u32 == batch.actions[i] {
                    1.0
                } else {
                    0.0
                };
                *dj = batch.advantages[i] * (onehot - s[sl - a_n + j] as f64);
            }
            pg.backward(&batch.obs[i * d..(i + 1) * d], s, &dl, &mut g);
        }
        let x_ref = conjugate_gradient(&fvp_ref, &g, 10);
        let x_new = conjugate_gradient(&fvp_new, &g, 10);
        let scale = x_ref.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        for (a, b) in x_ref.iter().zip(&x_new) {
            assert!((a - b).abs() < 1e-8 * scale, "{a} vs {b}");
        }
    }

    #[test]
    fn cg_solves_a_small_spd_system() {
        let m = [[4.0, 1.0, 0.0], [1.0, 3.0, 0.5], [0.0, 0.5, 2.0]];
        let a = |v: &[f64]| {
            (0..3)
                .map(|i| (0..3).map(|j| m[i][j] * v[j]).sum())
                .collect::<Vec<f64>>()
        };
        let x = conjugate_gradient(&a, &[1.0, 2.0, 3.0], 10);
        let back = a(&x);
        for (b, want) in back.iter().zip([1.0, 2.0, 3.0]) {
            assert!((b - want).abs() < 1e-9);
        }
    }
}
