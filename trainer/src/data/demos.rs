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
//! ## NumPy (`.npz`)
//! Arrays `obs` (float32, `[sum(T_k + 1), obs_dim]`), `acts` (int64, `[sum(T_k)]`),
//! `ep_lengths` (int64, `[episodes]`, the `T_k`), and optionally `returns` (float64) and
//! `terminated` (bool), one per episode, and `env_id` (uint8, the environment's name in
//! UTF-8; without it the observation size and episode lengths decide). This is the layout
//! of `imitation`'s trajectories concatenated.
//!
//! The adversarial methods use only `obs`; behavioural cloning uses `actions` too.

use crate::data::rollout::{self, Actor, BatchSize, Path};
use crate::env_source::EnvSource;
use crate::formats::fsio;
use crate::formats::npz::{self, NpyArray, NpyData};
use crate::rng::{Purpose, Streams};
use anyhow::{Context, Result, bail};
use gairl_core::env::EnvId;
use gairl_core::policy::PolicyShape;
use serde::{Deserialize, Serialize};
use std::path::Path as FsPath;

/// One demonstrated episode.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DemoEpisode {
    /// `T + 1` observations, flattened.
    pub obs: Vec<f32>,
    /// `T` actions.
    pub actions: Vec<u32>,
    /// Sum of true rewards.
    #[serde(rename = "return")]
    pub ret: f64,
    /// Whether the episode ended in a terminal state.
    #[serde(default)]
    pub terminated: bool,
}

impl DemoEpisode {
    /// Steps `T`.
    pub fn len(&self) -> usize {
        self.actions.len()
    }

    /// `true` without steps.
    pub fn is_empty(&self) -> bool {
        self.actions.is_empty()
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
    #[serde(default)]
    source: String,
    episodes: Vec<DemoEpisode>,
}

const FORMAT: &str = "gairl-demos";
const VERSION: u32 = 1;

impl Demos {
    /// Checks sizes, finiteness and actions; names the first problem found.
    pub fn validate(&self) -> Result<()> {
        if self.episodes.is_empty() {
            bail!("no episodes");
        }
        if self.env.is_continuous() {
            bail!(
                "{}: demonstrations with continuous actions are not supported yet (discrete actions only)",
                self.env
            );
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
            if let Some(a) = ep
                .actions
                .iter()
                .find(|&&a| a as usize >= self.env.n_actions())
            {
                bail!(
                    "episode {k}: action {a} out of range for {} ({} actions)",
                    self.env.name(),
                    self.env.n_actions()
                );
            }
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
                continuous: vec![],
                rewards: vec![0.0; e.len()],
                probs: vec![],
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
        let file = DemoFile {
            format: FORMAT.into(),
            version: VERSION,
            env: self.env.name().into(),
            obs_dim: self.env.obs_dim(),
            n_actions: self.env.n_actions(),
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
        let env = npz_env(&arrays, d, &lens, path)?;
        if !matches!(obs.data, NpyData::F32(_) | NpyData::F64(_)) {
            bail!(
                "{}: 'obs' must be float32 or float64, is {}",
                path.display(),
                obs.data.dtype_name()
            );
        }
        let obs = obs.to_f32_vec();
        let acts = acts
            .to_i64_vec()
            .map_err(|e| anyhow::anyhow!("{}: 'acts': {e}", path.display()))?;
        let (returns, terminated) = npz_episode_records(&arrays, lens.len(), path)?;
        npz_check_steps(&lens, acts.len(), obs.len(), d, path)?;
        let mut episodes = Vec::with_capacity(lens.len());
        let (mut o, mut a) = (0, 0);
        for (k, &l) in lens.iter().enumerate() {
            let l = l as usize;
            episodes.push(DemoEpisode {
                obs: obs[o * d..(o + l + 1) * d].to_vec(),
                actions: npz_actions(&acts[a..a + l], env, k, path)?,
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
            (
                "acts",
                NpyArray {
                    shape: vec![self.steps()],
                    data: NpyData::I64(
                        self.episodes
                            .iter()
                            .flat_map(|e| e.actions.iter().map(|&a| a as i64))
                            .collect(),
                    ),
                },
            ),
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

/// The environment of `.npz` arrays whose observations have `d` values: the one `env_id`
/// names, else the one the size (and the episode lengths `lens`) tell.
fn npz_env(
    arrays: &std::collections::BTreeMap<String, NpyArray>,
    d: usize,
    lens: &[i64],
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
            2 => EnvId::MountainCarV0,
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
    let env = env.into();
    let actor = Actor::Policy {
        shape,
        params,
        greedy,
    };
    let paths = rollout::collect_in(
        env,
        actor,
        &Streams::new(seed),
        Purpose::Eval,
        0,
        BatchSize::Episodes(episodes),
    )
    .map_err(anyhow::Error::msg)?;
    rollout::check_finite(&paths, shape.n_actions, 0).map_err(anyhow::Error::msg)?;
    let episodes = paths
        .into_iter()
        .map(|p| DemoEpisode {
            ret: p.true_return(),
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
                ret,
                terminated: false,
            }],
        }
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
