//! `gairl experiment transfer` (issue 18): does a learned reward transfer to changed
//! dynamics better than a policy does, and does decomposition (MixGan, OptionGan) transfer
//! better than one discriminator (GAIRL)?
//!
//! It covers both of Table 1's tasks ([`TASKS`]: CartPole-v0, variants `long-pole` and
//! `heavy-cart`; MountainCar-v0, variant `weak-engine`). The source runs are Table 1's
//! runs of each task (BC, GAIRL, MixGan, OptionGan per seed, from the task's one expert's
//! demonstrations, with Table 1's settings; reused from `DIR/table1/` when finished
//! there). Then, in each variant of a task ([`gairl_core::env::variant`]) and for each
//! seed, the true return of
//! - (a) `trpo`: TRPO on the variant's true reward with the policies' budget,
//! - (a') `expert-recipe`: TRPO on the variant's true reward with the task's expert recipe
//!   (the ceiling),
//! - (b) `<algo>-reward`: a fresh TRPO policy on each source run's reward, frozen
//!   ([`crate::adversarial::frozen`]),
//! - (c) `<algo>-policy`: each source run's policy, unchanged in the variant,
//! - (d) `bc-policy`: the BC policy, unchanged (greedy, its Table-1 protocol).
//!
//! (a) and (b) in a variant train with its task's GAIRL source run's policy settings,
//! budget and seed (the policy side of Table 1: on CartPole 30 iterations of 4000 steps,
//! on MountainCar 100 of 10000 at the default scale), (a) keeping its last iterate as (b)
//! must. So (a) against (b) compares rewards at one budget; but on MountainCar that budget
//! and those settings do not solve even the original task from the true reward. (a') is
//! the ceiling: the task's expert recipe at the experiment's scale (its iterations, batch,
//! policy, entropy bonus and keep rule; on MountainCar 200 iterations of 10000 steps,
//! entropy 0.01, the best batch's iterate), with the run's seed, in the variant. Every
//! evaluation uses the source runs' episode count and the run's seed; (c) and (d) are
//! computed when the report is written (deterministic, a few seconds).
//!
//! (a) and (a') train as their task's expert does: on MountainCar with the expert
//! recipe's potential-based energy shaping ([`Shaping::Energy`]; evaluation and the logged
//! returns are the true reward's), since -1 per step gives no signal before the flag; on
//! CartPole with none. Nothing else differs between the tasks.

use super::plan::{
    ALGOS, Name, POLICY_OPTIONS, Scale, TABLE1_TASKS, optiongan_method, table1_group,
};
use super::report::Written;
use super::report::curves::display_name;
use super::report::stats::{curve_of, pm};
use super::{JobKind, RunResult};
use crate::adversarial::TrainLogRow;
use crate::adversarial::frozen::{self, RewardTrainConfig, RewardTrainSummary};
use crate::data::eval::{self, EvalResult};
use crate::env_source::EnvSource;
use crate::formats::{fsio, plot};
use crate::rl::expert::{self, ExpertConfig, ExpertLogRow, ExpertSummary, Keep, Shaping};
use crate::rl::pg::BaselineKind;
use crate::run;
use crate::variants;
use anyhow::{Context, Result, bail};
use gairl_core::env::{EnvId, variant};
use rayon::prelude::*;
use std::fmt::Write as _;
use std::path::Path;

/// The tasks whose variants the experiment runs on: Table 1's, in its order (its source
/// runs are Table 1's runs of these tasks).
pub const TASKS: [EnvId; 2] = TABLE1_TASKS;

/// The variants of `task`, in [`variant::ALL`] order.
pub fn variant_names(task: EnvId) -> Vec<&'static str> {
    variant::ALL
        .iter()
        .filter(|v| v.base == task)
        .map(|v| v.name)
        .collect()
}

/// Every `(task, variant name)` of the experiment: [`TASKS`] in order, each task's
/// variants in [`variant::ALL`] order.
pub fn task_variants() -> Vec<(EnvId, &'static str)> {
    TASKS
        .iter()
        .flat_map(|&task| variant_names(task).into_iter().map(move |v| (task, v)))
        .collect()
}

/// Whose rewards and policies an experiment transfers, and whether with the baselines.
#[derive(Debug, Clone, PartialEq)]
pub struct Sources {
    /// The source runs' methods (the method part of their Table 1 group: `gairl`, ...,
    /// `optiongan-shared`), in row order. The first one's run of a seed gives (a) and (b)
    /// their settings.
    methods: Vec<String>,
    /// Whether (a) and (a') train and (d) BC is shown: the transfer experiment's
    /// baselines (the policy-options experiment refers to its table for them).
    baselines: bool,
}

impl Sources {
    /// The experiments with runs in the variants: `transfer` (Table 1's methods, with
    /// the baselines) and `policy-options` (OptionGan without and with policy options).
    pub fn of(name: Name) -> Option<Sources> {
        match name {
            Name::Transfer => Some(Sources {
                methods: ALGOS.iter().map(|a| a.name().to_string()).collect(),
                baselines: true,
            }),
            Name::PolicyOptions => Some(Sources {
                methods: std::iter::once(None)
                    .chain(POLICY_OPTIONS.map(Some))
                    .map(optiongan_method)
                    .collect(),
                baselines: false,
            }),
            _ => None,
        }
    }

    /// The runs trained in each variant per seed, in training and row order.
    fn trained(&self) -> Vec<Trained> {
        let mut v = Vec::new();
        if self.baselines {
            v.extend([Trained::TruePolicyBudget, Trained::ExpertRecipe]);
        }
        v.extend(self.methods.iter().cloned().map(Trained::Reward));
        v
    }

    /// The method whose runs give (a) and (b) their settings.
    fn settings_method(&self) -> &str {
        &self.methods[0]
    }
}

/// One trained run in a variant: TRPO on the true reward (with the policies' budget or
/// the expert recipe) or on a frozen reward.
#[derive(Debug, Clone, PartialEq)]
enum Trained {
    /// (a): the policies' settings and budget.
    TruePolicyBudget,
    /// (a'): the task's expert recipe.
    ExpertRecipe,
    /// (b): the frozen reward of a source run of this method.
    Reward(String),
}

impl Trained {
    fn dir_name(&self, seed: u64) -> String {
        match self {
            Trained::TruePolicyBudget => format!("trpo-s{seed}"),
            Trained::ExpertRecipe => format!("expert-recipe-s{seed}"),
            Trained::Reward(m) => format!("{m}-reward-s{seed}"),
        }
    }

    /// Its row label in the report.
    fn label(&self) -> String {
        match self {
            Trained::TruePolicyBudget => "(a) TRPO, true reward, the policies' budget".into(),
            Trained::ExpertRecipe => "(a') TRPO, true reward, the expert recipe".into(),
            Trained::Reward(m) => format!("(b) {} reward", display_name(m)),
        }
    }

    /// Whether it trains on the true reward (a dashed curve).
    fn on_true_reward(&self) -> bool {
        !matches!(self, Trained::Reward(_))
    }
}

/// The source run on `task` of `method` (`bc` or an algorithm) with `seed` among
/// `results`: the Table 1 run of that group and seed.
fn source<'a>(
    results: &'a [RunResult],
    task: EnvId,
    method: &str,
    seed: u64,
) -> Result<&'a RunResult> {
    let group = table1_group(task, method);
    results
        .iter()
        .find(|r| r.job.seed == seed && r.job.env() == task && r.job.group == group)
        .ok_or_else(|| anyhow::anyhow!("no source run {group} with seed {seed}"))
}

fn irl_config(r: &RunResult) -> Result<&crate::adversarial::TrainConfig> {
    match &r.job.kind {
        JobKind::Irl(c) => Ok(c),
        JobKind::Bc(_) => bail!("{}: not an adversarial run", r.job.name),
    }
}

/// The settings of (a) and (b) in variant `name` of `task`, from the task's source run of
/// the seed of the first of `sources` (the transfer experiment's GAIRL run).
fn settings(
    results: &[RunResult],
    sources: &Sources,
    task: EnvId,
    name: &str,
    seed: u64,
) -> Result<RewardTrainConfig> {
    let c = irl_config(source(results, task, sources.settings_method(), seed)?)?;
    Ok(RewardTrainConfig {
        env: task.into(),
        variant: Some(name.into()),
        seed,
        iterations: c.iterations,
        batch_steps: c.batch_steps,
        policy: c.policy,
        eval_episodes: c.eval_episodes,
    })
}

/// The settings of (a) in the variant `env` whose (b) settings are `c`: the same policy
/// settings, budget and seed, the last iterate kept, the task expert's shaping.
fn policy_budget_settings(env: EnvSource, c: &RewardTrainConfig) -> ExpertConfig {
    ExpertConfig {
        env: c.env.clone(),
        seed: c.seed,
        iterations: c.iterations,
        batch_steps: c.batch_steps,
        policy: c.policy_for(env),
        shaping: ceiling_shaping(c.env.id()),
        eval_episodes: c.eval_episodes,
        keep: Keep::Last,
        target: None,
        obs_norm: false,
    }
}

/// The settings of (a') in a variant of `task`, whose (a) and (b) settings are `c`: the
/// task's expert recipe at `scale` (scaled as the experts are) with the variant's run
/// seed and evaluation episodes, and the recipe's shaping on its base task made explicit
/// (a variant source alone would get none).
fn recipe_settings(scale: &Scale, task: EnvId, c: &RewardTrainConfig) -> ExpertConfig {
    let recipe = &scale.task(task).expert;
    ExpertConfig {
        env: c.env.clone(),
        seed: c.seed,
        eval_episodes: c.eval_episodes,
        shaping: task_shaping(recipe, task),
        ..recipe.clone()
    }
}

/// The runs of (a), (a') and (b) that follow the source runs, in training order: per
/// task, variant, seed and run, its folder `<variant env>/<run>-s<seed>` in the
/// experiment's folder and its seed (what `--plan` lists after the source runs).
pub fn variant_runs(scale: &Scale, sources: &Sources) -> Result<Vec<(String, u64)>> {
    let mut runs = Vec::new();
    for (task, name) in task_variants() {
        let env = variants::source(task, name)?;
        for &seed in &scale.seeds {
            for t in sources.trained() {
                runs.push((format!("{}/{}", env.name(), t.dir_name(seed)), seed));
            }
        }
    }
    Ok(runs)
}

/// Trains every missing run of (a), (a') and (b) into `exp_dir/<variant env>/`, several
/// at a time on the current pool (each is seeded by its own settings and writes only its
/// own folder, so neither the pool nor the order changes a bit): a folder with a
/// `summary.json` is done; an unfinished one is started again (variant runs start fresh,
/// as user-environment runs do). Returns the runs trained.
pub fn run_variants(
    exp_dir: &Path,
    scale: &Scale,
    results: &[RunResult],
    sources: &Sources,
) -> Result<usize> {
    let mut todo = Vec::new();
    for (task, name) in task_variants() {
        let env = variants::source(task, name)?;
        for &seed in &scale.seeds {
            for t in sources.trained() {
                let dir = exp_dir.join(env.name()).join(t.dir_name(seed));
                if !dir.join(run::SUMMARY).exists() {
                    let c = settings(results, sources, task, name, seed)?;
                    todo.push((env, c, t, dir));
                }
            }
        }
    }
    let pb = crate::run::progress(todo.len() as u64, "transfer runs");
    let failures: Vec<String> = todo
        .par_iter()
        .with_max_len(1)
        .filter_map(|(env, c, t, dir)| {
            if crate::run::interrupted() {
                return None;
            }
            let r = train_fresh(dir, *env, c, t, scale, results);
            pb.inc(1);
            match r {
                Ok(ev) => {
                    pb.suspend(|| {
                        eprintln!("{}: return {:.1} +/- {:.1}", dir.display(), ev.mean, ev.std)
                    });
                    None
                }
                Err(e) => Some(format!("{}: {}", dir.display(), crate::cli::one_line(&e))),
            }
        })
        .collect();
    pb.finish_and_clear();
    if !failures.is_empty() {
        bail!(
            "{} transfer run(s) failed: {}",
            failures.len(),
            failures.join("; ")
        );
    }
    if crate::run::interrupted() {
        bail!("interrupted; run the same command again to continue");
    }
    Ok(todo.len())
}

/// [`train_one`] into a fresh `dir` (what an interrupted run left is removed first).
fn train_fresh(
    dir: &Path,
    env: EnvSource,
    c: &RewardTrainConfig,
    t: &Trained,
    scale: &Scale,
    results: &[RunResult],
) -> Result<EvalResult> {
    if dir.exists() {
        std::fs::remove_dir_all(dir)
            .with_context(|| format!("{}: cannot remove", dir.display()))?;
    }
    train_one(dir, env, c, t, scale, results)
}

/// The ceiling's training-time shaping: its base task's expert recipe's (MountainCar's
/// energy potential; none on CartPole, where `None` keeps the files as they were). It is
/// potential-based, so the true reward's optimal policies are unchanged, and without it
/// MountainCar's -1 per step gives TRPO no signal before an episode reaches the flag. The
/// variants keep gravity, so the potential is the same quantity there; a variant source
/// alone would get none (it is a user environment to the expert).
fn ceiling_shaping(task: EnvId) -> Option<Shaping> {
    task_shaping(&ExpertConfig::for_env(task), task)
}

/// The shaping `recipe` trains with on `task` (`None` when it has none).
fn task_shaping(recipe: &ExpertConfig, task: EnvId) -> Option<Shaping> {
    match recipe.effective_shaping(task.into()) {
        Shaping::None => None,
        s => Some(s),
    }
}

fn train_one(
    dir: &Path,
    env: EnvSource,
    c: &RewardTrainConfig,
    t: &Trained,
    scale: &Scale,
    results: &[RunResult],
) -> Result<EvalResult> {
    match t {
        Trained::TruePolicyBudget => {
            let e = policy_budget_settings(env, c);
            Ok(expert::run_in(dir, env, &e, false, None)?.eval)
        }
        Trained::ExpertRecipe => {
            let e = recipe_settings(scale, c.env.id(), c);
            Ok(expert::run_in(dir, env, &e, false, None)?.eval)
        }
        Trained::Reward(method) => {
            let src = source(results, c.env.id(), method, c.seed)?;
            let reward = frozen::load_reward(&src.dir.join("model.gairl"), env)?;
            Ok(frozen::run_in(dir, env, c, &reward, false)?.eval)
        }
    }
}

/// One cell of the table: per-seed evaluations of one method in one environment.
struct Cell {
    method: String,
    evals: Vec<(u64, EvalResult)>,
    /// Per-seed `(iteration, batch mean true return)` logs (trained methods only).
    logs: Vec<Vec<(u64, f64)>>,
    /// Whether it trained on the true reward (its curve is dashed).
    on_true_reward: bool,
}

impl Cell {
    fn means(&self) -> Vec<f64> {
        self.evals.iter().map(|(_, e)| e.mean).collect()
    }

    fn text(&self) -> String {
        let v = self.means();
        let (m, s, _, _) = eval::stats(&v);
        let each: Vec<String> = v.iter().map(|x| format!("{x:.1}")).collect();
        format!("{} ({})", pm(m, s), each.join(", "))
    }
}

/// The cells of one variant `env` of `task`: (a), (a'), (b) per algorithm, (c) per
/// algorithm, (d).
fn variant_cells(
    exp_dir: &Path,
    task: EnvId,
    env: EnvSource,
    scale: &Scale,
    (results, sources): (&[RunResult], &Sources),
) -> Result<Vec<Cell>> {
    let mut cells = Vec::new();
    for t in sources.trained() {
        let mut cell = Cell {
            method: t.label(),
            evals: Vec::new(),
            logs: Vec::new(),
            on_true_reward: t.on_true_reward(),
        };
        for &seed in &scale.seeds {
            let dir = exp_dir.join(env.name()).join(t.dir_name(seed));
            let (ev, log) = read_trained(&dir, &t)?;
            cell.evals.push((seed, ev));
            cell.logs.push(log);
        }
        cells.push(cell);
    }
    let mut unchanged = |label: String, method: &str, greedy: bool| -> Result<()> {
        let mut cell = Cell {
            method: label,
            evals: Vec::new(),
            logs: Vec::new(),
            on_true_reward: false,
        };
        for &seed in &scale.seeds {
            let src = source(results, task, method, seed)?;
            let file = if method == "bc" {
                "policy.gairl"
            } else {
                "model.gairl"
            };
            let path = src.dir.join(file);
            let p = variants::load_transfer(&path, env)?;
            let episodes = src.eval.returns.len().max(1);
            let ev = p
                .evaluate(env, episodes, seed, greedy)
                .with_context(|| path.display().to_string())?;
            cell.evals.push((seed, ev));
        }
        cells.push(cell);
        Ok(())
    };
    for m in &sources.methods {
        unchanged(
            format!("(c) {} policy, unchanged", display_name(m)),
            m,
            false,
        )?;
    }
    if sources.baselines {
        unchanged("(d) BC policy, unchanged".into(), "bc", true)?;
    }
    Ok(cells)
}

fn read_trained(dir: &Path, t: &Trained) -> Result<(EvalResult, Vec<(u64, f64)>)> {
    let text = std::fs::read_to_string(dir.join("log.jsonl"))
        .with_context(|| format!("{}: not finished (no log.jsonl)", dir.display()))?;
    let lines = text.lines().filter(|l| !l.trim().is_empty());
    Ok(match t {
        Trained::TruePolicyBudget | Trained::ExpertRecipe => {
            let s: ExpertSummary = fsio::read_json(&dir.join(run::SUMMARY))?;
            let log = lines
                .map(|l| {
                    serde_json::from_str::<ExpertLogRow>(l).map(|r| (r.iteration, r.return_mean))
                })
                .collect::<Result<_, _>>()?;
            (s.eval, log)
        }
        Trained::Reward(_) => {
            let s: RewardTrainSummary = fsio::read_json(&dir.join(run::SUMMARY))?;
            let log = lines
                .map(|l| {
                    serde_json::from_str::<TrainLogRow>(l).map(|r| (r.iteration, r.return_mean))
                })
                .collect::<Result<_, _>>()?;
            (s.eval, log)
        }
    })
}

/// The source runs' own evaluations in the original `task`, as a reference row.
fn original_cells(
    task: EnvId,
    scale: &Scale,
    (results, sources): (&[RunResult], &Sources),
) -> Result<Vec<Cell>> {
    let mut cells = Vec::new();
    let bc = sources.baselines.then_some("bc");
    for method in sources.methods.iter().map(String::as_str).chain(bc) {
        let label = match method {
            "bc" => "BC (original task)".to_string(),
            m => format!("{} (original task)", display_name(m)),
        };
        let mut cell = Cell {
            method: label,
            evals: Vec::new(),
            logs: Vec::new(),
            on_true_reward: false,
        };
        for &seed in &scale.seeds {
            cell.evals
                .push((seed, source(results, task, method, seed)?.eval.clone()));
        }
        cells.push(cell);
    }
    Ok(cells)
}

/// Writes `transfer.md`, `transfer.csv` and `transfer-curves.svg` of `sources`' runs
/// (the transfer experiment's, or the policy-options experiment's in its own folder): one
/// section per task in [`TASKS`] order, one curve panel per variant.
pub fn write(
    out: &mut Written<'_>,
    exp_dir: &Path,
    scale: &Scale,
    (results, sources): (&[RunResult], &Sources),
) -> Result<()> {
    let mut md = intro(scale, sources);
    let mut csv = String::from("env,method,seed,mean,std,episodes\n");
    let mut panels = Vec::new();
    for task in TASKS {
        let mut sections = vec![(
            task.name(),
            " (original task)",
            original_cells(task, scale, (results, sources))?,
        )];
        for name in variant_names(task) {
            let env = variants::source(task, name)?;
            let cells = variant_cells(exp_dir, task, env, scale, (results, sources))?;
            panels.push(curve_panel(env.name(), &cells));
            sections.push((env.name(), "", cells));
        }
        let _ = writeln!(md, "## {}\n", task.name());
        if let (Some(&seed), Some(name)) = (scale.seeds.first(), variant_names(task).first()) {
            let c = settings(results, sources, task, name, seed)?;
            let a = policy_budget_settings(variants::source(task, name)?, &c);
            let recipe = sources.baselines.then(|| recipe_settings(scale, task, &c));
            let _ = writeln!(md, "{}\n", budgets(&a, recipe.as_ref()));
        }
        for (env, note, cells) in &sections {
            write_section(&mut md, &mut csv, env, note, cells);
        }
    }
    out.text("transfer.md", &md)?;
    out.text("transfer.csv", &csv)?;
    let title = if sources.baselines {
        "Transfer: TRPO in each variant on the true reward (dashed: the policies' budget, the expert recipe) and on each frozen learned reward"
    } else {
        "Transfer: TRPO in each variant on each frozen learned reward (lines: the source policies, unchanged)"
    };
    let fig = plot::Figure {
        title: title.into(),
        panels,
        columns: 2,
    };
    out.figure("transfer-curves.svg", &fig)
}

/// The report's title and protocol paragraph.
fn intro(scale: &Scale, sources: &Sources) -> String {
    let tasks: Vec<&str> = TASKS.iter().map(|t| t.name()).collect();
    if sources.baselines {
        return format!(
            "# Transfer to changed dynamics (issue 18)\n\nRewards and policies learned on each of Table 1's tasks ({}; Table 1's settings, seeds {:?}), then run in each variant of that task. Per cell: mean ± std across seeds of the per-seed mean true return (per-seed means in brackets); sampled actions except BC (greedy). (a) and (b) train with the policies' settings and budget (each task's GAIRL source runs'), (a') with the task's expert recipe; each task's budgets are under its heading.\n\n",
            tasks.join(", "),
            scale.seeds
        );
    }
    format!(
        "# Policy options in changed dynamics (issue 18)\n\nThe transfer experiment's protocol (`gairl experiment transfer`, whose report has the ceiling (a), (a') and BC) on this experiment's runs: OptionGan with Table 1's settings and the same runs with policy options, on {} (seeds {:?}), then run in each variant of that task. (b): a fresh TRPO policy on each run's frozen reward, with the policies' settings and budget (each task's OptionGan runs'; these are the transfer experiment's settings, so OptionGan's rows are its rows); (c): each run's policy unchanged, an options policy with its heads picked by its own reward's gate. Per cell: mean ± std across seeds of the per-seed mean true return (per-seed means in brackets); sampled actions.\n\n",
        tasks.join(", "),
        scale.seeds
    )
}

/// The budgets line of a task: (a)'s settings `a` (whose budget (b) shares) and (a')'s
/// `recipe` (none: only (b) trains).
fn budgets(a: &ExpertConfig, recipe: Option<&ExpertConfig>) -> String {
    let run = |e: &ExpertConfig| {
        let keep = match e.keep {
            Keep::Last => "the last iterate kept",
            Keep::BestBatch => "the best batch's iterate kept",
        };
        format!(
            "{} iterations of {} steps = {} steps, {} baseline, entropy bonus {}, {keep}",
            e.iterations,
            e.batch_steps,
            e.iterations.saturating_mul(e.batch_steps as u64),
            baseline_name(e.policy.baseline),
            e.policy.trpo.entropy_coef,
        )
    };
    let lead =
        "Budgets in environment steps per run (a batch is whole episodes until at least its size):";
    match recipe {
        Some(recipe) => format!(
            "{lead} (a) and (b) {}; (a') {}; (c) and (d) train nothing in the variant.",
            run(a),
            run(recipe)
        ),
        None => format!("{lead} (b) {}; (c) trains nothing in the variant.", run(a)),
    }
}

/// A baseline's name in the report: `auto` left unresolved is the linear baseline (only
/// the MLP setting fits a value network; adversarial runs resolve `auto` before).
fn baseline_name(b: BaselineKind) -> &'static str {
    match b {
        BaselineKind::Mlp => "MLP",
        BaselineKind::Linear | BaselineKind::Auto => "linear",
    }
}

/// One environment's table in `md` (headed by its name and `note`) and its rows in `csv`.
fn write_section(md: &mut String, csv: &mut String, env: &str, note: &str, cells: &[Cell]) {
    let _ = writeln!(md, "### {env}{note}\n\n| Method | Return |\n|---|---|");
    for c in cells {
        let _ = writeln!(md, "| {} | {} |", c.method, c.text());
        for (seed, e) in &c.evals {
            let _ = writeln!(
                csv,
                "{env},{},{seed},{},{},{}",
                csv_field(&c.method),
                e.mean,
                e.std,
                e.returns.len()
            );
        }
    }
    md.push('\n');
}

/// `text` as one CSV field: quoted (quotes doubled) when it holds a comma or a quote, as
/// the row labels do.
fn csv_field(text: &str) -> String {
    if text.contains([',', '"']) {
        format!("\"{}\"", text.replace('"', "\"\""))
    } else {
        text.to_string()
    }
}

/// One variant's learning curves: (a), (a') and (b), mean over seeds, band lowest to
/// highest; the unchanged policies' mean returns as lines.
fn curve_panel(env: &str, cells: &[Cell]) -> plot::Panel {
    let series = cells
        .iter()
        .filter(|c| !c.logs.is_empty())
        .map(|c| {
            let curve = curve_of(&c.logs);
            plot::Series {
                name: c.method.clone(),
                x: curve.x,
                y: curve.mean,
                band: Some((curve.min, curve.max)),
                dashed: c.on_true_reward,
            }
        })
        .collect();
    let hlines = cells
        .iter()
        .filter(|c| c.logs.is_empty())
        .map(|c| (c.method.clone(), eval::stats(&c.means()).0))
        .collect();
    plot::Panel {
        title: env.into(),
        x_label: "iteration".into(),
        y_label: "true return (batch mean)".into(),
        series,
        hlines,
        y_range: None,
    }
}
