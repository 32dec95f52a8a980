//! Acrobot-v1 dynamics, bit-identical to Gymnasium 1.4's `AcrobotEnv` (book dynamics).
//!
//! Float64 arithmetic in Gymnasium's order of operations: `_dsdt` term by term, one RK4
//! step over `dt`, `wrap` of the angles by whole periods, `bound` of the velocities. The
//! state is `[theta1, theta2, dtheta1, dtheta2]`; the observation is
//! `[cos theta1, sin theta1, cos theta2, sin theta2, dtheta1, dtheta2]` as float32.
//!
//! Gymnasium's reset state is float32 (widened exactly here) and its first observation
//! takes numpy's float32 `cos`/`sin` of it; we round the float64 values instead, which
//! matches every reference reset. As with MountainCar, the sine, cosine and power are a
//! choice ([`Trig`]): Gymnasium's `x**2` is glibc's `pow(x, 2)`, which is not always
//! `x * x` (what `libm::pow` gives). With the platform's functions every reference file
//! replays bit for bit; with [`Trig::LIBM`] each parts from Gymnasium after 2-43 steps
//! (`core/tests/classic_control_replay.rs` proves where and why).

use core::f64::consts::PI;

use super::environment::{Action, EnvError, Space, Step, Task};
use super::{TimeLimit, Trig};

/// Seconds per step, integrated by one RK4 step (`dt`).
pub const DT: f64 = 0.2;
/// Length of the first link (`LINK_LENGTH_1`); the second's does not enter the dynamics.
pub const LINK_LENGTH_1: f64 = 1.0;
/// Mass of the first link (`LINK_MASS_1`).
pub const LINK_MASS_1: f64 = 1.0;
/// Mass of the second link (`LINK_MASS_2`).
pub const LINK_MASS_2: f64 = 1.0;
/// Position of the first link's centre of mass (`LINK_COM_POS_1`).
pub const LINK_COM_POS_1: f64 = 0.5;
/// Position of the second link's centre of mass (`LINK_COM_POS_2`).
pub const LINK_COM_POS_2: f64 = 0.5;
/// Moment of inertia of both links (`LINK_MOI`).
pub const LINK_MOI: f64 = 1.0;
/// Gravity in `_dsdt`.
pub const GRAVITY: f64 = 9.8;
/// Speed limit of the first joint (`MAX_VEL_1 = 4 * pi`).
pub const MAX_VEL_1: f64 = 4.0 * PI;
/// Speed limit of the second joint (`MAX_VEL_2 = 9 * pi`).
pub const MAX_VEL_2: f64 = 9.0 * PI;
/// Torque of each action on the second joint (`AVAIL_TORQUE`).
pub const AVAIL_TORQUE: [f64; N_ACTIONS] = [-1.0, 0.0, 1.0];
/// Lower bound of each reset component (`uniform(-0.1, 0.1, size=4)`).
pub const RESET_LOW: f64 = -0.1;
/// Upper bound of each reset component.
pub const RESET_HIGH: f64 = 0.1;
/// Reward of a step that does not reach the goal; the one that does gets 0.
pub const REWARD: f64 = -1.0;
/// Length of the state `[theta1, theta2, dtheta1, dtheta2]`.
pub const STATE_DIM: usize = 4;
/// Length of the observation.
pub const OBS_DIM: usize = 6;
/// Number of actions: torque -1, 0, +1.
pub const N_ACTIONS: usize = 3;
/// Acrobot-v1's registered `max_episode_steps`.
pub const MAX_EPISODE_STEPS: u32 = 500;
/// Acrobot-v1's registered `reward_threshold`.
pub const REWARD_THRESHOLD: f64 = -100.0;

/// Most periods [`wrap`] shifts; Gymnasium's loops would never end on an infinite angle.
const MAX_WRAPS: u32 = 1 << 16;

/// The physical constants of an Acrobot: [`Params::GYMNASIUM`] is `AcrobotEnv`'s, other
/// values make a variant (see [`super::variant`]) with the same formulas.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Params {
    /// Mass of the second (lower) link.
    pub link_mass_2: f64,
}

impl Params {
    /// Gymnasium's constants, exactly the module's.
    pub const GYMNASIUM: Params = Params {
        link_mass_2: LINK_MASS_2,
    };
}

/// The augmented state `[theta1, theta2, dtheta1, dtheta2, torque]` RK4 integrates.
type Augmented = [f64; STATE_DIM + 1];

/// The Acrobot state in float64 and the trigonometry its dynamics call.
#[derive(Clone, Copy, Debug, Default)]
pub struct Acrobot {
    /// `[theta1, theta2, dtheta1, dtheta2]`, exactly Gymnasium's `env.unwrapped.state`.
    pub state: [f64; STATE_DIM],
    /// The sine and cosine of the dynamics and the observation.
    pub trig: Trig,
}

impl Acrobot {
    /// An Acrobot at the given state, with `trig`.
    pub fn new(state: [f64; STATE_DIM], trig: Trig) -> Acrobot {
        Acrobot { state, trig }
    }

    /// `gymnasium.make("Acrobot-v1")`: the 500-step limit around an Acrobot with `trig`.
    pub fn v1(trig: Trig) -> TimeLimit<Acrobot> {
        TimeLimit::new(Acrobot::new([0.0; STATE_DIM], trig), MAX_EPISODE_STEPS)
    }

    /// Advances one RK4 step with `torque` on the second joint. Returns `terminated`.
    pub fn step_torque(&mut self, torque: f64) -> bool {
        self.step_torque_params(torque, &Params::GYMNASIUM)
    }

    /// [`Acrobot::step_torque`] with the given constants (Gymnasium's formulas).
    pub fn step_torque_params(&mut self, torque: f64, p: &Params) -> bool {
        let [t1, t2, v1, v2] = self.state;
        let ns = self.rk4([t1, t2, v1, v2, torque], p);
        self.state = [
            wrap(ns[0], -PI, PI),
            wrap(ns[1], -PI, PI),
            bound(ns[2], -MAX_VEL_1, MAX_VEL_1),
            bound(ns[3], -MAX_VEL_2, MAX_VEL_2),
        ];
        self.is_terminal()
    }

    /// One step of `action` (a torque index) with the constants `p`: Gymnasium's reward,
    /// 0 on the step that reaches the goal and -1 on every other.
    pub fn step_action(&mut self, action: Action<'_>, p: &Params) -> Result<Step, EnvError> {
        let Action::Discrete(index) = action else {
            return Err(EnvError::ActionKind);
        };
        let torque = AVAIL_TORQUE
            .get(index)
            .copied()
            .ok_or(EnvError::BadAction {
                action: index,
                n_actions: N_ACTIONS,
            })?;
        let terminated = self.step_torque_params(torque, p);
        Ok(Step {
            reward: if terminated { 0.0 } else { REWARD },
            terminated,
            truncated: false,
        })
    }

    /// Gymnasium's goal test: the tip is more than one link length above the pivot.
    pub fn is_terminal(&self) -> bool {
        let [t1, t2, _, _] = self.state;
        -(self.trig.cos)(t1) - (self.trig.cos)(t2 + t1) > 1.0
    }

    /// Gymnasium's `rk4` over `[0, dt]`: one step, elementwise in its order.
    fn rk4(&self, y0: Augmented, p: &Params) -> Augmented {
        let dt2 = DT / 2.0;
        let k1 = self.dsdt(y0, p);
        let k2 = self.dsdt(axpy(y0, dt2, k1), p);
        let k3 = self.dsdt(axpy(y0, dt2, k2), p);
        let k4 = self.dsdt(axpy(y0, DT, k3), p);
        let h = DT / 6.0;
        let mut y = y0;
        for (i, yi) in y.iter_mut().enumerate() {
            let at = |k: &Augmented| k.get(i).copied().unwrap_or(0.0);
            *yi += h * (at(&k1) + 2.0 * at(&k2) + 2.0 * at(&k3) + at(&k4));
        }
        y
    }

    /// Gymnasium's `_dsdt`, book form, term by term in its order.
    fn dsdt(&self, s: Augmented, p: &Params) -> Augmented {
        let (m1, m2, l1) = (LINK_MASS_1, p.link_mass_2, LINK_LENGTH_1);
        let (lc1, lc2, i1, i2, g) = (LINK_COM_POS_1, LINK_COM_POS_2, LINK_MOI, LINK_MOI, GRAVITY);
        let [theta1, theta2, dtheta1, dtheta2, a] = s;
        let (sin, cos, pow) = (self.trig.sin, self.trig.cos, self.trig.pow);
        // Gymnasium's `x**2` of a variable is `pow(x, 2)`; of a constant it is exact anyway.
        let sq = |x: f64| pow(x, 2.0);
        let d1 =
            m1 * (lc1 * lc1) + m2 * (l1 * l1 + lc2 * lc2 + 2.0 * l1 * lc2 * cos(theta2)) + i1 + i2;
        let d2 = m2 * (lc2 * lc2 + l1 * lc2 * cos(theta2)) + i2;
        let phi2 = m2 * lc2 * g * cos(theta1 + theta2 - PI / 2.0);
        let phi1 = -m2 * l1 * lc2 * sq(dtheta2) * sin(theta2)
            - 2.0 * m2 * l1 * lc2 * dtheta2 * dtheta1 * sin(theta2)
            + (m1 * lc1 + m2 * l1) * g * cos(theta1 - PI / 2.0)
            + phi2;
        let ddtheta2 = (a + d2 / d1 * phi1 - m2 * l1 * lc2 * sq(dtheta1) * sin(theta2) - phi2)
            / (m2 * (lc2 * lc2) + i2 - sq(d2) / d1);
        let ddtheta1 = -(d2 * ddtheta2 + phi1) / d1;
        [dtheta1, dtheta2, ddtheta1, ddtheta2, 0.0]
    }
}

/// `y + a * k`, elementwise (numpy's `y0 + dt2 * k1`).
fn axpy(y: Augmented, a: f64, k: Augmented) -> Augmented {
    let mut out = y;
    out.iter_mut().zip(k).for_each(|(o, ki)| *o += a * ki);
    out
}

/// Gymnasium's `wrap`: shifts `x` into `[m, big_m]` one period at a time, as its loops do
/// (each subtraction rounds, so a single `fmod` would give other bits).
fn wrap(mut x: f64, m: f64, big_m: f64) -> f64 {
    let diff = big_m - m;
    let mut shifts = 0;
    while x > big_m && shifts < MAX_WRAPS {
        x -= diff;
        shifts += 1;
    }
    while x < m && shifts < MAX_WRAPS {
        x += diff;
        shifts += 1;
    }
    x
}

/// Gymnasium's `bound`, Python's `min(max(x, m), big_m)`: NaN passes through.
fn bound(x: f64, m: f64, big_m: f64) -> f64 {
    let lo = if m > x { m } else { x };
    if big_m < lo { big_m } else { lo }
}

impl Task for Acrobot {
    fn obs_dim(&self) -> usize {
        OBS_DIM
    }

    fn action_space(&self) -> Space<'_> {
        Space::Discrete(N_ACTIONS)
    }

    /// Gymnasium's reset draw: four `uniform(-0.1, 0.1)` values, rounded to float32.
    fn reset_with(&mut self, sampler: &mut dyn FnMut() -> f64) {
        let range = RESET_HIGH - RESET_LOW;
        for s in self.state.iter_mut() {
            *s = f64::from((RESET_LOW + range * sampler()) as f32);
        }
    }

    fn step(&mut self, action: Action<'_>) -> Result<Step, EnvError> {
        self.step_action(action, &Params::GYMNASIUM)
    }

    fn observe(&self, obs_out: &mut [f32]) {
        let [t1, t2, v1, v2] = self.state;
        let (sin, cos) = (self.trig.sin, self.trig.cos);
        let obs = [cos(t1), sin(t1), cos(t2), sin(t2), v1, v2];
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
        assert_eq!(DT.to_bits(), 0x3fc9_9999_9999_999a);
        assert_eq!(MAX_VEL_1.to_bits(), 0x4029_21fb_5444_2d18);
        assert_eq!(MAX_VEL_2.to_bits(), 0x403c_463a_becc_b2bb);
        assert_eq!(LINK_COM_POS_2.to_bits(), 0x3fe0_0000_0000_0000);
    }

    #[test]
    fn wrap_shifts_by_whole_periods_and_always_ends() {
        assert_eq!(wrap(PI + 1.0, -PI, PI), PI + 1.0 - 2.0 * PI);
        assert_eq!(wrap(-PI - 1.0, -PI, PI), -PI - 1.0 + 2.0 * PI);
        assert_eq!(wrap(0.5, -PI, PI), 0.5);
        assert_eq!(wrap(f64::INFINITY, -PI, PI), f64::INFINITY);
        assert!(wrap(f64::NAN, -PI, PI).is_nan());
    }

    #[test]
    fn bound_clips_and_passes_nan() {
        assert_eq!(bound(50.0, -MAX_VEL_2, MAX_VEL_2), MAX_VEL_2);
        assert_eq!(bound(-50.0, -MAX_VEL_1, MAX_VEL_1), -MAX_VEL_1);
        assert_eq!(bound(1.5, -1.0, 2.0), 1.5);
        assert!(bound(f64::NAN, -1.0, 1.0).is_nan());
    }

    #[test]
    fn hanging_still_stays_still_and_goal_terminates() {
        let mut env = Acrobot::v1(Trig::LIBM);
        env.reset_to_state(&[0.0; 4]).unwrap();
        let mut obs = [0.0; OBS_DIM];
        let s = env.step(Action::Discrete(1), &mut obs).unwrap();
        assert_eq!((s.reward, s.terminated), (REWARD, false));
        // Hanging down it barely moves (`cos(-pi / 2)` is 6e-17, not 0).
        assert_eq!((obs[0], obs[2]), (1.0, 1.0));
        assert!(obs.iter().all(|&o| o == 1.0 || o.abs() < 1e-15), "{obs:?}");
        // Upright (theta1 = pi): the tip is two links above the pivot.
        env.reset_to_state(&[PI, 0.0, 0.0, 0.0]).unwrap();
        let s = env.step(Action::Discrete(1), &mut obs).unwrap();
        assert_eq!((s.reward, s.terminated), (0.0, true));
    }

    #[test]
    fn non_finite_states_step_without_hanging() {
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            let mut a = Acrobot::new([bad, 0.0, 0.0, 0.0], Trig::LIBM);
            assert!(!a.step_torque(1.0));
            assert!(a.state[0].is_nan() || a.state[0].is_infinite());
        }
        // Far out of range: wrapped by at most MAX_WRAPS periods, then left as it is.
        let mut a = Acrobot::new([1e300, 0.0, 0.0, 0.0], Trig::LIBM);
        a.step_torque(1.0);
        assert!(a.state[0] > PI);
    }

    #[test]
    fn bad_actions_are_refused() {
        let mut a = Acrobot::default();
        assert_eq!(
            Task::step(&mut a, Action::Discrete(3)),
            Err(EnvError::BadAction {
                action: 3,
                n_actions: 3
            })
        );
        assert_eq!(
            Task::step(&mut a, Action::Continuous(&[1.0])),
            Err(EnvError::ActionKind)
        );
        assert_eq!(a.state, [0.0; 4]);
    }
}
