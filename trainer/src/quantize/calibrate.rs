//! Activation ranges from the float networks (the core's layers) on calibration inputs.

use super::affine::Range;
use gairl_core::discriminator::DiscShape;
use gairl_core::math::relu;
use gairl_core::policy::PolicyShape;

/// Per-value ranges of observations (rows of `obs_dim` values).
pub fn inputs(states: &[f32], obs_dim: usize) -> Vec<Range> {
    let mut r = vec![Range::default(); obs_dim];
    for row in states.chunks_exact(obs_dim) {
        for (ri, &v) in r.iter_mut().zip(row) {
            ri.add(v);
        }
    }
    r
}

/// Pre-activation ranges of the policy's two hidden layers over `states`.
pub fn policy(shape: &PolicyShape, w: &[f32], states: &[f32]) -> [Range; 2] {
    let [l1, l2, _] = shape.layers();
    let [o1, o2, _] = shape.layer_offsets();
    let mut r = [Range::default(); 2];
    let (mut h1, mut h2) = (vec![0.0; l1.output], vec![0.0; l2.output]);
    for obs in states.chunks_exact(shape.obs_dim) {
        l1.forward(w, o1, obs, &mut h1);
        h1.iter().for_each(|&v| r[0].add(v));
        shape.activation.apply(&mut h1);
        l2.forward(w, o2, &h1, &mut h2);
        h2.iter().for_each(|&v| r[1].add(v));
    }
    r
}

/// Pre-activation ranges of conv 1, conv 2 and dense 1 of one discriminator (parameters
/// `w`) over `windows` (each `n * obs_dim` values).
pub fn disc(d: &DiscShape, w: &[f32], windows: &[f32]) -> [Range; 3] {
    let [c1, c2] = d.convs();
    let [d1, _] = d.denses();
    let [o1, o2, o3, _] = d.layer_offsets();
    let [n1, n2, n3, _] = d.scratch_parts();
    let (mut a1, mut a2, mut h) = (vec![0.0; n1], vec![0.0; n2], vec![0.0; n3]);
    let mut r = [Range::default(); 3];
    for win in windows.chunks_exact(d.input_len()) {
        c1.forward(w, o1, win, &mut a1);
        a1.iter().for_each(|&v| r[0].add(v));
        d.conv_activation.apply(&mut a1);
        c2.forward(w, o2, &a1, &mut a2);
        a2.iter().for_each(|&v| r[1].add(v));
        d.conv_activation.apply(&mut a2);
        d1.forward(w, o3, &a2, &mut h);
        h.iter().for_each(|&v| r[2].add(relu(v)));
    }
    r
}
