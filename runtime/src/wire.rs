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

/// The whole payload: the environment field, a tag (`u8`, version 1) or an [`EnvWire`]
/// (version 3), then the [`Body`] every version shares. postcard writes a nested struct as
/// its fields one after the other, so this is the flat field list of `FORMAT.md`. The
/// reader decodes the two parts one after the other, so that one copy of the body's
/// decoder serves both versions (a generic payload linked two into every firmware).
#[cfg(feature = "alloc")]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub(crate) struct Payload<E, B> {
    pub env: E,
    pub body: B,
}

/// Everything after the payload's environment field.
// Decoded by `crate::decode` (postcard's decoder only in its tests, to compare).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[cfg_attr(test, derive(Deserialize))]
pub(crate) struct Body<'a> {
    pub obs_dim: u32,
    pub n_actions: u32,
    #[serde(borrow)]
    pub meta: MetaWire<'a>,
    #[serde(borrow)]
    pub policy: Option<PolicyWire<'a>>,
    #[serde(borrow)]
    pub reward: Option<RewardWire<'a>>,
}

/// Version 3's environment field: postcard's enum (variant index as a varint, then the
/// variant's content).
// Decoded by `crate::decode` (postcard's decoder only in its tests, to compare).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[cfg_attr(test, derive(Deserialize))]
pub(crate) enum EnvWire<'a> {
    /// A registered environment's tag.
    Registered(u8),
    /// A user environment's name.
    User(&'a str),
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
// Decoded by `crate::decode` (postcard's decoder only in its tests, to compare).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[cfg_attr(test, derive(Deserialize))]
pub(crate) struct PolicyWire<'a> {
    pub hidden: [u32; 2],
    pub activation: u8,
    /// Version 4's head, between the activation and the weights; versions 1 and 3 have
    /// none (their policies are categorical), so it is not part of their encoding: the
    /// version-4 writer serialises [`PolicyWireV4`] instead.
    #[serde(skip)]
    pub head: HeadWire<'a>,
    #[serde(borrow)]
    pub weights: Bytes<'a>,
}

/// The policy head of versions 4 and 5: postcard's enum (variant index as a varint, then its fields).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub(crate) enum HeadWire<'a> {
    /// Softmax over `n_actions` logits (the only head of versions 1 and 3).
    #[default]
    Categorical,
    /// Diagonal Gaussian: `action_dim` means, then the action bounds (f32 per dimension).
    Gaussian {
        action_dim: u32,
        #[serde(borrow)]
        low: Bytes<'a>,
        #[serde(borrow)]
        high: Bytes<'a>,
    },
    /// Version 5's options policy: `heads` categorical heads sharing parameters as the
    /// layout tag says ([`gairl_core::policy_options::Layout::tag`]).
    Options { layout: u8, heads: u32 },
}

/// Version 4's policy section as the writer serialises it ([`PolicyWire`] with its head).
#[cfg(feature = "alloc")]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub(crate) struct PolicyWireV4<'a> {
    pub hidden: [u32; 2],
    pub activation: u8,
    pub head: HeadWire<'a>,
    pub weights: Bytes<'a>,
}

/// Version 4's body as the writer serialises it ([`Body`] with [`PolicyWireV4`]).
#[cfg(feature = "alloc")]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub(crate) struct BodyV4<'a> {
    pub obs_dim: u32,
    pub n_actions: u32,
    pub meta: MetaWire<'a>,
    pub policy: Option<PolicyWireV4<'a>>,
    pub reward: Option<RewardWire<'a>>,
}

/// The reward section (its `obs_dim` is the payload's, each option has one output).
// Decoded by `crate::decode` (postcard's decoder only in its tests, to compare).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[cfg_attr(test, derive(Deserialize))]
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
