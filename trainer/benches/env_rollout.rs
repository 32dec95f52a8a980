//! Per-step rollout speed of CartPole-v0 and MountainCar-v0 before and after the generic
//! environment path (issue 12): `cargo bench -p gairl-trainer --bench env_rollout`.
//!
//! With a uniform actor (the environment's own cost shows) and with the paper's 100-100
//! policy (what training pays), on one thread, it times in the same run:
//!
//! * `before`: the pre-trait code path, copied here from commit 90c763e^: the concrete
//!   `Env` (an enum over `CartPole` and `MountainCar` with its own `TimeLimit` counter,
//!   `step(usize)`), the episode loop over it with a stack observation buffer, and the
//!   batch's wave loop;
//! * `registered`: [`rollout::collect_in`] on the registered [`EnvSource`], what every run
//!   now calls (the episode loop over `&mut dyn Environment`);
//! * `user-checked`: the same dynamics as a user environment (`Env::new(id)` from a `fn`),
//!   so every step is checked as a user's is.
//!
//! The three paths must collect the very same batch (checked before timing). Each
//! repetition times one batch of each path back to back, in rotating order, so that a
//! loaded machine slows all three alike; the reported ratio is the median over repetitions
//! of that repetition's path over its `before`, with the range of the middle half, and the
//! ns/step are each path's median batch. Timing is wall time: on a loaded machine the
//! scheduler's pauses land in it, so run it on a quiet one.

use gairl_core::env::{EnvId, Environment, Trig};
use gairl_core::policy::PolicyShape;
use gairl_trainer::data::rollout::{self, Actor, BatchSize, Path};
use gairl_trainer::env_source::{EnvSource, UserEnv};
use gairl_trainer::grad::init;
use gairl_trainer::par;
use gairl_trainer::rng::{Purpose, Streams};
use std::hint::black_box;
use std::time::Instant;

/// Steps per timed batch.
const STEPS: usize = 20_000;
/// Timed repetitions (each one batch of every path).
const REPS: usize = 41;

/// The pre-trait environment and episode loop (commit 90c763e^), kept as the "before".
mod before {
    use super::{Actor, Path, Trig};
    use gairl_core::env::{CartPole, EnvId, MountainCar, Push, Step, cartpole, mountaincar};
    use gairl_core::policy;
    use gairl_trainer::rng::Rng32;

    #[derive(Clone, Copy, PartialEq, Eq)]
    enum Phase {
        NotReset,
        Running,
        Over,
    }

    #[derive(Clone, Copy)]
    enum Dynamics {
        CartPole(CartPole),
        MountainCar(MountainCar),
    }

    /// `gairl_core::env::Env` before the `Environment` trait: dynamics, `TimeLimit` and
    /// the reset-before-step order in one concrete type.
    pub struct OldEnv {
        id: EnvId,
        dynamics: Dynamics,
        elapsed: u32,
        phase: Phase,
        trig: Trig,
    }

    impl OldEnv {
        pub fn new(id: EnvId) -> OldEnv {
            let dynamics = match id {
                EnvId::MountainCarV0 => Dynamics::MountainCar(MountainCar::default()),
                _ => Dynamics::CartPole(CartPole::default()),
            };
            OldEnv {
                id,
                dynamics,
                elapsed: 0,
                phase: Phase::NotReset,
                trig: Trig::LIBM,
            }
        }

        pub fn reset_with(&mut self, sampler: &mut impl FnMut() -> f64) {
            self.dynamics = match self.dynamics {
                Dynamics::CartPole(_) => Dynamics::CartPole(CartPole::reset_with(sampler)),
                Dynamics::MountainCar(_) => Dynamics::MountainCar(MountainCar::reset_with(sampler)),
            };
            self.elapsed = 0;
            self.phase = Phase::Running;
        }

        pub fn step(&mut self, action: usize, obs_out: &mut [f32]) -> Result<Step, ()> {
            if self.phase != Phase::Running || obs_out.len() != self.id.obs_dim() {
                return Err(());
            }
            let (reward, terminated) = match &mut self.dynamics {
                Dynamics::CartPole(cp) => {
                    let push_right = match action {
                        0 => false,
                        1 => true,
                        _ => return Err(()),
                    };
                    (cartpole::REWARD, cp.step_with(push_right, self.trig))
                }
                Dynamics::MountainCar(mc) => {
                    let push = Push::from_index(action).ok_or(())?;
                    (mountaincar::REWARD, mc.step_with(push, self.trig))
                }
            };
            self.elapsed = self.elapsed.saturating_add(1);
            let truncated = self.elapsed >= self.id.max_episode_steps();
            if terminated || truncated {
                self.phase = Phase::Over;
            }
            self.observe(obs_out)?;
            Ok(Step {
                reward,
                terminated,
                truncated,
            })
        }

        pub fn observe(&self, obs_out: &mut [f32]) -> Result<(), ()> {
            if obs_out.len() != self.id.obs_dim() {
                return Err(());
            }
            let state: &[f64] = match &self.dynamics {
                Dynamics::CartPole(cp) => &cp.state,
                Dynamics::MountainCar(mc) => &mc.state,
            };
            for (o, &s) in obs_out.iter_mut().zip(state) {
                *o = s as f32;
            }
            Ok(())
        }
    }

    /// `rollout::run_episode` before the trait, verbatim but for the type's name.
    pub fn run_episode(env_id: EnvId, actor: Actor<'_>, rng: &mut Rng32) -> Path {
        let mut env = OldEnv::new(env_id);
        env.reset_with(&mut || rng.uniform_f64());
        let d = env_id.obs_dim();
        let n_actions = env_id.n_actions();
        let cap = env_id.max_episode_steps() as usize;
        let mut obs = Vec::with_capacity((cap + 1) * d);
        let mut current = [0.0f32; gairl_core::env::MAX_OBS];
        let current = &mut current[..d];
        let _ = env.observe(current);
        obs.extend_from_slice(current);
        let mut path = Path {
            obs: Vec::new(),
            actions: Vec::with_capacity(cap),
            rewards: Vec::with_capacity(cap),
            probs: Vec::new(),
            heads: Vec::new(),
            continuous: Vec::new(),
            terminated: false,
        };
        let mut scratch = match actor {
            Actor::Policy { shape, .. } => vec![0.0; shape.scratch_len()],
            // The pre-trait code had no Gaussian head and no input normalisation; the bench
            // times plain discrete policies only.
            Actor::Uniform
            | Actor::Gaussian { .. }
            | Actor::NormalisedPolicy { .. }
            | Actor::Options { .. } => Vec::new(),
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
                    let u = rng.uniform_f32();
                    if greedy {
                        policy::greedy(probs)
                    } else {
                        policy::sample(probs, u)
                    }
                }
                Actor::Uniform => rng.below(n_actions as u64) as usize,
                Actor::Gaussian { .. } | Actor::NormalisedPolicy { .. } | Actor::Options { .. } => {
                    break;
                }
            };
            let Ok(step) = env.step(action, current) else {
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
}

/// The batch of `rollout::collect` (its `MinSteps` wave loop) over the old episode loop.
fn before(id: EnvId, actor: Actor<'_>, streams: &Streams, iteration: u64) -> Vec<Path> {
    let run = |k: usize| {
        before::run_episode(
            id,
            actor,
            &mut streams.get(Purpose::Rollout, iteration, k as u64),
        )
    };
    let mut paths: Vec<Path> = Vec::new();
    let mut steps = 0;
    let threads = rayon::current_num_threads();
    while steps < STEPS {
        let wave = if paths.is_empty() {
            (2 * threads).max(4)
        } else {
            let mean_len = steps.div_ceil(paths.len()).max(1);
            ((STEPS - steps).div_ceil(mean_len) + 2).max(threads)
        };
        let first = paths.len();
        let more = par::map_indexed(wave, |k| run(first + k));
        for p in more {
            if steps >= STEPS {
                break;
            }
            steps += p.len().max(1);
            paths.push(p);
        }
    }
    paths
}

fn user(id: EnvId) -> EnvSource {
    let make: fn() -> Box<dyn Environment> = match id {
        EnvId::MountainCarV0 => || Box::new(gairl_core::env::Env::new(EnvId::MountainCarV0)),
        _ => || Box::new(gairl_core::env::Env::new(EnvId::CartPoleV0)),
    };
    let name = match id {
        EnvId::MountainCarV0 => "user-mountaincar",
        _ => "user-cartpole",
    };
    EnvSource::user(UserEnv {
        name,
        make,
        step_reward_bound: 1.0,
        reward_threshold: None,
    })
    .expect("a registered environment is a valid user environment")
}

/// One batch of path `k` (0 before, 1 registered, 2 user-checked) for repetition `r`.
fn batch(k: usize, id: EnvId, actor: Actor<'_>, streams: &Streams, r: u64) -> Vec<Path> {
    let source = match k {
        0 => return before(id, actor, streams, r),
        1 => EnvSource::from(id),
        _ => user(id),
    };
    let size = BatchSize::MinSteps(STEPS);
    rollout::collect_in(source, actor, streams, Purpose::Rollout, r, size)
        .expect("the registered dynamics never fail a check")
}

/// Nanoseconds per step of one batch (wall time: the thread's CPU time from
/// `/proc/thread-self/schedstat` was tried and is only updated at scheduler ticks, which
/// makes a 1 ms batch read 0).
fn time(f: impl Fn() -> Vec<Path>) -> f64 {
    let t0 = Instant::now();
    let paths = black_box(f());
    let steps: usize = paths.iter().map(Path::len).sum();
    t0.elapsed().as_nanos() as f64 / steps as f64
}

/// The value at fraction `q` of the sorted values (nearest rank).
fn quantile(v: &[f64], q: f64) -> f64 {
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    s[((s.len() - 1) as f64 * q).round() as usize]
}

/// Times the three paths for one environment and actor; prints one line.
fn measure(id: EnvId, actor_name: &str, actor: Actor<'_>, streams: &Streams) {
    // The copy is only a fair "before" if it computes what today's path computes.
    for k in 1..3 {
        assert!(
            batch(0, id, actor, streams, 0) == batch(k, id, actor, streams, 0),
            "path {k} collects another batch than before on {}",
            id.name()
        );
    }
    let mut t = [Vec::new(), Vec::new(), Vec::new()];
    par::with_threads(1, || {
        for r in 0..REPS as u64 {
            for k in (0..3).map(|i| (i + r as usize) % 3) {
                t[k].push(time(|| batch(k, id, actor, streams, r)));
            }
        }
    });
    let ratio = |k: usize| -> Vec<f64> { t[k].iter().zip(&t[0]).map(|(a, b)| a / b).collect() };
    let summary = |k: usize| {
        let r = ratio(k);
        format!(
            "{:.1} ns/step, {:.3}x [{:.3}, {:.3}]",
            quantile(&t[k], 0.5),
            quantile(&r, 0.5),
            quantile(&r, 0.25),
            quantile(&r, 0.75)
        )
    };
    println!(
        "{} {actor_name}: before {:.1} ns/step; registered {}; user-checked {}",
        id.name(),
        quantile(&t[0], 0.5),
        summary(1),
        summary(2)
    );
}

fn main() {
    let streams = Streams::new(1);
    for id in [EnvId::CartPoleV0, EnvId::MountainCarV0] {
        let shape = PolicyShape::paper(id.obs_dim(), id.n_actions());
        let params = init::init_policy(&shape, &mut streams.get(Purpose::Init, 0, 0));
        let policy = Actor::Policy {
            shape: &shape,
            params: &params,
            greedy: false,
        };
        measure(id, "uniform", Actor::Uniform, &streams);
        measure(id, "policy", policy, &streams);
    }
}
