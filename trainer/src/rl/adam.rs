//! Adam (Kingma & Ba), with its state serialisable for checkpoints.

use serde::{Deserialize, Serialize};

/// Adam's settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct AdamConfig {
    /// Step size.
    pub lr: f64,
    /// First-moment decay.
    pub beta1: f64,
    /// Second-moment decay.
    pub beta2: f64,
    /// Denominator guard.
    pub eps: f64,
}

impl Default for AdamConfig {
    fn default() -> Self {
        AdamConfig {
            lr: 1e-3,
            beta1: 0.9,
            beta2: 0.999,
            eps: 1e-8,
        }
    }
}

/// Adam's moment estimates and step count.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Adam {
    /// Settings.
    pub config: AdamConfig,
    /// Steps taken.
    pub t: u64,
    /// First moments.
    pub m: Vec<f64>,
    /// Second moments.
    pub v: Vec<f64>,
}

impl Adam {
    /// Fresh state for `n` parameters.
    pub fn new(config: AdamConfig, n: usize) -> Self {
        Adam {
            config,
            t: 0,
            m: vec![0.0; n],
            v: vec![0.0; n],
        }
    }

    /// Checks restored state against `n` parameters and the `config` in force.
    pub fn check(&self, config: &AdamConfig, n: usize) -> Result<(), String> {
        if &self.config != config {
            return Err("Adam settings differ from the configuration".into());
        }
        if self.m.len() != n || self.v.len() != n {
            return Err(format!(
                "Adam moments hold {} and {} values for {n} parameters",
                self.m.len(),
                self.v.len()
            ));
        }
        Ok(())
    }

    /// One step downhill along `grad` (of a loss to minimise). Non-finite gradients are
    /// refused (returns `false`, nothing changes), so one bad batch cannot poison the state.
    pub fn step(&mut self, params: &mut [f32], grad: &[f64]) -> bool {
        if grad.len() != params.len() || grad.iter().any(|g| !g.is_finite()) {
            return false;
        }
        let c = self.config;
        self.t += 1;
        let t = self.t as f64;
        let bc1 = 1.0 - libm::pow(c.beta1, t);
        let bc2 = 1.0 - libm::pow(c.beta2, t);
        for (((p, &g), m), v) in params
            .iter_mut()
            .zip(grad)
            .zip(&mut self.m)
            .zip(&mut self.v)
        {
            *m = c.beta1 * *m + (1.0 - c.beta1) * g;
            *v = c.beta2 * *v + (1.0 - c.beta2) * g * g;
            let step = c.lr * (*m / bc1) / (libm::sqrt(*v / bc2) + c.eps);
            *p = (*p as f64 - step) as f32;
        }
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn first_step_moves_each_parameter_by_lr() {
        // With bias correction, Adam's first step is lr * sign(g) (up to eps).
        let mut a = Adam::new(AdamConfig::default(), 2);
        let mut p = [1.0f32, -1.0];
        assert!(a.step(&mut p, &[0.5, -2.0]));
        assert!((p[0] - 0.999).abs() < 1e-6 && (p[1] + 0.999).abs() < 1e-6);
        assert!(!a.step(&mut p, &[f64::NAN, 0.0]));
        assert_eq!(a.t, 1);
    }

    #[test]
    fn minimises_a_quadratic() {
        let mut a = Adam::new(
            AdamConfig {
                lr: 0.05,
                ..Default::default()
            },
            1,
        );
        let mut p = [3.0f32];
        for _ in 0..500 {
            let g = [2.0 * (p[0] as f64 - 1.0)];
            a.step(&mut p, &g);
        }
        assert!((p[0] - 1.0).abs() < 1e-2, "{}", p[0]);
    }
}
