//! Pendulum-v1 dynamics, bit-identical to Gymnasium 1.4's `PendulumEnv` (NumPy 2).
//!
//! The state `[theta, theta_dot]` is float64 throughout, as in Gymnasium. The torque is a
//! float32 action, clipped to `[-2, 2]` in float32 (`np.clip`); under NumPy 2's promotion
//! rules (NEP 50) a Python float times a float32 scalar stays float32, so two terms are
//! float32 products widened where they meet float64 ones (see [`Pendulum::step_torque`]).
//! The observation is `[cos theta, sin theta, theta_dot]` rounded to float32.
//!
//! The sine, cosine and square are a choice ([`Trig`]): Gymnasium's are glibc's `sin`,
//! `cos` and `pow(x, 2)` (NumPy's float64 scalar power calls `pow`, which is not always
//! `x * x`). With the platform's functions every reference file replays bit for bit; with
//! [`Trig::LIBM`] a file parts from Gymnasium at the first step where one of those values
//! differs (`core/tests/classic_control_replay.rs` proves where and why).

use core::f64::consts::PI;

use super::environment::{Action, EnvError, Space, Step, Task};
use super::{TimeLimit, Trig};

/// Speed limit of the pendulum (`max_speed`, a Python int 8).
pub const MAX_SPEED: f64 = 8.0;
/// Torque bound of the action (`max_torque`); the action space is `Box(-2, 2, (1,))`.
pub const MAX_TORQUE: f32 = 2.0;
/// Seconds per step (`dt`).
pub const DT: f64 = 0.05;
/// Gravity (`g`, the default of `gymnasium.make("Pendulum-v1")`).
pub const GRAVITY: f64 = 10.0;
/// Mass (`m`).
pub const MASS: f64 = 1.0;
/// Length (`l`).
pub const LENGTH: f64 = 1.0;
/// Upper bound of the reset angle (`DEFAULT_X = np.pi`); the draw is `uniform(-pi, pi)`.
pub const RESET_ANGLE: f64 = PI;
/// Upper bound of the reset angular velocity (`DEFAULT_Y = 1.0`).
pub const RESET_SPEED: f64 = 1.0;
/// Length of the state `[theta, theta_dot]`.
pub const STATE_DIM: usize = 2;
/// Length of the observation `[cos theta, sin theta, theta_dot]`.
pub const OBS_DIM: usize = 3;
/// Length of the action (one torque).
pub const ACTION_DIM: usize = 1;
/// Pendulum-v1's registered `max_episode_steps`.
pub const MAX_EPISODE_STEPS: u32 = 200;

/// Lower bounds of the action space.
pub const ACTION_LOW: [f32; ACTION_DIM] = [-MAX_TORQUE];
/// Upper bounds of the action space.
pub const ACTION_HIGH: [f32; ACTION_DIM] = [MAX_TORQUE];

/// numpy's `clip`: NaN passes through (no panic, unlike `clamp` with NaN bounds).
fn clip_f64(v: f64, lo: f64, hi: f64) -> f64 {
    if v < lo {
        lo
    } else if v > hi {
        hi
    } else {
        v
    }
}

/// numpy's `clip` of a float32 action by float32 bounds; NaN passes through.
fn clip_f32(v: f32, lo: f32, hi: f32) -> f32 {
    if v < lo {
        lo
    } else if v > hi {
        hi
    } else {
        v
    }
}

/// Gymnasium's `angle_normalize`: `((x + pi) % (2 * pi)) - pi`, with numpy's float
/// remainder (`fmod`, moved into the divisor's sign, `+0` for an exact zero).
pub fn angle_normalize(x: f64) -> f64 {
    let period = 2.0 * PI;
    let mut m = libm::fmod(x + PI, period);
    if m == 0.0 {
        m = 0.0; // numpy's copysign(0, b) with b > 0
    } else if m < 0.0 {
        m += period; // the divisor is positive, so a negative remainder moves up
    }
    m - PI
}

/// The Pendulum state in float64 and the trigonometry its dynamics call.
#[derive(Clone, Copy, Debug, Default)]
pub struct Pendulum {
    /// `[theta, theta_dot]`, exactly Gymnasium's `env.unwrapped.state`.
    pub state: [f64; STATE_DIM],
    /// The sine, cosine and power of the dynamics, the reward and the observation.
    pub trig: Trig,
}

impl Pendulum {
    /// A Pendulum at the given state, with `trig`.
    pub fn new(state: [f64; STATE_DIM], trig: Trig) -> Pendulum {
        Pendulum { state, trig }
    }

    /// `gymnasium.make("Pendulum-v1")`: the 200-step limit around a Pendulum with `trig`.
    pub fn v1(trig: Trig) -> TimeLimit<Pendulum> {
        TimeLimit::new(Pendulum::new([0.0; STATE_DIM], trig), MAX_EPISODE_STEPS)
    }

    /// One step with the float32 torque `action` (clipped to `[-2, 2]` here, as Gymnasium
    /// does). Returns the reward, `-costs`, in float64:
    ///
    /// ```text
    /// u        = clip(action, -2, 2)                                  (float32)
    /// costs    = angle_normalize(th)**2 + 0.1 * thdot**2 + f32(0.001) * (u * u)
    /// newthdot = thdot + (15 * sin(th) + f32(3) * u) * dt,  clipped to +-8
    /// newth    = th + newthdot * dt
    /// ```
    ///
    /// where `**2` is [`Trig::pow`] and the float32 products are widened exactly where they
    /// meet the float64 terms. NumPy's float32 `u**2` is glibc's `powf(u, 2)`; the correctly
    /// rounded `u * u` used here equals it on all 1,000 reference steps (not proven for
    /// every float32). NaN passes through every step without panicking.
    pub fn step_torque(&mut self, action: f32) -> f64 {
        let [th, thdot] = self.state;
        let u = clip_f32(action, -MAX_TORQUE, MAX_TORQUE);
        let sq = |x: f64| (self.trig.pow)(x, 2.0);
        // `0.001 * (u**2)` and `3.0 / (m * l**2) * u` are float32 (NEP 50).
        let torque_cost = 0.001f32 * (u * u);
        let torque_accel = (3.0 / (MASS * (LENGTH * LENGTH))) as f32 * u;
        let costs = sq(angle_normalize(th)) + 0.1 * sq(thdot) + f64::from(torque_cost);
        let gravity_accel = 3.0 * GRAVITY / (2.0 * LENGTH) * (self.trig.sin)(th);
        let newthdot = thdot + (gravity_accel + f64::from(torque_accel)) * DT;
        let newthdot = clip_f64(newthdot, -MAX_SPEED, MAX_SPEED);
        let newth = th + newthdot * DT;
        self.state = [newth, newthdot];
        -costs
    }
}

impl Task for Pendulum {
    fn obs_dim(&self) -> usize {
        OBS_DIM
    }

    fn action_space(&self) -> Space<'_> {
        Space::Box {
            low: &ACTION_LOW,
            high: &ACTION_HIGH,
        }
    }

    /// Gymnasium's reset draw: `uniform([-pi, -1], [pi, 1])`, i.e. `low + (high - low) * d`
    /// per component from two doubles `d` of `sampler`.
    fn reset_with(&mut self, sampler: &mut dyn FnMut() -> f64) {
        let angle = -RESET_ANGLE + (RESET_ANGLE - -RESET_ANGLE) * sampler();
        let speed = -RESET_SPEED + (RESET_SPEED - -RESET_SPEED) * sampler();
        self.state = [angle, speed];
    }

    fn step(&mut self, action: Action<'_>) -> Result<Step, EnvError> {
        let torque = match action {
            Action::Continuous(&[u]) => u,
            Action::Continuous(v) => {
                return Err(EnvError::ActionLen {
                    expected: ACTION_DIM,
                    got: v.len(),
                });
            }
            Action::Discrete(_) => return Err(EnvError::ActionKind),
        };
        Ok(Step {
            reward: self.step_torque(torque),
            terminated: false,
            truncated: false,
        })
    }

    fn observe(&self, obs_out: &mut [f32]) {
        let [th, thdot] = self.state;
        let obs = [(self.trig.cos)(th), (self.trig.sin)(th), thdot];
        obs_out.iter_mut().zip(obs).for_each(|(o, v)| *o = v as f32);
    }

    fn state(&self) -> &[f64] {
        &self.state
    }

    fn set_state(&mut self, state: &[f64]) -> Result<(), EnvError> {
        self.state = state.try_into().map_err(|_| EnvError::StateLen {
            expected: STATE_DIM,
            got: state.len(),
        })?;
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
        assert_eq!(DT.to_bits(), 0x3fa9_9999_9999_999a);
        assert_eq!(f64::from(MAX_TORQUE).to_bits(), 0x4000_0000_0000_0000);
        assert_eq!(GRAVITY.to_bits(), 0x4024_0000_0000_0000);
        assert_eq!(
            (MASS.to_bits(), LENGTH.to_bits()),
            (1f64.to_bits(), 1f64.to_bits())
        );
    }

    #[test]
    fn angle_normalize_is_numpys_remainder() {
        assert_eq!(angle_normalize(0.0), 0.0);
        assert_eq!(angle_normalize(PI), -PI);
        assert_eq!(angle_normalize(-PI), -PI);
        assert!((angle_normalize(3.0 * PI / 2.0) + PI / 2.0).abs() < 1e-15);
        assert!((angle_normalize(-3.0 * PI / 2.0) - PI / 2.0).abs() < 1e-15);
        assert!(angle_normalize(f64::NAN).is_nan());
        assert!(angle_normalize(f64::INFINITY).is_nan());
    }

    #[test]
    fn hanging_still_costs_pi_squared_and_torque_is_clipped() {
        let mut p = Pendulum::new([PI, 0.0], Trig::LIBM);
        // angle_normalize(pi) = -pi; torque 5 clips to 2, cost 0.001 * 4 in float32.
        let r = p.step_torque(5.0);
        assert_eq!(r, -(PI * PI + 0.0 + f64::from(0.001f32 * 4.0f32)));
        let mut q = Pendulum::new([PI, 0.0], Trig::LIBM);
        assert_eq!(q.step_torque(2.0), r);
        assert_eq!(p.state.map(f64::to_bits), q.state.map(f64::to_bits));
    }

    #[test]
    fn speed_is_clipped_and_nan_is_total() {
        let mut p = Pendulum::new([PI / 2.0, 7.99], Trig::LIBM);
        p.step_torque(2.0);
        assert_eq!(p.state[1], MAX_SPEED);
        let mut p = Pendulum::new([0.0, 0.0], Trig::LIBM);
        assert!(p.step_torque(f32::NAN).is_nan());
        assert!(p.state.iter().all(|v| v.is_nan()));
    }

    #[test]
    fn bad_actions_are_refused_and_change_nothing() {
        let mut env = Pendulum::v1(Trig::LIBM);
        env.reset_seeded(0);
        let before = env.state().to_vec();
        let mut obs = [0.0; OBS_DIM];
        assert_eq!(
            env.step(Action::Continuous(&[0.0, 1.0]), &mut obs),
            Err(EnvError::ActionLen {
                expected: 1,
                got: 2
            })
        );
        assert_eq!(
            env.step(Action::Discrete(0), &mut obs),
            Err(EnvError::ActionKind)
        );
        assert_eq!(env.state(), &before[..]);
        assert_eq!(env.elapsed_steps(), 0);
        let mut raw = Pendulum::default();
        assert_eq!(
            Task::step(&mut raw, Action::Continuous(&[])),
            Err(EnvError::ActionLen {
                expected: 1,
                got: 0
            })
        );
    }

    #[test]
    fn truncates_after_200_steps() {
        let mut env = Pendulum::v1(Trig::LIBM);
        env.reset_seeded(1);
        let mut obs = [0.0; OBS_DIM];
        for t in 1..=MAX_EPISODE_STEPS {
            let s = env.step(Action::Continuous(&[0.5]), &mut obs).unwrap();
            assert_eq!((s.terminated, s.truncated), (false, t == MAX_EPISODE_STEPS));
        }
        assert!(env.episode_over());
    }
}
