//! The constants that identify format versions 1, 3, 4 and 5 (the f32 formats): magic, versions,
//! header size, the canonical schema descriptions and their hashes, the environment tags
//! and the metadata bounds.
//!
//! postcard is not self-describing: a reader built for another payload layout would decode
//! garbage without noticing. The schema hash names the layout a file was written with; any
//! change to [`SCHEMA`] (a field, an encoding, a tag, a weight layout) changes the hash, and
//! a change to the payload also bumps [`VERSION`].

use gairl_core::env::EnvId;

/// The first 8 bytes of every model file.
pub const MAGIC: [u8; 8] = *b"GAIRLMDL";

/// The f32 format version written for the environments it can name ([`V1_ENV_TAGS`]):
/// every such model keeps the bytes it always had.
pub const VERSION: u16 = 1;

/// The f32 format version with an environment descriptor (a registered tag, or a user
/// environment's name), written only for environments version 1 cannot name.
pub const VERSION_ENV: u16 = 3;

/// Environment tags below this one are the ones versions 1 and 2 can hold.
pub const V1_ENV_TAGS: u8 = 3;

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

/// Canonical description of format version 3, byte for byte as `FORMAT.md` gives it: version
/// 1's with the environment field a descriptor, Acrobot-v1's tag and the name rule.
pub const SCHEMA_V3: &str = "gairl-model/3;\
header:magic=GAIRLMDL,version:u16le=3,reserved:u16le=0,schema:u64le,payload_len:u32le,payload_crc32:u32le;\
payload:env:enum{registered(tag:u8)=0,user(name:str<=64)=1},obs_dim:varint32,n_actions:varint32,\
meta{algorithm:str<=64,trainer_version:str<=64,seed:varint64,iterations:varint64},\
policy:option{hidden:(varint32,varint32),activation:u8,weights:bytes<f32le>},\
reward:option{window:varint32,filters:(varint32,varint32),conv_activation:u8,hidden:varint32,\
options:varint32,combine:u8,form:u8,weights:bytes<f32le>};\
tags:env{cartpole-v0=0,cartpole-v1=1,mountaincar-v0=2,acrobot-v1=3},\
activation{identity=0,tanh=1,relu=2,sigmoid=3},\
combine{single=0,mixture=1,mixed-logit=2,top1=3},\
form{d=0,d-minus-one=1,log-d=2,neg-log-one-minus-d=3};\
name:user=[A-Za-z0-9._-]{1,64},not-a-registered-name-in-any-case;\
layout:version-1";

/// The schema hash stored in every version-3 header.
pub const SCHEMA_V3_HASH: u64 = fnv1a64(SCHEMA_V3.as_bytes());

/// The f32 format version whose policy section names its action head (categorical or
/// diagonal Gaussian), with every registered environment's tag: written only for a
/// Gaussian policy or a continuous environment.
pub const VERSION_GAUSSIAN: u16 = 4;

/// Canonical description of format version 4, byte for byte as `FORMAT.md` gives it:
/// version 3's with the policy's head between its activation and its weights and the
/// continuous environments' tags.
pub const SCHEMA_V4: &str = "gairl-model/4;\
header:magic=GAIRLMDL,version:u16le=4,reserved:u16le=0,schema:u64le,payload_len:u32le,payload_crc32:u32le;\
payload:env:enum{registered(tag:u8)=0,user(name:str<=64)=1},obs_dim:varint32,n_actions:varint32,\
meta{algorithm:str<=64,trainer_version:str<=64,seed:varint64,iterations:varint64},\
policy:option{hidden:(varint32,varint32),activation:u8,\
head:enum{categorical=0,gaussian(action_dim:varint32,low:bytes<f32le>,high:bytes<f32le>)=1},\
weights:bytes<f32le>},\
reward:option{window:varint32,filters:(varint32,varint32),conv_activation:u8,hidden:varint32,\
options:varint32,combine:u8,form:u8,weights:bytes<f32le>};\
tags:env{cartpole-v0=0,cartpole-v1=1,mountaincar-v0=2,acrobot-v1=3,pendulum-v1=4,\
mountaincar-continuous-v0=5},\
activation{identity=0,tanh=1,relu=2,sigmoid=3},\
combine{single=0,mixture=1,mixed-logit=2,top1=3},\
form{d=0,d-minus-one=1,log-d=2,neg-log-one-minus-d=3};\
name:user=[A-Za-z0-9._-]{1,64},not-a-registered-name-in-any-case,n_actions=0-if-continuous;\
layout:version-1,gaussian=dense(obs_dim,h0)+dense(h0,h1)+dense(h1,action_dim)+log_std[action_dim];\
act:mean=clip(mu,low,high),sampled=clip(mu+expf(log_std)*z,low,high)";

/// The schema hash stored in every version-4 header.
pub const SCHEMA_V4_HASH: u64 = fnv1a64(SCHEMA_V4.as_bytes());

/// The f32 format version whose policy head may also be an options policy (Ω categorical
/// heads picked by the reward's top-1 gate): written only for an options policy.
pub const VERSION_OPTIONS: u16 = 5;

/// Canonical description of format version 5, byte for byte as `FORMAT.md` gives it:
/// version 4's with a third head variant, the options policy, its layout tags, the
/// parameter layouts of its heads and the selection rule.
pub const SCHEMA_V5: &str = "gairl-model/5;\
header:magic=GAIRLMDL,version:u16le=5,reserved:u16le=0,schema:u64le,payload_len:u32le,payload_crc32:u32le;\
payload:version-4,\
head:enum{categorical=0,gaussian(action_dim:varint32,low:bytes<f32le>,high:bytes<f32le>)=1,\
options(layout:u8,heads:varint32)=2};\
tags:version-4,layout{separate=0,shared=1};\
layout:version-4,options.separate=policy*heads,\
options.shared=dense(obs_dim,h0)+dense(h0,h1)+dense(h1,n_actions)*heads;\
act:options=policy[k](obs_t),k=argmax(softmax(gate(window_t))),first-on-ties,\
reward.combine=top1,reward.options=heads";

/// The schema hash stored in every version-5 header.
pub const SCHEMA_V5_HASH: u64 = fnv1a64(SCHEMA_V5.as_bytes());

/// The environment's tag in the payload (the order of [`EnvId::ALL`]); versions 1 and 2
/// hold only the tags below [`V1_ENV_TAGS`], version 3 those [`env_from_tag`] reads, version
/// 4 (the only one with the continuous environments, tags 4 and 5) [`env_from_v4_tag`].
pub const fn env_tag(env: EnvId) -> u8 {
    match env {
        EnvId::CartPoleV0 => 0,
        EnvId::CartPoleV1 => 1,
        EnvId::MountainCarV0 => 2,
        EnvId::AcrobotV1 => 3,
        EnvId::PendulumV1 => 4,
        EnvId::MountainCarContinuousV0 => 5,
    }
}

/// Inverse of [`env_tag`] for every registered tag (version 4 reads them all).
pub const fn env_from_v4_tag(tag: u8) -> Option<EnvId> {
    match tag {
        4 => Some(EnvId::PendulumV1),
        5 => Some(EnvId::MountainCarContinuousV0),
        _ => env_from_tag(tag),
    }
}

/// Inverse of [`env_tag`] for the discrete environments (as version 3 reads them).
pub const fn env_from_tag(tag: u8) -> Option<EnvId> {
    match tag {
        0 => Some(EnvId::CartPoleV0),
        1 => Some(EnvId::CartPoleV1),
        2 => Some(EnvId::MountainCarV0),
        3 => Some(EnvId::AcrobotV1),
        _ => None,
    }
}

/// [`env_from_tag`] as versions 1 and 2 read it: the tags below [`V1_ENV_TAGS`] only.
pub const fn env_from_v1_tag(tag: u8) -> Option<EnvId> {
    if tag < V1_ENV_TAGS {
        env_from_tag(tag)
    } else {
        None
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
        }
        for env in EnvId::DISCRETE {
            assert_eq!(env_from_tag(env_tag(env)), Some(env));
        }
        // The continuous environments' tags are reserved: version 3 reads none of them.
        assert_eq!(env_from_tag(env_tag(EnvId::PendulumV1)), None);
        assert_eq!(env_from_tag(4), None);
        assert_eq!(env_from_v1_tag(3), None);
        assert_eq!(env_from_v1_tag(2), Some(EnvId::MountainCarV0));
        assert_ne!(SCHEMA_V3_HASH, SCHEMA_HASH);
        for env in EnvId::ALL {
            assert_eq!(env_from_v4_tag(env_tag(env)), Some(env));
        }
        assert_eq!(env_from_v4_tag(6), None);
        assert_ne!(SCHEMA_V4_HASH, SCHEMA_V3_HASH);
        assert_ne!(SCHEMA_V5_HASH, SCHEMA_V4_HASH);
    }
}
