//! The writer (feature `alloc`): what the trainer calls to save a model, so that the crate
//! that defines the format both writes and reads it.
//!
//! [`encode`] checks the spec with the same rules as [`crate::load`] (it loads its own
//! output before returning it), so a file the trainer writes always loads.

use alloc::string::{String, ToString};
use alloc::vec::Vec;
use core::fmt;

use gairl_core::env::EnvId;
use gairl_core::gaussian::GaussianShape;
use gairl_core::policy::PolicyShape;
use gairl_core::policy_options::OptionsShape;
use gairl_core::reward::RewardShape;

use crate::env_desc::{ModelEnv, check_env_name};
use crate::error::{LoadError, Section};
use crate::header::Header;
use crate::model::Model;
use crate::schema;
use crate::wire::{
    Body, BodyV4, Bytes, EnvWire, HeadWire, MetaWire, Payload, PolicyWire, PolicyWireV4, RewardWire,
};

/// A policy to write: its shape and its parameters in `gairl-core`'s layout.
#[derive(Debug, Clone, PartialEq)]
pub struct PolicySpec {
    /// Sizes and activation; `obs_dim` and `n_actions` must be the environment's.
    pub shape: PolicyShape,
    /// [`PolicyShape::param_count`] values.
    pub weights: Vec<f32>,
}

/// A diagonal Gaussian (continuous-action) policy to write: format version 4.
#[derive(Debug, Clone, PartialEq)]
pub struct GaussianSpec {
    /// Sizes, activation, action dimension; `obs_dim` (and, for a registered environment,
    /// `action_dim`) must be the environment's.
    pub shape: GaussianShape,
    /// [`GaussianShape::param_count`] values: the mean network's, then `log_std`.
    pub weights: Vec<f32>,
    /// Lower action bounds, one per dimension (a registered environment's exactly).
    pub low: Vec<f32>,
    /// Upper action bounds, one per dimension.
    pub high: Vec<f32>,
}

impl GaussianSpec {
    /// A policy for the registered continuous environment `env`, with its action bounds;
    /// `None` for a discrete environment.
    pub fn for_env(env: EnvId, shape: GaussianShape, weights: Vec<f32>) -> Option<Self> {
        let (low, high) = env.action_bounds()?;
        Some(GaussianSpec {
            shape,
            weights,
            low: low.to_vec(),
            high: high.to_vec(),
        })
    }
}

/// An options policy to write (format version 5): Ω categorical heads, picked by the
/// model's reward, which must be OptionGan's (a gate, `top1`, one option per head).
#[derive(Debug, Clone, PartialEq)]
pub struct OptionsSpec {
    /// The heads' network (`obs_dim` and `n_actions` the environment's), count and layout.
    pub shape: OptionsShape,
    /// [`OptionsShape::param_count`] values in the layout of `docs/policy-options.md`.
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
    /// The categorical policy, if any.
    pub policy: Option<PolicySpec>,
    /// The Gaussian policy, if any (format version 4; not with another policy).
    pub gaussian: Option<GaussianSpec>,
    /// The options policy, if any (format version 5; not with another policy).
    pub options: Option<OptionsSpec>,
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
    /// Two policies (categorical, Gaussian, options): a file holds one policy.
    TwoPolicies,
}

impl fmt::Display for EncodeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            EncodeError::Invalid(e) => write!(f, "invalid model: {e}"),
            EncodeError::TooLarge(what) => write!(f, "{what} does not fit in 32 bits"),
            EncodeError::Serialize => f.write_str("serialisation failed"),
            EncodeError::TwoPolicies => {
                f.write_str("a model holds one policy (categorical, Gaussian or options), not two")
            }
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

/// Writes a model file: header, then the postcard payload (`FORMAT.md`), in the oldest
/// version that holds the model: version 5 for an options policy, version 4 for a Gaussian
/// policy or a continuous environment, else version 1 for the environments it can name,
/// else version 3.
pub fn encode(spec: &ModelSpec) -> Result<Vec<u8>, EncodeError> {
    let env = spec.env.as_model_env();
    if let ModelEnv::User { name, .. } = env {
        check_env_name(name)?;
    }
    check_sizes(spec, env)?;
    let policy_bytes = spec.policy.as_ref().map(|p| le_bytes(&p.weights));
    let reward_bytes = spec.reward.as_ref().map(|r| le_bytes(&r.weights));
    let policy = match (&spec.policy, &policy_bytes) {
        (Some(p), Some(bytes)) => Some(PolicyWire {
            hidden: hidden(p.shape.hidden)?,
            activation: p.shape.activation.tag(),
            head: HeadWire::Categorical,
            weights: Bytes(bytes),
        }),
        _ => None,
    };
    let reward = match (&spec.reward, &reward_bytes) {
        (Some(r), Some(bytes)) => Some(reward_wire(r, bytes)?),
        _ => None,
    };
    if let Some(o) = &spec.options {
        return encode_v5(spec, o, env, reward);
    }
    if spec.gaussian.is_some() || env.is_continuous() {
        return encode_v4(spec, env, policy, reward);
    }
    let payload = Body {
        obs_dim: u32_of(env.obs_dim(), "obs_dim")?,
        n_actions: u32_of(env.n_actions(), "n_actions")?,
        meta: meta_wire(&spec.meta),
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
    framed(&body, version, hash)
}

/// The sizes the file keeps once (the environment's `obs_dim` and `n_actions`) against
/// each network's: a shape that disagrees would otherwise be silently rewritten.
fn check_sizes(spec: &ModelSpec, env: ModelEnv<'_>) -> Result<(), EncodeError> {
    let policies = [
        spec.policy.is_some(),
        spec.gaussian.is_some(),
        spec.options.is_some(),
    ];
    if policies.iter().filter(|&&p| p).count() > 1 {
        return Err(EncodeError::TwoPolicies);
    }
    if let Some(o) = &spec.options {
        env_size("policy obs_dim", env.obs_dim(), o.shape.head.obs_dim)?;
        env_size("policy n_actions", env.n_actions(), o.shape.head.n_actions)?;
    }
    if let Some(p) = &spec.policy {
        env_size("policy obs_dim", env.obs_dim(), p.shape.obs_dim)?;
        env_size("policy n_actions", env.n_actions(), p.shape.n_actions)?;
    }
    if let Some(g) = &spec.gaussian {
        env_size("policy obs_dim", env.obs_dim(), g.shape.obs_dim)?;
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
    Ok(())
}

/// Version 4: version 3's descriptor (any registered tag), the policy with its head.
fn encode_v4(
    spec: &ModelSpec,
    env: ModelEnv<'_>,
    categorical: Option<PolicyWire<'_>>,
    reward: Option<RewardWire<'_>>,
) -> Result<Vec<u8>, EncodeError> {
    let gaussian_bytes = spec
        .gaussian
        .as_ref()
        .map(|g| [le_bytes(&g.weights), le_bytes(&g.low), le_bytes(&g.high)]);
    let policy = match (&spec.gaussian, &gaussian_bytes, categorical) {
        (Some(g), Some([weights, low, high]), _) => Some(PolicyWireV4 {
            hidden: hidden(g.shape.hidden)?,
            activation: g.shape.activation.tag(),
            head: HeadWire::Gaussian {
                action_dim: u32_of(g.shape.action_dim, "policy action_dim")?,
                low: Bytes(low),
                high: Bytes(high),
            },
            weights: Bytes(weights),
        }),
        (_, _, Some(p)) => Some(PolicyWireV4 {
            hidden: p.hidden,
            activation: p.activation,
            head: HeadWire::Categorical,
            weights: p.weights,
        }),
        _ => None,
    };
    let body = BodyV4 {
        obs_dim: u32_of(env.obs_dim(), "obs_dim")?,
        n_actions: u32_of(env.n_actions(), "n_actions")?,
        meta: meta_wire(&spec.meta),
        policy,
        reward,
    };
    let env_wire = match env {
        ModelEnv::Registered(id) => EnvWire::Registered(schema::env_tag(id)),
        ModelEnv::User { name, .. } => EnvWire::User(name),
    };
    let bytes = body_of(body, env_wire)?;
    framed(&bytes, schema::VERSION_GAUSSIAN, schema::SCHEMA_V4_HASH)
}

/// Version 5: version 4's payload with the options head (layout tag, head count).
fn encode_v5(
    spec: &ModelSpec,
    o: &OptionsSpec,
    env: ModelEnv<'_>,
    reward: Option<RewardWire<'_>>,
) -> Result<Vec<u8>, EncodeError> {
    let weights = le_bytes(&o.weights);
    let policy = PolicyWireV4 {
        hidden: hidden(o.shape.head.hidden)?,
        activation: o.shape.head.activation.tag(),
        head: HeadWire::Options {
            layout: o.shape.layout.tag(),
            heads: u32_of(o.shape.heads, "policy heads")?,
        },
        weights: Bytes(&weights),
    };
    let body = BodyV4 {
        obs_dim: u32_of(env.obs_dim(), "obs_dim")?,
        n_actions: u32_of(env.n_actions(), "n_actions")?,
        meta: meta_wire(&spec.meta),
        policy: Some(policy),
        reward,
    };
    let env_wire = match env {
        ModelEnv::Registered(id) => EnvWire::Registered(schema::env_tag(id)),
        ModelEnv::User { name, .. } => EnvWire::User(name),
    };
    let bytes = body_of(body, env_wire)?;
    framed(&bytes, schema::VERSION_OPTIONS, schema::SCHEMA_V5_HASH)
}

/// The header for `body` (format `version`, schema `hash`) and the body, once the reader
/// accepts them: the reader's rules are the writer's, so anything it would refuse is.
fn framed(body: &[u8], version: u16, hash: u64) -> Result<Vec<u8>, EncodeError> {
    let header = Header::for_payload_as(body, version, hash)
        .ok_or(EncodeError::TooLarge("payload length"))?;
    let mut file = Vec::with_capacity(schema::HEADER_LEN + body.len());
    file.extend_from_slice(&header.to_bytes());
    file.extend_from_slice(body);
    crate::load(&file)?;
    Ok(file)
}

fn hidden(h: [usize; 2]) -> Result<[u32; 2], EncodeError> {
    Ok([
        u32_of(h[0], "policy hidden[0]")?,
        u32_of(h[1], "policy hidden[1]")?,
    ])
}

fn meta_wire(m: &MetaSpec) -> MetaWire<'_> {
    MetaWire {
        algorithm: &m.algorithm,
        trainer_version: &m.trainer_version,
        seed: m.seed,
        iterations: m.iterations,
    }
}

fn reward_wire<'a>(r: &RewardSpec, bytes: &'a [u8]) -> Result<RewardWire<'a>, EncodeError> {
    let d = &r.shape.disc;
    Ok(RewardWire {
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

/// The postcard bytes of the environment field `env` followed by `body`.
fn body_of<E: serde::Serialize, B: serde::Serialize>(
    body: B,
    env: E,
) -> Result<Vec<u8>, EncodeError> {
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
            // Without feature `gaussian`, `load` refuses a Gaussian policy: none to copy.
            #[cfg(not(feature = "gaussian"))]
            gaussian: None,
            #[cfg(feature = "gaussian")]
            gaussian: self.gaussian().map(|g| {
                let n = g.action_dim();
                let bound = |i: usize| g.bounds(i).unwrap_or((f32::NAN, f32::NAN));
                GaussianSpec {
                    shape: *g.shape(),
                    weights: floats(g.weights().bytes()),
                    low: (0..n).map(|i| bound(i).0).collect(),
                    high: (0..n).map(|i| bound(i).1).collect(),
                }
            }),
            // Without feature `options`, `load` refuses an options policy: none to copy.
            #[cfg(not(feature = "options"))]
            options: None,
            #[cfg(feature = "options")]
            options: self.options().map(|o| OptionsSpec {
                shape: *o.shape(),
                weights: floats(o.weights().bytes()),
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
