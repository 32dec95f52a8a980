//! MountainCar-v0 dynamics, bit-identical to Gymnasium's `MountainCarEnv`.
//!
//! All arithmetic is float64 in Gymnasium's order of operations; the observation is the
//! float32 rounding of the state. The 200-step limit lives in [`super::Env`], not here.
//!
//! The cosine is a choice ([`Trig`]): Gymnasium's is the platform's (glibc here), and the
//! `libm` crate's differs from glibc's by one ulp on about 3% of inputs in this range.
//! Unlike CartPole, where such differences are absorbed, here they reach the velocity, so
//! with [`Trig::LIBM`] three of the five reference files part from Gymnasium after 37 to
//! 176 steps, by one ulp of velocity; with the platform's cosine they match to the end.

use super::Trig;

/// Left edge of the track; the car stops dead against it (`min_position`).
pub const MIN_POSITION: f64 = -1.2;
/// Right edge of the track (`max_position`).
pub const MAX_POSITION: f64 = 0.6;
/// Speed limit in both directions (`max_speed`).
pub const MAX_SPEED: f64 = 0.07;
/// Position at or beyond which the episode terminates (`goal_position`).
pub const GOAL_POSITION: f64 = 0.5;
/// Minimum velocity at the goal for termination (`goal_velocity`).
pub const GOAL_VELOCITY: f64 = 0.0;
/// Acceleration per unit of action (`force`).
pub const FORCE: f64 = 0.001;
/// Gravity along the slope (`gravity`).
pub const GRAVITY: f64 = 0.0025;
/// Reward of every step.
pub const REWARD: f64 = -1.0;
/// Lower bound of the reset position (`uniform(-0.6, -0.4)`).
pub const RESET_LOW: f64 = -0.6;
/// Upper bound of the reset position.
pub const RESET_HIGH: f64 = -0.4;
/// Length of the state and observation: `[position, velocity]`.
pub const OBS_DIM: usize = 2;
/// Number of actions: 0 accelerates left, 1 coasts, 2 accelerates right.
pub const N_ACTIONS: usize = 3;

/// numpy's `clip` for scalars: NaN passes through, unlike `f64::clamp`'s panic or `max`/`min`.
fn clip(v: f64, lo: f64, hi: f64) -> f64 {
    if v < lo {
        lo
    } else if v > hi {
        hi
    } else {
        v
    }
}

/// The physical constants of a MountainCar: [`Params::GYMNASIUM`] is `MountainCarEnv`'s,
/// other values make a variant (see [`super::variant`]) with the same formulas.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Params {
    /// Acceleration per unit of action.
    pub force: f64,
    /// Gravity along the slope.
    pub gravity: f64,
}

impl Params {
    /// Gymnasium's constants, exactly the module's.
    pub const GYMNASIUM: Params = Params {
        force: FORCE,
        gravity: GRAVITY,
    };
}

/// The MountainCar state `[position, velocity]` in float64.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct MountainCar {
    /// `[position, velocity]`, exactly Gymnasium's `env.unwrapped.state`.
    pub state: [f64; OBS_DIM],
}

impl MountainCar {
    /// A MountainCar at the given state.
    pub fn new(state: [f64; OBS_DIM]) -> MountainCar {
        MountainCar { state }
    }

    /// Gymnasium's reset draw: position `uniform(-0.6, -0.4)` from one double `d` in
    /// [0, 1) given by `sampler`, velocity 0.
    pub fn reset_with(sampler: &mut (impl FnMut() -> f64 + ?Sized)) -> MountainCar {
        let position = RESET_LOW + (RESET_HIGH - RESET_LOW) * sampler();
        MountainCar {
            state: [position, 0.0],
        }
    }

    /// Advances one step with `push` in {-1, 0, +1} (Gymnasium's `action - 1`).
    /// Returns `terminated`.
    pub fn step(&mut self, push: Push) -> bool {
        self.step_with(push, Trig::LIBM)
    }

    /// [`MountainCar::step`] with the given cosine.
    pub fn step_with(&mut self, push: Push, trig: Trig) -> bool {
        self.step_params(push, trig, &Params::GYMNASIUM)
    }

    /// [`MountainCar::step_with`] with the given constants (Gymnasium's formulas).
    pub fn step_params(&mut self, push: Push, trig: Trig, p: &Params) -> bool {
        let [mut position, mut velocity] = self.state;
        let accel = match push {
            Push::Left => -1.0,
            Push::None => 0.0,
            Push::Right => 1.0,
        };
        // As Python's `velocity += expr`: the whole right-hand side is summed first.
        velocity += accel * p.force + (trig.cos)(3.0 * position) * (-p.gravity);
        velocity = clip(velocity, -MAX_SPEED, MAX_SPEED);
        position += velocity;
        position = clip(position, MIN_POSITION, MAX_POSITION);
        if position == MIN_POSITION && velocity < 0.0 {
            velocity = 0.0;
        }
        self.state = [position, velocity];
        self.is_terminal()
    }

    /// Gymnasium's termination test: at the goal and not rolling back.
    pub fn is_terminal(&self) -> bool {
        let [position, velocity] = self.state;
        position >= GOAL_POSITION && velocity >= GOAL_VELOCITY
    }

    /// The observation: each state value rounded to the nearest float32, as numpy does.
    pub fn observe(&self) -> [f32; OBS_DIM] {
        self.state.map(|v| v as f32)
    }
}

/// A MountainCar action, by its Gymnasium index.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Push {
    /// Action 0: accelerate to the left.
    Left,
    /// Action 1: no acceleration.
    None,
    /// Action 2: accelerate to the right.
    Right,
}

impl Push {
    /// The action with Gymnasium index `action`, if it is 0, 1 or 2.
    pub fn from_index(action: usize) -> Option<Push> {
        match action {
            0 => Some(Push::Left),
            1 => Some(Push::None),
            2 => Some(Push::Right),
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn constants_match_gymnasium_bits() {
        // Hex values from `fixtures/reference/gymnasium/meta.json`.
        assert_eq!(MIN_POSITION.to_bits(), 0xbff3_3333_3333_3333);
        assert_eq!(MAX_POSITION.to_bits(), 0x3fe3_3333_3333_3333);
        assert_eq!(MAX_SPEED.to_bits(), 0x3fb1_eb85_1eb8_51ec);
        assert_eq!(GOAL_POSITION.to_bits(), 0x3fe0_0000_0000_0000);
        assert_eq!(GOAL_VELOCITY.to_bits(), 0);
        assert_eq!(FORCE.to_bits(), 0x3f50_624d_d2f1_a9fc);
        assert_eq!(GRAVITY.to_bits(), 0x3f64_7ae1_47ae_147b);
    }

    #[test]
    fn left_wall_stops_the_car() {
        let mut mc = MountainCar::new([-1.19, -0.07]);
        assert!(!mc.step(Push::Left));
        assert_eq!(mc.state[0].to_bits(), MIN_POSITION.to_bits());
        assert_eq!(mc.state[1].to_bits(), 0.0f64.to_bits());
    }

    #[test]
    fn speed_is_clipped_and_goal_terminates() {
        let mut mc = MountainCar::new([0.49, 0.07]);
        assert!(mc.step(Push::Right));
        assert_eq!(mc.state[1], MAX_SPEED);
    }

    #[test]
    fn nan_state_is_total_and_not_terminal() {
        let mut mc = MountainCar::new([f64::NAN, 0.0]);
        assert!(!mc.step(Push::None));
        assert!(mc.state.iter().all(|v| v.is_nan()));
    }

    #[test]
    fn from_index_rejects_out_of_range() {
        assert_eq!(Push::from_index(3), None);
        assert_eq!(Push::from_index(usize::MAX), None);
    }
}
