//! The writer (feature `alloc`): what the trainer calls to save a model, so that the crate
//! that defines the format both writes and reads it.
//!
//! [`encode`] checks the spec with the same rules as [`crate::load`] (it loads its own
//! output before returning it), so a file the trainer writes always loads.

use alloc::string::{String, ToString};
use alloc::vec::Vec;
use core::fmt;

use gairl_core::env::EnvId;
use gairl_core::policy::PolicyShape;
use gairl_core::reward::RewardShape;

use crate::env_desc::{ModelEnv, check_env_name};
use crate::error::{LoadError, Section};
use crate::header::Header;
use crate::model::Model;
use crate::schema;
use crate::wire::{Body, Bytes, EnvWire, MetaWire, Payload, PolicyWire, RewardWire};

/// A policy to write: its shape and its parameters in `gairl-core`'s layout.
#[derive(Debug, Clone, PartialEq)]
pub struct PolicySpec {
    /// Sizes and activation; `obs_dim` and `n_actions` must be the environment's.
    pub shape: PolicyShape,
    /// [`PolicyShape::param_count`] values.
    pub weights: Vec<f32>,
}

/// A reward model to write.
#[derive(Debug, Clone, PartialEq)]
pub struct RewardSpec {
    /// Options, gate, combination, form; `disc.obs_dim` must be the environment's and
    /// `disc.outputs` 1.
    pub shape: RewardShape,
    /// [`RewardShape::param_count`] values: options in order, then the gate.
    pub weights: Vec<f32>,
}

/// Provenance to write.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct MetaSpec {
    /// Training algorithm (at most [`crate::MAX_META_LEN`] bytes).
    pub algorithm: String,
    /// Version of the writing program (at most [`crate::MAX_META_LEN`] bytes).
    pub trainer_version: String,
    /// The training seed.
    pub seed: u64,
    /// Training iterations done.
    pub iterations: u64,
}

/// The environment to write: a registered one, or a user's by name with its sizes.
/// A registered environment that version 1 can name is written as version 1 (the bytes
/// such models always had); any other as version 3.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ModelEnvSpec {
    /// A registered environment.
    Registered(EnvId),
    /// A user's environment.
    User {
        /// Name, by the rule of [`check_env_name`].
        name: String,
        /// Observation length.
        obs_dim: usize,
        /// Number of discrete actions.
        n_actions: usize,
    },
}

impl ModelEnvSpec {
    /// The registered environment, `None` for a user's.
    pub fn id(&self) -> Option<EnvId> {
        self.as_model_env().id()
    }

    /// Observation length.
    pub fn obs_dim(&self) -> usize {
        self.as_model_env().obs_dim()
    }

    /// Number of discrete actions.
    pub fn n_actions(&self) -> usize {
        self.as_model_env().n_actions()
    }

    /// The environment as a loaded model names it.
    pub fn as_model_env(&self) -> ModelEnv<'_> {
        match self {
            ModelEnvSpec::Registered(id) => ModelEnv::Registered(*id),
            ModelEnvSpec::User {
                name,
                obs_dim,
                n_actions,
            } => ModelEnv::User {
                name,
                obs_dim: *obs_dim,
                n_actions: *n_actions,
            },
        }
    }
}

impl From<EnvId> for ModelEnvSpec {
    fn from(id: EnvId) -> Self {
        ModelEnvSpec::Registered(id)
    }
}

impl From<ModelEnv<'_>> for ModelEnvSpec {
    fn from(env: ModelEnv<'_>) -> Self {
        match env {
            ModelEnv::Registered(id) => ModelEnvSpec::Registered(id),
            ModelEnv::User {
                name,
                obs_dim,
                n_actions,
            } => ModelEnvSpec::User {
                name: name.to_string(),
                obs_dim,
                n_actions,
            },
        }
    }
}

/// Everything a model file holds.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelSpec {
    /// The environment.
    pub env: ModelEnvSpec,
    /// The policy, if any.
    pub policy: Option<PolicySpec>,
    /// The reward model, if any.
    pub reward: Option<RewardSpec>,
    /// Provenance.
    pub meta: MetaSpec,
}

/// Why [`encode`] refused a spec.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum EncodeError {
    /// The spec breaks a rule of the format; the error is the one [`crate::load`] would give.
    Invalid(LoadError),
    /// A size does not fit the file's 32-bit fields.
    TooLarge(&'static str),
    /// postcard failed to serialise (not expected with a `Vec` output).
    Serialize,
}

impl fmt::Display for EncodeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            EncodeError::Invalid(e) => write!(f, "invalid model: {e}"),
            EncodeError::TooLarge(what) => write!(f, "{what} does not fit in 32 bits"),
            EncodeError::Serialize => f.write_str("serialisation failed"),
        }
    }
}

impl core::error::Error for EncodeError {}

impl From<LoadError> for EncodeError {
    fn from(e: LoadError) -> Self {
        EncodeError::Invalid(e)
    }
}

fn u32_of(v: usize, what: &'static str) -> Result<u32, EncodeError> {
    u32::try_from(v).map_err(|_| EncodeError::TooLarge(what))
}

fn le_bytes(w: &[f32]) -> Vec<u8> {
    w.iter().flat_map(|v| v.to_le_bytes()).collect()
}

fn env_size(what: &'static str, expected: usize, found: usize) -> Result<(), EncodeError> {
    if expected == found {
        Ok(())
    } else {
        Err(LoadError::EnvMismatch {
            what,
            expected: expected as u64,
            found: found as u64,
        }
        .into())
    }
}

/// Writes a model file: header, then the postcard payload (`FORMAT.md`); version 1 for the
/// environments it can name, else version 3.
pub fn encode(spec: &ModelSpec) -> Result<Vec<u8>, EncodeError> {
    let env = spec.env.as_model_env();
    if let ModelEnv::User { name, .. } = env {
        check_env_name(name)?;
    }
    // The file keeps one obs_dim and n_actions, the environment's: a shape that disagrees
    // would otherwise be silently rewritten.
    if let Some(p) = &spec.policy {
        env_size("policy obs_dim", env.obs_dim(), p.shape.obs_dim)?;
        env_size("policy n_actions", env.n_actions(), p.shape.n_actions)?;
    }
    if let Some(r) = &spec.reward {
        env_size("reward obs_dim", env.obs_dim(), r.shape.disc.obs_dim)?;
        if r.shape.disc.outputs != 1 {
            return Err(LoadError::Shape {
                section: Section::Reward,
                error: gairl_core::Error::BadShape("reward options must have one output"),
            }
            .into());
        }
    }
    let policy_bytes = spec.policy.as_ref().map(|p| le_bytes(&p.weights));
    let reward_bytes = spec.reward.as_ref().map(|r| le_bytes(&r.weights));
    let policy = match (&spec.policy, &policy_bytes) {
        (Some(p), Some(bytes)) => Some(PolicyWire {
            hidden: [
                u32_of(p.shape.hidden[0], "policy hidden[0]")?,
                u32_of(p.shape.hidden[1], "policy hidden[1]")?,
            ],
            activation: p.shape.activation.tag(),
            weights: Bytes(bytes),
        }),
        _ => None,
    };
    let reward = match (&spec.reward, &reward_bytes) {
        (Some(r), Some(bytes)) => {
            let d = &r.shape.disc;
            Some(RewardWire {
                window: u32_of(d.window, "reward window")?,
                filters: [
                    u32_of(d.filters[0], "reward filters[0]")?,
                    u32_of(d.filters[1], "reward filters[1]")?,
                ],
                conv_activation: d.conv_activation.tag(),
                hidden: u32_of(d.hidden, "reward hidden")?,
                options: u32_of(r.shape.options, "reward options")?,
                combine: r.shape.combine.tag(),
                form: r.shape.form.tag(),
                weights: Bytes(bytes),
            })
        }
        _ => None,
    };
    let payload = Body {
        obs_dim: u32_of(env.obs_dim(), "obs_dim")?,
        n_actions: u32_of(env.n_actions(), "n_actions")?,
        meta: MetaWire {
            algorithm: &spec.meta.algorithm,
            trainer_version: &spec.meta.trainer_version,
            seed: spec.meta.seed,
            iterations: spec.meta.iterations,
        },
        policy,
        reward,
    };
    let (body, version, hash) = match env {
        ModelEnv::Registered(id) if schema::env_tag(id) < schema::V1_ENV_TAGS => (
            body_of(payload, schema::env_tag(id))?,
            schema::VERSION,
            schema::SCHEMA_HASH,
        ),
        ModelEnv::Registered(id) => (
            body_of(payload, EnvWire::Registered(schema::env_tag(id)))?,
            schema::VERSION_ENV,
            schema::SCHEMA_V3_HASH,
        ),
        ModelEnv::User { name, .. } => (
            body_of(payload, EnvWire::User(name))?,
            schema::VERSION_ENV,
            schema::SCHEMA_V3_HASH,
        ),
    };
    let header = Header::for_payload_as(&body, version, hash)
        .ok_or(EncodeError::TooLarge("payload length"))?;
    let mut file = Vec::with_capacity(schema::HEADER_LEN + body.len());
    file.extend_from_slice(&header.to_bytes());
    file.extend_from_slice(&body);
    // The reader's rules are the writer's: refuse anything it would refuse.
    crate::load(&file)?;
    Ok(file)
}

/// The postcard bytes of the environment field `env` followed by `body`.
fn body_of<E: serde::Serialize>(body: Body<'_>, env: E) -> Result<Vec<u8>, EncodeError> {
    postcard::to_allocvec(&Payload { env, body }).map_err(|_| EncodeError::Serialize)
}

impl Model<'_> {
    /// The spec that [`encode`] turns back into this file's bytes (a loaded file is in
    /// canonical form, so the round trip is exact).
    pub fn to_spec(&self) -> ModelSpec {
        let floats = |b: &[u8]| -> Vec<f32> {
            b.chunks_exact(4)
                .map(|c| match c {
                    [a, b, c, d] => f32::from_le_bytes([*a, *b, *c, *d]),
                    _ => 0.0,
                })
                .collect()
        };
        ModelSpec {
            env: self.env().into(),
            policy: self.policy().map(|p| PolicySpec {
                shape: *p.shape(),
                weights: floats(p.weights().bytes()),
            }),
            reward: self.reward().map(|r| RewardSpec {
                shape: *r.shape(),
                weights: floats(r.weights().bytes()),
            }),
            meta: MetaSpec {
                algorithm: self.meta().algorithm.to_string(),
                trainer_version: self.meta().trainer_version.to_string(),
                seed: self.meta().seed,
                iterations: self.meta().iterations,
            },
        }
    }
}
