//! Baselines for advantage estimation: rllab's linear feature baseline.
//!
//! Features of step `t` with observation `o`: `[clip(o, -10, 10), clip(o, -10, 10)^2,
//! t/100, (t/100)^2, (t/100)^3, 1]`, fitted by ridge least squares to the discounted returns
//! (`reg` 1e-5, raised tenfold while the solution is not finite). As in rllab, the fit made
//! on a batch is used to compute the *next* batch's advantages.

use crate::data::rollout::Path;
use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

/// rllab's linear feature baseline.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct LinearBaseline {
    /// Fitted coefficients; `None` (predicts 0) before the first fit.
    pub coeffs: Option<Vec<f64>>,
}

fn features(obs: &[f32], t: usize, out: &mut Vec<f64>) {
    out.clear();
    let clipped = obs.iter().map(|&o| (o as f64).clamp(-10.0, 10.0));
    out.extend(clipped.clone());
    out.extend(clipped.map(|o| o * o));
    let s = t as f64 / 100.0;
    out.extend([s, s * s, s * s * s, 1.0]);
}

impl LinearBaseline {
    /// Value predictions for each step `0..=T` of `path` (the last one at the final
    /// observation `s_T`, used to bootstrap paths cut by the time limit).
    pub fn predict(&self, path: &Path, obs_dim: usize) -> Vec<f64> {
        let Some(c) = &self.coeffs else {
            return vec![0.0; path.len() + 1];
        };
        let mut f = Vec::new();
        (0..=path.len())
            .map(|t| {
                features(&path.obs[t * obs_dim..(t + 1) * obs_dim], t, &mut f);
                f.iter().zip(c).fold(0.0, |acc, (a, b)| acc + a * b)
            })
            .collect()
    }

    /// Checks restored coefficients against the observation size.
    pub fn check(&self, obs_dim: usize) -> Result<(), String> {
        match &self.coeffs {
            Some(c) if c.len() != 2 * obs_dim + 4 => Err(format!(
                "linear baseline holds {} coefficients, {obs_dim} observations need {}",
                c.len(),
                2 * obs_dim + 4
            )),
            _ => Ok(()),
        }
    }

    /// Fits to `returns[p][t]`, the discounted return from step `t` of path `p`.
    pub fn fit(&mut self, paths: &[Path], returns: &[Vec<f64>], obs_dim: usize) {
        let k = 2 * obs_dim + 4;
        // Normal equations accumulated in path and step order.
        let mut ata = DMatrix::<f64>::zeros(k, k);
        let mut atb = DVector::<f64>::zeros(k);
        let mut f = Vec::with_capacity(k);
        for (path, ret) in paths.iter().zip(returns) {
            for (t, &y) in ret.iter().enumerate().take(path.len()) {
                features(&path.obs[t * obs_dim..(t + 1) * obs_dim], t, &mut f);
                for i in 0..k {
                    atb[i] += f[i] * y;
                    for j in 0..k {
                        ata[(i, j)] += f[i] * f[j];
                    }
                }
            }
        }
        let mut reg = 1e-5;
        for _ in 0..5 {
            let mut m = ata.clone();
            for i in 0..k {
                m[(i, i)] += reg;
            }
            if let Some(ch) = m.cholesky() {
                let sol = ch.solve(&atb);
                if sol.iter().all(|v| v.is_finite()) {
                    self.coeffs = Some(sol.iter().copied().collect());
                    return;
                }
            }
            reg *= 10.0;
        }
    }
}

/// Discounted returns `R_t = r_t + gamma R_{t+1}` of one path's rewards, with `R_T = tail`
/// (0 for a terminal end; a value estimate for a path cut by the time limit).
pub fn discounted_returns(rewards: &[f64], gamma: f64, tail: f64) -> Vec<f64> {
    let mut out = vec![0.0; rewards.len()];
    let mut acc = tail;
    for (o, &r) in out.iter_mut().zip(rewards).rev() {
        acc = r + gamma * acc;
        *o = acc;
    }
    out
}

/// Generalised advantage estimation for one path: `delta_t = r_t + gamma V_{t+1} - V_t`
/// with `V_T = tail` (0 for a terminal end, rllab's convention for every end),
/// `A_t = sum_l (gamma lambda)^l delta_{t+l}`.
pub fn gae(rewards: &[f64], values: &[f64], tail: f64, gamma: f64, lambda: f64) -> Vec<f64> {
    let n = rewards.len();
    let mut adv = vec![0.0; n];
    let mut acc = 0.0;
    for t in (0..n).rev() {
        let next = if t + 1 < n { values[t + 1] } else { tail };
        let delta = rewards[t] + gamma * next - values[t];
        acc = delta + gamma * lambda * acc;
        adv[t] = acc;
    }
    adv
}

/// Centres and scales advantages to mean 0 and standard deviation 1 (in index order).
pub fn normalise(adv: &mut [f64]) {
    let n = adv.len().max(1) as f64;
    let mean = adv.iter().sum::<f64>() / n;
    let var = adv.iter().map(|a| (a - mean) * (a - mean)).sum::<f64>() / n;
    let std = libm::sqrt(var) + 1e-8;
    for a in adv.iter_mut() {
        *a = (*a - mean) / std;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn returns_and_gae_hand_values() {
        let r = [1.0, 1.0, 1.0];
        assert_eq!(discounted_returns(&r, 0.5, 0.0), vec![1.75, 1.5, 1.0]);
        assert_eq!(discounted_returns(&r, 0.5, 8.0), vec![2.75, 3.5, 5.0]);
        // lambda = 1 and V = 0: advantages are the returns.
        assert_eq!(gae(&r, &[0.0; 3], 0.0, 0.5, 1.0), vec![1.75, 1.5, 1.0]);
        // lambda = 0: one-step TD errors.
        assert_eq!(
            gae(&r, &[1.0, 2.0, 3.0], 0.0, 0.5, 0.0),
            vec![1.0 + 1.0 - 1.0, 1.0 + 1.5 - 2.0, 1.0 - 3.0]
        );
        let mut a = vec![1.0, 2.0, 3.0];
        normalise(&mut a);
        assert!((a[0] + 1.224_744_871).abs() < 1e-6 && a[1].abs() < 1e-12);
    }

    #[test]
    fn baseline_fits_a_function_of_its_features() {
        // Returns that are exactly 3 - 2 t/100 + 0.5 o0^2 are recovered.
        let obs_dim = 1;
        let mut paths = Vec::new();
        let mut rets = Vec::new();
        for p in 0..5 {
            let len = 30 + p;
            let obs: Vec<f32> = (0..=len).map(|t| ((t * 7 + p) % 11) as f32 * 0.1).collect();
            let ret: Vec<f64> = (0..len)
                .map(|t| 3.0 - 2.0 * t as f64 / 100.0 + 0.5 * (obs[t] as f64).powi(2))
                .collect();
            paths.push(Path {
                obs,
                actions: vec![0; len],
                continuous: vec![],
                rewards: vec![0.0; len],
                probs: vec![],
                heads: Vec::new(),
                terminated: true,
            });
            rets.push(ret);
        }
        let mut b = LinearBaseline::default();
        assert_eq!(b.predict(&paths[0], obs_dim), vec![0.0; 31]);
        b.fit(&paths, &rets, obs_dim);
        let pred = b.predict(&paths[2], obs_dim);
        for (p, r) in pred.iter().zip(&rets[2]) {
            assert!((p - r).abs() < 1e-3, "{p} vs {r}");
        }
    }
}
