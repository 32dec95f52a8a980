//! Gymnasium's `TimeLimit` and `OrderEnforcing` wrappers around any [`Task`].

use super::environment::{Action, EnvError, Environment, Space, Step, Task};

/// Where an episode is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Phase {
    NotReset,
    Running,
    Over,
}

/// A [`Task`] with a step limit and the reset-before-step order: an [`Environment`].
#[derive(Clone, Copy, Debug)]
pub struct TimeLimit<T> {
    task: T,
    max_episode_steps: u32,
    elapsed: u32,
    phase: Phase,
}

impl<T: Task> TimeLimit<T> {
    /// Wraps `task`, truncating episodes after `max_episode_steps` steps; it must be reset
    /// before the first step.
    pub fn new(task: T, max_episode_steps: u32) -> TimeLimit<T> {
        TimeLimit {
            task,
            max_episode_steps,
            elapsed: 0,
            phase: Phase::NotReset,
        }
    }

    /// The wrapped task (`env.unwrapped`).
    pub fn task(&self) -> &T {
        &self.task
    }

    /// Clears the step counter and opens the episode.
    fn start(&mut self) {
        self.elapsed = 0;
        self.phase = Phase::Running;
    }

    /// Refuses an observation buffer of the wrong length.
    fn check_obs_len(&self, obs_out: &[f32]) -> Result<(), EnvError> {
        let expected = self.task.obs_dim();
        if obs_out.len() == expected {
            Ok(())
        } else {
            Err(EnvError::ObsBufferLen {
                expected,
                got: obs_out.len(),
            })
        }
    }
}

impl<T: Task> Environment for TimeLimit<T> {
    fn obs_dim(&self) -> usize {
        self.task.obs_dim()
    }

    fn action_space(&self) -> Space<'_> {
        self.task.action_space()
    }

    fn max_episode_steps(&self) -> u32 {
        self.max_episode_steps
    }

    fn reset_with(&mut self, sampler: &mut dyn FnMut() -> f64) {
        self.task.reset_with(sampler);
        self.start();
    }

    fn reset_to_state(&mut self, state: &[f64]) -> Result<(), EnvError> {
        self.task.set_state(state)?;
        self.start();
        Ok(())
    }

    fn step(&mut self, action: Action<'_>, obs_out: &mut [f32]) -> Result<Step, EnvError> {
        match self.phase {
            Phase::NotReset => return Err(EnvError::NotReset),
            Phase::Over => return Err(EnvError::EpisodeOver),
            Phase::Running => {}
        }
        self.check_obs_len(obs_out)?;
        self.task.action_space().check(action)?;
        let step = self.task.step(action)?;
        // Count after the step; truncate at the limit whatever `terminated` is.
        self.elapsed = self.elapsed.saturating_add(1);
        let truncated = step.truncated || self.elapsed >= self.max_episode_steps;
        if step.terminated || truncated {
            self.phase = Phase::Over;
        }
        self.task.observe(obs_out);
        Ok(Step { truncated, ..step })
    }

    fn observe(&self, obs_out: &mut [f32]) -> Result<(), EnvError> {
        self.check_obs_len(obs_out)?;
        self.task.observe(obs_out);
        Ok(())
    }

    fn state(&self) -> &[f64] {
        self.task.state()
    }

    fn elapsed_steps(&self) -> u32 {
        self.elapsed
    }

    fn episode_over(&self) -> bool {
        self.phase == Phase::Over
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Counts its steps; terminates on step `end`; action 1 asks the task to truncate.
    #[derive(Clone, Copy, Debug, Default)]
    struct Counter {
        state: [f64; 1],
        end: u32,
    }

    impl Task for Counter {
        fn obs_dim(&self) -> usize {
            1
        }
        fn action_space(&self) -> Space<'_> {
            Space::Discrete(2)
        }
        fn reset_with(&mut self, sampler: &mut dyn FnMut() -> f64) {
            self.state = [sampler()];
        }
        fn step(&mut self, action: Action<'_>) -> Result<Step, EnvError> {
            self.state[0] += 1.0;
            Ok(Step {
                reward: 1.0,
                terminated: self.state[0] >= f64::from(self.end),
                truncated: action == Action::Discrete(1),
            })
        }
        fn observe(&self, obs_out: &mut [f32]) {
            obs_out
                .iter_mut()
                .zip(self.state)
                .for_each(|(o, s)| *o = s as f32);
        }
        fn state(&self) -> &[f64] {
            &self.state
        }
    }

    fn counter(end: u32, limit: u32) -> TimeLimit<Counter> {
        let mut env = TimeLimit::new(Counter { state: [0.0], end }, limit);
        env.reset_with(&mut || 0.0);
        env
    }

    #[test]
    fn truncates_at_the_limit_even_when_terminated() {
        let mut env = counter(3, 3);
        let mut obs = [0.0];
        for t in 1..=3 {
            let s = env.step(Action::Discrete(0), &mut obs).unwrap();
            assert_eq!((s.terminated, s.truncated), (t == 3, t == 3));
            assert_eq!(obs, [t as f32]);
        }
        assert!(env.episode_over());
    }

    #[test]
    fn terminates_before_the_limit_without_truncating() {
        let mut env = counter(2, 10);
        let mut obs = [0.0];
        assert!(!env.step(Action::Discrete(0), &mut obs).unwrap().done());
        let s = env.step(Action::Discrete(0), &mut obs).unwrap();
        assert!(s.terminated && !s.truncated);
        assert_eq!(
            env.step(Action::Discrete(0), &mut obs),
            Err(EnvError::EpisodeOver)
        );
    }

    #[test]
    fn a_task_can_truncate_itself() {
        let mut env = counter(10, 10);
        let s = env.step(Action::Discrete(1), &mut [0.0]).unwrap();
        assert!(s.truncated && !s.terminated && env.episode_over());
    }

    #[test]
    fn refused_steps_change_nothing() {
        let mut env = counter(10, 10);
        let bad = [
            (
                Action::Discrete(2),
                1,
                EnvError::BadAction {
                    action: 2,
                    n_actions: 2,
                },
            ),
            (Action::Continuous(&[0.0]), 1, EnvError::ActionKind),
            (
                Action::Discrete(0),
                2,
                EnvError::ObsBufferLen {
                    expected: 1,
                    got: 2,
                },
            ),
        ];
        for (action, len, want) in bad {
            let mut obs = [0.0; 2];
            assert_eq!(env.step(action, &mut obs[..len]), Err(want));
            assert_eq!(env.state(), &[0.0]);
            assert_eq!(env.elapsed_steps(), 0);
        }
    }

    #[test]
    fn a_task_without_state_refuses_reset_to_state() {
        let mut env = TimeLimit::new(Counter::default(), 5);
        // Counter keeps the default `set_state`.
        assert_eq!(env.reset_to_state(&[1.0]), Err(EnvError::NoState));
        assert_eq!(
            env.step(Action::Discrete(0), &mut [0.0]),
            Err(EnvError::NotReset)
        );
    }

    #[test]
    fn works_as_a_trait_object() {
        let mut env = counter(10, 4);
        let dyn_env: &mut dyn Environment = &mut env;
        let mut n = 0;
        while !dyn_env.episode_over() {
            dyn_env.step(Action::Discrete(0), &mut [0.0]).unwrap();
            n += 1;
        }
        assert_eq!(n, 4);
        assert_eq!(dyn_env.max_episode_steps(), 4);
    }
}
