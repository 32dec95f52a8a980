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

/// One sample's activations and back-propagated errors, reused from sample to sample.
struct Trace {
    x: Vec<f64>,
    h1: Vec<f64>,
    h2: Vec<f64>,
    d1: Vec<f64>,
    d2: Vec<f64>,
    out: f64,
}

impl Trace {
    fn new(hidden: usize) -> Self {
        Trace {
            x: Vec::new(),
            h1: vec![0.0; hidden],
            h2: vec![0.0; hidden],
            d1: vec![0.0; hidden],
            d2: vec![0.0; hidden],
            out: 0.0,
        }
    }
}

/// `out = tanh(b + x W)` for `W` of `x.len()` rows and `out.len()` columns, summed in row
/// order.
fn tanh_dense(x: &[f64], w: &[f32], b: &[f32], out: &mut [f64]) {
    let h = out.len();
    for (o, &bj) in out.iter_mut().zip(b) {
        *o = bj as f64;
    }
    for (i, &xi) in x.iter().enumerate() {
        for (o, &wij) in out.iter_mut().zip(&w[i * h..(i + 1) * h]) {
            *o += xi * wij as f64;
        }
    }
    for o in out.iter_mut() {
        *o = libm::tanh(*o);
    }
}

/// `d1[i] = (1 - h1[i]^2) * sum_j W[i][j] d2[j]` (the sum over `j` in order): the error
/// back through a dense layer of `W` (`h1.len()` rows of `d2.len()`) and the tanh that made
/// `h1`.
///
/// Rows go four at a time: four independent sums, each still over `j` in order (the bits
/// of one row at a time), so the adds overlap instead of each waiting on the last; one
/// row's chain of dependent adds was most of a fit's time.
fn tanh_back(w: &[f32], d2: &[f64], h1: &[f64], d1: &mut [f64]) {
    let out = d2.len();
    let rows = h1.len().min(d1.len());
    let grouped = rows / 4 * 4;
    let (w4, w1) = w[..rows * out].split_at(grouped * out);
    for (r, wr) in w4.chunks_exact(4 * out).enumerate() {
        let (r0, rest) = wr.split_at(out);
        let (r1, rest) = rest.split_at(out);
        let (r2, r3) = rest.split_at(out);
        let mut s = [0.0f64; 4];
        for ((((&dj, &a), &b), &c), &e) in d2.iter().zip(r0).zip(r1).zip(r2).zip(r3) {
            s[0] += a as f64 * dj;
            s[1] += b as f64 * dj;
            s[2] += c as f64 * dj;
            s[3] += e as f64 * dj;
        }
        for (k, sk) in s.into_iter().enumerate() {
            let i = 4 * r + k;
            d1[i] = sk * (1.0 - h1[i] * h1[i]);
        }
    }
    for (k, row) in w1.chunks_exact(out.max(1)).enumerate() {
        let i = grouped + k;
        let back = row
            .iter()
            .zip(d2)
            .fold(0.0f64, |acc, (&wij, &dj)| acc + wij as f64 * dj);
        d1[i] = back * (1.0 - h1[i] * h1[i]);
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

    fn input(&self, obs: &[f32], t: usize, x: &mut Vec<f64>) {
        x.clear();
        for (k, &o) in obs.iter().enumerate() {
            let o = (o as f64).clamp(-10.0, 10.0);
            let shift = self.input_shift.get(k).copied().unwrap_or(0.0);
            let scale = self.input_scale.get(k).copied().unwrap_or(1.0);
            x.push((o - shift) * scale);
        }
        x.push(t as f64 / 100.0);
    }

    /// Fills `tr.h1`, `tr.h2` and `tr.out` from `tr.x`.
    fn forward(&self, tr: &mut Trace) {
        let h = self.config.hidden;
        let n_in = tr.x.len();
        let (w1, rest) = self.params.split_at(n_in * h);
        let (b1, rest) = rest.split_at(h);
        let (w2, rest) = rest.split_at(h * h);
        let (b2, rest) = rest.split_at(h);
        let (w3, b3) = rest.split_at(h);
        tanh_dense(&tr.x, w1, b1, &mut tr.h1);
        tanh_dense(&tr.h1, w2, b2, &mut tr.h2);
        tr.out = tr
            .h2
            .iter()
            .zip(w3)
            .fold(b3[0] as f64, |acc, (&a, &w)| acc + a * w as f64);
    }

    /// Adds `d loss / d params` for `loss = 0.5 * (out - y)^2` to `grad`, after
    /// [`MlpBaseline::forward`] on `tr`.
    fn backward(&self, tr: &mut Trace, y: f64, grad: &mut [f64]) {
        let h = self.config.hidden;
        let n_in = tr.x.len();
        let e = tr.out - y;
        let p = &self.params;
        let o_w2 = n_in * h + h;
        let o_w3 = o_w2 + h * h + h;
        let Trace {
            x, h1, h2, d1, d2, ..
        } = tr;
        // Output layer.
        for j in 0..h {
            grad[o_w3 + j] += e * h2[j];
            d2[j] = e * p[o_w3 + j] as f64 * (1.0 - h2[j] * h2[j]);
        }
        grad[o_w3 + h] += e;
        // Second hidden layer: its weight gradients, then the errors back to `h1`.
        for (i, &hi) in h1.iter().enumerate() {
            let row = &mut grad[o_w2 + i * h..o_w2 + (i + 1) * h];
            for (g, &dj) in row.iter_mut().zip(d2.iter()) {
                *g += hi * dj;
            }
        }
        tanh_back(&p[o_w2..o_w2 + h * h], d2, h1, d1);
        for j in 0..h {
            grad[o_w2 + h * h + j] += d2[j];
        }
        // First hidden layer.
        for i in 0..n_in {
            for j in 0..h {
                grad[i * h + j] += x[i] * d1[j];
            }
        }
        for j in 0..h {
            grad[n_in * h + j] += d1[j];
        }
    }

    /// Value predictions for each step `0..=T` of `path` (0 before the first fit).
    pub fn predict(&self, path: &Path) -> Vec<f64> {
        if self.fits == 0 {
            return vec![0.0; path.len() + 1];
        }
        let d = self.obs_dim;
        let mut tr = Trace::new(self.config.hidden);
        (0..=path.len())
            .map(|t| {
                self.input(&path.obs[t * d..(t + 1) * d], t, &mut tr.x);
                self.forward(&mut tr);
                self.y_mean + self.y_std * tr.out
            })
            .collect()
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
        let mut tr = Trace::new(self.config.hidden);
        for epoch in 0..self.config.epochs {
            Streams::new(self.seed)
                .get(Purpose::ValueFit, self.fits, epoch as u64)
                .shuffle(&mut order);
            for mb in order.chunks(self.config.minibatch) {
                grad.iter_mut().for_each(|g| *g = 0.0);
                for &s in mb {
                    let (k, t, y) = samples[s];
                    self.input(&paths[k].obs[t * d..(t + 1) * d], t, &mut tr.x);
                    self.forward(&mut tr);
                    self.backward(&mut tr, (y - self.y_mean) / self.y_std, &mut grad);
                }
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

    #[test]
    fn tanh_back_in_fours_equals_one_row_at_a_time() {
        for (rows, out) in [(1, 1), (3, 5), (4, 4), (7, 3), (64, 64), (65, 9)] {
            let w: Vec<f32> = (0..rows * out)
                .map(|k| ((k * 37 % 101) as f32 - 50.0) / 37.0)
                .collect();
            let d2: Vec<f64> = (0..out)
                .map(|j| ((j * 13 % 17) as f64 - 8.0) / 3.0)
                .collect();
            let h1: Vec<f64> = (0..rows)
                .map(|i| ((i * 7 % 11) as f64 - 5.0) / 6.0)
                .collect();
            let mut d1 = vec![0.0; rows];
            tanh_back(&w, &d2, &h1, &mut d1);
            for i in 0..rows {
                let mut back = 0.0;
                for j in 0..out {
                    back += w[i * out + j] as f64 * d2[j];
                }
                let want = back * (1.0 - h1[i] * h1[i]);
                assert_eq!(d1[i].to_bits(), want.to_bits(), "{rows}x{out} row {i}");
            }
        }
    }

    #[test]
    fn gradients_match_finite_differences() {
        let mut v = MlpBaseline::new(
            ValueConfig {
                hidden: 5,
                ..ValueConfig::default()
            },
            3,
            &Streams::new(4),
        );
        // Non-zero biases too.
        for (i, p) in v.params.iter_mut().enumerate() {
            *p += 0.01 * (i % 7) as f32;
        }
        let x = vec![0.3, -1.2, 0.7, 0.05];
        let y = 0.4;
        let trace = |v: &MlpBaseline| {
            let mut tr = Trace::new(v.config.hidden);
            tr.x = x.clone();
            v.forward(&mut tr);
            tr
        };
        let mut grad = vec![0.0; v.params.len()];
        v.backward(&mut trace(&v), y, &mut grad);
        let loss = |v: &MlpBaseline| 0.5 * (trace(v).out - y).powi(2);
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
