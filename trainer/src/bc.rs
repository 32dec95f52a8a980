//! Behavioural cloning: supervised learning of the expert's actions from its observations.
//!
//! Cross-entropy on the policy's logits is the default; the authors' mean squared error
//! between the softmax output and the one-hot action is an option. Every step of every
//! demonstration is a sample, so episodes of any length mix freely.
//!
//! Continuous actions ([`train_gaussian`]) fit a diagonal Gaussian policy by its negative
//! log-likelihood, `-log pi(a | s)`: the mean network and the state-independent `log_std`
//! together, so the policy's spread ends at the demonstrations' (the MLE).

use crate::data::demos::Demos;
use crate::grad::gaussian::GaussianGrad;
use crate::grad::init;
use crate::grad::policy::PolicyGrad;
use crate::par;
use crate::rl::adam::{Adam, AdamConfig};
use crate::rl::pg::PolicyConfig;
use crate::rng::{Purpose, Streams};
use anyhow::{Result, bail};
use gairl_core::gaussian::GaussianShape;
use gairl_core::policy::PolicyShape;
use serde::{Deserialize, Serialize};

/// The loss between the policy and the demonstrated action.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum BcLoss {
    /// `-log pi(a | s)`.
    CrossEntropy,
    /// `sum_j (pi_j(s) - onehot(a)_j)^2`, the authors' choice.
    MseOneHot,
}

/// Settings of `gairl bc`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BcConfig {
    /// Run seed (initialisation and minibatches).
    pub seed: u64,
    /// Gradient steps.
    pub steps: usize,
    /// Samples per minibatch.
    pub batch_size: usize,
    /// Loss.
    pub loss: BcLoss,
    /// Adam settings.
    pub adam: AdamConfig,
    /// Network (only `hidden` and `activation` are used).
    pub policy: PolicyConfig,
}

impl Default for BcConfig {
    fn default() -> Self {
        BcConfig {
            seed: 1,
            steps: 2000,
            batch_size: 100,
            loss: BcLoss::CrossEntropy,
            adam: AdamConfig {
                lr: 1e-3,
                ..AdamConfig::default()
            },
            policy: PolicyConfig::default(),
        }
    }
}

impl BcConfig {
    /// Checks every setting.
    pub fn validate(&self) -> Result<()> {
        if self.steps == 0 || self.batch_size == 0 {
            bail!("bc needs steps >= 1 and batch_size >= 1");
        }
        // Each step holds its minibatch's indices: 10^6 is 10^4 times the default. The curve
        // keeps a point per 100 steps, and 10^8 steps are already days of work.
        crate::limits::check_count("batch_size", self.batch_size, 1_000_000)?;
        crate::limits::check_count("steps", self.steps, 100_000_000)?;
        if !(self.adam.lr > 0.0 && self.adam.lr.is_finite()) {
            bail!("adam.lr must be positive, got {}", self.adam.lr);
        }
        self.policy.validate().map_err(anyhow::Error::msg)
    }
}

/// The trained policy and its training curve.
#[derive(Debug, Clone)]
pub struct BcResult {
    /// Network shape.
    pub shape: PolicyShape,
    /// Trained parameters.
    pub params: Vec<f32>,
    /// `(step, mean minibatch loss)` every 100 steps.
    pub curve: Vec<(usize, f64)>,
    /// Fraction of all demonstrated steps whose action is the policy's most likely one.
    pub train_accuracy: f64,
}

/// Trains a policy on `demos`.
pub fn train(demos: &Demos, cfg: &BcConfig) -> Result<BcResult> {
    demos.validate()?;
    cfg.validate()?;
    let env = demos.env;
    if env.is_continuous() {
        bail!(
            "{env}: continuous actions; bc::train_gaussian clones them (bc::train learns discrete actions)"
        );
    }
    let shape = cfg.policy.shape(env);
    let streams = Streams::new(cfg.seed);
    let mut params = init::init_policy(&shape, &mut streams.get(Purpose::Init, 0, 0));
    let d = env.obs_dim();
    let (obs, acts) = demo_pairs(demos, d);
    let n = acts.len();
    let np = params.len();
    let sl = shape.scratch_len();
    let curve = minimise(cfg, n, &mut params, 1.0, |params, batch| {
        par::chunked_sum(batch.len(), np + 1, |range| {
            let mut pg = PolicyGrad::new(&shape, params);
            let mut grad = vec![0.0; np + 1];
            let mut s = vec![0.0f32; sl];
            let mut dl = vec![0.0; shape.n_actions];
            for &i in &batch[range] {
                let o = &obs[i * d..(i + 1) * d];
                shape.forward_unchecked(params, o, &mut s);
                let p = &s[sl - shape.n_actions..];
                grad[np] += loss_and_logit_grad(cfg.loss, p, acts[i] as usize, &mut dl);
                pg.backward(o, &s, &dl, &mut grad[..np]);
            }
            grad
        })
    });
    let train_accuracy = accuracy(&shape, &params, &obs, &acts);
    Ok(BcResult {
        shape,
        params,
        curve,
        train_accuracy,
    })
}

/// A cloned Gaussian policy and its training curve.
#[derive(Debug, Clone)]
pub struct BcGaussianResult {
    /// Network shape.
    pub shape: GaussianShape,
    /// Trained parameters: the mean network's, then `log_std`.
    pub params: Vec<f32>,
    /// `(step, mean minibatch negative log-likelihood)` every 100 steps.
    pub curve: Vec<(usize, f64)>,
    /// Mean squared distance between the policy's mean action and the demonstrated one,
    /// over all demonstrated steps.
    pub train_mse: f64,
}

/// Clones demonstrations of continuous actions into a diagonal Gaussian policy (negative
/// log-likelihood; `cfg.loss` is for discrete actions and not used). The initial `log_std`
/// is `cfg.policy.init_log_std` (0 without one); minibatches are drawn as [`train`] draws
/// them.
pub fn train_gaussian(demos: &Demos, cfg: &BcConfig) -> Result<BcGaussianResult> {
    demos.validate()?;
    cfg.validate()?;
    let env = demos.env;
    let Some(shape) = cfg.policy.gaussian_shape(env) else {
        bail!("{env}: discrete actions; bc::train clones them");
    };
    let streams = Streams::new(cfg.seed);
    let mut params = init::init_policy(&shape.mean_net(), &mut streams.get(Purpose::Init, 0, 0));
    let ls = cfg.policy.init_log_std.unwrap_or(0.0) as f32;
    params.extend(std::iter::repeat_n(ls, shape.action_dim));
    let (d, a_n) = (env.obs_dim(), shape.action_dim);
    let (obs, acts) = continuous_pairs(demos, d);
    let n = acts.len() / a_n;
    let np = params.len();
    // Minimise the mean negative log-likelihood: the sums are of log-likelihoods.
    let curve = minimise(cfg, n, &mut params, -1.0, |params, batch| {
        let g = GaussianGrad::new(&shape, params);
        par::chunked_sum(batch.len(), np + 1, |range| {
            let (mut o, mut a) = (Vec::new(), Vec::new());
            for &i in &batch[range] {
                o.extend_from_slice(&obs[i * d..(i + 1) * d]);
                a.extend_from_slice(&acts[i * a_n..(i + 1) * a_n]);
            }
            let chunk = g.chunk(&o);
            let mut grad = vec![0.0; np + 1];
            let ones = vec![1.0; chunk.len()];
            g.log_prob_backward(&chunk, &a, &ones, &mut grad[..np]);
            grad[np] = g.log_probs(&chunk, &a).iter().sum();
            grad
        })
    });
    let train_mse = mean_action_mse(&shape, &params, &obs, &acts);
    Ok(BcGaussianResult {
        shape,
        params,
        curve,
        train_mse,
    })
}

/// The minibatch loop both clonings share: `cfg.steps` Adam steps on `params`, each on
/// `cfg.batch_size` sample indices below `n` drawn from the run's shuffle stream.
/// `batch_sums(params, batch)` returns the batch's summed loss gradient followed by its
/// summed loss (one slot more than `params`); `sign` times their mean is minimised.
/// Returns `(step, mean minibatch loss)` every 100 steps and at the last.
fn minimise(
    cfg: &BcConfig,
    n: usize,
    params: &mut [f32],
    sign: f64,
    mut batch_sums: impl FnMut(&[f32], &[usize]) -> Vec<f64>,
) -> Vec<(usize, f64)> {
    let streams = Streams::new(cfg.seed);
    let np = params.len();
    let mut adam = Adam::new(cfg.adam, np);
    let (mut curve, mut running) = (Vec::new(), 0.0);
    for step in 0..cfg.steps {
        let mut rng = streams.get(Purpose::Shuffle, step as u64, 0);
        let batch: Vec<usize> = (0..cfg.batch_size)
            .map(|_| rng.below(n as u64) as usize)
            .collect();
        let mut sums = batch_sums(params, &batch);
        let inv = sign / batch.len() as f64;
        sums.iter_mut().for_each(|v| *v *= inv);
        running += sums[np];
        adam.step(params, &sums[..np]);
        if (step + 1) % 100 == 0 || step + 1 == cfg.steps {
            curve.push((step + 1, running / ((step % 100) + 1) as f64));
            running = 0.0;
        }
    }
    curve
}

/// Every (observation, action vector) pair of every episode, both flattened.
fn continuous_pairs(demos: &Demos, d: usize) -> (Vec<f32>, Vec<f32>) {
    let mut obs = Vec::with_capacity(demos.steps() * d);
    let mut acts = Vec::new();
    for ep in &demos.episodes {
        obs.extend_from_slice(&ep.obs[..ep.len() * d]);
        ep.continuous.iter().for_each(|a| acts.extend_from_slice(a));
    }
    (obs, acts)
}

/// Mean over the pairs of `|mean(s) - a|^2`, summed in pair order.
fn mean_action_mse(shape: &GaussianShape, params: &[f32], obs: &[f32], acts: &[f32]) -> f64 {
    let (d, a_n) = (shape.obs_dim, shape.action_dim);
    let mut s = vec![0.0f32; shape.scratch_len()];
    let n = acts.len() / a_n;
    let mut total = 0.0;
    for i in 0..n {
        let Ok(m) = shape.mean(params, &obs[i * d..(i + 1) * d], &mut s) else {
            return f64::NAN;
        };
        for (mj, aj) in m.iter().zip(&acts[i * a_n..(i + 1) * a_n]) {
            let e = f64::from(*mj) - f64::from(*aj);
            total += e * e;
        }
    }
    total / n.max(1) as f64
}

/// Every (observation, action) pair of every episode: observations flattened, `d` each.
fn demo_pairs(demos: &Demos, d: usize) -> (Vec<f32>, Vec<u32>) {
    let mut obs = Vec::with_capacity(demos.steps() * d);
    let mut acts = Vec::with_capacity(demos.steps());
    for ep in &demos.episodes {
        obs.extend_from_slice(&ep.obs[..ep.len() * d]);
        acts.extend_from_slice(&ep.actions);
    }
    (obs, acts)
}

/// One pair's loss for action probabilities `p` and demonstrated action `a`; writes the
/// loss's gradient with respect to the logits into `dl`.
fn loss_and_logit_grad(loss: BcLoss, p: &[f32], a: usize, dl: &mut [f64]) -> f64 {
    match loss {
        BcLoss::CrossEntropy => {
            for (j, g) in dl.iter_mut().enumerate() {
                *g = p[j] as f64 - if j == a { 1.0 } else { 0.0 };
            }
            -libm::log((p[a] as f64).max(1e-30))
        }
        BcLoss::MseOneHot => {
            // dL/dp_j = 2 (p_j - y_j); through the softmax: p_j (g_j - p . g).
            let g: Vec<f64> = (0..p.len())
                .map(|j| 2.0 * (p[j] as f64 - if j == a { 1.0 } else { 0.0 }))
                .collect();
            let pg_dot: f64 = p.iter().zip(&g).map(|(&pj, gj)| pj as f64 * gj).sum();
            for (j, out) in dl.iter_mut().enumerate() {
                *out = p[j] as f64 * (g[j] - pg_dot);
            }
            g.iter().map(|v| v * v / 4.0).sum::<f64>()
        }
    }
}

/// Fraction of the pairs whose action is the policy's most likely one.
fn accuracy(shape: &PolicyShape, params: &[f32], obs: &[f32], acts: &[u32]) -> f64 {
    let (d, sl) = (shape.obs_dim, shape.scratch_len());
    let mut s = vec![0.0f32; sl];
    let correct = (0..acts.len())
        .filter(|&i| {
            shape.forward_unchecked(params, &obs[i * d..(i + 1) * d], &mut s);
            gairl_core::policy::greedy(&s[sl - shape.n_actions..]) == acts[i] as usize
        })
        .count();
    correct as f64 / acts.len() as f64
}
