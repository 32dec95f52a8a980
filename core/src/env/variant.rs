//! Environment variants: the registered tasks with other physical constants, for the
//! transfer test (a reward learned on a task should still train a good policy when its
//! dynamics change; a cloned policy need not act well there).
//!
//! A [`Variant`] is a named parameter set of a base [`EnvId`]'s dynamics: the same
//! formulas in the same order as the base task, other constants. The base task's own
//! parameters stay exactly Gymnasium's ([`super::Env`] never reads a variant). Each variant
//! keeps the base task's observation, actions, reward, reset and time limit, and is named
//! `<base>.<variant>`, e.g. `cartpole-v0.long-pole`, the name a model file records.
//!
//! ```
//! use gairl_core::env::{Action, EnvId, Environment, variant};
//!
//! let v = variant::find(EnvId::CartPoleV0, "long-pole").unwrap();
//! assert_eq!(v.env_name, "cartpole-v0.long-pole");
//! let mut env = variant::make(v);
//! env.reset_seeded(0);
//! let mut obs = [0.0f32; 4];
//! assert!(env.step(Action::Discrete(1), &mut obs).is_ok());
//! ```

use super::{Acrobot, CartPole, MountainCar, Push, acrobot, cartpole, mountaincar};
use super::{Action, EnvError, EnvId, Space, Step, Task, TimeLimit, Trig};

/// The constants a variant changes, by task family.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Physics {
    /// CartPole's constants.
    CartPole(cartpole::Params),
    /// MountainCar's constants.
    MountainCar(mountaincar::Params),
    /// Acrobot's constants.
    Acrobot(acrobot::Params),
}

/// A named parameter set of a registered task.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Variant {
    /// The task whose formulas, observation, actions, reward and time limit it keeps.
    pub base: EnvId,
    /// The variant's own name, e.g. `long-pole`.
    pub name: &'static str,
    /// `<base>.<name>`: the environment's name in model files and logs.
    pub env_name: &'static str,
    /// What changes, for `--help` and reports.
    pub description: &'static str,
    /// The constants.
    pub physics: Physics,
}

/// CartPole with a pole twice as long (`length` 1.0 instead of 0.5).
const LONG_POLE: cartpole::Params = cartpole::Params {
    length: 2.0 * cartpole::LENGTH,
    ..cartpole::Params::GYMNASIUM
};

/// CartPole with a cart twice as heavy (`masscart` 2.0 instead of 1.0).
const HEAVY_CART: cartpole::Params = cartpole::Params {
    masscart: 2.0 * cartpole::MASSCART,
    ..cartpole::Params::GYMNASIUM
};

/// MountainCar with 20% less engine force (`force` 0.0008 instead of 0.001).
const WEAK_ENGINE: mountaincar::Params = mountaincar::Params {
    force: 0.8 * mountaincar::FORCE,
    ..mountaincar::Params::GYMNASIUM
};

/// Acrobot with a second link twice as heavy (`link_mass_2` 2.0 instead of 1.0): the same
/// torque has to swing more mass, and the swing's natural frequencies move.
const HEAVY_LINK2: acrobot::Params = acrobot::Params {
    link_mass_2: 2.0 * acrobot::LINK_MASS_2,
};

/// The CartPole variants of `base` (`cartpole-v0` or `cartpole-v1`).
macro_rules! cartpole_variants {
    ($base:expr, $prefix:literal) => {
        [
            Variant {
                base: $base,
                name: "long-pole",
                env_name: concat!($prefix, ".long-pole"),
                description: "pole twice as long (length 1.0, Gymnasium 0.5)",
                physics: Physics::CartPole(LONG_POLE),
            },
            Variant {
                base: $base,
                name: "heavy-cart",
                env_name: concat!($prefix, ".heavy-cart"),
                description: "cart twice as heavy (masscart 2.0, Gymnasium 1.0)",
                physics: Physics::CartPole(HEAVY_CART),
            },
        ]
    };
}

/// Every variant, by base task in [`EnvId::ALL`] order.
pub const ALL: [Variant; 6] = {
    let [a, b] = cartpole_variants!(EnvId::CartPoleV0, "cartpole-v0");
    let [c, d] = cartpole_variants!(EnvId::CartPoleV1, "cartpole-v1");
    let e = Variant {
        base: EnvId::MountainCarV0,
        name: "weak-engine",
        env_name: "mountaincar-v0.weak-engine",
        description: "engine 20% weaker (force 0.0008, Gymnasium 0.001)",
        physics: Physics::MountainCar(WEAK_ENGINE),
    };
    let f = Variant {
        base: EnvId::AcrobotV1,
        name: "heavy-link2",
        env_name: "acrobot-v1.heavy-link2",
        description: "second link twice as heavy (link_mass_2 2.0, Gymnasium 1.0)",
        physics: Physics::Acrobot(HEAVY_LINK2),
    };
    [a, b, c, d, e, f]
};

/// The variant `name` of `base` (ASCII case ignored), if there is one.
pub fn find(base: EnvId, name: &str) -> Option<&'static Variant> {
    ALL.iter()
        .find(|v| v.base == base && v.name.eq_ignore_ascii_case(name))
}

/// The variant whose [`Variant::env_name`] is `env_name` (ASCII case ignored).
pub fn by_env_name(env_name: &str) -> Option<&'static Variant> {
    ALL.iter()
        .find(|v| v.env_name.eq_ignore_ascii_case(env_name))
}

/// The variant's environment, as its base task's [`super::Env`] is built: its dynamics in
/// the base task's time limit, with [`Trig::LIBM`].
pub fn make(v: &Variant) -> TimeLimit<VariantTask> {
    let dynamics = match v.physics {
        Physics::CartPole(p) => Dynamics::CartPole(CartPole::default(), p),
        Physics::MountainCar(p) => Dynamics::MountainCar(MountainCar::default(), p),
        Physics::Acrobot(p) => {
            Dynamics::Acrobot(Acrobot::new([0.0; acrobot::STATE_DIM], Trig::LIBM), p)
        }
    };
    TimeLimit::new(VariantTask { dynamics }, v.base.max_episode_steps())
}

/// A task family's state and constants.
#[derive(Clone, Copy, Debug)]
enum Dynamics {
    CartPole(CartPole, cartpole::Params),
    MountainCar(MountainCar, mountaincar::Params),
    Acrobot(Acrobot, acrobot::Params),
}

/// A variant's raw dynamics (see [`make`] for the environment).
#[derive(Clone, Copy, Debug)]
pub struct VariantTask {
    dynamics: Dynamics,
}

impl Task for VariantTask {
    fn obs_dim(&self) -> usize {
        match self.dynamics {
            Dynamics::CartPole(..) => cartpole::OBS_DIM,
            Dynamics::MountainCar(..) => mountaincar::OBS_DIM,
            Dynamics::Acrobot(..) => acrobot::OBS_DIM,
        }
    }

    fn action_space(&self) -> Space<'_> {
        Space::Discrete(match self.dynamics {
            Dynamics::CartPole(..) => cartpole::N_ACTIONS,
            Dynamics::MountainCar(..) => mountaincar::N_ACTIONS,
            Dynamics::Acrobot(..) => acrobot::N_ACTIONS,
        })
    }

    fn reset_with(&mut self, sampler: &mut dyn FnMut() -> f64) {
        self.dynamics = match self.dynamics {
            Dynamics::CartPole(_, p) => Dynamics::CartPole(CartPole::reset_with(sampler), p),
            Dynamics::MountainCar(_, p) => {
                Dynamics::MountainCar(MountainCar::reset_with(sampler), p)
            }
            Dynamics::Acrobot(mut ac, p) => {
                ac.reset_with(sampler);
                Dynamics::Acrobot(ac, p)
            }
        };
    }

    fn step(&mut self, action: Action<'_>) -> Result<Step, EnvError> {
        self.action_space().check(action)?;
        let Action::Discrete(index) = action else {
            return Err(EnvError::ActionKind);
        };
        let (reward, terminated) = match &mut self.dynamics {
            Dynamics::CartPole(cp, p) => {
                (cartpole::REWARD, cp.step_params(index == 1, Trig::LIBM, p))
            }
            Dynamics::MountainCar(mc, p) => {
                let push = Push::from_index(index).ok_or(EnvError::BadAction {
                    action: index,
                    n_actions: mountaincar::N_ACTIONS,
                })?;
                (mountaincar::REWARD, mc.step_params(push, Trig::LIBM, p))
            }
            // Acrobot's reward depends on the step's outcome: its own step gives it.
            Dynamics::Acrobot(ac, p) => return ac.step_action(action, p),
        };
        Ok(Step {
            reward,
            terminated,
            truncated: false,
        })
    }

    fn observe(&self, obs_out: &mut [f32]) {
        if let Dynamics::Acrobot(ac, _) = &self.dynamics {
            // The angles' cosines and sines, as the registered task observes them.
            return ac.observe(obs_out);
        }
        for (o, &s) in obs_out.iter_mut().zip(self.state()) {
            // Round to nearest, as numpy's float64 -> float32 cast.
            *o = s as f32;
        }
    }

    fn state(&self) -> &[f64] {
        match &self.dynamics {
            Dynamics::CartPole(cp, _) => &cp.state,
            Dynamics::MountainCar(mc, _) => &mc.state,
            Dynamics::Acrobot(ac, _) => &ac.state,
        }
    }

    fn set_state(&mut self, state: &[f64]) -> Result<(), EnvError> {
        let bad_len = EnvError::StateLen {
            expected: self.state().len(),
            got: state.len(),
        };
        match &mut self.dynamics {
            Dynamics::CartPole(cp, _) => cp.state = state.try_into().map_err(|_| bad_len)?,
            Dynamics::MountainCar(mc, _) => mc.state = state.try_into().map_err(|_| bad_len)?,
            Dynamics::Acrobot(ac, _) => ac.state = state.try_into().map_err(|_| bad_len)?,
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::super::{Env, Environment};
    use super::*;

    /// A variant with Gymnasium's constants, for comparing against the registered task.
    fn with_physics(base: EnvId, physics: Physics) -> TimeLimit<VariantTask> {
        make(&Variant {
            base,
            name: "same",
            env_name: "same",
            description: "",
            physics,
        })
    }

    /// Runs `a` and `b` from the same seed with the same actions; true if every
    /// observation and reward has the same bits.
    fn lockstep(a: &mut dyn Environment, b: &mut dyn Environment, seed: u64) -> bool {
        a.reset_seeded(seed);
        b.reset_seeded(seed);
        let (mut oa, mut ob) = ([0.0f32; 6], [0.0f32; 6]);
        let n = a.obs_dim();
        let k = a.action_space().n_actions().unwrap_or(1);
        for t in 0..1000usize {
            let last = a.state().last().copied().unwrap_or(0.0);
            let action = Action::Discrete(if last > 0.0 { k - 1 } else { t % k });
            let (sa, sb) = (a.step(action, &mut oa[..n]), b.step(action, &mut ob[..n]));
            if sa != sb || oa.map(f32::to_bits) != ob.map(f32::to_bits) {
                return false;
            }
            if sa.is_ok_and(|s| s.done()) {
                return true;
            }
        }
        true
    }

    #[test]
    fn gymnasium_constants_reproduce_the_registered_tasks() {
        let cases = [
            (
                EnvId::CartPoleV1,
                Physics::CartPole(cartpole::Params::GYMNASIUM),
            ),
            (
                EnvId::MountainCarV0,
                Physics::MountainCar(mountaincar::Params::GYMNASIUM),
            ),
            (
                EnvId::AcrobotV1,
                Physics::Acrobot(acrobot::Params::GYMNASIUM),
            ),
        ];
        for (id, physics) in cases {
            for seed in 0..5 {
                let (mut a, mut b) = (Env::new(id), with_physics(id, physics));
                assert!(lockstep(&mut a, &mut b, seed), "{id:?} seed {seed}");
            }
        }
    }

    #[test]
    fn variants_change_the_dynamics_not_the_interface() {
        for v in &ALL {
            let (mut a, mut b) = (Env::new(v.base), make(v));
            assert_eq!(b.obs_dim(), v.base.obs_dim());
            assert_eq!(b.action_space().n_actions(), Some(v.base.n_actions()));
            assert_eq!(b.max_episode_steps(), v.base.max_episode_steps());
            assert!(!lockstep(&mut a, &mut b, 1), "{}", v.env_name);
            assert!(v.env_name.starts_with(v.base.name()));
            assert_eq!(by_env_name(v.env_name), Some(v));
            assert_eq!(find(v.base, v.name), Some(v));
        }
        assert_eq!(find(EnvId::AcrobotV1, "long-pole"), None);
        assert_eq!(find(EnvId::CartPoleV0, "weak-engine"), None);
    }

    #[test]
    fn bad_actions_and_states_are_refused() {
        let mut env = make(&ALL[4]);
        env.reset_seeded(0);
        let mut obs = [0.0f32; 2];
        assert_eq!(
            env.step(Action::Discrete(3), &mut obs),
            Err(EnvError::BadAction {
                action: 3,
                n_actions: 3
            })
        );
        assert!(env.reset_to_state(&[0.0; 4]).is_err());
        assert!(env.step(Action::Discrete(1), &mut obs).is_ok());

        // Acrobot's state is four angles and velocities, its observation six values.
        let mut acrobot = make(by_env_name("acrobot-v1.heavy-link2").unwrap());
        assert!(acrobot.reset_to_state(&[0.0; 6]).is_err());
        assert!(acrobot.reset_to_state(&[0.0; 4]).is_ok());
        let mut obs = [0.0f32; 6];
        assert!(acrobot.step(Action::Discrete(3), &mut obs).is_err());
        assert!(acrobot.step(Action::Discrete(2), &mut obs).is_ok());
        // cos and sin of theta1 (a raw state copy would put theta1, near 0, first).
        assert!(obs[0] > 0.99 && (obs[0] * obs[0] + obs[1] * obs[1] - 1.0).abs() < 1e-5);
    }
}
