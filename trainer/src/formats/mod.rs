//! Files a run reads and writes: model files (the runtime's format), NumPy `.npy`/`.npz`,
//! atomic JSON/TOML/text output, SVG plots, and the check that no output overwrites an
//! input or another output.
//!
//! Depends on nothing else in the trainer but [`crate::limits`] (how far a file is read).

pub(crate) mod csvlog;
pub mod fsio;
pub mod grid_plot;
pub mod model;
pub mod npz;
pub mod outputs;
pub mod plot;
