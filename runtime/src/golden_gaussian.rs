//! Golden files of Gaussian policies (golden format version 2, `fixtures/README.md`): the
//! reader and [`verify_gaussian`], which replays every recorded episode through the
//! environment and a [`GaussianRunner`] and compares every value bit for bit.
//!
//! Feature `golden`, like [`crate::golden`], whose [`Report`], [`Quantity`] and
//! [`GoldenError`] it shares: `no_std`, no allocation, no `unsafe`, no panic on any input.
//! [`crate::golden::verify`] hands version-2 files here, so the firmware and the
//! cross-target tests replay both kinds through one call.
//!
//! Per step record `t`: the observation (at `t = 0` from the recorded float64 initial
//! state, later after stepping the environment with the previous record's sampled action)
//! and whether the episode is over; then, on the *recorded* observation, the runner's
//! unclipped [`GaussianRunner::mean`], its deterministic [`GaussianRunner::act`] and its
//! [`GaussianRunner::act_sampled`] with the recorded standard-normal draws; with a reward
//! model (header field `options` > 0), the [`RewardRunner`]'s reward, top option and gate
//! after observing the recorded `s_t`, reset at `t = 0`, as in version 1.

use gairl_core::env::{Action, Env, EnvId, Environment, MAX_OBS};

use crate::gaussian::GaussianRunner;
use crate::golden::{
    F32s, F64s, Fields, GOLDEN_MAGIC, GoldenError, MAX_GOLDEN_OPTIONS, Quantity, ReplayReward,
    Report, RewardRecord, Walk, compare_reward, sat32, take, take_u32,
};
use crate::model::load;
use crate::presets::{PAPER_MAX_ACTION_DIM, PAPER_REWARD_SCRATCH, PAPER_WINDOW_CAP};
use crate::reward::RewardRunner;
use crate::schema::env_from_v4_tag;

/// The golden format version of continuous-action (Gaussian policy) files.
pub const GAUSSIAN_GOLDEN_VERSION: u32 = 2;

/// The header fields of a version-2 golden file.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct GaussianGoldenHeader {
    /// The (continuous) environment.
    pub env: EnvId,
    /// Observation length (the environment's).
    pub obs_dim: usize,
    /// Action dimensions (the environment's).
    pub action_dim: usize,
    /// Length of the environment's float64 state (each episode's initial state).
    pub state_dim: usize,
    /// Gate outputs per record: 0 without a reward model, 1 without a gate.
    pub options: usize,
    /// Number of episodes.
    pub episodes: u32,
}

impl GaussianGoldenHeader {
    /// Bytes in one step record: `obs`, then `z`, `mean`, `act`, `sampled` (f32 each),
    /// then with `options > 0` the reward's part (`reward`, `top`, `gate[options]`).
    pub fn record_len(&self) -> usize {
        // Bounded by the header checks: obs_dim <= MAX_OBS, action_dim <= 6,
        // options <= MAX_GOLDEN_OPTIONS.
        4 * (self.obs_dim + 4 * self.action_dim + RewardRecord::words(self.options))
    }
}

/// One step record.
#[derive(Debug, Clone, Copy)]
pub struct GaussianRecord<'a> {
    /// The observation `s_t`.
    pub obs: F32s<'a>,
    /// The standard-normal draws of the sampled action.
    pub z: F32s<'a>,
    /// The policy's mean at `s_t`, unclipped.
    pub mean: F32s<'a>,
    /// The deterministic action: the mean, clipped to the bounds.
    pub act: F32s<'a>,
    /// `mean + exp(log_std) * z`, clipped: for `t < T` the action taken.
    pub sampled: F32s<'a>,
    /// With a reward model: its outputs.
    pub reward: Option<RewardRecord<'a>>,
}

/// One recorded episode.
#[derive(Debug, Clone, Copy)]
pub struct GaussianEpisode<'a> {
    header: GaussianGoldenHeader,
    /// Steps `T` taken (the episode has `T + 1` records).
    pub steps: u32,
    /// The environment's float64 state after reset.
    pub initial_state: F64s<'a>,
    records: &'a [u8],
}

impl<'a> GaussianEpisode<'a> {
    /// The `T + 1` step records, `t = 0 .. T`.
    pub fn records(&self) -> impl Iterator<Item = GaussianRecord<'a>> + 'a {
        let h = self.header;
        self.records
            .chunks_exact(h.record_len())
            .map(move |r| GaussianRecord::split(&h, r))
    }
}

impl<'a> GaussianRecord<'a> {
    /// Cuts a record of exactly [`GaussianGoldenHeader::record_len`] bytes (shorter input
    /// gives empty fields, never a panic).
    fn split(h: &GaussianGoldenHeader, r: &'a [u8]) -> Self {
        let (mut f, a) = (Fields(r), h.action_dim);
        GaussianRecord {
            obs: f.f32s(h.obs_dim),
            z: f.f32s(a),
            mean: f.f32s(a),
            act: f.f32s(a),
            sampled: f.f32s(a),
            reward: RewardRecord::split(h.options, &mut f),
        }
    }
}

/// A checked version-2 golden file.
#[derive(Debug, Clone, Copy)]
pub struct GaussianGolden<'a> {
    header: GaussianGoldenHeader,
    body: &'a [u8],
}

impl<'a> GaussianGolden<'a> {
    /// Checks the header (magic, version 2, a continuous environment and its sizes, at
    /// most [`MAX_GOLDEN_OPTIONS`] reward options) and the length of every episode (the file must end exactly after
    /// the last one).
    pub fn parse(bytes: &'a [u8]) -> Result<Self, GoldenError> {
        let total = bytes.len();
        let mut rest = bytes;
        if take(&mut rest, 8, 0, total)? != GOLDEN_MAGIC {
            return Err(GoldenError::BadMagic);
        }
        let version = take_u32(&mut rest, 0, total)?;
        if version != GAUSSIAN_GOLDEN_VERSION {
            return Err(GoldenError::UnsupportedVersion(version));
        }
        let tag = take_u32(&mut rest, 0, total)?;
        let env = u8::try_from(tag)
            .ok()
            .and_then(env_from_v4_tag)
            .filter(EnvId::is_continuous)
            .ok_or(GoldenError::UnknownEnv(tag))?;
        let mut fields = [0u32; 4];
        for f in fields.iter_mut() {
            *f = take_u32(&mut rest, 0, total)?;
        }
        let [obs_dim, action_dim, options, episodes] = fields;
        let env_action_dim = env.action_dim().unwrap_or(0);
        if obs_dim as usize != env.obs_dim()
            || action_dim as usize != env_action_dim
            || env_action_dim > PAPER_MAX_ACTION_DIM
            || options > MAX_GOLDEN_OPTIONS
        {
            return Err(GoldenError::BadHeader);
        }
        let header = GaussianGoldenHeader {
            env,
            obs_dim: env.obs_dim(),
            action_dim: env_action_dim,
            state_dim: Env::new(env).state().len(),
            options: options as usize,
            episodes,
        };
        let golden = GaussianGolden { header, body: rest };
        golden.walk().check(episodes)?;
        Ok(golden)
    }

    /// The header.
    pub fn header(&self) -> &GaussianGoldenHeader {
        &self.header
    }

    /// The episodes in file order.
    pub fn episodes(&self) -> impl Iterator<Item = GaussianEpisode<'a>> + 'a {
        let header = self.header;
        let mut walk = self.walk();
        (0..header.episodes).map_while(move |_| {
            let (steps, state, records) = walk.next_episode().ok()?;
            Some(GaussianEpisode {
                header,
                steps,
                initial_state: F64s(state),
                records,
            })
        })
    }

    /// The shared walk ([`crate::golden`]'s), with this version's state and records.
    fn walk(&self) -> Walk<'a> {
        let h = &self.header;
        Walk::new(self.body, 8 * h.state_dim, h.record_len())
    }
}

/// Replays a version-2 `golden` against `model` (a Gaussian policy of the same
/// environment, with a reward model exactly when the file records one) with a
/// [`GaussianRunner`] of `SCRATCH` values and the paper presets' reward buffers
/// ([`crate::PaperRewardRunner`]).
pub fn verify_gaussian<const SCRATCH: usize>(
    model: &[u8],
    golden: &[u8],
) -> Result<Report, GoldenError> {
    verify_gaussian_with::<SCRATCH, PAPER_WINDOW_CAP, PAPER_REWARD_SCRATCH>(model, golden)
}

/// [`verify_gaussian`] with a [`RewardRunner`] of `WINDOW_CAP` window values and
/// `REWARD_SCRATCH` scratch values (unused without a reward model).
pub fn verify_gaussian_with<
    const SCRATCH: usize,
    const WINDOW_CAP: usize,
    const REWARD_SCRATCH: usize,
>(
    model: &[u8],
    golden: &[u8],
) -> Result<Report, GoldenError> {
    let golden = GaussianGolden::parse(golden)?;
    let h = *golden.header();
    let model = load(model).map_err(GoldenError::Load)?;
    if model.env() != h.env {
        return Err(GoldenError::ModelMismatch);
    }
    let policy = model.gaussian().ok_or(GoldenError::NoPolicy)?;
    let mut pi = GaussianRunner::<SCRATCH>::new(policy).map_err(GoldenError::Eval)?;
    let mut rr = match (model.reward(), h.options) {
        (None, 0) => None,
        (Some(r), o) if o == r.options() => {
            Some(RewardRunner::<WINDOW_CAP, REWARD_SCRATCH>::new(r).map_err(GoldenError::Eval)?)
        }
        _ => return Err(GoldenError::ModelMismatch),
    };
    Ok(replay(&golden, &mut pi, rr.as_mut()))
}

/// Every episode: the dynamics from the initial state, stepped with the recorded sampled
/// actions, then the policy's three outputs and the reward's per record.
fn replay<const S: usize, R: ReplayReward>(
    golden: &GaussianGolden<'_>,
    pi: &mut GaussianRunner<'_, S>,
    mut rr: Option<&mut R>,
) -> Report {
    let h = *golden.header();
    let (d, a) = (h.obs_dim, h.action_dim);
    let mut report = Report::default();
    let mut buf = Buffers {
        state: [0.0; MAX_OBS],
        env_obs: [0.0; MAX_OBS],
        obs: [0.0; MAX_OBS],
        z: [0.0; PAPER_MAX_ACTION_DIM],
        taken: [0.0; PAPER_MAX_ACTION_DIM],
        out: [0.0; PAPER_MAX_ACTION_DIM],
    };
    for (e, episode) in golden.episodes().enumerate() {
        let e = sat32(e);
        report.episodes = report.episodes.saturating_add(1);
        let state = buf.state.get_mut(..h.state_dim).unwrap_or(&mut []);
        state
            .iter_mut()
            .zip(episode.initial_state.iter())
            .for_each(|(s, v)| *s = v);
        let mut env = Env::new(h.env);
        let env_obs = buf.env_obs.get_mut(..d).unwrap_or(&mut []);
        let mut env_ok = env
            .reset_to_state(state)
            .and_then(|()| env.observe(env_obs))
            .is_ok();
        for (t, rec) in episode.records().enumerate() {
            let at = (e, sat32(t));
            report.records = report.records.saturating_add(1);
            let taken = buf.taken.get_mut(..a).unwrap_or(&mut []);
            if t > 0 {
                env_ok = env_ok && env.step(Action::Continuous(taken), env_obs).is_ok();
            }
            if env_ok {
                report.compare_f32s(at, Quantity::Obs, rec.obs, env_obs);
                let over = t as u64 == u64::from(episode.steps);
                let now = env.episode_over();
                report.compare(at, Quantity::EpisodeOver, 0, over.into(), now.into());
            } else {
                report.failed(at, d + 1);
            }
            taken
                .iter_mut()
                .zip(rec.sampled.iter())
                .for_each(|(x, v)| *x = v);
            let obs = buf.obs.get_mut(..d).unwrap_or(&mut []);
            obs.iter_mut().zip(rec.obs.iter()).for_each(|(o, v)| *o = v);
            let z = buf.z.get_mut(..a).unwrap_or(&mut []);
            z.iter_mut().zip(rec.z.iter()).for_each(|(x, v)| *x = v);
            let out = buf.out.get_mut(..a).unwrap_or(&mut []);
            compare_policy(&mut report, at, pi, (obs, z, out), &rec);
            if let (Some(rr), Some(want)) = (rr.as_deref_mut(), rec.reward) {
                compare_reward(&mut report, at, rr, obs, &want);
            }
        }
    }
    report
}

/// The replay's fixed buffers (environment state and observations, draws, actions).
struct Buffers {
    state: [f64; MAX_OBS],
    env_obs: [f32; MAX_OBS],
    obs: [f32; MAX_OBS],
    z: [f32; PAPER_MAX_ACTION_DIM],
    taken: [f32; PAPER_MAX_ACTION_DIM],
    out: [f32; PAPER_MAX_ACTION_DIM],
}

/// The runner's mean, deterministic and sampled actions against one record's.
fn compare_policy<const S: usize>(
    report: &mut Report,
    at: (u32, u32),
    pi: &mut GaussianRunner<'_, S>,
    (obs, z, out): (&[f32], &[f32], &mut [f32]),
    rec: &GaussianRecord<'_>,
) {
    match pi.mean(obs) {
        Ok(m) => report.compare_f32s(at, Quantity::Mean, rec.mean, m),
        Err(_) => report.failed(at, rec.mean.len()),
    }
    match pi.act(obs, out) {
        Ok(()) => report.compare_f32s(at, Quantity::Action, rec.act, out),
        Err(_) => report.failed(at, rec.act.len()),
    }
    match pi.act_sampled(obs, z, out) {
        Ok(()) => report.compare_f32s(at, Quantity::SampledAction, rec.sampled, out),
        Err(_) => report.failed(at, rec.sampled.len()),
    }
}
