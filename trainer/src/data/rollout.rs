//! Collecting whole episodes, in parallel, with results independent of the thread count.
//!
//! Episode `k` of iteration `i` draws its reset state and its actions from its own stream
//! `(Rollout, i, k)`. Episodes run in parallel in waves and are kept in index order; the
//! batch is the shortest prefix of episodes `0, 1, 2, ...` with enough steps. So the batch is
//! the same whether one thread or many ran it, and whether or not extra episodes were run.
//!
//! Draw order per step: a categorical policy takes one uniform ([`Rng32::uniform_f32`]); a
//! Gaussian policy takes one standard normal per action dimension, in ascending dimension
//! order ([`Rng32::normal`], rounded to f32), even when it acts deterministically, so
//! that streams stay aligned. The uniform actor takes one [`Rng32::below`] per step on a
//! discrete task, and on a continuous one one [`Rng32::uniform_range`] per dimension within
//! the action bounds.

use crate::env_source::EnvSource;
use crate::par;
use crate::rl::obs_norm::InputMap;
use crate::rng::{Purpose, Rng32, Streams};
use gairl_core::env::{Action, Env, EnvId, Environment, Space};
use gairl_core::gaussian::{GaussianShape, clip_action};
use gairl_core::policy::{self, PolicyShape};
use gairl_core::policy_options::OptionsShape;
use gairl_core::reward::RewardShape;
use gairl_core::window::path_window;

/// One episode. `obs` holds `T + 1` observations `s_0 .. s_T` (the last one after the final
/// step); step `t` took action `a_t` in `s_t` and got the true reward `r_t`.
#[derive(Debug, Clone, PartialEq)]
pub struct Path {
    /// Observations, row-major `[T + 1][obs_dim]`.
    pub obs: Vec<f32>,
    /// Discrete actions, `T` of them (empty for continuous actions).
    pub actions: Vec<u32>,
    /// Continuous actions as the policy drew them (before the environment clips them),
    /// row-major `[T][action_dim]` (empty for discrete actions).
    pub continuous: Vec<f32>,
    /// True environment rewards, `T` of them.
    pub rewards: Vec<f64>,
    /// The policy's action probabilities at each `s_t`, row-major `[T][n_actions]` (empty for
    /// a uniform actor).
    pub probs: Vec<f32>,
    /// The policy head each step's action came from, `T` of them (an options policy's
    /// `k*`, [`Actor::Options`]; empty for every other actor).
    pub heads: Vec<u32>,
    /// The episode ended in a terminal state (rather than by the time limit).
    pub terminated: bool,
}

impl Path {
    /// Number of steps `T` (one reward per step, whatever the action space).
    pub fn len(&self) -> usize {
        self.rewards.len()
    }

    /// `true` for a path without steps.
    pub fn is_empty(&self) -> bool {
        self.rewards.is_empty()
    }

    /// Sum of true rewards.
    pub fn true_return(&self) -> f64 {
        self.rewards.iter().sum()
    }

    /// The first step whose action probabilities are NaN or infinite: a policy with huge
    /// (finite) weights overflows, and its actions are then meaningless.
    pub fn first_non_finite_step(&self, n_actions: usize) -> Option<usize> {
        let i = self.probs.iter().position(|p| !p.is_finite())?;
        Some(i / n_actions.max(1))
    }

    /// The first step whose continuous action is NaN or infinite (a Gaussian policy whose
    /// mean or log-std overflowed).
    pub fn first_non_finite_action(&self) -> Option<usize> {
        let i = self.continuous.iter().position(|a| !a.is_finite())?;
        let dim = self.continuous.len() / self.len().max(1);
        Some(i / dim.max(1))
    }
}

/// Refuses a batch in which the policy's action probabilities are not finite, naming the
/// first episode and step. Checked where a batch is collected, outside the core's forward
/// pass, so normal runs compute exactly what they did before.
pub fn check_finite(paths: &[Path], n_actions: usize, first_episode: usize) -> Result<(), String> {
    for (k, p) in paths.iter().enumerate() {
        if let Some(t) = p.first_non_finite_step(n_actions) {
            return Err(format!(
                "the policy's action probabilities are not finite (NaN or infinite) at step {t} of episode {}",
                first_episode + k
            ));
        }
        if let Some(t) = p.first_non_finite_action() {
            return Err(format!(
                "the policy's continuous action is not finite (NaN or infinite) at step {t} of episode {}",
                first_episode + k
            ));
        }
    }
    Ok(())
}

/// Who chooses the actions.
#[derive(Debug, Clone, Copy)]
pub enum Actor<'a> {
    /// A policy network; `greedy` takes the most likely action instead of sampling.
    Policy {
        /// Network shape.
        shape: &'a PolicyShape,
        /// Network parameters.
        params: &'a [f32],
        /// Most likely action instead of a sample.
        greedy: bool,
    },
    /// A diagonal Gaussian policy (continuous actions).
    Gaussian {
        /// Network shape.
        shape: &'a GaussianShape,
        /// Network parameters, the mean network's then `log_std`.
        params: &'a [f32],
        /// The mean action instead of a sample.
        deterministic: bool,
    },
    /// A policy network that sees its observations through `input` (observation
    /// normalisation, [`crate::rl::obs_norm`]); the path keeps the raw observations.
    NormalisedPolicy {
        /// Network shape.
        shape: &'a PolicyShape,
        /// Network parameters.
        params: &'a [f32],
        /// The map from raw to normalised observations, frozen for the batch.
        input: &'a InputMap,
        /// Most likely action instead of a sample.
        greedy: bool,
    },
    /// An options policy: the reward's gate picks the head from the window ending at
    /// the current state ([`OptionsShape::forward`]), which the path records in `heads`.
    Options {
        /// The heads' shape and layout.
        shape: &'a OptionsShape,
        /// The options policy's parameters.
        params: &'a [f32],
        /// The OptionGan reward whose gate selects, and its parameters.
        reward: (&'a RewardShape, &'a [f32]),
        /// Most likely action instead of a sample.
        greedy: bool,
    },
    /// Uniformly random actions (noise paths for the discriminator).
    Uniform,
}

impl Actor<'_> {
    /// Scratch values the actor's forward pass needs.
    fn scratch_len(&self) -> usize {
        match self {
            Actor::Policy { shape, .. } | Actor::NormalisedPolicy { shape, .. } => {
                shape.scratch_len()
            }
            Actor::Gaussian { shape, .. } => shape.scratch_len(),
            Actor::Options { shape, reward, .. } => shape.scratch_len(reward.0),
            Actor::Uniform => 0,
        }
    }

    /// A categorical actor's network, parameters, input map and greediness.
    fn categorical(&self) -> Option<Categorical<'_>> {
        match *self {
            Actor::Policy {
                shape,
                params,
                greedy,
            } => Some((shape, params, None, greedy)),
            Actor::NormalisedPolicy {
                shape,
                params,
                input,
                greedy,
            } => Some((shape, params, Some(input), greedy)),
            Actor::Gaussian { .. } | Actor::Options { .. } | Actor::Uniform => None,
        }
    }
}

/// What a categorical actor acts with: network, parameters, input map, greediness.
type Categorical<'a> = (&'a PolicyShape, &'a [f32], Option<&'a InputMap>, bool);

/// A categorical actor's action in `obs`, its probabilities appended to `path_probs`:
/// one uniform draw from `rng` per step even when greedy, so that streams stay aligned.
/// `normed` holds the mapped observation when the actor has an input map.
fn categorical_action(
    (shape, params, input, greedy): Categorical<'_>,
    obs: &[f32],
    (scratch, normed): (&mut [f32], &mut Vec<f32>),
    rng: &mut Rng32,
    path_probs: &mut Vec<f32>,
) -> Result<usize, gairl_core::Error> {
    let x = match input {
        Some(map) => {
            normed.resize(obs.len(), 0.0);
            map.apply(obs, normed);
            &normed[..]
        }
        None => obs,
    };
    let probs = shape.forward(params, x, scratch)?;
    path_probs.extend_from_slice(probs);
    let u = rng.uniform_f32();
    Ok(if greedy {
        policy::greedy(probs)
    } else {
        policy::sample(probs, u)
    })
}

/// An options actor's action at step `t` of a path whose states so far are `states`
/// (`s_0 .. s_t`): the head from the gate on the window ending at `s_t` (into `window`),
/// its probabilities appended to `path.probs` and the head to `path.heads`; one uniform
/// draw per step, as a categorical actor takes.
fn options_action(
    actor: Actor<'_>,
    states: &[f32],
    (scratch, window): (&mut [f32], &mut Vec<f32>),
    rng: &mut Rng32,
    path: &mut Path,
) -> Result<usize, gairl_core::Error> {
    let Actor::Options {
        shape,
        params,
        reward,
        greedy,
    } = actor
    else {
        return Err(gairl_core::Error::BadShape("not an options actor"));
    };
    let d = shape.head.obs_dim;
    let t = path.rewards.len();
    window.resize(reward.0.disc.input_len(), 0.0);
    path_window(states, d, reward.0.disc.window, t, window)?;
    let obs = states.get(t * d..(t + 1) * d).unwrap_or(&[]);
    let (k, probs) = shape.forward(params, reward, (window, obs), scratch)?;
    path.probs.extend_from_slice(probs);
    path.heads.push(k as u32);
    let u = rng.uniform_f32();
    Ok(if greedy {
        policy::greedy(probs)
    } else {
        policy::sample(probs, u)
    })
}

/// One continuous action of a Gaussian actor into `action`: `action_dim` normal draws from
/// `rng` (always, see the module docs), then the mean or the sample. `None` if the policy
/// refuses the observation.
fn gaussian_action(
    (shape, params, deterministic): (&GaussianShape, &[f32], bool),
    obs: &[f32],
    rng: &mut Rng32,
    scratch: &mut [f32],
    action: &mut [f32],
) -> Option<()> {
    let z: Vec<f32> = (0..shape.action_dim).map(|_| rng.normal() as f32).collect();
    if deterministic {
        action.copy_from_slice(shape.mean(params, obs, scratch).ok()?);
        Some(())
    } else {
        shape.sample(params, obs, &z, scratch, action).ok()
    }
}

/// Most steps of an episode whose buffers are reserved up front.
const MAX_PREALLOC_STEPS: usize = 10_000;

/// Runs one episode of `env_id` from a reset drawn from `rng`, acting with `actor`.
pub fn run_episode(env_id: EnvId, actor: Actor<'_>, rng: &mut Rng32) -> Path {
    run_episode_on(&mut Env::new(env_id), actor, rng)
}

/// [`run_episode`] on any environment with discrete actions, e.g. a user's own
/// [`gairl_core::env::Task`] in a [`gairl_core::env::TimeLimit`]: reset from `rng`, then
/// step until the episode ends. A refused step (a continuous action space, or a policy
/// with the wrong number of actions) ends the path there.
pub fn run_episode_on(env: &mut dyn Environment, actor: Actor<'_>, rng: &mut Rng32) -> Path {
    env.reset_with(&mut || rng.uniform_f64());
    let d = env.obs_dim();
    let n_actions = env.action_space().n_actions().unwrap_or(0);
    // Preallocate for the time limit, but not for a user's near-endless one.
    let cap = (env.max_episode_steps() as usize).min(MAX_PREALLOC_STEPS);
    let mut obs = Vec::with_capacity((cap + 1) * d);
    let mut current = vec![0.0f32; d];
    let current = &mut current[..];
    let _ = env.observe(current);
    obs.extend_from_slice(current);
    let mut path = Path {
        obs: Vec::new(),
        actions: Vec::with_capacity(cap),
        continuous: Vec::new(),
        rewards: Vec::with_capacity(cap),
        probs: Vec::new(),
        heads: Vec::new(),
        terminated: false,
    };
    let mut scratch = vec![0.0; actor.scratch_len()];
    let mut normed = Vec::new();
    if let Some(continuous) = ContinuousActor::of(actor, env) {
        run_continuous(env, continuous, rng, &mut path, obs);
        return path;
    }
    loop {
        let bufs = (&mut scratch[..], &mut normed);
        let action = match (actor.categorical(), actor) {
            (Some(c), _) => match categorical_action(c, current, bufs, rng, &mut path.probs) {
                Ok(a) => a,
                Err(_) => break,
            },
            (None, Actor::Uniform) if n_actions == 0 => break,
            (None, Actor::Uniform) => rng.below(n_actions as u64) as usize,
            (None, Actor::Options { .. }) => {
                match options_action(actor, &obs, (&mut scratch[..], &mut normed), rng, &mut path) {
                    Ok(a) => a,
                    Err(_) => break,
                }
            }
            (None, _) => break,
        };
        let Ok(step) = env.step(Action::Discrete(action), current) else {
            break;
        };
        path.actions.push(action as u32);
        path.rewards.push(step.reward);
        obs.extend_from_slice(current);
        if step.done() {
            path.terminated = step.terminated;
            break;
        }
    }
    path.obs = obs;
    path
}

/// An actor of continuous actions: a Gaussian policy, or uniform noise within a `Box`
/// action space's bounds.
enum ContinuousActor<'a> {
    /// A Gaussian policy: shape, parameters, mean action instead of a sample.
    Gaussian(&'a GaussianShape, &'a [f32], bool),
    /// Uniformly random actions: per dimension, in ascending order, one
    /// [`Rng32::uniform_range`] draw in `[low, high)` rounded to f32 (the discriminator's
    /// noise paths on a continuous task).
    Uniform {
        /// Lower bound of each dimension.
        low: Vec<f32>,
        /// Upper bound of each dimension.
        high: Vec<f32>,
    },
}

impl<'a> ContinuousActor<'a> {
    /// `actor` as a continuous one: a Gaussian actor, or the uniform actor in an
    /// environment with a `Box` action space (none otherwise).
    fn of(actor: Actor<'a>, env: &dyn Environment) -> Option<Self> {
        match (actor, env.action_space()) {
            (
                Actor::Gaussian {
                    shape,
                    params,
                    deterministic,
                },
                _,
            ) => Some(ContinuousActor::Gaussian(shape, params, deterministic)),
            (Actor::Uniform, Space::Box { low, high }) => Some(ContinuousActor::Uniform {
                low: low.to_vec(),
                high: high.to_vec(),
            }),
            _ => None,
        }
    }

    /// Values of one action.
    fn action_dim(&self) -> usize {
        match self {
            ContinuousActor::Gaussian(shape, ..) => shape.action_dim,
            ContinuousActor::Uniform { low, .. } => low.len(),
        }
    }

    /// Scratch values the actor's forward pass needs.
    fn scratch_len(&self) -> usize {
        match self {
            ContinuousActor::Gaussian(shape, ..) => shape.scratch_len(),
            ContinuousActor::Uniform { .. } => 0,
        }
    }

    /// One action in `obs` into `action` (`None` if the policy refuses the observation).
    fn act(
        &self,
        obs: &[f32],
        rng: &mut Rng32,
        scratch: &mut [f32],
        action: &mut [f32],
    ) -> Option<()> {
        match self {
            ContinuousActor::Gaussian(shape, params, det) => {
                gaussian_action((shape, params, *det), obs, rng, scratch, action)
            }
            ContinuousActor::Uniform { low, high } => {
                for ((a, &lo), &hi) in action.iter_mut().zip(low).zip(high) {
                    *a = rng.uniform_range(f64::from(lo), f64::from(hi)) as f32;
                }
                Some(())
            }
        }
    }
}

/// The steps of [`run_episode_on`] for a continuous actor, from the reset observation
/// `obs` (filled up to `path.obs`). A refused step (a discrete action space, a policy of
/// another size) ends the path there.
///
/// The environment gets the action clipped to the space's bounds, as SB3's rollouts and
/// the runtime's `GaussianRunner` clip it; the path keeps the unclipped draw, whose density
/// the TRPO update needs. Pendulum-v1 clips the same way inside `step`, so clipping first
/// changes none of its bits; MountainCarContinuous-v0 charges its action cost on what it
/// gets, so a draw beyond the bounds no longer costs more than the bound does.
fn run_continuous(
    env: &mut dyn Environment,
    actor: ContinuousActor<'_>,
    rng: &mut Rng32,
    path: &mut Path,
    mut obs: Vec<f32>,
) {
    let d = env.obs_dim();
    let a_n = actor.action_dim();
    let Space::Box { low, high } = env.action_space() else {
        path.obs = obs;
        return;
    };
    let (low, high) = (low.to_vec(), high.to_vec());
    let mut scratch = vec![0.0; actor.scratch_len()];
    let mut current = obs[obs.len() - d..].to_vec();
    let mut action = vec![0.0f32; a_n];
    let mut sent = vec![0.0f32; a_n];
    loop {
        if actor
            .act(&current, rng, &mut scratch, &mut action)
            .is_none()
        {
            break;
        }
        sent.copy_from_slice(&action);
        if clip_action(&mut sent, &low, &high).is_err() {
            break;
        }
        let Ok(step) = env.step(Action::Continuous(&sent), &mut current) else {
            break;
        };
        path.continuous.extend_from_slice(&action);
        path.rewards.push(step.reward);
        obs.extend_from_slice(&current);
        if step.done() {
            path.terminated = step.terminated;
            break;
        }
    }
    path.obs = obs;
}

/// What a user environment promised when its source was probed, checked at every step
/// of [`run_episode_checked`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct EpisodeLimits {
    /// Observation length.
    pub obs_dim: usize,
    /// Number of discrete actions.
    pub n_actions: usize,
    /// The episode must end (terminated or truncated) within this many steps.
    pub max_steps: u32,
}

/// [`run_episode_on`] for an environment the trainer did not write: every observation
/// must be finite, every reward finite, every call accepted, the sizes those of `limits`,
/// and the episode must end within `limits.max_steps` steps. The first breach is an error
/// naming the step, instead of a path of garbage or a loop that never returns.
pub fn run_episode_checked(
    env: &mut dyn Environment,
    limits: EpisodeLimits,
    actor: Actor<'_>,
    rng: &mut Rng32,
) -> Result<Path, String> {
    let d = limits.obs_dim;
    if env.obs_dim() != d || env.action_space().n_actions() != Some(limits.n_actions) {
        return Err(format!(
            "a new environment has {} observation values and action space {:?}, the first had {d} and {} discrete actions",
            env.obs_dim(),
            env.action_space(),
            limits.n_actions
        ));
    }
    env.reset_with(&mut || rng.uniform_f64());
    let mut current = vec![0.0f32; d];
    env.observe(&mut current)
        .map_err(|e| format!("observe after reset: {e}"))?;
    let mut path = Path {
        obs: Vec::new(),
        actions: Vec::new(),
        continuous: Vec::new(),
        rewards: Vec::new(),
        probs: Vec::new(),
        heads: Vec::new(),
        terminated: false,
    };
    check_observation(&current, 0)?;
    path.obs.extend_from_slice(&current);
    let mut scratch = vec![0.0; actor.scratch_len()];
    let mut normed = Vec::new();
    for t in 0..limits.max_steps {
        let bufs = (&mut scratch[..], &mut normed);
        let action = match (actor.categorical(), actor) {
            (Some(c), _) => categorical_action(c, &current, bufs, rng, &mut path.probs)
                .map_err(|e| format!("policy at step {t}: {e}"))?,
            (None, Actor::Uniform) => rng.below(limits.n_actions as u64) as usize,
            // The gate reads the states so far: the path's, lent for the call.
            (None, Actor::Options { .. }) => {
                let states = std::mem::take(&mut path.obs);
                let a = options_action(actor, &states, bufs, rng, &mut path);
                path.obs = states;
                a.map_err(|e| format!("policy at step {t}: {e}"))?
            }
            (None, _) => {
                return Err("a Gaussian (continuous-action) policy cannot act in a user environment with discrete actions".into());
            }
        };
        let step = env
            .step(Action::Discrete(action), &mut current)
            .map_err(|e| format!("step {t} refused action {action}: {e}"))?;
        check_observation(&current, t as usize + 1)?;
        if !step.reward.is_finite() {
            return Err(format!(
                "the reward of step {t} is {} (not finite)",
                step.reward
            ));
        }
        path.actions.push(action as u32);
        path.rewards.push(step.reward);
        path.obs.extend_from_slice(&current);
        if step.done() {
            path.terminated = step.terminated;
            return Ok(path);
        }
    }
    Err(format!(
        "the episode did not end within its max_episode_steps = {} steps (neither terminated nor truncated); a TimeLimit must cut it",
        limits.max_steps
    ))
}

/// Refuses a non-finite observation value, naming its index and step.
fn check_observation(obs: &[f32], step: usize) -> Result<(), String> {
    match obs.iter().position(|v| !v.is_finite()) {
        Some(i) => Err(format!(
            "observation value {i} after step {step} is {} (not finite)",
            obs[i]
        )),
        None => Ok(()),
    }
}

/// How many episodes a batch holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BatchSize {
    /// Whole episodes until at least this many steps (the paper's batch semantics).
    MinSteps(usize),
    /// Exactly this many episodes.
    Episodes(usize),
}

/// Collects a batch for iteration `iteration` with `actor`, drawing from `purpose` streams.
pub fn collect(
    env_id: EnvId,
    actor: Actor<'_>,
    streams: &Streams,
    purpose: Purpose,
    iteration: u64,
    size: BatchSize,
) -> Vec<Path> {
    let run = |k: usize| {
        run_episode(
            env_id,
            actor,
            &mut streams.get(purpose, iteration, k as u64),
        )
    };
    collect_with(run, size)
}

/// [`collect`] on any [`EnvSource`]: a registered environment's batch is [`collect`]'s,
/// bit for bit; a user environment's first refused episode (in index order, so the same
/// error whatever the thread count) is the error, named by its episode.
pub fn collect_in(
    env: EnvSource,
    actor: Actor<'_>,
    streams: &Streams,
    purpose: Purpose,
    iteration: u64,
    size: BatchSize,
) -> Result<Vec<Path>, String> {
    if let Some(id) = env.id() {
        return Ok(collect(id, actor, streams, purpose, iteration, size));
    }
    let run = |k: usize| {
        env.run_episode(actor, &mut streams.get(purpose, iteration, k as u64))
            .map_err(|e| (k, e))
    };
    let mut batch = Vec::new();
    for r in collect_with(run, size) {
        batch.push(r.map_err(|(k, e)| format!("episode {k}: {e}"))?);
    }
    Ok(batch)
}

/// What a batch counts of an episode: its steps (at least one), and whether it failed
/// (which ends the batch there).
trait Steps {
    fn steps(&self) -> usize;
    fn failed(&self) -> bool {
        false
    }
}

impl Steps for Path {
    fn steps(&self) -> usize {
        self.len().max(1)
    }
}

impl<E> Steps for Result<Path, E> {
    fn steps(&self) -> usize {
        self.as_ref().map_or(1, Steps::steps)
    }
    fn failed(&self) -> bool {
        self.is_err()
    }
}

/// The batch of `size` of the episodes `run(0), run(1), ...` (see [`collect`]).
fn collect_with<P: Steps + Send>(
    run: impl Fn(usize) -> P + Sync + Send,
    size: BatchSize,
) -> Vec<P> {
    match size {
        BatchSize::Episodes(n) => par::map_indexed(n, run),
        BatchSize::MinSteps(min_steps) => {
            let mut paths: Vec<P> = Vec::new();
            let mut steps = 0;
            let threads = rayon::current_num_threads();
            while steps < min_steps {
                // The batch is the shortest prefix of episodes 0, 1, 2, ... with enough
                // steps, whatever the waves: they only decide how many episodes run at once
                // (and how many past the prefix are thrown away). The first wave is small,
                // so that a policy whose episodes last 500 steps does not run the ~200
                // episodes a 20-step guess asked for; later waves guess from the lengths.
                let wave = if paths.is_empty() {
                    (2 * threads).max(4)
                } else {
                    let mean_len = steps.div_ceil(paths.len()).max(1);
                    ((min_steps - steps).div_ceil(mean_len) + 2).max(threads)
                };
                let first = paths.len();
                let more = par::map_indexed(wave, |k| run(first + k));
                for p in more {
                    if steps >= min_steps {
                        break;
                    }
                    steps += p.steps();
                    let failed = p.failed();
                    paths.push(p);
                    if failed {
                        return paths;
                    }
                }
            }
            paths
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grad::init;
    use gairl_core::env::{Acrobot, Trig, acrobot};

    #[test]
    fn a_batch_is_the_shortest_prefix_of_episodes_whatever_the_waves() {
        // Episodes one at a time, in index order, until there are enough steps: what
        // `collect` must return, however its waves are sized (here the long episodes of a
        // greedy policy and the short ones of a sampled one, on 1 and 3 threads).
        let shape = PolicyShape::paper(4, 2);
        let params = init::init_policy(&shape, &mut Streams::new(5).get(Purpose::Init, 0, 0));
        let streams = Streams::new(17);
        for greedy in [false, true] {
            let actor = Actor::Policy {
                shape: &shape,
                params: &params,
                greedy,
            };
            let mut want = Vec::new();
            let mut steps = 0;
            while steps < 3000 {
                let p = run_episode(
                    EnvId::CartPoleV1,
                    actor,
                    &mut streams.get(Purpose::Rollout, 4, want.len() as u64),
                );
                steps += p.len().max(1);
                want.push(p);
            }
            for threads in [1, 3] {
                let got = par::with_threads(threads, || {
                    let size = BatchSize::MinSteps(3000);
                    collect(
                        EnvId::CartPoleV1,
                        actor,
                        &streams,
                        Purpose::Rollout,
                        4,
                        size,
                    )
                });
                assert_eq!(got, want, "greedy {greedy}, {threads} threads");
            }
        }
    }

    #[test]
    fn batches_do_not_depend_on_the_thread_count() {
        let shape = PolicyShape::paper(4, 2);
        let params = init::init_policy(&shape, &mut Streams::new(3).get(Purpose::Init, 0, 0));
        let actor = Actor::Policy {
            shape: &shape,
            params: &params,
            greedy: false,
        };
        let streams = Streams::new(11);
        let one = par::with_threads(1, || {
            collect(
                EnvId::CartPoleV0,
                actor,
                &streams,
                Purpose::Rollout,
                2,
                BatchSize::MinSteps(1000),
            )
        });
        let two = par::with_threads(2, || {
            collect(
                EnvId::CartPoleV0,
                actor,
                &streams,
                Purpose::Rollout,
                2,
                BatchSize::MinSteps(1000),
            )
        });
        assert_eq!(one, two);
        let steps: usize = one.iter().map(Path::len).sum();
        assert!(steps >= 1000);
        // The shortest such prefix: without the last path there are too few steps.
        assert!(steps - one.last().unwrap().len() < 1000);
        for p in &one {
            assert_eq!(p.obs.len(), (p.len() + 1) * 4);
            assert_eq!(p.probs.len(), p.len() * 2);
            assert!(p.terminated || p.len() == 200);
        }
        let other_iter = collect(
            EnvId::CartPoleV0,
            actor,
            &streams,
            Purpose::Rollout,
            3,
            BatchSize::Episodes(3),
        );
        assert_ne!(other_iter[0], one[0]);
    }

    #[test]
    fn non_finite_probabilities_are_found_and_named() {
        let path = |probs: Vec<f32>| Path {
            obs: vec![0.0; 12],
            actions: vec![0, 1],
            continuous: vec![],
            rewards: vec![1.0, 1.0],
            probs,
            heads: vec![],
            terminated: true,
        };
        let good = path(vec![0.5, 0.5, 0.25, 0.75]);
        check_finite(&[good.clone(), good.clone()], 2, 0).unwrap();
        let bad = path(vec![0.5, 0.5, f32::NAN, 0.75]);
        let err = check_finite(&[good, bad], 2, 10).unwrap_err();
        assert!(err.contains("step 1 of episode 11"), "{err}");
    }

    #[test]
    fn uniform_actor_on_mountaincar_is_truncated() {
        let streams = Streams::new(1);
        let paths = collect(
            EnvId::MountainCarV0,
            Actor::Uniform,
            &streams,
            Purpose::Noise,
            0,
            BatchSize::Episodes(4),
        );
        assert_eq!(paths.len(), 4);
        for p in paths {
            assert_eq!(p.len(), 200);
            assert!(!p.terminated);
            assert!(p.actions.iter().all(|&a| a < 3));
            assert_eq!(p.true_return(), -200.0);
        }
    }

    #[test]
    fn episodes_run_on_an_environment_that_is_no_env_id() {
        // Acrobot-v1: six observation values, more than any EnvId's.
        let mut env = Acrobot::v1(Trig::LIBM);
        let mut rng = Streams::new(5).get(Purpose::Noise, 0, 0);
        let p = run_episode_on(&mut env, Actor::Uniform, &mut rng);
        assert!(p.terminated || p.len() == 500, "{} steps", p.len());
        assert_eq!(p.obs.len(), (p.len() + 1) * acrobot::OBS_DIM);
        assert!(p.actions.iter().all(|&a| a < 3));
        // -1 per step, 0 on the step that reaches the goal.
        let goal = usize::from(p.terminated);
        assert_eq!(p.true_return(), -((p.len() - goal) as f64));
        // The same stream gives the same episode.
        let mut rng = Streams::new(5).get(Purpose::Noise, 0, 0);
        assert_eq!(run_episode_on(&mut env, Actor::Uniform, &mut rng), p);
    }

    #[test]
    fn run_episode_is_run_episode_on_the_env_id() {
        let streams = Streams::new(2);
        let a = run_episode(
            EnvId::MountainCarV0,
            Actor::Uniform,
            &mut streams.get(Purpose::Noise, 0, 0),
        );
        let mut env = Env::new(EnvId::MountainCarV0);
        let b = run_episode_on(
            &mut env,
            Actor::Uniform,
            &mut streams.get(Purpose::Noise, 0, 0),
        );
        assert_eq!(a, b);
    }
}
