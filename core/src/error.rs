//! The one error type of the core's network code.

use core::fmt;

/// Why a forward pass or a shape was refused. The core never panics: every size is checked
/// up front and reported here instead.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum Error {
    /// The parameter source holds a different number of values than the shape needs.
    ParamLen {
        /// Values the shape needs.
        expected: usize,
        /// Values supplied.
        got: usize,
    },
    /// The scratch buffer is too small for the shape.
    ScratchLen {
        /// Minimum length.
        expected: usize,
        /// Length supplied.
        got: usize,
    },
    /// An input (observation, window, logits) has the wrong length.
    InputLen {
        /// Length the shape expects.
        expected: usize,
        /// Length supplied.
        got: usize,
    },
    /// An output buffer has the wrong length.
    OutputLen {
        /// Length the shape expects.
        expected: usize,
        /// Length supplied.
        got: usize,
    },
    /// A size is zero, larger than [`MAX_DIM`], or the sizes multiply past `usize`.
    BadShape(&'static str),
}

/// The largest size any one dimension (inputs, hidden units, filters, window, options) may
/// have. Keeps every product of sizes far from overflow on 32-bit targets.
pub const MAX_DIM: usize = 4096;

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::ParamLen { expected, got } => {
                write!(f, "expected {expected} parameters, got {got}")
            }
            Error::ScratchLen { expected, got } => {
                write!(f, "scratch buffer needs {expected} values, got {got}")
            }
            Error::InputLen { expected, got } => {
                write!(f, "input has {got} values, expected {expected}")
            }
            Error::OutputLen { expected, got } => {
                write!(f, "output buffer has {got} values, expected {expected}")
            }
            Error::BadShape(what) => write!(f, "invalid shape: {what}"),
        }
    }
}

impl core::error::Error for Error {}

/// The most parameters one model may hold: their count, and their byte size (4 per value),
/// must fit a `u32`, so that no count or offset can overflow even on 16- and 32-bit targets.
pub const MAX_PARAMS: u64 = (u32::MAX / 4) as u64;

/// Parameters of a discriminator-shaped network counted in u64 (no overflow for any sizes).
pub(crate) fn total_params(d: &crate::discriminator::DiscShape) -> Result<u64, Error> {
    let k = crate::layers::KERNEL as u64;
    let (n, o, f1, f2, h, out) = (
        d.window as u64,
        d.obs_dim as u64,
        d.filters[0] as u64,
        d.filters[1] as u64,
        d.hidden as u64,
        d.outputs as u64,
    );
    let total = k * o * f1 + f1 + k * f1 * f2 + f2 + n * f2 * h + h + h * out + out;
    if total > MAX_PARAMS {
        Err(Error::BadShape("network has too many parameters"))
    } else {
        Ok(total)
    }
}

/// Checks that `v` is a usable dimension (1..=[`MAX_DIM`]).
pub(crate) fn check_dim(v: usize, what: &'static str) -> Result<(), Error> {
    if v == 0 || v > MAX_DIM {
        Err(Error::BadShape(what))
    } else {
        Ok(())
    }
}

/// `a * b` or a shape error.
pub(crate) fn mul(a: usize, b: usize) -> Result<usize, Error> {
    a.checked_mul(b).ok_or(Error::BadShape("sizes overflow"))
}

/// Fails unless `got == expected`, naming the mismatch with `make`.
pub(crate) fn expect_len(
    expected: usize,
    got: usize,
    make: fn(usize, usize) -> Error,
) -> Result<(), Error> {
    if expected == got {
        Ok(())
    } else {
        Err(make(expected, got))
    }
}

pub(crate) fn param_len(expected: usize, got: usize) -> Error {
    Error::ParamLen { expected, got }
}
pub(crate) fn input_len(expected: usize, got: usize) -> Error {
    Error::InputLen { expected, got }
}
pub(crate) fn output_len(expected: usize, got: usize) -> Error {
    Error::OutputLen { expected, got }
}

/// Fails unless the scratch buffer holds at least `expected` values.
pub(crate) fn check_scratch(expected: usize, got: usize) -> Result<(), Error> {
    if got >= expected {
        Ok(())
    } else {
        Err(Error::ScratchLen { expected, got })
    }
}
