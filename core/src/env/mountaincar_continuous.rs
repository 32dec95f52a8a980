//! MountainCarContinuous-v0 dynamics, bit-identical to Gymnasium 1.4's
//! `Continuous_MountainCarEnv` (NumPy 2).
//!
//! The dtypes change along an episode, and they decide the bits: the reset state is float64
//! (`np.array([uniform(-0.6, -0.4), 0])`), and every step stores the state as float32
//! (`np.array([position, velocity], dtype=np.float32)`). Under NumPy 2's promotion rules
//! (NEP 50) a Python float meeting a float32 scalar is rounded to float32 first, in
//! arithmetic and in comparisons alike, so a step from a float32 state is float32
//! arithmetic against float32-rounded constants, and a step from the float64 reset state is
//! float64 arithmetic. The force is `min(max(a, -1.0), 1.0)`: the float32 action itself
//! inside the bounds, the Python float bound (float64) when clipped, which changes how the
//! velocity increment rounds (see [`MountainCarContinuous::step_action`]).
//!
//! The cosine and the reward's `math.pow(a, 2)` are a choice ([`Trig`]): Gymnasium's are
//! glibc's. With them every reference file replays bit for bit; with [`Trig::LIBM`] a file
//! parts from Gymnasium at the first step where one of those values differs
//! (`core/tests/classic_control_replay.rs` proves where and why).

use super::environment::{Action, EnvError, Space, Step, Task};
use super::{TimeLimit, Trig};

/// Lower action bound (`min_action`).
pub const MIN_ACTION: f64 = -1.0;
/// Upper action bound (`max_action`); the action space is `Box(-1, 1, (1,))`.
pub const MAX_ACTION: f64 = 1.0;
/// Left edge of the track (`min_position`).
pub const MIN_POSITION: f64 = -1.2;
/// Right edge of the track (`max_position`).
pub const MAX_POSITION: f64 = 0.6;
/// Speed limit in both directions (`max_speed`).
pub const MAX_SPEED: f64 = 0.07;
/// Position at or beyond which the episode terminates (`goal_position`; 0.5 in
/// MountainCar-v0, 0.45 here).
pub const GOAL_POSITION: f64 = 0.45;
/// Minimum velocity at the goal for termination (`goal_velocity`).
pub const GOAL_VELOCITY: f64 = 0.0;
/// Acceleration per unit of force (`power`).
pub const POWER: f64 = 0.0015;
/// Gravity along the slope (the literal `0.0025` of `step`).
pub const GRAVITY: f64 = 0.0025;
/// Reward added on the step that reaches the goal.
pub const GOAL_REWARD: f64 = 100.0;
/// Weight of the squared action in the reward's cost.
pub const ACTION_COST: f64 = 0.1;
/// Lower bound of the reset position (`uniform(-0.6, -0.4)`).
pub const RESET_LOW: f64 = -0.6;
/// Upper bound of the reset position.
pub const RESET_HIGH: f64 = -0.4;
/// Length of the state and observation: `[position, velocity]`.
pub const OBS_DIM: usize = 2;
/// Length of the action (one force).
pub const ACTION_DIM: usize = 1;
/// MountainCarContinuous-v0's registered `max_episode_steps`.
pub const MAX_EPISODE_STEPS: u32 = 999;
/// MountainCarContinuous-v0's registered `reward_threshold`.
pub const REWARD_THRESHOLD: f64 = 90.0;

/// Lower bounds of the action space.
pub const ACTION_LOW: [f32; ACTION_DIM] = [MIN_ACTION as f32];
/// Upper bounds of the action space.
pub const ACTION_HIGH: [f32; ACTION_DIM] = [MAX_ACTION as f32];

/// The NumPy dtype of the stored state, which decides the next step's arithmetic.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum StateDtype {
    /// The reset state (`np.array([uniform(...), 0])`): the next step is float64.
    #[default]
    Float64,
    /// Any stepped state: the next step is float32 arithmetic.
    Float32,
}

/// The force of Python's `min(max(a, -1.0), 1.0)`: the float32 action, or a float64 bound.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Force {
    /// Inside the bounds (or NaN, which both comparisons let through): still float32.
    Float32(f32),
    /// Clipped: the Python float bound.
    Bound(f64),
}

impl Force {
    /// Python's `max` keeps its first argument unless a later one is greater; `min` the
    /// same with "less" (NumPy compares the float32 action with the bound in float32).
    fn of(action: f32) -> Force {
        if (MIN_ACTION as f32) > action {
            Force::Bound(MIN_ACTION)
        } else if (MAX_ACTION as f32) < action {
            Force::Bound(MAX_ACTION)
        } else {
            Force::Float32(action)
        }
    }
}

/// The MountainCarContinuous state in float64 (a float32 state widened exactly), its dtype
/// and the trigonometry.
#[derive(Clone, Copy, Debug, Default)]
pub struct MountainCarContinuous {
    /// `[position, velocity]`, exactly Gymnasium's `env.unwrapped.state` (widened).
    pub state: [f64; OBS_DIM],
    /// The dtype Gymnasium holds the state in.
    pub dtype: StateDtype,
    /// The cosine of the dynamics and the power of the reward.
    pub trig: Trig,
}

impl MountainCarContinuous {
    /// A car at a float64 state (as Gymnasium's reset leaves it), with `trig`.
    pub fn new(state: [f64; OBS_DIM], trig: Trig) -> MountainCarContinuous {
        MountainCarContinuous {
            state,
            dtype: StateDtype::Float64,
            trig,
        }
    }

    /// A car at a float32 state (as Gymnasium's `step` leaves it), with `trig`.
    pub fn from_float32(state: [f32; OBS_DIM], trig: Trig) -> MountainCarContinuous {
        MountainCarContinuous {
            state: state.map(f64::from),
            dtype: StateDtype::Float32,
            trig,
        }
    }

    /// `gymnasium.make("MountainCarContinuous-v0")`: the 999-step limit around a car with
    /// `trig`.
    pub fn v0(trig: Trig) -> TimeLimit<MountainCarContinuous> {
        TimeLimit::new(
            MountainCarContinuous::new([0.0; OBS_DIM], trig),
            MAX_EPISODE_STEPS,
        )
    }

    /// One step with the float32 action `a` (clipped here, as Gymnasium does). Returns the
    /// reward (`100` at the goal, minus `pow(a, 2) * 0.1` of the *unclipped* action, in
    /// float64) and `terminated`. The state is float32 afterwards.
    ///
    /// ```text
    /// velocity += force * power - 0.0025 * cos(3 * position);  clip to +-0.07
    /// position += velocity;  clip to [-1.2, 0.6];  velocity = 0 at the left wall if < 0
    /// ```
    ///
    /// From a float32 state: `3 * position` is float32, the cosine float64, and the
    /// increment is float32 arithmetic with a float32 force, or float64 rounded to float32
    /// once (before the float32 addition) with a clipped force; the clips and the goal test
    /// compare against the float32-rounded constants. From the float64 reset state every
    /// operation is float64 (a float32 increment widened). NaN passes through, never
    /// terminates and never panics.
    pub fn step_action(&mut self, a: f32) -> (f64, bool) {
        let force = Force::of(a);
        let terminated = match self.dtype {
            StateDtype::Float64 => self.step_float64(force),
            StateDtype::Float32 => self.step_float32(force),
        };
        self.dtype = StateDtype::Float32;
        let base = if terminated { GOAL_REWARD } else { 0.0 };
        let reward = base - (self.trig.pow)(f64::from(a), 2.0) * ACTION_COST;
        (reward, terminated)
    }

    /// `force * power - 0.0025 * cos(3 * position)` with the cosine's argument `x3`: float32
    /// arithmetic for a float32 force (NEP 50), float64 for a clipped one.
    fn increment(&self, force: Force, x3: f64) -> Increment {
        let gravity = GRAVITY * (self.trig.cos)(x3);
        match force {
            Force::Float32(f) => Increment::Float32(f * POWER as f32 - gravity as f32),
            Force::Bound(f) => Increment::Float64(f * POWER - gravity),
        }
    }

    /// The step from the float64 reset state: float64 throughout. Returns `terminated`.
    fn step_float64(&mut self, force: Force) -> bool {
        let [mut position, mut velocity] = self.state;
        velocity += match self.increment(force, 3.0 * position) {
            Increment::Float32(e) => f64::from(e),
            Increment::Float64(e) => e,
        };
        // Gymnasium's two `if`s each; `clamp` is the same for these (non-NaN) bounds and
        // lets a NaN through, as they do.
        velocity = velocity.clamp(-MAX_SPEED, MAX_SPEED);
        position += velocity;
        position = position.clamp(MIN_POSITION, MAX_POSITION);
        if position == MIN_POSITION && velocity < 0.0 {
            velocity = 0.0;
        }
        let terminated = position >= GOAL_POSITION && velocity >= GOAL_VELOCITY;
        self.state = [position, velocity].map(|v| f64::from(v as f32));
        terminated
    }

    /// The step from a float32 state: float32 arithmetic, constants rounded to float32
    /// (a clipped Python-float value becomes that rounding once stored or added).
    fn step_float32(&mut self, force: Force) -> bool {
        let [mut position, mut velocity] = self.state.map(|v| v as f32);
        let x3 = 3.0f32 * position;
        velocity += match self.increment(force, f64::from(x3)) {
            Increment::Float32(e) => e,
            Increment::Float64(e) => e as f32,
        };
        let (max_speed, min_pos, max_pos) =
            (MAX_SPEED as f32, MIN_POSITION as f32, MAX_POSITION as f32);
        velocity = velocity.clamp(-max_speed, max_speed);
        position += velocity;
        position = position.clamp(min_pos, max_pos);
        if position == min_pos && velocity < 0.0 {
            velocity = 0.0;
        }
        let terminated = position >= GOAL_POSITION as f32 && velocity >= GOAL_VELOCITY as f32;
        self.state = [position, velocity].map(f64::from);
        terminated
    }
}

/// The velocity increment in the dtype Python computed it in.
#[derive(Clone, Copy, Debug)]
enum Increment {
    Float32(f32),
    Float64(f64),
}

impl Task for MountainCarContinuous {
    fn obs_dim(&self) -> usize {
        OBS_DIM
    }

    fn action_space(&self) -> Space<'_> {
        Space::Box {
            low: &ACTION_LOW,
            high: &ACTION_HIGH,
        }
    }

    /// Gymnasium's reset draw: position `uniform(-0.6, -0.4)` from one double, velocity 0;
    /// the state is float64.
    fn reset_with(&mut self, sampler: &mut dyn FnMut() -> f64) {
        let position = RESET_LOW + (RESET_HIGH - RESET_LOW) * sampler();
        self.state = [position, 0.0];
        self.dtype = StateDtype::Float64;
    }

    fn step(&mut self, action: Action<'_>) -> Result<Step, EnvError> {
        let a = match action {
            Action::Continuous(&[a]) => a,
            Action::Continuous(v) => {
                return Err(EnvError::ActionLen {
                    expected: ACTION_DIM,
                    got: v.len(),
                });
            }
            Action::Discrete(_) => return Err(EnvError::ActionKind),
        };
        let (reward, terminated) = self.step_action(a);
        Ok(Step {
            reward,
            terminated,
            truncated: false,
        })
    }

    /// The state rounded to float32 (exact once it is float32).
    fn observe(&self, obs_out: &mut [f32]) {
        obs_out
            .iter_mut()
            .zip(self.state)
            .for_each(|(o, s)| *o = s as f32);
    }

    fn state(&self) -> &[f64] {
        &self.state
    }

    /// Sets a float64 state, as Gymnasium's reset leaves it (for a stepped, float32 state
    /// use [`MountainCarContinuous::from_float32`]).
    fn set_state(&mut self, state: &[f64]) -> Result<(), EnvError> {
        self.state = state.try_into().map_err(|_| EnvError::StateLen {
            expected: OBS_DIM,
            got: state.len(),
        })?;
        self.dtype = StateDtype::Float64;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::env::Environment;

    #[test]
    fn constants_match_gymnasium_bits() {
        // Hex values from `fixtures/reference/classic-control/meta.json`.
        assert_eq!(MIN_POSITION.to_bits(), 0xbff3_3333_3333_3333);
        assert_eq!(MAX_POSITION.to_bits(), 0x3fe3_3333_3333_3333);
        assert_eq!(MAX_SPEED.to_bits(), 0x3fb1_eb85_1eb8_51ec);
        assert_eq!(GOAL_POSITION.to_bits(), 0x3fdc_cccc_cccc_cccd);
        assert_eq!(POWER.to_bits(), 0x3f58_9374_bc6a_7efa);
        assert_eq!(MIN_ACTION.to_bits(), 0xbff0_0000_0000_0000);
        assert_eq!(MAX_ACTION.to_bits(), 0x3ff0_0000_0000_0000);
    }

    #[test]
    fn force_is_the_action_inside_the_bounds_and_the_bound_outside() {
        assert_eq!(Force::of(0.25), Force::Float32(0.25));
        assert_eq!(Force::of(1.0), Force::Float32(1.0));
        assert_eq!(Force::of(1.5), Force::Bound(1.0));
        assert_eq!(Force::of(-7.0), Force::Bound(-1.0));
        assert!(matches!(Force::of(f32::NAN), Force::Float32(f) if f.is_nan()));
    }

    #[test]
    fn goal_is_tested_in_float32_after_the_first_step() {
        // f32(0.45) < 0.45: a float32 position equal to it has reached the goal, as NumPy 2
        // compares a float32 with a Python float in float32.
        let goal = GOAL_POSITION as f32;
        assert!(f64::from(goal) < GOAL_POSITION);
        let max_speed = MAX_SPEED as f32;
        // A start one speed-limited step before the goal (searched over a few ulps).
        let start = (-8i32..=8)
            .map(|k| f32::from_bits(((goal - max_speed).to_bits() as i32 + k) as u32))
            .find(|&p| p + max_speed == goal)
            .expect("a float32 start that lands on f32(0.45)");
        let mut car = MountainCarContinuous::from_float32([start, max_speed], Trig::LIBM);
        let (reward, terminated) = car.step_action(1.0);
        assert_eq!(car.state, [f64::from(goal), f64::from(max_speed)]);
        assert!(terminated);
        assert_eq!(reward, 100.0 - 0.1);
    }

    #[test]
    fn left_wall_stops_the_car_in_both_dtypes() {
        for dtype in [StateDtype::Float64, StateDtype::Float32] {
            let mut car = MountainCarContinuous::new([-1.19, -0.07], Trig::LIBM);
            car.dtype = dtype;
            let (reward, terminated) = car.step_action(-1.0);
            assert!(!terminated);
            assert_eq!(reward, -0.1);
            assert_eq!(car.state[0], f64::from(MIN_POSITION as f32));
            assert_eq!(car.state[1].to_bits(), 0.0f64.to_bits());
            assert_eq!(car.dtype, StateDtype::Float32);
        }
    }

    #[test]
    fn reward_costs_the_unclipped_action_and_pays_the_goal() {
        let mut car = MountainCarContinuous::new([0.44, 0.05], Trig::LIBM);
        let (reward, terminated) = car.step_action(2.0);
        assert!(terminated);
        assert_eq!(reward, 100.0 - 4.0 * 0.1);
        let mut car = MountainCarContinuous::new([-0.5, 0.0], Trig::LIBM);
        let (reward, _) = car.step_action(0.0);
        assert_eq!(reward.to_bits(), 0.0f64.to_bits());
    }

    #[test]
    fn nan_is_total_and_not_terminal() {
        let mut car = MountainCarContinuous::new([-0.5, 0.0], Trig::LIBM);
        let (reward, terminated) = car.step_action(f32::NAN);
        assert!(reward.is_nan() && !terminated);
        assert!(car.state.iter().all(|v| v.is_nan()));
        let (_, terminated) = car.step_action(0.5);
        assert!(!terminated);
    }

    #[test]
    fn bad_actions_are_refused_and_time_limit_is_999() {
        let mut env = MountainCarContinuous::v0(Trig::LIBM);
        env.reset_seeded(0);
        let before = env.state().to_vec();
        let mut obs = [0.0; OBS_DIM];
        assert_eq!(
            env.step(Action::Continuous(&[]), &mut obs),
            Err(EnvError::ActionLen {
                expected: 1,
                got: 0
            })
        );
        assert_eq!(
            env.step(Action::Discrete(1), &mut obs),
            Err(EnvError::ActionKind)
        );
        assert_eq!(env.state(), &before[..]);
        assert_eq!(env.max_episode_steps(), 999);
        let mut steps = 0;
        while !env.episode_over() {
            env.step(Action::Continuous(&[0.0]), &mut obs).unwrap();
            steps += 1;
        }
        assert_eq!(steps, 999);
    }
}
