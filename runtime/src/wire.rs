//! The postcard payload exactly as it is on disk: integers, tags and borrowed byte strings,
//! before any meaning is checked. The same structs serve the encoder and the decoder, so
//! the two cannot drift apart. Field order is the file's order (`FORMAT.md`).

use serde::{Deserialize, Deserializer, Serialize, Serializer};

/// A postcard byte string (varint length, then the bytes), borrowed from the file.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Bytes<'a>(pub &'a [u8]);

impl Serialize for Bytes<'_> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_bytes(self.0)
    }
}

impl<'de: 'a, 'a> Deserialize<'de> for Bytes<'a> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        <&'a [u8]>::deserialize(d).map(Bytes)
    }
}

/// The whole payload.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub(crate) struct Payload<'a> {
    pub env: u8,
    pub obs_dim: u32,
    pub n_actions: u32,
    #[serde(borrow)]
    pub meta: MetaWire<'a>,
    #[serde(borrow)]
    pub policy: Option<PolicyWire<'a>>,
    #[serde(borrow)]
    pub reward: Option<RewardWire<'a>>,
}

/// Provenance.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub(crate) struct MetaWire<'a> {
    pub algorithm: &'a str,
    pub trainer_version: &'a str,
    pub seed: u64,
    pub iterations: u64,
}

/// The policy section (its `obs_dim` and `n_actions` are the payload's).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub(crate) struct PolicyWire<'a> {
    pub hidden: [u32; 2],
    pub activation: u8,
    #[serde(borrow)]
    pub weights: Bytes<'a>,
}

/// The reward section (its `obs_dim` is the payload's, each option has one output).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub(crate) struct RewardWire<'a> {
    pub window: u32,
    pub filters: [u32; 2],
    pub conv_activation: u8,
    pub hidden: u32,
    pub options: u32,
    pub combine: u8,
    pub form: u8,
    #[serde(borrow)]
    pub weights: Bytes<'a>,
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

/// Whether `payload` is the canonical postcard encoding of `p`.
pub(crate) fn is_canonical(p: &Payload<'_>, payload: &[u8]) -> bool {
    postcard::serialize_with_flavor(p, Compare::new(payload)).unwrap_or(false)
}
