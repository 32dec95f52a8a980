//! Aggregation of finished runs: CSV data, SVG figures and Markdown tables.
//!
//! Each experiment's report is a description: its learning-curve figures
//! ([`curves::CurveFigure`]: which settings go in which panel under which names), its
//! table's rows (one [`rows::GroupRow`] per setting) and columns ([`rows::Column`]: a
//! header and a cell), and the prose around the table. One renderer turns every
//! description into files; only Table 1 (a pivot: tasks by methods, next to the paper's)
//! and Figure 8 (gate meshes, not curves) lay out their own.
//!
//! Conventions (also stated in every table's notes):
//! * a curve is the per-iteration batch mean true return, averaged over seeds; its band goes
//!   from the lowest to the highest seed at that iteration (min-max);
//! * "final" is the sampled-action evaluation of the final policy written by each run
//!   (`summary.json`); "pooled" is the mean ± std over every evaluation episode of every
//!   seed (comparable to the paper's single-run numbers); "across seeds" is the mean ± std
//!   of the per-seed means;
//! * a seed "holds" the expert level if its final training batch's mean return reaches the
//!   Gym threshold (195 on CartPole-v0, -110 on MountainCar-v0).

pub mod acrobot;
pub mod continuous;
pub mod correlation;
pub mod curves;
pub mod expert_logs;
pub mod options;
pub mod rows;
pub mod stats;
pub mod table1;

use super::plan::{self, ALGOS, IMPORTANCE, Name, SCHEDULES, Scale, WINDOWS};
use super::{Expert, RunResult};
use crate::adversarial::Algo;
use crate::formats::fsio;
use crate::formats::plot;
use anyhow::{Context, Result, bail};
use curves::{CurveFigure, CurvePanel, curves_csv, display_name};
use gairl_core::env::EnvId;
use rows::{Column, GroupRow};
use std::fmt::Write as _;
use std::path::Path;

pub use stats::{Curve, across_seeds, curve, cv, holding, pooled};
pub use table1::PAPER_TABLE1;

/// The files an experiment's report writes, in order, into its folder.
pub struct Written<'a> {
    dir: &'a Path,
    files: Vec<String>,
}

impl Written<'_> {
    /// Writes `text` as `name`.
    pub fn text(&mut self, name: &str, text: &str) -> Result<()> {
        fsio::write_atomic(&self.dir.join(name), text.as_bytes())?;
        self.files.push(name.into());
        Ok(())
    }

    /// Writes `fig` as the SVG `name`.
    pub fn figure(&mut self, name: &str, fig: &plot::Figure) -> Result<()> {
        plot::write_svg(&self.dir.join(name), fig)?;
        self.files.push(name.into());
        Ok(())
    }

    /// Writes the categorical map figure `fig` as the SVG `name`.
    pub fn grid_figure(
        &mut self,
        name: &str,
        fig: &crate::formats::grid_plot::GridFigure,
    ) -> Result<()> {
        crate::formats::grid_plot::write_svg(&self.dir.join(name), fig)?;
        self.files.push(name.into());
        Ok(())
    }

    /// Draws and writes a learning-curve figure.
    pub fn curves(
        &mut self,
        fig: &CurveFigure,
        results: &[RunResult],
        experts: &[Expert],
    ) -> Result<()> {
        self.figure(&fig.file, &fig.render(results, experts))
    }
}

/// A report made of curve figures and one table with a row per setting.
struct GroupReport {
    /// `DIR/<name>.md`, and `DIR/<name>.csv` if there are CSV columns.
    name: &'static str,
    /// The Markdown heading.
    heading: &'static str,
    /// The learning-curve figures.
    figures: Vec<CurveFigure>,
    /// The table's rows: (method or variant key, setting label, group).
    rows: Vec<(String, String, String)>,
    /// The task (for the threshold and the expert).
    env: EnvId,
    /// Whether the rows need the options' correlations on the expert's demonstrations.
    correlations: bool,
    /// The Markdown table's columns.
    md: Vec<Column>,
    /// The CSV's columns; empty for no CSV.
    csv: Vec<Column>,
    /// The paragraph before the table.
    intro: String,
    /// Said after the notes.
    after_notes: &'static str,
}

impl GroupReport {
    /// Writes the figures, `<name>.md`, `<name>.csv` and `curves.csv`.
    fn write(
        &self,
        out: &mut Written<'_>,
        scale: &Scale,
        experts: &[Expert],
        results: &[RunResult],
    ) -> Result<()> {
        let expert = expert_of(experts, self.env)?;
        let rows = self
            .rows
            .iter()
            .map(|(key, label, group)| {
                let with = self.correlations.then_some(expert);
                GroupRow::new(
                    key,
                    label,
                    group,
                    results,
                    self.env.reward_threshold(),
                    with,
                )
            })
            .collect::<Result<Vec<_>>>()?;
        for fig in &self.figures {
            out.curves(fig, results, experts)?;
        }
        let md = format!(
            "{}{}\n\n{}\n{NOTES}{}\n",
            header(scale, self.heading),
            self.intro,
            rows::markdown(&self.md, &rows),
            self.after_notes
        );
        out.text(&format!("{}.md", self.name), &md)?;
        if !self.csv.is_empty() {
            out.text(&format!("{}.csv", self.name), &rows::csv(&self.csv, &rows))?;
        }
        out.text("curves.csv", &curves_csv(&self.figures, results))
    }
}

fn expert_of(experts: &[Expert], env: EnvId) -> Result<&Expert> {
    experts
        .iter()
        .find(|e| e.env == env)
        .with_context(|| format!("no expert for {}", env.name()))
}

/// One line per run: settings, final evaluation, final batch, time, demonstrations used.
fn runs_csv(results: &[RunResult]) -> String {
    let mut s = String::from(
        "name,group,seed,env,eval_mean,eval_std,eval_episodes,eval_sampled_mean,final_batch_return,disc_epochs,gate_cv_final,train_time_s,demo_indices,dir\n",
    );
    for r in results {
        let epochs: usize = r.log.iter().map(|l| l.disc_epochs).sum();
        let cv = r.log.last().map_or(0.0, |l| cv(&l.gate_load));
        let sampled = r.eval_sampled.as_ref().map(|e| e.mean.to_string());
        let demos: Vec<String> = r.demo_indices.iter().map(|i| i.to_string()).collect();
        let dir = r.dir.file_name().map(|n| n.to_string_lossy().into_owned());
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{},{},{},{},{},{:.1},{},{}",
            r.job.name,
            r.job.group,
            r.job.seed,
            r.job.env().name(),
            r.eval.mean,
            r.eval.std,
            r.eval.episodes,
            sampled.unwrap_or_default(),
            r.final_batch(),
            epochs,
            cv,
            r.train_time_s,
            demos.join(" "),
            dir.unwrap_or_default()
        );
    }
    s
}

fn header(scale: &Scale, what: &str) -> String {
    format!(
        "<!-- written by `gairl experiment`; {} scale, seeds {:?} -->\n\n{what}\n\n",
        scale.mode, scale.seeds
    )
}

const NOTES: &str = "Final: sampled-action evaluation of each seed's final policy. Pooled: mean ± std over all episodes of all seeds. Across seeds: mean ± std of the per-seed means. Holds: seeds whose final training batch reached the Gym threshold (195 on CartPole-v0, -110 on MountainCar-v0).";

/// Writes the aggregates of experiment `name`; returns the files written.
pub fn write(
    name: Name,
    dir: &Path,
    scale: &Scale,
    experts: &[Expert],
    results: &[RunResult],
) -> Result<Vec<String>> {
    let mut out = Written {
        dir,
        files: Vec::new(),
    };
    out.text("runs.csv", &runs_csv(results))?;
    let described = match name {
        Name::Table1 => {
            return table1::write(&mut out, scale, experts, results).map(|()| out.files);
        }
        Name::Options => {
            return options::write(&mut out, scale, experts, results).map(|()| out.files);
        }
        Name::Acrobot => {
            return acrobot::write(&mut out, scale, experts, results).map(|()| out.files);
        }
        Name::Continuous => {
            return continuous::write(&mut out, scale, experts, results).map(|()| out.files);
        }
        Name::Transfer | Name::PolicyOptions => {
            if name == Name::PolicyOptions {
                super::policy_options::write(&mut out, scale, experts, results)?;
            }
            let sources = super::transfer::Sources::of(name).context("no variant runs")?;
            let w = super::transfer::write(&mut out, dir, scale, (results, &sources));
            return w.map(|()| out.files);
        }
        Name::Frames => frames(scale),
        Name::Importance => importance(scale),
        Name::Mountaincar => mountaincar(scale, experts)?,
        Name::Schedule => schedule(scale),
        Name::All => bail!("'all' has no report of its own"),
    };
    described.write(&mut out, scale, experts, results)?;
    Ok(out.files)
}

/// A sweep of one setting on CartPole: one figure per method, one panel per value.
fn sweep(
    methods: &[(Algo, usize)],
    values: impl Fn(Algo) -> Vec<(String, String)>,
    setting: &str,
    title: impl Fn(Algo, usize) -> String,
) -> (Vec<CurveFigure>, Vec<(String, String, String)>) {
    let env = EnvId::CartPoleV0;
    let mut rows = Vec::new();
    let figures = methods
        .iter()
        .map(|&(algo, fig)| {
            let panels = values(algo)
                .into_iter()
                .map(|(label, g)| {
                    rows.push((algo.name().to_string(), label.clone(), g.clone()));
                    let t = format!("{} {setting} = {label}", algo.title());
                    CurvePanel::single(t, env, &g)
                })
                .collect();
            CurveFigure {
                file: format!("fig{fig}-{}.svg", algo.name()),
                title: title(algo, fig),
                columns: 4,
                shared_y: true,
                panels,
            }
        })
        .collect();
    (figures, rows)
}

/// Figures 2-4: each method with windows of n = 1, 2, 4, 8 states.
fn frames(scale: &Scale) -> GroupReport {
    let values = |a: Algo| {
        WINDOWS
            .iter()
            .map(|&n| (n.to_string(), plan::frames_group(a, n)))
            .collect()
    };
    let methods: Vec<(Algo, usize)> = ALGOS.iter().copied().zip(2..).collect();
    let title = |a: Algo, fig: usize| {
        format!(
            "Figure {fig}: {} on CartPole-v0, window n = 1, 2, 4, 8 ({} seeds)",
            a.title(),
            scale.seeds.len()
        )
    };
    let (figures, rows) = sweep(&methods, values, "n", title);
    GroupReport {
        name: "frames",
        heading: "# Figures 2-4: window length n",
        figures,
        rows,
        env: EnvId::CartPoleV0,
        correlations: false,
        md: rows::sweep_md("n"),
        csv: rows::sweep_csv("n"),
        intro: format!(
            "CartPole-v0, {} demos, {}-step batches, {} iterations, importance 0.25.",
            scale.curve_demos, scale.cartpole.batch_steps, scale.curve_iterations
        ),
        after_notes: " Last 10: mean over seeds of the batch mean return over the last 10 iterations.",
    }
}

/// Figures 5-6: MixGan and OptionGan with importance weights 0, 0.1, 0.25, 0.5.
fn importance(scale: &Scale) -> GroupReport {
    let values = |a: Algo| {
        IMPORTANCE
            .iter()
            .map(|&w| (w.to_string(), plan::importance_group(a, w)))
            .collect()
    };
    let methods = [(Algo::Mixgan, 5), (Algo::Optiongan, 6)];
    let title = |a: Algo, fig: usize| {
        format!(
            "Figure {fig}: {} on CartPole-v0, n = 4, importance weight 0, 0.1, 0.25, 0.5 ({} seeds)",
            a.title(),
            scale.seeds.len()
        )
    };
    let (figures, rows) = sweep(&methods, values, "importance", title);
    GroupReport {
        name: "importance",
        heading: "# Figures 5-6: importance weight",
        figures,
        rows,
        env: EnvId::CartPoleV0,
        correlations: false,
        md: rows::sweep_md("Importance"),
        csv: rows::sweep_csv("importance"),
        intro: format!(
            "CartPole-v0, n = 4, {} demos, {}-step batches, {} iterations. The gate load CV is the coefficient of variation of the gate's mean probability per option on the last batch (0 = perfectly balanced), averaged over seeds: the importance term's target.",
            scale.curve_demos, scale.cartpole.batch_steps, scale.curve_iterations
        ),
        after_notes: "",
    }
}

/// Figure 7: each adversarial method's learning curve on MountainCar.
fn mountaincar(scale: &Scale, experts: &[Expert]) -> Result<GroupReport> {
    let env = EnvId::MountainCarV0;
    let t = &scale.mountaincar;
    let (dm, ds) = expert_of(experts, env)?.demos.return_stats();
    let panels = ALGOS
        .iter()
        .map(|a| CurvePanel::single(a.title().into(), env, a.name()))
        .collect();
    Ok(GroupReport {
        name: "mountaincar",
        heading: "# Figure 7: MountainCar-v0",
        figures: vec![CurveFigure {
            file: "fig7-mountaincar.svg".into(),
            title: format!(
                "Figure 7: MountainCar-v0, {} steps per batch, {} seeds",
                t.batch_steps,
                scale.seeds.len()
            ),
            columns: 3,
            shared_y: true,
            panels,
        }],
        rows: ALGOS
            .iter()
            .map(|a| (a.name().into(), String::new(), a.name().into()))
            .collect(),
        env,
        correlations: false,
        md: rows::MOUNTAINCAR_MD.into(),
        csv: Vec::new(),
        intro: format!(
            "{} demos, {}-step batches, {} iterations, importance 0.25, window 4, reward D - 1. Expert demonstrations: {}.",
            t.n_demos,
            t.batch_steps,
            t.iterations,
            stats::pm(dm, ds)
        ),
        after_notes: "",
    })
}

/// Fixed against adaptive schedule, with and without the mutual-information penalty.
fn schedule(scale: &Scale) -> GroupReport {
    let env = EnvId::CartPoleV0;
    let panels = SCHEDULES
        .iter()
        .map(|&(variant, ..)| CurvePanel::single(display_name(variant), env, variant))
        .collect();
    GroupReport {
        name: "schedule",
        heading: "# Update schedule and mutual-information penalty",
        figures: vec![CurveFigure {
            file: "schedule-curves.svg".into(),
            title: format!(
                "Schedules on CartPole-v0: fixed (3 epochs every 6 iterations) vs adaptive, without and with the MI penalty ({} seeds)",
                scale.seeds.len()
            ),
            columns: 2,
            shared_y: true,
            panels,
        }],
        rows: SCHEDULES
            .iter()
            .map(|&(v, ..)| (v.into(), String::new(), v.into()))
            .collect(),
        env,
        correlations: true,
        md: rows::SCHEDULE_MD.into(),
        csv: rows::SCHEDULE_CSV.into(),
        intro: format!(
            "CartPole-v0, {} demos, {}-step batches, {} iterations, window 4, importance 0.25. Fixed: 3 discriminator epochs every 6 TRPO iterations. Adaptive: the paper's section 3.3.3 rule (`Schedule::adaptive()`). MI: mean squared correlation penalty between options, weight {}. The last column is what that penalty minimises, measured on the final reward model over every window of the expert's {} demonstrations (mean over option pairs of the squared Pearson correlation of their outputs D).",
            scale.cartpole.n_demos,
            scale.cartpole.batch_steps,
            scale.schedule_iterations,
            scale.mi_weight,
            scale.recorded_demos,
        ),
        after_notes: " The std across seeds of the final batch is the variance measure asked for.",
    }
}
