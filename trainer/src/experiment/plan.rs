//! The experiments' settings and the runs each one plans.

use super::{BcJob, Job, JobKind};
use crate::adversarial::schedule::Schedule;
use crate::adversarial::{Algo, PolicyOptions, TrainConfig};
use crate::bc::BcConfig;
use crate::rl::expert::ExpertConfig;
use gairl_core::env::EnvId;
use serde::Serialize;

/// The experiments.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum Name {
    /// Table 1: expert, BC, GAIRL, MixGan, OptionGan on CartPole-v0 and MountainCar-v0.
    Table1,
    /// Figures 2-4: each method with windows of n = 1, 2, 4, 8 states.
    Frames,
    /// Figures 5-6: MixGan and OptionGan with importance weights 0, 0.1, 0.25, 0.5.
    Importance,
    /// Figure 7: learning curves on MountainCar.
    Mountaincar,
    /// Figure 8: each reward option's gate activation along each state dimension.
    Options,
    /// Fixed against adaptive schedule, with and without the mutual-information penalty.
    Schedule,
    /// Acrobot-v1 (issue 12): a TRPO expert per seed, GAIRL, MixGan and OptionGan from 20 of
    /// its demonstrations' states.
    Acrobot,
    /// Issue 18: Table 1's CartPole-v0 and MountainCar-v0 rewards and policies in changed
    /// dynamics (each task's variants), against TRPO on the variant's true reward. Not
    /// part of `all`.
    Transfer,
    /// Issue 13: Pendulum-v1 and MountainCarContinuous-v0, a TRPO expert per seed, BC,
    /// GAIRL, MixGan and OptionGan from 20 of its demonstrations, each with the CLI's
    /// recipe of its task. Not part of `all`.
    Continuous,
    /// Issue 18: Table 1's OptionGan runs against the same runs with policy options (one
    /// policy head per reward option, `separate` or `shared`), and the gate's heads over
    /// the state space. Not part of `all`.
    PolicyOptions,
    /// Every experiment, one after the other.
    All,
}

impl Name {
    /// Every experiment (not `All`), in the order `all` runs them.
    pub const EVERY: [Name; 7] = [
        Name::Table1,
        Name::Mountaincar,
        Name::Frames,
        Name::Importance,
        Name::Options,
        Name::Schedule,
        Name::Acrobot,
    ];

    /// Folder and command name.
    pub fn as_str(self) -> &'static str {
        match self {
            Name::Table1 => "table1",
            Name::Frames => "frames",
            Name::Importance => "importance",
            Name::Mountaincar => "mountaincar",
            Name::Options => "options",
            Name::Schedule => "schedule",
            Name::Acrobot => "acrobot",
            Name::Transfer => "transfer",
            Name::Continuous => "continuous",
            Name::PolicyOptions => "policy-options",
            Name::All => "all",
        }
    }

    /// Environments whose experts the experiment needs.
    pub fn envs(self) -> Vec<EnvId> {
        match self {
            Name::Table1 | Name::Transfer | Name::PolicyOptions => TABLE1_TASKS.to_vec(),
            Name::Mountaincar => vec![EnvId::MountainCarV0],
            Name::Acrobot => vec![EnvId::AcrobotV1],
            Name::Continuous => CONTINUOUS.to_vec(),
            Name::All => vec![EnvId::CartPoleV0, EnvId::MountainCarV0, EnvId::AcrobotV1],
            _ => vec![EnvId::CartPoleV0],
        }
    }

    /// The experts the experiment needs, in training order: one per environment (seed
    /// `--expert-seed`), except Acrobot's and the continuous tasks', which have one per
    /// run seed.
    pub fn experts(self, scale: &Scale) -> Vec<ExpertKey> {
        match self {
            Name::Acrobot | Name::Continuous => self
                .envs()
                .into_iter()
                .flat_map(|env| scale.seeds.iter().map(move |&s| ExpertKey::new(env, s)))
                .collect(),
            Name::All => {
                Name::EVERY
                    .iter()
                    .flat_map(|n| n.experts(scale))
                    .fold(Vec::new(), |mut keys, k| {
                        if !keys.contains(&k) {
                            keys.push(k);
                        }
                        keys
                    })
            }
            n => n.envs().into_iter().map(|e| scale.expert_key(e)).collect(),
        }
    }
}

/// Which expert a run learns from: its task and the expert's seed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ExpertKey {
    /// The task.
    pub env: EnvId,
    /// The expert's training seed.
    pub seed: u64,
}

impl ExpertKey {
    /// The expert of `env` trained with `seed`.
    pub fn new(env: EnvId, seed: u64) -> Self {
        ExpertKey { env, seed }
    }
}

/// Settings of the runs on one task.
#[derive(Debug, Clone, Serialize)]
pub struct TaskScale {
    /// TRPO iterations of the adversarial runs.
    pub iterations: u64,
    /// Steps per batch (whole episodes until at least this many).
    pub batch_steps: usize,
    /// Demonstrations per run.
    pub n_demos: usize,
    /// Evaluation episodes of the final policy.
    pub eval_episodes: usize,
    /// The expert's training.
    pub expert: ExpertConfig,
}

/// Every setting of every experiment at one scale.
#[derive(Debug, Clone, Serialize)]
pub struct Scale {
    /// `default`, `paper-scale` or `quick`.
    pub mode: &'static str,
    /// Run seeds.
    pub seeds: Vec<u64>,
    /// CartPole-v0 (Table 1, options).
    pub cartpole: TaskScale,
    /// MountainCar-v0 (Table 1, Figure 7).
    pub mountaincar: TaskScale,
    /// Acrobot-v1: its expert's settings are the recipe's, with the run's seed; each
    /// expert records exactly the `n_demos` demonstrations its runs learn from.
    pub acrobot: TaskScale,
    /// Pendulum-v1, as Acrobot-v1: the expert's recipe with the run's seed, and the
    /// adversarial runs' from `TrainConfig::for_env` ([`TaskScale::continuous`]).
    pub pendulum: TaskScale,
    /// MountainCarContinuous-v0, as Pendulum-v1.
    pub mountaincar_continuous: TaskScale,
    /// Iterations of the frames and importance curves.
    pub curve_iterations: u64,
    /// Demonstrations of the frames and importance runs (the paper's section 5.4: 20).
    pub curve_demos: usize,
    /// Iterations of the schedule comparison.
    pub schedule_iterations: u64,
    /// Weight of the mutual-information penalty in the schedule comparison.
    pub mi_weight: f64,
    /// Grid points per state dimension of the options mesh.
    pub mesh_points: usize,
    /// Demonstrations recorded from each expert.
    pub recorded_demos: usize,
    /// Behavioural-cloning gradient steps.
    pub bc_steps: usize,
}

impl Scale {
    /// The default: the paper's CartPole settings; MountainCar with 10000-step batches
    /// (50 rollouts of 200 steps instead of 200) and 100 iterations instead of 300, which
    /// fits Table 1 in well under an hour on two cores. With the MLP baseline that the
    /// adversarial runs use on MountainCar, GAIRL reached the expert's level by iteration
    /// 25 (seed 1); with the paper's linear baseline, 200 iterations were not enough.
    pub fn default_scale(seeds: u64, expert_seed: u64) -> Scale {
        let acrobot = TrainConfig::for_env(EnvId::AcrobotV1);
        Scale {
            mode: "default",
            seeds: (1..=seeds).collect(),
            cartpole: TaskScale {
                iterations: 30,
                batch_steps: 4000,
                n_demos: 10,
                eval_episodes: 20,
                expert: ExpertConfig {
                    seed: expert_seed,
                    ..ExpertConfig::for_env(EnvId::CartPoleV0)
                },
            },
            mountaincar: TaskScale {
                iterations: 100,
                batch_steps: 10_000,
                n_demos: 50,
                eval_episodes: 200,
                expert: ExpertConfig {
                    seed: expert_seed,
                    ..ExpertConfig::for_env(EnvId::MountainCarV0)
                },
            },
            // `gairl train --env acrobot-v1`'s budget, as the continuous tasks take theirs.
            acrobot: TaskScale {
                iterations: acrobot.iterations,
                batch_steps: acrobot.batch_steps,
                n_demos: 20,
                eval_episodes: 20,
                expert: ExpertConfig {
                    seed: expert_seed,
                    eval_episodes: 100,
                    ..ExpertConfig::for_env(EnvId::AcrobotV1)
                },
            },
            pendulum: TaskScale::continuous(EnvId::PendulumV1, expert_seed),
            mountaincar_continuous: TaskScale::continuous(
                EnvId::MountainCarContinuousV0,
                expert_seed,
            ),
            curve_iterations: 50,
            curve_demos: 20,
            schedule_iterations: 200,
            mi_weight: 0.5,
            mesh_points: 9,
            recorded_demos: 100,
            bc_steps: BcConfig::default().steps,
        }
    }

    /// The paper's MountainCar scale: 200 rollouts (40000 steps) per iteration, 300
    /// iterations.
    pub fn paper(seeds: u64, expert_seed: u64) -> Scale {
        let mut s = Scale::default_scale(seeds, expert_seed);
        s.mode = "paper-scale";
        s.mountaincar.iterations = 300;
        s.mountaincar.batch_steps = 40_000;
        s
    }

    /// Tiny settings: every experiment in about a minute (for tests).
    pub fn quick(seeds: u64, expert_seed: u64) -> Scale {
        let mut s = Scale::default_scale(seeds, expert_seed);
        s.mode = "quick";
        for t in [
            &mut s.cartpole,
            &mut s.mountaincar,
            &mut s.acrobot,
            &mut s.pendulum,
            &mut s.mountaincar_continuous,
        ] {
            t.iterations = 7;
            t.batch_steps = 1000;
            t.n_demos = 5;
            t.eval_episodes = 3;
            t.expert.iterations = 4;
            t.expert.batch_steps = 1000;
            t.expert.eval_episodes = 3;
        }
        s.curve_iterations = 7;
        s.curve_demos = 5;
        s.schedule_iterations = 12;
        s.mesh_points = 4;
        s.recorded_demos = 10;
        s.bc_steps = 100;
        s
    }

    /// The settings of one task.
    pub fn task(&self, env: EnvId) -> &TaskScale {
        match env {
            EnvId::MountainCarV0 => &self.mountaincar,
            EnvId::AcrobotV1 => &self.acrobot,
            EnvId::PendulumV1 => &self.pendulum,
            EnvId::MountainCarContinuousV0 => &self.mountaincar_continuous,
            EnvId::CartPoleV0 | EnvId::CartPoleV1 => &self.cartpole,
        }
    }

    /// The expert of `env` that the experiments share (seed `--expert-seed`).
    pub fn expert_key(&self, env: EnvId) -> ExpertKey {
        ExpertKey::new(env, self.task(env).expert.seed)
    }

    /// The configuration of expert `key`: its task's, with its seed.
    pub fn expert(&self, key: ExpertKey) -> ExpertConfig {
        ExpertConfig {
            seed: key.seed,
            ..self.task(key.env).expert.clone()
        }
    }

    /// The expert's folder name in `DIR/experts/` (the default and paper scales share
    /// their experts).
    pub fn expert_dir(&self, key: ExpertKey) -> String {
        let (env, seed) = (key.env.name(), key.seed);
        if self.mode == "quick" {
            format!("{env}-s{seed}-quick")
        } else {
            format!("{env}-s{seed}")
        }
    }

    /// Whether the experts of `env` are one per run seed, recording all their runs'
    /// demonstrations with that seed, as the CLI scripts did (`results/acrobot-v1/run.sh`,
    /// `results/issue13/continuous/run.sh`: `gairl demos --episodes 20 --seed S`).
    fn expert_per_seed(env: EnvId) -> bool {
        matches!(
            env,
            EnvId::AcrobotV1 | EnvId::PendulumV1 | EnvId::MountainCarContinuousV0
        )
    }

    /// Demonstrations recorded from an expert of `env`. Acrobot's and the continuous
    /// tasks' runs each learn from all of their own expert's.
    pub fn recorded(&self, env: EnvId) -> usize {
        if Self::expert_per_seed(env) {
            self.task(env).n_demos
        } else {
            self.recorded_demos
        }
    }

    /// Seed of the recording of expert `key`'s demonstrations: 1000 + its seed, except on
    /// Acrobot and the continuous tasks, where it is the expert's seed, as `gairl demos
    /// --seed S` records them in their scripts (so the experiment's runs are the CLI's).
    pub fn demo_seed(&self, key: ExpertKey) -> u64 {
        if Self::expert_per_seed(key.env) {
            key.seed
        } else {
            1000 + key.seed
        }
    }

    /// The adversarial runs' settings on `env` with the task's scale: the task's defaults
    /// ([`TrainConfig::recipe`]), the paper's importance weight 0.25 on its discrete tasks.
    pub fn irl(&self, env: EnvId, algo: Algo, seed: u64) -> TrainConfig {
        let t = self.task(env);
        let mut c = TrainConfig {
            algo,
            seed,
            iterations: t.iterations,
            batch_steps: t.batch_steps,
            n_demos: t.n_demos,
            eval_episodes: t.eval_episodes,
            ..TrainConfig::recipe(env, algo)
        };
        if !env.is_continuous() {
            c.loss.importance_weight = 0.25;
        }
        c
    }

    fn bc(&self, env: EnvId, seed: u64) -> BcJob {
        let t = self.task(env);
        BcJob {
            env: env.into(),
            n_demos: t.n_demos,
            eval_episodes: t.eval_episodes,
            bc: BcConfig {
                seed,
                steps: self.bc_steps,
                ..BcConfig::default()
            },
        }
    }
}

/// Short name of an environment in run names (the continuous tasks' as
/// `results/issue13/continuous/run.sh` names its runs).
fn short(env: EnvId) -> &'static str {
    match env {
        EnvId::MountainCarV0 => "mountaincar",
        EnvId::PendulumV1 => "pend",
        EnvId::MountainCarContinuousV0 => "mcc",
        EnvId::AcrobotV1 => "acrobot",
        EnvId::CartPoleV0 | EnvId::CartPoleV1 => "cartpole",
    }
}

/// The continuous tasks, in the order the experiment runs them.
pub const CONTINUOUS: [EnvId; 2] = [EnvId::PendulumV1, EnvId::MountainCarContinuousV0];

/// Demonstrations per continuous run (all of its expert's) and evaluation episodes, as
/// `results/issue13/continuous/run.sh` ran them.
const CONTINUOUS_DEMOS: usize = 20;
const CONTINUOUS_EVAL_EPISODES: usize = 100;

impl TaskScale {
    /// A continuous task at the CLI's scale: the adversarial runs' iterations and batches
    /// from [`TrainConfig::for_env`], the expert's [`ExpertConfig::for_env`] (with
    /// `seed`), 20 demonstrations and 100 evaluation episodes each.
    fn continuous(env: EnvId, seed: u64) -> TaskScale {
        let irl = TrainConfig::for_env(env);
        TaskScale {
            iterations: irl.iterations,
            batch_steps: irl.batch_steps,
            n_demos: CONTINUOUS_DEMOS,
            eval_episodes: CONTINUOUS_EVAL_EPISODES,
            expert: ExpertConfig {
                seed,
                eval_episodes: CONTINUOUS_EVAL_EPISODES,
                ..ExpertConfig::for_env(env)
            },
        }
    }
}

/// Table 1's tasks, in its order.
pub const TABLE1_TASKS: [EnvId; 2] = [EnvId::CartPoleV0, EnvId::MountainCarV0];

/// The three adversarial methods.
pub const ALGOS: [Algo; 3] = Algo::ALL;

/// Windows of the frames experiment.
pub const WINDOWS: [usize; 4] = [1, 2, 4, 8];

/// Importance weights of the importance experiment.
pub const IMPORTANCE: [f64; 4] = [0.0, 0.1, 0.25, 0.5];

/// Variants of the schedule experiment: (name, algorithm, adaptive, with MI penalty).
pub const SCHEDULES: [(&str, Algo, bool, bool); 8] = [
    ("gairl-fixed", Algo::Gairl, false, false),
    ("gairl-adaptive", Algo::Gairl, true, false),
    ("mixgan-fixed", Algo::Mixgan, false, false),
    ("mixgan-adaptive", Algo::Mixgan, true, false),
    ("mixgan-fixed-mi", Algo::Mixgan, false, true),
    ("mixgan-adaptive-mi", Algo::Mixgan, true, true),
    ("optiongan-fixed", Algo::Optiongan, false, false),
    ("optiongan-adaptive", Algo::Optiongan, true, false),
];

/// Group name of a table1 run.
pub fn table1_group(env: EnvId, method: &str) -> String {
    format!("{}/{method}", env.name())
}

/// Group name of a frames run.
pub fn frames_group(algo: Algo, n: usize) -> String {
    format!("{} n={n}", algo.name())
}

/// Group name of an importance run.
pub fn importance_group(algo: Algo, w: f64) -> String {
    format!("{} w={w}", algo.name())
}

/// Every run of experiment `name` at `scale`, in a fixed order.
pub fn jobs(name: Name, scale: &Scale) -> Vec<Job> {
    match name {
        Name::All => Name::EVERY.iter().flat_map(|&n| jobs(n, scale)).collect(),
        Name::Table1 => table1_jobs(scale),
        Name::Mountaincar => settings(&ALGOS, &[()], scale, |algo, (), seed| {
            let c = scale.irl(EnvId::MountainCarV0, algo, seed);
            irl(
                format!("{}-s{seed}", algo.name()),
                algo.name().into(),
                c,
                scale,
            )
        }),
        Name::Frames => settings(&ALGOS, &WINDOWS, scale, |algo, n, seed| {
            let mut c = scale.irl(EnvId::CartPoleV0, algo, seed);
            c.window = n;
            c.iterations = scale.curve_iterations;
            c.n_demos = scale.curve_demos;
            let name = format!("{}-n{n}-s{seed}", algo.name());
            irl(name, frames_group(algo, n), c, scale)
        }),
        Name::Importance => settings(&GATED, &IMPORTANCE, scale, |algo, w, seed| {
            let mut c = scale.irl(EnvId::CartPoleV0, algo, seed);
            c.window = 4;
            c.iterations = scale.curve_iterations;
            c.n_demos = scale.curve_demos;
            c.loss.importance_weight = w;
            let name = format!("{}-imp{w}-s{seed}", algo.name());
            irl(name, importance_group(algo, w), c, scale)
        }),
        Name::Options => settings(&GATED, &[()], scale, |algo, (), seed| {
            let mut c = scale.irl(EnvId::CartPoleV0, algo, seed);
            c.window = 1;
            irl(
                format!("{}-n1-s{seed}", algo.name()),
                algo.name().into(),
                c,
                scale,
            )
        }),
        Name::Schedule => settings(&[()], &SCHEDULES, scale, |(), variant, seed| {
            let (name, algo, adaptive, mi) = variant;
            let mut c = scale.irl(EnvId::CartPoleV0, algo, seed);
            c.iterations = scale.schedule_iterations;
            if adaptive {
                c.schedule = Schedule::adaptive();
            }
            if mi {
                c.loss.mi_weight = scale.mi_weight;
            }
            irl(format!("{name}-s{seed}"), name.into(), c, scale)
        }),
        Name::Acrobot => acrobot_jobs(scale),
        Name::Continuous => task_jobs(&CONTINUOUS, scale, ExpertKey::new),
        // The source runs: Table 1's (the variant runs are the experiment's own).
        Name::Transfer => table1_jobs(scale),
        Name::PolicyOptions => policy_options_jobs(scale),
    }
}

/// The policy-options layouts the experiment compares with Table 1's OptionGan (none).
pub const POLICY_OPTIONS: [PolicyOptions; 2] = [PolicyOptions::Separate, PolicyOptions::Shared];

/// The method name of an OptionGan run with policy options `layout` (none: Table 1's).
pub fn optiongan_method(layout: Option<PolicyOptions>) -> String {
    match layout {
        None => Algo::Optiongan.name().into(),
        Some(l) => format!("{}-{}", Algo::Optiongan.name(), l.name()),
    }
}

/// Policy options: per task (MountainCar-v0 first, the long runs and the map's task) and
/// seed, Table 1's OptionGan run (the same job, so a finished Table 1 run is reused), then
/// the same settings with each of [`POLICY_OPTIONS`]: same seed, same demonstrations, only
/// the policy differs.
fn policy_options_jobs(scale: &Scale) -> Vec<Job> {
    let mut out = Vec::new();
    for env in [EnvId::MountainCarV0, EnvId::CartPoleV0] {
        for &seed in &scale.seeds {
            let plain = scale.irl(env, Algo::Optiongan, seed);
            let layouts = std::iter::once(None).chain(POLICY_OPTIONS.map(Some));
            for layout in layouts {
                let method = optiongan_method(layout);
                let c = TrainConfig {
                    policy_options: layout,
                    ..plain.clone()
                };
                let name = format!("{}-{method}-s{seed}", short(env));
                out.push(irl(name, table1_group(env, &method), c, scale));
            }
        }
    }
    out
}

/// The methods with a reward gate (MixGan and OptionGan).
const GATED: [Algo; 2] = [Algo::Mixgan, Algo::Optiongan];

/// One run per method, setting value and seed (in that nesting order), made by `job`.
fn settings<A: Copy, V: Copy>(
    methods: &[A],
    values: &[V],
    scale: &Scale,
    job: impl Fn(A, V, u64) -> Job,
) -> Vec<Job> {
    let mut out = Vec::new();
    for &a in methods {
        for &v in values {
            for &seed in &scale.seeds {
                out.push(job(a, v, seed));
            }
        }
    }
    out
}

/// An adversarial run learning from the shared expert of its task.
fn irl(name: String, group: String, c: TrainConfig, scale: &Scale) -> Job {
    let expert = scale.expert_key(c.env.id());
    irl_from(name, group, c, expert)
}

/// An adversarial run learning from the demonstrations of `expert`.
fn irl_from(name: String, group: String, c: TrainConfig, expert: ExpertKey) -> Job {
    Job {
        name,
        group,
        seed: c.seed,
        expert,
        kind: JobKind::Irl(c),
    }
}

/// Acrobot: per seed (the seed of its expert too), each adversarial method. Seed by seed,
/// so that an interrupted sweep has whole seeds finished.
fn acrobot_jobs(scale: &Scale) -> Vec<Job> {
    let env = EnvId::AcrobotV1;
    let mut out = Vec::new();
    for &seed in &scale.seeds {
        for algo in ALGOS {
            let c = scale.irl(env, algo, seed);
            let name = format!("{}-s{seed}", algo.name());
            out.push(irl_from(
                name,
                algo.name().into(),
                c,
                ExpertKey::new(env, seed),
            ));
        }
    }
    out
}

/// Table 1: per task and seed, BC then each adversarial method, from the task's shared
/// expert.
fn table1_jobs(scale: &Scale) -> Vec<Job> {
    task_jobs(&TABLE1_TASKS, scale, |env, _| scale.expert_key(env))
}

/// Per task and seed, BC then each adversarial method, all from the expert
/// `expert(task, seed)`.
fn task_jobs(envs: &[EnvId], scale: &Scale, expert: impl Fn(EnvId, u64) -> ExpertKey) -> Vec<Job> {
    let mut out = Vec::new();
    for &env in envs {
        for &seed in &scale.seeds {
            out.push(Job {
                name: format!("{}-bc-s{seed}", short(env)),
                group: table1_group(env, "bc"),
                seed,
                expert: expert(env, seed),
                kind: JobKind::Bc(scale.bc(env, seed)),
            });
            for algo in ALGOS {
                out.push(irl_from(
                    format!("{}-{}-s{seed}", short(env), algo.name()),
                    table1_group(env, algo.name()),
                    scale.irl(env, algo, seed),
                    expert(env, seed),
                ));
            }
        }
    }
    out
}
