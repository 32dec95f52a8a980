//! CartPole dynamics, bit-identical to Gymnasium's `CartPoleEnv` (euler integrator).
//!
//! All arithmetic is float64 in Gymnasium's order of operations; the observation is the
//! float32 rounding of the state. The episode limit lives in [`super::Env`], not here.

use core::f64::consts::PI;

use super::Trig;

/// Gravitational acceleration (`gravity`).
pub const GRAVITY: f64 = 9.8;
/// Mass of the cart (`masscart`).
pub const MASSCART: f64 = 1.0;
/// Mass of the pole (`masspole`).
pub const MASSPOLE: f64 = 0.1;
/// `masspole + masscart`, summed in float64 in that order as Gymnasium does.
pub const TOTAL_MASS: f64 = MASSPOLE + MASSCART;
/// Half the pole's length (`length`).
pub const LENGTH: f64 = 0.5;
/// `masspole * length`, computed in float64 as Gymnasium does.
pub const POLEMASS_LENGTH: f64 = MASSPOLE * LENGTH;
/// Magnitude of the push on the cart (`force_mag`).
pub const FORCE_MAG: f64 = 10.0;
/// Seconds between state updates (`tau`).
pub const TAU: f64 = 0.02;
/// Pole angle beyond which the episode terminates: `12 * 2 * pi / 360`, left to right.
pub const THETA_THRESHOLD_RADIANS: f64 = 12.0 * 2.0 * PI / 360.0;
/// Cart position beyond which the episode terminates (`x_threshold`).
pub const X_THRESHOLD: f64 = 2.4;
/// Reward of every step, the terminating one included (`sutton_barto_reward=False`).
pub const REWARD: f64 = 1.0;
/// Lower bound of each reset component (`uniform(-0.05, 0.05, size=4)`).
pub const RESET_LOW: f64 = -0.05;
/// Upper bound of each reset component.
pub const RESET_HIGH: f64 = 0.05;
/// Length of the state and observation: `[x, x_dot, theta, theta_dot]`.
pub const OBS_DIM: usize = 4;
/// Number of actions: 0 pushes left, 1 pushes right.
pub const N_ACTIONS: usize = 2;

/// The physical constants of a CartPole: [`Params::GYMNASIUM`] is `CartPoleEnv`'s, other
/// values make a variant (see [`super::variant`]) with the same formulas.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Params {
    /// Gravitational acceleration.
    pub gravity: f64,
    /// Mass of the cart.
    pub masscart: f64,
    /// Mass of the pole.
    pub masspole: f64,
    /// Half the pole's length.
    pub length: f64,
    /// Magnitude of the push on the cart.
    pub force_mag: f64,
    /// Seconds between state updates.
    pub tau: f64,
}

impl Params {
    /// Gymnasium's constants, exactly the module's.
    pub const GYMNASIUM: Params = Params {
        gravity: GRAVITY,
        masscart: MASSCART,
        masspole: MASSPOLE,
        length: LENGTH,
        force_mag: FORCE_MAG,
        tau: TAU,
    };

    /// `masspole + masscart`, summed in float64 in Gymnasium's order.
    pub fn total_mass(&self) -> f64 {
        self.masspole + self.masscart
    }

    /// `masspole * length`, as Gymnasium computes it.
    pub fn polemass_length(&self) -> f64 {
        self.masspole * self.length
    }
}

/// The CartPole state `[x, x_dot, theta, theta_dot]` in float64.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CartPole {
    /// `[x, x_dot, theta, theta_dot]`, exactly Gymnasium's `env.unwrapped.state`.
    pub state: [f64; OBS_DIM],
}

impl CartPole {
    /// A CartPole at the given state.
    pub fn new(state: [f64; OBS_DIM]) -> CartPole {
        CartPole { state }
    }

    /// Gymnasium's reset draw: four `uniform(-0.05, 0.05)` values in the order
    /// x, x_dot, theta, theta_dot, from doubles `d` in [0, 1) given by `sampler`.
    pub fn reset_with(sampler: &mut (impl FnMut() -> f64 + ?Sized)) -> CartPole {
        let range = RESET_HIGH - RESET_LOW;
        let mut state = [0.0; OBS_DIM];
        for s in state.iter_mut() {
            // numpy's `random_uniform`: low + range * d, with range computed once in float64.
            *s = RESET_LOW + range * sampler();
        }
        CartPole { state }
    }

    /// Advances one euler step; `push_right` is action 1. Returns `terminated`.
    pub fn step(&mut self, push_right: bool) -> bool {
        self.step_with(push_right, Trig::LIBM)
    }

    /// [`CartPole::step`] with the given sine and cosine.
    pub fn step_with(&mut self, push_right: bool, trig: Trig) -> bool {
        self.step_params(push_right, trig, &Params::GYMNASIUM)
    }

    /// [`CartPole::step_with`] with the given constants (Gymnasium's formulas, in its order).
    pub fn step_params(&mut self, push_right: bool, trig: Trig, p: &Params) -> bool {
        let [x, x_dot, theta, theta_dot] = self.state;
        // The derived constants are computed as Gymnasium's `__init__` does; for
        // `Params::GYMNASIUM` they are the bits of `TOTAL_MASS` and `POLEMASS_LENGTH`.
        let (total_mass, polemass_length) = (p.total_mass(), p.polemass_length());
        let force = if push_right {
            p.force_mag
        } else {
            -p.force_mag
        };
        let costheta = (trig.cos)(theta);
        let sintheta = (trig.sin)(theta);
        let temp = (force + polemass_length * (theta_dot * theta_dot) * sintheta) / total_mass;
        let thetaacc = (p.gravity * sintheta - costheta * temp)
            / (p.length * (4.0 / 3.0 - p.masspole * (costheta * costheta) / total_mass));
        let xacc = temp - polemass_length * thetaacc * costheta / total_mass;
        // Euler: every update uses the velocities from before this step.
        self.state = [
            x + p.tau * x_dot,
            x_dot + p.tau * xacc,
            theta + p.tau * theta_dot,
            theta_dot + p.tau * thetaacc,
        ];
        self.is_terminal()
    }

    /// Gymnasium's termination test on the float64 state (false for NaN, as in Python).
    // `!range.contains` would be true for NaN; the four comparisons keep Python's answer.
    #[allow(clippy::manual_range_contains)]
    pub fn is_terminal(&self) -> bool {
        let [x, _, theta, _] = self.state;
        x < -X_THRESHOLD
            || x > X_THRESHOLD
            || theta < -THETA_THRESHOLD_RADIANS
            || theta > THETA_THRESHOLD_RADIANS
    }

    /// The observation: each state value rounded to the nearest float32, as numpy does.
    pub fn observe(&self) -> [f32; OBS_DIM] {
        self.state.map(|v| v as f32)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn constants_match_gymnasium_bits() {
        // Hex values from `fixtures/reference/gymnasium/meta.json`.
        assert_eq!(GRAVITY.to_bits(), 0x4023_9999_9999_999a);
        assert_eq!(MASSCART.to_bits(), 0x3ff0_0000_0000_0000);
        assert_eq!(MASSPOLE.to_bits(), 0x3fb9_9999_9999_999a);
        assert_eq!(TOTAL_MASS.to_bits(), 0x3ff1_9999_9999_999a);
        assert_eq!(LENGTH.to_bits(), 0x3fe0_0000_0000_0000);
        assert_eq!(POLEMASS_LENGTH.to_bits(), 0x3fa9_9999_9999_999a);
        assert_eq!(FORCE_MAG.to_bits(), 0x4024_0000_0000_0000);
        assert_eq!(TAU.to_bits(), 0x3f94_7ae1_47ae_147b);
        assert_eq!(THETA_THRESHOLD_RADIANS.to_bits(), 0x3fca_cee9_f37b_ebd5);
        assert_eq!(X_THRESHOLD.to_bits(), 0x4003_3333_3333_3333);
    }

    #[test]
    fn gymnasium_params_derive_the_module_constants() {
        let p = Params::GYMNASIUM;
        assert_eq!(p.total_mass().to_bits(), TOTAL_MASS.to_bits());
        assert_eq!(p.polemass_length().to_bits(), POLEMASS_LENGTH.to_bits());
    }

    #[test]
    fn first_step_of_seed0_matches() {
        // cartpole_seed0.jsonl: reset state, action 0, state after step 1.
        let mut cp = CartPole::new(
            [
                0x3f8c_0cbc_a647_ced0,
                0xbf97_92e7_3632_0f47,
                0xbfa7_808d_4489_d6d2,
                0xbfa8_c0f8_0ec8_f29d,
            ]
            .map(f64::from_bits),
        );
        assert!(!cp.step(false));
        assert_eq!(
            cp.state.map(f64::to_bits),
            [
                0x3f8b_1b57_3db6_720b,
                0xbfcb_d599_7e00_a81a,
                0xbfa7_ff4a_8c83_9e3c,
                0x3fcd_607c_2044_bf91,
            ]
        );
        assert_eq!(
            cp.observe().map(f32::to_bits),
            [0x3c58_daba, 0xbe5e_accc, 0xbd3f_fa54, 0x3e6b_03e1]
        );
    }

    #[test]
    fn nan_state_is_total_and_not_terminal() {
        let mut cp = CartPole::new([f64::NAN; OBS_DIM]);
        assert!(!cp.step(true));
        assert!(cp.state.iter().all(|v| v.is_nan()));
    }
}
