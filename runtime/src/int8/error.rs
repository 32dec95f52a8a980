//! Why [`super::load()`](fn@super::load) refused an int8 file.

use core::fmt;

use crate::error::{LoadError, Section};

/// Why an int8 (version 2) model file was refused: any of the version-1 reasons
/// ([`LoadError`], header to sizes), or a quantised tensor's.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum QLoadError {
    /// A reason shared with version 1 (header, checksum, encoding, tags, sizes).
    Load(LoadError),
    /// A tensor does not hold the number of bytes its shape needs.
    TensorLen {
        /// The network.
        section: Section,
        /// Which tensor, e.g. `"layer 1 weights"`.
        tensor: &'static str,
        /// Bytes the shape needs.
        expected: u64,
        /// Bytes in the file.
        got: u64,
    },
    /// An activation table is not 256 entries per network (tanh, sigmoid) or not empty
    /// (identity, ReLU).
    TableLen {
        /// The network.
        section: Section,
        /// Which layer (1-based).
        layer: usize,
        /// Bytes the activation needs.
        expected: u64,
        /// Bytes in the file.
        got: u64,
    },
    /// A scale (input inverse scale or output scale) is zero, negative, NaN or infinite.
    BadScale {
        /// The network.
        section: Section,
        /// Which tensor.
        tensor: &'static str,
        /// Index of the first such value.
        index: usize,
    },
    /// A requantisation multiplier is zero or negative.
    BadMultiplier {
        /// The network.
        section: Section,
        /// Which layer (1-based).
        layer: usize,
        /// Index of the first such value.
        index: usize,
    },
    /// A requantisation shift is outside `-31..=30`.
    BadShift {
        /// The network.
        section: Section,
        /// Which layer (1-based).
        layer: usize,
        /// Index of the first such value.
        index: usize,
        /// The shift.
        shift: i8,
    },
}

impl From<LoadError> for QLoadError {
    fn from(e: LoadError) -> Self {
        QLoadError::Load(e)
    }
}

impl fmt::Display for QLoadError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            QLoadError::Load(e) => write!(f, "{e}"),
            QLoadError::TensorLen {
                section,
                tensor,
                expected,
                got,
            } => write!(
                f,
                "int8 {section}: {tensor} has {got} bytes, the shape needs {expected}"
            ),
            QLoadError::TableLen {
                section,
                layer,
                expected,
                got,
            } => write!(
                f,
                "int8 {section}: layer {layer} activation table has {got} bytes, the activation needs {expected}"
            ),
            QLoadError::BadScale {
                section,
                tensor,
                index,
            } => write!(
                f,
                "int8 {section}: {tensor}[{index}] is not a positive finite scale"
            ),
            QLoadError::BadMultiplier {
                section,
                layer,
                index,
            } => write!(
                f,
                "int8 {section}: layer {layer} multiplier[{index}] is not positive"
            ),
            QLoadError::BadShift {
                section,
                layer,
                index,
                shift,
            } => write!(
                f,
                "int8 {section}: layer {layer} shift[{index}] = {shift} is outside -31..=30"
            ),
        }
    }
}

impl core::error::Error for QLoadError {}
