//! An MLP value function as the baseline (the alternative to rllab's linear baseline).
//!
//! `V(s_t) = y_mean + y_std * net(x)` with `x = [(clip(o, -10, 10) - mu) / sigma, t/100]`, a
//! tanh MLP `in -> H -> H -> 1` (default H = 64). Each fit standardises the discounted
//! returns (`y_mean`, `y_std` of the batch) and runs `epochs` passes of Adam over shuffled
//! minibatches of the squared error. The input statistics `mu`, `sigma` come from the first
//! batch and then stay fixed (so the network's inputs keep their meaning; MountainCar's
//! velocities are ~100 times smaller than its positions, which is why they are needed).
//!
//! As with the linear baseline, the fit made on a batch predicts the next batch's values.
//! Everything runs in f64 in one fixed order, and the shuffles come from the run's seeded
//! streams, so fits are bit-identical whatever the thread count and across resumes.

use crate::data::rollout::Path;
use crate::grad::linalg::{add_column_sums, gemm_nn, gemm_tn};
use crate::rl::adam::{Adam, AdamConfig};
use crate::rng::{Purpose, Streams};
use serde::{Deserialize, Serialize};

/// Settings of the MLP value function.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ValueConfig {
    /// Units of each of the two hidden layers.
    pub hidden: usize,
    /// Passes over the batch per fit.
    pub epochs: usize,
    /// Minibatch size.
    pub minibatch: usize,
    /// Adam's settings.
    pub adam: AdamConfig,
}

impl Default for ValueConfig {
    fn default() -> Self {
        ValueConfig {
            hidden: 64,
            epochs: 5,
            minibatch: 64,
            adam: AdamConfig::default(),
        }
    }
}

impl ValueConfig {
    /// Checks every setting.
    pub fn validate(&self) -> Result<(), String> {
        if !(1..=1024).contains(&self.hidden) {
            return Err(format!(
                "policy.value.hidden must be in 1..=1024, got {}",
                self.hidden
            ));
        }
        if self.epochs == 0 || self.minibatch == 0 {
            return Err(format!(
                "policy.value.epochs and policy.value.minibatch must be at least 1, got {} and {}",
                self.epochs, self.minibatch
            ));
        }
        if !(self.adam.lr > 0.0 && self.adam.lr.is_finite()) {
            return Err(format!(
                "policy.value.adam.lr must be positive, got {}",
                self.adam.lr
            ));
        }
        Ok(())
    }
}

/// The MLP value function and its optimiser state.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MlpBaseline {
    /// Settings.
    pub config: ValueConfig,
    /// Observation size.
    pub obs_dim: usize,
    /// Parameters: `W1 [in][H]`, `b1 [H]`, `W2 [H][H]`, `b2 [H]`, `w3 [H]`, `b3`.
    pub params: Vec<f32>,
    /// Adam's state.
    pub adam: Adam,
    /// Input means and scales (`1 / std`), fixed at the first fit; empty before it.
    pub input_shift: Vec<f64>,
    /// See `input_shift`.
    pub input_scale: Vec<f64>,
    /// Target mean and std of the last fit.
    pub y_mean: f64,
    /// See `y_mean`.
    pub y_std: f64,
    /// Fits done (numbers the shuffle streams).
    pub fits: u64,
    /// Seed of the shuffle streams.
    pub seed: u64,
}

/// Steps of a path that [`MlpBaseline::predict`] runs through [`Passes`] at a time.
const PREDICT_ROWS: usize = 256;

/// The network's weights widened to f64 (an exact conversion) for the batched products,
/// `W2` also transposed for the backward pass; refreshed after every Adam step.
struct Weights {
    w1: Vec<f64>,
    b1: Vec<f64>,
    w2: Vec<f64>,
    w2t: Vec<f64>,
    b2: Vec<f64>,
    w3: Vec<f64>,
    b3: f64,
}

impl Weights {
    fn new(params: &[f32], n_in: usize, h: usize) -> Self {
        let mut w = Weights {
            w1: Vec::new(),
            b1: Vec::new(),
            w2: Vec::new(),
            w2t: Vec::new(),
            b2: Vec::new(),
            w3: Vec::new(),
            b3: 0.0,
        };
        w.load(params, n_in, h);
        w
    }

    /// Refills these weights from `params` (their buffers are reused).
    fn load(&mut self, params: &[f32], n_in: usize, h: usize) {
        let wide = |to: &mut Vec<f64>, v: &[f32]| {
            to.clear();
            to.extend(v.iter().map(|&x| x as f64));
        };
        let (w1, rest) = params.split_at(n_in * h);
        let (b1, rest) = rest.split_at(h);
        let (w2, rest) = rest.split_at(h * h);
        let (b2, rest) = rest.split_at(h);
        let (w3, b3) = rest.split_at(h);
        wide(&mut self.w1, w1);
        wide(&mut self.b1, b1);
        wide(&mut self.w2, w2);
        self.w2t.clear();
        self.w2t
            .extend((0..h * h).map(|k| w2[(k % h) * h + k / h] as f64));
        wide(&mut self.b2, b2);
        wide(&mut self.w3, w3);
        self.b3 = b3.first().map_or(0.0, |&b| b as f64);
    }
}

/// Forward and backward passes over the samples of `x` at once (row `s` of each matrix is
/// sample `s`), as the products of [`crate::grad::linalg`]: every value is the sum the
/// one-sample loop computes, in its order (each output's terms by ascending input, each
/// gradient's by ascending sample, from zero), so a fit has the bits of that loop; only
/// independent outputs are computed side by side. Buffers are reused from call to call.
struct Passes {
    n_in: usize,
    h: usize,
    x: Vec<f64>,
    h1: Vec<f64>,
    h2: Vec<f64>,
    out: Vec<f64>,
    e: Vec<f64>,
    d1: Vec<f64>,
    d2: Vec<f64>,
}

impl Passes {
    fn new(n_in: usize, h: usize) -> Self {
        Passes {
            n_in,
            h,
            x: Vec::new(),
            h1: Vec::new(),
            h2: Vec::new(),
            out: Vec::new(),
            e: Vec::new(),
            d1: Vec::new(),
            d2: Vec::new(),
        }
    }

    /// The samples in `x`.
    fn rows(&self) -> usize {
        self.x.len() / self.n_in
    }

    /// `h1 = tanh(b1 + x W1)`, `h2 = tanh(b2 + h1 W2)`, `out = b3 + h2 w3`.
    fn forward(&mut self, w: &Weights) {
        let (m, n_in, h) = (self.rows(), self.n_in, self.h);
        dense_tanh(m, n_in, &self.x, &w.w1, &w.b1, &mut self.h1);
        dense_tanh(m, h, &self.h1, &w.w2, &w.b2, &mut self.h2);
        self.out.clear();
        self.out.resize(m, w.b3);
        gemm_nn(m, 1, h, &self.h2, h, &w.w3, 1, &mut self.out, 1);
    }

    /// Adds `d loss / d params` of `loss = sum_s 0.5 (out_s - y_s)^2` to `grad` (laid out
    /// as [`MlpBaseline::params`]), after [`Passes::forward`].
    fn backward(&mut self, w: &Weights, y: &[f64], grad: &mut [f64]) {
        let (m, n_in, h) = (self.rows(), self.n_in, self.h);
        self.e.clear();
        self.e.extend(self.out.iter().zip(y).map(|(&o, &y)| o - y));
        self.d2.clear();
        for (row, &e) in self.h2.chunks_exact(h).zip(&self.e) {
            let back = row.iter().zip(&w.w3);
            self.d2.extend(back.map(|(&a, &w3)| e * w3 * (1.0 - a * a)));
        }
        let (g1, rest) = grad.split_at_mut(n_in * h);
        let (gb1, rest) = rest.split_at_mut(h);
        let (g2, rest) = rest.split_at_mut(h * h);
        let (gb2, rest) = rest.split_at_mut(h);
        let (g3, gb3) = rest.split_at_mut(h);
        gemm_tn(h, 1, m, &self.h2, h, &self.e, 1, g3, 1);
        for &e in &self.e {
            gb3[0] += e;
        }
        gemm_tn(h, h, m, &self.h1, h, &self.d2, h, g2, h);
        add_column_sums(m, h, &self.d2, h, gb2);
        self.d1.clear();
        self.d1.resize(m * h, 0.0);
        gemm_nn(m, h, h, &self.d2, h, &w.w2t, h, &mut self.d1, h);
        for (d, &a) in self.d1.iter_mut().zip(&self.h1) {
            *d *= 1.0 - a * a;
        }
        gemm_tn(n_in, h, m, &self.x, n_in, &self.d1, h, g1, h);
        add_column_sums(m, h, &self.d1, h, gb1);
    }
}

/// `out = tanh(b + x W)` for the `m` rows of `x` (`k` values each) and `W` of `k` rows of
/// `b.len()`: each output starts from its bias and adds its terms by ascending row of `W`.
fn dense_tanh(m: usize, k: usize, x: &[f64], w: &[f64], b: &[f64], out: &mut Vec<f64>) {
    let h = b.len();
    out.clear();
    for _ in 0..m {
        out.extend_from_slice(b);
    }
    gemm_nn(m, h, k, x, k, w, h, out, h);
    for o in out.iter_mut() {
        *o = libm::tanh(*o);
    }
}

impl MlpBaseline {
    /// A fresh network (small random weights drawn from `streams`).
    pub fn new(config: ValueConfig, obs_dim: usize, streams: &Streams) -> Self {
        let h = config.hidden;
        let n_in = obs_dim + 1;
        let n = Self::param_count(n_in, h);
        let mut rng = streams.get(Purpose::ValueFit, u64::MAX, 0);
        let mut params = Vec::with_capacity(n);
        for (fan_in, rows, cols) in [(n_in, n_in, h), (h, h, h), (h, h, 1)] {
            let s = 1.0 / libm::sqrt(fan_in as f64);
            params.extend((0..rows * cols).map(|_| (rng.uniform_range(-s, s)) as f32));
            params.extend(std::iter::repeat_n(0.0f32, cols));
        }
        MlpBaseline {
            config,
            obs_dim,
            adam: Adam::new(config.adam, n),
            params,
            input_shift: Vec::new(),
            input_scale: Vec::new(),
            y_mean: 0.0,
            y_std: 1.0,
            fits: 0,
            seed: streams.get(Purpose::ValueFit, u64::MAX, 1).next_u64(),
        }
    }

    /// Checks restored state against the settings and observation size in force.
    pub fn check(&self, config: &ValueConfig, obs_dim: usize) -> Result<(), String> {
        if &self.config != config || self.obs_dim != obs_dim {
            return Err("value network settings differ from the configuration".into());
        }
        let n = Self::param_count(obs_dim + 1, config.hidden);
        if self.params.len() != n {
            return Err(format!(
                "value network holds {} parameters, its shape needs {n}",
                self.params.len()
            ));
        }
        let fitted = self.input_shift.len();
        if !(fitted == 0 || fitted == obs_dim) || self.input_scale.len() != fitted {
            return Err(format!(
                "value network input scaling holds {} and {} values for {obs_dim} observations",
                fitted,
                self.input_scale.len()
            ));
        }
        self.adam
            .check(&config.adam, n)
            .map_err(|e| format!("value network: {e}"))
    }

    fn param_count(n_in: usize, h: usize) -> usize {
        n_in * h + h + h * h + h + h + 1
    }

    /// Appends the network's input for observation `obs` at step `t` to `x`.
    fn input(&self, obs: &[f32], t: usize, x: &mut Vec<f64>) {
        for (k, &o) in obs.iter().enumerate() {
            let o = (o as f64).clamp(-10.0, 10.0);
            let shift = self.input_shift.get(k).copied().unwrap_or(0.0);
            let scale = self.input_scale.get(k).copied().unwrap_or(1.0);
            x.push((o - shift) * scale);
        }
        x.push(t as f64 / 100.0);
    }

    fn weights(&self) -> Weights {
        Weights::new(&self.params, self.obs_dim + 1, self.config.hidden)
    }

    fn passes(&self) -> Passes {
        Passes::new(self.obs_dim + 1, self.config.hidden)
    }

    /// Value predictions for each step `0..=T` of `path` (0 before the first fit).
    pub fn predict(&self, path: &Path) -> Vec<f64> {
        if self.fits == 0 {
            return vec![0.0; path.len() + 1];
        }
        let d = self.obs_dim;
        let w = self.weights();
        let mut passes = self.passes();
        let mut values = Vec::with_capacity(path.len() + 1);
        for start in (0..=path.len()).step_by(PREDICT_ROWS) {
            passes.x.clear();
            for t in start..(start + PREDICT_ROWS).min(path.len() + 1) {
                self.input(&path.obs[t * d..(t + 1) * d], t, &mut passes.x);
            }
            passes.forward(&w);
            values.extend(passes.out.iter().map(|o| self.y_mean + self.y_std * o));
        }
        values
    }

    /// Fits to `returns[p][t]`, the discounted return from step `t` of path `p`.
    pub fn fit(&mut self, paths: &[Path], returns: &[Vec<f64>]) {
        let d = self.obs_dim;
        let samples: Vec<(usize, usize, f64)> = paths
            .iter()
            .zip(returns)
            .enumerate()
            .flat_map(|(k, (p, r))| {
                r.iter()
                    .take(p.len())
                    .enumerate()
                    .map(move |(t, &y)| (k, t, y))
            })
            .collect();
        if samples.is_empty() || samples.iter().any(|s| !s.2.is_finite()) {
            return;
        }
        let n = samples.len() as f64;
        if self.input_shift.is_empty() {
            let (mut sum, mut sq) = (vec![0.0; d], vec![0.0; d]);
            for &(k, t, _) in &samples {
                for (c, &o) in paths[k].obs[t * d..(t + 1) * d].iter().enumerate() {
                    let o = (o as f64).clamp(-10.0, 10.0);
                    sum[c] += o;
                    sq[c] += o * o;
                }
            }
            self.input_shift = sum.iter().map(|s| s / n).collect();
            self.input_scale = sq
                .iter()
                .zip(&self.input_shift)
                .map(|(q, m)| 1.0 / libm::sqrt((q / n - m * m).max(0.0) + 1e-8))
                .collect();
        }
        self.y_mean = samples.iter().map(|s| s.2).sum::<f64>() / n;
        let var = samples
            .iter()
            .map(|s| (s.2 - self.y_mean) * (s.2 - self.y_mean))
            .sum::<f64>()
            / n;
        self.y_std = libm::sqrt(var).max(1e-6);
        let mut order: Vec<usize> = (0..samples.len()).collect();
        let mut grad = vec![0.0; self.params.len()];
        let mut passes = self.passes();
        let mut w = self.weights();
        let mut targets = Vec::with_capacity(self.config.minibatch);
        for epoch in 0..self.config.epochs {
            Streams::new(self.seed)
                .get(Purpose::ValueFit, self.fits, epoch as u64)
                .shuffle(&mut order);
            for mb in order.chunks(self.config.minibatch) {
                passes.x.clear();
                targets.clear();
                for &s in mb {
                    let (k, t, y) = samples[s];
                    self.input(&paths[k].obs[t * d..(t + 1) * d], t, &mut passes.x);
                    targets.push((y - self.y_mean) / self.y_std);
                }
                w.load(&self.params, d + 1, self.config.hidden);
                passes.forward(&w);
                grad.iter_mut().for_each(|g| *g = 0.0);
                passes.backward(&w, &targets, &mut grad);
                let m = mb.len() as f64;
                grad.iter_mut().for_each(|g| *g /= m);
                self.adam.step(&mut self.params, &grad);
            }
        }
        self.fits += 1;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grad::cpu::{self, CpuPath};

    fn path(obs: Vec<f32>, len: usize) -> Path {
        Path {
            obs,
            actions: vec![0; len],
            continuous: Vec::new(),
            rewards: vec![0.0; len],
            probs: Vec::new(),
            heads: Vec::new(),
            terminated: false,
        }
    }

    /// The one-sample loop (the fit before the batched passes): `sample`'s output and its
    /// gradient added to `grad`, each sum in the order the passes must keep.
    fn one_sample(v: &MlpBaseline, x: &[f64], y: f64, grad: &mut [f64]) -> f64 {
        let (h, n_in, p) = (v.config.hidden, x.len(), &v.params);
        let dense = |x: &[f64], w: &[f32], b: &[f32]| -> Vec<f64> {
            (0..b.len())
                .map(|j| {
                    let mut o = b[j] as f64;
                    for (i, &xi) in x.iter().enumerate() {
                        o += xi * w[i * b.len() + j] as f64;
                    }
                    libm::tanh(o)
                })
                .collect()
        };
        let (o_b1, o_w2) = (n_in * h, n_in * h + h);
        let (o_b2, o_w3) = (o_w2 + h * h, o_w2 + h * h + h);
        let h1 = dense(x, &p[..o_b1], &p[o_b1..o_w2]);
        let h2 = dense(&h1, &p[o_w2..o_b2], &p[o_b2..o_w3]);
        let out = (0..h).fold(p[o_w3 + h] as f64, |acc, j| {
            acc + h2[j] * p[o_w3 + j] as f64
        });
        let e = out - y;
        let mut d2 = vec![0.0; h];
        for j in 0..h {
            grad[o_w3 + j] += e * h2[j];
            d2[j] = e * p[o_w3 + j] as f64 * (1.0 - h2[j] * h2[j]);
        }
        grad[o_w3 + h] += e;
        for i in 0..h {
            for j in 0..h {
                grad[o_w2 + i * h + j] += h1[i] * d2[j];
            }
        }
        let d1: Vec<f64> = (0..h)
            .map(|i| {
                let back = (0..h).fold(0.0, |acc, j| acc + p[o_w2 + i * h + j] as f64 * d2[j]);
                back * (1.0 - h1[i] * h1[i])
            })
            .collect();
        for j in 0..h {
            grad[o_b2 + j] += d2[j];
            grad[o_b1 + j] += d1[j];
        }
        for i in 0..n_in {
            for j in 0..h {
                grad[i * h + j] += x[i] * d1[j];
            }
        }
        out
    }

    fn toy_net(hidden: usize, obs_dim: usize) -> MlpBaseline {
        let mut v = MlpBaseline::new(
            ValueConfig {
                hidden,
                ..ValueConfig::default()
            },
            obs_dim,
            &Streams::new(4),
        );
        // Non-zero biases too.
        for (i, p) in v.params.iter_mut().enumerate() {
            *p += 0.01 * (i % 7) as f32;
        }
        v
    }

    /// `rows` inputs of `n_in` values (over a wide range, so that any change of summation
    /// order shows in the bits) and their targets.
    fn toy_rows(rows: usize, n_in: usize) -> (Vec<f64>, Vec<f64>) {
        let x = (0..rows * n_in)
            .map(|k| libm::sin(k as f64 * 0.917) * libm::exp(libm::cos(k as f64 * 3.1)))
            .collect();
        let y = (0..rows).map(|s| libm::cos(s as f64 * 1.3) * 2.0).collect();
        (x, y)
    }

    #[test]
    fn batched_passes_have_the_bits_of_the_one_sample_loop() {
        for cpu in CpuPath::ALL.into_iter().filter(|c| c.available()) {
            for (hidden, obs_dim, rows) in [(5, 3, 1), (13, 2, 7), (64, 2, 64), (64, 6, 65)] {
                let v = toy_net(hidden, obs_dim);
                let (x, y) = toy_rows(rows, obs_dim + 1);
                let mut want = vec![0.0; v.params.len()];
                let want_out: Vec<f64> = x
                    .chunks(obs_dim + 1)
                    .zip(&y)
                    .map(|(x, &y)| one_sample(&v, x, y, &mut want))
                    .collect();
                let (mut passes, mut got) = (v.passes(), vec![0.0; v.params.len()]);
                passes.x = x;
                cpu::with_path(cpu, || {
                    passes.forward(&v.weights());
                    passes.backward(&v.weights(), &y, &mut got);
                });
                let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                let case = format!("{cpu:?} hidden {hidden}, {rows} rows");
                assert_eq!(bits(&passes.out), bits(&want_out), "{case}: outputs");
                assert_eq!(bits(&got), bits(&want), "{case}: gradient");
            }
        }
    }

    #[test]
    fn gradients_match_finite_differences() {
        let v = toy_net(5, 3);
        let x = vec![0.3, -1.2, 0.7, 0.05];
        let y = 0.4;
        let out = |v: &MlpBaseline| {
            let mut passes = v.passes();
            passes.x = x.clone();
            passes.forward(&v.weights());
            passes
        };
        let mut grad = vec![0.0; v.params.len()];
        out(&v).backward(&v.weights(), &[y], &mut grad);
        let loss = |v: &MlpBaseline| 0.5 * (out(v).out[0] - y).powi(2);
        for (i, &g) in grad.iter().enumerate() {
            let h = 1e-2f32;
            let mut a = v.clone();
            a.params[i] += h;
            let mut b = v.clone();
            b.params[i] -= h;
            let fd = (loss(&a) - loss(&b)) / (a.params[i] - b.params[i]) as f64;
            let err = (fd - g).abs() / g.abs().max(1e-3);
            assert!(err < 2e-3, "param {i}: analytic {g} vs fd {fd}");
        }
    }

    #[test]
    fn fitting_learns_a_nonlinear_value_and_is_deterministic() {
        // V = 50 * sin(3 x) + t: what a linear-in-(o, o^2) baseline cannot represent.
        let mut paths = Vec::new();
        let mut returns = Vec::new();
        for k in 0..40 {
            let len = 50;
            let obs: Vec<f32> = (0..=len)
                .flat_map(|t| {
                    let x = -1.2 + 1.7 * (((k * 37 + t * 11) % 101) as f32 / 100.0);
                    [x, 0.01 * x]
                })
                .collect();
            returns.push(
                (0..len)
                    .map(|t| 50.0 * libm::sin(3.0 * obs[2 * t] as f64) + t as f64)
                    .collect::<Vec<_>>(),
            );
            paths.push(path(obs, len));
        }
        let err = |v: &MlpBaseline| {
            let mut e = 0.0;
            for (p, r) in paths.iter().zip(&returns) {
                let pred = v.predict(p);
                e += r
                    .iter()
                    .zip(&pred)
                    .map(|(a, b)| (a - b).powi(2))
                    .sum::<f64>();
            }
            e / (paths.len() * 50) as f64
        };
        let fresh = MlpBaseline::new(ValueConfig::default(), 2, &Streams::new(1));
        let mut v = fresh.clone();
        let before = err(&v);
        for _ in 0..30 {
            v.fit(&paths, &returns);
        }
        let after = err(&v);
        assert!(after < 0.05 * before, "mse {before} -> {after}");
        let mut w = fresh;
        for _ in 0..30 {
            w.fit(&paths, &returns);
        }
        assert_eq!(v, w);
    }
}
