//! Loading: from a file's bytes to a [`Model`] whose every size has been checked.
//!
//! [`load`] never copies weights: a [`Policy`] or [`Reward`] borrows its weight bytes from
//! the file (flash, on firmware) and reads them as little-endian `f32`s at each evaluation.

use gairl_core::discriminator::DiscShape;
use gairl_core::env::EnvId;
#[cfg(feature = "gaussian")]
use gairl_core::error::MAX_DIM;
#[cfg(feature = "gaussian")]
use gairl_core::gaussian::GaussianShape;
use gairl_core::math::Activation;
use gairl_core::params::LeBytes;
#[cfg(feature = "gaussian")]
use gairl_core::params::Params;
use gairl_core::policy::PolicyShape;
#[cfg(feature = "options")]
use gairl_core::policy_options::{Layout, OptionsShape};
use gairl_core::reward::{Combine, RewardForm, RewardShape};

use crate::decode::Reader;
use crate::env_desc::{ModelEnv, check_env_name};
use crate::error::{LoadError, Section};
#[cfg(feature = "gaussian")]
use crate::gaussian::GaussianPolicy;
use crate::header::Header;
#[cfg(feature = "options")]
use crate::options::OptionsPolicy;
use crate::policy::Policy;
use crate::reward::Reward;
use crate::schema::{self, MAX_META_LEN};
use crate::sizes;
use crate::wire::{Body, EnvWire, HeadWire, MetaWire, PolicyWire, RewardWire};

/// Where a model came from. Informational only: nothing in the evaluation reads it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Meta<'a> {
    /// Training algorithm, e.g. `"gairl"`, `"mixgan"`, `"optiongan"`.
    pub algorithm: &'a str,
    /// Version of the program that wrote the file.
    pub trainer_version: &'a str,
    /// The training seed.
    pub seed: u64,
    /// Training iterations done.
    pub iterations: u64,
}

/// A loaded, fully validated model file.
#[derive(Debug, Clone, Copy)]
pub struct Model<'a> {
    header: Header,
    env: ModelEnv<'a>,
    meta: Meta<'a>,
    policy: Option<Policy<'a>>,
    #[cfg(feature = "gaussian")]
    gaussian: Option<GaussianPolicy<'a>>,
    #[cfg(feature = "options")]
    options: Option<OptionsPolicy<'a>>,
    reward: Option<Reward<'a>>,
}

impl<'a> Model<'a> {
    /// The file's header.
    pub fn header(&self) -> &Header {
        &self.header
    }

    /// The environment the model was trained on.
    pub fn env(&self) -> ModelEnv<'a> {
        self.env
    }

    /// The registered environment the model was trained on, `None` for a user's.
    pub fn env_id(&self) -> Option<EnvId> {
        self.env.id()
    }

    /// Observation length (the environment's; both networks take raw observations).
    pub fn obs_dim(&self) -> usize {
        self.env.obs_dim()
    }

    /// Number of actions (the environment's).
    pub fn n_actions(&self) -> usize {
        self.env.n_actions()
    }

    /// Provenance.
    pub fn meta(&self) -> &Meta<'a> {
        &self.meta
    }

    /// The categorical (discrete-action) policy, if the file holds one.
    pub fn policy(&self) -> Option<Policy<'a>> {
        self.policy
    }

    /// The diagonal Gaussian (continuous-action) policy, if the file holds one (format
    /// version 4). A file holds at most one policy: this or [`Model::policy`].
    #[cfg(feature = "gaussian")]
    #[cfg_attr(docsrs, doc(cfg(feature = "gaussian")))]
    pub fn gaussian(&self) -> Option<GaussianPolicy<'a>> {
        self.gaussian
    }

    /// The options policy (Ω heads picked by the reward's gate), if the file holds one
    /// (format version 5). A file holds at most one policy.
    #[cfg(feature = "options")]
    #[cfg_attr(docsrs, doc(cfg(feature = "options")))]
    pub fn options(&self) -> Option<OptionsPolicy<'a>> {
        self.options
    }

    /// The reward model, if the file holds one.
    pub fn reward(&self) -> Option<Reward<'a>> {
        self.reward
    }
}

/// Reads a model file (format version 1, 3, 4 or 5), checking everything before any
/// evaluation: header (length, magic, version, schema hash, payload length, CRC-32), the
/// payload's encoding (valid postcard, canonical, no trailing bytes), then its meaning
/// (known tags, a valid user-environment name, sizes equal to the environment's, a policy
/// head that fits the environment's actions, every network shape accepted by
/// `gairl-core`, weight lengths equal to 4 bytes per parameter, every weight, log-std and
/// action bound finite). See [`LoadError`] for each failure.
pub fn load(bytes: &[u8]) -> Result<Model<'_>, LoadError> {
    let header = Header::parse(bytes)?;
    let version = header.version;
    // Version 4 exists for continuous actions: a build without them reads 1 and 3 only,
    // and leaves version 4's decoding and checks out of its code.
    if version == schema::VERSION_GAUSSIAN && !cfg!(feature = "gaussian") {
        return Err(LoadError::GaussianUnsupported);
    }
    // Version 5 exists for policy options (the trainer writes it for them alone): a build
    // without them leaves version 5's decoding, and so version 4's head, out of its code.
    if version == schema::VERSION_OPTIONS && !cfg!(feature = "options") {
        return Err(LoadError::OptionsUnsupported);
    }
    // Version 5 is version 4 with one more head variant (the options policy). Spelled out
    // per feature, so that a build with neither knows `v4` is false and drops the head.
    let v4 = (cfg!(feature = "gaussian") && version == schema::VERSION_GAUSSIAN)
        || (cfg!(feature = "options") && version == schema::VERSION_OPTIONS);
    let heads = match version {
        schema::VERSION_OPTIONS => 3,
        _ if v4 => 2,
        _ => 0,
    };
    let payload = header.payload(bytes)?;
    let mut r = Reader::new(payload);
    let (env, p) = r
        .payload(version != schema::VERSION, heads)
        .map_err(LoadError::Decode)?;
    if !r.rest().is_empty() {
        return Err(LoadError::TrailingBytes {
            extra: r.rest().len() as u64,
        });
    }
    if !r.is_canonical() {
        return Err(LoadError::NonCanonical);
    }
    let env = match env {
        EnvWire::Registered(tag) => {
            let id = match version {
                schema::VERSION => schema::env_from_v1_tag(tag),
                _ if v4 => schema::env_from_v4_tag(tag),
                _ => schema::env_from_tag(tag),
            };
            ModelEnv::Registered(id.ok_or(LoadError::UnknownEnv(tag))?)
        }
        EnvWire::User(name) => {
            check_env_name(name)?;
            ModelEnv::User {
                name,
                obs_dim: dim(p.obs_dim),
                n_actions: dim(p.n_actions),
            }
        }
    };
    build(header, env, p, v4)
}

/// The payload's meaning, once its environment is known: sizes, metadata, sections.
fn build<'a>(
    header: Header,
    env: ModelEnv<'a>,
    p: Body<'a>,
    v4: bool,
) -> Result<Model<'a>, LoadError> {
    same_as_env("obs_dim", env.obs_dim(), p.obs_dim)?;
    same_as_env("n_actions", env.n_actions(), p.n_actions)?;
    let meta = meta(p.meta)?;
    if p.policy.is_none() && p.reward.is_none() {
        return Err(LoadError::Empty);
    }
    let mut model = Model {
        header,
        env,
        meta,
        policy: None,
        #[cfg(feature = "gaussian")]
        gaussian: None,
        #[cfg(feature = "options")]
        options: None,
        reward: None,
    };
    // The reward is checked after the policy (file order), and an options policy's
    // selection by the reward last: its shape first, then the reward that picks its heads.
    #[cfg(feature = "options")]
    let mut options = None;
    if let Some(w) = p.policy {
        match w.head {
            // Versions 1 and 3 name discrete environments only; a user environment with
            // no actions keeps failing their shape check as it always did.
            HeadWire::Categorical if v4 && env.is_continuous() => {
                return Err(LoadError::HeadMismatch { gaussian: false });
            }
            HeadWire::Categorical => model.policy = Some(policy(w, env)?),
            #[cfg(feature = "gaussian")]
            HeadWire::Gaussian {
                action_dim,
                low,
                high,
            } => model.gaussian = Some(gaussian(w, env, action_dim, [low.0, high.0])?),
            // Only version 4 has a head, and `load` refuses it first in this build.
            #[cfg(not(feature = "gaussian"))]
            HeadWire::Gaussian { .. } => return Err(LoadError::GaussianUnsupported),
            HeadWire::Options { .. } if env.is_continuous() => {
                return Err(LoadError::HeadMismatch { gaussian: false });
            }
            #[cfg(feature = "options")]
            HeadWire::Options { layout, heads } => {
                options = Some(options_policy(w, env, layout, heads)?);
            }
            // Only version 5 has it, and `load` refuses that first in this build.
            #[cfg(not(feature = "options"))]
            HeadWire::Options { .. } => return Err(LoadError::OptionsUnsupported),
        }
    }
    model.reward = p.reward.map(|w| reward(w, env)).transpose()?;
    #[cfg(feature = "options")]
    if let Some((shape, weights)) = options {
        let reward = model.reward.ok_or(LoadError::OptionsNeedTop1Gate)?;
        model.options = Some(OptionsPolicy::new(
            shape,
            weights,
            selecting(&shape, reward)?,
        ));
    }
    Ok(model)
}

/// A version-5 options policy's shape and weights, checked in `FORMAT.md`'s order: the
/// activation, the layout tag, the shape, the weights.
#[cfg(feature = "options")]
fn options_policy<'a>(
    w: PolicyWire<'a>,
    env: ModelEnv<'_>,
    layout: u8,
    heads: u32,
) -> Result<(OptionsShape, LeBytes<'a>), LoadError> {
    let section = Section::Policy;
    let head = PolicyShape {
        obs_dim: env.obs_dim(),
        hidden: [dim(w.hidden[0]), dim(w.hidden[1])],
        n_actions: env.n_actions(),
        activation: activation(w.activation)?,
    };
    let shape = OptionsShape {
        head,
        heads: dim(heads),
        layout: Layout::from_tag(layout).ok_or(LoadError::UnknownLayout(layout))?,
    };
    shape
        .validate()
        .map_err(|error| LoadError::Shape { section, error })?;
    let weights = weights(section, sizes::options_params(&shape), w.weights.0)?;
    Ok((shape, weights))
}

/// `reward` once it can select `shape`'s heads: a gate, top-1 combination, one option per
/// head (its states are the environment's, as the heads' observations).
#[cfg(feature = "options")]
fn selecting<'a>(shape: &OptionsShape, reward: Reward<'a>) -> Result<Reward<'a>, LoadError> {
    let r = reward.shape();
    if !r.has_gate() || r.combine != Combine::Top1 {
        return Err(LoadError::OptionsNeedTop1Gate);
    }
    if r.options != shape.heads {
        return Err(LoadError::OptionsCount {
            heads: shape.heads as u64,
            options: r.options as u64,
        });
    }
    shape.check_reward(r).map_err(|error| LoadError::Shape {
        section: Section::Policy,
        error,
    })?;
    Ok(reward)
}

pub(crate) fn same_as_env(
    what: &'static str,
    expected: usize,
    found: u32,
) -> Result<(), LoadError> {
    if expected as u64 == u64::from(found) {
        Ok(())
    } else {
        Err(LoadError::EnvMismatch {
            what,
            expected: expected as u64,
            found: found.into(),
        })
    }
}

pub(crate) fn meta(m: MetaWire<'_>) -> Result<Meta<'_>, LoadError> {
    meta_len("algorithm", m.algorithm)?;
    meta_len("trainer_version", m.trainer_version)?;
    Ok(Meta {
        algorithm: m.algorithm,
        trainer_version: m.trainer_version,
        seed: m.seed,
        iterations: m.iterations,
    })
}

/// Refuses a metadata string longer than [`MAX_META_LEN`].
fn meta_len(field: &'static str, s: &str) -> Result<(), LoadError> {
    if s.len() > MAX_META_LEN {
        return Err(LoadError::MetaTooLong {
            field,
            len: s.len(),
        });
    }
    Ok(())
}

/// A file size as `usize`; one too large for this target saturates, and the core's
/// `MAX_DIM` check then refuses it.
pub(crate) fn dim(v: u32) -> usize {
    usize::try_from(v).unwrap_or(usize::MAX)
}

pub(crate) fn activation(tag: u8) -> Result<Activation, LoadError> {
    Activation::from_tag(tag).ok_or(LoadError::UnknownActivation(tag))
}

fn policy<'a>(w: PolicyWire<'a>, env: ModelEnv<'_>) -> Result<Policy<'a>, LoadError> {
    let section = Section::Policy;
    let shape = PolicyShape {
        obs_dim: env.obs_dim(),
        hidden: [dim(w.hidden[0]), dim(w.hidden[1])],
        n_actions: env.n_actions(),
        activation: activation(w.activation)?,
    };
    shape
        .validate()
        .map_err(|error| LoadError::Shape { section, error })?;
    let weights = weights(section, sizes::policy_params(&shape), w.weights.0)?;
    Ok(Policy::new(shape, weights))
}

/// A version-4 Gaussian head, checked in `FORMAT.md`'s order: the environment's kind of
/// actions, the activation, `action_dim`, the bounds, the shape, the weights.
#[cfg(feature = "gaussian")]
fn gaussian<'a>(
    w: PolicyWire<'a>,
    env: ModelEnv<'_>,
    action_dim: u32,
    [low, high]: [&'a [u8]; 2],
) -> Result<GaussianPolicy<'a>, LoadError> {
    let section = Section::Policy;
    if !env.is_continuous() {
        return Err(LoadError::HeadMismatch { gaussian: true });
    }
    let activation = activation(w.activation)?;
    let n = dim(action_dim);
    if n == 0 || n > MAX_DIM {
        return Err(LoadError::BadActionDim {
            found: action_dim.into(),
        });
    }
    if let Some(expected) = env.id().and_then(|id| id.action_dim()) {
        same_as_env("action_dim", expected, action_dim)?;
    }
    let (low, high) = bounds(n, low, high, env)?;
    let shape = GaussianShape {
        obs_dim: env.obs_dim(),
        hidden: [dim(w.hidden[0]), dim(w.hidden[1])],
        action_dim: n,
        activation,
    };
    shape
        .validate()
        .map_err(|error| LoadError::Shape { section, error })?;
    let mean_params = sizes::policy_params(&shape.mean_net());
    let params = mean_params.and_then(|m| m.checked_add(action_dim.into()));
    let weights = weights(section, params, w.weights.0).map_err(|e| match e {
        // The last `action_dim` parameters are the log-stds.
        LoadError::NonFinite { index, .. } if index >= shape.log_std_offset() => {
            LoadError::NonFiniteLogStd {
                dim: index - shape.log_std_offset(),
            }
        }
        other => other,
    })?;
    Ok(GaussianPolicy::new(shape, weights, low, high))
}

/// A Gaussian head's bounds: `n` f32 each, finite, `low <= high`, and a registered
/// environment's exactly.
#[cfg(feature = "gaussian")]
fn bounds<'a>(
    n: usize,
    low: &'a [u8],
    high: &'a [u8],
    env: ModelEnv<'_>,
) -> Result<(LeBytes<'a>, LeBytes<'a>), LoadError> {
    let expected = (n as u64) * 4;
    let as_floats = |b: &'a [u8]| {
        LeBytes::new(b)
            .filter(|_| b.len() as u64 == expected)
            .ok_or(LoadError::BoundsLen {
                expected,
                got: b.len() as u64,
            })
    };
    let (low, high) = (as_floats(low)?, as_floats(high)?);
    let pair = |i: usize| (low.get(i), high.get(i));
    if let Some(dim) = (0..n).find(|&i| {
        let (lo, hi) = pair(i);
        !(lo.is_finite() && hi.is_finite() && lo <= hi)
    }) {
        return Err(LoadError::BadBounds { dim });
    }
    if let Some((env_low, env_high)) = env.id().and_then(|id| id.action_bounds()) {
        // Bit for bit: the file's bounds are the ones the environment clips to.
        let same = |i: usize| match (env_low.get(i), env_high.get(i)) {
            (Some(l), Some(h)) => {
                let (lo, hi) = pair(i);
                lo.to_bits() == l.to_bits() && hi.to_bits() == h.to_bits()
            }
            _ => false,
        };
        if let Some(dim) = (0..n).find(|&i| !same(i)) {
            return Err(LoadError::BoundsMismatch { dim });
        }
    }
    Ok((low, high))
}

fn reward<'a>(w: RewardWire<'a>, env: ModelEnv<'_>) -> Result<Reward<'a>, LoadError> {
    let section = Section::Reward;
    let disc = DiscShape {
        window: dim(w.window),
        obs_dim: env.obs_dim(),
        filters: [dim(w.filters[0]), dim(w.filters[1])],
        conv_activation: activation(w.conv_activation)?,
        hidden: dim(w.hidden),
        outputs: 1,
    };
    let shape = RewardShape {
        disc,
        options: dim(w.options),
        combine: Combine::from_tag(w.combine).ok_or(LoadError::UnknownCombine(w.combine))?,
        form: RewardForm::from_tag(w.form).ok_or(LoadError::UnknownForm(w.form))?,
    };
    shape
        .validate()
        .map_err(|error| LoadError::Shape { section, error })?;
    let weights = weights(section, sizes::reward_params(&shape), w.weights.0)?;
    Ok(Reward::new(shape, weights))
}

/// Checks a section's weight bytes: exactly 4 per parameter, every value finite.
fn weights(section: Section, params: Option<u64>, bytes: &[u8]) -> Result<LeBytes<'_>, LoadError> {
    let expected = params.and_then(|n| n.checked_mul(4)).unwrap_or(u64::MAX);
    let got = bytes.len() as u64;
    if expected != got {
        return Err(LoadError::WeightLen {
            section,
            expected,
            got,
        });
    }
    let bad = bytes.chunks_exact(4).position(|c| {
        let bits = match c {
            [a, b, c, d] => u32::from_le_bytes([*a, *b, *c, *d]),
            _ => 0,
        };
        // All exponent bits set: infinity or NaN.
        bits & 0x7f80_0000 == 0x7f80_0000
    });
    if let Some(index) = bad {
        return Err(LoadError::NonFinite { section, index });
    }
    LeBytes::new(bytes).ok_or(LoadError::WeightLen {
        section,
        expected,
        got,
    })
}

/// The build without feature `gaussian` (`cargo test -p gairl-runtime --lib
/// --no-default-features --features golden`, a CI line): version 4 refused by name after
/// the header's checks, versions 1 and 3 as always.
#[cfg(all(test, not(feature = "gaussian")))]
mod without_gaussian {
    use super::*;

    const PENDULUM: &[u8] = include_bytes!("../../fixtures/pendulum-v1-expert.gairl");

    #[test]
    fn version_4_is_refused_by_name() {
        assert_eq!(load(PENDULUM).err(), Some(LoadError::GaussianUnsupported));
        // The header's own checks still come first.
        let mut bad = PENDULUM.to_vec();
        bad[10] = 1;
        assert_eq!(load(&bad).err(), Some(LoadError::Reserved(1)));
        assert!(matches!(
            load(&PENDULUM[..20]),
            Err(LoadError::Truncated { .. })
        ));
    }

    #[test]
    fn versions_1_and_3_load() {
        let v1 = include_bytes!("../../fixtures/gairl-n4.gairl");
        let model = load(v1).unwrap();
        assert!(model.policy().is_some() && model.reward().is_some());
        let v3 = include_bytes!("../fuzz/corpus/load_and_eval/valid-acrobot-v3");
        // The fuzz corpus's files start with 9 bytes of fuzzing controls.
        assert_eq!(load(&v3[9..]).unwrap().header().version, 3);
    }
}

/// The build without feature `options` (the same CI line as `without_gaussian`): version
/// 5 refused by name after the header's checks, its golden replay with it, and every other
/// file as always.
#[cfg(all(test, not(feature = "options")))]
mod without_options {
    use super::*;

    const SEPARATE: &[u8] = include_bytes!("../../fixtures/options-separate.gairl");
    const SHARED: &[u8] = include_bytes!("../../fixtures/options-shared.gairl");

    #[test]
    fn version_5_is_refused_by_name() {
        for file in [SEPARATE, SHARED] {
            assert_eq!(load(file).err(), Some(LoadError::OptionsUnsupported));
        }
        // The header's own checks still come first.
        assert!(matches!(
            load(&SEPARATE[..20]),
            Err(LoadError::Truncated { .. })
        ));
    }

    #[cfg(feature = "golden")]
    #[test]
    fn its_golden_replay_names_the_feature() {
        let golden = include_bytes!("../../fixtures/options-separate.golden");
        assert_eq!(
            crate::golden::verify(SEPARATE, golden).err(),
            Some(crate::golden::GoldenError::Load(
                LoadError::OptionsUnsupported
            ))
        );
        let v1 = include_bytes!("../../fixtures/gairl-n4.gairl");
        let g1 = include_bytes!("../../fixtures/gairl-n4.golden");
        assert!(crate::golden::verify(v1, g1).is_ok());
    }
}
