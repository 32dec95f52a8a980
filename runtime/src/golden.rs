//! Golden files (`fixtures/*.golden`, format in `fixtures/README.md`): a zero-copy reader
//! and [`verify`], which replays every recorded episode through the environment, the
//! [`PolicyRunner`] and the [`RewardRunner`] and compares every value bit for bit.
//!
//! Feature `golden` (off by default). Like the rest of the crate: `no_std`, no allocation,
//! no `unsafe`, no panic on any input (a malformed file is a [`GoldenError`], a value that
//! differs is a [`Mismatch`]). It is what the firmware runs on each target and what the
//! host and cross-target tests run.
//!
//! ## Reading
//! [`Golden::parse`] checks the header and walks the whole file once (every episode's
//! length, no trailing bytes) before anything is read; afterwards [`Golden::episodes`] and
//! [`Episode::records`] iterate over slices of the input, copying nothing.
//!
//! ## Buffers
//! [`verify`] evaluates with the paper presets ([`crate::PaperPolicyRunner`]: 206 values,
//! [`crate::PaperRewardRunner`]: window 32, scratch 232). They fit every committed fixture,
//! whose networks are the paper's: policy 4-100-100-2 (scratch 100 + 100 + 2 * 2 = 204);
//! rewards with filters 5, 5 and 128 hidden units: `gairl-n4` (window 4 x 4 = 16 values,
//! scratch 4 * 5 + 4 * 5 + 128 + 1 + 2 * 1 = 171), `mixgan` (window 2 x 4, Ω = 4: gate
//! 2 * 5 + 2 * 5 + 128 + 4 = 152, + 2 * 4 = 160), `optiongan` (window 1 x 4, Ω = 4: 156).
//! Larger models use [`verify_with`] and its const parameters; a model that does not fit
//! is reported as [`GoldenError::Eval`] with [`EvalError::ScratchTooSmall`] or
//! [`EvalError::WindowTooSmall`], never truncated.
//!
//! ## What is compared (each counted in [`Report::checked`])
//! Per step record `t` of an episode:
//! * `obs` (each value): at `t = 0` the observation of the recorded float64 initial state
//!   ([`Environment::reset_to_state`]), for `t > 0` the observation after stepping the environment
//!   (default [`gairl_core::env::Trig::LIBM`]) with the previous record's sampled action;
//! * whether the episode is over (false for `t < T`, true at `t = T`);
//! * `probs` (each value), `greedy`, `sampled` (with the recorded `u`) from the
//!   [`PolicyRunner`] ([`PolicyRunner::probs`], [`PolicyRunner::act`],
//!   [`PolicyRunner::act_sampled`]) on the *recorded* observation;
//! * with a reward model: `reward`, `top` and `gate` (each value) from the
//!   [`RewardRunner`], reset at `t = 0`, after observing the recorded `s_t`;
//! * golden version 3 (an options policy, model format version 5): `probs`, `greedy`,
//!   `sampled` and the selected `head` from an [`OptionsRunner`] (window `WINDOW_CAP`,
//!   scratch `REWARD_SCRATCH`), reset at `t = 0`, after observing the recorded `s_t`.
//!
//! The policy and the reward see the recorded observations, so a dynamics difference shows
//! as `obs` mismatches only and does not cascade. Floats compare with `to_bits()`; an
//! expected NaN matches any NaN (NaN bits differ between targets; no fixture holds one).

use gairl_core::env::{Action, Env, EnvId, Environment, MAX_OBS};

use crate::error::{EvalError, LoadError};
#[cfg(feature = "gaussian")]
use crate::golden_gaussian::{GAUSSIAN_GOLDEN_VERSION, verify_gaussian};
use crate::model::load;
#[cfg(feature = "options")]
use crate::options::OptionsRunner;
use crate::policy::PolicyRunner;
#[cfg(feature = "gaussian")]
use crate::presets::PAPER_GAUSSIAN_SCRATCH;
use crate::presets::{PAPER_POLICY_SCRATCH, PAPER_REWARD_SCRATCH, PAPER_WINDOW_CAP};
use crate::reward::RewardRunner;
use crate::schema::env_from_tag;

/// The first 8 bytes of a golden file.
pub const GOLDEN_MAGIC: [u8; 8] = *b"GAIRLGLD";

/// The golden format version of a plain categorical policy.
pub const GOLDEN_VERSION: u32 = 1;

/// The golden format version of an options policy (model format version 5): version 1's
/// records with the selected head after `sampled`.
pub const OPTIONS_GOLDEN_VERSION: u32 = 3;

/// Bytes in a golden file's header.
pub const GOLDEN_HEADER_LEN: usize = 32;

/// Most gate outputs a golden file may declare (the model file's own size bound).
pub const MAX_GOLDEN_OPTIONS: u32 = 4096;

/// Why a golden file could not be read, or could not be replayed against a model.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum GoldenError {
    /// The file ends inside the header or an episode (`at`: byte offset of the field).
    Truncated {
        /// Offset of the field that does not fit.
        at: u32,
    },
    /// The first 8 bytes are not `GAIRLGLD`.
    BadMagic,
    /// A version other than [`GOLDEN_VERSION`] or [`OPTIONS_GOLDEN_VERSION`].
    UnsupportedVersion(u32),
    /// Unknown environment tag.
    UnknownEnv(u32),
    /// `obs_dim` or `n_actions` is not the environment's, or `options` is out of range.
    BadHeader,
    /// Bytes after the last declared episode.
    TrailingBytes {
        /// Bytes too many.
        extra: u32,
    },
    /// An episode's size overflows (a corrupt step count).
    TooLong,
    /// The model file was refused.
    Load(LoadError),
    /// The model has no policy (a golden file always records one).
    NoPolicy,
    /// The golden file and the model disagree on the environment, the sizes or the
    /// presence of a reward model.
    ModelMismatch,
    /// A runner could not be built for the model (buffers too small).
    Eval(EvalError),
}

impl core::fmt::Display for GoldenError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            GoldenError::Truncated { at } => write!(f, "golden file truncated at byte {at}"),
            GoldenError::BadMagic => f.write_str("not a golden file (bad magic)"),
            GoldenError::UnsupportedVersion(v) => write!(f, "unsupported golden version {v}"),
            GoldenError::UnknownEnv(t) => write!(f, "unknown environment tag {t}"),
            GoldenError::BadHeader => f.write_str("golden header sizes disagree with its env"),
            GoldenError::TrailingBytes { extra } => {
                write!(f, "{extra} bytes after the last golden episode")
            }
            GoldenError::TooLong => f.write_str("golden episode size overflows"),
            GoldenError::Load(e) => write!(f, "model refused: {e}"),
            GoldenError::NoPolicy => f.write_str("model has no policy"),
            GoldenError::ModelMismatch => f.write_str("golden file and model disagree"),
            GoldenError::Eval(e) => write!(f, "cannot evaluate the model: {e}"),
        }
    }
}

impl core::error::Error for GoldenError {}

/// A run of little-endian `f32` values, in place in the file.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct F32s<'a>(pub(crate) &'a [u8]);

impl<'a> F32s<'a> {
    /// Number of values.
    pub fn len(&self) -> usize {
        self.0.len() / 4
    }

    /// `true` without values.
    pub fn is_empty(&self) -> bool {
        self.0.len() < 4
    }

    /// Value `i`, if in range.
    pub fn get(&self, i: usize) -> Option<f32> {
        self.bits(i).map(f32::from_bits)
    }

    /// The bits of value `i`, if in range.
    pub fn bits(&self, i: usize) -> Option<u32> {
        let at = i.checked_mul(4)?;
        let b = self.0.get(at..at.checked_add(4)?)?;
        Some(le32(b))
    }

    /// The values in order.
    pub fn iter(&self) -> impl Iterator<Item = f32> + 'a {
        self.0.chunks_exact(4).map(|c| f32::from_bits(le32(c)))
    }

    /// The raw bytes.
    pub fn bytes(&self) -> &'a [u8] {
        self.0
    }
}

/// A run of little-endian `f64` values, in place in the file.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct F64s<'a>(pub(crate) &'a [u8]);

impl<'a> F64s<'a> {
    /// Number of values.
    pub fn len(&self) -> usize {
        self.0.len() / 8
    }

    /// `true` without values.
    pub fn is_empty(&self) -> bool {
        self.0.len() < 8
    }

    /// The values in order.
    pub fn iter(&self) -> impl Iterator<Item = f64> + 'a {
        self.0.chunks_exact(8).map(|c| {
            let mut b = [0u8; 8];
            b.iter_mut().zip(c).for_each(|(d, s)| *d = *s);
            f64::from_le_bytes(b)
        })
    }
}

/// A `u32` from 4 little-endian bytes (0 for a shorter slice; callers pass exactly 4).
pub(crate) fn le32(b: &[u8]) -> u32 {
    match b {
        [a, b, c, d, ..] => u32::from_le_bytes([*a, *b, *c, *d]),
        _ => 0,
    }
}

/// Splits `n` bytes off the front of `rest`, or reports where the file ended.
pub(crate) fn take<'a>(
    rest: &mut &'a [u8],
    n: usize,
    base: usize,
    total: usize,
) -> Result<&'a [u8], GoldenError> {
    let at = total.saturating_sub(rest.len());
    let (head, tail) = rest.split_at_checked(n).ok_or(GoldenError::Truncated {
        at: sat32(base.saturating_add(at)),
    })?;
    *rest = tail;
    Ok(head)
}

pub(crate) fn take_u32(rest: &mut &[u8], base: usize, total: usize) -> Result<u32, GoldenError> {
    take(rest, 4, base, total).map(le32)
}

pub(crate) fn sat32(v: usize) -> u32 {
    u32::try_from(v).unwrap_or(u32::MAX)
}

/// The header fields of a golden file.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct GoldenHeader {
    /// The environment.
    pub env: EnvId,
    /// Observation length (the environment's).
    pub obs_dim: usize,
    /// Number of actions (the environment's).
    pub n_actions: usize,
    /// Gate outputs per record: 0 without a reward model, 1 without a gate.
    pub options: usize,
    /// Number of episodes.
    pub episodes: u32,
    /// Whether each record holds the selected head (version 3, an options policy).
    pub heads: bool,
}

impl GoldenHeader {
    /// Bytes in one step record.
    pub fn record_len(&self) -> usize {
        // Bounded by the header checks: obs_dim <= 4, n_actions <= 3, options <= 4096.
        let head = usize::from(self.heads);
        4 * (self.obs_dim + 1 + self.n_actions + 2 + head + RewardRecord::words(self.options))
    }
}

/// A checked golden file.
#[derive(Debug, Clone, Copy)]
pub struct Golden<'a> {
    header: GoldenHeader,
    body: &'a [u8],
}

impl<'a> Golden<'a> {
    /// Checks the header and the length of every episode (the file must end exactly after
    /// the last one).
    pub fn parse(bytes: &'a [u8]) -> Result<Self, GoldenError> {
        let total = bytes.len();
        let mut rest = bytes;
        let magic = take(&mut rest, 8, 0, total)?;
        if magic != GOLDEN_MAGIC {
            return Err(GoldenError::BadMagic);
        }
        let version = take_u32(&mut rest, 0, total)?;
        if version != GOLDEN_VERSION && version != OPTIONS_GOLDEN_VERSION {
            return Err(GoldenError::UnsupportedVersion(version));
        }
        let heads = version == OPTIONS_GOLDEN_VERSION;
        let tag = take_u32(&mut rest, 0, total)?;
        let env = u8::try_from(tag)
            .ok()
            .and_then(env_from_tag)
            .ok_or(GoldenError::UnknownEnv(tag))?;
        let obs_dim = take_u32(&mut rest, 0, total)?;
        let n_actions = take_u32(&mut rest, 0, total)?;
        let options = take_u32(&mut rest, 0, total)?;
        let episodes = take_u32(&mut rest, 0, total)?;
        // An options policy's heads are its reward's options: at least two.
        if obs_dim as usize != env.obs_dim()
            || n_actions as usize != env.n_actions()
            || options > MAX_GOLDEN_OPTIONS
            || (heads && options < 2)
        {
            return Err(GoldenError::BadHeader);
        }
        let header = GoldenHeader {
            env,
            obs_dim: env.obs_dim(),
            n_actions: env.n_actions(),
            options: options as usize,
            episodes,
            heads,
        };
        let golden = Golden { header, body: rest };
        // Walk every episode once so that iteration later cannot fail.
        golden.walk().check(episodes)?;
        Ok(golden)
    }

    /// The header.
    pub fn header(&self) -> &GoldenHeader {
        &self.header
    }

    /// The episodes in file order.
    pub fn episodes(&self) -> impl Iterator<Item = Episode<'a>> + 'a {
        let header = self.header;
        let mut walk = self.walk();
        (0..header.episodes).map_while(move |_| {
            let (steps, state, records) = walk.next_episode().ok()?;
            Some(Episode {
                header,
                steps,
                initial_state: F64s(state),
                records,
            })
        })
    }

    fn walk(&self) -> Walk<'a> {
        let h = &self.header;
        Walk::new(self.body, 8 * h.obs_dim, h.record_len())
    }
}

/// The episodes of a golden file of either version, after its 32-byte header: each is
/// `u32 T`, the initial state (`state_len` bytes), then `T + 1` records of `record_len`
/// bytes. Both readers walk with it (once to check the file, then to iterate).
pub(crate) struct Walk<'a> {
    state_len: usize,
    record_len: usize,
    rest: &'a [u8],
    total: usize,
}

impl<'a> Walk<'a> {
    /// A walk over `body`, the bytes after the header.
    pub(crate) fn new(body: &'a [u8], state_len: usize, record_len: usize) -> Self {
        Walk {
            state_len,
            record_len,
            rest: body,
            total: body.len(),
        }
    }

    /// The next episode: `T`, the initial state's bytes and the records' bytes.
    pub(crate) fn next_episode(&mut self) -> Result<(u32, &'a [u8], &'a [u8]), GoldenError> {
        let base = GOLDEN_HEADER_LEN;
        let steps = take_u32(&mut self.rest, base, self.total)?;
        let state = take(&mut self.rest, self.state_len, base, self.total)?;
        let len = (steps as usize)
            .checked_add(1)
            .and_then(|n| n.checked_mul(self.record_len))
            .ok_or(GoldenError::TooLong)?;
        let records = take(&mut self.rest, len, base, self.total)?;
        Ok((steps, state, records))
    }

    /// Walks `episodes` episodes and requires the file to end right after the last.
    pub(crate) fn check(mut self, episodes: u32) -> Result<(), GoldenError> {
        for _ in 0..episodes {
            self.next_episode()?;
        }
        if !self.rest.is_empty() {
            return Err(GoldenError::TrailingBytes {
                extra: sat32(self.rest.len()),
            });
        }
        Ok(())
    }
}

/// One recorded episode.
#[derive(Debug, Clone, Copy)]
pub struct Episode<'a> {
    header: GoldenHeader,
    /// Steps `T` taken (the episode has `T + 1` records).
    pub steps: u32,
    /// The environment's float64 state after reset.
    pub initial_state: F64s<'a>,
    records: &'a [u8],
}

impl<'a> Episode<'a> {
    /// The `T + 1` step records, `t = 0 .. T`.
    pub fn records(&self) -> impl Iterator<Item = StepRecord<'a>> + 'a {
        let h = self.header;
        self.records
            .chunks_exact(h.record_len())
            .map(move |r| StepRecord::split(&h, r))
    }
}

/// The reward part of a step record.
#[derive(Debug, Clone, Copy)]
pub struct RewardRecord<'a> {
    /// The reward model's value after observing `s_0 .. s_t`.
    pub reward: f32,
    /// The gate's top option.
    pub top: u32,
    /// The gate's probabilities (`options` values).
    pub gate: F32s<'a>,
}

/// One step record.
#[derive(Debug, Clone, Copy)]
pub struct StepRecord<'a> {
    /// The observation `s_t`.
    pub obs: F32s<'a>,
    /// The uniform number of the sampled action.
    pub u: f32,
    /// The policy's probabilities at `s_t`.
    pub probs: F32s<'a>,
    /// The most likely action.
    pub greedy: u32,
    /// The action drawn with `u` (taken, for `t < T`).
    pub sampled: u32,
    /// An options policy's selected head (golden version 3).
    pub head: Option<u32>,
    /// With a reward model: its outputs.
    pub reward: Option<RewardRecord<'a>>,
}

impl<'a> StepRecord<'a> {
    /// Cuts a record of exactly [`GoldenHeader::record_len`] bytes (shorter input gives
    /// empty fields, never a panic).
    fn split(h: &GoldenHeader, r: &'a [u8]) -> Self {
        let mut f = Fields(r);
        StepRecord {
            obs: f.f32s(h.obs_dim),
            u: f32::from_bits(f.word()),
            probs: f.f32s(h.n_actions),
            greedy: f.word(),
            sampled: f.word(),
            head: h.heads.then(|| f.word()),
            reward: RewardRecord::split(h.options, &mut f),
        }
    }
}

/// A cursor over a record's 4-byte fields, shared by both golden versions: a take past
/// the end gives the bytes that are left (a shorter field, read as 0), never a panic.
pub(crate) struct Fields<'a>(pub(crate) &'a [u8]);

impl<'a> Fields<'a> {
    /// The next `n` f32 values.
    pub(crate) fn f32s(&mut self, n: usize) -> F32s<'a> {
        let (a, b) = self.0.split_at(n.saturating_mul(4).min(self.0.len()));
        self.0 = b;
        F32s(a)
    }

    /// The next little-endian u32 (an action, an option, or an f32's bits).
    pub(crate) fn word(&mut self) -> u32 {
        le32(self.f32s(1).0)
    }
}

impl<'a> RewardRecord<'a> {
    /// 4-byte words in the reward part of a record with `options` gate outputs
    /// (`reward`, `top`, `gate[options]`); none without a reward model (`options == 0`).
    pub(crate) fn words(options: usize) -> usize {
        if options > 0 { 2 + options } else { 0 }
    }

    /// Cuts the reward part off the front of `f`, the same in both golden versions.
    pub(crate) fn split(options: usize, f: &mut Fields<'a>) -> Option<Self> {
        (options > 0).then(|| RewardRecord {
            reward: f32::from_bits(f.word()),
            top: f.word(),
            gate: f.f32s(options),
        })
    }
}

/// Which recorded value differed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Quantity {
    /// An observation value (dynamics).
    Obs,
    /// Whether the episode is over (`got`/`expected`: 1 over, 0 running).
    EpisodeOver,
    /// A policy probability.
    Probs,
    /// The greedy action.
    Greedy,
    /// The sampled action.
    Sampled,
    /// The reward.
    Reward,
    /// The gate's top option.
    TopOption,
    /// A gate probability.
    Gate,
    /// An options policy's selected head.
    Head,
    /// A Gaussian policy's (unclipped) mean, per action dimension.
    Mean,
    /// A Gaussian policy's deterministic action (the mean, clipped).
    Action,
    /// A Gaussian policy's sampled action (clipped; the one taken).
    SampledAction,
    /// An evaluation or environment call failed where the recording has a value
    /// (`got` is `u32::MAX`).
    Failed,
}

/// Where and how a value differed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Mismatch {
    /// Episode index.
    pub episode: u32,
    /// Step record `t`.
    pub step: u32,
    /// What differed.
    pub what: Quantity,
    /// Index within the value (observation, action or option index; 0 for scalars).
    pub index: u32,
    /// The recorded value (float bits, or the integer).
    pub expected: u32,
    /// The computed value (float bits, or the integer).
    pub got: u32,
}

/// What [`verify`] found.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Report {
    /// Values compared.
    pub checked: u32,
    /// Values that differed.
    pub mismatches: u32,
    /// The first difference, in file order.
    pub first_mismatch: Option<Mismatch>,
    /// Episodes replayed.
    pub episodes: u32,
    /// Step records replayed.
    pub records: u32,
}

impl Report {
    /// `true` when everything was compared equal (and something was compared).
    pub fn passed(&self) -> bool {
        self.mismatches == 0 && self.checked > 0
    }

    pub(crate) fn compare(
        &mut self,
        at: (u32, u32),
        what: Quantity,
        index: usize,
        expected: u32,
        got: u32,
    ) {
        self.checked = self.checked.saturating_add(1);
        if expected != got {
            self.mismatch(at, what, index, expected, got);
        }
    }

    pub(crate) fn compare_f32(
        &mut self,
        at: (u32, u32),
        what: Quantity,
        index: usize,
        expected: f32,
        got: f32,
    ) {
        self.checked = self.checked.saturating_add(1);
        let same = if expected.is_nan() {
            got.is_nan()
        } else {
            expected.to_bits() == got.to_bits()
        };
        if !same {
            self.mismatch(at, what, index, expected.to_bits(), got.to_bits());
        }
    }

    /// Compares a recorded run of floats with computed ones; a length difference counts
    /// one mismatch per missing or extra value.
    pub(crate) fn compare_f32s(
        &mut self,
        at: (u32, u32),
        what: Quantity,
        expected: F32s<'_>,
        got: &[f32],
    ) {
        let n = expected.len().max(got.len());
        for i in 0..n {
            match (expected.get(i), got.get(i)) {
                (Some(e), Some(g)) => self.compare_f32(at, what, i, e, *g),
                (e, _) => {
                    self.checked = self.checked.saturating_add(1);
                    let e = e.map_or(u32::MAX, f32::to_bits);
                    self.mismatch(at, what, i, e, u32::MAX);
                }
            }
        }
    }

    /// A failed call where `count` values were expected.
    pub(crate) fn failed(&mut self, at: (u32, u32), count: usize) {
        for i in 0..count.max(1) {
            self.checked = self.checked.saturating_add(1);
            self.mismatch(at, Quantity::Failed, i, 0, u32::MAX);
        }
    }

    fn mismatch(&mut self, at: (u32, u32), what: Quantity, index: usize, expected: u32, got: u32) {
        self.mismatches = self.mismatches.saturating_add(1);
        if self.first_mismatch.is_none() {
            self.first_mismatch = Some(Mismatch {
                episode: at.0,
                step: at.1,
                what,
                index: sat32(index),
                expected,
                got,
            });
        }
    }
}

/// Replays `golden` against `model` with the paper presets' buffers (they fit every
/// committed fixture; see the module docs). A version-2 golden file (continuous actions) is
/// replayed by `golden_gaussian::verify_gaussian` with `PaperGaussianRunner`'s buffer
/// (feature `gaussian`; without it, [`GoldenError::UnsupportedVersion`]).
pub fn verify(model: &[u8], golden: &[u8]) -> Result<Report, GoldenError> {
    // Version 2 records continuous actions: a Gaussian policy's golden file.
    #[cfg(feature = "gaussian")]
    if golden.get(8..12).map(le32) == Some(GAUSSIAN_GOLDEN_VERSION) {
        return verify_gaussian::<PAPER_GAUSSIAN_SCRATCH>(model, golden);
    }
    verify_with::<PAPER_POLICY_SCRATCH, PAPER_WINDOW_CAP, PAPER_REWARD_SCRATCH>(model, golden)
}

/// [`verify`] with runner buffers of `POLICY_SCRATCH`, `WINDOW_CAP` and `REWARD_SCRATCH`
/// values (see [`PolicyRunner`] and [`RewardRunner`]). The runners live on the stack:
/// `4 * (POLICY_SCRATCH + WINDOW_CAP + REWARD_SCRATCH)` bytes plus a few hundred.
pub fn verify_with<
    const POLICY_SCRATCH: usize,
    const WINDOW_CAP: usize,
    const REWARD_SCRATCH: usize,
>(
    model: &[u8],
    golden: &[u8],
) -> Result<Report, GoldenError> {
    let golden = Golden::parse(golden)?;
    let h = *golden.header();
    let model = load(model).map_err(GoldenError::Load)?;
    if model.env() != h.env {
        return Err(GoldenError::ModelMismatch);
    }
    let mut rr = match (model.reward(), h.options) {
        (None, 0) => None,
        (Some(r), o) if o == r.options() => {
            Some(RewardRunner::<WINDOW_CAP, REWARD_SCRATCH>::new(r).map_err(GoldenError::Eval)?)
        }
        _ => return Err(GoldenError::ModelMismatch),
    };
    // Version 3: the options policy, its runner's scratch `REWARD_SCRATCH` values (the
    // gate's pass and then the head's reuse it). Its model loads only with the feature.
    #[cfg(feature = "options")]
    if h.heads {
        let policy = model.options().ok_or(GoldenError::NoPolicy)?;
        let runner = OptionsRunner::<WINDOW_CAP, REWARD_SCRATCH>::new(policy);
        let mut pi = OptionsReplay {
            runner: runner.map_err(GoldenError::Eval)?,
            head: None,
        };
        return Ok(replay(&golden, &mut pi, rr.as_mut()));
    }
    let policy = model.policy().ok_or(GoldenError::NoPolicy)?;
    let mut pi = PolicyRunner::<POLICY_SCRATCH>::new(policy).map_err(GoldenError::Eval)?;
    Ok(replay(&golden, &mut pi, rr.as_mut()))
}

/// An options runner as a replayed policy: each record's observation enters its window
/// once ([`ReplayPolicy::observe`]), then the three calls evaluate that window.
#[cfg(feature = "options")]
struct OptionsReplay<'a, const W: usize, const S: usize> {
    runner: OptionsRunner<'a, W, S>,
    head: Option<usize>,
}

#[cfg(feature = "options")]
impl<const W: usize, const S: usize> ReplayPolicy for OptionsReplay<'_, W, S> {
    fn observe(&mut self, t: usize, obs: &[f32]) -> Result<(), EvalError> {
        if t == 0 {
            self.runner.reset();
        }
        self.head = None;
        self.runner.observe(obs)
    }
    fn probs(&mut self, _obs: &[f32]) -> Result<&[f32], EvalError> {
        let p = self.runner.probs()?;
        self.head = Some(p.head);
        Ok(p.probs)
    }
    fn act(&mut self, _obs: &[f32]) -> Result<usize, EvalError> {
        self.runner.act().map(|a| a.action)
    }
    fn act_sampled(&mut self, _obs: &[f32], u: f32) -> Result<usize, EvalError> {
        self.runner.act_sampled(u).map(|a| a.action)
    }
    fn head(&self) -> Option<usize> {
        self.head
    }
}

/// What a replay asks of a policy runner: the float one and the int8 one both answer.
pub(crate) trait ReplayPolicy {
    /// Takes record `t`'s observation before the calls below (a policy with a window
    /// keeps it; a plain one needs nothing).
    fn observe(&mut self, _t: usize, _obs: &[f32]) -> Result<(), EvalError> {
        Ok(())
    }
    /// The head the last [`ReplayPolicy::probs`] selected (an options policy only).
    fn head(&self) -> Option<usize> {
        None
    }
    /// The action probabilities.
    fn probs(&mut self, obs: &[f32]) -> Result<&[f32], EvalError>;
    /// The greedy action.
    fn act(&mut self, obs: &[f32]) -> Result<usize, EvalError>;
    /// The action sampled with the uniform draw `u`.
    fn act_sampled(&mut self, obs: &[f32], u: f32) -> Result<usize, EvalError>;
}

/// What a replay asks of a reward runner.
pub(crate) trait ReplayReward {
    /// Empties the window (every episode start).
    fn reset(&mut self);
    /// Observes `obs`, then the reward, top option and gate of the window.
    fn observe_value(&mut self, obs: &[f32]) -> Result<(f32, usize, &[f32]), EvalError>;
}

impl<const S: usize> ReplayPolicy for PolicyRunner<'_, S> {
    fn probs(&mut self, obs: &[f32]) -> Result<&[f32], EvalError> {
        PolicyRunner::probs(self, obs)
    }
    fn act(&mut self, obs: &[f32]) -> Result<usize, EvalError> {
        PolicyRunner::act(self, obs)
    }
    fn act_sampled(&mut self, obs: &[f32], u: f32) -> Result<usize, EvalError> {
        PolicyRunner::act_sampled(self, obs, u)
    }
}

impl<const W: usize, const S: usize> ReplayReward for RewardRunner<'_, W, S> {
    fn reset(&mut self) {
        RewardRunner::reset(self);
    }
    fn observe_value(&mut self, obs: &[f32]) -> Result<(f32, usize, &[f32]), EvalError> {
        self.observe(obs)?;
        let v = self.value()?;
        Ok((v.reward, v.top_option, v.gate))
    }
}

/// Replays every episode of `golden`: the dynamics from each initial state, stepped with
/// the recorded sampled actions, then the policy's and the reward's outputs per record.
pub(crate) fn replay<P: ReplayPolicy, R: ReplayReward>(
    golden: &Golden<'_>,
    pi: &mut P,
    mut rr: Option<&mut R>,
) -> Report {
    let h = *golden.header();
    let d = h.obs_dim;
    let mut report = Report::default();
    let mut state = [0.0f64; MAX_OBS];
    let mut env_obs = [0.0f32; MAX_OBS];
    let mut obs = [0.0f32; MAX_OBS];
    for (e, episode) in golden.episodes().enumerate() {
        let e = sat32(e);
        report.episodes = report.episodes.saturating_add(1);
        state
            .iter_mut()
            .zip(episode.initial_state.iter())
            .for_each(|(s, v)| *s = v);
        let mut env = Env::new(h.env);
        let env_obs = env_obs.get_mut(..d).unwrap_or(&mut []);
        let obs = obs.get_mut(..d).unwrap_or(&mut []);
        let mut env_ok = env
            .reset_to_state(state.get(..d).unwrap_or(&[]))
            .and_then(|()| env.observe(env_obs))
            .is_ok();
        let mut prev_action: Option<usize> = None;
        for (t, rec) in episode.records().enumerate() {
            let at = (e, sat32(t));
            report.records = report.records.saturating_add(1);
            obs.iter_mut().zip(rec.obs.iter()).for_each(|(o, v)| *o = v);
            // Dynamics: step with the previous record's sampled action.
            if let Some(a) = prev_action {
                env_ok = env_ok && env.step(Action::Discrete(a), env_obs).is_ok();
            }
            if env_ok {
                report.compare_f32s(at, Quantity::Obs, rec.obs, env_obs);
                let over = t as u64 == u64::from(episode.steps);
                report.compare(
                    at,
                    Quantity::EpisodeOver,
                    0,
                    over.into(),
                    env.episode_over().into(),
                );
            } else {
                report.failed(at, d + 1);
            }
            prev_action = Some(rec.sampled as usize);
            // Policy.
            let observed = pi.observe(t, obs);
            match observed.and_then(|()| pi.probs(obs)) {
                Ok(p) => report.compare_f32s(at, Quantity::Probs, rec.probs, p),
                Err(_) => report.failed(at, rec.probs.len()),
            }
            if let Some(want) = rec.head {
                match pi.head() {
                    Some(k) => report.compare(at, Quantity::Head, 0, want, sat32(k)),
                    None => report.failed(at, 1),
                }
            }
            match pi.act(obs) {
                Ok(a) => report.compare(at, Quantity::Greedy, 0, rec.greedy, sat32(a)),
                Err(_) => report.failed(at, 1),
            }
            match pi.act_sampled(obs, rec.u) {
                Ok(a) => report.compare(at, Quantity::Sampled, 0, rec.sampled, sat32(a)),
                Err(_) => report.failed(at, 1),
            }
            if let (Some(rr), Some(want)) = (rr.as_deref_mut(), rec.reward) {
                compare_reward(&mut report, at, rr, obs, &want);
            }
        }
    }
    report
}

/// The reward runner's reward, top option and gate after observing `obs` against one
/// record's (both golden versions); the window starts afresh at step `at.1 == 0`.
pub(crate) fn compare_reward<R: ReplayReward>(
    report: &mut Report,
    at: (u32, u32),
    rr: &mut R,
    obs: &[f32],
    want: &RewardRecord<'_>,
) {
    if at.1 == 0 {
        rr.reset();
    }
    match rr.observe_value(obs) {
        Ok((reward, top, gate)) => {
            report.compare_f32(at, Quantity::Reward, 0, want.reward, reward);
            report.compare(at, Quantity::TopOption, 0, want.top, sat32(top));
            report.compare_f32s(at, Quantity::Gate, want.gate, gate);
        }
        Err(_) => report.failed(at, 2 + want.gate.len()),
    }
}
