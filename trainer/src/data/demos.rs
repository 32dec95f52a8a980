//! Expert demonstrations: recording, the file format, validation, and NumPy `.npz` exchange.
//!
//! ## File format (`.json`, version 1)
//! ```json
//! { "format": "gairl-demos", "version": 1, "env": "cartpole-v0", "obs_dim": 4,
//!   "n_actions": 2, "source": "free text",
//!   "episodes": [ { "obs": [..], "actions": [..], "return": 200.0, "terminated": false } ] }
//! ```
//! Episode `k` with `T` steps holds `obs`, `T + 1` observations flattened row by row
//! (`s_0 .. s_T`, the last one after the final step), and `actions`, `T` integers.
//! `return` is the sum of the true rewards. f32 values are written in their shortest
//! round-trip decimal form, so a file read back gives the same bits.
//!
//! ## Continuous actions (`.json`, version 2)
//! Demonstrations of a continuous-action task (Pendulum-v1, MountainCarContinuous-v0) are
//! version 2: the header adds `"act_dim"` (and `n_actions` is 0), and each episode holds
//! `"continuous_actions"`, `T` vectors of `act_dim` values as the policy drew them (the
//! environment clips them to its bounds), instead of `actions`. Discrete demonstrations are
//! still written as version 1, byte for byte as before.
//!
//! ## NumPy (`.npz`)
//! Arrays `obs` (float32, `[sum(T_k + 1), obs_dim]`), `acts` (int64, `[sum(T_k)]`),
//! `ep_lengths` (int64, `[episodes]`, the `T_k`), and optionally `returns` (float64) and
//! `terminated` (bool), one per episode, and `env_id` (uint8, the environment's name in
//! UTF-8; without it the observation size and episode lengths decide). This is the layout
//! of `imitation`'s trajectories concatenated. For continuous actions `acts` is float32
//! `[sum(T_k), act_dim]` and `returns` is required (the reward depends on the actions).
//!
//! The adversarial methods use only `obs`; behavioural cloning uses `actions` too.

use crate::data::rollout::{self, Actor, BatchSize, Path};
use crate::env_source::EnvSource;
use crate::formats::fsio;
use crate::formats::npz::{self, NpyArray, NpyData};
use crate::rng::{Purpose, Streams};
use anyhow::{Context, Result, bail};
use gairl_core::env::EnvId;
use gairl_core::gaussian::GaussianShape;
use gairl_core::policy::PolicyShape;
use gairl_core::policy_options::OptionsShape;
use gairl_core::reward::RewardShape;
use serde::{Deserialize, Serialize};
use std::path::Path as FsPath;

/// One demonstrated episode.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DemoEpisode {
    /// `T + 1` observations, flattened.
    pub obs: Vec<f32>,
    /// `T` discrete actions (empty for continuous actions).
    pub actions: Vec<u32>,
    /// `T` continuous actions of `act_dim` values each (empty for discrete actions).
    #[serde(
        default,
        rename = "continuous_actions",
        skip_serializing_if = "Vec::is_empty"
    )]
    pub continuous: Vec<Vec<f32>>,
    /// Sum of true rewards.
    #[serde(rename = "return")]
    pub ret: f64,
    /// Whether the episode ended in a terminal state.
    #[serde(default)]
    pub terminated: bool,
}

impl DemoEpisode {
    /// Steps `T` (one action per step, discrete or continuous).
    pub fn len(&self) -> usize {
        self.actions.len().max(self.continuous.len())
    }

    /// `true` without steps.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// A set of demonstrations for one environment.
#[derive(Debug, Clone, PartialEq)]
pub struct Demos {
    /// Environment.
    pub env: EnvSource,
    /// Where they came from (free text).
    pub source: String,
    /// Episodes.
    pub episodes: Vec<DemoEpisode>,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct DemoFile {
    format: String,
    version: u32,
    env: String,
    obs_dim: usize,
    n_actions: usize,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    act_dim: Option<usize>,
    #[serde(default)]
    source: String,
    episodes: Vec<DemoEpisode>,
}

const FORMAT: &str = "gairl-demos";
/// The newest version this reads; discrete demonstrations are still written as version 1.
const VERSION: u32 = 2;

impl Demos {
    /// Checks sizes, finiteness and actions; names the first problem found.
    pub fn validate(&self) -> Result<()> {
        if self.episodes.is_empty() {
            bail!("no episodes");
        }
        let d = self.env.obs_dim();
        for (k, ep) in self.episodes.iter().enumerate() {
            if ep.is_empty() {
                bail!("episode {k} has no steps");
            }
            if ep.obs.len() != (ep.len() + 1) * d {
                bail!(
                    "episode {k}: {} observation values, expected (steps + 1) * obs_dim = ({} + 1) * {d}; is this a demo of another environment?",
                    ep.obs.len(),
                    ep.len()
                );
            }
            if let Some(i) = ep.obs.iter().position(|v| !v.is_finite()) {
                bail!(
                    "episode {k}: observation {} (step {}) is {} (not finite)",
                    i % d,
                    i / d,
                    ep.obs[i]
                );
            }
            self.check_actions(k, ep)?;
            let max_steps = self.env.max_episode_steps() as usize;
            if ep.len() > max_steps {
                bail!(
                    "episode {k} has {} steps, more than the {max_steps} of {}'s time limit",
                    ep.len(),
                    self.env.name()
                );
            }
            if !ep.ret.is_finite() {
                bail!("episode {k}: return is not finite");
            }
            // Every step pays at most the largest per-step |reward| (the registered tasks
            // pay a constant).
            let max_return = ep.len() as f64 * self.env.step_reward_bound();
            if libm::fabs(ep.ret) > max_return {
                bail!(
                    "episode {k}: return {:e} is impossible in {} steps of {} (|return| <= {max_return})",
                    ep.ret,
                    ep.len(),
                    self.env.name()
                );
            }
        }
        Ok(())
    }

    /// Episode `k`'s actions fit the environment's action space: discrete ones in range,
    /// or continuous vectors of its size with finite values.
    fn check_actions(&self, k: usize, ep: &DemoEpisode) -> Result<()> {
        let env = self.env;
        let Some(dim) = env.action_dim() else {
            if !ep.continuous.is_empty() {
                bail!("episode {k}: continuous actions, but {env} has discrete actions");
            }
            if let Some(a) = ep.actions.iter().find(|&&a| a as usize >= env.n_actions()) {
                bail!(
                    "episode {k}: action {a} out of range for {} ({} actions)",
                    env.name(),
                    env.n_actions()
                );
            }
            return Ok(());
        };
        if !ep.actions.is_empty() {
            bail!(
                "episode {k}: discrete actions, but {env} has continuous actions of {dim} values"
            );
        }
        for (t, a) in ep.continuous.iter().enumerate() {
            if a.len() != dim {
                bail!(
                    "episode {k}: step {t}'s action has {} values, {env} takes {dim}",
                    a.len()
                );
            }
            if let Some(v) = a.iter().find(|v| !v.is_finite()) {
                bail!("episode {k}: step {t}'s action is {v} (not finite)");
            }
        }
        Ok(())
    }

    /// Total steps.
    pub fn steps(&self) -> usize {
        self.episodes.iter().map(DemoEpisode::len).sum()
    }

    /// Mean and standard deviation of the returns.
    pub fn return_stats(&self) -> (f64, f64) {
        let r: Vec<f64> = self.episodes.iter().map(|e| e.ret).collect();
        let (m, s, _, _) = crate::data::eval::stats(&r);
        (m, s)
    }

    /// The first `n` episodes chosen at random with `seed` (the authors' code took the
    /// first `n` of the file, which for MountainCar are the shortest). Returns the chosen
    /// indices too, to be recorded.
    pub fn choose(&self, n: usize, seed: u64) -> Result<(Demos, Vec<usize>)> {
        if n == 0 || n > self.episodes.len() {
            bail!(
                "asked for {n} demonstrations but the file holds {}",
                self.episodes.len()
            );
        }
        let mut idx: Vec<usize> = (0..self.episodes.len()).collect();
        Streams::new(seed)
            .get(Purpose::DemoChoice, 0, 0)
            .shuffle(&mut idx);
        idx.truncate(n);
        idx.sort_unstable();
        let episodes = idx.iter().map(|&i| self.episodes[i].clone()).collect();
        Ok((
            Demos {
                env: self.env,
                source: self.source.clone(),
                episodes,
            },
            idx,
        ))
    }

    /// FNV-1a-64 of the demonstrations' content (environment, then every episode's sizes,
    /// observation bits, actions, return bits and end), as `0x` and 16 hex digits. It names
    /// what was demonstrated, not the file: the same episodes as .json or .npz agree.
    pub fn fingerprint(&self) -> String {
        let mut bytes = Vec::with_capacity(16 + 4 * self.steps() * (self.env.obs_dim() + 1));
        bytes.extend_from_slice(self.env.name().as_bytes());
        for ep in &self.episodes {
            bytes.extend_from_slice(&(ep.obs.len() as u64).to_le_bytes());
            bytes.extend_from_slice(&(ep.actions.len() as u64).to_le_bytes());
            ep.obs
                .iter()
                .for_each(|o| bytes.extend_from_slice(&o.to_bits().to_le_bytes()));
            ep.actions
                .iter()
                .for_each(|a| bytes.extend_from_slice(&a.to_le_bytes()));
            // Only when there are any, so discrete demonstrations keep their fingerprints.
            ep.continuous
                .iter()
                .flatten()
                .for_each(|a| bytes.extend_from_slice(&a.to_bits().to_le_bytes()));
            bytes.extend_from_slice(&ep.ret.to_bits().to_le_bytes());
            bytes.push(ep.terminated as u8);
        }
        format!("{:#018x}", gairl_runtime::schema::fnv1a64(&bytes))
    }

    /// The episodes as rollout paths (rewards are unknown to the learner: zeros).
    pub(crate) fn to_paths(&self) -> Vec<Path> {
        self.episodes
            .iter()
            .map(|e| Path {
                obs: e.obs.clone(),
                actions: e.actions.clone(),
                continuous: e.continuous.concat(),
                rewards: vec![0.0; e.len()],
                probs: vec![],
                heads: Vec::new(),
                terminated: e.terminated,
            })
            .collect()
    }

    /// Writes the JSON format atomically.
    pub fn save(&self, path: &FsPath) -> Result<()> {
        self.validate().with_context(|| {
            format!(
                "{}: refusing to write invalid demonstrations",
                path.display()
            )
        })?;
        let act_dim = self.env.action_dim();
        let file = DemoFile {
            format: FORMAT.into(),
            version: if act_dim.is_some() { 2 } else { 1 },
            env: self.env.name().into(),
            obs_dim: self.env.obs_dim(),
            n_actions: self.env.n_actions(),
            act_dim,
            source: self.source.clone(),
            episodes: self.episodes.clone(),
        };
        fsio::write_json(path, &file)
    }

    /// Reads demonstrations (JSON, or `.npz` by extension) and validates them, naming the
    /// file in every error.
    pub fn load(path: &FsPath) -> Result<Demos> {
        let bytes =
            std::fs::read(path).with_context(|| format!("{}: cannot read", path.display()))?;
        if path.extension().is_some_and(|e| e == "npz") {
            Self::from_npz_bytes(&bytes, path)
        } else {
            Self::from_json_bytes(&bytes, path)
        }
    }

    /// Parses and validates the JSON format held in memory; `path` names it in errors.
    pub(crate) fn from_json_bytes(bytes: &[u8], path: &FsPath) -> Result<Demos> {
        let f: DemoFile = fsio::parse_json(bytes, path)?;
        Self::check_header(&f, path)?;
        let env = crate::env::parse(&f.env).with_context(|| path.display().to_string())?;
        Self::from_file(f, env.into(), path)
    }

    /// Reads demonstrations of `env` (a user environment's: JSON only), refusing a file of
    /// another environment by name.
    pub fn load_for(path: &FsPath, env: EnvSource) -> Result<Demos> {
        if env.id().is_some() {
            let demos = Self::load(path)?;
            if demos.env != env {
                bail!(
                    "{}: demonstrations of {}, not of {env}",
                    path.display(),
                    demos.env
                );
            }
            return Ok(demos);
        }
        if path.extension().is_some_and(|e| e == "npz") {
            bail!(
                "{}: .npz demonstrations name registered environments only; save {env}'s as .json",
                path.display()
            );
        }
        let bytes =
            std::fs::read(path).with_context(|| format!("{}: cannot read", path.display()))?;
        let f: DemoFile = fsio::parse_json(&bytes, path)?;
        Self::check_header(&f, path)?;
        if f.env != env.name() {
            bail!(
                "{}: demonstrations of {}, not of {env}",
                path.display(),
                f.env
            );
        }
        Self::from_file(f, env, path)
    }

    /// Refuses a file that is not gairl demonstrations of a version this reads.
    fn check_header(f: &DemoFile, path: &FsPath) -> Result<()> {
        if f.format != FORMAT {
            bail!(
                "{}: not a gairl demonstrations file (format '{}')",
                path.display(),
                f.format
            );
        }
        if f.version > VERSION {
            bail!(
                "{}: format version {} is newer than this gairl reads ({VERSION})",
                path.display(),
                f.version
            );
        }
        Ok(())
    }

    /// The demonstrations of a parsed file of `env`, checked against its sizes.
    fn from_file(f: DemoFile, env: EnvSource, path: &FsPath) -> Result<Demos> {
        if f.act_dim != env.action_dim() {
            bail!(
                "{}: act_dim {:?} does not fit {} ({:?}; none for discrete actions)",
                path.display(),
                f.act_dim,
                env.name(),
                env.action_dim()
            );
        }
        if f.obs_dim != env.obs_dim() || f.n_actions != env.n_actions() {
            bail!(
                "{}: obs_dim {} / n_actions {} do not fit {} ({} / {})",
                path.display(),
                f.obs_dim,
                f.n_actions,
                env.name(),
                env.obs_dim(),
                env.n_actions()
            );
        }
        let demos = Demos {
            env,
            source: f.source,
            episodes: f.episodes,
        };
        demos
            .validate()
            .with_context(|| path.display().to_string())?;
        Ok(demos)
    }

    /// Parses and validates the `.npz` layout held in memory; `path` names it in errors.
    pub(crate) fn from_npz_bytes(bytes: &[u8], path: &FsPath) -> Result<Demos> {
        let demos = Self::npz_episodes(bytes, path)?;
        demos
            .validate()
            .with_context(|| path.display().to_string())?;
        Ok(demos)
    }

    /// The episodes of the `.npz` arrays in `bytes`, each array checked in turn.
    fn npz_episodes(bytes: &[u8], path: &FsPath) -> Result<Demos> {
        let arrays = npz::parse_npz(bytes, path).with_context(|| path.display().to_string())?;
        let get = |name: &str| {
            arrays
                .get(name)
                .with_context(|| format!("{}: no '{name}' array", path.display()))
        };
        let obs = get("obs")?;
        let acts = get("acts")?;
        let lens = get("ep_lengths")?;
        if obs.shape.len() != 2 {
            bail!(
                "{}: 'obs' must be 2-D [steps, obs_dim], has shape {:?}",
                path.display(),
                obs.shape
            );
        }
        let d = obs.shape[1];
        let lens = lens
            .to_i64_vec()
            .map_err(|e| anyhow::anyhow!("{}: 'ep_lengths': {e}", path.display()))?;
        let float_acts = matches!(acts.data, NpyData::F32(_) | NpyData::F64(_));
        let env = npz_env(&arrays, d, &lens, float_acts, path)?;
        if !matches!(obs.data, NpyData::F32(_) | NpyData::F64(_)) {
            bail!(
                "{}: 'obs' must be float32 or float64, is {}",
                path.display(),
                obs.data.dtype_name()
            );
        }
        let obs = obs.to_f32_vec();
        let acts = NpzActs::read(acts, env, path)?;
        let (returns, terminated) = npz_episode_records(&arrays, lens.len(), path)?;
        if env.is_continuous() && returns.is_none() {
            bail!(
                "{}: continuous-action demonstrations need a 'returns' array (the reward depends on the actions)",
                path.display()
            );
        }
        npz_check_steps(&lens, acts.steps(), obs.len(), d, path)?;
        let mut episodes = Vec::with_capacity(lens.len());
        let (mut o, mut a) = (0, 0);
        for (k, &l) in lens.iter().enumerate() {
            let l = l as usize;
            let (actions, continuous) = acts.episode(a, l, env, k, path)?;
            episodes.push(DemoEpisode {
                obs: obs[o * d..(o + l + 1) * d].to_vec(),
                actions,
                continuous,
                // Without stored returns, the dynamics' reward per step gives them.
                ret: returns.as_ref().map_or_else(
                    || imported_return(env, l, terminated.as_ref().is_some_and(|t| t[k])),
                    |r| r[k],
                ),
                terminated: terminated.as_ref().is_some_and(|t| t[k]),
            });
            o += l + 1;
            a += l;
        }
        Ok(Demos {
            env: env.into(),
            source: format!("imported from {}", path.display()),
            episodes,
        })
    }

    /// Writes the `.npz` layout described in the module docs.
    pub fn save_npz(&self, path: &FsPath) -> Result<()> {
        self.validate()?;
        let d = self.env.obs_dim();
        let obs: Vec<f32> = self
            .episodes
            .iter()
            .flat_map(|e| e.obs.iter().copied())
            .collect();
        let rows = obs.len() / d;
        let arrays = [
            (
                "obs",
                NpyArray {
                    shape: vec![rows, d],
                    data: NpyData::F32(obs),
                },
            ),
            ("acts", self.npz_acts()),
            (
                "ep_lengths",
                NpyArray {
                    shape: vec![self.episodes.len()],
                    data: NpyData::I64(self.episodes.iter().map(|e| e.len() as i64).collect()),
                },
            ),
            (
                "returns",
                NpyArray {
                    shape: vec![self.episodes.len()],
                    data: NpyData::F64(self.episodes.iter().map(|e| e.ret).collect()),
                },
            ),
            (
                "terminated",
                NpyArray {
                    shape: vec![self.episodes.len()],
                    data: NpyData::Bool(self.episodes.iter().map(|e| e.terminated).collect()),
                },
            ),
            ("env_id", npz_string_array(self.env.name())),
        ];
        let refs: Vec<(&str, &NpyArray)> = arrays.iter().map(|(n, a)| (*n, a)).collect();
        npz::write_npz(path, &refs).with_context(|| path.display().to_string())
    }
}

impl Demos {
    /// The `acts` array: int64 `[steps]`, or float32 `[steps, act_dim]` for continuous
    /// actions.
    fn npz_acts(&self) -> NpyArray {
        match self.env.action_dim() {
            None => NpyArray {
                shape: vec![self.steps()],
                data: NpyData::I64(
                    self.episodes
                        .iter()
                        .flat_map(|e| e.actions.iter().map(|&a| a as i64))
                        .collect(),
                ),
            },
            Some(dim) => NpyArray {
                shape: vec![self.steps(), dim],
                data: NpyData::F32(
                    self.episodes
                        .iter()
                        .flat_map(|e| e.continuous.iter().flatten().copied())
                        .collect(),
                ),
            },
        }
    }
}

/// The `acts` array of a `.npz` file, read for its environment's action space.
enum NpzActs {
    /// One integer per step.
    Discrete(Vec<i64>),
    /// `dim` values per step, row-major.
    Continuous { values: Vec<f32>, dim: usize },
}

impl NpzActs {
    /// Reads `acts` as `env`'s actions: integers, or floats `[steps, act_dim]` (`[steps]`
    /// when `act_dim` is 1).
    fn read(acts: &NpyArray, env: EnvId, path: &FsPath) -> Result<NpzActs> {
        let Some(dim) = env.action_dim() else {
            return acts
                .to_i64_vec()
                .map(NpzActs::Discrete)
                .map_err(|e| anyhow::anyhow!("{}: 'acts': {e}", path.display()));
        };
        if !matches!(acts.data, NpyData::F32(_) | NpyData::F64(_)) {
            bail!(
                "{}: 'acts' of {} must be float32 or float64, is {}",
                path.display(),
                env.name(),
                acts.data.dtype_name()
            );
        }
        let fits = match acts.shape[..] {
            [_, c] => c == dim,
            [_] => dim == 1,
            _ => false,
        };
        if !fits {
            bail!(
                "{}: 'acts' must be [steps, {dim}] for {}, has shape {:?}",
                path.display(),
                env.name(),
                acts.shape
            );
        }
        Ok(NpzActs::Continuous {
            values: acts.to_f32_vec(),
            dim,
        })
    }

    /// Steps held.
    fn steps(&self) -> usize {
        match self {
            NpzActs::Discrete(v) => v.len(),
            NpzActs::Continuous { values, dim } => values.len() / (*dim).max(1),
        }
    }

    /// Episode `k`'s `len` actions from step `from`: discrete (checked against `env`) or
    /// continuous (checked by [`Demos::validate`]).
    fn episode(
        &self,
        from: usize,
        len: usize,
        env: EnvId,
        k: usize,
        path: &FsPath,
    ) -> Result<(Vec<u32>, Vec<Vec<f32>>)> {
        Ok(match self {
            NpzActs::Discrete(v) => (npz_actions(&v[from..from + len], env, k, path)?, vec![]),
            NpzActs::Continuous { values, dim } => (
                vec![],
                values[from * dim..(from + len) * dim]
                    .chunks_exact(*dim)
                    .map(<[f32]>::to_vec)
                    .collect(),
            ),
        })
    }
}

/// The environment of `.npz` arrays whose observations have `d` values: the one `env_id`
/// names, else the one the size (and the episode lengths `lens`, the actions' type
/// `float_acts`) tell.
fn npz_env(
    arrays: &std::collections::BTreeMap<String, NpyArray>,
    d: usize,
    lens: &[i64],
    float_acts: bool,
    path: &FsPath,
) -> Result<EnvId> {
    let env = match arrays.get("env_id").map(npz_string) {
        Some(Some(name)) => crate::env::parse(&name).with_context(|| path.display().to_string())?,
        Some(None) => bail!(
            "{}: 'env_id' must be a uint8 array of the name's UTF-8 bytes",
            path.display()
        ),
        // Without a name, the observation size tells the task (and the lengths the limit).
        None => match d {
            2 if float_acts => EnvId::MountainCarContinuousV0,
            2 => EnvId::MountainCarV0,
            3 => EnvId::PendulumV1,
            6 => EnvId::AcrobotV1,
            4 if lens.iter().any(|&l| l > 200) => EnvId::CartPoleV1,
            4 => EnvId::CartPoleV0,
            _ => bail!(
                "{}: observations of {d} values fit no supported environment",
                path.display()
            ),
        },
    };
    if d != env.obs_dim() {
        bail!(
            "{}: observations have {d} values but {} has {}",
            path.display(),
            env.name(),
            env.obs_dim()
        );
    }
    Ok(env)
}

/// The optional per-episode `returns` and `terminated` of a `.npz` file.
type EpisodeRecords = (Option<Vec<f64>>, Option<Vec<bool>>);

/// The optional per-episode `returns` and `terminated` arrays, one entry per episode.
fn npz_episode_records(
    arrays: &std::collections::BTreeMap<String, NpyArray>,
    n_eps: usize,
    path: &FsPath,
) -> Result<EpisodeRecords> {
    let returns = arrays.get("returns").map(|a| a.to_f64_vec());
    let terminated = match arrays.get("terminated").map(|a| &a.data) {
        Some(NpyData::Bool(b)) => Some(b.clone()),
        Some(_) => bail!("{}: 'terminated' must be a bool array", path.display()),
        None => None,
    };
    for (name, len) in [
        ("returns", returns.as_ref().map(Vec::len)),
        ("terminated", terminated.as_ref().map(Vec::len)),
    ] {
        if let Some(len) = len.filter(|&l| l != n_eps) {
            bail!(
                "{}: '{name}' has {len} entries but 'ep_lengths' has {n_eps} episodes",
                path.display()
            );
        }
    }
    Ok((returns, terminated))
}

/// Checks that the episode lengths `lens` are positive and cover the `n_acts` actions,
/// and that `obs_len` values are each step's `d` observations plus each episode's final.
fn npz_check_steps(
    lens: &[i64],
    n_acts: usize,
    obs_len: usize,
    d: usize,
    path: &FsPath,
) -> Result<()> {
    // Checked: crafted lengths must not overflow into a sum that looks right.
    let total_steps = lens
        .iter()
        .try_fold(0usize, |acc, &l| {
            usize::try_from(l).ok().filter(|&l| l > 0)?.checked_add(acc)
        })
        .filter(|&t| t == n_acts);
    let Some(total_steps) = total_steps else {
        bail!(
            "{}: 'ep_lengths' must be positive and sum to len(acts) = {n_acts}",
            path.display(),
        );
    };
    let want_rows = total_steps + lens.len();
    if Some(obs_len) != want_rows.checked_mul(d) {
        bail!(
            "{}: 'obs' has {} rows; expected sum(ep_lengths + 1) = {want_rows} (every step's observation plus each episode's final one)",
            path.display(),
            obs_len / d
        );
    }
    Ok(())
}

/// Episode `k`'s actions, each checked against `env`'s.
fn npz_actions(acts: &[i64], env: EnvId, k: usize, path: &FsPath) -> Result<Vec<u32>> {
    let mut out = Vec::with_capacity(acts.len());
    for &v in acts {
        if v < 0 || v as usize >= env.n_actions() {
            bail!("{}: episode {k}: action {v} out of range", path.display());
        }
        out.push(v as u32);
    }
    Ok(out)
}

/// The reward every step of `env` pays (the registered tasks pay a constant per step).
fn env_step_reward(env: EnvId) -> f64 {
    match env {
        EnvId::MountainCarV0 => gairl_core::env::mountaincar::REWARD,
        EnvId::AcrobotV1 => gairl_core::env::acrobot::REWARD,
        _ => gairl_core::env::cartpole::REWARD,
    }
}

/// The return of an imported episode of `len` steps without stored returns (Acrobot's
/// step that reaches the goal pays 0).
fn imported_return(env: EnvId, len: usize, terminated: bool) -> f64 {
    let paid_steps = if env == EnvId::AcrobotV1 && terminated {
        len.saturating_sub(1)
    } else {
        len
    };
    paid_steps as f64 * env_step_reward(env)
}

/// A string stored as a uint8 array of its UTF-8 bytes (shape `[len]`).
fn npz_string_array(s: &str) -> NpyArray {
    NpyArray {
        shape: vec![s.len()],
        data: NpyData::U8(s.as_bytes().to_vec()),
    }
}

fn npz_string(a: &NpyArray) -> Option<String> {
    match &a.data {
        NpyData::U8(b) => String::from_utf8(b.clone()).ok(),
        _ => None,
    }
}

/// Records `episodes` episodes of a policy (sampled actions unless `greedy`) from the
/// `(Eval, 0, k)` streams of `seed`. Fails if the policy's action probabilities are not
/// finite (its actions would be meaningless), or (a user environment) at the first episode
/// the environment breaks.
pub fn record(
    env: impl Into<EnvSource>,
    shape: &PolicyShape,
    params: &[f32],
    episodes: usize,
    seed: u64,
    greedy: bool,
    source: String,
) -> Result<Demos> {
    let actor = Actor::Policy {
        shape,
        params,
        greedy,
    };
    record_with(env.into(), actor, shape.n_actions, episodes, seed, source)
}

/// [`record`] for a diagonal Gaussian policy (continuous actions; its mean action instead
/// of a sample when `deterministic`). The actions are recorded as the policy drew them.
pub fn record_gaussian(
    env: impl Into<EnvSource>,
    shape: &GaussianShape,
    params: &[f32],
    episodes: usize,
    seed: u64,
    deterministic: bool,
    source: String,
) -> Result<Demos> {
    let actor = Actor::Gaussian {
        shape,
        params,
        deterministic,
    };
    record_with(env.into(), actor, 0, episodes, seed, source)
}

/// [`record`] for an options policy, the head of each step picked by `reward`'s gate (as
/// [`crate::data::eval::evaluate_options`]).
pub fn record_options(
    env: impl Into<EnvSource>,
    shape: &OptionsShape,
    params: &[f32],
    reward: (&RewardShape, &[f32]),
    (episodes, seed, greedy): (usize, u64, bool),
    source: String,
) -> Result<Demos> {
    let actor = Actor::Options {
        shape,
        params,
        reward,
        greedy,
    };
    let n = shape.head.n_actions;
    record_with(env.into(), actor, n, episodes, seed, source)
}

/// `episodes` episodes of `actor` (of `n_actions` discrete actions, 0 for a Gaussian) from
/// the `(Eval, 0, k)` streams of `seed`.
fn record_with(
    env: EnvSource,
    actor: Actor<'_>,
    n_actions: usize,
    episodes: usize,
    seed: u64,
    source: String,
) -> Result<Demos> {
    let paths = rollout::collect_in(
        env,
        actor,
        &Streams::new(seed),
        Purpose::Eval,
        0,
        BatchSize::Episodes(episodes),
    )
    .map_err(anyhow::Error::msg)?;
    rollout::check_finite(&paths, n_actions, 0).map_err(anyhow::Error::msg)?;
    let dim = env.action_dim().unwrap_or(1);
    let episodes = paths
        .into_iter()
        .map(|p| DemoEpisode {
            ret: p.true_return(),
            continuous: p
                .continuous
                .chunks_exact(dim)
                .map(<[f32]>::to_vec)
                .collect(),
            obs: p.obs,
            actions: p.actions,
            terminated: p.terminated,
        })
        .collect();
    Ok(Demos {
        env,
        source,
        episodes,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn one(env: EnvId, steps: usize, ret: f64) -> Demos {
        Demos {
            env: env.into(),
            source: String::new(),
            episodes: vec![DemoEpisode {
                obs: vec![0.0; (steps + 1) * env.obs_dim()],
                actions: vec![0; steps],
                continuous: vec![],
                ret,
                terminated: false,
            }],
        }
    }

    /// 3 episodes of an untrained Gaussian policy on `env`.
    fn gaussian_demos(env: EnvId) -> Demos {
        let mut rng = Streams::new(5).get(Purpose::Init, 0, 0);
        let l = crate::rl::pg::PolicyLearner::new(env, Default::default(), &mut rng);
        let g = l.gaussian.expect("a continuous task has a Gaussian head");
        record_gaussian(env, &g, &l.params, 3, 7, false, "test".into()).unwrap()
    }

    fn temp_dir(name: &str) -> std::path::PathBuf {
        let dir = std::env::temp_dir().join(format!("gairl-demos-{name}-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    #[test]
    fn continuous_demos_round_trip_through_json_and_npz() {
        for env in [EnvId::PendulumV1, EnvId::MountainCarContinuousV0] {
            let demos = gaussian_demos(env);
            let ep = &demos.episodes[0];
            assert!(ep.actions.is_empty() && ep.len() == env.max_episode_steps() as usize);
            assert!(ep.continuous.iter().all(|a| a.len() == 1));
            let dir = temp_dir(env.name());
            for name in ["d.json", "d.npz"] {
                let path = dir.join(name);
                if name.ends_with("npz") {
                    demos.save_npz(&path).unwrap();
                } else {
                    demos.save(&path).unwrap();
                }
                let back = Demos::load(&path).unwrap();
                assert_eq!(back.episodes, demos.episodes, "{name}");
                assert_eq!(back.fingerprint(), demos.fingerprint(), "{name}");
                let paths = back.to_paths();
                assert_eq!(paths[0].continuous, ep.continuous.concat());
            }
            let text = std::fs::read_to_string(dir.join("d.json")).unwrap();
            assert!(text.contains("\"version\": 2") && text.contains("\"act_dim\": 1"));
            std::fs::remove_dir_all(dir).unwrap();
        }
    }

    #[test]
    fn continuous_actions_are_checked() {
        let mut d = gaussian_demos(EnvId::PendulumV1);
        d.episodes[1].continuous[4] = vec![0.5, 0.5];
        let err = d.validate().unwrap_err().to_string();
        assert!(
            err.contains("episode 1: step 4's action has 2 values"),
            "{err}"
        );
        d.episodes[1].continuous[4] = vec![f32::NAN];
        let err = d.validate().unwrap_err().to_string();
        assert!(err.contains("not finite"), "{err}");
        d.episodes[1].continuous[4] = vec![0.0];
        d.episodes[2].actions = vec![0];
        let err = d.validate().unwrap_err().to_string();
        assert!(err.contains("discrete actions, but"), "{err}");
        // Continuous actions in a discrete task, and a file saying so, are refused.
        let mut c = one(EnvId::CartPoleV0, 3, 3.0);
        c.episodes[0].continuous = vec![vec![0.0]; 3];
        let err = c.validate().unwrap_err().to_string();
        assert!(err.contains("continuous actions, but"), "{err}");
        let dir = temp_dir("wrong-dim");
        let path = dir.join("d.json");
        gaussian_demos(EnvId::PendulumV1).save(&path).unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        std::fs::write(&path, text.replace("\"act_dim\": 1", "\"act_dim\": 2")).unwrap();
        let err = format!("{:#}", Demos::load(&path).unwrap_err());
        assert!(
            err.contains("act_dim Some(2) does not fit pendulum-v1"),
            "{err}"
        );
        std::fs::remove_dir_all(dir).unwrap();
    }

    #[test]
    fn discrete_demos_are_still_version_1() {
        let dir = temp_dir("v1");
        let path = dir.join("d.json");
        one(EnvId::CartPoleV0, 3, 3.0).save(&path).unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        assert!(text.contains("\"version\": 1"), "{text}");
        assert!(
            !text.contains("act_dim") && !text.contains("continuous"),
            "{text}"
        );
        std::fs::remove_dir_all(dir).unwrap();
    }

    #[test]
    fn episodes_must_fit_the_time_limit_and_the_rewards() {
        one(EnvId::CartPoleV0, 200, 200.0).validate().unwrap();
        one(EnvId::CartPoleV1, 500, 500.0).validate().unwrap();
        one(EnvId::MountainCarV0, 200, -200.0).validate().unwrap();
        let err = one(EnvId::CartPoleV0, 201, 201.0).validate().unwrap_err();
        assert!(err.to_string().contains("time limit"), "{err}");
        let err = one(EnvId::CartPoleV0, 10, 10.5).validate().unwrap_err();
        assert!(err.to_string().contains("impossible"), "{err}");
        assert!(one(EnvId::MountainCarV0, 10, -1e308).validate().is_err());
    }
}
