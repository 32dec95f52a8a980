//! Gradients of the categorical policy: backward passes and Jacobian-vector products.
//!
//! The forward pass is always the core's ([`PolicyShape::forward_unchecked`]), so every
//! probability the trainer optimises is bit for bit what the runtime computes. Backward and
//! tangent passes run in f64 from the stored f32 activations.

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

    #[test]
    fn fixed_order_dot() {
        let a: Vec<f64> = (0..7).map(|i| i as f64).collect();
        assert_eq!(dot(&a, &a), 91.0);
        assert_eq!(dot(&[], &[]), 0.0);
    }
}
