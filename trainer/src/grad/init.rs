//! Network initialisation, as the authors' code did it (see `shared/paper/NOTES.md`).
//!
//! * Policy (rllab): Xavier/Glorot-uniform weights `U(-a, a)`, `a = sqrt(6 / (fan_in +
//!   fan_out))`, zero biases.
//! * Discriminator and gate: Glorot-uniform convolution kernels with `fan_in = KERNEL *
//!   in_ch` and `fan_out = KERNEL * out_ch` (Keras' convention), dense weights
//!   `N(0, 0.01^2)`, zero biases.
//!
//! Every value is drawn in parameter-layout order from the one stream passed in, so a seed
//! gives the same network on every machine (the draws are defined exactly in
//! [`crate::rng`]).

use gairl_core::discriminator::DiscShape;
use gairl_core::layers::{Conv1d, Dense, KERNEL};
use gairl_core::policy::PolicyShape;
use gairl_core::reward::RewardShape;

use crate::rng::Rng32;

/// Standard deviation of the discriminator's dense weights (the authors' value).
pub const DISC_DENSE_STD: f64 = 0.01;

/// Glorot-uniform bound `sqrt(6 / (fan_in + fan_out))`.
fn glorot_bound(fan_in: usize, fan_out: usize) -> f64 {
    libm::sqrt(6.0 / (fan_in + fan_out) as f64)
}

/// Appends `count` draws of `U(-a, a)`.
fn push_uniform(out: &mut Vec<f32>, count: usize, a: f64, rng: &mut Rng32) {
    out.extend((0..count).map(|_| rng.uniform_range(-a, a) as f32));
}

/// Appends `count` zeros (biases).
fn push_zeros(out: &mut Vec<f32>, count: usize) {
    out.resize(out.len() + count, 0.0);
}

/// A dense layer with Glorot-uniform weights and zero biases.
fn glorot_dense(out: &mut Vec<f32>, d: Dense, rng: &mut Rng32) {
    push_uniform(out, d.bias_offset(), glorot_bound(d.input, d.output), rng);
    push_zeros(out, d.output);
}

/// A dense layer with `N(0, DISC_DENSE_STD^2)` weights and zero biases.
fn normal_dense(out: &mut Vec<f32>, d: Dense, rng: &mut Rng32) {
    out.extend((0..d.bias_offset()).map(|_| (DISC_DENSE_STD * rng.normal()) as f32));
    push_zeros(out, d.output);
}

/// A convolution with Glorot-uniform kernels (receptive field counted in both fans) and
/// zero biases.
fn glorot_conv(out: &mut Vec<f32>, c: Conv1d, rng: &mut Rng32) {
    let a = glorot_bound(KERNEL * c.in_ch, KERNEL * c.out_ch);
    push_uniform(out, c.bias_offset(), a, rng);
    push_zeros(out, c.out_ch);
}

/// Initial policy parameters (`shape.param_count()` values).
pub fn init_policy(shape: &PolicyShape, rng: &mut Rng32) -> Vec<f32> {
    let mut p = Vec::with_capacity(shape.param_count());
    for layer in shape.layers() {
        glorot_dense(&mut p, layer, rng);
    }
    p
}

/// Initial parameters of one discriminator or gate network (`shape.param_count()` values).
pub fn init_disc(shape: &DiscShape, rng: &mut Rng32) -> Vec<f32> {
    let mut p = Vec::with_capacity(shape.param_count());
    for conv in shape.convs() {
        glorot_conv(&mut p, conv, rng);
    }
    for dense in shape.denses() {
        normal_dense(&mut p, dense, rng);
    }
    p
}

/// Initial reward-model parameters: option 0, ..., option Ω-1, then the gate (when Ω > 1),
/// all drawn one after the other from `rng`, so the options start different and can
/// specialise.
pub fn init_reward(shape: &RewardShape, rng: &mut Rng32) -> Vec<f32> {
    let mut p = Vec::with_capacity(shape.param_count());
    for _ in 0..shape.options {
        p.extend(init_disc(&shape.disc, rng));
    }
    if shape.has_gate() {
        p.extend(init_disc(&shape.gate(), rng));
    }
    p
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::{Purpose, Streams};
    use gairl_core::math::Activation;
    use gairl_core::reward::{Combine, RewardForm};

    fn rng() -> Rng32 {
        Streams::new(11).get(Purpose::Init, 0, 0)
    }

    #[test]
    fn policy_bounds_and_zero_biases() {
        let shape = PolicyShape::paper(4, 2);
        let p = init_policy(&shape, &mut rng());
        assert_eq!(p.len(), shape.param_count());
        let offsets = shape.layer_offsets();
        for (layer, off) in shape.layers().into_iter().zip(offsets) {
            let a = glorot_bound(layer.input, layer.output) as f32;
            let w = &p[off..off + layer.bias_offset()];
            let b = &p[off + layer.bias_offset()..off + layer.param_count()];
            assert!(w.iter().all(|v| v.abs() <= a));
            // Spread: the largest draw is near the bound, not collapsed.
            let max = w.iter().fold(0.0f32, |m, v| m.max(v.abs()));
            assert!(max > 0.9 * a, "{max} vs {a}");
            assert!(b.iter().all(|&v| v == 0.0));
        }
        // Same stream, same network.
        assert_eq!(p, init_policy(&shape, &mut rng()));
    }

    #[test]
    fn disc_layers_have_their_distributions() {
        let shape = DiscShape::paper(4, 4);
        let p = init_disc(&shape, &mut rng());
        assert_eq!(p.len(), shape.param_count());
        let [o1, o2, o3, o4] = shape.layer_offsets();
        for (conv, off) in shape.convs().into_iter().zip([o1, o2]) {
            let a = glorot_bound(3 * conv.in_ch, 3 * conv.out_ch) as f32;
            let w = &p[off..off + conv.bias_offset()];
            assert!(w.iter().all(|v| v.abs() <= a));
            let b = &p[off + conv.bias_offset()..off + conv.param_count()];
            assert!(b.iter().all(|&v| v == 0.0));
        }
        let d1 = shape.denses()[0];
        let w = &p[o3..o3 + d1.bias_offset()];
        let mean = w.iter().map(|&v| v as f64).sum::<f64>() / w.len() as f64;
        let var = w.iter().map(|&v| (v as f64 - mean).powi(2)).sum::<f64>() / w.len() as f64;
        assert!(mean.abs() < 1e-3, "{mean}");
        assert!((libm::sqrt(var) - 0.01).abs() < 1e-3, "{var}");
        assert!(p[o3 + d1.bias_offset()..o4].iter().all(|&v| v == 0.0));
        assert_eq!(p[p.len() - 1], 0.0);
    }

    #[test]
    fn reward_options_start_different() {
        let disc = DiscShape {
            conv_activation: Activation::Relu,
            ..DiscShape::paper(2, 4)
        };
        let shape = RewardShape {
            disc,
            options: 3,
            combine: Combine::Mixture,
            form: RewardForm::D,
        };
        let p = init_reward(&shape, &mut rng());
        assert_eq!(p.len(), shape.param_count());
        let n = disc.param_count();
        assert_ne!(p[..n], p[n..2 * n]);
        assert_ne!(p[n..2 * n], p[2 * n..3 * n]);
        // The layout order is options then gate, all from one stream.
        let mut r = rng();
        let first = init_disc(&disc, &mut r);
        assert_eq!(p[..n], first[..]);
        let single = RewardShape::single(disc, RewardForm::D);
        assert_eq!(init_reward(&single, &mut rng()).len(), n);
    }
}
