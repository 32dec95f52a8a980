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

/// The whole payload; its `env` field is a tag (`u8`, version 1) or an [`EnvWire`]
/// (version 3).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub(crate) struct Payload<'a, E = u8> {
    pub env: E,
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
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub(crate) enum EnvWire<'a> {
    /// A registered environment's tag.
    Registered(u8),
    /// A user environment's name.
    User(&'a str),
}

/// The on-disk length of a payload's environment field, in canonical form.
pub(crate) trait EnvField {
    /// Bytes of the field's minimal encoding.
    fn canonical_len(&self) -> usize;
}

impl EnvField for u8 {
    fn canonical_len(&self) -> usize {
        1
    }
}

impl EnvField for EnvWire<'_> {
    fn canonical_len(&self) -> usize {
        match self {
            EnvWire::Registered(_) => 1 + 1,
            EnvWire::User(name) => 1 + bytes_len(name.len()),
        }
    }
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

/// Bytes of the minimal LEB128 varint of `v`.
const fn varint_len(v: u64) -> usize {
    let mut n = 1;
    let mut v = v >> 7;
    while v != 0 {
        n += 1;
        v >>= 7;
    }
    n
}

/// A byte string's length on disk: its minimal count, then the bytes.
const fn bytes_len(n: usize) -> usize {
    varint_len(n as u64) + n
}

/// The length of `p`'s canonical (minimal-varint) encoding.
fn canonical_len<E: EnvField>(p: &Payload<'_, E>) -> usize {
    let v = |x: u32| varint_len(x as u64);
    let m = &p.meta;
    let mut n = p.env.canonical_len() + v(p.obs_dim) + v(p.n_actions);
    n += bytes_len(m.algorithm.len()) + bytes_len(m.trainer_version.len());
    n += varint_len(m.seed) + varint_len(m.iterations);
    n += 2; // the two option tags
    if let Some(w) = &p.policy {
        n += v(w.hidden[0]) + v(w.hidden[1]) + 1 + bytes_len(w.weights.0.len());
    }
    if let Some(w) = &p.reward {
        n += v(w.window) + v(w.filters[0]) + v(w.filters[1]) + 1 + v(w.hidden) + v(w.options);
        n += 2 + bytes_len(w.weights.0.len());
    }
    n
}

/// Whether `payload`, which decoded to `p` with nothing left over, is `p`'s canonical
/// encoding. Only varints can be longer than they need (every other field is raw bytes or
/// a one-byte tag), and a longer varint decodes to the same value, so the payload is
/// canonical exactly when its length is the minimal one: no re-encoding needed (which
/// linked postcard's serializer into every firmware).
pub(crate) fn is_canonical<E: EnvField>(p: &Payload<'_, E>, payload: &[u8]) -> bool {
    canonical_len(p) == payload.len()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn varint_lengths_are_minimal_leb128() {
        let mut buf = [0u8; 10];
        let edges = (0..64).flat_map(|b| [(1u64 << b) - 1, 1u64 << b, (1u64 << b) + 1]);
        for v in edges.chain([u64::MAX]) {
            // postcard's own encoder writes the minimal form.
            let n = postcard::to_slice(&v, &mut buf).unwrap().len();
            assert_eq!(varint_len(v), n, "{v:#x}");
        }
        assert_eq!(bytes_len(300), 2 + 300);
    }

    #[test]
    fn env_field_lengths_are_postcards() {
        let mut buf = [0u8; 80];
        let long = [b'x'; 70];
        let long = core::str::from_utf8(&long).unwrap();
        for e in [
            EnvWire::Registered(3),
            EnvWire::User("motor"),
            EnvWire::User(long),
        ] {
            let n = postcard::to_slice(&e, &mut buf).unwrap().len();
            assert_eq!(e.canonical_len(), n, "{e:?}");
        }
    }
}
