//! Collecting whole episodes, in parallel, with results independent of the thread count.
//!
//! Episode `k` of iteration `i` draws its reset state and its actions from its own stream
//! `(Rollout, i, k)`. Episodes run in parallel in waves and are kept in index order; the
//! batch is the shortest prefix of episodes `0, 1, 2, ...` with enough steps. So the batch is
//! the same whether one thread or many ran it, and whether or not extra episodes were run.

use crate::par;
use crate::rng::{Purpose, Rng32, Streams};
use gairl_core::env::{Action, Env, EnvId, Environment};
use gairl_core::policy::{self, PolicyShape};

/// One episode. `obs` holds `T + 1` observations `s_0 .. s_T` (the last one after the final
/// step); step `t` took action `a_t` in `s_t` and got the true reward `r_t`.
#[derive(Debug, Clone, PartialEq)]
pub struct Path {
    /// Observations, row-major `[T + 1][obs_dim]`.
    pub obs: Vec<f32>,
    /// Actions, `T` of them.
    pub actions: Vec<u32>,
    /// True environment rewards, `T` of them.
    pub rewards: Vec<f64>,
    /// The policy's action probabilities at each `s_t`, row-major `[T][n_actions]` (empty for
    /// a uniform actor).
    pub probs: Vec<f32>,
    /// The episode ended in a terminal state (rather than by the time limit).
    pub terminated: bool,
}

impl Path {
    /// Number of steps `T`.
    pub fn len(&self) -> usize {
        self.actions.len()
    }

    /// `true` for a path without steps.
    pub fn is_empty(&self) -> bool {
        self.actions.is_empty()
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
    /// Uniformly random actions (noise paths for the discriminator).
    Uniform,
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
        rewards: Vec::with_capacity(cap),
        probs: Vec::new(),
        terminated: false,
    };
    let mut scratch = match actor {
        Actor::Policy { shape, .. } => vec![0.0; shape.scratch_len()],
        Actor::Uniform => Vec::new(),
    };
    loop {
        let action = match actor {
            Actor::Policy {
                shape,
                params,
                greedy,
            } => {
                let probs = match shape.forward(params, current, &mut scratch) {
                    Ok(p) => p,
                    Err(_) => break,
                };
                path.probs.extend_from_slice(probs);
                // One uniform draw per step even when greedy, so streams stay aligned.
                let u = rng.uniform_f32();
                if greedy {
                    policy::greedy(probs)
                } else {
                    policy::sample(probs, u)
                }
            }
            Actor::Uniform if n_actions == 0 => break,
            Actor::Uniform => rng.below(n_actions as u64) as usize,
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
    match size {
        BatchSize::Episodes(n) => par::map_indexed(n, run),
        BatchSize::MinSteps(min_steps) => {
            let mut paths: Vec<Path> = Vec::new();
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
                    steps += p.len().max(1);
                    paths.push(p);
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
            rewards: vec![1.0, 1.0],
            probs,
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
