//! Gradients of the categorical policy: backward passes and Jacobian-vector products.
//!
//! The forward pass is always the core's ([`PolicyShape::forward_unchecked`]), or
//! [`forward_batch`], which computes the same sums in the same order as matrix products and
//! so gives the same bits; every probability the trainer optimises is bit for bit what the
//! runtime computes. Backward and tangent passes run in f64 from the stored f32 activations.
//!
//! Two forms:
//! * [`PolicyGrad`]: one sample at a time (behavioural cloning, tests).
//! * [`BatchGrad`] on [`PolicyChunk`]s: a chunk of samples at a time as matrix-matrix
//!   products ([`crate::grad::linalg`]), with the direction-independent part of the Jacobian kept
//!   per chunk, for TRPO's Fisher-vector products. The batched passes agree with the
//!   per-sample ones to rounding (the layer-2 and layer-3 weight gradients bit for bit).

use crate::grad::linalg::{activate, add_column_sums, gemm_nn, gemm_tn};
use gairl_core::layers::Dense;
use gairl_core::policy::PolicyShape;

/// `sum_j a[j] * b[j]` in a fixed order: four interleaved partial sums (`j mod 4`) added as
/// `(s0 + s1) + (s2 + s3)` at the end. The same on every target, and it vectorises.
#[inline]
pub fn dot(a: &[f64], b: &[f64]) -> f64 {
    let mut s = [0.0f64; 4];
    let mut ca = a.chunks_exact(4);
    let mut cb = b.chunks_exact(4);
    for (x, y) in (&mut ca).zip(&mut cb) {
        for k in 0..4 {
            s[k] += x[k] * y[k];
        }
    }
    for (k, (x, y)) in ca.remainder().iter().zip(cb.remainder()).enumerate() {
        s[k] += x * y;
    }
    (s[0] + s[1]) + (s[2] + s[3])
}

/// Adds the gradient of a dense layer's parameters, `dW[i][j] += x[i] dy[j]`, `db += dy`.
fn dense_param_grad(layer: &Dense, x: &[f32], dy: &[f64], grad: &mut [f64]) {
    let n = layer.output;
    let (gw, gb) = grad.split_at_mut(layer.bias_offset());
    for (row, &xi) in gw.chunks_exact_mut(n).zip(x) {
        let xi = xi as f64;
        for (g, &d) in row.iter_mut().zip(dy) {
            *g += xi * d;
        }
    }
    for (g, &d) in gb.iter_mut().zip(dy) {
        *g += d;
    }
}

/// `dx[i] = act'(h[i]) * sum_j W[i][j] dy[j]`: back through a dense layer and the
/// activation that produced its input `h`.
fn dense_input_grad(
    shape: &PolicyShape,
    w: &[f64],
    n_out: usize,
    h: &[f32],
    dy: &[f64],
    dx: &mut [f64],
) {
    for ((d, row), &hi) in dx.iter_mut().zip(w.chunks_exact(n_out)).zip(h) {
        *d = dot(row, dy) * shape.activation.derivative_from_output(hi) as f64;
    }
}

/// `t_y[j] = v_b[j] + sum_i x[i] V[i][j] + sum_i t_x[i] W[i][j]`: the tangent of a dense
/// layer's output along a parameter direction `v` (layer block `v_layer`), with input `x`
/// and input tangent `t_x` (`None` for the first layer, whose input is fixed).
fn dense_tangent(
    layer: &Dense,
    w: &[f64],
    v_layer: &[f64],
    x: &[f32],
    t_x: Option<&[f64]>,
    t_y: &mut [f64],
) {
    let n = layer.output;
    let (vw, vb) = v_layer.split_at(layer.bias_offset());
    t_y.copy_from_slice(&vb[..n]);
    for (row, &xi) in vw.chunks_exact(n).zip(x) {
        let xi = xi as f64;
        for (t, &v) in t_y.iter_mut().zip(row) {
            *t += xi * v;
        }
    }
    if let Some(t_x) = t_x {
        for (row, &ti) in w.chunks_exact(n).zip(t_x) {
            for (t, &wv) in t_y.iter_mut().zip(row) {
                *t += ti * wv;
            }
        }
    }
}

/// Per-batch work buffers for the backward and tangent passes.
#[derive(Debug, Clone)]
pub struct PolicyGrad {
    shape: PolicyShape,
    /// Each layer's weight matrix as f64, in the core's input-major layout.
    w: [Vec<f64>; 3],
    d_h1: Vec<f64>,
    d_h2: Vec<f64>,
    t_h1: Vec<f64>,
    t_h2: Vec<f64>,
    t_logits: Vec<f64>,
}

impl PolicyGrad {
    /// Buffers for `params` of `shape` (`params.len()` must be `shape.param_count()`).
    pub fn new(shape: &PolicyShape, params: &[f32]) -> Self {
        let layers = shape.layers();
        let offsets = shape.layer_offsets();
        let w = core::array::from_fn(|k| {
            let l = layers[k];
            params[offsets[k]..offsets[k] + l.bias_offset()]
                .iter()
                .map(|&v| v as f64)
                .collect()
        });
        PolicyGrad {
            shape: *shape,
            w,
            d_h1: vec![0.0; shape.hidden[0]],
            d_h2: vec![0.0; shape.hidden[1]],
            t_h1: vec![0.0; shape.hidden[0]],
            t_h2: vec![0.0; shape.hidden[1]],
            t_logits: vec![0.0; shape.n_actions],
        }
    }

    /// Adds `(d logits / d params)^T d_logits` for one sample into `grad`.
    ///
    /// `scratch` holds the sample's activations from the core's forward pass.
    pub fn backward(&mut self, obs: &[f32], scratch: &[f32], d_logits: &[f64], grad: &mut [f64]) {
        let s = self.shape;
        let Some(parts) = s.split_scratch(scratch) else {
            return;
        };
        let [l1, l2, l3] = s.layers();
        let [o1, o2, o3] = s.layer_offsets();
        dense_param_grad(
            &l3,
            parts.h2,
            d_logits,
            &mut grad[o3..o3 + l3.param_count()],
        );
        dense_input_grad(
            &s,
            &self.w[2],
            l3.output,
            parts.h2,
            d_logits,
            &mut self.d_h2,
        );
        dense_param_grad(
            &l2,
            parts.h1,
            &self.d_h2,
            &mut grad[o2..o2 + l2.param_count()],
        );
        dense_input_grad(
            &s,
            &self.w[1],
            l2.output,
            parts.h1,
            &self.d_h2,
            &mut self.d_h1,
        );
        dense_param_grad(&l1, obs, &self.d_h1, &mut grad[o1..o1 + l1.param_count()]);
    }

    /// The logits' tangent `J v` along parameter direction `v` for one sample.
    pub fn tangent(&mut self, obs: &[f32], scratch: &[f32], v: &[f64]) -> &[f64] {
        let s = self.shape;
        let Some(parts) = s.split_scratch(scratch) else {
            return &self.t_logits;
        };
        let [l1, l2, l3] = s.layers();
        let [o1, o2, o3] = s.layer_offsets();
        dense_tangent(
            &l1,
            &self.w[0],
            &v[o1..o1 + l1.param_count()],
            obs,
            None,
            &mut self.t_h1,
        );
        for (t, &h) in self.t_h1.iter_mut().zip(parts.h1) {
            *t *= s.activation.derivative_from_output(h) as f64;
        }
        dense_tangent(
            &l2,
            &self.w[1],
            &v[o2..o2 + l2.param_count()],
            parts.h1,
            Some(&self.t_h1),
            &mut self.t_h2,
        );
        for (t, &h) in self.t_h2.iter_mut().zip(parts.h2) {
            *t *= s.activation.derivative_from_output(h) as f64;
        }
        dense_tangent(
            &l3,
            &self.w[2],
            &v[o3..o3 + l3.param_count()],
            parts.h2,
            Some(&self.t_h2),
            &mut self.t_logits,
        );
        &self.t_logits
    }
}

/// `(diag(p) - p p^T) t`: the Fisher information of a categorical distribution in logit
/// space, applied to `t`.
pub fn categorical_fisher(p: &[f32], t: &[f64], out: &mut [f64]) {
    let mean: f64 = p.iter().zip(t).map(|(&pi, &ti)| pi as f64 * ti).sum();
    for ((o, &pi), &ti) in out.iter_mut().zip(p).zip(t) {
        *o = pi as f64 * (ti - mean);
    }
}

// ----------------------------------------------------------------------------------------
// Batched passes: a chunk of samples at a time, as matrix-matrix products (crate::grad::linalg).

/// The forward pass of `n` samples at once, kept as matrices (row `s` is sample `s`).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct BatchForward {
    /// Samples.
    pub n: usize,
    /// First hidden layer outputs (after the activation), `[n][hidden[0]]`.
    pub h1: Vec<f32>,
    /// Second hidden layer outputs, `[n][hidden[1]]`.
    pub h2: Vec<f32>,
    /// Logits, `[n][n_actions]`.
    pub logits: Vec<f32>,
    /// Action probabilities, `[n][n_actions]`.
    pub probs: Vec<f32>,
}

/// `y[s][j] = b[j] + sum_i x[s][i] W[i][j]` for every row `s` of `x`, in f32: row by row
/// exactly the core's [`Dense::forward`] (the bias first, then the inputs in ascending
/// order, one rounding per operation), computed as one matrix product.
fn dense_forward_batch(layer: &Dense, p: &[f32], n: usize, x: &[f32], y: &mut Vec<f32>) {
    let (w, b) = p[..layer.param_count()].split_at(layer.bias_offset());
    y.clear();
    for _ in 0..n {
        y.extend_from_slice(b);
    }
    gemm_nn(
        n,
        layer.output,
        layer.input,
        x,
        layer.input,
        w,
        layer.output,
        y,
        layer.output,
    );
}

/// The core's forward pass ([`PolicyShape::forward_unchecked`]) for every row of `obs`
/// (`[n][obs_dim]`), bit for bit, as matrix products: each hidden unit and logit is the same
/// f32 sum in the same order, then the same activation and softmax.
///
/// Panics if `params.len() != shape.param_count()` or `obs` is not whole rows.
pub fn forward_batch(shape: &PolicyShape, params: &[f32], obs: &[f32]) -> BatchForward {
    assert_eq!(params.len(), shape.param_count(), "policy parameter count");
    assert_eq!(obs.len() % shape.obs_dim, 0, "observation rows");
    let n = obs.len() / shape.obs_dim;
    let [l1, l2, l3] = shape.layers();
    let [o1, o2, o3] = shape.layer_offsets();
    let mut f = BatchForward {
        n,
        ..BatchForward::default()
    };
    dense_forward_batch(&l1, &params[o1..], n, obs, &mut f.h1);
    activate(shape.activation, &mut f.h1);
    dense_forward_batch(&l2, &params[o2..], n, &f.h1, &mut f.h2);
    activate(shape.activation, &mut f.h2);
    dense_forward_batch(&l3, &params[o3..], n, &f.h2, &mut f.logits);
    let a = shape.n_actions;
    f.probs = vec![0.0; n * a];
    for (z, p) in f.logits.chunks_exact(a).zip(f.probs.chunks_exact_mut(a)) {
        gairl_core::math::softmax(z, p);
    }
    f
}

/// A chunk of samples prepared for batched gradients at fixed parameters: the forward
/// pass, the activations' derivatives and the part of the Jacobian that does not depend on
/// the direction of a Jacobian-vector product.
///
/// With `z` the logits and `a1`, `a2` the pre-activations of the hidden layers, the chunk
/// keeps `gamma_c[s] = dz_c / da1` for every action `c`:
/// `gamma_c[s][k] = act'(h1[s][k]) * sum_j W2[k][j] (act'(h2[s][j]) W3[j][c])` (the sum over
/// `j` ascending). Then the first layer's part of `J v` is `<gamma_c, dv a1>` and its part of
/// `J^T u` is `sum_c u_c gamma_c`, so a Fisher-vector product needs only two matrix
/// products of the size of layer 2 per chunk, not four.
#[derive(Debug, Clone)]
pub struct PolicyChunk {
    obs: Vec<f32>,
    fwd: BatchForward,
    /// `act'(h2)`, `[n][hidden[1]]` (computed in f32 from the output, as the per-sample
    /// passes do).
    dh2: Vec<f64>,
    /// `gamma_c`, `[n_actions][n][hidden[0]]`.
    gamma: Vec<f64>,
}

impl PolicyChunk {
    /// Samples in the chunk.
    pub fn len(&self) -> usize {
        self.fwd.n
    }

    /// `true` without samples.
    pub fn is_empty(&self) -> bool {
        self.fwd.n == 0
    }

    /// The observations, `[n][obs_dim]`.
    pub fn obs(&self) -> &[f32] {
        &self.obs
    }

    /// The forward pass at the chunk's parameters (bit-identical to the core's).
    pub fn forward(&self) -> &BatchForward {
        &self.fwd
    }

    /// `gamma_c`, `[n][h1]`.
    fn gamma_c(&self, c: usize, h1: usize) -> &[f64] {
        let len = self.fwd.n * h1;
        &self.gamma[c * len..(c + 1) * len]
    }
}

/// Batched backward passes and Jacobian-vector products of one policy at fixed parameters,
/// on [`PolicyChunk`]s. All arithmetic is f64 from the f32 activations, like [`PolicyGrad`];
/// every sum has a fixed order (the products' orders are [`crate::grad::linalg`]'s), so results
/// depend only on the chunk's samples, never on threads.
#[derive(Debug, Clone)]
pub struct BatchGrad {
    shape: PolicyShape,
    params: Vec<f32>,
    /// `W2^T`, `[hidden[1]][hidden[0]]`.
    w2t: Vec<f64>,
    /// `W3`, `[hidden[1]][n_actions]` (the core's layout).
    w3: Vec<f64>,
    /// `W3^T`, `[n_actions][hidden[1]]`.
    w3t: Vec<f64>,
}

/// Rows of `n` copies of `b`.
fn repeat_rows(b: &[f64], n: usize) -> Vec<f64> {
    let mut out = Vec::with_capacity(b.len() * n);
    for _ in 0..n {
        out.extend_from_slice(b);
    }
    out
}

/// `x[i] *= y[i]`.
fn mul_assign(x: &mut [f64], y: &[f64]) {
    for (a, &b) in x.iter_mut().zip(y) {
        *a *= b;
    }
}

impl BatchGrad {
    /// For `params` of `shape` (panics unless `params.len() == shape.param_count()`).
    pub fn new(shape: &PolicyShape, params: &[f32]) -> Self {
        assert_eq!(params.len(), shape.param_count(), "policy parameter count");
        let [_, l2, l3] = shape.layers();
        let [_, o2, o3] = shape.layer_offsets();
        let w2 = &params[o2..o2 + l2.bias_offset()];
        let w3: Vec<f64> = params[o3..o3 + l3.bias_offset()]
            .iter()
            .map(|&v| v as f64)
            .collect();
        let (h1, h2, a) = (shape.hidden[0], shape.hidden[1], shape.n_actions);
        let mut w2t = vec![0.0; h1 * h2];
        for k in 0..h1 {
            for j in 0..h2 {
                w2t[j * h1 + k] = w2[k * h2 + j] as f64;
            }
        }
        let mut w3t = vec![0.0; h2 * a];
        for j in 0..h2 {
            for c in 0..a {
                w3t[c * h2 + j] = w3[j * a + c];
            }
        }
        BatchGrad {
            shape: *shape,
            params: params.to_vec(),
            w2t,
            w3,
            w3t,
        }
    }

    /// The parameters.
    pub fn params(&self) -> &[f32] {
        &self.params
    }

    /// Prepares the samples `obs` (`[n][obs_dim]`): the forward pass and `gamma` (see
    /// [`PolicyChunk`]).
    pub fn chunk(&self, obs: &[f32]) -> PolicyChunk {
        let s = &self.shape;
        let fwd = forward_batch(s, &self.params, obs);
        let n = fwd.n;
        let (h1, h2, na) = (s.hidden[0], s.hidden[1], s.n_actions);
        let deriv = |h: &[f32]| -> Vec<f64> {
            h.iter()
                .map(|&y| s.activation.derivative_from_output(y) as f64)
                .collect()
        };
        let dh1 = deriv(&fwd.h1);
        let dh2 = deriv(&fwd.h2);
        let mut gamma = vec![0.0; na * n * h1];
        let mut delta = vec![0.0; n * h2];
        for c in 0..na {
            let g = &mut gamma[c * n * h1..(c + 1) * n * h1];
            // delta_c[s][j] = dz_c / da2[s][j] = act'(h2[s][j]) W3[j][c]
            for (drow, hrow) in delta.chunks_exact_mut(h2).zip(dh2.chunks_exact(h2)) {
                for (j, (d, &dh)) in drow.iter_mut().zip(hrow).enumerate() {
                    *d = dh * self.w3[j * na + c];
                }
            }
            gemm_nn(n, h1, h2, &delta, h2, &self.w2t, h1, g, h1);
            mul_assign(g, &dh1);
        }
        PolicyChunk {
            obs: obs.to_vec(),
            fwd,
            dh2,
            gamma,
        }
    }

    /// The logits' tangents `J v` of every sample, `[n][n_actions]`:
    ///
    /// ```text
    /// t[s][c] = ((vb3[c] + sum_j h2[s][j] V3[j][c]) + sum_j q2[s][j] W3[j][c])
    ///  + dot(gamma_c[s], p1[s])
    /// ```
    ///
    /// with `p1 = vb1 + obs V1`, `p2 = vb2 + h1 V2`, `q2 = act'(h2) * p2` (products in
    /// [`crate::grad::linalg`]'s order, `dot` the fixed-order [`dot`]).
    pub fn tangent(&self, chunk: &PolicyChunk, v: &[f64]) -> Vec<f64> {
        let s = &self.shape;
        let n = chunk.len();
        let (d, h1, h2, na) = (s.obs_dim, s.hidden[0], s.hidden[1], s.n_actions);
        let [l1, l2, l3] = s.layers();
        let [o1, o2, o3] = s.layer_offsets();
        let (v1, vb1) = v[o1..o1 + l1.param_count()].split_at(l1.bias_offset());
        let (v2, vb2) = v[o2..o2 + l2.param_count()].split_at(l2.bias_offset());
        let (v3, vb3) = v[o3..o3 + l3.param_count()].split_at(l3.bias_offset());
        let mut p1 = repeat_rows(vb1, n);
        gemm_nn(n, h1, d, &chunk.obs, d, v1, h1, &mut p1, h1);
        let mut q2 = repeat_rows(vb2, n);
        gemm_nn(n, h2, h1, &chunk.fwd.h1, h1, v2, h2, &mut q2, h2);
        mul_assign(&mut q2, &chunk.dh2);
        let mut t = repeat_rows(vb3, n);
        gemm_nn(n, na, h2, &chunk.fwd.h2, h2, v3, na, &mut t, na);
        gemm_nn(n, na, h2, &q2, h2, &self.w3, na, &mut t, na);
        for c in 0..na {
            let g = chunk.gamma_c(c, h1);
            for ((trow, grow), prow) in t
                .chunks_exact_mut(na)
                .zip(g.chunks_exact(h1))
                .zip(p1.chunks_exact(h1))
            {
                trow[c] += dot(grow, prow);
            }
        }
        t
    }

    /// Adds `sum_s (dz[s] / d params)^T u[s]` into `grad`, for `u` of `[n][n_actions]`:
    ///
    /// * layer 3: `gW3 += h2^T u`, `gb3 += sum_s u[s]`;
    /// * layer 2: `e2 = act'(h2) * (u W3^T)`, `gW2 += h1^T e2`, `gb2 += sum_s e2[s]`;
    /// * layer 1: `e1[s] = sum_c u[s][c] gamma_c[s]` (`c` ascending), `gW1 += obs^T e1`,
    ///   `gb1 += sum_s e1[s]`;
    ///
    /// every sum over samples in ascending order onto the old value of `grad` (so a chunk
    /// adds exactly what [`PolicyGrad::backward`] sample by sample would add to the layer-3 and
    /// layer-2 blocks).
    pub fn backward(&self, chunk: &PolicyChunk, u: &[f64], grad: &mut [f64]) {
        let s = &self.shape;
        let n = chunk.len();
        let (d, h1, h2, na) = (s.obs_dim, s.hidden[0], s.hidden[1], s.n_actions);
        let [l1, l2, l3] = s.layers();
        let [o1, o2, o3] = s.layer_offsets();
        let u = &u[..n * na];
        {
            let (gw, gb) = grad[o3..o3 + l3.param_count()].split_at_mut(l3.bias_offset());
            gemm_tn(h2, na, n, &chunk.fwd.h2, h2, u, na, gw, na);
            add_column_sums(n, na, u, na, gb);
        }
        // e2[s][j] = act'(h2[s][j]) * ((0 + u[s][0] W3[j][0]) + u[s][1] W3[j][1] + ...)
        let mut e2 = vec![0.0; n * h2];
        for ((erow, urow), drow) in e2
            .chunks_exact_mut(h2)
            .zip(u.chunks_exact(na))
            .zip(chunk.dh2.chunks_exact(h2))
        {
            for (&uc, wrow) in urow.iter().zip(self.w3t.chunks_exact(h2)) {
                for (e, &w) in erow.iter_mut().zip(wrow) {
                    *e += uc * w;
                }
            }
            mul_assign(erow, drow);
        }
        {
            let (gw, gb) = grad[o2..o2 + l2.param_count()].split_at_mut(l2.bias_offset());
            gemm_tn(h1, h2, n, &chunk.fwd.h1, h1, &e2, h2, gw, h2);
            add_column_sums(n, h2, &e2, h2, gb);
        }
        let mut e1 = vec![0.0; n * h1];
        for c in 0..na {
            let g = chunk.gamma_c(c, h1);
            for ((erow, grow), urow) in e1
                .chunks_exact_mut(h1)
                .zip(g.chunks_exact(h1))
                .zip(u.chunks_exact(na))
            {
                let uc = urow[c];
                for (e, &gv) in erow.iter_mut().zip(grow) {
                    *e += uc * gv;
                }
            }
        }
        let (gw, gb) = grad[o1..o1 + l1.param_count()].split_at_mut(l1.bias_offset());
        gemm_tn(d, h1, n, &chunk.obs, d, &e1, h1, gw, h1);
        add_column_sums(n, h1, &e1, h1, gb);
    }

    /// Adds the chunk's Fisher-vector product `sum_s J[s]^T F(p[s]) J[s] v` into `grad`:
    /// [`BatchGrad::tangent`], [`categorical_fisher`] per sample, [`BatchGrad::backward`].
    pub fn fvp(&self, chunk: &PolicyChunk, v: &[f64], grad: &mut [f64]) {
        let na = self.shape.n_actions;
        let t = self.tangent(chunk, v);
        let mut u = vec![0.0; t.len()];
        for ((p, t), u) in chunk
            .fwd
            .probs
            .chunks_exact(na)
            .zip(t.chunks_exact(na))
            .zip(u.chunks_exact_mut(na))
        {
            categorical_fisher(p, t, u);
        }
        self.backward(chunk, &u, grad);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use gairl_core::math::Activation;

    fn setup(act: Activation) -> (PolicyShape, Vec<f32>) {
        let shape = PolicyShape {
            obs_dim: 3,
            hidden: [5, 6],
            n_actions: 3,
            activation: act,
        };
        let p = (0..shape.param_count())
            .map(|i| libm::sinf(i as f32 * 0.77 + 0.3) * 0.6)
            .collect();
        (shape, p)
    }

    /// f64 loss used for the checks: `sum_j c_j log p_j` (a log-likelihood-like function of
    /// the logits with non-trivial curvature).
    fn loss(shape: &PolicyShape, p: &[f32], obs: &[f32]) -> f64 {
        let mut s = vec![0.0; shape.scratch_len()];
        let probs = shape.forward(p, obs, &mut s).unwrap();
        let c = [0.7, -1.3, 0.4];
        probs
            .iter()
            .zip(c)
            .map(|(&q, c)| c * libm::log(q as f64))
            .sum()
    }

    #[test]
    fn backward_matches_central_differences_in_every_block() {
        for act in [Activation::Tanh, Activation::Relu, Activation::Sigmoid] {
            let (shape, p) = setup(act);
            let obs = [0.3f32, -0.8, 0.5];
            let mut s = vec![0.0; shape.scratch_len()];
            let probs = shape.forward(&p[..], &obs, &mut s).unwrap().to_vec();
            // d/dz of sum_j c_j log softmax_j = c - p * sum(c)
            let c = [0.7, -1.3, 0.4];
            let csum: f64 = c.iter().sum();
            let d: Vec<f64> = probs
                .iter()
                .zip(c)
                .map(|(&q, c)| c - q as f64 * csum)
                .collect();
            let mut g = vec![0.0; p.len()];
            PolicyGrad::new(&shape, &p).backward(&obs, &s, &d, &mut g);
            // f32 forward: a step of 1e-2 keeps rounding noise (~1e-7 / 1e-2) far below the
            // truncation error (~h^2 = 1e-4 relative), so 2e-3 relative is a real bound.
            let h = 1e-2f32;
            let mut worst = 0.0f64;
            for i in 0..p.len() {
                let (mut up, mut dn) = (p.clone(), p.clone());
                up[i] += h;
                dn[i] -= h;
                let fd = (loss(&shape, &up, &obs) - loss(&shape, &dn, &obs)) / (2.0 * h as f64);
                let err = (fd - g[i]).abs() / (1e-2 + fd.abs().max(g[i].abs()));
                worst = worst.max(err);
            }
            assert!(worst < 2e-3, "{act:?}: worst relative error {worst}");
        }
    }

    #[test]
    fn tangent_is_the_jacobian_times_v() {
        let (shape, p) = setup(Activation::Tanh);
        let obs = [0.3f32, -0.8, 0.5];
        let mut s = vec![0.0; shape.scratch_len()];
        shape.forward(&p[..], &obs, &mut s).unwrap();
        let v: Vec<f64> = (0..p.len()).map(|i| libm::cos(i as f64 * 1.7)).collect();
        let mut pg = PolicyGrad::new(&shape, &p);
        let t = pg.tangent(&obs, &s, &v).to_vec();
        // J v by central differences of the logits along v.
        let h = 1e-2;
        let logits_at = |sign: f64| {
            let q: Vec<f32> = p
                .iter()
                .zip(&v)
                .map(|(&a, &b)| (a as f64 + sign * h * b) as f32)
                .collect();
            let mut s = vec![0.0; shape.scratch_len()];
            shape.forward(&q[..], &obs, &mut s).unwrap();
            shape.split_scratch(&s).unwrap().logits.to_vec()
        };
        let (up, dn) = (logits_at(1.0), logits_at(-1.0));
        for j in 0..3 {
            let fd = (up[j] as f64 - dn[j] as f64) / (2.0 * h);
            assert!(
                (fd - t[j]).abs() < 2e-3 * (1.0 + fd.abs()),
                "{j}: {fd} vs {}",
                t[j]
            );
        }
        // And J^T u from the backward pass satisfies <J v, u> = <v, J^T u>.
        let u = [0.5, -0.25, 1.5];
        let mut g = vec![0.0; p.len()];
        pg.backward(&obs, &s, &u, &mut g);
        let lhs: f64 = t.iter().zip(u).map(|(a, b)| a * b).sum();
        let rhs: f64 = v.iter().zip(&g).map(|(a, b)| a * b).sum();
        assert!(
            (lhs - rhs).abs() < 1e-9 * (1.0 + lhs.abs()),
            "{lhs} vs {rhs}"
        );
    }

    /// An odd-sized policy (nothing a multiple of a register block) and `n` observations.
    fn odd_setup(act: Activation, n: usize) -> (PolicyShape, Vec<f32>, Vec<f32>) {
        let shape = PolicyShape {
            obs_dim: 5,
            hidden: [7, 13],
            n_actions: 3,
            activation: act,
        };
        let p = (0..shape.param_count())
            .map(|i| libm::sinf(i as f32 * 0.377 + 0.1) * 0.9)
            .collect();
        let obs = (0..n * shape.obs_dim)
            .map(|i| libm::cosf(i as f32 * 1.91) * 2.0)
            .collect();
        (shape, p, obs)
    }

    fn bits32(v: &[f32]) -> Vec<u32> {
        v.iter().map(|x| x.to_bits()).collect()
    }

    #[test]
    fn batched_forward_is_the_cores_bit_for_bit() {
        let mut cases = vec![];
        for act in [Activation::Tanh, Activation::Relu, Activation::Sigmoid] {
            cases.push(odd_setup(act, 37));
        }
        let paper = PolicyShape::paper(4, 2);
        let pp: Vec<f32> = (0..paper.param_count())
            .map(|i| libm::sinf(i as f32 * 0.731) * 0.3)
            .collect();
        let po: Vec<f32> = (0..4 * 19).map(|i| libm::sinf(i as f32) * 1.5).collect();
        cases.push((paper, pp, po));
        for (shape, p, obs) in cases {
            let d = shape.obs_dim;
            let f = forward_batch(&shape, &p, &obs);
            let mut s = vec![0.0; shape.scratch_len()];
            for i in 0..obs.len() / d {
                shape.forward_unchecked(&p[..], &obs[i * d..(i + 1) * d], &mut s);
                let parts = shape.split_scratch(&s).unwrap();
                let (h1, h2, a) = (shape.hidden[0], shape.hidden[1], shape.n_actions);
                assert_eq!(bits32(parts.h1), bits32(&f.h1[i * h1..(i + 1) * h1]));
                assert_eq!(bits32(parts.h2), bits32(&f.h2[i * h2..(i + 1) * h2]));
                assert_eq!(bits32(parts.logits), bits32(&f.logits[i * a..(i + 1) * a]));
                assert_eq!(bits32(parts.probs), bits32(&f.probs[i * a..(i + 1) * a]));
            }
        }
    }

    /// `|a - b| <= tol * (1 + max |a|)` element-wise, i.e. relative to the vector's scale.
    fn assert_close(a: &[f64], b: &[f64], tol: f64, what: &str) {
        assert_eq!(a.len(), b.len());
        let scale = 1.0 + a.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        for (i, (x, y)) in a.iter().zip(b).enumerate() {
            assert!(
                (x - y).abs() <= tol * scale,
                "{what}[{i}]: {x} vs {y} (scale {scale})"
            );
        }
    }

    #[test]
    fn batched_passes_equal_the_per_sample_ones() {
        for act in [Activation::Tanh, Activation::Relu, Activation::Sigmoid] {
            let n = 29;
            let (shape, p, obs) = odd_setup(act, n);
            let (d, a) = (shape.obs_dim, shape.n_actions);
            let np = p.len();
            let v: Vec<f64> = (0..np).map(|i| libm::cos(i as f64 * 1.7)).collect();
            let u: Vec<f64> = (0..n * a).map(|i| libm::sin(i as f64 * 0.61)).collect();
            let bg = BatchGrad::new(&shape, &p);
            let chunk = bg.chunk(&obs);
            assert_eq!(chunk.len(), n);
            let t = bg.tangent(&chunk, &v);
            let mut g = vec![0.25; np];
            bg.backward(&chunk, &u, &mut g);
            let mut f = vec![0.0; np];
            bg.fvp(&chunk, &v, &mut f);

            let mut pg = PolicyGrad::new(&shape, &p);
            let mut s = vec![0.0; shape.scratch_len()];
            let mut g_ref = vec![0.25; np];
            let mut f_ref = vec![0.0; np];
            let mut uf = vec![0.0; a];
            for i in 0..n {
                let o = &obs[i * d..(i + 1) * d];
                shape.forward_unchecked(&p[..], o, &mut s);
                let ti = pg.tangent(o, &s, &v).to_vec();
                assert_close(&t[i * a..(i + 1) * a], &ti, 1e-13, "tangent");
                pg.backward(o, &s, &u[i * a..(i + 1) * a], &mut g_ref);
                categorical_fisher(shape.split_scratch(&s).unwrap().probs, &ti, &mut uf);
                pg.backward(o, &s, &uf, &mut f_ref);
            }
            assert_close(&g, &g_ref, 1e-13, "backward");
            assert_close(&f, &f_ref, 1e-13, "fvp");
            // Layers 3 and 2 add the same products in the same order as the per-sample pass.
            let [_, o2, _] = shape.layer_offsets();
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&g[o2..]), bits(&g_ref[o2..]), "{act:?}");
        }
    }

    #[test]
    fn batched_fvp_is_symmetric_and_positive() {
        // <w, F v> = <v, F w> for the exact (Gauss-Newton) Fisher.
        let n = 17;
        let (shape, p, obs) = odd_setup(Activation::Tanh, n);
        let np = p.len();
        let bg = BatchGrad::new(&shape, &p);
        let chunk = bg.chunk(&obs);
        let v: Vec<f64> = (0..np).map(|i| libm::cos(i as f64 * 1.3)).collect();
        let w: Vec<f64> = (0..np).map(|i| libm::sin(i as f64 * 0.7 + 0.2)).collect();
        let (mut fv, mut fw) = (vec![0.0; np], vec![0.0; np]);
        bg.fvp(&chunk, &v, &mut fv);
        bg.fvp(&chunk, &w, &mut fw);
        let (a, b) = (dot(&w, &fv), dot(&v, &fw));
        assert!((a - b).abs() < 1e-11 * (1.0 + a.abs()), "{a} vs {b}");
        assert!(dot(&v, &fv) > 0.0);
    }

    #[test]
    fn fixed_order_dot() {
        let a: Vec<f64> = (0..7).map(|i| i as f64).collect();
        assert_eq!(dot(&a, &a), 91.0);
        assert_eq!(dot(&[], &[]), 0.0);
    }
}
