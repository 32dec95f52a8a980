//! The int8 path: quantised policies and reward models for parts without a fast FPU.
//!
//! * Weights: symmetric int8 per output channel (a scale per output, zero point 0), in the
//!   float layers' layouts; biases int32 in the accumulator's scale.
//! * Activations: int8 with a zero point per tensor (per input value for the observation).
//! * Accumulators: int32 ([`linear`]), requantised to int8 by a multiplier and a shift with
//!   TFLite Micro's single rounding ([`requant`]); tanh and sigmoid are 256-entry tables
//!   indexed by the int8 pre-activation; ReLU is a clamp at the zero point.
//! * Observations enter through [`QInput`] (one f32 multiply, `roundf`, per value); the
//!   last layer of every network is dequantised to f32 (one multiply per output), and what
//!   follows is the float path's: argmax, softmax, reward forms, combination.
//!
//! Everything between the input and the last layer is integer arithmetic, so the bits are
//! the same on every target by construction; the few f32 operations are single IEEE
//! operations and the core's own functions, as on the float path.
//!
//! The views borrow their tensors as bytes (in place in a model file); the runtime's loader
//! checks every length, scale, multiplier, shift and table before building one. Wrong
//! lengths only give wrong numbers here: nothing panics.

pub mod linear;
pub mod policy;
pub mod requant;
pub mod reward;

pub use linear::{QLinear, QOutput};
pub use policy::QPolicy;
pub use reward::QDisc;

use linear::{i8_at, u32_at};

/// The observation quantiser: per observation value, an f32 inverse scale and an int8 zero
/// point ([`requant::quantize_input`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct QInput<'a> {
    /// `1 / scale` per value (f32 LE), positive and finite.
    pub inv_scale: &'a [u8],
    /// Zero point per value (int8).
    pub zp: &'a [u8],
}

impl QInput<'_> {
    /// Quantises `x`, one or more observations back to back (a window), into `out`.
    pub fn quantize(&self, x: &[f32], out: &mut [i8]) {
        let d = self.zp.len().max(1);
        for (xs, os) in x.chunks(d).zip(out.chunks_mut(d)) {
            for (i, (o, &v)) in os.iter_mut().zip(xs).enumerate() {
                let inv = f32::from_bits(u32_at(self.inv_scale, i));
                *o = requant::quantize_input(v, inv, i8_at(self.zp, i));
            }
        }
    }
}

/// The caller's buffers for one int8 evaluation (sizes: [`policy::scratch_lens`],
/// [`reward::scratch_lens`]).
#[derive(Debug)]
pub struct Scratch<'s> {
    /// Quantised input and hidden activations.
    pub i8s: &'s mut [i8],
    /// Accumulators of the widest layer.
    pub acc: &'s mut [i32],
    /// Logits and probabilities (policy) or gate logits, `z` and `g` (reward).
    pub f32s: &'s mut [f32],
}

/// The first `n` values of `v` (all of it if shorter).
fn first<T>(v: &mut [T], n: usize) -> &mut [T] {
    let n = n.min(v.len());
    &mut v[..n]
}
