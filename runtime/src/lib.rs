//! # gairl-runtime
//!
//! Loads a gairl model file (a policy, a learned reward model, or both; `FORMAT.md` is the
//! specification) and evaluates it on firmware: `no_std`, no allocation, no `unsafe`, and
//! no panic on any input.
//!
//! * [`load`] checks the whole file (header, checksum, version, schema, every size, every
//!   weight) before anything is evaluated, and borrows the weights in place: a firmware
//!   keeps the file in flash (`&'static [u8]`, e.g. `include_bytes!`) and needs no RAM
//!   copy of it.
//! * [`PolicyRunner`], [`GaussianRunner`] (continuous actions, format version 4) and
//!   [`RewardRunner`] evaluate with fixed-size buffers;
//!   [`Policy::probs_with`] and [`Reward::value_of_window`] with the caller's. All of them
//!   call `gairl-core`'s forward passes, the ones the trainer uses, so actions,
//!   probabilities and rewards are the trainer's bit for bit.
//! * Feature `gaussian` (on by default): format version 4, continuous actions (the
//!   Gaussian policy, `GaussianRunner`, `Model::gaussian`). A firmware whose policy is
//!   categorical builds without it (`default-features = false`) and saves version 4's
//!   code; [`load`] then reads versions 1 and 3 and refuses a version-4 file with
//!   [`LoadError::GaussianUnsupported`].
//! * Feature `options` (on by default): format version 5's policy options (Ω heads picked
//!   by the reward's gate, [`OptionsRunner`]). Without it [`load`] refuses a version-5
//!   file with [`LoadError::OptionsUnsupported`], and a firmware with one plain policy
//!   saves their code.
//! * Feature `alloc`: `encode()`, the writer the trainer uses.
//!
//! ```
//! use gairl_runtime::{load, PaperPolicyRunner, PaperRewardRunner};
//!
//! fn control(file: &'static [u8], obs: &[f32]) -> Result<(), Box<dyn core::error::Error>> {
//!     let model = load(file)?;
//!     if let Some(policy) = model.policy() {
//!         let mut pi = PaperPolicyRunner::new(policy)?;
//!         let _action = pi.act(obs)?;
//!     }
//!     if let Some(reward) = model.reward() {
//!         let mut r = PaperRewardRunner::new(reward)?;
//!         r.reset(); // at each episode start
//!         r.observe(obs)?;
//!         let v = r.value()?;
//!         let (_reward, _gate) = (v.reward, v.gate);
//!     }
//!     Ok(())
//! }
//! # let _ = control;
//! ```
//!
//! ## Modules
//! * [`schema`]: magic, version, schema description and hash.
//! * [`env_desc`]: the environment a model names ([`ModelEnv`]).
//! * [`header`]: the 28-byte header. [`crc`]: its CRC-32.
//! * [`model`]: [`load`] and the loaded [`Model`].
//! * [`placement`]: where to embed a file so that its weights are word-aligned (faster
//!   in firmware, same bits).
//! * [`options`]: an options policy (format version 5: Ω heads picked by the reward's
//!   gate) and its runner.
//! * [`policy`], [`reward`]: evaluation and the runners. [`gaussian`]: a continuous-action
//!   policy (format version 4) and its runner. [`presets`]: buffer sizes for the
//!   paper's networks.
//! * [`error`]: [`LoadError`] and [`EvalError`].
//! * [`int8`]: format version 2, int8 models: `int8::load`, int8 runners, golden replay.
#![no_std]
#![forbid(unsafe_code)]
#![deny(missing_docs)]
#![cfg_attr(docsrs, feature(doc_cfg))]

#[cfg(feature = "alloc")]
extern crate alloc;

pub mod crc;
mod decode;
#[cfg(feature = "alloc")]
#[cfg_attr(docsrs, doc(cfg(feature = "alloc")))]
pub mod encode;
pub mod env_desc;
pub mod error;
#[cfg(feature = "gaussian")]
#[cfg_attr(docsrs, doc(cfg(feature = "gaussian")))]
pub mod gaussian;
// The fuzz target's entry point: shared with the corpus test, not API.
#[cfg(feature = "fuzzing")]
#[doc(hidden)]
pub mod fuzzing;
#[cfg(feature = "golden")]
#[cfg_attr(docsrs, doc(cfg(feature = "golden")))]
pub mod golden;
#[cfg(all(feature = "golden", feature = "gaussian"))]
#[cfg_attr(docsrs, doc(cfg(all(feature = "golden", feature = "gaussian"))))]
pub mod golden_gaussian;
pub mod header;
pub mod int8;
pub mod model;
#[cfg(feature = "options")]
#[cfg_attr(docsrs, doc(cfg(feature = "options")))]
pub mod options;
pub mod placement;
pub mod policy;
pub mod presets;
pub mod reward;
pub mod schema;
mod sizes;
mod wire;

#[cfg(feature = "alloc")]
#[cfg_attr(docsrs, doc(cfg(feature = "alloc")))]
pub use encode::{
    EncodeError, GaussianSpec, MetaSpec, ModelEnvSpec, ModelSpec, OptionsSpec, PolicySpec,
    RewardSpec, encode,
};
pub use env_desc::ModelEnv;
pub use error::{DecodeError, EvalError, LoadError, Section};
#[cfg(feature = "gaussian")]
pub use gaussian::{GaussianPolicy, GaussianRunner};
pub use header::Header;
pub use model::{Meta, Model, load};
#[cfg(feature = "options")]
pub use options::{HeadAction, HeadProbs, OptionsPolicy, OptionsRunner};
pub use policy::{Policy, PolicyRunner};
#[cfg(feature = "gaussian")]
pub use presets::PaperGaussianRunner;
pub use presets::{
    PAPER_GAUSSIAN_SCRATCH, PAPER_POLICY_SCRATCH, PAPER_REWARD_SCRATCH, PAPER_WINDOW_CAP,
    PaperPolicyRunner, PaperRewardRunner,
};
pub use reward::{Reward, RewardOutput, RewardRunner};
pub use schema::{
    HEADER_LEN, MAGIC, MAX_META_LEN, SCHEMA, SCHEMA_HASH, SCHEMA_V3, SCHEMA_V3_HASH, SCHEMA_V4,
    SCHEMA_V4_HASH, SCHEMA_V5, SCHEMA_V5_HASH, VERSION, VERSION_ENV, VERSION_GAUSSIAN,
    VERSION_OPTIONS,
};
