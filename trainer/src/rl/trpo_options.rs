//! TRPO for an options policy ([`OptionsShape`]): Ω categorical heads, each step acted by
//! the head `k_i` its rollout recorded (design in `docs/policy-options.md`).
//!
//! The policy is piecewise, `pi(a|s_i) = pi_{k_i}(a|s_i)`, so the surrogate, its gradient,
//! the mean KL and the Fisher-vector product are sums over the steps of each head: the batch
//! is split by head (sample order kept), [`crate::rl::trpo`]'s batched sums run on each head
//! as a plain policy (its parameters gathered by [`OptionsShape::param_index`]), and
//! the results are scattered back. A step's gradient lands only in its own head's block and,
//! for [`Layout::Shared`](gairl_core::policy_options::Layout::Shared), the trunk, which adds
//! the heads' parts in ascending head order. Every sum has that fixed order (heads, then
//! [`crate::par::CHUNK`] chunks), so the result is the same for any thread count. Conjugate
//! gradient, the step size and the line search are TRPO's.

use crate::grad::policy::{BatchGrad, PolicyChunk, dot};
use crate::rl::trpo::{
    PolicyBatch, TrpoConfig, TrpoStats, conjugate_gradient, fvp_sum, line_search, prepare_chunks,
    surrogate_kl_sums, surrogate_sums,
};
use crate::timing::{IterTimes, Laps};
use core::cell::Cell;
use gairl_core::policy_options::OptionsShape;
use std::time::Instant;

/// Head `k`'s parameters as a plain policy's, from the options policy's `theta`.
pub fn gather<T: Copy>(shape: &OptionsShape, k: usize, theta: &[T]) -> Vec<T> {
    (0..shape.head.param_count())
        .map(|i| theta[shape.param_index(k, i)])
        .collect()
}

/// Adds head `k`'s plain-policy vector `part` into the options policy's `out`.
pub fn scatter_add(shape: &OptionsShape, k: usize, part: &[f64], out: &mut [f64]) {
    for (i, &v) in part.iter().enumerate() {
        out[shape.param_index(k, i)] += v;
    }
}

/// One head's share of the batch, prepared at the old parameters.
struct Group {
    head: usize,
    bg: BatchGrad,
    batch: PolicyBatch,
    chunks: Vec<PolicyChunk>,
    /// The group's samples in the Fisher subsample, and their chunks (`None`: all of
    /// them, the group's own chunks).
    fvp: Option<(usize, Vec<PolicyChunk>)>,
}

impl Group {
    fn fvp_chunks(&self) -> (usize, &[PolicyChunk]) {
        match &self.fvp {
            Some((n, c)) => (*n, c),
            None => (self.batch.len(), &self.chunks),
        }
    }
}

/// Splits `batch` by head, keeping sample order; heads without samples are left out.
fn groups(
    shape: &OptionsShape,
    params: &[f32],
    batch: &PolicyBatch,
    heads: &[u32],
    subsample: usize,
) -> Vec<Group> {
    let d = shape.head.obs_dim;
    let mut out = Vec::new();
    for k in 0..shape.heads {
        let mut sub = PolicyBatch::default();
        let mut fvp_idx = Vec::new();
        for (i, _) in heads.iter().enumerate().filter(|(_, h)| **h as usize == k) {
            if i % subsample == 0 {
                fvp_idx.push(sub.len());
            }
            sub.obs.extend_from_slice(&batch.obs[i * d..(i + 1) * d]);
            sub.actions.push(batch.actions[i]);
            sub.advantages.push(batch.advantages[i]);
        }
        if sub.is_empty() {
            continue;
        }
        let bg = BatchGrad::new(&shape.head, &gather(shape, k, params));
        let chunks = prepare_chunks(&bg, &sub, d, None);
        let fvp =
            (subsample > 1).then(|| (fvp_idx.len(), prepare_chunks(&bg, &sub, d, Some(&fvp_idx))));
        out.push(Group {
            head: k,
            bg,
            batch: sub,
            chunks,
            fvp,
        });
    }
    out
}

/// The mean surrogate gradient at the old parameters (with the entropy bonus's) and the
/// batch's mean entropy.
fn surrogate_gradient(
    shape: &OptionsShape,
    groups: &[Group],
    n: usize,
    beta: f64,
) -> (Vec<f64>, f64) {
    let (pc, a_n) = (shape.head.param_count(), shape.head.n_actions);
    let mut g = vec![0.0; shape.param_count()];
    let mut h = 0.0;
    for grp in groups {
        let sums = surrogate_sums(&grp.bg, &grp.chunks, &grp.batch, [a_n, pc], beta);
        scatter_add(shape, grp.head, &sums[..pc], &mut g);
        h += sums[pc];
    }
    let inv_n = 1.0 / n as f64;
    (g.iter().map(|v| v * inv_n).collect(), h * inv_n)
}

/// `(F + lambda I) v`, `F` the mean over the Fisher subsample of every group.
fn fisher(shape: &OptionsShape, groups: &[Group], v: &[f64], damping: f64) -> Vec<f64> {
    let pc = shape.head.param_count();
    let mut f = vec![0.0; shape.param_count()];
    let mut sub_n = 0;
    for grp in groups {
        let (n, chunks) = grp.fvp_chunks();
        let part = fvp_sum(&grp.bg, chunks, n, pc, &gather(shape, grp.head, v));
        scatter_add(shape, grp.head, &part, &mut f);
        sub_n += n;
    }
    let inv_sub = 1.0 / sub_n.max(1) as f64;
    f.iter()
        .zip(v)
        .map(|(f, vi)| f * inv_sub + damping * vi)
        .collect()
}

/// Mean surrogate and mean KL at candidate parameters (`None`: the old ones).
fn evaluate(
    shape: &OptionsShape,
    groups: &[Group],
    n: usize,
    cand: Option<&[f32]>,
    beta: f64,
) -> (f64, f64) {
    let (mut surr, mut kl) = (0.0, 0.0);
    for grp in groups {
        let head = cand.map(|p| gather(shape, grp.head, p));
        let s = surrogate_kl_sums(&shape.head, &grp.batch, &grp.chunks, head.as_deref(), beta);
        surr += s[0];
        kl += s[1];
    }
    let inv_n = 1.0 / n as f64;
    (surr * inv_n, kl * inv_n)
}

/// One TRPO update of an options policy's `params` on `batch`, step `i` acted by head
/// `heads[i]`. On rejection (or a batch that does not fit) `params` are the old ones.
pub fn update_timed(
    shape: &OptionsShape,
    params: &mut [f32],
    batch: &PolicyBatch,
    heads: &[u32],
    cfg: &TrpoConfig,
) -> (TrpoStats, IterTimes) {
    let mut times = IterTimes::default();
    let mut laps = Laps::start();
    let mut rejected = TrpoStats::rejected(cfg, 0.0);
    let n = batch.len();
    if n == 0
        || shape.validate().is_err()
        || batch.obs.len() != n * shape.head.obs_dim
        || batch.advantages.len() != n
        || heads.len() != n
        || heads.iter().any(|&k| k as usize >= shape.heads)
        || params.len() != shape.param_count()
    {
        return (rejected, times);
    }
    let groups = groups(shape, params, batch, heads, cfg.fvp_subsample.max(1));
    let beta = cfg.entropy_coef;
    let (g, entropy) = surrogate_gradient(shape, &groups, n, beta);
    rejected.entropy = entropy;
    times.policy_grad_s = laps.lap();
    let (count, fvp_s) = (Cell::new(0u64), Cell::new(0.0));
    let apply = |v: &[f64]| {
        let t0 = Instant::now();
        let f = fisher(shape, &groups, v, cfg.damping);
        count.set(count.get() + 1);
        fvp_s.set(fvp_s.get() + t0.elapsed().as_secs_f64());
        f
    };
    let x = conjugate_gradient(&apply, &g, cfg.cg_iters);
    let xfx = dot(&x, &apply(&x));
    (times.cg_s, times.fvps, times.fvp_s) = (laps.lap(), count.get(), fvp_s.get());
    if !(xfx.is_finite() && xfx > 0.0) || x.iter().any(|v| !v.is_finite()) {
        return (rejected, times);
    }
    let scale = libm::sqrt(2.0 * cfg.max_kl / xfx);
    let full_step: Vec<f64> = x.iter().map(|v| v * scale).collect();
    let eval = |cand: Option<&[f32]>| evaluate(shape, &groups, n, cand, beta);
    let stats = line_search(params, &full_step, cfg, &eval)
        .map_or(rejected, |s| TrpoStats { entropy, ..s });
    times.line_search_s = laps.lap();
    (stats, times)
}

/// [`update_timed`] without the times.
pub fn update(
    shape: &OptionsShape,
    params: &mut [f32],
    batch: &PolicyBatch,
    heads: &[u32],
    cfg: &TrpoConfig,
) -> TrpoStats {
    update_timed(shape, params, batch, heads, cfg).0
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::par;
    use gairl_core::math::Activation;
    use gairl_core::policy::PolicyShape;
    use gairl_core::policy_options::Layout;

    fn shape(layout: Layout) -> OptionsShape {
        OptionsShape {
            head: PolicyShape {
                obs_dim: 3,
                // 68 parameters a head: a multiple of 4, so that a head's block lines up
                // with `dot`'s four partial sums and one head's update can be compared
                // bit for bit with the plain policy's.
                hidden: [5, 5],
                n_actions: 3,
                activation: Activation::Tanh,
            },
            heads: 3,
            layout,
        }
    }

    /// Parameters, a batch of `n` steps and the heads that acted (head 2 never does).
    fn toy(s: &OptionsShape, n: usize) -> (Vec<f32>, PolicyBatch, Vec<u32>) {
        let p = (0..s.param_count())
            .map(|i| libm::sinf(i as f32 * 0.377 + 0.1) * 0.5)
            .collect();
        let batch = PolicyBatch {
            obs: (0..n * 3)
                .map(|i| libm::cosf(i as f32 * 1.91) * 0.8)
                .collect(),
            actions: (0..n).map(|i| ((i * 7 + i / 3) % 3) as u32).collect(),
            advantages: (0..n).map(|i| libm::sin(i as f64 * 0.37)).collect(),
        };
        let heads = (0..n).map(|i| ((i * 5) / 7 % 2) as u32).collect();
        (p, batch, heads)
    }

    /// The head's probabilities for step `i` at `theta`, through the core's forward pass.
    fn probs(s: &OptionsShape, theta: &[f32], obs: &[f32], k: usize) -> Vec<f32> {
        let mut scratch = vec![0.0; s.head.scratch_len()];
        s.head
            .forward_unchecked(&s.head_params(theta, k), obs, &mut scratch);
        scratch[scratch.len() - 3..].to_vec()
    }

    /// Mean surrogate and KL at `theta` against `old`, from the core's forward passes.
    fn reference(
        s: &OptionsShape,
        old: &[f32],
        theta: &[f32],
        (b, heads): (&PolicyBatch, &[u32]),
    ) -> (f64, f64) {
        let (mut surr, mut kl) = (0.0, 0.0);
        for (i, &k) in heads.iter().enumerate() {
            let o = &b.obs[i * 3..(i + 1) * 3];
            let k = k as usize;
            let (po, pn) = (probs(s, old, o, k), probs(s, theta, o, k));
            let a = b.actions[i] as usize;
            surr += pn[a] as f64 / po[a] as f64 * b.advantages[i];
            for (&x, &y) in po.iter().zip(&pn) {
                kl += x as f64 * (libm::log(x as f64) - libm::log(y as f64));
            }
        }
        (surr / b.len() as f64, kl / b.len() as f64)
    }

    #[test]
    fn gradient_and_fisher_match_finite_differences() {
        for layout in [Layout::Separate, Layout::Shared] {
            let s = shape(layout);
            let (p, batch, heads) = toy(&s, 70);
            let groups = groups(&s, &p, &batch, &heads, 1);
            let (g, _) = surrogate_gradient(&s, &groups, batch.len(), 0.0);
            let h = 1e-2f32;
            let mut worst = 0.0f64;
            for i in 0..p.len() {
                let (mut up, mut dn) = (p.clone(), p.clone());
                up[i] += h;
                dn[i] -= h;
                let f = |t: &[f32]| reference(&s, &p, t, (&batch, &heads)).0;
                let fd = (f(&up) - f(&dn)) / (2.0 * h as f64);
                worst = worst.max((fd - g[i]).abs() / (1e-2 + fd.abs().max(g[i].abs())));
            }
            assert!(
                worst < 2e-3,
                "{layout:?}: gradient, worst relative error {worst}"
            );
            // Head 2 never acted: its own parameters get nothing.
            let own = s.own_offset(2)..s.own_offset(2) + s.own_len();
            assert!(g[own.clone()].iter().all(|&v| v == 0.0));
            // v^T F v is the KL's curvature along v: KL(theta + t v) ~ t^2 v^T F v / 2.
            let v: Vec<f64> = (0..p.len()).map(|i| libm::cos(i as f64 * 1.7)).collect();
            let fv = fisher(&s, &groups, &v, 0.0);
            assert!(fv[own].iter().all(|&x| x == 0.0));
            let vfv = dot(&v, &fv);
            let t = 3e-2;
            let at = |sign: f64| {
                let q: Vec<f32> = p
                    .iter()
                    .zip(&v)
                    .map(|(&a, &b)| (a as f64 + sign * t * b) as f32)
                    .collect();
                reference(&s, &p, &q, (&batch, &heads)).1
            };
            let fd = (at(1.0) + at(-1.0)) / (t * t);
            assert!(
                (fd - vfv).abs() < 2e-2 * vfv.abs(),
                "{layout:?}: v^T F v {vfv} against {fd}"
            );
            // The line search's sums are the reference's.
            let (surr, kl) = evaluate(&s, &groups, batch.len(), Some(&p), 0.0);
            let (rs, rk) = reference(&s, &p, &p, (&batch, &heads));
            assert!((surr - rs).abs() < 1e-12 && kl.abs() < 1e-12 && rk.abs() < 1e-12);
        }
    }

    #[test]
    fn one_head_acting_everywhere_is_the_plain_policys_update() {
        // Separate heads, all steps by head 1: the update of head 1 is plain TRPO's on its
        // block, bit for bit, and the other heads do not move.
        let s = shape(Layout::Separate);
        let (p, batch, _) = toy(&s, par::CHUNK + 40);
        let heads = vec![1u32; batch.len()];
        let cfg = TrpoConfig::default();
        let mut q = p.clone();
        let stats = update(&s, &mut q, &batch, &heads, &cfg);
        let mut plain = gather(&s, 1, &p);
        let want = crate::rl::trpo::update(&s.head, &mut plain, &batch, &cfg);
        assert!(stats.accepted, "{stats:?}");
        assert_eq!(stats, want);
        assert_eq!(gather(&s, 1, &q), plain);
        for k in [0, 2] {
            assert_eq!(gather(&s, k, &q), gather(&s, k, &p));
        }
    }

    #[test]
    fn update_is_bit_identical_for_any_thread_count() {
        for (layout, sub) in [(Layout::Shared, 1), (Layout::Separate, 3)] {
            let s = shape(layout);
            let (p, batch, heads) = toy(&s, 2 * par::CHUNK + 77);
            let cfg = TrpoConfig {
                fvp_subsample: sub,
                ..TrpoConfig::default()
            };
            let run = |threads| {
                let mut q = p.clone();
                let st = par::with_threads(threads, || update(&s, &mut q, &batch, &heads, &cfg));
                (q, st)
            };
            let ((q1, s1), (q2, s2)) = (run(1), run(2));
            assert!(s1.accepted, "{s1:?}");
            assert!(s1.kl <= cfg.max_kl);
            assert_eq!(s1, s2);
            let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&q1), bits(&q2));
            assert_ne!(bits(&q1), bits(&p));
        }
    }

    #[test]
    fn a_batch_that_does_not_fit_changes_nothing() {
        let s = shape(Layout::Shared);
        let (p, batch, mut heads) = toy(&s, 20);
        heads[3] = 3;
        let mut q = p.clone();
        let st = update(&s, &mut q, &batch, &heads, &TrpoConfig::default());
        assert!(!st.accepted);
        assert_eq!(q, p);
        let st = update(&s, &mut q, &batch, &heads[1..], &TrpoConfig::default());
        assert!(!st.accepted);
        assert_eq!(q, p);
    }
}
