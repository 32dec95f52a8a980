//! The version-2 (int8) payload exactly as it is on disk. The same structs serve the
//! encoder and the decoder. Every tensor is a postcard byte string: int8 one byte per
//! value, int32 and f32 four bytes little-endian.
//!
//! A reward model's networks (options `0..Ω`, then the gate when Ω > 1) are stacked: each
//! tensor holds every network's values back to back, network 0 first.

use serde::{Deserialize, Serialize};

use crate::wire::MetaWire;

/// The whole int8 payload.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct QPayload<'a> {
    /// Environment tag (`FORMAT.md` section 6).
    pub env: u8,
    /// Observation length (must be the environment's).
    pub obs_dim: u32,
    /// Actions (must be the environment's).
    pub n_actions: u32,
    /// Provenance.
    #[serde(borrow)]
    pub meta: QMeta<'a>,
    /// The int8 policy, if any.
    #[serde(borrow)]
    pub policy: Option<QPolicyWire<'a>>,
    /// The int8 reward model, if any.
    #[serde(borrow)]
    pub reward: Option<QRewardWire<'a>>,
}

/// Provenance, as in version 1.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct QMeta<'a> {
    /// Training algorithm.
    pub algorithm: &'a str,
    /// Writer's version.
    pub trainer_version: &'a str,
    /// Training seed.
    pub seed: u64,
    /// Training iterations.
    pub iterations: u64,
}

impl<'a> QMeta<'a> {
    pub(crate) fn as_v1(self) -> MetaWire<'a> {
        MetaWire {
            algorithm: self.algorithm,
            trainer_version: self.trainer_version,
            seed: self.seed,
            iterations: self.iterations,
        }
    }
}

/// A tensor: a postcard byte string borrowed from the file.
pub use crate::wire::Bytes as Tensor;

/// The observation quantiser.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct QInputWire<'a> {
    /// `1 / scale` per observation value (f32), positive and finite.
    #[serde(borrow)]
    pub inv_scale: Tensor<'a>,
    /// Zero point per observation value (int8).
    #[serde(borrow)]
    pub zp: Tensor<'a>,
}

/// A hidden layer (dense or conv) of every stacked network.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct QHiddenWire<'a> {
    /// Input zero points (int8): per input (dense) or input channel (conv), per network.
    #[serde(borrow)]
    pub in_zp: Tensor<'a>,
    /// Weights (int8), the float layout, per network.
    #[serde(borrow)]
    pub weights: Tensor<'a>,
    /// Biases (int32) per output.
    #[serde(borrow)]
    pub bias: Tensor<'a>,
    /// Multipliers (int32, `1..=2^31-1`) per output.
    #[serde(borrow)]
    pub mult: Tensor<'a>,
    /// Shifts (int8, `-31..=30`) per output.
    #[serde(borrow)]
    pub shift: Tensor<'a>,
    /// Output zero point (int8), one per network.
    #[serde(borrow)]
    pub zp: Tensor<'a>,
    /// Activation tables (int8): 256 per network for tanh and sigmoid, empty otherwise.
    #[serde(borrow)]
    pub table: Tensor<'a>,
}

/// The last layer of every stacked network: dequantised to f32.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct QFinalWire<'a> {
    /// Input zero points (int8), one per input, per network.
    #[serde(borrow)]
    pub in_zp: Tensor<'a>,
    /// Weights (int8).
    #[serde(borrow)]
    pub weights: Tensor<'a>,
    /// Biases (int32) per output.
    #[serde(borrow)]
    pub bias: Tensor<'a>,
    /// Scale per output (f32), positive and finite: `y = (acc as f32) * scale`.
    #[serde(borrow)]
    pub scale: Tensor<'a>,
}

/// The int8 policy section.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct QPolicyWire<'a> {
    /// Hidden units.
    pub hidden: [u32; 2],
    /// Hidden activation tag.
    pub activation: u8,
    /// Observation quantiser.
    #[serde(borrow)]
    pub input: QInputWire<'a>,
    /// The two hidden layers.
    #[serde(borrow)]
    pub layers: [QHiddenWire<'a>; 2],
    /// The logits layer.
    #[serde(borrow)]
    pub out: QFinalWire<'a>,
}

/// The int8 reward section.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct QRewardWire<'a> {
    /// Window length.
    pub window: u32,
    /// Filters of the two convolutions.
    pub filters: [u32; 2],
    /// Conv activation tag.
    pub conv_activation: u8,
    /// Dense hidden units (ReLU).
    pub hidden: u32,
    /// Options Ω.
    pub options: u32,
    /// Combine tag.
    pub combine: u8,
    /// Form tag.
    pub form: u8,
    /// Observation quantiser (shared by every network).
    #[serde(borrow)]
    pub input: QInputWire<'a>,
    /// Conv 1, conv 2, dense 1 of every network.
    #[serde(borrow)]
    pub layers: [QHiddenWire<'a>; 3],
    /// The output layers: options' (one output each), then the gate's (Ω outputs).
    #[serde(borrow)]
    pub out: QFinalWire<'a>,
}

/// Whether `payload` is the canonical postcard encoding of `p`.
pub(crate) fn is_canonical(p: &QPayload<'_>, payload: &[u8]) -> bool {
    postcard::serialize_with_flavor(p, Compare::new(payload)).unwrap_or(false)
}

/// A postcard output that compares what it is given with existing bytes instead of
/// storing them: re-encoding a decoded payload through it tells, without allocating,
/// whether the file was in canonical form.
pub(crate) struct Compare<'a> {
    rest: &'a [u8],
    same: bool,
}

impl<'a> Compare<'a> {
    pub fn new(expected: &'a [u8]) -> Self {
        Compare {
            rest: expected,
            same: true,
        }
    }
}

impl postcard::ser_flavors::Flavor for Compare<'_> {
    /// `true` when the output equalled the expected bytes exactly.
    type Output = bool;

    fn try_extend(&mut self, data: &[u8]) -> postcard::Result<()> {
        match self.rest.split_at_checked(data.len()) {
            Some((head, tail)) if head == data => self.rest = tail,
            _ => {
                self.same = false;
                self.rest = &[];
            }
        }
        Ok(())
    }

    fn try_push(&mut self, data: u8) -> postcard::Result<()> {
        self.try_extend(&[data])
    }

    fn finalize(self) -> postcard::Result<bool> {
        Ok(self.same && self.rest.is_empty())
    }
}
