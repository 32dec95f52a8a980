//! Shared by the integration tests: deterministic weights, model specs, file surgery.
#![allow(dead_code)]

use gairl_core::discriminator::DiscShape;
use gairl_core::env::EnvId;
use gairl_core::math::Activation;
use gairl_core::policy::PolicyShape;
use gairl_core::reward::{Combine, RewardForm, RewardShape};
use gairl_runtime::{HEADER_LEN, Header, MetaSpec, ModelSpec, PolicySpec, RewardSpec, encode};

/// splitmix64: deterministic, good enough for weights and garbage.
pub struct Gen(pub u64);

impl Gen {
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1) with 24 bits.
    pub fn unit(&mut self) -> f32 {
        (self.next_u64() >> 40) as f32 / 16_777_216.0
    }

    /// `n` weights uniform in `[-scale, scale)`.
    pub fn weights(&mut self, n: usize, scale: f32) -> Vec<f32> {
        (0..n).map(|_| (self.unit() * 2.0 - 1.0) * scale).collect()
    }
}

pub fn meta() -> MetaSpec {
    MetaSpec {
        algorithm: "gairl".into(),
        trainer_version: "test".into(),
        seed: 7,
        iterations: 3,
    }
}

pub fn policy_spec(env: EnvId, hidden: [usize; 2], act: Activation, seed: u64) -> PolicySpec {
    let shape = PolicyShape {
        obs_dim: env.obs_dim(),
        hidden,
        n_actions: env.n_actions(),
        activation: act,
    };
    let weights = Gen(seed).weights(shape.param_count(), 0.5);
    PolicySpec { shape, weights }
}

pub fn reward_shape(
    env: EnvId,
    window: usize,
    options: usize,
    combine: Combine,
    form: RewardForm,
) -> RewardShape {
    RewardShape {
        disc: DiscShape::paper(window, env.obs_dim()),
        options,
        combine,
        form,
    }
}

pub fn reward_spec(shape: RewardShape, seed: u64) -> RewardSpec {
    let weights = Gen(seed).weights(shape.param_count(), 0.3);
    RewardSpec { shape, weights }
}

/// A small CartPole model with both networks: 4-3-2-2 policy, window-2 reward of 2 options.
pub fn tiny_spec() -> ModelSpec {
    let env = EnvId::CartPoleV1;
    let mut shape = reward_shape(env, 2, 2, Combine::Mixture, RewardForm::D);
    shape.disc.filters = [1, 1];
    shape.disc.hidden = 2;
    ModelSpec {
        options: None,
        gaussian: None,
        env: env.into(),
        policy: Some(policy_spec(env, [3, 2], Activation::Tanh, 1)),
        reward: Some(reward_spec(shape, 2)),
        meta: meta(),
    }
}

pub fn tiny_file() -> Vec<u8> {
    encode(&tiny_spec()).unwrap()
}

/// The payload of a file.
pub fn payload(file: &[u8]) -> Vec<u8> {
    file[HEADER_LEN..].to_vec()
}

/// A file around `payload` with a correct header (length and CRC-32 recomputed).
pub fn with_header(payload: &[u8]) -> Vec<u8> {
    let mut f = Header::for_payload(payload).unwrap().to_bytes().to_vec();
    f.extend_from_slice(payload);
    f
}

/// [`with_header`] for a version-3 payload.
pub fn with_v3_header(payload: &[u8]) -> Vec<u8> {
    let h = Header::for_payload_as(
        payload,
        gairl_runtime::VERSION_ENV,
        gairl_runtime::SCHEMA_V3_HASH,
    );
    let mut f = h.unwrap().to_bytes().to_vec();
    f.extend_from_slice(payload);
    f
}

/// Offsets inside the payload of [`tiny_file`] (all varints there are one byte).
pub mod at {
    /// env tag, obs_dim, n_actions.
    pub const ENV: usize = 0;
    pub const OBS_DIM: usize = 1;
    pub const N_ACTIONS: usize = 2;
    /// Length byte of the algorithm string ("gairl").
    pub const ALGORITHM_LEN: usize = 3;
    /// Length byte of the trainer version ("test").
    pub const VERSION_LEN: usize = 4 + 5;
    /// seed, iterations.
    pub const SEED: usize = VERSION_LEN + 1 + 4;
    /// The policy's option tag, hidden sizes, activation.
    pub const POLICY_TAG: usize = SEED + 2;
    pub const POLICY_HIDDEN0: usize = POLICY_TAG + 1;
    pub const POLICY_ACTIVATION: usize = POLICY_TAG + 3;
    /// Varint length of the policy weights (4-3-2-2: 15 + 8 + 6 = 29 values, 116 bytes).
    pub const POLICY_WEIGHTS_LEN: usize = POLICY_TAG + 4;
    pub const POLICY_WEIGHTS: usize = POLICY_WEIGHTS_LEN + 1;
    pub const POLICY_WEIGHT_COUNT: usize = 29;
    /// The reward's option tag and fields.
    pub const REWARD_TAG: usize = POLICY_WEIGHTS + 4 * POLICY_WEIGHT_COUNT;
    pub const REWARD_WINDOW: usize = REWARD_TAG + 1;
    pub const REWARD_CONV_ACTIVATION: usize = REWARD_TAG + 4;
    pub const REWARD_OPTIONS: usize = REWARD_TAG + 6;
    pub const REWARD_COMBINE: usize = REWARD_TAG + 7;
    pub const REWARD_FORM: usize = REWARD_TAG + 8;
    pub const REWARD_WEIGHTS_LEN: usize = REWARD_TAG + 9;
}
