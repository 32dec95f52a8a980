//! The Acrobot-v1 experiment's report (issue 12): each seed's TRPO expert, GAIRL, MixGan
//! and OptionGan from 20 of that expert's demonstrations, each run against its own
//! expert's return, the learning curves, and how long each takes to reach a batch mean
//! of -100 (Acrobot-v1's solved threshold) against the expert's training.

use super::super::plan::{ALGOS, Scale};
use super::super::{Expert, RunResult};
use super::curves::{CURVES_HEADER, CurveFigure, CurvePanel, display_name};
use super::expert_logs::{self, LoggedExpert};
use super::rows::{self, GroupRow, md_table};
use super::stats::pm;
use super::{Written, header};
use anyhow::Result;
use gairl_core::env::EnvId;
use std::fmt::Write as _;

/// The expert target of issue 12: rl-baselines3-zoo's TRPO reaches -83.1 ± 18.6.
const EXPERT_TARGET: f64 = -85.0;

/// When a run's batch mean first reached the threshold.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Reach {
    /// Iteration (0-based).
    iteration: u64,
    /// Environment steps sampled up to and including that iteration's batch.
    steps: usize,
    /// Wall time at the end of that iteration, seconds.
    wall_s: f64,
}

/// One training log as the reach needs it: (iteration, batch steps, wall time, batch mean).
type Progress = Vec<(u64, usize, f64, f64)>;

/// The first iteration of `log` whose batch mean is at least `threshold`.
fn first_reach(log: &Progress, threshold: f64) -> Option<Reach> {
    let mut steps = 0;
    for &(iteration, batch, wall_s, mean) in log {
        steps += batch;
        if mean >= threshold {
            return Some(Reach {
                iteration,
                steps,
                wall_s,
            });
        }
    }
    None
}

fn run_progress(r: &RunResult) -> Progress {
    r.log
        .iter()
        .map(|l| (l.iteration, l.steps, l.wall_time_s, l.return_mean))
        .collect()
}

impl LoggedExpert<'_> {
    fn progress(&self) -> Progress {
        self.log
            .iter()
            .map(|l| (l.iteration, l.steps, l.wall_time_s, l.return_mean))
            .collect()
    }
}

/// Writes `acrobot.md`, `acrobot.csv`, `reach.csv`, `curves.csv` and `acrobot-curves.svg`.
pub fn write(
    out: &mut Written<'_>,
    scale: &Scale,
    experts: &[Expert],
    results: &[RunResult],
) -> Result<()> {
    let env = EnvId::AcrobotV1;
    let logged = expert_logs::read(experts, env)?;
    let rows = ALGOS
        .iter()
        .map(|a| {
            GroupRow::new(
                a.name(),
                "",
                a.name(),
                results,
                env.reward_threshold(),
                None,
            )?
            .with_experts(experts)
        })
        .collect::<Result<Vec<_>>>()?;
    let md = format!(
        "{}{}## Experts\n\n{}\n## The methods against their own expert\n\n{}\n## Time to a batch mean of -100\n\n{}\n{NOTES}\n",
        header(scale, "# Acrobot-v1: expert, GAIRL, MixGan and OptionGan"),
        settings(scale),
        expert_table(&logged, env.reward_threshold()),
        rows::markdown(&rows::ACROBOT_MD, &rows),
        reach_table(&logged, &rows, env.reward_threshold()),
    );
    out.text("acrobot.md", &md)?;
    out.text("acrobot.csv", &rows::csv(&rows::ACROBOT_CSV, &rows))?;
    out.text(
        "reach.csv",
        &reach_csv(&logged, &rows, env.reward_threshold()),
    )?;
    // The expert's panel first, then the methods' on the same y range.
    let figure = curve_figure(scale);
    let (fig, lines) =
        expert_logs::figure_with_experts(&figure, &logged, "expert", experts, results);
    out.text("curves.csv", &(CURVES_HEADER.to_string() + &lines))?;
    out.figure(&figure.file, &fig)
}

/// The methods' panels (the expert's is added by [`write`]).
fn curve_figure(scale: &Scale) -> CurveFigure {
    let env = EnvId::AcrobotV1;
    let panels = ALGOS
        .iter()
        .map(|a| CurvePanel::single(a.title().into(), env, a.name()))
        .collect();
    CurveFigure {
        file: "acrobot-curves.svg".into(),
        title: format!(
            "Acrobot-v1: batch true return per iteration, {} seeds ({} demos, {}-step batches)",
            scale.seeds.len(),
            scale.acrobot.n_demos,
            scale.acrobot.batch_steps
        ),
        columns: 2,
        shared_y: false,
        panels,
    }
}

fn settings(scale: &Scale) -> String {
    let t = &scale.acrobot;
    let baseline = |b| match b {
        crate::rl::pg::BaselineKind::Mlp => "an MLP",
        _ => "the linear",
    };
    let methods = crate::adversarial::TrainConfig::for_env(EnvId::AcrobotV1).policy;
    format!(
        "Settings: one TRPO expert per seed ({} iterations of {}-step batches, {} baseline, GAE lambda {}, entropy bonus {}, the policy of the best batch kept, evaluated over {} episodes), {} demonstrations recorded from it with the seed (sampled actions); GAIRL, MixGan and OptionGan from those demonstrations' states with the same seed: {} iterations of {}-step batches, window 4, importance 0.25, the expert's policy side ({} baseline, GAE lambda {}, entropy bonus {}), evaluated over {} episodes. The target of issue 12: experts ≥ {EXPERT_TARGET} (rl-baselines3-zoo's TRPO: -83.1 ± 18.6 after 100k steps, with observation normalisation) and the methods within 10% of the expert.\n\n",
        t.expert.iterations,
        t.expert.batch_steps,
        baseline(t.expert.policy.baseline),
        t.expert.policy.gae_lambda,
        t.expert.policy.trpo.entropy_coef,
        t.expert.eval_episodes,
        t.n_demos,
        t.iterations,
        t.batch_steps,
        baseline(methods.baseline),
        methods.gae_lambda,
        methods.trpo.entropy_coef,
        t.eval_episodes,
    )
}

fn reach_cell(r: Option<Reach>) -> String {
    r.map_or("never".into(), |r| {
        format!("{} ({} steps, {:.0} s)", r.iteration, r.steps, r.wall_s)
    })
}

fn expert_table(logged: &[LoggedExpert<'_>], threshold: f64) -> String {
    let headers = [
        "Seed",
        "Expert (final)",
        "Demonstrations",
        "≥ -85",
        "Kept iteration",
        "First batch ≥ -100: iteration (env steps, wall s)",
    ]
    .map(String::from);
    let rows: Vec<Vec<String>> = logged
        .iter()
        .map(|l| {
            let e = l.expert;
            let ev = &e.summary.eval;
            let (dm, ds) = e.demos.return_stats();
            vec![
                e.config.seed.to_string(),
                format!("{} ({} episodes)", pm(ev.mean, ev.std), ev.episodes),
                format!("{} ({})", pm(dm, ds), e.demos.episodes.len()),
                if ev.mean >= EXPERT_TARGET {
                    "yes"
                } else {
                    "no"
                }
                .into(),
                e.summary.kept_iteration.to_string(),
                reach_cell(first_reach(&l.progress(), threshold)),
            ]
        })
        .collect();
    let met = logged
        .iter()
        .filter(|l| l.expert.summary.eval.mean >= EXPERT_TARGET)
        .count();
    format!(
        "{}\nExperts at ≥ {EXPERT_TARGET}: {met} of {}.\n",
        md_table(&headers, &rows),
        logged.len()
    )
}

/// Per seed: each method's reach and its own expert's (the expert of the same seed).
fn reaches<'a>(
    logged: &'a [LoggedExpert<'_>],
    row: &'a GroupRow<'_>,
    threshold: f64,
) -> impl Iterator<Item = (&'a RunResult, Option<Reach>, Option<Reach>)> + 'a {
    row.runs.iter().map(move |r| {
        let own = logged
            .iter()
            .find(|l| l.expert.key() == r.job.expert)
            .and_then(|l| first_reach(&l.progress(), threshold));
        (*r, first_reach(&run_progress(r), threshold), own)
    })
}

/// The methods' env steps to -100 over their expert's, per seed where both got there.
fn step_ratios(logged: &[LoggedExpert<'_>], row: &GroupRow<'_>, threshold: f64) -> Vec<f64> {
    reaches(logged, row, threshold)
        .filter_map(|(_, m, e)| Some(m?.steps as f64 / e?.steps as f64))
        .collect()
}

fn reach_table(logged: &[LoggedExpert<'_>], rows: &[GroupRow<'_>], threshold: f64) -> String {
    let headers = [
        "Run",
        "Per seed: iteration (env steps, wall s)",
        "Env steps over its expert's (mean; per seed)",
    ]
    .map(String::from);
    let expert: Vec<String> = logged
        .iter()
        .map(|l| reach_cell(first_reach(&l.progress(), threshold)))
        .collect();
    let mut table = vec![vec!["TRPO expert".into(), expert.join("; "), "1".into()]];
    for row in rows {
        let per: Vec<String> = reaches(logged, row, threshold)
            .map(|(_, m, _)| reach_cell(m))
            .collect();
        let ratios = step_ratios(logged, row, threshold);
        let mean = ratios.iter().sum::<f64>() / ratios.len().max(1) as f64;
        let list: Vec<String> = ratios.iter().map(|v| format!("{v:.2}")).collect();
        let ratio = if ratios.is_empty() {
            "–".into()
        } else {
            format!("{mean:.2} ({})", list.join(", "))
        };
        table.push(vec![display_name(&row.key), per.join("; "), ratio]);
    }
    md_table(&headers, &table)
}

/// One line per expert and per run: final return, its expert's, and when it reached -100.
fn reach_csv(logged: &[LoggedExpert<'_>], rows: &[GroupRow<'_>], threshold: f64) -> String {
    let mut s = String::from(
        "run,seed,eval_mean,eval_episodes,expert_eval_mean,reach_iteration,reach_steps,reach_wall_s,expert_reach_steps\n",
    );
    let cells = |r: Option<Reach>| {
        r.map_or(",,".to_string(), |r| {
            format!("{},{},{}", r.iteration, r.steps, r.wall_s)
        })
    };
    let steps = |r: Option<Reach>| r.map(|r| r.steps.to_string()).unwrap_or_default();
    for l in logged {
        let (ev, reach) = (
            &l.expert.summary.eval,
            first_reach(&l.progress(), threshold),
        );
        let _ = writeln!(
            s,
            "expert,{},{},{},{},{},{}",
            l.expert.config.seed,
            ev.mean,
            ev.episodes,
            ev.mean,
            cells(reach),
            steps(reach)
        );
    }
    for row in rows {
        for ((r, m, e), own) in reaches(logged, row, threshold).zip(&row.expert_means) {
            let _ = writeln!(
                s,
                "{},{},{},{},{own},{},{}",
                r.job.group,
                r.job.seed,
                r.eval.mean,
                r.eval.episodes,
                cells(m),
                steps(e)
            );
        }
    }
    s
}

const NOTES: &str = "Final: sampled-action evaluation of each seed's final policy (the expert: the kept policy). Across seeds: mean ± std of the per-seed means. Ratio: a run's final mean over its own expert's (returns are negative: above 1 is worse); within 10%: |run − expert| ≤ 0.1 |expert|. Reach: the first iteration whose training batch's mean true return is ≥ -100, with the environment steps sampled until then; the adversarial runs start from a random policy too, but learn from a trained expert's demonstrations, whose training steps they do not count. Wall times are on a shared machine.";
