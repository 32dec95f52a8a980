//! Training from Python: every call into `gairl-trainer` is in this file (so its paths move
//! in one place when the trainer's modules do).
//!
//! A run writes the same folder as the CLI (`config.toml`, checkpoint, model, logs) and is
//! resumable the same way. The training runs on a thread of its own with the GIL released;
//! the calling thread watches for Python signals, and a Ctrl-C (KeyboardInterrupt) sets
//! the trainer's stop flag, so the run finishes its iteration, saves its checkpoint and
//! stops, and the KeyboardInterrupt then reaches the caller. An optional progress callback
//! gets the newest log row after each iteration (read from the checkpoint the trainer
//! writes then); an exception it raises stops the run the same way.

use std::path::PathBuf;
use std::sync::atomic::Ordering;
use std::time::{Duration, SystemTime};

use gairl_core::env::{EnvId, cartpole, mountaincar};
use gairl_trainer::adversarial::{self, TrainConfig};
use gairl_trainer::data::demos::{DemoEpisode, Demos};
use gairl_trainer::rl::expert::{self, ExpertConfig};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;

/// One demonstration from Python: `T + 1` observations (flattened), `T` actions, and
/// whether it ended in a terminal state.
type DemoIn = (Vec<f32>, Vec<u32>, bool);

fn value_err(e: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(e.to_string())
}

/// The trainer's environment for a Gymnasium id.
fn env_id(env: &str) -> PyResult<EnvId> {
    EnvId::parse(env).ok_or_else(|| {
        value_err(format!(
            "env: unknown training environment {env:?}; gairl trains on CartPole-v0, CartPole-v1, MountainCar-v0 and Acrobot-v1"
        ))
    })
}

/// `overlay` (TOML text) laid over `base`, table by table, as the CLI lays a config file
/// over the environment's defaults; unknown keys stay errors.
fn overlay<T: serde::Serialize + serde::de::DeserializeOwned>(base: &T, text: &str) -> PyResult<T> {
    fn merge(into: &mut toml::Table, from: toml::Table) {
        for (k, v) in from {
            match (into.get_mut(&k), v) {
                (Some(toml::Value::Table(a)), toml::Value::Table(b)) => merge(a, b),
                (_, v) => {
                    into.insert(k, v);
                }
            }
        }
    }
    let mut table = toml::Table::try_from(base).map_err(value_err)?;
    let user: toml::Table = toml::from_str(text).map_err(|e| value_err(format!("config: {e}")))?;
    merge(&mut table, user);
    table
        .try_into()
        .map_err(|e| value_err(format!("config: {e}")))
}

/// Calls a Python callback with the newest log row whenever the run's checkpoint (written
/// after every iteration) changes.
struct Progress<'py> {
    callback: Option<Bound<'py, PyAny>>,
    path: PathBuf,
    seen: Option<SystemTime>,
}

impl<'py> Progress<'py> {
    fn new(callback: Option<Bound<'py, PyAny>>, out: &std::path::Path) -> Progress<'py> {
        let path = out.join(gairl_trainer::run::CHECKPOINT);
        let seen = modified(&path);
        Progress {
            callback,
            path,
            seen,
        }
    }

    /// At most one call per change; a checkpoint being replaced is read on a later poll.
    fn poll(&mut self, py: Python<'py>) -> PyResult<()> {
        let Some(callback) = &self.callback else {
            return Ok(());
        };
        let now = modified(&self.path);
        if now.is_none() || now == self.seen {
            return Ok(());
        }
        let Ok(text) = std::fs::read_to_string(&self.path) else {
            return Ok(());
        };
        self.seen = now;
        let checkpoint = py.import("json")?.call_method1("loads", (text,))?;
        let row = checkpoint
            .get_item("state")?
            .get_item("log")?
            .get_item(-1)?;
        callback.call1((row,))?;
        Ok(())
    }
}

fn modified(path: &std::path::Path) -> Option<SystemTime> {
    std::fs::metadata(path).and_then(|m| m.modified()).ok()
}

/// Runs `job` on its own thread with the GIL released; a Python signal (Ctrl-C) or an
/// exception of the progress callback stops it cleanly through the trainer's flag and is
/// re-raised once the run has saved and stopped.
fn run_interruptibly<'py, T: Send>(
    py: Python<'py>,
    progress: &mut Progress<'py>,
    job: impl FnOnce() -> anyhow::Result<T> + Send,
) -> PyResult<T> {
    // The trainer installs its Ctrl-C handler on first use; Python keeps handling SIGINT.
    let signal = py.import("signal")?;
    let sigint = signal.getattr("SIGINT")?;
    let previous = signal.call_method1("getsignal", (&sigint,))?;
    let flag = gairl_trainer::run::interrupt_flag();
    if !previous.is_none() {
        // Fails off the main thread, where Python never handled SIGINT anyway.
        let _ = signal.call_method1("signal", (&sigint, previous));
    }
    flag.store(false, Ordering::SeqCst);
    let mut stopped_by: Option<PyErr> = None;
    let outcome = std::thread::scope(|s| {
        let handle = s.spawn(job);
        let mut finished = false;
        while !finished {
            finished = handle.is_finished();
            if !finished {
                py.detach(|| std::thread::sleep(Duration::from_millis(20)));
            }
            if stopped_by.is_none()
                && let Err(e) = py.check_signals().and_then(|()| progress.poll(py))
            {
                flag.store(true, Ordering::SeqCst);
                stopped_by = Some(e);
            }
        }
        handle.join()
    });
    flag.store(false, Ordering::SeqCst);
    let result = outcome.map_err(|_| PyRuntimeError::new_err("training thread panicked"))?;
    if let Some(e) = stopped_by {
        return Err(e);
    }
    result.map_err(|e| value_err(python_words(&format!("{e:#}"))))
}

/// The trainer's messages name the CLI's flags; from Python they are arguments.
fn python_words(message: &str) -> String {
    message
        .replace("--resume", "resume=True")
        .replace("--out", "out")
        .replace("--demos", "demos")
}

/// Trains a TRPO expert on the true reward into `out` (the CLI's `gairl expert`): the
/// environment's defaults with `config` (TOML text) laid over them. Returns the run's
/// `summary.json` text.
#[pyfunction]
#[pyo3(signature = (env, out, seed, config="", resume=false, progress=None))]
pub fn train_expert<'py>(
    py: Python<'py>,
    env: &str,
    out: PathBuf,
    seed: u64,
    config: &str,
    resume: bool,
    progress: Option<Bound<'py, PyAny>>,
) -> PyResult<String> {
    let id = env_id(env)?;
    let mut c: ExpertConfig = overlay(&ExpertConfig::for_env(id), config)?;
    c.env = id.into();
    c.seed = seed;
    c.validate()
        .map_err(|e| value_err(format!("config: {e}")))?;
    let mut progress = Progress::new(progress, &out);
    run_interruptibly(py, &mut progress, || {
        expert::run(&out, &c, resume)?;
        Ok(std::fs::read_to_string(out.join("summary.json"))?)
    })
}

/// The demonstrations of `episodes` for `env`, checked as the trainer checks a file's.
fn demos_of(env: EnvId, episodes: Vec<DemoIn>) -> PyResult<Demos> {
    let reward = match env {
        EnvId::MountainCarV0 => mountaincar::REWARD,
        EnvId::AcrobotV1 => gairl_core::env::acrobot::REWARD,
        EnvId::CartPoleV0 | EnvId::CartPoleV1 => cartpole::REWARD,
        EnvId::PendulumV1 | EnvId::MountainCarContinuousV0 => {
            return Err(value_err(format!(
                "{}: demonstrations with continuous actions are not supported yet",
                env.name()
            )));
        }
    };
    let episodes = episodes
        .into_iter()
        .map(|(obs, actions, terminated)| DemoEpisode {
            // Every step earns the same reward, but Acrobot's step reaching the goal (0).
            ret: (actions.len()).saturating_sub(usize::from(terminated && env == EnvId::AcrobotV1))
                as f64
                * reward,
            obs,
            actions,
            terminated,
        })
        .collect();
    let demos = Demos {
        env: env.into(),
        source: "Python".to_string(),
        episodes,
    };
    demos
        .validate()
        .map_err(|e| value_err(format!("demos: {e}")))?;
    Ok(demos)
}

/// Trains a reward and a policy from demonstrations into `out` (the CLI's `gairl train`):
/// `algo` `"gairl"`, `"mixgan"` or `"optiongan"`, `config` TOML text over the defaults.
/// `demos` is a demonstrations file (`.json`/`.npz`) or a list of `(obs, actions,
/// terminated)` episodes of `env`. Returns the run's `summary.json` text.
#[pyfunction]
#[pyo3(signature = (algo, env, demos_path, demos, out, seed, config="", resume=false, progress=None))]
#[allow(clippy::too_many_arguments)]
pub fn train_irl<'py>(
    py: Python<'py>,
    algo: &str,
    env: &str,
    demos_path: Option<PathBuf>,
    demos: Option<Vec<DemoIn>>,
    out: PathBuf,
    seed: u64,
    config: &str,
    resume: bool,
    progress: Option<Bound<'py, PyAny>>,
) -> PyResult<String> {
    let id = env_id(env)?;
    let algo_toml = format!("algo = {:?}\n", algo.to_ascii_lowercase());
    let mut c: TrainConfig = overlay(&TrainConfig::default(), &(algo_toml + config))
        .map_err(|e| value_err(format!("{e} (algo: gairl, mixgan or optiongan)")))?;
    c.env = id.into();
    c.seed = seed;
    c.validate()
        .map_err(|e| value_err(format!("config: {e}")))?;
    let demos = match (demos_path, demos) {
        (Some(p), None) => Demos::load(&p).map_err(|e| value_err(format!("{e:#}")))?,
        (None, Some(eps)) => demos_of(id, eps)?,
        _ => return Err(value_err("demos: pass a file or episodes")),
    };
    if demos.env.obs_dim() != id.obs_dim() {
        return Err(value_err(format!(
            "demos: demonstrations of {} do not fit {}",
            demos.env.id().map_or(demos.env.name(), |d| d.gym_id()),
            id.gym_id()
        )));
    }
    let mut progress = Progress::new(progress, &out);
    run_interruptibly(py, &mut progress, || {
        adversarial::run(&out, &c, &demos, resume)?;
        Ok(std::fs::read_to_string(out.join("summary.json"))?)
    })
}
