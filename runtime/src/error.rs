//! Why a file was refused ([`LoadError`]) and why an evaluation was ([`EvalError`]).

use core::fmt;

/// Which network section of a model file an error is about.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Section {
    /// The policy.
    Policy,
    /// The reward model (options and gate).
    Reward,
}

impl fmt::Display for Section {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Section::Policy => "policy",
            Section::Reward => "reward",
        })
    }
}

/// Which postcard rule the payload broke.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum DecodeError {
    /// The payload ended inside a field.
    UnexpectedEnd,
    /// A varint is longer than its type allows or overflows it.
    BadVarint,
    /// An option tag is neither 0 nor 1.
    BadOption,
    /// A string is not UTF-8.
    BadUtf8,
    /// Any other postcard error.
    Other,
}

impl From<postcard::Error> for DecodeError {
    fn from(e: postcard::Error) -> Self {
        match e {
            postcard::Error::DeserializeUnexpectedEnd => DecodeError::UnexpectedEnd,
            postcard::Error::DeserializeBadVarint => DecodeError::BadVarint,
            postcard::Error::DeserializeBadOption => DecodeError::BadOption,
            postcard::Error::DeserializeBadUtf8 => DecodeError::BadUtf8,
            _ => DecodeError::Other,
        }
    }
}

impl fmt::Display for DecodeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            DecodeError::UnexpectedEnd => "payload ends inside a field",
            DecodeError::BadVarint => "malformed or overflowing varint",
            DecodeError::BadOption => "option tag is neither 0 nor 1",
            DecodeError::BadUtf8 => "string is not UTF-8",
            DecodeError::Other => "malformed payload",
        })
    }
}

/// Why [`crate::load`] refused a file. Checks run in the order of the variants below
/// (header first, then the payload's encoding, then its meaning), and the first failure is
/// reported.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum LoadError {
    /// The file is shorter than its header or than the payload length it declares.
    Truncated {
        /// Bytes the file needs.
        needed: u64,
        /// Bytes it has.
        got: u64,
    },
    /// The first 8 bytes are not `GAIRLMDL`: not a gairl model file.
    BadMagic,
    /// A format version this reader does not implement (a newer one, or 0).
    UnsupportedVersion {
        /// Version in the file.
        found: u16,
        /// The version this reader implements.
        supported: u16,
    },
    /// The reserved header field is not 0.
    Reserved(u16),
    /// The file's schema hash is not this reader's: written for another payload layout.
    SchemaMismatch {
        /// Hash in the file.
        found: u64,
        /// This reader's [`crate::SCHEMA_HASH`].
        expected: u64,
    },
    /// Bytes after the payload, or after the last payload field.
    TrailingBytes {
        /// Bytes too many.
        extra: u64,
    },
    /// The payload's CRC-32 differs from the header's: the file is corrupt.
    Checksum {
        /// CRC-32 in the header.
        stored: u32,
        /// CRC-32 of the payload.
        computed: u32,
    },
    /// The payload is not valid postcard for the schema.
    Decode(DecodeError),
    /// The payload decodes but is not in canonical form (a varint with extra bytes):
    /// every model has exactly one encoding.
    NonCanonical,
    /// Unknown environment tag.
    UnknownEnv(u8),
    /// A version-3 user environment's name breaks the name rule
    /// ([`crate::env_desc::check_env_name`]): empty, too long, other characters, or a
    /// registered environment's name.
    BadEnvName {
        /// The name's length in bytes.
        len: usize,
    },
    /// Unknown activation tag.
    UnknownActivation(u8),
    /// Unknown combination-mode tag.
    UnknownCombine(u8),
    /// Unknown reward-form tag.
    UnknownForm(u8),
    /// A metadata string is longer than [`crate::MAX_META_LEN`] bytes.
    MetaTooLong {
        /// Which string.
        field: &'static str,
        /// Its length in bytes.
        len: usize,
    },
    /// `obs_dim` or `n_actions` differ from the environment's.
    EnvMismatch {
        /// Which size.
        what: &'static str,
        /// The environment's value.
        expected: u64,
        /// The file's value.
        found: u64,
    },
    /// The file holds neither a policy nor a reward model.
    Empty,
    /// A network's sizes are refused by `gairl-core` (zero, above `MAX_DIM`, or an
    /// inconsistent combination mode).
    Shape {
        /// The network.
        section: Section,
        /// The core's reason.
        error: gairl_core::Error,
    },
    /// A network's weight bytes are not 4 bytes per parameter of its shape.
    WeightLen {
        /// The network.
        section: Section,
        /// Bytes the shape needs.
        expected: u64,
        /// Bytes in the file.
        got: u64,
    },
    /// A weight is NaN or infinite (refused so that evaluation never starts from one).
    NonFinite {
        /// The network.
        section: Section,
        /// Index of the first such value among the section's parameters.
        index: usize,
    },
    /// A version-4 policy's head does not fit the environment's action space: a Gaussian
    /// policy for discrete actions, or a categorical one for continuous actions.
    HeadMismatch {
        /// `true`: the file's head is Gaussian (the environment's actions are discrete);
        /// `false`: it is categorical (the environment's are continuous).
        gaussian: bool,
    },
    /// A Gaussian head's `action_dim` is 0 or above the core's `MAX_DIM`.
    BadActionDim {
        /// The file's value.
        found: u64,
    },
    /// A Gaussian head's bounds are not 4 bytes per action dimension.
    BoundsLen {
        /// Bytes `action_dim` needs.
        expected: u64,
        /// Bytes in the file (of the first bound vector that differs).
        got: u64,
    },
    /// A Gaussian head's bound is NaN or infinite, or its low bound is above its high one.
    BadBounds {
        /// The first such action dimension.
        dim: usize,
    },
    /// A Gaussian head's bounds differ (in any bit) from the registered environment's.
    BoundsMismatch {
        /// The first such action dimension.
        dim: usize,
    },
    /// A Gaussian head's `log_std` is NaN or infinite.
    NonFiniteLogStd {
        /// The first such action dimension.
        dim: usize,
    },
    /// A format-version-4 file (continuous actions: the Gaussian policy head and the
    /// continuous environments), and this build of gairl-runtime was compiled without its
    /// feature `gaussian` (a discrete firmware's choice, to save code): it reads versions 1
    /// and 3 only. Checked right after the header's fields; the same file loads in a build
    /// with the feature.
    GaussianUnsupported,
    /// A format-version-5 file (the version of policy options: Ω heads picked by the
    /// reward's gate), and this build of gairl-runtime was compiled without its feature
    /// `options` (a firmware with one plain policy, to save code). Checked right after the
    /// header's fields; the same file loads in a build with the feature.
    OptionsUnsupported,
    /// A version-5 options policy's layout tag is neither 0 (separate) nor 1 (shared).
    UnknownLayout(u8),
    /// A version-5 options policy without the reward that selects its heads: no reward
    /// section, or one without a gate or whose combination is not `top1` (OptionGan's).
    OptionsNeedTop1Gate,
    /// A version-5 options policy whose head count differs from its reward's options.
    OptionsCount {
        /// The policy's heads.
        heads: u64,
        /// The reward's options.
        options: u64,
    },
}

impl fmt::Display for LoadError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            LoadError::Truncated { needed, got } => {
                write!(f, "file truncated: {got} bytes, needs {needed}")
            }
            LoadError::BadMagic => f.write_str("not a gairl model file (bad magic)"),
            LoadError::UnsupportedVersion { found, supported } => {
                write!(
                    f,
                    "format version {found} not supported (this reader: {supported})"
                )
            }
            LoadError::Reserved(v) => write!(f, "reserved header field is {v}, not 0"),
            LoadError::SchemaMismatch { found, expected } => write!(
                f,
                "schema hash {found:#018x} differs from this reader's {expected:#018x}"
            ),
            LoadError::TrailingBytes { extra } => write!(f, "{extra} trailing bytes"),
            LoadError::Checksum { stored, computed } => write!(
                f,
                "payload checksum {computed:#010x} differs from the header's {stored:#010x}"
            ),
            LoadError::Decode(e) => write!(f, "payload: {e}"),
            LoadError::NonCanonical => f.write_str("payload is not canonically encoded"),
            LoadError::UnknownEnv(t) => write!(f, "unknown environment tag {t}"),
            LoadError::BadEnvName { len } => write!(
                f,
                "user environment name of {len} bytes is not 1-{} ASCII letters, digits, '-', '_' or '.' \
                 other than a registered environment's name",
                crate::env_desc::MAX_ENV_NAME_LEN
            ),
            LoadError::UnknownActivation(t) => write!(f, "unknown activation tag {t}"),
            LoadError::UnknownCombine(t) => write!(f, "unknown combination tag {t}"),
            LoadError::UnknownForm(t) => write!(f, "unknown reward form tag {t}"),
            LoadError::MetaTooLong { field, len } => {
                write!(
                    f,
                    "metadata {field} is {len} bytes (limit {})",
                    crate::MAX_META_LEN
                )
            }
            LoadError::EnvMismatch {
                what,
                expected,
                found,
            } => write!(f, "{what} is {found}, the environment's is {expected}"),
            LoadError::Empty => f.write_str("file holds neither a policy nor a reward model"),
            LoadError::Shape { section, error } => write!(f, "{section}: {error}"),
            LoadError::WeightLen {
                section,
                expected,
                got,
            } => write!(f, "{section}: {got} weight bytes, shape needs {expected}"),
            LoadError::NonFinite { section, index } => {
                write!(f, "{section}: weight {index} is NaN or infinite")
            }
            LoadError::HeadMismatch { gaussian: true } => {
                f.write_str("policy: a Gaussian head for an environment with discrete actions")
            }
            LoadError::HeadMismatch { gaussian: false } => {
                f.write_str("policy: a categorical head for an environment with continuous actions")
            }
            LoadError::BadActionDim { found } => write!(
                f,
                "policy: Gaussian action_dim {found} is not in 1..={}",
                gairl_core::error::MAX_DIM
            ),
            LoadError::BoundsLen { expected, got } => write!(
                f,
                "policy: {got} action-bound bytes, action_dim needs {expected}"
            ),
            LoadError::BadBounds { dim } => write!(
                f,
                "policy: action bound {dim} is NaN or infinite, or its low is above its high"
            ),
            LoadError::BoundsMismatch { dim } => write!(
                f,
                "policy: action bound {dim} differs from the environment's"
            ),
            LoadError::NonFiniteLogStd { dim } => {
                write!(f, "policy: log_std {dim} is NaN or infinite")
            }
            LoadError::GaussianUnsupported => f.write_str(
                "format version 4 (continuous actions) needs gairl-runtime's feature `gaussian`",
            ),
            LoadError::OptionsUnsupported => f.write_str(
                "policy options (format version 5) need gairl-runtime's feature `options`",
            ),
            LoadError::UnknownLayout(t) => write!(f, "policy: unknown options layout tag {t}"),
            LoadError::OptionsNeedTop1Gate => f.write_str(
                "policy: options heads need a reward with a gate and top1 combination (OptionGan)",
            ),
            LoadError::OptionsCount { heads, options } => write!(
                f,
                "policy: {heads} options heads, the reward has {options} options"
            ),
        }
    }
}

impl core::error::Error for LoadError {}

/// Why an evaluation (or building a runner) was refused. A refused call changes nothing.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum EvalError {
    /// A runner's fixed scratch buffer is smaller than the network needs.
    ScratchTooSmall {
        /// Values needed.
        needed: usize,
        /// The runner's capacity.
        capacity: usize,
    },
    /// A reward runner's window storage is smaller than `window * obs_dim`.
    WindowTooSmall {
        /// Values needed.
        needed: usize,
        /// The runner's capacity.
        capacity: usize,
    },
    /// The observation slice has the wrong length.
    ObsLen {
        /// The model's `obs_dim`.
        expected: usize,
        /// Length passed.
        got: usize,
    },
    /// A window passed to [`crate::Reward::value_of_window`] is not `n * obs_dim` long.
    WindowLen {
        /// `n * obs_dim`.
        expected: usize,
        /// Length passed.
        got: usize,
    },
    /// An observation value is NaN or infinite.
    NonFiniteObs {
        /// Index of the first such value.
        index: usize,
    },
    /// The uniform number for sampling is not in `[0, 1)`.
    BadUniform,
    /// A Gaussian action buffer or standard-normal draw has the wrong length.
    ActionLen {
        /// The policy's `action_dim`.
        expected: usize,
        /// Length passed.
        got: usize,
    },
    /// A standard-normal draw for a Gaussian action is NaN or infinite.
    NonFiniteNormal {
        /// Index of the first such value.
        index: usize,
    },
    /// [`crate::RewardRunner::value`] before the first
    /// [`crate::RewardRunner::observe`] of the episode.
    NoObservation,
    /// The core refused the evaluation (cannot happen for a loaded model; kept so that no
    /// error is hidden).
    Core(gairl_core::Error),
}

impl fmt::Display for EvalError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            EvalError::ScratchTooSmall { needed, capacity } => {
                write!(f, "scratch holds {capacity} values, network needs {needed}")
            }
            EvalError::WindowTooSmall { needed, capacity } => {
                write!(f, "window storage holds {capacity} values, needs {needed}")
            }
            EvalError::ObsLen { expected, got } => {
                write!(f, "observation has {got} values, expected {expected}")
            }
            EvalError::WindowLen { expected, got } => {
                write!(f, "window has {got} values, expected {expected}")
            }
            EvalError::NonFiniteObs { index } => {
                write!(f, "observation value {index} is NaN or infinite")
            }
            EvalError::BadUniform => f.write_str("uniform number not in [0, 1)"),
            EvalError::ActionLen { expected, got } => {
                write!(f, "action buffer has {got} values, expected {expected}")
            }
            EvalError::NonFiniteNormal { index } => {
                write!(f, "standard-normal draw {index} is NaN or infinite")
            }
            EvalError::NoObservation => {
                f.write_str("reward value asked before the episode's first observation")
            }
            EvalError::Core(e) => write!(f, "core: {e}"),
        }
    }
}

impl core::error::Error for EvalError {}

impl From<gairl_core::Error> for EvalError {
    fn from(e: gairl_core::Error) -> Self {
        EvalError::Core(e)
    }
}
