//! Observation normalisation for the policy: running mean and variance of the
//! observations the policy acted in, and the affine map `(obs - mean) / sqrt(var + eps)`
//! the policy sees.
//!
//! Acrobot's angular velocities reach 4 pi and 9 pi while its cos/sin stay in [-1, 1];
//! rl-baselines3-zoo's TRPO normalises observations (VecNormalize), gairl's did not.
//!
//! Determinism: the statistics change once per batch, after its rollouts, from the batch's
//! observations in path order (sums in f64, in that fixed order), combined with the running
//! ones by the parallel formula (Chan et al.); during a batch they are frozen. So the bits
//! are the same for any thread count.
//!
//! The model file stays the runtime's plain MLP: [`InputMap::fold`] folds the map into the
//! first dense layer when a policy is written.

use crate::data::rollout::Path;
use gairl_core::policy::PolicyShape;
use serde::{Deserialize, Serialize};

/// Added to the variance before the square root (VecNormalize's epsilon).
pub const EPS: f64 = 1e-8;

/// Running statistics of the observations, per observation value.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ObsNorm {
    /// Observations seen.
    pub count: u64,
    /// Their mean.
    pub mean: Vec<f64>,
    /// Their sum of squared deviations from the mean (`count * variance`).
    pub m2: Vec<f64>,
}

impl ObsNorm {
    /// No observations yet: the map is the identity.
    pub fn new(obs_dim: usize) -> ObsNorm {
        ObsNorm {
            count: 0,
            mean: vec![0.0; obs_dim],
            m2: vec![0.0; obs_dim],
        }
    }

    /// Checks restored statistics: sizes, and finite values with a non-negative spread.
    pub fn check(&self, obs_dim: usize) -> Result<(), String> {
        if self.mean.len() != obs_dim || self.m2.len() != obs_dim {
            return Err(format!(
                "the observation statistics hold {} means and {} spreads, the policy takes {obs_dim} values",
                self.mean.len(),
                self.m2.len()
            ));
        }
        let bad_mean = self.mean.iter().any(|m| !m.is_finite());
        let bad_m2 = self.m2.iter().any(|v| !(v.is_finite() && *v >= 0.0));
        if bad_mean || bad_m2 {
            return Err("the observation statistics hold a non-finite or negative value".into());
        }
        Ok(())
    }

    /// The map the policy sees now (the identity before the first batch).
    pub fn input_map(&self) -> InputMap {
        if self.count == 0 {
            return InputMap::identity(self.mean.len());
        }
        let n = self.count as f64;
        InputMap {
            mean: self.mean.clone(),
            scale: self
                .m2
                .iter()
                .map(|m2| 1.0 / libm::sqrt(m2 / n + EPS))
                .collect(),
        }
    }

    /// Adds a batch: the observations the policy acted in (`s_0 .. s_{T-1}` of each path,
    /// in path order; the final one of a path was never acted in).
    pub fn observe(&mut self, paths: &[Path]) {
        let d = self.mean.len();
        let rows = || {
            paths
                .iter()
                .flat_map(|p| p.obs[..p.len() * d].chunks_exact(d))
        };
        let n_b: usize = paths.iter().map(Path::len).sum();
        if n_b == 0 || d == 0 {
            return;
        }
        let mut mean_b = vec![0.0f64; d];
        for row in rows() {
            for (s, &x) in mean_b.iter_mut().zip(row) {
                *s += x as f64;
            }
        }
        mean_b.iter_mut().for_each(|s| *s /= n_b as f64);
        let mut m2_b = vec![0.0f64; d];
        for row in rows() {
            for ((s, &x), m) in m2_b.iter_mut().zip(row).zip(&mean_b) {
                let dx = x as f64 - m;
                *s += dx * dx;
            }
        }
        let (n_a, n_b) = (self.count as f64, n_b as f64);
        let n = n_a + n_b;
        for i in 0..d {
            let delta = mean_b[i] - self.mean[i];
            self.mean[i] += delta * (n_b / n);
            self.m2[i] += m2_b[i] + delta * delta * (n_a * n_b / n);
        }
        self.count += n_b as u64;
    }
}

/// The affine map `y_i = (x_i - mean_i) * scale_i` of one batch, computed in f64 and
/// rounded to f32.
#[derive(Debug, Clone, PartialEq)]
pub struct InputMap {
    /// Subtracted from each value.
    pub mean: Vec<f64>,
    /// Then multiplied into it: `1 / sqrt(var + eps)`.
    pub scale: Vec<f64>,
}

impl InputMap {
    /// The map that changes nothing.
    pub fn identity(obs_dim: usize) -> InputMap {
        InputMap {
            mean: vec![0.0; obs_dim],
            scale: vec![1.0; obs_dim],
        }
    }

    /// `out = map(obs)` (`out` as long as the map; extra values of `obs` are ignored).
    pub fn apply(&self, obs: &[f32], out: &mut [f32]) {
        for (((y, &x), m), s) in out.iter_mut().zip(obs).zip(&self.mean).zip(&self.scale) {
            *y = ((x as f64 - m) * s) as f32;
        }
    }

    /// `path` with every observation mapped (actions, rewards and probabilities kept).
    pub fn path(&self, path: &Path) -> Path {
        let d = self.mean.len();
        let mut obs = vec![0.0f32; path.obs.len()];
        for (y, x) in obs.chunks_exact_mut(d).zip(path.obs.chunks_exact(d)) {
            self.apply(x, y);
        }
        Path {
            obs,
            ..path.clone()
        }
    }

    /// The parameters of `shape`'s network that computes on raw observations what
    /// `params` computes on mapped ones: the map folded into the first dense layer
    /// (input-major `W[i][j]` at `i * h1 + j`, then the biases), `W'[i][j] = W[i][j] s_i`
    /// and `b'[j] = b[j] - sum_i W[i][j] s_i m_i`, in f64 (the sum in input order) and
    /// rounded to f32. The other layers are copied.
    ///
    /// The folded network differs from map-then-forward only by rounding: both compute
    /// `b + sum_i W[i][j] (x_i - m_i) s_i`, one rounding `(x_i - m_i) s_i` to f32 before
    /// the f32 dot product, the other rounding `W s` and `b'` to f32 before it.
    pub fn fold(&self, shape: &PolicyShape, params: &[f32]) -> Vec<f32> {
        let mut folded = params.to_vec();
        let (d, h) = (shape.obs_dim, shape.hidden[0]);
        if self.mean.len() != d || params.len() < d * h + h {
            return folded;
        }
        for j in 0..h {
            let mut shift = 0.0f64;
            for i in 0..d {
                let w = params[i * h + j] as f64 * self.scale[i];
                folded[i * h + j] = w as f32;
                shift += w * self.mean[i];
            }
            folded[d * h + j] = (params[d * h + j] as f64 - shift) as f32;
        }
        folded
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::{Purpose, Streams};
    use gairl_core::math::Activation;

    fn shape() -> PolicyShape {
        PolicyShape {
            obs_dim: 6,
            hidden: [16, 8],
            n_actions: 3,
            activation: Activation::Tanh,
        }
    }

    /// A path of two-value observations.
    fn path(obs: Vec<f32>) -> Path {
        let t = obs.len() / 2 - 1;
        Path {
            obs,
            actions: vec![0; t],
            continuous: Vec::new(),
            rewards: vec![-1.0; t],
            probs: Vec::new(),
            heads: Vec::new(),
            terminated: false,
        }
    }

    /// Statistics built batch by batch equal the mean and variance of all the observations
    /// at once, and the final observation of each path is left out.
    #[test]
    fn batches_combine_into_the_moments_of_all_observations() {
        let mut rng = Streams::new(3).get(Purpose::Init, 0, 0);
        let mut draw = |n: usize| -> Vec<f32> {
            (0..n)
                .map(|_| (rng.uniform_f64() * 20.0 - 3.0) as f32)
                .collect()
        };
        let batches: Vec<Vec<Path>> = (0..3)
            .map(|b| (0..b + 2).map(|k| path(draw(2 * (k + 3)))).collect())
            .collect();
        let mut norm = ObsNorm::new(2);
        let mut all: Vec<[f64; 2]> = Vec::new();
        for b in &batches {
            norm.observe(b);
            for p in b {
                let acted = &p.obs[..p.len() * 2];
                all.extend(acted.chunks_exact(2).map(|r| [r[0] as f64, r[1] as f64]));
            }
        }
        assert_eq!(norm.count as usize, all.len());
        for i in 0..2 {
            let n = all.len() as f64;
            let mean = all.iter().map(|r| r[i]).sum::<f64>() / n;
            let var = all
                .iter()
                .map(|r| (r[i] - mean) * (r[i] - mean))
                .sum::<f64>()
                / n;
            assert!((norm.mean[i] - mean).abs() < 1e-12, "{i}");
            assert!((norm.m2[i] / n - var).abs() < 1e-10 * var, "{i}");
        }
        let map = norm.input_map();
        let mut y = [0.0f32; 2];
        map.apply(&[norm.mean[0] as f32, norm.mean[1] as f32], &mut y);
        assert!(y.iter().all(|v| v.abs() < 1e-6), "{y:?}");
    }

    /// Before any batch the map is the identity, and folding it changes no bit.
    #[test]
    fn the_identity_map_folds_to_the_same_bits() {
        let s = shape();
        let params =
            crate::grad::init::init_policy(&s, &mut Streams::new(5).get(Purpose::Init, 0, 0));
        let map = ObsNorm::new(s.obs_dim).input_map();
        assert_eq!(map, InputMap::identity(s.obs_dim));
        let folded = map.fold(&s, &params);
        let bits = |p: &[f32]| p.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&folded), bits(&params));
    }

    /// The folded network on raw inputs gives the probabilities of map-then-forward.
    #[test]
    fn the_folded_network_equals_normalise_then_forward() {
        let s = shape();
        let streams = Streams::new(9);
        let mut rng = streams.get(Purpose::Init, 0, 0);
        let params = crate::grad::init::init_policy(&s, &mut rng);
        let map = InputMap {
            mean: (0..6)
                .map(|i| rng.uniform_f64() * 4.0 - 2.0 + i as f64)
                .collect(),
            scale: (0..6).map(|_| 0.05 + rng.uniform_f64() * 3.0).collect(),
        };
        let folded = map.fold(&s, &params);
        let mut scratch = vec![0.0f32; s.scratch_len()];
        let mut mapped = vec![0.0f32; 6];
        let mut worst = 0.0f32;
        for _ in 0..200 {
            let x: Vec<f32> = (0..6)
                .map(|_| (rng.uniform_f64() * 60.0 - 30.0) as f32)
                .collect();
            map.apply(&x, &mut mapped);
            let want = s
                .forward(&params[..], &mapped, &mut scratch)
                .unwrap()
                .to_vec();
            let got = s.forward(&folded[..], &x, &mut scratch).unwrap().to_vec();
            for (a, b) in want.iter().zip(&got) {
                worst = worst.max((a - b).abs());
            }
        }
        assert!(worst < 1e-4, "largest probability difference {worst}");
        assert_ne!(folded, params, "the map must change the first layer");
    }
}
