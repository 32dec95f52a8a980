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
//!
//! `env` is a built-in task's id or a [`GymSource`] (a user's `gymnasium.Env`, see
//! [`crate::gym_env`]): its episodes call the Python environment, and an exception it
//! raises fails the run with that exception (the checkpoint of the last finished
//! iteration stays, so `resume=True` continues from it).

use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::Ordering;
use std::time::{Duration, SystemTime};

use gairl_core::env::{EnvId, cartpole, mountaincar};
use gairl_trainer::adversarial::{self, Algo, TrainConfig};
use gairl_trainer::api::{self, BcConfig, EnvSource, SharedUserEnv};
use gairl_trainer::data::demos::{DemoEpisode, Demos};
use gairl_trainer::rl::expert::{self, ExpertConfig};
use gairl_trainer::run;
use numpy::{PyArray1, PyArray2};
use pyo3::exceptions::{PyRuntimeError, PyTypeError, PyValueError};
use pyo3::prelude::*;

use crate::gym_env::{GymSource, Pool};

/// One demonstration from Python: `T + 1` observations (flattened), `T` actions, whether
/// it ended in a terminal state, and its return (needed for a Gymnasium environment's
/// and a continuous task's; a discrete built-in task's is computed).
type DemoIn = (Vec<f32>, ActionsIn, bool, Option<f64>);

/// The actions of one demonstration from Python: indices, or rows of float32 values.
#[derive(FromPyObject)]
pub enum ActionsIn {
    /// Discrete actions.
    Discrete(Vec<u32>),
    /// Continuous actions, one row of `action_dim` values per step.
    Continuous(Vec<Vec<f32>>),
}

/// The environment of a training call: a built-in task, or a user's Gymnasium
/// environment with the pool its episodes take environments from.
enum Target {
    Registered(EnvId),
    Gym {
        pool: Arc<Pool>,
        name: String,
        step_reward_bound: f64,
        reward_threshold: Option<f64>,
    },
}

impl Target {
    /// A Gymnasium id string or a [`GymSource`].
    fn of(env: &Bound<'_, PyAny>) -> PyResult<Target> {
        if let Ok(id) = env.extract::<String>() {
            return Ok(Target::Registered(env_id(&id)?));
        }
        let Ok(gym) = env.cast::<GymSource>() else {
            return Err(PyTypeError::new_err(
                "env: expected a built-in task's id (str) or a gymnasium.Env",
            ));
        };
        let g = gym.get();
        Ok(Target::Gym {
            pool: Pool::new(env.py(), g),
            name: g.name.clone(),
            step_reward_bound: g.step_reward_bound,
            reward_threshold: g.reward_threshold,
        })
    }

    /// The trainer's source; a Gymnasium environment's is probed here (its random
    /// episodes call Python, so this runs on the training thread).
    fn source(&self) -> anyhow::Result<EnvSource> {
        match self {
            Target::Registered(id) => Ok(EnvSource::from(*id)),
            Target::Gym {
                pool,
                name,
                step_reward_bound,
                reward_threshold,
            } => {
                let pool = pool.clone();
                EnvSource::user_shared(SharedUserEnv {
                    name: name.clone(),
                    make: Arc::new(move || Box::new(pool.take())),
                    step_reward_bound: *step_reward_bound,
                    reward_threshold: *reward_threshold,
                })
            }
        }
    }

    /// The error of a failed job: the exception a Python environment raised, if one did,
    /// else the trainer's message.
    fn error(&self, e: anyhow::Error) -> PyErr {
        match self {
            Target::Gym { pool, .. } => pool.take_error(),
            Target::Registered(_) => None,
        }
        .unwrap_or_else(|| value_err(python_words(&format!("{e:#}"))))
    }

    /// Lets go of a Gymnasium environment's pool.
    fn close(&self, py: Python<'_>) {
        if let Target::Gym { pool, .. } = self {
            pool.close(py);
        }
    }
}

/// Runs `job` for `target` as [`run_interruptibly`] does and closes the target after.
fn run_on<'py, T: Send>(
    py: Python<'py>,
    target: &Target,
    progress: &mut Progress<'py>,
    job: impl FnOnce() -> anyhow::Result<T> + Send,
) -> PyResult<T> {
    let result = run_interruptibly(py, progress, job, |e| target.error(e));
    target.close(py);
    result
}

fn value_err(e: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(e.to_string())
}

/// The trainer's environment for a Gymnasium id.
fn env_id(env: &str) -> PyResult<EnvId> {
    EnvId::parse(env).ok_or_else(|| {
        value_err(format!(
            "env: unknown training environment {env:?}; gairl trains on {}",
            crate::env::ENV_IDS.join(", ")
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
/// after every iteration but short ones: `run::driver::CHECKPOINT_SPACING`) changes.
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
    job_error: impl FnOnce(anyhow::Error) -> PyErr,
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
    result.map_err(job_error)
}

/// The trainer's messages name the CLI's flags; from Python they are arguments.
fn python_words(message: &str) -> String {
    message
        .replace("--resume", "resume=True")
        .replace("--iterations", "the config's iterations")
        .replace("--out", "out")
        .replace("--demos", "demos")
}

/// Trains a TRPO expert on the true reward into `out` (the CLI's `gairl expert`): the
/// environment's defaults (a Gymnasium environment's: the trainer's) with `config` (TOML
/// text) laid over them. Returns the run's `summary.json` text.
#[pyfunction]
#[pyo3(signature = (env, out, seed, config="", resume=false, progress=None))]
pub fn train_expert<'py>(
    py: Python<'py>,
    env: &Bound<'py, PyAny>,
    out: PathBuf,
    seed: u64,
    config: &str,
    resume: bool,
    progress: Option<Bound<'py, PyAny>>,
) -> PyResult<String> {
    let target = Target::of(env)?;
    let base = match target {
        Target::Registered(id) => ExpertConfig::for_env(id),
        Target::Gym { .. } => ExpertConfig::default(),
    };
    let mut c: ExpertConfig = overlay(&base, config)?;
    if let Target::Registered(id) = target {
        c.env = id.into();
    }
    c.seed = seed;
    c.validate()
        .map_err(|e| value_err(format!("config: {e}")))?;
    let mut progress = Progress::new(progress, &out);
    run_on(py, &target, &mut progress, || {
        expert::run_in(&out, target.source()?, &c, resume, None)?;
        Ok(std::fs::read_to_string(out.join(run::SUMMARY))?)
    })
}

/// The demonstrations of `episodes` for `env`, checked as the trainer checks a file's.
/// A built-in task's returns are computed from its constant rewards; a Gymnasium
/// environment's must come with the episodes.
fn demos_of(env: EnvSource, episodes: Vec<DemoIn>) -> anyhow::Result<Demos> {
    let mut out = Vec::with_capacity(episodes.len());
    for (k, (obs, actions, terminated, ret)) in episodes.into_iter().enumerate() {
        let (actions, continuous) = match actions {
            ActionsIn::Discrete(a) => (a, vec![]),
            ActionsIn::Continuous(c) => (vec![], c),
        };
        let steps = actions.len().max(continuous.len());
        let ret = match (env.id().filter(|id| !id.is_continuous()), ret) {
            (Some(id), _) => registered_return(id, steps, terminated)?,
            (None, Some(r)) => r,
            (None, None) => anyhow::bail!(
                "demos: episode {k} has no return; demonstrations of a Gymnasium environment or a continuous task need their rewards (.rews) or return (.ret)"
            ),
        };
        out.push(DemoEpisode {
            obs,
            actions,
            continuous,
            ret,
            terminated,
        });
    }
    let demos = Demos {
        env,
        source: "Python".to_string(),
        episodes: out,
    };
    demos
        .validate()
        .map_err(|e| anyhow::anyhow!("demos: {e}"))?;
    Ok(demos)
}

/// A built-in task's return of `steps` steps: every step earns the same reward, but
/// Acrobot's step reaching the goal (0).
fn registered_return(env: EnvId, steps: usize, terminated: bool) -> anyhow::Result<f64> {
    let reward = match env {
        EnvId::MountainCarV0 => mountaincar::REWARD,
        EnvId::AcrobotV1 => gairl_core::env::acrobot::REWARD,
        EnvId::CartPoleV0 | EnvId::CartPoleV1 => cartpole::REWARD,
        // Their rewards depend on the state and action: the episodes bring their returns.
        EnvId::PendulumV1 | EnvId::MountainCarContinuousV0 => {
            anyhow::bail!("{}: the return must come with the episode", env.name());
        }
    };
    Ok(steps.saturating_sub(usize::from(terminated && env == EnvId::AcrobotV1)) as f64 * reward)
}

/// The demonstrations of a call: a file (`.json`/`.npz`) or episodes, of `env`.
fn demos_for(
    env: EnvSource,
    path: Option<PathBuf>,
    episodes: Option<Vec<DemoIn>>,
) -> anyhow::Result<Demos> {
    let demos = match (path, episodes) {
        (Some(p), None) if env.id().is_some() => Demos::load(&p)?,
        (Some(p), None) => Demos::load_for(&p, env)?,
        (None, Some(eps)) => demos_of(env, eps)?,
        _ => anyhow::bail!("demos: pass a file or episodes"),
    };
    if demos.env.obs_dim() != env.obs_dim()
        || demos.env.n_actions() != env.n_actions()
        || demos.env.action_dim() != env.action_dim()
    {
        anyhow::bail!("demos: demonstrations of {} do not fit {env}", demos.env);
    }
    Ok(demos)
}

/// `config` (TOML text, with `algo`) over the adversarial defaults of `target` for the
/// method (a built-in task's own, as `gairl train --env --algo` takes them: a continuous
/// task's come from its expert recipe, and Pendulum-v1's window from the method).
fn train_config(target: &Target, algo: &str, config: &str, seed: u64) -> PyResult<TrainConfig> {
    let algo_toml = format!("algo = {:?}\n", algo.to_ascii_lowercase());
    // The method's own recipe; an unknown name is left for the overlay's error below.
    let method = Algo::ALL
        .into_iter()
        .find(|a| a.name() == algo.to_ascii_lowercase());
    let defaults = match target {
        Target::Registered(id) => TrainConfig::recipe(*id, method.unwrap_or(Algo::Gairl)),
        Target::Gym { .. } => TrainConfig::default(),
    };
    let mut c: TrainConfig = overlay(&defaults, &(algo_toml + config))
        .map_err(|e| value_err(format!("{e} (algo: gairl, mixgan or optiongan)")))?;
    if let Target::Registered(id) = target {
        c.env = (*id).into();
    }
    c.seed = seed;
    c.validate()
        .map_err(|e| value_err(format!("config: {e}")))?;
    Ok(c)
}

/// Trains a reward and a policy from demonstrations into `out` (the CLI's `gairl train`):
/// `algo` `"gairl"`, `"mixgan"` or `"optiongan"`, `config` TOML text over the defaults.
/// `demos` is a demonstrations file (`.json`/`.npz`) or a list of `(obs, actions,
/// terminated, return)` episodes of `env`. Returns the run's `summary.json` text.
#[pyfunction]
#[pyo3(signature = (algo, env, demos_path, demos, out, seed, config="", resume=false, progress=None))]
#[allow(clippy::too_many_arguments)]
pub fn train_irl<'py>(
    py: Python<'py>,
    algo: &str,
    env: &Bound<'py, PyAny>,
    mut demos_path: Option<PathBuf>,
    mut demos: Option<Vec<DemoIn>>,
    out: PathBuf,
    seed: u64,
    config: &str,
    resume: bool,
    progress: Option<Bound<'py, PyAny>>,
) -> PyResult<String> {
    let target = Target::of(env)?;
    let c = train_config(&target, algo, config, seed)?;
    // A built-in task's are refused before any run starts; a Gymnasium environment's on
    // the training thread, after its probe.
    let ready = match target {
        Target::Registered(id) => Some(
            demos_for(id.into(), demos_path.take(), demos.take())
                .map_err(|e| value_err(format!("{e:#}")))?,
        ),
        Target::Gym { .. } => None,
    };
    let mut progress = Progress::new(progress, &out);
    run_on(py, &target, &mut progress, || {
        let env = target.source()?;
        let demos = match ready {
            Some(d) => d,
            None => demos_for(env, demos_path, demos)?,
        };
        adversarial::run_in(&out, env, &c, &demos, resume, None)?;
        Ok(std::fs::read_to_string(out.join(run::SUMMARY))?)
    })
}

/// Behavioural cloning from the actions of demonstrations of `env` into `out` (the CLI's
/// `gairl bc`: `out/policy.gairl`, evaluated greedily over `eval_episodes` episodes, and
/// `out/summary.json`, whose text is returned). `config` is TOML text over the BC
/// defaults; `demos` as for [`train_irl`].
#[pyfunction]
#[pyo3(signature = (env, demos_path, demos, out, seed, config="", eval_episodes=20))]
#[allow(clippy::too_many_arguments)]
pub fn train_bc<'py>(
    py: Python<'py>,
    env: &Bound<'py, PyAny>,
    demos_path: Option<PathBuf>,
    demos: Option<Vec<DemoIn>>,
    out: PathBuf,
    seed: u64,
    config: &str,
    eval_episodes: usize,
) -> PyResult<String> {
    let target = Target::of(env)?;
    let mut c: BcConfig = overlay(&BcConfig::default(), config)?;
    c.seed = seed;
    c.validate()
        .map_err(|e| value_err(format!("config: {e}")))?;
    let mut progress = Progress::new(None, &out);
    run_on(py, &target, &mut progress, || {
        let env = target.source()?;
        let demos = demos_for(env, demos_path, demos)?;
        if env.is_continuous() {
            api::train_bc_gaussian(&out, env, &c, &demos, eval_episodes)?;
        } else {
            api::train_bc(&out, env, &c, &demos, eval_episodes)?;
        }
        Ok(std::fs::read_to_string(out.join(run::SUMMARY))?)
    })
}

/// One recorded episode for Python: observations `(T + 1, obs_dim)`, actions (`(T,)`
/// int64, or `(T, action_dim)` float32 for continuous actions), return, terminated.
type DemoOut<'py> = (Bound<'py, PyArray2<f32>>, Bound<'py, PyAny>, f64, bool);

/// Records `episodes` demonstrations of the policy in the model file `model` acting in
/// `env` with sampled actions from the evaluation streams of `seed` (the CLI's `gairl
/// demos`); writes them to `save` (`.json`, or `.npz` by extension) if given.
#[pyfunction]
#[pyo3(signature = (model, env, episodes, seed, save=None))]
pub fn record_demos<'py>(
    py: Python<'py>,
    model: PathBuf,
    env: &Bound<'py, PyAny>,
    episodes: usize,
    seed: u64,
    save: Option<PathBuf>,
) -> PyResult<Vec<DemoOut<'py>>> {
    let target = Target::of(env)?;
    let mut progress = Progress::new(None, std::path::Path::new(""));
    let demos = run_on(py, &target, &mut progress, || {
        let demos = api::record_demos(&model, target.source()?, episodes, seed)?;
        match &save {
            Some(p) if p.extension().is_some_and(|e| e == "npz") => demos.save_npz(p)?,
            Some(p) => demos.save(p)?,
            None => {}
        }
        Ok(demos)
    })?;
    let d = demos.env.obs_dim();
    demos
        .episodes
        .iter()
        .map(|e| {
            let rows: Vec<Vec<f32>> = e.obs.chunks(d).map(<[f32]>::to_vec).collect();
            let acts = match demos.env.action_dim() {
                Some(k) => {
                    let flat = e.continuous.iter().flatten().copied().collect();
                    crate::arrays::matrix(py, flat, e.continuous.len(), k)?.into_any()
                }
                None => {
                    let acts: Vec<i64> = e.actions.iter().map(|&a| i64::from(a)).collect();
                    PyArray1::from_vec(py, acts).into_any()
                }
            };
            Ok((
                PyArray2::from_vec2(py, &rows).map_err(value_err)?,
                acts,
                e.ret,
                e.terminated,
            ))
        })
        .collect()
}
