//! # gairl-python
//!
//! The `gairl._gairl` extension module behind the `gairl` Python package: model files
//! loaded and evaluated with `gairl-runtime`'s checks and `gairl-core`'s forward passes,
//! and the core's environments stepped one at a time or many per call. The Python side
//! (`python/gairl/`) adds Gymnasium's classes on top; nothing numeric happens there.
//!
//! ## Modules
//! * [`arrays`]: NumPy inputs checked once (dtype, shape, finite), with errors that name
//!   the expected shape.
//! * [`model`]: `load`/`loads` and the loaded `Model`.
//! * [`policy`], [`gaussian`], [`reward`]: the policy (categorical or Gaussian) and the
//!   reward model of a `Model`.
//! * [`env`](mod@env): one environment (`CoreEnv`); [`vector`]: many in one call (`CoreVecEnv`).
//! * [`train`]: training through `gairl-trainer` (the only module that calls it).
//! * [`gym_env`]: a user's `gymnasium.Env` as an environment the trainer's rollouts call.

use pyo3::prelude::*;

pub mod arrays;
pub mod env;
pub mod gaussian;
pub mod gym_env;
pub mod model;
pub mod policy;
pub mod reward;
pub mod train;
pub mod vector;

/// The extension module: every class and function the `gairl` package re-exports.
#[pymodule]
fn _gairl(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(model::load, m)?)?;
    m.add_function(wrap_pyfunction!(model::loads, m)?)?;
    m.add_class::<model::Model>()?;
    m.add_class::<policy::Policy>()?;
    m.add_class::<gaussian::GaussianPolicy>()?;
    m.add_class::<reward::Reward>()?;
    m.add_class::<reward::RewardValue>()?;
    m.add_class::<env::CoreEnv>()?;
    m.add_class::<vector::CoreVecEnv>()?;
    m.add_function(wrap_pyfunction!(train::train_expert, m)?)?;
    m.add_function(wrap_pyfunction!(train::train_irl, m)?)?;
    m.add_function(wrap_pyfunction!(train::train_bc, m)?)?;
    m.add_function(wrap_pyfunction!(train::record_demos, m)?)?;
    m.add_class::<gym_env::GymSource>()?;
    m.add("ENV_IDS", env::ENV_IDS.to_vec())?;
    Ok(())
}
