//! Aggregation of finished runs: CSV data, SVG figures and Markdown tables.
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

use super::mesh;
use super::plan::{self, ALGOS, IMPORTANCE, Name, SCHEDULES, Scale, WINDOWS};
use super::{Expert, RunResult};
use crate::adversarial::Algo;
use crate::data::eval;
use crate::formats::fsio;
use crate::formats::model;
use crate::formats::plot::{self, Figure, Panel, Series};
use anyhow::{Context, Result, bail};
use gairl_core::env::EnvId;
use std::fmt::Write as _;
use std::path::Path;

/// The paper's Table 1: (environment, [expert, BC, GAIRL, MixGan, OptionGan] as (mean, std)).
pub const PAPER_TABLE1: [(EnvId, [(f64, f64); 5]); 2] = [
    (
        EnvId::CartPoleV0,
        [
            (200.0, 0.0),
            (200.0, 0.0),
            (200.0, 0.0),
            (200.0, 0.0),
            (200.0, 0.0),
        ],
    ),
    (
        EnvId::MountainCarV0,
        [
            (-100.5, 11.6),
            (-111.95, 9.9),
            (-121.68, 11.1),
            (-124.13, 15.4),
            (-121.38, 7.5),
        ],
    ),
];

/// Per-iteration statistics across seeds.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Curve {
    /// Iterations.
    pub x: Vec<f64>,
    /// Mean over seeds.
    pub mean: Vec<f64>,
    /// Population std over seeds.
    pub std: Vec<f64>,
    /// Lowest seed.
    pub min: Vec<f64>,
    /// Highest seed.
    pub max: Vec<f64>,
    /// Seeds.
    pub seeds: usize,
}

/// The curve of the batch mean true return of `runs` (up to the shortest log).
pub fn curve(runs: &[&RunResult]) -> Curve {
    let len = runs.iter().map(|r| r.log.len()).min().unwrap_or(0);
    let mut c = Curve {
        seeds: runs.len(),
        ..Curve::default()
    };
    for i in 0..len {
        let v: Vec<f64> = runs.iter().map(|r| r.log[i].return_mean).collect();
        let (m, s, lo, hi) = eval::stats(&v);
        c.x.push(runs[0].log[i].iteration as f64);
        c.mean.push(m);
        c.std.push(s);
        c.min.push(lo);
        c.max.push(hi);
    }
    c
}

/// Mean ± std over every evaluation episode of every run, and the episode count.
pub fn pooled(runs: &[&RunResult]) -> (f64, f64, usize) {
    let all: Vec<f64> = runs
        .iter()
        .flat_map(|r| r.eval.returns.iter().copied())
        .collect();
    let (m, s, _, _) = eval::stats(&all);
    (m, s, all.len())
}

/// Mean ± std of the per-run evaluation means.
pub fn across_seeds(runs: &[&RunResult]) -> (f64, f64) {
    let v: Vec<f64> = runs.iter().map(|r| r.eval.mean).collect();
    let (m, s, _, _) = eval::stats(&v);
    (m, s)
}

/// Runs whose final batch reaches `threshold`.
pub fn holding(runs: &[&RunResult], threshold: f64) -> usize {
    runs.iter().filter(|r| r.final_batch() >= threshold).count()
}

fn pm(m: f64, s: f64) -> String {
    format!("{m:.1} ± {s:.1}")
}

/// A Markdown table.
pub fn md_table(headers: &[String], rows: &[Vec<String>]) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "| {} |", headers.join(" | "));
    let _ = writeln!(
        s,
        "|{}|",
        headers.iter().map(|_| "---").collect::<Vec<_>>().join("|")
    );
    for r in rows {
        let _ = writeln!(s, "| {} |", r.join(" | "));
    }
    s
}

fn group<'a>(results: &'a [RunResult], g: &str) -> Vec<&'a RunResult> {
    results.iter().filter(|r| r.job.group == g).collect()
}

fn expert_of(experts: &[Expert], env: EnvId) -> Result<&Expert> {
    experts
        .iter()
        .find(|e| e.env == env)
        .with_context(|| format!("no expert for {}", env.name()))
}

/// Reference lines of a learning-curve panel: the demonstrations' mean return and the
/// task's solved threshold.
fn references(experts: &[Expert], env: EnvId) -> Vec<(String, f64)> {
    let mut h = Vec::new();
    if let Ok(e) = expert_of(experts, env) {
        h.push(("expert (demos mean)".to_string(), e.demos.return_stats().0));
    }
    h.push(("solved threshold".to_string(), env.reward_threshold()));
    h
}

/// A method or variant key (`mixgan`, `bc`, `optiongan-adaptive-mi`) as a figure shows it:
/// the paper's names, the rest of the key as words (`OptionGan, adaptive, MI`).
fn display_name(key: &str) -> String {
    key.split('-')
        .map(|part| match part {
            "gairl" => Algo::Gairl.title(),
            "mixgan" => Algo::Mixgan.title(),
            "optiongan" => Algo::Optiongan.title(),
            "bc" => "BC",
            "mi" => "MI",
            other => other,
        })
        .collect::<Vec<_>>()
        .join(", ")
}

fn curve_series(name: &str, c: &Curve) -> Series {
    Series::new(name, c.x.clone(), c.mean.clone()).with_band(c.min.clone(), c.max.clone())
}

fn curve_panel(title: &str, series: Vec<Series>, hlines: Vec<(String, f64)>) -> Panel {
    Panel {
        title: title.into(),
        x_label: "iteration".into(),
        y_label: "true return (mean, min-max band)".into(),
        series,
        hlines,
        y_range: None,
    }
}

fn write_text(dir: &Path, name: &str, text: &str, files: &mut Vec<String>) -> Result<()> {
    fsio::write_atomic(&dir.join(name), text.as_bytes())?;
    files.push(name.into());
    Ok(())
}

fn write_fig(dir: &Path, name: &str, fig: &Figure, files: &mut Vec<String>) -> Result<()> {
    plot::write_svg(&dir.join(name), fig)?;
    files.push(name.into());
    Ok(())
}

/// Long-format CSV of several curves.
fn curves_csv(curves: &[(String, Curve)]) -> String {
    let mut s = String::from("group,iteration,mean,std,min,max,seeds\n");
    for (g, c) in curves {
        for i in 0..c.x.len() {
            let _ = writeln!(
                s,
                "{g},{},{},{},{},{},{}",
                c.x[i], c.mean[i], c.std[i], c.min[i], c.max[i], c.seeds
            );
        }
    }
    s
}

/// One line per run: settings, final evaluation, final batch, time, demonstrations used.
fn runs_csv(results: &[RunResult]) -> String {
    let mut s = String::from(
        "name,group,seed,env,eval_mean,eval_std,eval_episodes,eval_sampled_mean,final_batch_return,disc_epochs,gate_cv_final,train_time_s,demo_indices,dir\n",
    );
    for r in results {
        let epochs: usize = r.log.iter().map(|l| l.disc_epochs).sum();
        let cv = r.log.last().map_or(0.0, |l| cv(&l.gate_load));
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
            r.eval_sampled
                .as_ref()
                .map(|e| e.mean.to_string())
                .unwrap_or_default(),
            r.final_batch(),
            epochs,
            cv,
            r.train_time_s,
            r.demo_indices
                .iter()
                .map(|i| i.to_string())
                .collect::<Vec<_>>()
                .join(" "),
            r.dir
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default()
        );
    }
    s
}

/// Coefficient of variation (population std / mean) of a gate load.
pub fn cv(v: &[f64]) -> f64 {
    if v.len() < 2 {
        return 0.0;
    }
    let (m, s, _, _) = eval::stats(v);
    if m > 0.0 { s / m } else { 0.0 }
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
    let mut files = Vec::new();
    write_text(dir, "runs.csv", &runs_csv(results), &mut files)?;
    match name {
        Name::Table1 => table1(dir, scale, experts, results, &mut files)?,
        Name::Frames => frames(dir, scale, experts, results, &mut files)?,
        Name::Importance => importance(dir, scale, experts, results, &mut files)?,
        Name::Mountaincar => mountaincar(dir, scale, experts, results, &mut files)?,
        Name::Options => options(dir, scale, experts, results, &mut files)?,
        Name::Schedule => schedule(dir, scale, experts, results, &mut files)?,
        Name::All => bail!("'all' has no report of its own"),
    }
    Ok(files)
}

fn table1(
    dir: &Path,
    scale: &Scale,
    experts: &[Expert],
    results: &[RunResult],
    files: &mut Vec<String>,
) -> Result<()> {
    let methods = ["bc", "gairl", "mixgan", "optiongan"];
    let mut csv = String::from(
        "env,method,pooled_mean,pooled_std,episodes,seeds,across_seeds_mean,across_seeds_std,holds,paper_mean,paper_std\n",
    );
    let mut rows = Vec::new();
    let mut rows_seeds = Vec::new();
    let mut rows_paper = Vec::new();
    let mut panels = Vec::new();
    let mut curves = Vec::new();
    for (env, paper) in PAPER_TABLE1 {
        let e = expert_of(experts, env)?;
        let (dm, ds) = e.demos.return_stats();
        let _ = writeln!(
            csv,
            "{},expert,{dm},{ds},{},1,{dm},0,,{},{}",
            env.name(),
            e.demos.episodes.len(),
            paper[0].0,
            paper[0].1
        );
        let mut row = vec![env.gym_id().to_string(), pm(dm, ds)];
        let mut row_s = vec![env.gym_id().to_string(), pm(dm, ds)];
        let mut series = Vec::new();
        for (k, m) in methods.iter().enumerate() {
            let runs = group(results, &plan::table1_group(env, m));
            let (pm_, ps, n) = pooled(&runs);
            let (sm, ss) = across_seeds(&runs);
            let holds = holding(&runs, env.reward_threshold());
            let _ = writeln!(
                csv,
                "{},{m},{pm_},{ps},{n},{},{sm},{ss},{},{},{}",
                env.name(),
                runs.len(),
                if *m == "bc" {
                    String::new()
                } else {
                    holds.to_string()
                },
                paper[k + 1].0,
                paper[k + 1].1
            );
            row.push(pm(pm_, ps));
            let per_seed: Vec<String> =
                runs.iter().map(|r| format!("{:.1}", r.eval.mean)).collect();
            row_s.push(format!("{} ({})", pm(sm, ss), per_seed.join(", ")));
            if *m != "bc" {
                let c = curve(&runs);
                series.push(curve_series(&display_name(m), &c));
                curves.push((format!("{}/{m}", env.name()), c));
            }
        }
        // BC with sampled actions, for comparison with the other methods' protocol.
        let bc = group(results, &plan::table1_group(env, "bc"));
        let sampled: Vec<f64> = bc
            .iter()
            .filter_map(|r| r.eval_sampled.as_ref())
            .flat_map(|e| e.returns.iter().copied())
            .collect();
        let (bm, bs, _, _) = eval::stats(&sampled);
        row.push(pm(bm, bs));
        rows.push(row);
        rows_seeds.push(row_s);
        rows_paper.push(
            std::iter::once(env.gym_id().to_string())
                .chain(paper.iter().map(|&(m, s)| format!("{m} ± {s}")))
                .collect::<Vec<_>>(),
        );
        panels.push(curve_panel(
            &format!(
                "{}: {} it. x {} steps",
                env.gym_id(),
                scale.task(env).iterations,
                scale.task(env).batch_steps
            ),
            series,
            references(experts, env),
        ));
    }
    let h = |extra: &[&str]| -> Vec<String> {
        ["Task", "Expert", "BC", "GAIRL", "MixGan", "OptionGan"]
            .iter()
            .chain(extra)
            .map(|s| s.to_string())
            .collect()
    };
    let cp = &scale.cartpole;
    let mc = &scale.mountaincar;
    let mut md = header(scale, "# Table 1: final true return");
    let _ = write!(
        md,
        "Settings: CartPole-v0 {} demos, {}-step batches, {} iterations; MountainCar-v0 {} demos, {}-step batches, {} iterations; importance 0.25, window 4, {} options. Expert: the {} recorded demonstrations (mean ± std). BC: argmax actions (the authors' protocol), last column sampled.\n\n",
        cp.n_demos,
        cp.batch_steps,
        cp.iterations,
        mc.n_demos,
        mc.batch_steps,
        mc.iterations,
        crate::adversarial::TrainConfig::default().options,
        scale.recorded_demos
    );
    let _ = write!(
        md,
        "## Ours, pooled over seeds\n\n{}\n## Ours, across seeds (per-seed means in brackets)\n\n{}\n## Paper\n\n{}\n{NOTES}\n",
        md_table(&h(&["BC (sampled)"]), &rows),
        md_table(&h(&[]), &rows_seeds),
        md_table(&h(&[]), &rows_paper)
    );
    write_text(dir, "table1.md", &md, files)?;
    write_text(dir, "table1.csv", &csv, files)?;
    write_text(dir, "curves.csv", &curves_csv(&curves), files)?;
    write_fig(
        dir,
        "table1-curves.svg",
        &Figure {
            title: "Table 1 runs: learning curves".into(),
            panels,
            columns: 2,
        },
        files,
    )
}

/// A figure with one panel per setting of one algorithm, and its table row.
struct Sweep<'a> {
    algo: Algo,
    settings: Vec<(String, String)>,
    file: &'a str,
    title: String,
}

/// A sweep's table rows, curves and CSV.
type SweepOut = (Vec<Vec<String>>, Vec<(String, Curve)>, String);

fn sweep(
    dir: &Path,
    experts: &[Expert],
    results: &[RunResult],
    sweeps: &[Sweep<'_>],
    setting_name: &str,
    files: &mut Vec<String>,
) -> Result<SweepOut> {
    let env = EnvId::CartPoleV0;
    let mut rows = Vec::new();
    let mut curves = Vec::new();
    let mut csv = format!(
        "algo,{setting_name},seeds,final_across_seeds_mean,final_across_seeds_std,pooled_mean,pooled_std,holds,last10_mean,gate_cv_final\n"
    );
    for s in sweeps {
        let mut panels = Vec::new();
        for (label, g) in &s.settings {
            let runs = group(results, g);
            let c = curve(&runs);
            let (sm, ss) = across_seeds(&runs);
            let (pm_, ps, _) = pooled(&runs);
            let holds = holding(&runs, env.reward_threshold());
            let tail = c.mean.len().saturating_sub(10);
            let last10 = if c.mean.is_empty() {
                0.0
            } else {
                c.mean[tail..].iter().sum::<f64>() / (c.mean.len() - tail) as f64
            };
            let gate_cv = runs
                .iter()
                .filter_map(|r| r.log.last())
                .map(|l| cv(&l.gate_load))
                .sum::<f64>()
                / runs.len().max(1) as f64;
            let _ = writeln!(
                csv,
                "{},{label},{},{sm},{ss},{pm_},{ps},{holds},{last10},{gate_cv}",
                s.algo.name(),
                runs.len()
            );
            rows.push(vec![
                s.algo.name().to_string(),
                label.clone(),
                pm(sm, ss),
                pm(pm_, ps),
                format!("{holds}/{}", runs.len()),
                format!("{last10:.1}"),
                format!("{gate_cv:.3}"),
            ]);
            panels.push(curve_panel(
                &format!("{} {setting_name} = {label}", s.algo.title()),
                vec![curve_series("mean over seeds", &c)],
                references(experts, env),
            ));
            curves.push((g.clone(), c));
        }
        write_fig(
            dir,
            s.file,
            &Figure {
                title: s.title.clone(),
                panels,
                columns: 4,
            }
            .with_shared_y(),
            files,
        )?;
    }
    Ok((rows, curves, csv))
}

fn sweep_headers(setting: &str) -> Vec<String> {
    [
        "Method",
        setting,
        "Final (across seeds)",
        "Final (pooled)",
        "Holds",
        "Last 10 iterations (batch mean)",
        "Gate load CV (final)",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect()
}

fn frames(
    dir: &Path,
    scale: &Scale,
    experts: &[Expert],
    results: &[RunResult],
    files: &mut Vec<String>,
) -> Result<()> {
    let sweeps: Vec<Sweep<'_>> = ALGOS
        .iter()
        .zip(["fig2-gairl.svg", "fig3-mixgan.svg", "fig4-optiongan.svg"])
        .zip([2, 3, 4])
        .map(|((&algo, file), fig)| Sweep {
            algo,
            settings: WINDOWS
                .iter()
                .map(|&n| (n.to_string(), plan::frames_group(algo, n)))
                .collect(),
            file,
            title: format!(
                "Figure {fig}: {} on CartPole-v0, window n = 1, 2, 4, 8 ({} seeds)",
                algo.title(),
                scale.seeds.len()
            ),
        })
        .collect();
    let (rows, curves, csv) = sweep(dir, experts, results, &sweeps, "n", files)?;
    let mut md = header(scale, "# Figures 2-4: window length n");
    let _ = write!(
        md,
        "CartPole-v0, {} demos, {}-step batches, {} iterations, importance 0.25.\n\n{}\n{NOTES} Last 10: mean over seeds of the batch mean return over the last 10 iterations.\n",
        scale.curve_demos,
        scale.cartpole.batch_steps,
        scale.curve_iterations,
        md_table(&sweep_headers("n"), &rows)
    );
    write_text(dir, "frames.md", &md, files)?;
    write_text(dir, "frames.csv", &csv, files)?;
    write_text(dir, "curves.csv", &curves_csv(&curves), files)
}

fn importance(
    dir: &Path,
    scale: &Scale,
    experts: &[Expert],
    results: &[RunResult],
    files: &mut Vec<String>,
) -> Result<()> {
    let sweeps: Vec<Sweep<'_>> = [Algo::Mixgan, Algo::Optiongan]
        .iter()
        .zip(["fig5-mixgan.svg", "fig6-optiongan.svg"])
        .zip([5, 6])
        .map(|((&algo, file), fig)| Sweep {
            algo,
            settings: IMPORTANCE
                .iter()
                .map(|&w| (w.to_string(), plan::importance_group(algo, w)))
                .collect(),
            file,
            title: format!(
                "Figure {fig}: {} on CartPole-v0, n = 4, importance weight 0, 0.1, 0.25, 0.5 ({} seeds)",
                algo.title(),
                scale.seeds.len()
            ),
        })
        .collect();
    let (rows, curves, csv) = sweep(dir, experts, results, &sweeps, "importance", files)?;
    let mut md = header(scale, "# Figures 5-6: importance weight");
    let _ = write!(
        md,
        "CartPole-v0, n = 4, {} demos, {}-step batches, {} iterations. The gate load CV is the coefficient of variation of the gate's mean probability per option on the last batch (0 = perfectly balanced), averaged over seeds: the importance term's target.\n\n{}\n{NOTES}\n",
        scale.curve_demos,
        scale.cartpole.batch_steps,
        scale.curve_iterations,
        md_table(&sweep_headers("Importance"), &rows)
    );
    write_text(dir, "importance.md", &md, files)?;
    write_text(dir, "importance.csv", &csv, files)?;
    write_text(dir, "curves.csv", &curves_csv(&curves), files)
}

fn mountaincar(
    dir: &Path,
    scale: &Scale,
    experts: &[Expert],
    results: &[RunResult],
    files: &mut Vec<String>,
) -> Result<()> {
    let env = EnvId::MountainCarV0;
    let mut panels = Vec::new();
    let mut curves = Vec::new();
    let mut rows = Vec::new();
    for algo in ALGOS {
        let runs = group(results, algo.name());
        let c = curve(&runs);
        let (sm, ss) = across_seeds(&runs);
        let (pm_, ps, _) = pooled(&runs);
        let best: Vec<String> = runs
            .iter()
            .map(|r| {
                let b = r
                    .log
                    .iter()
                    .map(|l| l.return_mean)
                    .fold(f64::NEG_INFINITY, f64::max);
                format!("{b:.1}")
            })
            .collect();
        rows.push(vec![
            algo.name().to_string(),
            pm(sm, ss),
            pm(pm_, ps),
            format!("{}/{}", holding(&runs, env.reward_threshold()), runs.len()),
            best.join(", "),
        ]);
        panels.push(curve_panel(
            algo.title(),
            vec![curve_series("mean over seeds", &c)],
            references(experts, env),
        ));
        curves.push((algo.name().to_string(), c));
    }
    let t = &scale.mountaincar;
    write_fig(
        dir,
        "fig7-mountaincar.svg",
        &Figure {
            title: format!(
                "Figure 7: MountainCar-v0, {} steps per batch, {} seeds",
                t.batch_steps,
                scale.seeds.len()
            ),
            panels,
            columns: 3,
        }
        .with_shared_y(),
        files,
    )?;
    let e = expert_of(experts, env)?;
    let (dm, ds) = e.demos.return_stats();
    let mut md = header(scale, "# Figure 7: MountainCar-v0");
    let headers: Vec<String> = [
        "Method",
        "Final (across seeds)",
        "Final (pooled)",
        "Holds (≥ -110)",
        "Best batch per seed",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    let _ = write!(
        md,
        "{} demos, {}-step batches, {} iterations, importance 0.25, window 4, reward D - 1. Expert demonstrations: {}.\n\n{}\n{NOTES}\n",
        t.n_demos,
        t.batch_steps,
        t.iterations,
        pm(dm, ds),
        md_table(&headers, &rows)
    );
    write_text(dir, "mountaincar.md", &md, files)?;
    write_text(dir, "curves.csv", &curves_csv(&curves), files)
}

fn options(
    dir: &Path,
    scale: &Scale,
    experts: &[Expert],
    results: &[RunResult],
    files: &mut Vec<String>,
) -> Result<()> {
    let env = EnvId::CartPoleV0;
    let e = expert_of(experts, env)?;
    let d = env.obs_dim();
    let (mut lo, mut hi) = (vec![f64::INFINITY; d], vec![f64::NEG_INFINITY; d]);
    for ep in &e.demos.episodes {
        for s in ep.obs.chunks_exact(d) {
            for k in 0..d {
                lo[k] = lo[k].min(s[k] as f64);
                hi[k] = hi[k].max(s[k] as f64);
            }
        }
    }
    for k in 0..d {
        if hi[k] - lo[k] < 1e-6 {
            lo[k] -= 0.5;
            hi[k] += 0.5;
        }
    }
    let dims = [
        "cart position",
        "cart velocity",
        "pole angle",
        "pole angular velocity",
    ];
    let mut csv =
        String::from("algo,seed,dim,dim_name,value,option,gate_sum,gate_mean,top1_share\n");
    let mut rows = Vec::new();
    for algo in [Algo::Mixgan, Algo::Optiongan] {
        for r in group(results, algo.name()) {
            let spec = model::load(&r.dir.join("model.gairl"))?;
            let Some(reward) = spec.reward else {
                bail!("{}: no reward model", r.dir.display());
            };
            let m = mesh::gate_mesh(&reward.shape, &reward.weights, &lo, &hi, scale.mesh_points)?;
            let omega = reward.shape.options;
            let mut panels = Vec::new();
            for (what, top1) in [
                ("mean gate probability", false),
                ("share of first choices", true),
            ] {
                for (k, dim_name) in dims.iter().enumerate() {
                    let series = (0..omega)
                        .map(|o| {
                            Series::new(
                                format!("option {o}"),
                                m.grid[k].clone(),
                                (0..m.grid[k].len())
                                    .map(|i| {
                                        if top1 {
                                            m.top1[k][i][o]
                                        } else {
                                            m.mean(k, i, o)
                                        }
                                    })
                                    .collect(),
                            )
                        })
                        .collect();
                    panels.push(Panel {
                        title: format!("{dim_name}: {what}"),
                        x_label: dim_name.to_string(),
                        y_label: what.into(),
                        series,
                        hlines: Vec::new(),
                        y_range: Some((0.0, 1.0)),
                    });
                }
            }
            for (k, dim_name) in dims.iter().enumerate() {
                for i in 0..m.grid[k].len() {
                    for o in 0..omega {
                        let _ = writeln!(
                            csv,
                            "{},{},{k},{},{},{o},{},{},{}",
                            algo.name(),
                            r.job.seed,
                            dim_name,
                            m.grid[k][i],
                            m.sum[k][i][o],
                            m.mean(k, i, o),
                            m.top1[k][i][o]
                        );
                    }
                }
            }
            let file = format!("fig8-{}-s{}.svg", algo.name(), r.job.seed);
            write_fig(
                dir,
                &file,
                &Figure {
                    title: format!(
                        "Figure 8: {} (n = 1, seed {}) gate over a {}^4 mesh of the expert's state box; each point averages the other dimensions ({} states)",
                        algo.title(),
                        r.job.seed,
                        scale.mesh_points,
                        m.cell
                    ),
                    panels,
                    columns: 4,
                },
                files,
            )?;
            let overall = m.overall();
            let top = m.overall_top1();
            let used = top.iter().filter(|&&t| t >= 0.05).count();
            rows.push(vec![
                algo.name().to_string(),
                r.job.seed.to_string(),
                pm(r.eval.mean, r.eval.std),
                overall
                    .iter()
                    .map(|v| format!("{v:.2}"))
                    .collect::<Vec<_>>()
                    .join(" / "),
                top.iter()
                    .map(|v| format!("{v:.2}"))
                    .collect::<Vec<_>>()
                    .join(" / "),
                format!("{used} of {omega}"),
                format!("[{file}]({file})"),
            ]);
        }
    }
    let headers: Vec<String> = [
        "Method",
        "Seed",
        "Final return",
        "Mean gate per option",
        "First-choice share per option",
        "Options with ≥ 5 % of first choices",
        "Figure",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    let mut md = header(
        scale,
        "# Figure 8: how the options share CartPole's state space",
    );
    let _ = write!(
        md,
        "Reward models of MixGan and OptionGan with n = 1 (one state per window), trained with the Table 1 CartPole settings. The gate is evaluated on a {p}^4 grid over the box the expert's {n} demonstrations span (position {:.2}..{:.2}, velocity {:.2}..{:.2}, angle {:.3}..{:.3}, angular velocity {:.2}..{:.2}); for each dimension and grid value, the gate's output is summed over the {c} grid states of the other dimensions (`gate_sum` in options.csv) and plotted as the average (`gate_mean` = sum / {c}), and as the share of those states whose first choice is the option.\n\n{}\n",
        lo[0],
        hi[0],
        lo[1],
        hi[1],
        lo[2],
        hi[2],
        lo[3],
        hi[3],
        md_table(&headers, &rows),
        p = scale.mesh_points,
        n = e.demos.episodes.len(),
        c = scale.mesh_points.pow(3),
    );
    write_text(dir, "options.md", &md, files)?;
    write_text(dir, "options.csv", &csv, files)
}

/// Mean squared correlation between the reward options' outputs `D` over every window of
/// the expert's demonstrations (option logits collected here, correlated as in training),
/// for the model of run `r` (`None` without a gate).
fn option_correlation(r: &RunResult, expert: &Expert) -> Result<Option<f64>> {
    let spec = model::load(&r.dir.join("model.gairl"))?;
    let Some(reward) = spec.reward else {
        bail!("{}: no reward model", r.dir.display());
    };
    let shape = reward.shape;
    if !shape.has_gate() {
        return Ok(None);
    }
    let (d, n, omega) = (shape.disc.obs_dim, shape.disc.window, shape.options);
    let windows = crate::adversarial::path_windows(&expert.demos.to_paths(), d, n);
    let mut scratch = vec![0.0f32; shape.scratch_len()];
    let mut logits = Vec::new();
    for w in windows.chunks_exact(n * d) {
        shape.forward(&reward.weights[..], w, &mut scratch)?;
        let (z, _) = shape
            .logits_and_gate(&scratch)
            .ok_or_else(|| anyhow::anyhow!("scratch too short"))?;
        logits.extend_from_slice(z);
    }
    Ok(Some(crate::grad::reward_loss::options_mean_sq_correlation(
        &logits, omega,
    )))
}

fn schedule(
    dir: &Path,
    scale: &Scale,
    experts: &[Expert],
    results: &[RunResult],
    files: &mut Vec<String>,
) -> Result<()> {
    let env = EnvId::CartPoleV0;
    let thr = env.reward_threshold();
    let mut panels = Vec::new();
    let mut curves = Vec::new();
    let mut rows = Vec::new();
    let mut csv = String::from(
        "variant,seeds,final_across_seeds_mean,final_across_seeds_std,pooled_mean,pooled_std,final_batch_mean,final_batch_std,holds,last50_share_at_expert,first_reach_median,disc_epochs_mean,options_corr2_mean\n",
    );
    for (variant, _, _, _) in SCHEDULES {
        let runs = group(results, variant);
        let c = curve(&runs);
        let (sm, ss) = across_seeds(&runs);
        let (pm_, ps, _) = pooled(&runs);
        let finals: Vec<f64> = runs.iter().map(|r| r.final_batch()).collect();
        let (fm, fs, _, _) = eval::stats(&finals);
        let holds = holding(&runs, thr);
        // Share of the last 50 iterations (per seed, then averaged) at the threshold.
        let share = runs
            .iter()
            .map(|r| {
                let tail = &r.log[r.log.len().saturating_sub(50)..];
                tail.iter().filter(|l| l.return_mean >= thr).count() as f64
                    / tail.len().max(1) as f64
            })
            .sum::<f64>()
            / runs.len().max(1) as f64;
        let mut first: Vec<f64> = runs
            .iter()
            .filter_map(|r| {
                r.log
                    .iter()
                    .find(|l| l.return_mean >= thr)
                    .map(|l| l.iteration as f64)
            })
            .collect();
        first.sort_by(f64::total_cmp);
        let first_median = if first.is_empty() {
            "never".to_string()
        } else {
            format!(
                "{} ({} of {} seeds)",
                first[first.len() / 2],
                first.len(),
                runs.len()
            )
        };
        let epochs = runs
            .iter()
            .map(|r| r.log.iter().map(|l| l.disc_epochs).sum::<usize>() as f64)
            .sum::<f64>()
            / runs.len().max(1) as f64;
        let e = expert_of(experts, env)?;
        let corr: Vec<f64> = runs
            .iter()
            .map(|r| option_correlation(r, e))
            .collect::<Result<Vec<_>>>()?
            .into_iter()
            .flatten()
            .collect();
        let corr_mean = (!corr.is_empty()).then(|| corr.iter().sum::<f64>() / corr.len() as f64);
        let _ = writeln!(
            csv,
            "{variant},{},{sm},{ss},{pm_},{ps},{fm},{fs},{holds},{share},{},{epochs},{}",
            runs.len(),
            first
                .get(first.len() / 2)
                .map(|v| v.to_string())
                .unwrap_or_default(),
            corr_mean.map(|v| v.to_string()).unwrap_or_default()
        );
        rows.push(vec![
            variant.to_string(),
            pm(sm, ss),
            pm(fm, fs),
            format!("{holds}/{}", runs.len()),
            format!("{:.0} %", 100.0 * share),
            first_median,
            format!("{epochs:.0}"),
            corr_mean.map_or("–".into(), |v| {
                let per: Vec<String> = corr.iter().map(|c| format!("{c:.3}")).collect();
                format!("{v:.3} ({})", per.join(", "))
            }),
        ]);
        panels.push(curve_panel(
            &display_name(variant),
            vec![curve_series("mean over seeds", &c)],
            references(experts, env),
        ));
        curves.push((variant.to_string(), c));
    }
    write_fig(
        dir,
        "schedule-curves.svg",
        &Figure {
            title: format!(
                "Schedules on CartPole-v0: fixed (3 epochs every 6 iterations) vs adaptive, without and with the MI penalty ({} seeds)",
                scale.seeds.len()
            ),
            panels,
            columns: 2,
        }
        .with_shared_y(),
        files,
    )?;
    let headers: Vec<String> = [
        "Variant",
        "Final eval (across seeds)",
        "Final batch (mean ± std across seeds)",
        "Holds at the end",
        "Last 50 iterations at ≥ 195",
        "First iteration at ≥ 195 (median)",
        "Discriminator epochs (mean)",
        "Options' mean corr² on expert windows (per seed)",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    let mut md = header(scale, "# Update schedule and mutual-information penalty");
    let _ = write!(
        md,
        "CartPole-v0, {} demos, {}-step batches, {} iterations, window 4, importance 0.25. Fixed: 3 discriminator epochs every 6 TRPO iterations. Adaptive: the paper's section 3.3.3 rule (`Schedule::adaptive()`). MI: mean squared correlation penalty between options, weight {}. The last column is what that penalty minimises, measured on the final reward model over every window of the expert's {} demonstrations (mean over option pairs of the squared Pearson correlation of their outputs D).\n\n{}\n{NOTES} The std across seeds of the final batch is the variance measure asked for.\n",
        scale.cartpole.n_demos,
        scale.cartpole.batch_steps,
        scale.schedule_iterations,
        scale.mi_weight,
        scale.recorded_demos,
        md_table(&headers, &rows)
    );
    write_text(dir, "schedule.md", &md, files)?;
    write_text(dir, "schedule.csv", &csv, files)?;
    write_text(dir, "curves.csv", &curves_csv(&curves), files)
}
