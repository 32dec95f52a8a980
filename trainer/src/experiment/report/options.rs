//! Figure 8: how the reward options share CartPole's state space, from each MixGan and
//! OptionGan model's gate evaluated on a mesh over the expert's state box.

use super::super::mesh::{self, GateMesh};
use super::super::plan::Scale;
use super::super::{Expert, RunResult};
use super::rows::md_table;
use super::stats::pm;
use super::{Written, header};
use crate::adversarial::Algo;
use crate::formats::model;
use crate::formats::plot::{Figure, Panel, Series};
use anyhow::{Result, bail};
use gairl_core::env::EnvId;
use std::fmt::Write as _;

/// CartPole's state dimensions, as the panels name them.
const DIMS: [&str; 4] = [
    "cart position",
    "cart velocity",
    "pole angle",
    "pole angular velocity",
];

/// The two rows of panels: what is plotted, and whether it is the share of first choices.
const QUANTITIES: [(&str, bool); 2] = [
    ("mean gate probability", false),
    ("share of first choices", true),
];

/// The y range of every panel: probabilities, with room so that 0 and 1 do not sit on
/// the frame.
const PROBABILITY_RANGE: (f64, f64) = (-0.05, 1.05);

/// The Markdown table's headers.
const HEADERS: [&str; 7] = [
    "Method",
    "Seed",
    "Final return",
    "Mean gate per option",
    "First-choice share per option",
    "Options with ≥ 5 % of first choices",
    "Figure",
];

/// Writes one figure per run, `options.md` and `options.csv`.
pub fn write(
    out: &mut Written<'_>,
    scale: &Scale,
    experts: &[Expert],
    results: &[RunResult],
) -> Result<()> {
    let e = super::expert_of(experts, EnvId::CartPoleV0)?;
    let (lo, hi) = state_box(e);
    let mut csv =
        String::from("algo,seed,dim,dim_name,value,option,gate_sum,gate_mean,top1_share\n");
    let mut rows = Vec::new();
    for algo in [Algo::Mixgan, Algo::Optiongan] {
        for r in results.iter().filter(|r| r.job.group == algo.name()) {
            let spec = model::load(&r.dir.join("model.gairl"))?;
            let Some(reward) = spec.reward else {
                bail!("{}: no reward model", r.dir.display());
            };
            let m = mesh::gate_mesh(&reward.shape, &reward.weights, &lo, &hi, scale.mesh_points)?;
            csv.push_str(&mesh_csv(algo, r.job.seed, &m, reward.shape.options));
            let file = format!("fig8-{}-s{}.svg", algo.name(), r.job.seed);
            out.figure(
                &file,
                &mesh_figure(algo, r.job.seed, &m, scale, reward.shape.options),
            )?;
            rows.push(table_row(algo, r, &m, reward.shape.options, &file));
        }
    }
    let headers: Vec<String> = HEADERS.iter().map(|s| s.to_string()).collect();
    let md = header(
        scale,
        "# Figure 8: how the options share CartPole's state space",
    ) + &intro(scale, e, &lo, &hi)
        + &md_table(&headers, &rows);
    out.text("options.md", &(md + "\n"))?;
    out.text("options.csv", &csv)
}

/// The box the expert's demonstrations span, widened where it is flat.
fn state_box(e: &Expert) -> (Vec<f64>, Vec<f64>) {
    let d = e.env.obs_dim();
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
    (lo, hi)
}

/// A run's figure: per dimension, each option's mean gate, then its share of first choices.
fn mesh_figure(algo: Algo, seed: u64, m: &GateMesh, scale: &Scale, omega: usize) -> Figure {
    let mut panels = Vec::new();
    for (what, top1) in QUANTITIES {
        for (k, dim_name) in DIMS.iter().enumerate() {
            let value = |i: usize, o: usize| {
                if top1 {
                    m.top1[k][i][o]
                } else {
                    m.mean(k, i, o)
                }
            };
            let series = (0..omega)
                .map(|o| {
                    let y = (0..m.grid[k].len()).map(|i| value(i, o)).collect();
                    Series::new(format!("option {o}"), m.grid[k].clone(), y)
                })
                .collect();
            panels.push(Panel {
                title: format!("{dim_name}: {what}"),
                x_label: dim_name.to_string(),
                y_label: what.into(),
                series,
                hlines: Vec::new(),
                y_range: Some(PROBABILITY_RANGE),
            });
        }
    }
    Figure {
        title: format!(
            "Figure 8: {} (n = 1, seed {seed}) gate over a {}^4 mesh of the expert's state box; each point averages the other dimensions ({} states)",
            algo.title(),
            scale.mesh_points,
            m.cell
        ),
        panels,
        columns: 4,
    }
}

/// A run's lines of `options.csv`.
fn mesh_csv(algo: Algo, seed: u64, m: &GateMesh, omega: usize) -> String {
    let mut csv = String::new();
    for (k, dim_name) in DIMS.iter().enumerate() {
        for i in 0..m.grid[k].len() {
            for o in 0..omega {
                let _ = writeln!(
                    csv,
                    "{},{seed},{k},{dim_name},{},{o},{},{},{}",
                    algo.name(),
                    m.grid[k][i],
                    m.sum[k][i][o],
                    m.mean(k, i, o),
                    m.top1[k][i][o]
                );
            }
        }
    }
    csv
}

/// A run's row of the Markdown table.
fn table_row(algo: Algo, r: &RunResult, m: &GateMesh, omega: usize, file: &str) -> Vec<String> {
    let shares = |v: &[f64]| {
        v.iter()
            .map(|v| format!("{v:.2}"))
            .collect::<Vec<_>>()
            .join(" / ")
    };
    let top = m.overall_top1();
    let used = top.iter().filter(|&&t| t >= 0.05).count();
    vec![
        algo.name().to_string(),
        r.job.seed.to_string(),
        pm(r.eval.mean, r.eval.std),
        shares(&m.overall()),
        shares(&top),
        format!("{used} of {omega}"),
        format!("[{file}]({file})"),
    ]
}

/// What the figures show, with the state box.
fn intro(scale: &Scale, e: &Expert, lo: &[f64], hi: &[f64]) -> String {
    format!(
        "Reward models of MixGan and OptionGan with n = 1 (one state per window), trained with the Table 1 CartPole settings. The gate is evaluated on a {p}^4 grid over the box the expert's {n} demonstrations span (position {:.2}..{:.2}, velocity {:.2}..{:.2}, angle {:.3}..{:.3}, angular velocity {:.2}..{:.2}); for each dimension and grid value, the gate's output is summed over the {c} grid states of the other dimensions (`gate_sum` in options.csv) and plotted as the average (`gate_mean` = sum / {c}), and as the share of those states whose first choice is the option.\n\n",
        lo[0],
        hi[0],
        lo[1],
        hi[1],
        lo[2],
        hi[2],
        lo[3],
        hi[3],
        p = scale.mesh_points,
        n = e.demos.episodes.len(),
        c = scale.mesh_points.pow(3),
    )
}
