//! Replays the Gymnasium 1.4 Acrobot-v1 reference trajectories bit for bit.
//!
//! The reference folder is `$GAIRL_CLASSIC_REF`, else the copy in the repository,
//! `fixtures/reference/classic-control/` (its README gives the provenance, the dtypes and
//! the order of operations). A missing folder is a failure, not a skip. Its Pendulum and
//! MountainCarContinuous files are not replayed here yet.

use std::cell::RefCell;
mod common;

use std::path::{Path, PathBuf};

use common::{hex32s, hex64s, reference_dir, same};

use gairl_core::env::{Acrobot, Action, EnvError, Environment, Trig, acrobot};
use serde::Deserialize;
use serde_json::Value;

/// One line of a `*.jsonl` file (fields not listed are ignored).
#[derive(Deserialize)]
struct Record {
    #[serde(rename = "type")]
    kind: String,
    t: u32,
    env_id: Option<String>,
    seed: Option<u64>,
    action: Option<usize>,
    obs_hex: Vec<String>,
    state_dtype: String,
    state_hex: Vec<String>,
    reward_hex: Option<String>,
    terminated: Option<bool>,
    truncated: Option<bool>,
}

/// A parsed trajectory: its file name, seed, the reset line and the step lines.
struct Trajectory {
    name: String,
    seed: u64,
    reset: Record,
    steps: Vec<Record>,
}

fn ref_dir() -> PathBuf {
    reference_dir("GAIRL_CLASSIC_REF", "classic-control")
}

fn meta() -> Value {
    common::read_json(&ref_dir(), "meta.json")
}

fn state_bits(env: &dyn Environment) -> Vec<u64> {
    env.state().iter().map(|v| v.to_bits()).collect()
}

fn obs_bits(obs: &[f32]) -> Vec<u32> {
    obs.iter().map(|v| v.to_bits()).collect()
}

/// Every `acrobot*.jsonl` trajectory, sorted by name; at least five of each policy.
fn acrobot_files() -> Vec<Trajectory> {
    let mut paths: Vec<PathBuf> = std::fs::read_dir(ref_dir())
        .expect("reference folder is readable")
        .map(|e| e.expect("directory entry").path())
        .filter(|p| {
            let name = p.file_name().unwrap().to_string_lossy();
            name.starts_with("acrobot") && name.ends_with(".jsonl")
        })
        .collect();
    paths.sort();
    let trajectories: Vec<Trajectory> = paths.iter().map(|p| parse(p)).collect();
    let count = |prefix: &str| {
        trajectories
            .iter()
            .filter(|t| t.name.starts_with(prefix))
            .count()
    };
    assert!(count("acrobot_seed") >= 5, "random Acrobot files");
    assert!(count("acrobot_pump_seed") >= 5, "pump Acrobot files");
    trajectories
}

fn parse(path: &Path) -> Trajectory {
    let name = path.file_name().unwrap().to_string_lossy().into_owned();
    let text = std::fs::read_to_string(path).unwrap();
    let mut records = text
        .lines()
        .map(|l| serde_json::from_str::<Record>(l).unwrap_or_else(|e| panic!("{name}: {e}")));
    let reset = records.next().unwrap_or_else(|| panic!("{name} is empty"));
    assert_eq!(reset.kind, "reset", "{name}: first line");
    assert_eq!(reset.t, 0, "{name}: reset t");
    assert_eq!(reset.env_id.as_deref(), Some("Acrobot-v1"), "{name}");
    assert_eq!(reset.state_dtype, "float32", "{name}: reset dtype");
    let seed = reset.seed.expect("reset has seed");
    let steps: Vec<Record> = records.collect();
    assert!(!steps.is_empty(), "{name} has no steps");
    Trajectory {
        name,
        seed,
        reset,
        steps,
    }
}

/// Where a replay first diverged: the step, what differed, and how many sine and cosine
/// values that step took that differ between `libm` and glibc (0 unless recording).
type Divergence = (u32, String, usize);

/// Replays `traj` from its recorded reset through the [`Environment`] trait, comparing
/// every step bit for bit and never resynchronising. Returns the steps replayed and the
/// number of steps whose trig values differed from glibc's without changing any bit, or
/// where the replay first diverged.
fn replay(traj: &Trajectory, trig: Trig) -> Result<(usize, usize), Divergence> {
    let mut acrobot = Acrobot::v1(trig);
    let env: &mut dyn Environment = &mut acrobot;
    let reset: Vec<f64> = hex64s(&traj.reset.state_hex)
        .into_iter()
        .map(f64::from_bits)
        .collect();
    drain_differing_trig();
    let at0 = |e: String| (0, e, drain_differing_trig());
    env.reset_to_state(&reset).map_err(|e| at0(e.to_string()))?;
    let mut obs = [0.0f32; acrobot::OBS_DIM];
    env.observe(&mut obs).map_err(|e| at0(e.to_string()))?;
    same("reset obs", obs_bits(&obs), hex32s(&traj.reset.obs_hex)).map_err(at0)?;
    let mut absorbed = 0;
    for (i, rec) in traj.steps.iter().enumerate() {
        absorbed += usize::from(drain_differing_trig() > 0);
        let at = |e: String| (rec.t, e, drain_differing_trig());
        same("step numbering", rec.t as usize, i + 1).map_err(at)?;
        same("state dtype", rec.state_dtype.as_str(), "float64").map_err(at)?;
        let action = rec.action.ok_or_else(|| at("no action".into()))?;
        let step = env
            .step(Action::Discrete(action), &mut obs)
            .map_err(|e| at(e.to_string()))?;
        same("state", state_bits(env), hex64s(&rec.state_hex)).map_err(at)?;
        same("obs", obs_bits(&obs), hex32s(&traj.steps[i].obs_hex)).map_err(at)?;
        let reward = hex64s(std::slice::from_ref(rec.reward_hex.as_ref().unwrap()));
        same("reward", vec![step.reward.to_bits()], reward).map_err(at)?;
        same("terminated", Some(step.terminated), rec.terminated).map_err(at)?;
        same("truncated", Some(step.truncated), rec.truncated).map_err(at)?;
        same("episode_over", env.episode_over(), step.done()).map_err(at)?;
        if step.done() {
            let refused = env.step(Action::Discrete(action), &mut obs);
            same("step after end", refused, Err(EnvError::EpisodeOver)).map_err(at)?;
        }
    }
    let meta = meta();
    let summary = &meta["files"][&traj.name];
    let last = traj.steps.last().expect("non-empty");
    let at_end = |e: String| (last.t, e, 0);
    same(
        "meta steps",
        summary["steps"].as_u64(),
        Some(traj.steps.len() as u64),
    )
    .map_err(at_end)?;
    same(
        "meta terminated",
        summary["terminated"].as_bool(),
        last.terminated,
    )
    .map_err(at_end)?;
    absorbed += usize::from(drain_differing_trig() > 0);
    Ok((traj.steps.len(), absorbed))
}

/// The platform's `pow`; `black_box` keeps the compiler from making `pow(x, 2.0)` `x * x`.
#[allow(clippy::disallowed_methods)]
fn platform_pow(x: f64, y: f64) -> f64 {
    x.powf(std::hint::black_box(y))
}

/// The platform's functions (glibc on Linux), which Gymnasium calls through numpy.
#[allow(clippy::disallowed_methods)]
const PLATFORM: Trig = Trig {
    sin: f64::sin,
    cos: f64::cos,
    pow: platform_pow,
};

/// With Gymnasium's own trigonometry every Acrobot file replays bit for bit: the
/// dynamics' arithmetic (RK4, `_dsdt`, `wrap`, `bound`, the goal test) is exactly Gymnasium's.
#[test]
#[cfg(all(target_os = "linux", target_env = "gnu", target_arch = "x86_64"))]
fn replay_every_acrobot_file_with_the_platform_trig() {
    let files = acrobot_files();
    let mut failures = Vec::new();
    let mut steps = 0;
    for traj in &files {
        match replay(traj, PLATFORM) {
            Ok((n, _)) => steps += n,
            Err((t, e, _)) => failures.push(format!("{} t={t}: {e}", traj.name)),
        }
    }
    assert!(failures.is_empty(), "diverged:\n{}", failures.join("\n"));
    println!("Acrobot: {} files, {steps} steps bit-exact", files.len());
}

/// A function of [`Trig`] and its arguments.
#[derive(Clone, Copy)]
enum Call {
    Sin(f64),
    Cos(f64),
    Pow(f64, f64),
}

thread_local! {
    /// Every call of the recording functions since the last drain.
    static CALLS: RefCell<Vec<Call>> = const { RefCell::new(Vec::new()) };
}

fn record(call: Call) {
    CALLS.with(|c| c.borrow_mut().push(call));
}

fn recording_sin(x: f64) -> f64 {
    record(Call::Sin(x));
    libm::sin(x)
}

fn recording_cos(x: f64) -> f64 {
    record(Call::Cos(x));
    libm::cos(x)
}

fn recording_pow(x: f64, y: f64) -> f64 {
    record(Call::Pow(x, y));
    libm::pow(x, y)
}

/// [`Trig::LIBM`], remembering every call.
const RECORDING_LIBM: Trig = Trig {
    sin: recording_sin,
    cos: recording_cos,
    pow: recording_pow,
};

/// How many calls since the last drain give `libm` and the platform different bits.
#[allow(clippy::disallowed_methods)]
fn drain_differing_trig() -> usize {
    CALLS.with(|c| {
        c.borrow_mut()
            .drain(..)
            .filter(|&call| {
                let (l, p) = match call {
                    Call::Sin(x) => (libm::sin(x), f64::sin(x)),
                    Call::Cos(x) => (libm::cos(x), f64::cos(x)),
                    Call::Pow(x, y) => (libm::pow(x, y), platform_pow(x, y)),
                };
                l.to_bits() != p.to_bits()
            })
            .count()
    })
}

/// With the portable `libm` trigonometry, each Acrobot file matches Gymnasium until the
/// first step where some sine or cosine the step evaluated (four RK4 stages, goal test,
/// observation) differs from glibc's in the last bit, and at no other step: the only
/// difference is those function values.
#[test]
#[cfg(all(target_os = "linux", target_env = "gnu", target_arch = "x86_64"))]
fn acrobot_with_libm_differs_only_where_the_trig_does() {
    let files = acrobot_files();
    let (mut exact, mut parted, mut absorbed_steps) = (Vec::new(), Vec::new(), 0);
    for traj in &files {
        match replay(traj, RECORDING_LIBM) {
            Ok((_, absorbed)) => {
                exact.push(traj.name.clone());
                absorbed_steps += absorbed;
            }
            Err((t, e, differing)) => {
                assert!(t > 0, "{}: the reset differs: {e}", traj.name);
                assert!(
                    differing > 0,
                    "{} t={t}: diverged although libm and glibc agree on every sine and \
                     cosine of the step ({e})",
                    traj.name
                );
                parted.push(format!("{} at t={t}", traj.name));
            }
        }
    }
    assert_eq!(exact.len() + parted.len(), files.len());
    println!(
        "libm Acrobot: {} files exact (with {absorbed_steps} steps whose differing trig \
         was absorbed); parted from glibc: {parted:?}",
        exact.len()
    );
}

/// `reset_seeded(S)` draws Gymnasium's `reset(seed=S)` state (float32) and observation.
#[test]
fn seeded_reset_matches_every_acrobot_file() {
    for traj in acrobot_files() {
        let mut env = Acrobot::v1(Trig::LIBM);
        env.reset_seeded(traj.seed);
        assert_eq!(
            state_bits(&env),
            hex64s(&traj.reset.state_hex),
            "{}: seeded state",
            traj.name
        );
        let mut obs = [0.0f32; acrobot::OBS_DIM];
        env.observe(&mut obs).unwrap();
        assert_eq!(
            obs_bits(&obs),
            hex32s(&traj.reset.obs_hex),
            "{}: seeded obs",
            traj.name
        );
        assert_eq!(env.elapsed_steps(), 0);
        assert!(!env.episode_over());
    }
}

#[test]
fn constants_and_spec_match_meta_json() {
    let meta = meta();
    let c = &meta["constants"]["Acrobot-v1"];
    let bits = |key: &str| {
        let h = c[format!("{key}_hex")]
            .as_str()
            .unwrap_or_else(|| panic!("{key}_hex"));
        hex64s(&[h.to_string()])[0]
    };
    let constants = [
        ("dt", acrobot::DT),
        ("LINK_LENGTH_1", acrobot::LINK_LENGTH_1),
        ("LINK_MASS_1", acrobot::LINK_MASS_1),
        ("LINK_MASS_2", acrobot::LINK_MASS_2),
        ("LINK_COM_POS_1", acrobot::LINK_COM_POS_1),
        ("LINK_COM_POS_2", acrobot::LINK_COM_POS_2),
        ("LINK_MOI", acrobot::LINK_MOI),
        ("MAX_VEL_1", acrobot::MAX_VEL_1),
        ("MAX_VEL_2", acrobot::MAX_VEL_2),
        ("torque_noise_max", 0.0),
    ];
    for (key, value) in constants {
        assert_eq!(value.to_bits(), bits(key), "Acrobot {key}");
    }
    assert_eq!(c["book_or_nips"], "book");
    let spec = &meta["specs"]["Acrobot-v1"];
    assert_eq!(
        spec["max_episode_steps"].as_u64(),
        Some(u64::from(acrobot::MAX_EPISODE_STEPS))
    );
    assert_eq!(
        spec["reward_threshold"].as_f64(),
        Some(acrobot::REWARD_THRESHOLD)
    );
    // The registered id is the same task with the same spec.
    let id = gairl_core::env::EnvId::AcrobotV1;
    assert_eq!(id.gym_id(), "Acrobot-v1");
    assert_eq!(id.max_episode_steps(), acrobot::MAX_EPISODE_STEPS);
    assert_eq!(id.reward_threshold(), acrobot::REWARD_THRESHOLD);
    assert_eq!(
        (id.obs_dim(), id.n_actions()),
        (acrobot::OBS_DIM, acrobot::N_ACTIONS)
    );
    assert_eq!(meta["gymnasium"], "1.4.0");
}
