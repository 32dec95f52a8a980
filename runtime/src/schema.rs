//! The constants that identify format version 1: magic, version, header size, the canonical
//! schema description and its hash, the environment tags and the metadata bounds.
//!
//! postcard is not self-describing: a reader built for another payload layout would decode
//! garbage without noticing. The schema hash names the layout a file was written with; any
//! change to [`SCHEMA`] (a field, an encoding, a tag, a weight layout) changes the hash, and
//! a change to the payload also bumps [`VERSION`].

use gairl_core::env::EnvId;

/// The first 8 bytes of every model file.
pub const MAGIC: [u8; 8] = *b"GAIRLMDL";

/// The format version this crate writes and the newest it reads.
pub const VERSION: u16 = 1;

/// Bytes in the fixed header before the payload.
pub const HEADER_LEN: usize = 28;

/// Longest metadata string (algorithm, trainer version), in bytes of UTF-8.
pub const MAX_META_LEN: usize = 64;

/// Canonical description of format version 1, byte for byte as `FORMAT.md` gives it.
/// [`SCHEMA_HASH`] is its FNV-1a 64-bit hash.
pub const SCHEMA: &str = "gairl-model/1;\
header:magic=GAIRLMDL,version:u16le,reserved:u16le=0,schema:u64le,payload_len:u32le,payload_crc32:u32le;\
payload:env:u8,obs_dim:varint32,n_actions:varint32,\
meta{algorithm:str<=64,trainer_version:str<=64,seed:varint64,iterations:varint64},\
policy:option{hidden:(varint32,varint32),activation:u8,weights:bytes<f32le>},\
reward:option{window:varint32,filters:(varint32,varint32),conv_activation:u8,hidden:varint32,\
options:varint32,combine:u8,form:u8,weights:bytes<f32le>};\
tags:env{cartpole-v0=0,cartpole-v1=1,mountaincar-v0=2},\
activation{identity=0,tanh=1,relu=2,sigmoid=3},\
combine{single=0,mixture=1,mixed-logit=2,top1=3},\
form{d=0,d-minus-one=1,log-d=2,neg-log-one-minus-d=3};\
layout:dense=W[in][out]+b[out],conv1d=K[3][in][out]+b[out],\
policy=dense(obs_dim,h0)+dense(h0,h1)+dense(h1,n_actions),\
disc=conv1d(obs_dim,f0)+conv1d(f0,f1)+dense(window*f1,hidden)+dense(hidden,out),\
reward=disc(out=1)*options+[disc(out=options) if options>1]";

/// FNV-1a, 64-bit: offset basis `0xcbf29ce484222325`, prime `0x100000001b3`, one byte at a
/// time (`h = (h ^ byte) * prime`, wrapping).
pub const fn fnv1a64(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let mut i = 0;
    while i < bytes.len() {
        h ^= bytes[i] as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
        i += 1;
    }
    h
}

/// The schema hash stored in every version-1 header.
pub const SCHEMA_HASH: u64 = fnv1a64(SCHEMA.as_bytes());

/// The environment's tag in the payload (the order of [`EnvId::ALL`]).
pub const fn env_tag(env: EnvId) -> u8 {
    match env {
        EnvId::CartPoleV0 => 0,
        EnvId::CartPoleV1 => 1,
        EnvId::MountainCarV0 => 2,
    }
}

/// Inverse of [`env_tag`].
pub const fn env_from_tag(tag: u8) -> Option<EnvId> {
    match tag {
        0 => Some(EnvId::CartPoleV0),
        1 => Some(EnvId::CartPoleV1),
        2 => Some(EnvId::MountainCarV0),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use gairl_core::math::Activation;
    use gairl_core::reward::{Combine, RewardForm};

    #[test]
    fn fnv_reference_values() {
        // Published FNV-1a 64 test vectors.
        assert_eq!(fnv1a64(b""), 0xcbf2_9ce4_8422_2325);
        assert_eq!(fnv1a64(b"a"), 0xaf63_dc4c_8601_ec8c);
        assert_eq!(fnv1a64(b"foobar"), 0x8594_4171_f739_67e8);
    }

    /// The tags written in [`SCHEMA`] are the core's: a change in the core must show here.
    #[test]
    fn core_tags_match_the_schema() {
        let acts = [
            (Activation::Identity, 0),
            (Activation::Tanh, 1),
            (Activation::Relu, 2),
            (Activation::Sigmoid, 3),
        ];
        for (a, t) in acts {
            assert_eq!(a.tag(), t);
        }
        let combines = [
            (Combine::Single, 0),
            (Combine::Mixture, 1),
            (Combine::MixedLogit, 2),
            (Combine::Top1, 3),
        ];
        for (c, t) in combines {
            assert_eq!(c.tag(), t);
        }
        let forms = [
            (RewardForm::D, 0),
            (RewardForm::DMinusOne, 1),
            (RewardForm::LogD, 2),
            (RewardForm::NegLogOneMinusD, 3),
        ];
        for (f, t) in forms {
            assert_eq!(f.tag(), t);
        }
        for (i, env) in EnvId::ALL.into_iter().enumerate() {
            assert_eq!(usize::from(env_tag(env)), i);
            assert_eq!(env_from_tag(env_tag(env)), Some(env));
        }
        assert_eq!(env_from_tag(3), None);
    }
}
