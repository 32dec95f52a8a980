//! `gairl experiment NAME --out DIR`: the paper's experiments, end to end and resumable.
//!
//! Each experiment
//! 1. trains (or reuses) one TRPO expert per environment it needs (`acrobot`,
//!    `continuous`: one per seed), in `DIR/experts/<env>-s<seed>/`, and records demonstrations from it
//!    (`demos.json`, sampled actions);
//! 2. plans its runs (behavioural cloning and GAIRL/MixGan/OptionGan runs, one per setting
//!    and seed) and lists them with their full configuration and seed in
//!    `DIR/<experiment>/runs.json`;
//! 3. runs every run that is not finished, each in `DIR/<experiment>/<run>/`, with a progress
//!    bar over all runs: a run folder with a `summary.json` (and the same configuration) is
//!    done and skipped; one with a `checkpoint.json` only was interrupted and is resumed
//!    bit for bit; a finished run with exactly the same configuration in another
//!    experiment's folder is reused instead of run again (training is deterministic);
//! 4. aggregates: CSV data, SVG figures (mean line, spread band across seeds, expert level)
//!    and a Markdown table, in `DIR/<experiment>/`, plus `meta.json` (command, wall time).
//!
//! Settings come in three scales ([`Scale`]): the default (the paper's CartPole settings,
//! MountainCar reduced to fit in well under an hour on two cores), `--paper-scale` (the
//! paper's MountainCar batches and iterations too) and `--quick` (tiny, for tests).
//!
//! Aggregates across seeds: curves show the per-iteration mean of the batch mean true
//! return over seeds, with a band from the smallest to the largest seed. Final returns are
//! the sampled-action evaluations of `summary.json` (20 episodes on CartPole, 200 on
//! MountainCar), reported both pooled over all seeds' episodes (comparable to the paper's
//! single-policy `mean ± std`) and as the mean ± std of the per-seed means.

mod bc_run;
pub mod head_map;
pub mod mesh;
pub mod plan;
pub mod policy_options;
pub mod report;
pub mod slurm;
pub mod transfer;

use crate::adversarial::{self, TrainConfig, TrainLogRow, TrainSummary};
use crate::bc::BcConfig;
use crate::data::demos::{self, Demos};
use crate::data::eval::EvalResult;
use crate::formats::fsio;
use crate::formats::model;
use crate::par;
use crate::rl::expert::{self, ExpertConfig};
use crate::run;
use anyhow::{Context, Result, bail};
use clap::Args;
use gairl_core::env::EnvId;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

pub use plan::{ExpertKey, Name, Scale};

/// `gairl experiment`.
#[derive(Args, Debug, Clone)]
pub struct ExperimentArgs {
    /// Which experiment: table1, frames, importance, mountaincar, options, schedule, acrobot,
    /// transfer, continuous, policy-options, or all (all but transfer, continuous and
    /// policy-options).
    #[arg(value_enum)]
    pub name: Name,
    /// Output folder (each experiment writes `DIR/<name>/`, experts go to `DIR/experts/`).
    #[arg(long)]
    pub out: PathBuf,
    /// Seeds per setting (1..=N, N at most 10000); default 5 (2 with --quick).
    #[arg(long)]
    pub seeds: Option<u64>,
    /// Tiny settings that finish in about a minute per experiment (for tests).
    #[arg(long)]
    pub quick: bool,
    /// The paper's MountainCar scale (200 rollouts = 40000 steps per iteration, 300
    /// iterations): many hours on two cores.
    #[arg(long, conflicts_with = "quick")]
    pub paper_scale: bool,
    /// Runs trained at the same time (0 = one per worker thread; see --threads). Fewer
    /// than --threads gives the runs, and their own parallel work, a pool of this many
    /// threads. Results do not depend on it.
    #[arg(long, default_value_t = 0)]
    pub jobs: usize,
    /// Seed of the expert policies (acrobot and continuous train one expert per run seed
    /// instead).
    #[arg(long, default_value_t = 1)]
    pub expert_seed: u64,
    /// List the runs and their state, run nothing.
    #[arg(long)]
    pub plan: bool,
    /// Only train (or check) the experts the experiment needs and record their
    /// demonstrations, write runs.json, then exit.
    #[arg(long, conflicts_with_all = ["plan", "run", "report"])]
    pub experts_only: bool,
    /// Train exactly one planned run, by its index in runs.json (from 0) or its name, then
    /// exit (a finished run is left alone; an interrupted one resumes). Needs the experts
    /// (--experts-only).
    #[arg(long, value_name = "INDEX|NAME", conflicts_with_all = ["plan", "report"])]
    pub run: Option<String>,
    /// Rebuild tables and plots from the finished runs, train nothing. If runs are
    /// missing: lists them, writes no tables and exits 1.
    #[arg(long, conflicts_with = "plan")]
    pub report: bool,
    /// The Slurm settings (`--slurm` and the flags after it).
    #[command(flatten)]
    pub slurm: slurm::SlurmArgs,
}

/// Which part of the experiment an invocation does.
#[derive(Debug, Clone)]
pub enum Unit {
    /// Everything, runs from the in-process queue.
    Queue,
    /// The experts and the manifest.
    ExpertsOnly,
    /// One planned run, by index or name.
    Run(String),
    /// Tables and plots from finished runs.
    Report,
    /// Write (and with `submit`, submit) the Slurm scripts.
    Slurm {
        /// Resources of the jobs.
        resources: Box<slurm::Resources>,
        /// Submit them with sbatch.
        submit: bool,
    },
}

/// What to run: the resolved options of [`ExperimentArgs`].
#[derive(Debug, Clone)]
pub struct Options {
    /// Output folder.
    pub out: PathBuf,
    /// Settings.
    pub scale: Scale,
    /// Runs at a time (0 = one per worker thread).
    pub jobs: usize,
    /// Only list the runs.
    pub plan_only: bool,
    /// The command line, recorded in `meta.json`.
    pub command: String,
    /// What this invocation does.
    pub unit: Unit,
}

impl ExperimentArgs {
    /// The resolved options.
    pub fn options(&self) -> Result<Options> {
        let seeds = self.seeds.unwrap_or(if self.quick { 2 } else { 5 });
        if seeds == 0 {
            bail!("--seeds must be at least 1");
        }
        let n = usize::try_from(seeds).unwrap_or(usize::MAX);
        crate::limits::check_count("--seeds", n, crate::limits::MAX_SEEDS)?;
        let scale = if self.quick {
            Scale::quick(seeds, self.expert_seed)
        } else if self.paper_scale {
            Scale::paper(seeds, self.expert_seed)
        } else {
            Scale::default_scale(seeds, self.expert_seed)
        };
        let unit = self.unit(&scale)?;
        Ok(Options {
            out: self.out.clone(),
            scale,
            jobs: self.jobs,
            plan_only: self.plan,
            command: std::env::args().collect::<Vec<_>>().join(" "),
            unit,
        })
    }

    fn unit(&self, scale: &Scale) -> Result<Unit> {
        let units = [self.experts_only, self.run.is_some(), self.report];
        if self.slurm.slurm {
            if self.plan || units.contains(&true) {
                bail!(
                    "--slurm writes the scripts that run --experts-only, --run and --report; give it alone"
                );
            }
            if self.name == Name::All {
                bail!("--slurm: one experiment at a time, not 'all'");
            }
            if transfer::Sources::of(self.name).is_some() {
                bail!(
                    "--slurm: {} runs in the process only (its variant runs follow its source runs)",
                    self.name.as_str()
                );
            }
            let resources = Box::new(self.slurm.resources(self.name, scale)?);
            return Ok(Unit::Slurm {
                resources,
                submit: self.slurm.submit,
            });
        }
        Ok(match &self.run {
            Some(_) if self.name == Name::All => {
                bail!("--run: one experiment at a time, not 'all'")
            }
            Some(r) => Unit::Run(r.clone()),
            None if self.experts_only => Unit::ExpertsOnly,
            None if self.report => Unit::Report,
            None => Unit::Queue,
        })
    }
}

/// What one run trains.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "lowercase")]
pub enum JobKind {
    /// Behavioural cloning from `n_demos` demonstrations chosen with `bc.seed`.
    Bc(BcJob),
    /// GAIRL, MixGan or OptionGan.
    Irl(TrainConfig),
}

/// A behavioural-cloning run's settings (its `config.toml`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BcJob {
    /// Environment.
    pub env: crate::env::EnvSetting,
    /// Demonstrations used, chosen at random with the seed.
    pub n_demos: usize,
    /// Evaluation episodes (greedy and sampled).
    pub eval_episodes: usize,
    /// Training settings (holds the seed).
    pub bc: BcConfig,
}

/// The result of a behavioural-cloning run (its `summary.json`).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct BcSummary {
    /// Evaluation with the most likely action (the authors' protocol for BC).
    pub eval_greedy: EvalResult,
    /// Evaluation with sampled actions (the protocol of the other methods).
    pub eval_sampled: EvalResult,
    /// Discrete actions: the fraction of demonstrated actions reproduced.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub train_accuracy: Option<f64>,
    /// Continuous actions: the mean squared distance of the mean action to the
    /// demonstrated one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub train_mse: Option<f64>,
    /// Demonstrations used.
    pub demo_indices: Vec<usize>,
    /// Training time, seconds.
    pub train_time_s: f64,
}

/// One planned run.
#[derive(Debug, Clone)]
pub struct Job {
    /// Folder name inside the experiment's folder.
    pub name: String,
    /// The setting it belongs to (runs of one group differ only in their seed).
    pub group: String,
    /// Seed.
    pub seed: u64,
    /// The expert whose demonstrations it learns from.
    pub expert: plan::ExpertKey,
    /// What it trains.
    pub kind: JobKind,
}

impl Job {
    /// The environment.
    pub fn env(&self) -> EnvId {
        match &self.kind {
            JobKind::Bc(b) => b.env.id(),
            JobKind::Irl(c) => c.env.id(),
        }
    }

    /// Whether the `config.toml` text describes this job.
    fn matches(&self, text: &str) -> bool {
        match &self.kind {
            JobKind::Bc(b) => toml::from_str::<BcJob>(text).is_ok_and(|c| &c == b),
            JobKind::Irl(c) => toml::from_str::<TrainConfig>(text).is_ok_and(|t| &t == c),
        }
    }

    /// Whether the `config.toml` text describes this job with fewer iterations: a run the
    /// experiment trains on from its checkpoint when its recipe's budget grew (to the bits
    /// of a run started with the new budget, as `--resume --iterations` does).
    fn is_shorter(&self, text: &str) -> bool {
        match &self.kind {
            JobKind::Bc(_) => false,
            JobKind::Irl(c) => toml::from_str::<TrainConfig>(text)
                .is_ok_and(|t| run::more_iterations(&t, c).is_some_and(|n| t.iterations < n)),
        }
    }
}

/// Where a run stands before the experiment starts.
#[derive(Debug, Clone, PartialEq)]
pub enum Status {
    /// Finished in its own folder.
    Done,
    /// Finished with the same configuration in another experiment's folder.
    Reused(PathBuf),
    /// Interrupted: a checkpoint exists.
    Partial,
    /// Not started.
    New,
}

/// A finished run's results, read back from its folder.
#[derive(Debug, Clone)]
pub struct RunResult {
    /// The job.
    pub job: Job,
    /// The folder its files are in (its own, or the reused one).
    pub dir: PathBuf,
    /// Sampled-action evaluation (for BC: the greedy one, the authors' protocol).
    pub eval: EvalResult,
    /// BC only: the sampled evaluation.
    pub eval_sampled: Option<EvalResult>,
    /// Adversarial runs on continuous tasks: the mean-action evaluation.
    pub eval_mean_action: Option<EvalResult>,
    /// Per-iteration log (empty for BC).
    pub log: Vec<TrainLogRow>,
    /// Demonstrations used.
    pub demo_indices: Vec<usize>,
    /// Training wall time, seconds.
    pub train_time_s: f64,
}

impl RunResult {
    /// The final batch's mean true return (BC: the evaluation mean).
    pub fn final_batch(&self) -> f64 {
        self.log.last().map_or(self.eval.mean, |r| r.return_mean)
    }
}

/// The expert of one environment and its demonstrations.
#[derive(Debug, Clone)]
pub struct Expert {
    /// Environment.
    pub env: EnvId,
    /// Folder.
    pub dir: PathBuf,
    /// Its training settings.
    pub config: ExpertConfig,
    /// Its final evaluation.
    pub summary: expert::ExpertSummary,
    /// The recorded demonstrations (all of them).
    pub demos: Demos,
    /// Seed of the recording.
    pub demo_seed: u64,
}

impl Expert {
    /// Which expert it is.
    pub fn key(&self) -> ExpertKey {
        ExpertKey::new(self.env, self.config.seed)
    }
}

/// The expert `job` learns from, among `experts`.
fn expert_for<'a>(experts: &'a [Expert], job: &Job) -> Result<&'a Expert> {
    experts
        .iter()
        .find(|e| e.key() == job.expert)
        .ok_or_else(|| {
            anyhow::anyhow!(
                "no expert for {} (seed {})",
                job.expert.env.name(),
                job.expert.seed
            )
        })
}

/// The outcome of one experiment.
#[derive(Debug, Clone, Serialize)]
pub struct ExperimentReport {
    /// Experiment name.
    pub name: String,
    /// Runs planned.
    pub total: usize,
    /// Runs trained (or resumed) by this invocation.
    pub ran: usize,
    /// Runs already finished in their folder.
    pub skipped: usize,
    /// Runs reused from another experiment's folder.
    pub reused: usize,
    /// Files the aggregation wrote (relative to the experiment's folder).
    pub files: Vec<String>,
    /// Wall time of this invocation, seconds.
    pub wall_time_s: f64,
    /// Sum of the training times of all the experiment's runs (whoever ran them), seconds.
    pub run_time_total_s: f64,
}

/// Runs `gairl experiment`.
pub fn run_cli(a: ExperimentArgs) -> Result<()> {
    let opts = a.options()?;
    let reports = run(a.name, &opts)?;
    for r in &reports {
        if opts.plan_only || !matches!(opts.unit, Unit::Queue | Unit::Report) {
            continue;
        }
        println!(
            "{}: {} runs ({} trained now, {} already done, {} reused) in {:.0} s; wrote {}",
            r.name,
            r.total,
            r.ran,
            r.skipped,
            r.reused,
            r.wall_time_s,
            r.files
                .iter()
                .map(|f| format!("{}/{}/{f}", opts.out.display(), r.name))
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    Ok(())
}

/// Runs experiment `name` (every one for [`Name::All`]) with `opts`.
pub fn run(name: Name, opts: &Options) -> Result<Vec<ExperimentReport>> {
    let _ = run::interrupt_flag();
    let names = match name {
        Name::All => Name::EVERY.to_vec(),
        n => vec![n],
    };
    let mut out = Vec::new();
    for n in names {
        out.push(run_one(n, opts).with_context(|| format!("experiment {}", n.as_str()))?);
    }
    Ok(out)
}

fn jobs_for(opts: &Options, planned: usize) -> usize {
    let j = if opts.jobs == 0 {
        rayon::current_num_threads()
    } else {
        opts.jobs
    };
    j.clamp(1, planned.max(1))
}

fn run_one(name: Name, opts: &Options) -> Result<ExperimentReport> {
    match &opts.unit {
        Unit::Queue => queue(name, opts),
        Unit::ExpertsOnly => experts_only(name, opts),
        Unit::Run(which) => run_single(name, opts, which),
        Unit::Report => report_only(name, opts),
        Unit::Slurm { resources, submit } => write_slurm(name, opts, resources, *submit),
    }
}

fn empty_report(name: Name, total: usize) -> ExperimentReport {
    ExperimentReport {
        name: name.as_str().into(),
        total,
        ran: 0,
        skipped: 0,
        reused: 0,
        files: Vec::new(),
        wall_time_s: 0.0,
        run_time_total_s: 0.0,
    }
}

fn statuses(root: &Path, name: Name, jobs: &[Job]) -> Result<Vec<Status>> {
    jobs.iter().map(|j| status(root, name, j)).collect()
}

/// Whether a scale recorded in `runs.json` plans what `now` plans: every setting it has
/// is equal. Settings it lacks were added to [`Scale`] since (such as `acrobot`), for tasks
/// that folder's experiment does not have.
fn same_plan(saved: &serde_json::Value, now: &serde_json::Value) -> bool {
    match (saved.as_object(), now.as_object()) {
        (Some(saved), Some(now)) => {
            saved.keys().all(|k| now.contains_key(k))
                && now
                    .iter()
                    .all(|(k, v)| saved.get(k).is_none_or(|old| old == v))
        }
        _ => saved == now,
    }
}

/// A scheduler's unit must plan what the folder was planned with: the scale recorded in
/// `runs.json` (if there is one) must be this invocation's.
fn check_plan(exp_dir: &Path, scale: &Scale) -> Result<()> {
    let path = exp_dir.join("runs.json");
    if !path.exists() {
        return Ok(());
    }
    let saved: serde_json::Value = fsio::read_json(&path)?;
    let saved = saved.get("scale").cloned().unwrap_or_default();
    if !same_plan(&saved, &serde_json::to_value(scale)?) {
        bail!(
            "{}: planned with other settings ({} scale, seeds {}; now {} scale, seeds {:?}); give the flags it was planned with, or another --out",
            path.display(),
            saved["mode"].as_str().unwrap_or("?"),
            saved["seeds"],
            scale.mode,
            scale.seeds
        );
    }
    Ok(())
}

/// Trains (or reuses) the experts of `name`, several at a time (each is seeded by its own
/// configuration; the list is in `name.experts()` order).
fn train_experts(name: Name, opts: &Options) -> Result<Vec<Expert>> {
    let keys = name.experts(&opts.scale);
    on_runs_pool(opts, || {
        keys.par_iter()
            .with_max_len(1)
            .map(|&key| ensure_expert(&opts.out, key, &opts.scale))
            .collect()
    })
}

/// The experts of `name`, which must be finished already (tasks never train them: two
/// tasks would write the same expert).
fn finished_experts(name: Name, opts: &Options) -> Result<Vec<Expert>> {
    name.experts(&opts.scale)
        .into_iter()
        .map(|key| {
            let dir = opts.out.join("experts").join(opts.scale.expert_dir(key));
            if !dir.join(run::SUMMARY).exists() || !dir.join("demos.json").exists() {
                bail!(
                    "{}: the expert is not trained yet; run `gairl experiment {} --experts-only` first (the Slurm experts job does)",
                    dir.display(),
                    name.as_str()
                );
            }
            ensure_expert(&opts.out, key, &opts.scale)
        })
        .collect()
}

fn plan_listing(name: Name, opts: &Options) -> Result<ExperimentReport> {
    let jobs = plan::jobs(name, &opts.scale);
    println!(
        "{}: {} runs ({} scale), experts for {}",
        name.as_str(),
        jobs.len(),
        opts.scale.mode,
        name.experts(&opts.scale)
            .iter()
            .map(|k| opts.scale.expert_dir(*k))
            .collect::<Vec<_>>()
            .join(", ")
    );
    for (j, st) in jobs.iter().zip(statuses(&opts.out, name, &jobs)?) {
        println!("  {:<28} seed {:<3} {:?}", j.name, j.seed, st);
    }
    if let Some(sources) = transfer::Sources::of(name) {
        let runs = transfer::variant_runs(&opts.scale, &sources)?;
        println!("then {} runs in the variants:", runs.len());
        let exp_dir = opts.out.join(name.as_str());
        for (run, seed) in runs {
            let done = exp_dir.join(&run).join(run::SUMMARY).exists();
            let st = if done { "Done" } else { "New" };
            println!("  {run:<44} seed {seed:<3} {st}");
        }
    }
    Ok(empty_report(name, jobs.len()))
}

/// `--experts-only`: the experts, their demonstrations and `runs.json`.
fn experts_only(name: Name, opts: &Options) -> Result<ExperimentReport> {
    let exp_dir = opts.out.join(name.as_str());
    check_plan(&exp_dir, &opts.scale)?;
    let experts = train_experts(name, opts)?;
    let jobs = plan::jobs(name, &opts.scale);
    let st = statuses(&opts.out, name, &jobs)?;
    std::fs::create_dir_all(&exp_dir)
        .with_context(|| format!("{}: cannot create folder", exp_dir.display()))?;
    write_manifest(&exp_dir, name, &opts.scale, &experts, &jobs, &st, &opts.out)?;
    for e in &experts {
        println!(
            "{}: expert {} ready (return {:.1}), {} demonstrations",
            name.as_str(),
            e.dir.display(),
            e.summary.eval.mean,
            e.demos.episodes.len()
        );
    }
    println!(
        "{}: {} runs planned in {}",
        name.as_str(),
        jobs.len(),
        exp_dir.join("runs.json").display()
    );
    Ok(empty_report(name, jobs.len()))
}

/// The planned run `which` names: an index into `jobs` or a run's name.
fn select(name: Name, jobs: &[Job], which: &str) -> Result<usize> {
    let found = match which.parse::<usize>() {
        Ok(k) => (k < jobs.len()).then_some(k),
        Err(_) => jobs.iter().position(|j| j.name == which),
    };
    found.ok_or_else(|| {
        anyhow::anyhow!(
            "--run {which}: no such run; {} plans {} runs: an index 0..={} or a name ({} ... {}; see --plan)",
            name.as_str(),
            jobs.len(),
            jobs.len().saturating_sub(1),
            jobs.first().map_or("", |j| &j.name),
            jobs.last().map_or("", |j| &j.name)
        )
    })
}

/// `--run INDEX|NAME`: trains one planned run (resuming it), or finds it done.
fn run_single(name: Name, opts: &Options, which: &str) -> Result<ExperimentReport> {
    let t0 = Instant::now();
    let jobs = plan::jobs(name, &opts.scale);
    let idx = select(name, &jobs, which)?;
    let exp_dir = opts.out.join(name.as_str());
    check_plan(&exp_dir, &opts.scale)?;
    let job = &jobs[idx];
    let mut rep = empty_report(name, 1);
    match status(&opts.out, name, job)? {
        Status::Done | Status::Reused(_) => {
            println!("{}/{} (run {idx}): already done", name.as_str(), job.name);
            rep.skipped = 1;
            return Ok(rep);
        }
        st => {
            let experts = finished_experts(name, opts)?;
            let expert = expert_for(&experts, job)?;
            let ev = execute(
                &exp_dir.join(&job.name),
                job,
                &expert.demos,
                st == Status::Partial,
            )
            .with_context(|| job.name.clone())?;
            println!(
                "{}/{} (run {idx}): return {:.1} +/- {:.1} ({:.0} s)",
                name.as_str(),
                job.name,
                ev.mean,
                ev.std,
                t0.elapsed().as_secs_f64()
            );
            rep.ran = 1;
        }
    }
    rep.wall_time_s = t0.elapsed().as_secs_f64();
    Ok(rep)
}

/// `--report`: tables and plots once every planned run is finished.
fn report_only(name: Name, opts: &Options) -> Result<ExperimentReport> {
    let t0 = Instant::now();
    let exp_dir = opts.out.join(name.as_str());
    check_plan(&exp_dir, &opts.scale)?;
    let experts = finished_experts(name, opts)?;
    let jobs = plan::jobs(name, &opts.scale);
    let st = statuses(&opts.out, name, &jobs)?;
    write_manifest(&exp_dir, name, &opts.scale, &experts, &jobs, &st, &opts.out)?;
    let missing: Vec<&str> = jobs
        .iter()
        .zip(&st)
        .filter(|(_, s)| matches!(s, Status::Partial | Status::New))
        .map(|(j, _)| j.name.as_str())
        .collect();
    if !missing.is_empty() {
        bail!(
            "{} of {} runs not finished, no tables written: {} (train them with --run NAME)",
            missing.len(),
            jobs.len(),
            missing.join(", ")
        );
    }
    let skipped = st.iter().filter(|s| **s == Status::Done).count();
    aggregate(
        name,
        opts,
        &experts,
        &jobs,
        t0,
        [0, skipped, jobs.len() - skipped],
    )
}

/// `--slurm`: writes the scripts (nothing at all on bad input), and submits them.
fn write_slurm(
    name: Name,
    opts: &Options,
    r: &slurm::Resources,
    submit: bool,
) -> Result<ExperimentReport> {
    let exp_dir = opts.out.join(name.as_str());
    check_plan(&exp_dir, &opts.scale)?;
    let sbatch = if submit {
        Some(slurm::find_sbatch()?)
    } else {
        None
    };
    let jobs = plan::jobs(name, &opts.scale);
    std::fs::create_dir_all(&opts.out)
        .with_context(|| format!("{}: cannot create folder", opts.out.display()))?;
    let root = std::fs::canonicalize(&opts.out)
        .with_context(|| format!("{}: cannot resolve", opts.out.display()))?;
    let files = slurm::scripts(name, &root, &opts.scale, jobs.len(), r);
    let dir = root.join(name.as_str()).join("slurm");
    slurm::write(&files, &dir)?;
    println!(
        "{}: wrote {} ({} runs in one array)",
        name.as_str(),
        files
            .iter()
            .map(|(f, _)| dir.join(f).display().to_string())
            .collect::<Vec<_>>()
            .join(", "),
        jobs.len()
    );
    if let Some(sbatch) = sbatch {
        let [e, a, rep] = slurm::submit(&sbatch, &dir)?;
        println!(
            "submitted: experts {e}, runs {a} (array 0-{}), report {rep}",
            jobs.len() - 1
        );
        println!("follow: squeue -j {e},{a},{rep}    afterwards: sacct -j {e},{a},{rep}");
    } else {
        println!("submit with: bash {}", dir.join("submit.sh").display());
    }
    let mut rep = empty_report(name, jobs.len());
    rep.files = files.iter().map(|(f, _)| format!("slurm/{f}")).collect();
    Ok(rep)
}

fn queue(name: Name, opts: &Options) -> Result<ExperimentReport> {
    let t0 = Instant::now();
    let root = &opts.out;
    let exp_dir = root.join(name.as_str());
    std::fs::create_dir_all(&exp_dir)
        .with_context(|| format!("{}: cannot create folder", exp_dir.display()))?;
    let scale = &opts.scale;
    if opts.plan_only {
        return plan_listing(name, opts);
    }
    // 1. Experts and demonstrations.
    let experts = train_experts(name, opts)?;
    // 2. Plan and manifest.
    let jobs = plan::jobs(name, scale);
    let statuses = statuses(root, name, &jobs)?;
    write_manifest(&exp_dir, name, scale, &experts, &jobs, &statuses, root)?;
    // 3. Run what is missing.
    let todo: Vec<usize> = (0..jobs.len())
        .filter(|&k| matches!(statuses[k], Status::Partial | Status::New))
        .collect();
    let skipped = statuses.iter().filter(|s| **s == Status::Done).count();
    let reused = statuses
        .iter()
        .filter(|s| matches!(s, Status::Reused(_)))
        .count();
    let pb = run::progress(jobs.len() as u64, &format!("{} runs", name.as_str()));
    pb.set_position((skipped + reused) as u64);
    pb.suspend(|| {
        eprintln!(
            "{}: {} runs ({} done, {} reused, {} to run, {} at a time; {} scale)",
            name.as_str(),
            jobs.len(),
            skipped,
            reused,
            todo.len(),
            jobs_for(opts, todo.len()),
            scale.mode
        )
    });
    let pending = Pending {
        jobs: &jobs,
        statuses: &statuses,
        experts: &experts,
        exp_dir: &exp_dir,
        pb: &pb,
        todo: todo.len(),
        finished: AtomicUsize::new(0),
    };
    let failures = on_runs_pool(opts, || pending.train(&todo));
    pb.finish_and_clear();
    if !failures.is_empty() {
        bail!(
            "{} run(s) failed (finished runs are kept; run the command again to retry): {}",
            failures.len(),
            failures.join("; ")
        );
    }
    if run::interrupted() {
        bail!("interrupted; run the same command again to continue");
    }
    // 3b. The runs in the variants (transfer, policy options), on the finished source runs.
    let mut ran = todo.len();
    if let Some(sources) = transfer::Sources::of(name) {
        let results = finished_results(root, name, &jobs)?;
        let variants = || transfer::run_variants(&exp_dir, scale, &results, &sources);
        ran += on_runs_pool(opts, variants)?;
    }
    // 4. Aggregate.
    aggregate(name, opts, &experts, &jobs, t0, [ran, skipped, reused])
}

/// The results of `jobs`, every one finished (in its folder or reused from another).
fn finished_results(root: &Path, name: Name, jobs: &[Job]) -> Result<Vec<RunResult>> {
    let exp_dir = root.join(name.as_str());
    jobs.iter()
        .map(|j| match status(root, name, j)? {
            Status::Done => load_result(j, &exp_dir.join(&j.name)),
            Status::Reused(p) => load_result(j, &p),
            _ => bail!("{}: not finished", j.name),
        })
        .collect()
}

/// Runs `f` where the runs train: the current rayon pool (`--threads`), or with `--jobs J`
/// below that, a pool of `J` threads (so at most `J` runs at once; their own parallel work
/// shares those threads). A few runs on a larger pool simply leave threads to the runs'
/// own parallel work.
fn on_runs_pool<T: Send>(opts: &Options, f: impl FnOnce() -> T + Send) -> T {
    if opts.jobs > 0 && opts.jobs < rayon::current_num_threads() {
        par::with_threads(opts.jobs, f)
    } else {
        f()
    }
}

/// The runs an experiment still has to train, and where their progress goes.
struct Pending<'a> {
    jobs: &'a [Job],
    statuses: &'a [Status],
    experts: &'a [Expert],
    exp_dir: &'a Path,
    pb: &'a run::Bar,
    /// Runs to train, and runs finished so far (for the `[k/N]` messages only).
    todo: usize,
    finished: AtomicUsize,
}

impl Pending<'_> {
    /// Trains the runs `todo` (indices into `jobs`) on rayon, one task per run so the pool
    /// balances long and short runs; returns the failures in `todo`'s order. Each run is
    /// seeded by its own configuration and writes only its own folder, so neither the
    /// thread count nor the order of completion changes a bit. After Ctrl-C, runs not yet
    /// started are skipped.
    fn train(&self, todo: &[usize]) -> Vec<String> {
        let outcomes: Vec<Option<String>> = todo
            .par_iter()
            .with_max_len(1)
            .map(|&idx| {
                if run::interrupted() {
                    return None;
                }
                self.train_one(idx).err()
            })
            .collect();
        outcomes.into_iter().flatten().collect()
    }

    /// Trains run `idx` and reports it on the progress bar; the error is one line.
    fn train_one(&self, idx: usize) -> Result<(), String> {
        let job = &self.jobs[idx];
        let dir = self.exp_dir.join(&job.name);
        let t = Instant::now();
        let r = expert_for(self.experts, job)
            .and_then(|e| execute(&dir, job, &e.demos, self.statuses[idx] == Status::Partial));
        let done = self.finished.fetch_add(1, Ordering::SeqCst) + 1;
        self.pb.inc(1);
        match r {
            Ok(ev) => {
                self.pb.suspend(|| {
                    eprintln!(
                        "[{done}/{}] {}: return {:.1} +/- {:.1} ({:.0} s)",
                        self.todo,
                        job.name,
                        ev.mean,
                        ev.std,
                        t.elapsed().as_secs_f64()
                    )
                });
                Ok(())
            }
            Err(e) => {
                let msg = format!("{}: {}", job.name, crate::cli::one_line(&e));
                self.pb
                    .suspend(|| eprintln!("[{done}/{}] FAILED {msg}", self.todo));
                Err(msg)
            }
        }
    }
}

/// Tables, plots, `runs.json` and `meta.json` from the finished runs; `counts` are the
/// runs trained now, already done and reused.
fn aggregate(
    name: Name,
    opts: &Options,
    experts: &[Expert],
    jobs: &[Job],
    t0: Instant,
    counts: [usize; 3],
) -> Result<ExperimentReport> {
    let [ran, skipped, reused] = counts;
    let root = &opts.out;
    let scale = &opts.scale;
    let exp_dir = root.join(name.as_str());
    let statuses = statuses(root, name, jobs)?;
    write_manifest(&exp_dir, name, scale, experts, jobs, &statuses, root)?;
    let results: Vec<RunResult> = jobs
        .iter()
        .zip(&statuses)
        .map(|(j, s)| {
            let dir = match s {
                Status::Done => exp_dir.join(&j.name),
                Status::Reused(p) => p.clone(),
                _ => bail!("{}: not finished", j.name),
            };
            load_result(j, &dir)
        })
        .collect::<Result<_>>()?;
    let files = report::write(name, &exp_dir, scale, experts, &results)?;
    let wall = t0.elapsed().as_secs_f64();
    let run_time_total_s: f64 = results.iter().map(|r| r.train_time_s).sum::<f64>()
        + experts.iter().map(|e| e.summary.train_time_s).sum::<f64>();
    let rep = ExperimentReport {
        name: name.as_str().into(),
        total: jobs.len(),
        ran,
        skipped,
        reused,
        files,
        wall_time_s: wall,
        run_time_total_s,
    };
    fsio::write_json(
        &exp_dir.join("meta.json"),
        &serde_json::json!({
            "experiment": name.as_str(),
            "command": opts.command,
            "scale": scale,
            "trainer_version": model::TRAINER_VERSION,
            "commit": commit(),
            "threads": rayon::current_num_threads(),
            "jobs": jobs_for(opts, ran),
            "report": rep,
        }),
    )?;
    Ok(rep)
}

/// The commit the trainer was built from (`-dirty` if tracked files differed), as the
/// build script found it; "unknown" for a build outside a git checkout.
fn commit() -> &'static str {
    env!("GAIRL_BUILD_COMMIT")
}

/// Where `job` stands: done in its folder, finished elsewhere, interrupted or new.
pub fn status(root: &Path, exp: Name, job: &Job) -> Result<Status> {
    let dir = root.join(exp.as_str()).join(&job.name);
    let cfg = dir.join("config.toml");
    if dir.join(run::SUMMARY).exists() {
        let text = std::fs::read_to_string(&cfg)
            .with_context(|| format!("{}: cannot read", cfg.display()))?;
        if job.is_shorter(&text) && dir.join(run::CHECKPOINT).exists() {
            return Ok(Status::Partial);
        }
        if !job.matches(&text) {
            bail!(
                "{} holds a finished run with other settings (see its config.toml); delete it or choose another --out",
                dir.display()
            );
        }
        return Ok(Status::Done);
    }
    if dir.join(run::CHECKPOINT).exists() {
        return Ok(Status::Partial);
    }
    // A finished run with the same settings in another experiment's folder.
    for other in Name::EVERY {
        if other == exp {
            continue;
        }
        let Ok(entries) = std::fs::read_dir(root.join(other.as_str())) else {
            continue;
        };
        let mut dirs: Vec<PathBuf> = entries.filter_map(|e| e.ok().map(|e| e.path())).collect();
        dirs.sort();
        for d in dirs {
            if !d.join(run::SUMMARY).exists() {
                continue;
            }
            if let Ok(text) = std::fs::read_to_string(d.join("config.toml"))
                && job.matches(&text)
            {
                return Ok(Status::Reused(d));
            }
        }
    }
    Ok(Status::New)
}

/// Trains `job` into `dir` (resuming it if `resume`); returns its headline evaluation.
fn execute(dir: &Path, job: &Job, demos: &Demos, resume: bool) -> Result<EvalResult> {
    // A run trained on past its old budget loses its old summary once the trainer has
    // accepted the continuation (`run::driver`), not before: a refused one keeps it.
    match &job.kind {
        JobKind::Irl(c) => Ok(adversarial::run(dir, c, demos, resume)?.eval),
        JobKind::Bc(b) => bc_run::run(dir, job.env(), b, demos),
    }
}

/// Reads a finished run's results from `dir`.
pub fn load_result(job: &Job, dir: &Path) -> Result<RunResult> {
    match &job.kind {
        JobKind::Irl(_) => {
            let s: TrainSummary = fsio::read_json(&dir.join(run::SUMMARY))?;
            let path = dir.join("log.jsonl");
            let text = std::fs::read_to_string(&path)
                .with_context(|| format!("{}: cannot read", path.display()))?;
            let log = text
                .lines()
                .filter(|l| !l.trim().is_empty())
                .map(|l| {
                    serde_json::from_str::<TrainLogRow>(l)
                        .with_context(|| format!("{}: bad line", path.display()))
                })
                .collect::<Result<Vec<_>>>()?;
            Ok(RunResult {
                job: job.clone(),
                dir: dir.to_path_buf(),
                eval: s.eval,
                eval_sampled: None,
                eval_mean_action: s.eval_mean_action,
                log,
                demo_indices: s.demo_indices,
                train_time_s: s.train_time_s,
            })
        }
        JobKind::Bc(_) => {
            let s: BcSummary = fsio::read_json(&dir.join(run::SUMMARY))?;
            Ok(RunResult {
                job: job.clone(),
                dir: dir.to_path_buf(),
                eval: s.eval_greedy,
                eval_sampled: Some(s.eval_sampled),
                eval_mean_action: None,
                log: Vec::new(),
                demo_indices: s.demo_indices,
                train_time_s: s.train_time_s,
            })
        }
    }
}

/// Trains (or reuses) expert `key` and records (or reuses) its demonstrations.
pub fn ensure_expert(root: &Path, key: ExpertKey, scale: &Scale) -> Result<Expert> {
    let env = key.env;
    let config = scale.expert(key);
    let dir = root.join("experts").join(scale.expert_dir(key));
    let summary_path = dir.join(run::SUMMARY);
    let summary: expert::ExpertSummary = if summary_path.exists() {
        let text = std::fs::read_to_string(dir.join("config.toml"))
            .with_context(|| format!("{}: cannot read config.toml", dir.display()))?;
        let saved: ExpertConfig = toml::from_str(&text)
            .with_context(|| format!("{}/config.toml: not an expert config", dir.display()))?;
        if saved != config {
            bail!(
                "{} holds an expert with other settings; delete it or choose another --out",
                dir.display()
            );
        }
        fsio::read_json(&summary_path)?
    } else {
        let resume = dir.join(run::CHECKPOINT).exists();
        expert::run(&dir, &config, resume).with_context(|| format!("expert for {}", env.name()))?
    };
    let demo_seed = scale.demo_seed(key);
    let recorded = scale.recorded(env);
    let demos_path = dir.join("demos.json");
    let demos = if demos_path.exists() {
        Demos::load(&demos_path)?
    } else {
        let policy = dir.join("policy.gairl");
        let (_, p) = model::load_any_policy(&policy, Some(env))?;
        let source = format!(
            "expert {} (seed {}), sampled actions, recording seed {demo_seed}",
            dir.display(),
            config.seed
        );
        // Sampled actions of either head, as `gairl demos --seed S` records them.
        let d = match p {
            model::AnyPolicy::Categorical(p) => demos::record(
                env, &p.shape, &p.weights, recorded, demo_seed, false, source,
            ),
            model::AnyPolicy::Gaussian(g) => demos::record_gaussian(
                env, &g.shape, &g.weights, recorded, demo_seed, false, source,
            ),
        }
        .with_context(|| policy.display().to_string())?;
        d.save(&demos_path)?;
        d
    };
    if demos.episodes.len() != recorded {
        bail!(
            "{}: holds {} demonstrations, expected {recorded}; delete it to record again",
            demos_path.display(),
            demos.episodes.len(),
        );
    }
    Ok(Expert {
        env,
        dir,
        config,
        summary,
        demos,
        demo_seed,
    })
}

fn rel(root: &Path, p: &Path) -> String {
    p.strip_prefix(root)
        .unwrap_or(p)
        .to_string_lossy()
        .into_owned()
}

fn write_manifest(
    exp_dir: &Path,
    name: Name,
    scale: &Scale,
    experts: &[Expert],
    jobs: &[Job],
    statuses: &[Status],
    root: &Path,
) -> Result<()> {
    let experts: Vec<_> = experts
        .iter()
        .map(|e| {
            let (m, s) = e.demos.return_stats();
            serde_json::json!({
                "env": e.env.name(),
                "dir": rel(root, &e.dir),
                "seed": e.config.seed,
                "config": e.config,
                "eval": { "mean": e.summary.eval.mean, "std": e.summary.eval.std,
                          "episodes": e.summary.eval.episodes },
                "kept_iteration": e.summary.kept_iteration,
                "demos": { "file": rel(root, &e.dir.join("demos.json")), "episodes": e.demos.episodes.len(),
                           "recording_seed": e.demo_seed, "return_mean": m, "return_std": s },
            })
        })
        .collect();
    let runs: Vec<_> = jobs
        .iter()
        .zip(statuses)
        .map(|(j, s)| {
            let (status, from) = match s {
                Status::Done => ("done", None),
                Status::Reused(p) => ("reused", Some(rel(root, p))),
                Status::Partial => ("interrupted", None),
                Status::New => ("pending", None),
            };
            let dir = match s {
                Status::Reused(p) => p.clone(),
                _ => exp_dir.join(&j.name),
            };
            let demo_indices = fsio::read_json::<serde_json::Value>(&dir.join(run::SUMMARY))
                .ok()
                .and_then(|v| v.get("demo_indices").cloned());
            serde_json::json!({
                "name": j.name,
                "group": j.group,
                "seed": j.seed,
                "status": status,
                "reused_from": from,
                "demo_indices": demo_indices,
                "config": j.kind,
            })
        })
        .collect();
    fsio::write_json(
        &exp_dir.join("runs.json"),
        &serde_json::json!({
            "experiment": name.as_str(),
            "scale": scale,
            "experts": experts,
            "runs": runs,
        }),
    )
}

#[cfg(test)]
mod tests {
    use super::same_plan;
    use serde_json::json;

    #[test]
    fn a_plan_recorded_before_a_task_was_added_is_still_the_same_plan() {
        let now = json!({"mode": "default", "seeds": [1, 2], "acrobot": {"iterations": 100}});
        assert!(same_plan(
            &json!({"mode": "default", "seeds": [1, 2]}),
            &now
        ));
        assert!(same_plan(&now, &now));
        // A setting both have, changed; a setting this version does not know.
        assert!(!same_plan(&json!({"mode": "default", "seeds": [1]}), &now));
        let unknown = json!({"mode": "default", "seeds": [1, 2], "pong": 1});
        assert!(!same_plan(&unknown, &now));
        assert!(!same_plan(&json!(null), &now));
    }
}
