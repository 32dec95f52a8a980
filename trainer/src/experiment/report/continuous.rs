//! The continuous-control experiment's report (issue 13): per task (Pendulum-v1,
//! MountainCarContinuous-v0) and seed, the TRPO expert, BC, GAIRL, MixGan and OptionGan
//! from 20 of that expert's demonstrations, each against its own expert with the mean
//! action (the zoo's protocol; sampled actions beside it), and the learning curves.

use super::super::plan::{ALGOS, CONTINUOUS, Scale, table1_group};
use super::super::{Expert, RunResult};
use super::curves::{CURVES_HEADER, CurveFigure, CurvePanel};
use super::expert_logs;
use super::rows::md_table;
use super::{Written, header};
use crate::data::eval::EvalResult;
use anyhow::{Context, Result};
use gairl_core::env::EnvId;
use std::fmt::Write as _;

/// A policy's two evaluations: sampled actions (none for BC, which is judged by its mean
/// action) and the mean action.
#[derive(Debug, Clone, Copy)]
struct Returns {
    sampled: Option<f64>,
    mean_action: f64,
}

/// One method's run of one seed against that seed's expert.
struct MethodCell {
    /// `bc`, `gairl`, `mixgan` or `optiongan`.
    method: &'static str,
    returns: Returns,
    train_time_s: f64,
}

/// One seed of one task: its expert and each method's run.
struct SeedRow {
    seed: u64,
    expert: Returns,
    cells: Vec<MethodCell>,
}

impl SeedRow {
    fn ratio(&self, c: &MethodCell) -> f64 {
        c.returns.mean_action / self.expert.mean_action
    }

    /// Not more than 10% of the expert's magnitude below it (mean action): a run may beat
    /// its expert by any margin.
    fn within(&self, c: &MethodCell) -> bool {
        let e = self.expert.mean_action;
        c.returns.mean_action >= e - 0.1 * e.abs()
    }
}

/// The methods, in column order.
fn methods() -> Vec<&'static str> {
    std::iter::once("bc")
        .chain(ALGOS.iter().map(|a| a.name()))
        .collect()
}

fn mean_action_of(e: Option<&EvalResult>, what: &str) -> Result<f64> {
    e.map(|e| e.mean)
        .with_context(|| format!("{what}: no mean-action evaluation in its summary.json"))
}

/// The seeds of `env`, each with its expert and the runs of every method.
fn seed_rows(
    env: EnvId,
    scale: &Scale,
    experts: &[Expert],
    results: &[RunResult],
) -> Result<Vec<SeedRow>> {
    scale
        .seeds
        .iter()
        .map(|&seed| {
            let e = experts
                .iter()
                .find(|e| e.env == env && e.config.seed == seed)
                .with_context(|| format!("no expert for {} seed {seed}", env.name()))?;
            let expert = Returns {
                sampled: Some(e.summary.eval.mean),
                mean_action: mean_action_of(
                    e.summary.eval_mean_action.as_ref(),
                    &e.dir.display().to_string(),
                )?,
            };
            let cells = methods()
                .into_iter()
                .map(|method| method_cell(env, seed, method, results))
                .collect::<Result<_>>()?;
            Ok(SeedRow {
                seed,
                expert,
                cells,
            })
        })
        .collect()
}

fn method_cell(
    env: EnvId,
    seed: u64,
    method: &'static str,
    results: &[RunResult],
) -> Result<MethodCell> {
    let group = table1_group(env, method);
    let r = results
        .iter()
        .find(|r| r.job.group == group && r.job.seed == seed)
        .with_context(|| format!("no {group} run of seed {seed}"))?;
    // BC's headline evaluation is its mean action; the adversarial runs' is sampled.
    let returns = if method == "bc" {
        Returns {
            sampled: None,
            mean_action: r.eval.mean,
        }
    } else {
        let what = r.dir.display().to_string();
        Returns {
            sampled: Some(r.eval.mean),
            mean_action: mean_action_of(r.eval_mean_action.as_ref(), &what)?,
        }
    };
    Ok(MethodCell {
        method,
        returns,
        train_time_s: r.train_time_s,
    })
}

/// Writes `continuous.md`, `continuous.csv` (one line per task, seed and policy),
/// `continuous-summary.csv` (per task and method), `curves.csv` and one curve figure per
/// task.
pub fn write(
    out: &mut Written<'_>,
    scale: &Scale,
    experts: &[Expert],
    results: &[RunResult],
) -> Result<()> {
    let mut md = header(
        scale,
        "# Continuous control: expert, BC, GAIRL, MixGan and OptionGan",
    ) + &settings(scale);
    let mut per_run = String::from(
        "env,seed,policy,sampled_mean,mean_action_mean,expert_mean_action_mean,ratio,within_10_percent,train_time_s\n",
    );
    let mut summary = String::from("env,policy,seeds,within_10_percent,ratio_mean\n");
    let mut curves = CURVES_HEADER.to_string();
    for env in CONTINUOUS {
        let rows = seed_rows(env, scale, experts, results)?;
        md += &task_table(env, &rows);
        per_run += &task_csv(env, &rows);
        summary += &task_summary_csv(env, &rows);
        let logged = expert_logs::read(experts, env)?;
        let figure = curve_figure(env, scale);
        let group = table1_group(env, "expert");
        let (fig, lines) =
            expert_logs::figure_with_experts(&figure, &logged, &group, experts, results);
        out.figure(&figure.file, &fig)?;
        curves += &lines;
    }
    md += NOTES;
    out.text("continuous.md", &md)?;
    out.text("continuous.csv", &per_run)?;
    out.text("continuous-summary.csv", &summary)?;
    out.text("curves.csv", &curves)
}

/// The methods' panels of one task (the experts' is added first).
fn curve_figure(env: EnvId, scale: &Scale) -> CurveFigure {
    let t = scale.task(env);
    let panels = ALGOS
        .iter()
        .map(|a| CurvePanel::single(a.title().into(), env, &table1_group(env, a.name())))
        .collect();
    CurveFigure {
        file: format!("{}-curves.svg", env.name()),
        title: format!(
            "{}: batch true return per iteration, {} seeds ({} demos, {}-step batches)",
            env.name(),
            scale.seeds.len(),
            t.n_demos,
            t.batch_steps
        ),
        columns: 2,
        shared_y: true,
        panels,
    }
}

fn settings(scale: &Scale) -> String {
    let mut s = String::from(
        "Settings, per task: one TRPO expert per seed (the task's `gairl expert` recipe, the policy of the best batch kept), demonstrations recorded from it with the seed (sampled actions); BC (Gaussian, negative log-likelihood), GAIRL, MixGan and OptionGan from those demonstrations with the same seed and the task's `gairl train` recipe.\n\n",
    );
    for env in CONTINUOUS {
        let t = scale.task(env);
        let _ = writeln!(
            s,
            "- {}: expert {} iterations of {}-step batches; {} demonstrations; adversarial runs {} iterations of {}-step batches; every policy evaluated over {} episodes (the expert over {}).",
            env.name(),
            t.expert.iterations,
            t.expert.batch_steps,
            t.n_demos,
            t.iterations,
            t.batch_steps,
            t.eval_episodes,
            t.expert.eval_episodes,
        );
    }
    s + "\n"
}

fn returns_cell(r: Returns) -> String {
    match r.sampled {
        Some(s) => format!("{s:.1} / {:.1}", r.mean_action),
        None => format!("{:.1}", r.mean_action),
    }
}

/// One task's table: a row per seed, then the within-10% counts and the mean ratios.
fn task_table(env: EnvId, rows: &[SeedRow]) -> String {
    let mut headers = vec![
        "Seed".to_string(),
        "Expert: sampled / mean action".into(),
        "BC: mean action (/ expert)".into(),
    ];
    headers.extend(
        ALGOS
            .iter()
            .map(|a| format!("{}: sampled / mean action (/ expert)", a.title())),
    );
    let mut table: Vec<Vec<String>> = rows
        .iter()
        .map(|row| {
            let mut cells = vec![row.seed.to_string(), returns_cell(row.expert)];
            cells.extend(row.cells.iter().map(|c| {
                let miss = if row.within(c) { "" } else { " **miss**" };
                format!("{} ({:.2}){miss}", returns_cell(c.returns), row.ratio(c))
            }));
            cells
        })
        .collect();
    let (within, ratios) = per_method(rows);
    let n = rows.len();
    let mut count = vec![
        "Within 10% of the expert (mean action)".to_string(),
        String::new(),
    ];
    count.extend(within.iter().map(|k| format!("{k} of {n}")));
    let mut mean = vec!["Mean of (run / expert)".to_string(), String::new()];
    mean.extend(ratios.iter().map(|r| format!("{r:.3}")));
    table.push(count);
    table.push(mean);
    format!(
        "## {}, {} seeds\n\n{}\n",
        env.name(),
        n,
        md_table(&headers, &table)
    )
}

/// Per method (column order): the seeds within 10% of their expert, and the mean ratio.
fn per_method(rows: &[SeedRow]) -> (Vec<usize>, Vec<f64>) {
    let n = methods().len();
    let within = (0..n)
        .map(|k| rows.iter().filter(|r| r.within(&r.cells[k])).count())
        .collect();
    let ratios = (0..n)
        .map(|k| {
            let sum: f64 = rows.iter().map(|r| r.ratio(&r.cells[k])).sum();
            sum / rows.len().max(1) as f64
        })
        .collect();
    (within, ratios)
}

fn task_csv(env: EnvId, rows: &[SeedRow]) -> String {
    let mut s = String::new();
    let opt = |v: Option<f64>| v.map(|v| v.to_string()).unwrap_or_default();
    for row in rows {
        let e = row.expert;
        let _ = writeln!(
            s,
            "{},{},expert,{},{},{},1,true,",
            env.name(),
            row.seed,
            opt(e.sampled),
            e.mean_action,
            e.mean_action
        );
        for c in &row.cells {
            let _ = writeln!(
                s,
                "{},{},{},{},{},{},{},{},{}",
                env.name(),
                row.seed,
                c.method,
                opt(c.returns.sampled),
                c.returns.mean_action,
                e.mean_action,
                row.ratio(c),
                row.within(c),
                c.train_time_s
            );
        }
    }
    s
}

fn task_summary_csv(env: EnvId, rows: &[SeedRow]) -> String {
    let (within, ratios) = per_method(rows);
    let mut s = String::new();
    for (k, m) in methods().iter().enumerate() {
        let _ = writeln!(
            s,
            "{},{m},{},{},{}",
            env.name(),
            rows.len(),
            within[k],
            ratios[k]
        );
    }
    s
}

const NOTES: &str = "Sampled / mean action: the final policy's evaluation with sampled actions and with its mean action (BC: the mean action only, its protocol). Ratio: a run's mean-action return over its own expert's (the expert of the same seed): Pendulum-v1's returns are negative, so above 1 is worse there, and below 1 is worse on MountainCarContinuous-v0. Within 10%: a mean-action return at most 10% of the expert's magnitude below the expert's (above it counts too); **miss** marks the others. Curves: the batch mean true return per iteration, the mean over seeds with a min-max band; the experts' panel shows their training, the others the demonstrations' mean return as the expert level. Wall times (continuous.csv) are on a shared machine.\n";
