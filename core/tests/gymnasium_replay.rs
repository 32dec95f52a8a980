//! Replays every Gymnasium reference trajectory bit for bit.
//!
//! The reference folder is `$GAIRL_GYM_REF`, else the copy in the repository,
//! `fixtures/reference/gymnasium/` (its README gives the provenance and the generator).
//! A missing folder is a failure, not a skip: these tests are the proof of bit-exactness.
//! The tests count what the folder holds, so a folder with more seeds replays them all.

mod common;

use std::path::PathBuf;

use common::{hex32s, hex64, hex64s, reference_dir, same};

use gairl_core::env::{
    Action, Env, EnvError, EnvId, Environment, Pcg64, Trig, cartpole, mountaincar,
};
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
    state_hex: Vec<String>,
    reward_hex: Option<String>,
    terminated: Option<bool>,
    truncated: Option<bool>,
}

/// One seed of `pcg64_seeds.json`.
#[derive(Deserialize)]
struct PcgSeed {
    raw_uint64: Vec<u64>,
    raw_uint64_hex: Vec<String>,
    doubles_hex: Vec<String>,
}

/// A parsed trajectory: its file name, the reset line and the step lines.
struct Trajectory {
    name: String,
    env_id: EnvId,
    seed: u64,
    reset: Record,
    steps: Vec<Record>,
}

fn ref_dir() -> PathBuf {
    reference_dir("GAIRL_GYM_REF", "gymnasium")
}

fn read_json(name: &str) -> Value {
    common::read_json(&ref_dir(), name)
}

fn state_bits(env: &Env) -> Vec<u64> {
    env.state().iter().map(|v| v.to_bits()).collect()
}

fn obs_bits(env: &Env) -> Vec<u32> {
    let mut obs = vec![0.0f32; env.id().obs_dim()];
    env.observe(&mut obs).expect("obs buffer has obs_dim");
    obs.iter().map(|v| v.to_bits()).collect()
}

/// Every `*.jsonl` trajectory in the reference folder, sorted by name.
fn trajectories() -> Vec<Trajectory> {
    let mut paths: Vec<PathBuf> = std::fs::read_dir(ref_dir())
        .expect("reference folder is readable")
        .map(|e| e.expect("directory entry").path())
        .filter(|p| p.extension().is_some_and(|x| x == "jsonl"))
        .collect();
    paths.sort();
    assert!(
        paths.len() >= 15,
        "expected at least 15 reference trajectories, found {}",
        paths.len()
    );
    paths
        .iter()
        .map(|path| {
            let name = path.file_name().unwrap().to_string_lossy().into_owned();
            let text = std::fs::read_to_string(path).unwrap();
            let mut records = text.lines().map(|l| {
                serde_json::from_str::<Record>(l).unwrap_or_else(|e| panic!("{name}: {e}"))
            });
            let reset = records.next().unwrap_or_else(|| panic!("{name} is empty"));
            assert_eq!(reset.kind, "reset", "{name}: first line");
            assert_eq!(reset.t, 0, "{name}: reset t");
            let gym_id = reset.env_id.clone().expect("reset has env_id");
            let env_id = EnvId::parse(&gym_id).unwrap_or_else(|| panic!("{name}: {gym_id}"));
            assert_eq!(env_id.gym_id(), gym_id, "{name}");
            let seed = reset.seed.expect("reset has seed");
            let steps: Vec<Record> = records.collect();
            assert!(!steps.is_empty(), "{name} has no steps");
            Trajectory {
                name,
                env_id,
                seed,
                reset,
                steps,
            }
        })
        .collect()
}

#[test]
fn reference_folder_has_every_kind() {
    let all = trajectories();
    let count = |prefix: &str| all.iter().filter(|t| t.name.starts_with(prefix)).count();
    assert!(count("cartpole_seed") >= 5);
    assert!(count("cartpole_pd_seed") >= 5);
    assert!(count("mountaincar_seed") >= 5);
    for t in &all {
        // The replay tests select files by these prefixes: nothing may escape them.
        assert!(
            ["cartpole_seed", "cartpole_pd_seed", "mountaincar_seed"]
                .iter()
                .any(|p| t.name.starts_with(p)),
            "{} is not covered by a replay test",
            t.name
        );
        assert!(
            matches!(t.env_id, EnvId::CartPoleV1 | EnvId::MountainCarV0),
            "{}: unexpected env {:?}",
            t.name,
            t.env_id
        );
    }
}

/// Replays `traj` from its recorded reset as `id`, comparing every step bit for bit up to
/// `id`'s limit or the end of the file, never resynchronising. Returns the number of steps
/// replayed, or where and how the replay first diverged.
fn replay(traj: &Trajectory, id: EnvId, trig: Trig) -> Result<usize, String> {
    let reset_state: Vec<f64> = hex64s(&traj.reset.state_hex)
        .into_iter()
        .map(f64::from_bits)
        .collect();
    let mut env = Env::with_trig(id, trig);
    env.reset_to_state(&reset_state)
        .map_err(|e| format!("reset: {e}"))?;
    same(
        "reset state",
        state_bits(&env),
        hex64s(&traj.reset.state_hex),
    )?;
    same("reset obs", obs_bits(&env), hex32s(&traj.reset.obs_hex))?;
    let limit = id.max_episode_steps() as usize;
    let mut obs = vec![0.0f32; id.obs_dim()];
    let mut replayed = 0;
    for rec in traj.steps.iter().take(limit) {
        let t = rec.t;
        let at = |e: String| format!("t={t}: {e}");
        same("record type", rec.kind.as_str(), "step").map_err(at)?;
        same("step numbering", t as usize, replayed + 1).map_err(at)?;
        let action = rec.action.ok_or_else(|| at("no action".into()))?;
        let step = env
            .step(Action::Discrete(action), &mut obs)
            .map_err(|e| at(e.to_string()))?;
        replayed += 1;
        let obs_got: Vec<u32> = obs.iter().map(|v| v.to_bits()).collect();
        same("state", state_bits(&env), hex64s(&rec.state_hex)).map_err(at)?;
        same("obs", obs_got.clone(), hex32s(&rec.obs_hex)).map_err(at)?;
        same("observe()", obs_bits(&env), obs_got).map_err(at)?;
        let reward_hex = rec
            .reward_hex
            .as_deref()
            .ok_or_else(|| at("no reward".into()))?;
        same("reward", step.reward.to_bits(), hex64(reward_hex)).map_err(at)?;
        same("terminated", Some(step.terminated), rec.terminated).map_err(at)?;
        // Replayed as a different registration (v0 on a v1 file): the limit decides.
        let truncated_want = if id == traj.env_id {
            rec.truncated
        } else {
            Some(replayed == limit)
        };
        same("truncated", Some(step.truncated), truncated_want).map_err(at)?;
        same("elapsed", env.elapsed_steps() as usize, replayed).map_err(at)?;
        same("episode_over", env.episode_over(), step.done()).map_err(at)?;
        if step.done() {
            // Gymnasium would warn and keep going; we refuse, and the state stays put.
            let before = state_bits(&env);
            same(
                "step after end",
                env.step(Action::Discrete(action), &mut obs),
                Err(EnvError::EpisodeOver),
            )
            .map_err(at)?;
            same("state after refused step", state_bits(&env), before).map_err(at)?;
            return Ok(replayed);
        }
    }
    Err(format!("episode did not end after {replayed} steps"))
}

/// Replays every file whose name starts with `prefix` and checks it against meta.json;
/// reports all divergent files at once.
fn replay_files(prefix: &str, trig: Trig) {
    let meta = read_json("meta.json");
    let all: Vec<Trajectory> = trajectories()
        .into_iter()
        .filter(|t| t.name.starts_with(prefix))
        .collect();
    assert!(all.len() >= 5, "expected at least 5 {prefix}* files");
    let mut failures = Vec::new();
    let mut total_steps = 0;
    for traj in &all {
        let checked = replay(traj, traj.env_id, trig).and_then(|n| {
            let last = traj.steps.last().expect("non-empty");
            let summary = &meta["files"][&traj.name];
            same("lines in file", n, traj.steps.len())?;
            same("meta steps", summary["steps"].as_u64(), Some(n as u64))?;
            same(
                "meta terminated",
                summary["terminated"].as_bool(),
                last.terminated,
            )?;
            same(
                "meta truncated",
                summary["truncated"].as_bool(),
                last.truncated,
            )?;
            Ok(n)
        });
        match checked {
            Ok(n) => total_steps += n,
            Err(e) => failures.push(format!("{}: {e}", traj.name)),
        }
    }
    assert!(
        failures.is_empty(),
        "{} of {} {prefix}* files diverge from Gymnasium:\n{}",
        failures.len(),
        all.len(),
        failures.join("\n")
    );
    println!(
        "{prefix}*: {} files, {total_steps} steps bit-exact",
        all.len()
    );
}

/// The platform's sine and cosine (glibc on Linux), which Gymnasium calls.
#[allow(clippy::disallowed_methods)]
const PLATFORM: Trig = Trig {
    sin: f64::sin,
    cos: f64::cos,
    pow: f64::powf,
};

#[test]
fn replay_cartpole_random_trajectories() {
    replay_files("cartpole_seed", Trig::LIBM);
}

#[test]
fn replay_cartpole_pd_trajectories() {
    replay_files("cartpole_pd_seed", Trig::LIBM);
}

/// With Gymnasium's own cosine every file replays bit for bit: the dynamics' arithmetic is
/// exactly Gymnasium's.
#[test]
#[cfg(all(target_os = "linux", target_env = "gnu", target_arch = "x86_64"))]
fn replay_every_file_with_the_platform_trig() {
    replay_files("cartpole_seed", PLATFORM);
    replay_files("cartpole_pd_seed", PLATFORM);
    replay_files("mountaincar_seed", PLATFORM);
}

/// With the portable `libm` cosine, MountainCar matches Gymnasium until the first step
/// whose `cos(3 p)` differs from glibc's in the last bit, and at no other step. This pins
/// the only difference down to that one function value.
#[test]
#[allow(clippy::disallowed_methods)]
fn mountaincar_with_libm_differs_only_where_the_cosine_does() {
    let mut exact_files = 0;
    let mut parted = Vec::new();
    let files: Vec<Trajectory> = trajectories()
        .into_iter()
        .filter(|t| t.name.starts_with("mountaincar_seed"))
        .collect();
    let total = files.len();
    assert!(
        total >= 5,
        "expected at least 5 MountainCar files, found {total}"
    );
    for traj in files {
        let reset: Vec<f64> = hex64s(&traj.reset.state_hex)
            .into_iter()
            .map(f64::from_bits)
            .collect();
        let mut env = Env::new(traj.env_id);
        env.reset_to_state(&reset).unwrap();
        let mut obs = [0.0f32; 2];
        let mut diverged = false;
        for rec in &traj.steps {
            let arg = 3.0 * env.state()[0];
            let cos_differs = libm::cos(arg).to_bits() != f64::cos(arg).to_bits();
            env.step(Action::Discrete(rec.action.unwrap()), &mut obs)
                .unwrap();
            if state_bits(&env) != hex64s(&rec.state_hex) {
                assert!(
                    cos_differs,
                    "{} t={}: diverged although libm and glibc agree on cos({arg:e})",
                    traj.name, rec.t
                );
                parted.push(format!("{} at t={}", traj.name, rec.t));
                diverged = true;
                break;
            }
        }
        if !diverged {
            exact_files += 1;
        }
    }
    assert_eq!(
        exact_files + parted.len(),
        total,
        "every MountainCar file is counted"
    );
    println!("libm MountainCar: {exact_files} files exact; parted from glibc: {parted:?}");
}

#[test]
fn seeded_reset_matches_every_file() {
    for traj in trajectories() {
        let mut env = Env::new(traj.env_id);
        env.reset_seeded(traj.seed);
        assert_eq!(
            state_bits(&env),
            hex64s(&traj.reset.state_hex),
            "{}: seeded state",
            traj.name
        );
        assert_eq!(
            obs_bits(&env),
            hex32s(&traj.reset.obs_hex),
            "{}: seeded obs",
            traj.name
        );
        assert_eq!(env.elapsed_steps(), 0);
        assert!(!env.episode_over());
    }
}

#[test]
fn cartpole_v0_truncates_at_200_on_pd_files() {
    let pd: Vec<Trajectory> = trajectories()
        .into_iter()
        .filter(|t| t.name.starts_with("cartpole_pd_"))
        .collect();
    assert!(pd.len() >= 5);
    for traj in &pd {
        assert!(
            traj.steps.len() >= 200,
            "{}: too short for the v0 limit",
            traj.name
        );
        assert_eq!(
            replay(traj, EnvId::CartPoleV0, Trig::LIBM),
            Ok(200),
            "{}",
            traj.name
        );
        // The same reset under v1 runs to the file's end (500).
        assert_eq!(
            replay(traj, EnvId::CartPoleV1, Trig::LIBM),
            Ok(500),
            "{}",
            traj.name
        );
    }
}

#[test]
fn pcg64_matches_numpy() {
    let table: std::collections::BTreeMap<String, PcgSeed> =
        serde_json::from_value(read_json("pcg64_seeds.json")).expect("pcg64_seeds.json shape");
    assert!(table.len() >= 5);
    for (seed, want) in &table {
        let seed_n: u64 = seed.parse().expect("seed key is an integer");
        assert_eq!(want.raw_uint64.len(), 8);
        assert_eq!(
            hex64s(&want.raw_uint64_hex),
            want.raw_uint64,
            "seed {seed}: file"
        );
        let mut rng = Pcg64::from_seed_sequence(seed_n);
        let raw: Vec<u64> = (0..8).map(|_| rng.next_u64()).collect();
        assert_eq!(raw, want.raw_uint64, "seed {seed}: raw outputs");
        let mut rng = Pcg64::from_seed_sequence(seed_n);
        let doubles: Vec<u64> = (0..8).map(|_| rng.next_f64().to_bits()).collect();
        assert_eq!(doubles, hex64s(&want.doubles_hex), "seed {seed}: doubles");
        // The same doubles through `reset_with` give the seeded reset.
        for id in EnvId::ALL {
            let mut from_table = hex64s(&want.doubles_hex).into_iter().map(f64::from_bits);
            let mut a = Env::new(id);
            a.reset_with(&mut || from_table.next().unwrap());
            let mut b = Env::new(id);
            b.reset_seeded(seed_n);
            assert_eq!(state_bits(&a), state_bits(&b), "seed {seed} {id:?}");
        }
    }
}

#[test]
fn reset_seeded_returns_the_continuing_generator() {
    let mut env = Env::new(EnvId::CartPoleV1);
    let mut rng = env.reset_seeded(3);
    let mut fresh = Pcg64::from_seed_sequence(3);
    for _ in 0..4 {
        fresh.next_u64();
    }
    assert_eq!(rng, fresh);
    env.reset_with(&mut || rng.next_f64());
    assert_eq!(rng, {
        for _ in 0..4 {
            fresh.next_u64();
        }
        fresh
    });
}

#[test]
fn constants_and_specs_match_meta_json() {
    let meta = read_json("meta.json");
    let cp = &meta["constants"]["CartPole"];
    let mc = &meta["constants"]["MountainCar"];
    let bits = |v: &Value, key: &str| {
        hex64(
            v[format!("{key}_hex")]
                .as_str()
                .unwrap_or_else(|| panic!("{key}_hex")),
        )
    };
    let cartpole_consts = [
        ("gravity", cartpole::GRAVITY),
        ("masscart", cartpole::MASSCART),
        ("masspole", cartpole::MASSPOLE),
        ("total_mass", cartpole::TOTAL_MASS),
        ("length", cartpole::LENGTH),
        ("polemass_length", cartpole::POLEMASS_LENGTH),
        ("force_mag", cartpole::FORCE_MAG),
        ("tau", cartpole::TAU),
        ("theta_threshold_radians", cartpole::THETA_THRESHOLD_RADIANS),
        ("x_threshold", cartpole::X_THRESHOLD),
    ];
    for (key, value) in cartpole_consts {
        assert_eq!(value.to_bits(), bits(cp, key), "CartPole {key}");
    }
    assert_eq!(cp["kinematics_integrator"], "euler");
    let mountaincar_consts = [
        ("min_position", mountaincar::MIN_POSITION),
        ("max_position", mountaincar::MAX_POSITION),
        ("max_speed", mountaincar::MAX_SPEED),
        ("goal_position", mountaincar::GOAL_POSITION),
        ("force", mountaincar::FORCE),
        ("gravity", mountaincar::GRAVITY),
    ];
    for (key, value) in mountaincar_consts {
        assert_eq!(value.to_bits(), bits(mc, key), "MountainCar {key}");
    }
    // goal_velocity is the integer 0 in Gymnasium, so it has no hex field.
    assert_eq!(
        mc["goal_velocity"].as_f64(),
        Some(mountaincar::GOAL_VELOCITY)
    );
    // Acrobot-v1's, Pendulum-v1's and MountainCarContinuous-v0's specs are in the
    // classic-control reference (classic_control_replay.rs).
    for id in EnvId::DISCRETE
        .into_iter()
        .filter(|&id| id != EnvId::AcrobotV1)
    {
        let spec = &meta["specs"][id.gym_id()];
        assert_eq!(
            spec["max_episode_steps"].as_u64(),
            Some(u64::from(id.max_episode_steps())),
            "{id:?}"
        );
        assert_eq!(
            spec["reward_threshold"].as_f64(),
            Some(id.reward_threshold()),
            "{id:?}"
        );
    }
}
