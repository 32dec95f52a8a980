//! Continuous control in the trainer: Gaussian rollouts (their draw order), TRPO on the
//! Gaussian head (thread-count independent, within the trust region, and learning), and
//! the expert on Pendulum-v1 and MountainCarContinuous-v0 through the CLI's environments.

use gairl_core::env::{Action, Env, EnvId, Environment, Pendulum, Trig};
use gairl_core::gaussian::GaussianShape;
use gairl_core::math::Activation;
use gairl_trainer::adversarial::frozen::{self, RewardTrainConfig};
use gairl_trainer::adversarial::{self, Algo, TrainConfig};
use gairl_trainer::data::rollout::{self, Actor, BatchSize};
use gairl_trainer::data::{demos, eval};
use gairl_trainer::grad::init;
use gairl_trainer::par;
use gairl_trainer::rl::expert::{self, ExpertConfig, ExpertSummary};
use gairl_trainer::rl::pg::{PolicyConfig, PolicyLearner};
use gairl_trainer::rl::trpo::TrpoConfig;
use gairl_trainer::rl::trpo_gaussian::{self, GaussianBatch};
use gairl_trainer::rng::{Purpose, Streams};
use std::path::PathBuf;

fn tmp(name: &str) -> PathBuf {
    let p = std::env::temp_dir().join(format!("gairl-cont-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&p);
    p
}

/// A small Pendulum policy with initialised weights and `log_std`.
fn pendulum_policy(log_std: f32) -> (GaussianShape, Vec<f32>) {
    let shape = GaussianShape {
        obs_dim: 3,
        hidden: [16, 16],
        action_dim: 1,
        activation: Activation::Tanh,
    };
    let mut params = init::init_policy(
        &shape.mean_net(),
        &mut Streams::new(4).get(Purpose::Init, 0, 0),
    );
    params.push(log_std);
    (shape, params)
}

#[test]
fn names_parse_and_describe_the_continuous_tasks() {
    for (s, id) in [
        ("pendulum-v1", EnvId::PendulumV1),
        ("Pendulum-v1", EnvId::PendulumV1),
        ("mountaincar-continuous-v0", EnvId::MountainCarContinuousV0),
        ("MountainCarContinuous-v0", EnvId::MountainCarContinuousV0),
    ] {
        assert_eq!(EnvId::parse(s), Some(id), "{s}");
        assert_eq!(gairl_trainer::env::parse(s).unwrap(), id);
    }
    assert_eq!(EnvId::PendulumV1.action_dim(), Some(1));
    assert_eq!(EnvId::PendulumV1.obs_dim(), 3);
    assert_eq!(EnvId::MountainCarContinuousV0.max_episode_steps(), 999);
    assert!(EnvId::DISCRETE.iter().all(|e| !e.is_continuous()));
    // The registered environment is the task in its TimeLimit, bit for bit.
    let mut env = Env::new(EnvId::PendulumV1);
    let mut task = Pendulum::v1(Trig::LIBM);
    env.reset_seeded(7);
    task.reset_seeded(7);
    let (mut a, mut b) = ([0.0f32; 3], [0.0f32; 3]);
    for t in 0..200 {
        let u = [((t % 7) as f32 - 3.0) * 0.9];
        let (sa, sb) = (
            env.step(Action::Continuous(&u), &mut a),
            task.step(Action::Continuous(&u), &mut b),
        );
        assert_eq!(sa, sb);
        assert_eq!(a.map(f32::to_bits), b.map(f32::to_bits));
    }
    assert!(env.episode_over());
    assert!(env.step(Action::Discrete(0), &mut a).is_err());
}

#[test]
fn a_gaussian_step_draws_one_normal_per_dimension_from_the_episode_stream() {
    let (shape, params) = pendulum_policy(-0.5);
    let streams = Streams::new(9);
    let sampled = Actor::Gaussian {
        shape: &shape,
        params: &params,
        deterministic: false,
    };
    let path = rollout::run_episode(
        EnvId::PendulumV1,
        sampled,
        &mut streams.get(Purpose::Rollout, 0, 0),
    );
    assert_eq!(path.len(), 200);
    assert_eq!(path.continuous.len(), 200);
    assert!(path.actions.is_empty() && path.probs.is_empty());
    // By hand: the reset's draws, then per step z = normal() as f32 and mean + e^ls z.
    let mut rng = streams.get(Purpose::Rollout, 0, 0);
    let mut env = Env::new(EnvId::PendulumV1);
    env.reset_with(&mut || rng.uniform_f64());
    let mut obs = [0.0f32; 3];
    env.observe(&mut obs).unwrap();
    let mut scratch = vec![0.0; shape.scratch_len()];
    let mut ret = 0.0;
    for t in 0..200 {
        let z = [rng.normal() as f32];
        let mut a = [0.0f32];
        shape
            .sample(&params[..], &obs, &z, &mut scratch, &mut a)
            .unwrap();
        assert_eq!(a[0].to_bits(), path.continuous[t].to_bits(), "step {t}");
        ret += env.step(Action::Continuous(&a), &mut obs).unwrap().reward;
    }
    assert_eq!(ret, path.true_return());
    // The deterministic actor takes the mean, and draws as much (the same resets).
    let mean_actor = Actor::Gaussian {
        shape: &shape,
        params: &params,
        deterministic: true,
    };
    let det = rollout::run_episode(
        EnvId::PendulumV1,
        mean_actor,
        &mut streams.get(Purpose::Rollout, 0, 0),
    );
    assert_eq!(det.obs[..3], path.obs[..3]);
    let first_mean = shape
        .mean(&params[..], &det.obs[..3], &mut scratch)
        .unwrap()[0];
    assert_eq!(det.continuous[0], first_mean);
    assert_ne!(det.continuous, path.continuous);
    // Batches do not depend on the thread count.
    let car = GaussianShape {
        obs_dim: 2,
        ..shape
    };
    let mut car_params = init::init_policy(
        &car.mean_net(),
        &mut Streams::new(4).get(Purpose::Init, 0, 0),
    );
    car_params.push(0.0);
    let actor = Actor::Gaussian {
        shape: &car,
        params: &car_params,
        deterministic: false,
    };
    let batch = |threads| {
        par::with_threads(threads, || {
            let (env, size) = (EnvId::MountainCarContinuousV0, BatchSize::MinSteps(1000));
            rollout::collect(env, actor, &Streams::new(3), Purpose::Rollout, 1, size)
        })
    };
    let (one, two) = (batch(1), batch(2));
    assert_eq!(one, two);
    assert!(one.iter().all(|p| p.continuous.len() == p.len()));
}

#[test]
fn non_finite_actions_are_refused_by_name() {
    let (shape, mut params) = pendulum_policy(0.0);
    let off = shape.log_std_offset();
    params[off] = f32::INFINITY;
    let actor = Actor::Gaussian {
        shape: &shape,
        params: &params,
        deterministic: false,
    };
    let streams = Streams::new(1);
    let paths = rollout::collect(
        EnvId::PendulumV1,
        actor,
        &streams,
        Purpose::Rollout,
        0,
        BatchSize::Episodes(2),
    );
    let err = rollout::check_finite(&paths, 0, 5).unwrap_err();
    assert!(
        err.contains("continuous action is not finite") && err.contains("episode 5"),
        "{err}"
    );
}

/// A batch of Pendulum observations whose advantage rewards actions above the mean.
fn toy_batch(shape: &GaussianShape, params: &[f32], n: usize) -> GaussianBatch {
    let mut rng = Streams::new(11).get(Purpose::Other, 0, 0);
    let mut scratch = vec![0.0; shape.scratch_len()];
    let mut b = GaussianBatch::default();
    for i in 0..n {
        let th = i as f32 * 0.37;
        let o = [libm::cosf(th), libm::sinf(th), libm::sinf(i as f32 * 1.3)];
        let z = [rng.normal() as f32];
        let mut a = [0.0];
        shape.sample(params, &o, &z, &mut scratch, &mut a).unwrap();
        b.obs.extend_from_slice(&o);
        b.actions.push(a[0]);
        b.advantages.push(f64::from(z[0]));
    }
    b
}

#[test]
fn trpo_on_the_gaussian_head_is_thread_independent_bounded_and_learns() {
    let (shape, params) = pendulum_policy(0.0);
    let batch = toy_batch(&shape, &params, 2 * par::CHUNK + 33);
    for fvp_subsample in [1, 3] {
        let cfg = TrpoConfig {
            fvp_subsample,
            ..TrpoConfig::default()
        };
        let run = |threads| {
            let mut p = params.clone();
            let s = par::with_threads(threads, || {
                trpo_gaussian::update_timed(&shape, &mut p, &batch, &cfg).0
            });
            (p, s)
        };
        let ((p1, s1), (p2, s2)) = (run(1), run(2));
        assert!(s1.accepted, "{s1:?}");
        assert_eq!(s1, s2);
        assert_eq!(
            p1.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
            p2.iter().map(|x| x.to_bits()).collect::<Vec<_>>()
        );
        assert!(s1.kl > 0.0 && s1.kl <= cfg.max_kl, "{s1:?}");
        assert!(s1.surrogate_gain > 0.0);
        // Actions above the mean had positive advantages: the mean moves up on them.
        let mut scratch = vec![0.0; shape.scratch_len()];
        let mut moved = 0.0;
        for o in batch.obs.chunks_exact(3) {
            let before = shape.mean(&params[..], o, &mut scratch).unwrap()[0];
            let after = shape.mean(&p1[..], o, &mut scratch).unwrap()[0];
            moved += f64::from(after - before);
        }
        assert!(moved > 0.0, "{moved}");
    }
    // A batch of the wrong sizes is rejected and leaves the parameters alone.
    let mut bad = batch.clone();
    bad.actions.pop();
    let mut p = params.clone();
    let s = trpo_gaussian::update_timed(&shape, &mut p, &bad, &TrpoConfig::default()).0;
    assert!(!s.accepted);
    assert_eq!(p, params);
    // No advantage at all: no step improves the surrogate.
    let mut flat = batch.clone();
    flat.advantages.iter_mut().for_each(|a| *a = 0.0);
    let s = trpo_gaussian::update_timed(&shape, &mut p, &flat, &TrpoConfig::default()).0;
    assert!(!s.accepted, "{s:?}");
    assert_eq!(p, params);
    // The entropy bonus alone widens the policy.
    let cfg = TrpoConfig {
        entropy_coef: 0.1,
        ..TrpoConfig::default()
    };
    let s = trpo_gaussian::update_timed(&shape, &mut p, &flat, &cfg).0;
    assert!(s.accepted, "{s:?}");
    assert!(p[shape.log_std_offset()] > params[shape.log_std_offset()]);
}

#[test]
fn the_policy_learner_on_a_continuous_task_is_the_gaussian_head() {
    let mut rng = Streams::new(1).get(Purpose::Init, 0, 0);
    let config = PolicyConfig {
        init_log_std: Some(-0.7),
        ..PolicyConfig::default()
    };
    let l = PolicyLearner::new(EnvId::PendulumV1, config, &mut rng);
    let g = l.gaussian.expect("a Gaussian head");
    assert_eq!(g, GaussianShape::paper(3, 1));
    assert_eq!(l.params.len(), g.param_count());
    assert_eq!(l.params[g.log_std_offset()], -0.7);
    l.check(EnvId::PendulumV1, &config).unwrap();
    assert!(l.check(EnvId::CartPoleV0, &config).is_err());
    // The categorical learner has none, and its draws are what they were.
    let mut rng2 = Streams::new(1).get(Purpose::Init, 0, 0);
    let d = PolicyLearner::new(EnvId::CartPoleV0, PolicyConfig::default(), &mut rng2);
    assert!(d.gaussian.is_none());
    let bad = PolicyConfig {
        init_log_std: Some(f64::NAN),
        ..PolicyConfig::default()
    };
    assert!(bad.validate().is_err());
}

fn tiny_expert(env: EnvId) -> ExpertConfig {
    ExpertConfig {
        iterations: 3,
        batch_steps: 1000,
        eval_episodes: 2,
        ..ExpertConfig::for_env(env)
    }
}

#[test]
fn the_expert_trains_a_gaussian_policy_alike_on_one_and_two_threads() {
    for env in [EnvId::PendulumV1, EnvId::MountainCarContinuousV0] {
        let (a, b) = (
            tmp(&format!("{}-1", env.name())),
            tmp(&format!("{}-2", env.name())),
        );
        let c = tiny_expert(env);
        let s1 = par::with_threads(1, || expert::run(&a, &c, false)).unwrap();
        let s2 = par::with_threads(2, || expert::run(&b, &c, false)).unwrap();
        let read = |d: &PathBuf, f: &str| std::fs::read(d.join(f)).unwrap();
        let file = "policy.gairl";
        assert_eq!(read(&a, file), read(&b, file), "{env:?}");
        assert_eq!(s1.eval, s2.eval);
        let mean = s1
            .eval_mean_action
            .clone()
            .expect("a mean-action evaluation");
        assert!(mean.greedy && mean.episodes == 2);
        // The model file (format version 4) holds the policy that was evaluated.
        let bytes = read(&a, file);
        let model = gairl_runtime::load(&bytes).unwrap();
        assert_eq!(model.header().version, gairl_runtime::VERSION_GAUSSIAN);
        assert_eq!(model.env_id(), Some(env));
        let g = model.to_spec().gaussian.expect("a Gaussian policy");
        assert_eq!(g.weights.len(), g.shape.param_count());
        let again = eval::evaluate_gaussian(env, &g.shape, &g.weights, 2, c.seed, false).unwrap();
        assert_eq!(again, s1.eval);
        assert!(!a.join("policy-gaussian.json").exists());
        let summary: ExpertSummary = serde_json::from_slice(&read(&a, "summary.json")).unwrap();
        assert_eq!(summary.iterations, 3);
        for d in [a, b] {
            std::fs::remove_dir_all(d).unwrap();
        }
    }
}

#[test]
fn the_continuous_recipes_are_the_defaults_spelled_out() {
    use gairl_trainer::cli::expert_config_from_bytes;
    for (file, env) in [
        ("expert-pendulum-v1.toml", EnvId::PendulumV1),
        (
            "expert-mountaincar-continuous-v0.toml",
            EnvId::MountainCarContinuousV0,
        ),
    ] {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../recipes")
            .join(file);
        let bytes = std::fs::read(&path).unwrap();
        let c = expert_config_from_bytes(&bytes, &path, None).unwrap();
        c.validate().unwrap();
        assert_eq!(c, ExpertConfig::for_env(env), "{file}");
    }
}

fn gairl(args: &[&str]) -> (bool, String, String) {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_gairl"))
        .args(args)
        .output()
        .unwrap();
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// `gairl eval`, `inspect` and `export` take the expert's Gaussian policy.gairl; a
/// continuous model on a discrete task and the reverse are one-line errors.
#[test]
fn the_cli_evaluates_inspects_and_exports_a_gaussian_model() {
    let dir = tmp("cli-gaussian");
    let c = tiny_expert(EnvId::PendulumV1);
    let summary = expert::run(&dir, &c, false).unwrap();
    let model = dir.join("policy.gairl");
    let m = model.to_str().unwrap();
    let seed = c.seed.to_string();
    for (greedy, want) in [
        (false, &summary.eval),
        (true, summary.eval_mean_action.as_ref().unwrap()),
    ] {
        let mut args = vec![
            "eval",
            "--model",
            m,
            "--episodes",
            "2",
            "--seed",
            &seed,
            "--json",
        ];
        if greedy {
            args.push("--greedy");
        }
        let (ok, out, err) = gairl(&args);
        assert!(ok, "{err}");
        let got: eval::EvalResult = serde_json::from_str(&out).unwrap();
        assert_eq!(&got, want);
    }
    let (ok, out, err) = gairl(&["inspect", m]);
    assert!(ok, "{err}");
    assert!(out.contains("format version 4"), "{out}");
    assert!(
        out.contains("environment pendulum-v1 (obs_dim 3, continuous actions of 1 value(s))"),
        "{out}"
    );
    assert!(out.contains("-> 1 diagonal Gaussian (Tanh)"), "{out}");
    assert!(out.contains("actions clipped to [-2, 2]"), "{out}");

    let header = dir.join("policy.h");
    let (ok, _, err) = gairl(&[
        "export",
        "--model",
        m,
        "--c-header",
        header.to_str().unwrap(),
    ]);
    assert!(ok, "{err}");
    let text = std::fs::read_to_string(&header).unwrap();
    let n = std::fs::read(&model).unwrap().len();
    assert!(text.contains(&format!("[{n}]")), "{text}");

    // A continuous model on a discrete task, and a discrete one on a continuous task.
    let (ok, out, err) = gairl(&["eval", "--model", m, "--env", "cartpole-v1"]);
    assert!(!ok && out.is_empty());
    assert!(err.contains("a policy for pendulum-v1 (continuous actions) cannot act in cartpole-v1 (discrete actions)"), "{err}");
    let cartpole = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../fixtures/cartpole-v0-expert.gairl");
    let (ok, out, err) = gairl(&[
        "eval",
        "--model",
        cartpole.to_str().unwrap(),
        "--env",
        "pendulum-v1",
    ]);
    assert!(!ok && out.is_empty());
    assert!(
        err.contains("(discrete actions) cannot act in pendulum-v1 (continuous actions)"),
        "{err}"
    );
    std::fs::remove_dir_all(dir).unwrap();
}

/// `gairl demos` records a Gaussian expert's continuous actions (.json and .npz alike),
/// `gairl bc` clones them into a version-4 policy.gairl that `gairl eval` runs, and
/// continuous demonstrations on a discrete task are refused with nothing written.
#[test]
fn the_cli_records_and_clones_continuous_demonstrations() {
    let dir = tmp("cli-demos-bc");
    expert::run(&dir, &tiny_expert(EnvId::PendulumV1), false).unwrap();
    let model = dir.join("policy.gairl");
    let (json, npz) = (dir.join("d.json"), dir.join("d.npz"));
    let p = |p: &PathBuf| p.to_str().unwrap().to_string();
    let (ok, out, err) = gairl(&[
        "demos",
        "--model",
        &p(&model),
        "--episodes",
        "3",
        "--out",
        &p(&json),
    ]);
    assert!(ok, "{err}");
    assert!(
        out.contains("3 episodes (600 steps) of pendulum-v1"),
        "{out}"
    );
    let (ok, _, err) = gairl(&["demos", "--from", &p(&json), "--out", &p(&npz)]);
    assert!(ok, "{err}");
    let (a, b) = (
        demos::Demos::load(&json).unwrap(),
        demos::Demos::load(&npz).unwrap(),
    );
    assert_eq!(a.episodes, b.episodes);
    assert!(
        a.episodes
            .iter()
            .all(|e| e.continuous.len() == 200 && e.actions.is_empty())
    );

    let bc = dir.join("bc");
    let (ok, out, err) = gairl(&[
        "bc",
        "--demos",
        &p(&npz),
        "--steps",
        "200",
        "--eval-episodes",
        "2",
        "--out",
        &p(&bc),
    ]);
    assert!(ok, "{err}");
    assert!(out.contains("mean-action MSE"), "{out}");
    let (ok, out, err) = gairl(&["inspect", &p(&bc.join("policy.gairl"))]);
    assert!(
        ok && out.contains("diagonal Gaussian") && out.contains("trained by bc"),
        "{out}{err}"
    );
    let (ok, _, err) = gairl(&[
        "eval",
        "--model",
        &p(&bc.join("policy.gairl")),
        "--episodes",
        "2",
    ]);
    assert!(ok, "{err}");

    let wrong = dir.join("wrong");
    let (ok, _, err) = gairl(&[
        "bc",
        "--demos",
        &p(&json),
        "--env",
        "cartpole-v0",
        "--out",
        &p(&wrong),
    ]);
    assert!(!ok && err.contains("do not fit cartpole-v0"), "{err}");
    assert!(!wrong.exists());
    std::fs::remove_dir_all(dir).unwrap();
}

/// Demonstrations of a fresh Pendulum-v1 policy (its states are all the runs see).
fn pendulum_demos(episodes: usize) -> demos::Demos {
    let (shape, params) = pendulum_policy(-0.5);
    demos::record_gaussian(
        EnvId::PendulumV1,
        &shape,
        &params,
        episodes,
        1,
        false,
        "test".into(),
    )
    .unwrap()
}

/// A few short iterations of `algo` on Pendulum-v1 with its defaults.
fn tiny_adversarial(algo: Algo) -> TrainConfig {
    TrainConfig {
        algo,
        iterations: 3,
        batch_steps: 400,
        n_demos: 3,
        eval_episodes: 2,
        noise_paths: 1,
        policy: PolicyConfig {
            hidden: [16, 16],
            ..TrainConfig::for_env(EnvId::PendulumV1).policy
        },
        ..TrainConfig::for_env(EnvId::PendulumV1)
    }
}

/// GAIRL, MixGan and OptionGan train a Gaussian policy on a continuous task: a version-4
/// model with the Gaussian policy and the reward, evaluated sampled and with the mean
/// action, the same bits on one and two threads and when interrupted and resumed; the
/// written reward then trains a Gaussian policy in `train-on-reward`.
#[test]
fn adversarial_methods_train_gaussian_policies_and_resume_bit_exactly() {
    let d = pendulum_demos(4);
    for algo in [Algo::Gairl, Algo::Mixgan, Algo::Optiongan] {
        let c = tiny_adversarial(algo);
        let (a, b, r) = (
            tmp(&format!("{}-a", algo.name())),
            tmp(&format!("{}-b", algo.name())),
            tmp(&format!("{}-r", algo.name())),
        );
        let s = par::with_threads(1, || adversarial::run(&a, &c, &d, false)).unwrap();
        par::with_threads(2, || adversarial::run(&b, &c, &d, false)).unwrap();
        assert!(adversarial::run_until(&r, &c, &d, false, Some(2)).is_err());
        adversarial::run(&r, &c, &d, true).unwrap();
        let read = |p: &PathBuf, f: &str| std::fs::read(p.join(f)).unwrap();
        let bytes = read(&a, "model.gairl");
        assert!(
            bytes == read(&b, "model.gairl"),
            "{algo:?}: 1 and 2 threads differ"
        );
        assert!(
            bytes == read(&r, "model.gairl"),
            "{algo:?}: resumed differently"
        );
        let model = gairl_runtime::load(&bytes).unwrap();
        assert_eq!(model.header().version, gairl_runtime::VERSION_GAUSSIAN);
        let spec = model.to_spec();
        let g = spec.gaussian.expect("a Gaussian policy");
        let reward = spec.reward.expect("the reward");
        assert!(spec.policy.is_none());
        assert_eq!(reward.shape, c.reward_shape(EnvId::PendulumV1));
        assert_eq!(spec.meta.algorithm, algo.name());
        // The summary's evaluations are the written policy's, sampled and mean action.
        let again = eval::evaluate_gaussian(EnvId::PendulumV1, &g.shape, &g.weights, 2, 1, false);
        assert_eq!(again.unwrap(), s.eval);
        let mean = s
            .eval_mean_action
            .clone()
            .expect("a mean-action evaluation");
        assert!(mean.greedy && !s.eval.greedy && mean.returns != s.eval.returns);
        let summary: serde_json::Value = serde_json::from_slice(&read(&a, "summary.json")).unwrap();
        assert!(summary.get("eval_mean_action").is_some());
        for p in [b, r] {
            std::fs::remove_dir_all(p).unwrap();
        }
        if algo == Algo::Gairl {
            let on = tmp("on-reward");
            let rc = RewardTrainConfig {
                iterations: 2,
                batch_steps: 400,
                eval_episodes: 2,
                policy: c.policy,
                ..RewardTrainConfig::for_env(EnvId::PendulumV1)
            };
            let env = rc.validate().unwrap();
            let frozen = frozen::load_reward(&a.join("model.gairl"), env).unwrap();
            let s = frozen::run_in(&on, env, &rc, &frozen, false).unwrap();
            assert!(s.eval_mean_action.is_some());
            let m = gairl_runtime::load(&read(&on, "model.gairl"))
                .unwrap()
                .to_spec();
            assert!(m.gaussian.is_some() && m.reward.is_some());
            std::fs::remove_dir_all(on).unwrap();
        }
        std::fs::remove_dir_all(a).unwrap();
    }
}

/// The continuous tasks' adversarial defaults are their expert recipes' policy side.
#[test]
fn adversarial_defaults_on_continuous_tasks_follow_the_expert_recipes() {
    use gairl_trainer::rl::pg::BaselineKind;
    for env in [EnvId::PendulumV1, EnvId::MountainCarContinuousV0] {
        let (t, e) = (TrainConfig::for_env(env), ExpertConfig::for_env(env));
        t.validate().unwrap();
        assert_eq!(t.batch_steps, e.batch_steps, "{env:?}");
        assert_eq!(
            (t.policy.gamma, t.policy.gae_lambda, t.policy.init_log_std),
            (e.policy.gamma, e.policy.gae_lambda, e.policy.init_log_std)
        );
        assert_eq!(t.policy.baseline.for_adversarial(env), BaselineKind::Mlp);
        let r = RewardTrainConfig::for_env(env);
        assert_eq!((r.policy, r.batch_steps), (t.policy, t.batch_steps));
    }
    // The discrete tasks keep the one default they always had, but for Acrobot-v1's policy
    // side and budget, which are its expert's too (issue 12).
    for env in EnvId::DISCRETE {
        let t = TrainConfig::for_env(env);
        assert_eq!(t.env.id(), env);
        let mut want = TrainConfig::default();
        if env == EnvId::AcrobotV1 {
            let expert = ExpertConfig::for_env(env);
            (want.iterations, want.batch_steps) = (expert.iterations, expert.batch_steps);
            let e = expert.policy;
            want.policy.baseline = e.baseline;
            want.policy.gae_lambda = e.gae_lambda;
            want.policy.trpo.entropy_coef = e.trpo.entropy_coef;
            assert_eq!(want.policy.baseline, BaselineKind::Mlp);
        }
        assert_eq!(
            TrainConfig {
                env: EnvId::CartPoleV0.into(),
                ..t
            },
            want,
            "{env:?}"
        );
    }
    let f = TrainConfig::default();
    assert_eq!(
        f.reward_shape(EnvId::MountainCarContinuousV0).form,
        gairl_core::reward::RewardForm::DMinusOne
    );
    let bad = TrainConfig {
        obs_norm: true,
        ..TrainConfig::for_env(EnvId::PendulumV1)
    };
    assert!(bad.validate().unwrap_err().to_string().contains("obs_norm"));
}

/// Uniform noise paths on a continuous task act within the action bounds.
#[test]
fn uniform_noise_on_a_continuous_task_stays_within_the_bounds() {
    let streams = Streams::new(3);
    let paths = rollout::collect(
        EnvId::PendulumV1,
        Actor::Uniform,
        &streams,
        Purpose::Noise,
        0,
        BatchSize::Episodes(2),
    );
    for p in &paths {
        assert_eq!(p.len(), 200);
        assert_eq!(p.continuous.len(), 200);
        assert!(p.continuous.iter().all(|a| (-2.0..2.0).contains(a)));
    }
    let spread = paths[0].continuous.iter().filter(|a| **a > 0.0).count();
    assert!((50..150).contains(&spread), "{spread} of 200 positive");
}

/// `gairl train` on a continuous task writes a model `gairl eval` runs; demonstrations
/// of a discrete task for a continuous one, the reverse, and continuous actions of the
/// wrong size are one-line errors with nothing written.
#[test]
fn the_cli_trains_adversarially_on_a_continuous_task_and_refuses_mixed_up_demos() {
    let dir = tmp("cli-train");
    std::fs::create_dir_all(&dir).unwrap();
    let json = dir.join("pendulum.json");
    pendulum_demos(3).save(&json).unwrap();
    let p = |p: &PathBuf| p.to_str().unwrap().to_string();
    let run = dir.join("gairl");
    let (ok, out, err) = gairl(&[
        "train",
        "--env",
        "pendulum-v1",
        "--demos",
        &p(&json),
        "--n-demos",
        "2",
        "--iterations",
        "2",
        "--batch-steps",
        "400",
        "--out",
        &p(&run),
    ]);
    assert!(ok, "{err}");
    assert!(out.contains("(mean action)"), "{out}");
    let config = std::fs::read_to_string(run.join("config.toml")).unwrap();
    assert!(config.contains("gamma = 0.9\n"), "{config}");
    let (ok, out, err) = gairl(&[
        "eval",
        "--model",
        &p(&run.join("model.gairl")),
        "--episodes",
        "2",
    ]);
    assert!(ok && out.contains("pendulum-v1"), "{out}{err}");

    // Continuous demonstrations for a discrete task (MountainCar-v0 has the same
    // observations as MountainCarContinuous-v0).
    let mcc = dir.join("mcc.json");
    let d = demos::Demos {
        env: EnvId::MountainCarContinuousV0.into(),
        source: "test".into(),
        episodes: vec![demos::DemoEpisode {
            obs: vec![-0.5, 0.0, -0.49, 0.001],
            actions: vec![],
            continuous: vec![vec![0.5]],
            ret: -0.025,
            terminated: false,
        }],
    };
    d.save(&mcc).unwrap();
    let wrong = dir.join("wrong");
    let args = |demos: &PathBuf, env: &str| {
        vec![
            "train".to_string(),
            "--env".into(),
            env.into(),
            "--demos".into(),
            p(demos),
            "--n-demos".into(),
            "1".into(),
            "--out".into(),
            p(&wrong),
        ]
    };
    let call = |a: Vec<String>| gairl(&a.iter().map(String::as_str).collect::<Vec<_>>());
    let (ok, _, err) = call(args(&mcc, "mountaincar-v0"));
    assert!(
        !ok && err.contains("continuous actions of 1 values"),
        "{err}"
    );
    assert!(err.trim().lines().count() == 1, "{err}");
    assert!(!wrong.exists());
    // The reverse: MountainCar-v0's discrete demonstrations for the continuous task.
    let mc = dir.join("mc.json");
    let mut discrete = d.clone();
    discrete.env = EnvId::MountainCarV0.into();
    discrete.episodes[0].continuous.clear();
    discrete.episodes[0].actions = vec![2];
    discrete.episodes[0].ret = -1.0;
    discrete.save(&mc).unwrap();
    let (ok, _, err) = call(args(&mc, "mountaincar-continuous-v0"));
    assert!(!ok && err.contains("3 discrete actions"), "{err}");
    assert!(!wrong.exists());
    // Continuous actions of the wrong size for the task they name.
    let two = dir.join("two.json");
    let mut v: serde_json::Value = serde_json::from_slice(&std::fs::read(&mcc).unwrap()).unwrap();
    let acts = &mut v["episodes"][0]["continuous_actions"];
    assert_eq!(*acts, serde_json::json!([[0.5]]));
    *acts = serde_json::json!([[0.5, 0.5]]);
    std::fs::write(&two, v.to_string()).unwrap();
    let (ok, _, err) = call(args(&two, "mountaincar-continuous-v0"));
    assert!(!ok && err.contains("values"), "{err}");
    assert!(!wrong.exists());
    std::fs::remove_dir_all(dir).unwrap();
}
