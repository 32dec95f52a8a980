//! Table 1: the final true return of the expert, BC, GAIRL, MixGan and OptionGan on
//! CartPole-v0 and MountainCar-v0, next to the paper's, and the runs' learning curves.

use super::super::plan::{self, ALGOS, Scale};
use super::super::{Expert, RunResult};
use super::curves::{CurveFigure, CurvePanel, curves_csv};
use super::rows::md_table;
use super::stats::{across_seeds, holding, pm, pooled};
use super::{NOTES, Written, expert_of, header};
use crate::data::eval;
use anyhow::Result;
use gairl_core::env::EnvId;
use std::fmt::Write as _;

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

/// The learned methods, in the table's column order (the expert comes first).
const METHODS: [&str; 4] = ["bc", "gairl", "mixgan", "optiongan"];

/// The table's columns after the task.
const HEADERS: [&str; 6] = ["Task", "Expert", "BC", "GAIRL", "MixGan", "OptionGan"];

/// One task's rows of the three Markdown tables and its lines of `table1.csv`.
#[derive(Default)]
struct TaskRows {
    pooled: Vec<String>,
    across_seeds: Vec<String>,
    paper: Vec<String>,
    csv: String,
}

/// Writes `table1.md`, `table1.csv`, `curves.csv` and `table1-curves.svg`.
pub fn write(
    out: &mut Written<'_>,
    scale: &Scale,
    experts: &[Expert],
    results: &[RunResult],
) -> Result<()> {
    let mut csv = String::from(
        "env,method,pooled_mean,pooled_std,episodes,seeds,across_seeds_mean,across_seeds_std,holds,paper_mean,paper_std\n",
    );
    let (mut rows, mut rows_seeds, mut rows_paper) = (Vec::new(), Vec::new(), Vec::new());
    for (env, paper) in PAPER_TABLE1 {
        let t = task_rows(env, &paper, expert_of(experts, env)?, results);
        csv.push_str(&t.csv);
        rows.push(t.pooled);
        rows_seeds.push(t.across_seeds);
        rows_paper.push(t.paper);
    }
    let h = |extra: &[&str]| -> Vec<String> {
        HEADERS.iter().chain(extra).map(|s| s.to_string()).collect()
    };
    let mut md = header(scale, "# Table 1: final true return") + &settings(scale);
    let _ = write!(
        md,
        "## Ours, pooled over seeds\n\n{}\n## Ours, across seeds (per-seed means in brackets)\n\n{}\n## Paper\n\n{}\n{NOTES}\n",
        md_table(&h(&["BC (sampled)"]), &rows),
        md_table(&h(&[]), &rows_seeds),
        md_table(&h(&[]), &rows_paper)
    );
    let figure = [curve_figure(scale)];
    out.text("table1.md", &md)?;
    out.text("table1.csv", &csv)?;
    out.text("curves.csv", &curves_csv(&figure, results))?;
    out.curves(&figure[0], results, experts)
}

/// The learning curves: one panel per task, one line per adversarial method.
fn curve_figure(scale: &Scale) -> CurveFigure {
    let panels = PAPER_TABLE1
        .iter()
        .map(|&(env, _)| {
            let t = scale.task(env);
            let groups: Vec<String> = ALGOS
                .iter()
                .map(|a| plan::table1_group(env, a.name()))
                .collect();
            let groups: Vec<&str> = groups.iter().map(String::as_str).collect();
            CurvePanel::of_groups(
                format!(
                    "{}: {} it. x {} steps",
                    env.gym_id(),
                    t.iterations,
                    t.batch_steps
                ),
                env,
                &groups,
            )
        })
        .collect();
    CurveFigure {
        file: "table1-curves.svg".into(),
        title: "Table 1 runs: learning curves".into(),
        columns: 2,
        shared_y: false,
        panels,
    }
}

/// One task's rows: the expert's demonstrations, then each method (BC with argmax
/// actions, and once more with sampled ones at the end of the pooled row).
fn task_rows(env: EnvId, paper: &[(f64, f64); 5], e: &Expert, results: &[RunResult]) -> TaskRows {
    let (dm, ds) = e.demos.return_stats();
    let mut t = TaskRows::default();
    let _ = writeln!(
        t.csv,
        "{},expert,{dm},{ds},{},1,{dm},0,,{},{}",
        env.name(),
        e.demos.episodes.len(),
        paper[0].0,
        paper[0].1
    );
    t.pooled = vec![env.gym_id().to_string(), pm(dm, ds)];
    t.across_seeds = t.pooled.clone();
    for (k, m) in METHODS.iter().enumerate() {
        let g = plan::table1_group(env, m);
        let runs: Vec<&RunResult> = results.iter().filter(|r| r.job.group == g).collect();
        let (pm_, ps, n) = pooled(&runs);
        let (sm, ss) = across_seeds(&runs);
        let holds = match *m {
            "bc" => String::new(),
            _ => holding(&runs, env.reward_threshold()).to_string(),
        };
        let (paper_m, paper_s) = paper[k + 1];
        let _ = writeln!(
            t.csv,
            "{},{m},{pm_},{ps},{n},{},{sm},{ss},{holds},{paper_m},{paper_s}",
            env.name(),
            runs.len(),
        );
        t.pooled.push(pm(pm_, ps));
        let per_seed: Vec<String> = runs.iter().map(|r| format!("{:.1}", r.eval.mean)).collect();
        t.across_seeds
            .push(format!("{} ({})", pm(sm, ss), per_seed.join(", ")));
    }
    t.pooled.push(bc_sampled(env, results));
    t.paper = std::iter::once(env.gym_id().to_string())
        .chain(paper.iter().map(|&(m, s)| format!("{m} ± {s}")))
        .collect();
    t
}

/// BC evaluated with sampled actions (the other methods' protocol), pooled over seeds.
fn bc_sampled(env: EnvId, results: &[RunResult]) -> String {
    let g = plan::table1_group(env, "bc");
    let sampled: Vec<f64> = results
        .iter()
        .filter(|r| r.job.group == g)
        .filter_map(|r| r.eval_sampled.as_ref())
        .flat_map(|e| e.returns.iter().copied())
        .collect();
    let (bm, bs, _, _) = eval::stats(&sampled);
    pm(bm, bs)
}

/// The settings paragraph.
fn settings(scale: &Scale) -> String {
    let (cp, mc) = (&scale.cartpole, &scale.mountaincar);
    format!(
        "Settings: CartPole-v0 {} demos, {}-step batches, {} iterations; MountainCar-v0 {} demos, {}-step batches, {} iterations; importance 0.25, window 4, {} options. Expert: the {} recorded demonstrations (mean ± std). BC: argmax actions (the authors' protocol), last column sampled.\n\n",
        cp.n_demos,
        cp.batch_steps,
        cp.iterations,
        mc.n_demos,
        mc.batch_steps,
        mc.iterations,
        crate::adversarial::TrainConfig::default().options,
        scale.recorded_demos
    )
}
