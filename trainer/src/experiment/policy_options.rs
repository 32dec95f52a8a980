//! `gairl experiment policy-options` (issue 18, item 4): do policy options (one policy
//! head per reward option, the reward's gate picking the head that acts) change what
//! OptionGan reaches on Table 1's tasks?
//!
//! Per task and seed the plan ([`super::plan`]) has Table 1's OptionGan run (reused from
//! `DIR/table1/` when finished there) and the same run with `policy_options = separate`
//! and `shared`: same settings, seed and demonstrations, only the policy differs. The
//! report (`policy-options.md`, `.csv`, curves) gives each one's final true return with
//! Table 1's protocol (the runs' own sampled evaluations), how many seeds hold the
//! threshold, the training time, and which heads acted in the evaluation episodes. Those
//! episodes are replayed from the run's `checkpoint.json` (the training state, which holds
//! the reward and the heads together), and must give the summary's returns exactly. On
//! MountainCar-v0 the heads are also mapped over position x velocity
//! ([`super::head_map`]). Then the three methods go through the transfer experiment's
//! protocol in each task's variants ([`super::transfer`]: (b) a fresh policy on each
//! run's frozen reward, (c) each run's policy unchanged; `transfer.md`).

use super::head_map::{self, HeadMap};
use super::plan::{POLICY_OPTIONS, Scale, TABLE1_TASKS, optiongan_method, table1_group};
use super::report::Written;
use super::report::curves::{CurveFigure, CurvePanel, curves_csv, display_name};
use super::report::stats::{across_seeds, holding, pm, pooled};
use super::{Expert, JobKind, RunResult};
use crate::adversarial::{PolicyOptions, TrainConfig, TrainState};
use crate::data::eval;
use crate::data::rollout::Actor;
use crate::formats::fsio;
use crate::formats::grid_plot::{GridFigure, GridPanel};
use crate::run::{CHECKPOINT, Checkpoint};
use anyhow::{Context, Result, bail};
use gairl_core::env::{EnvId, mountaincar};
use std::fmt::Write as _;

/// A step share below this is "not acting" in the heads-used count.
const ACTING: f64 = 0.01;

/// The table's methods: Table 1's OptionGan (no options), then each layout.
fn methods() -> Vec<Option<PolicyOptions>> {
    std::iter::once(None)
        .chain(POLICY_OPTIONS.map(Some))
        .collect()
}

/// What one options run's replayed evaluation showed.
struct HeadUse {
    /// Evaluation steps each head acted in.
    steps: Vec<u64>,
    /// The states of the first evaluation episode, `[T + 1][obs_dim]`.
    first_path: Vec<f32>,
}

impl HeadUse {
    fn shares(&self) -> Vec<f64> {
        let n = self.steps.iter().sum::<u64>().max(1) as f64;
        self.steps.iter().map(|&s| s as f64 / n).collect()
    }

    fn acting(&self) -> usize {
        self.shares().iter().filter(|&&s| s >= ACTING).count()
    }
}

/// One run of the table, with what its options policy did (none for Table 1's).
struct Row<'a> {
    run: &'a RunResult,
    heads: Option<(TrainState, HeadUse)>,
}

fn config(r: &RunResult) -> Result<&TrainConfig> {
    match &r.job.kind {
        JobKind::Irl(c) => Ok(c),
        JobKind::Bc(_) => bail!("{}: not an adversarial run", r.job.name),
    }
}

/// The final state of run `r` from its checkpoint, which must be of its configuration.
fn final_state(r: &RunResult) -> Result<TrainState> {
    let path = r.dir.join(CHECKPOINT);
    let ck: Checkpoint<TrainConfig, TrainState> = fsio::read_json(&path)?;
    if &ck.config != config(r)? || ck.iteration != config(r)?.iterations {
        bail!(
            "{}: not the finished run's checkpoint (other settings or iteration {})",
            path.display(),
            ck.iteration
        );
    }
    Ok(ck.state)
}

/// Replays run `r`'s evaluation with the options policy of `state`: the episodes, streams
/// and sampled actions of its summary, whose returns it must reproduce.
fn head_use(r: &RunResult, state: &TrainState) -> Result<HeadUse> {
    let c = config(r)?;
    let shape = state
        .policy
        .options
        .as_ref()
        .with_context(|| format!("{}: the checkpoint holds no options policy", r.job.name))?;
    let actor = Actor::Options {
        shape,
        params: &state.policy.params,
        reward: (&state.reward.shape, &state.reward.params),
        greedy: false,
    };
    let env = c.env.id();
    let mut heads = HeadUse {
        steps: vec![0; shape.heads],
        first_path: Vec::new(),
    };
    let episodes = (c.eval_episodes, c.seed, false);
    let ev = eval::evaluate_actor_seeing(env, actor, env.n_actions(), episodes, |k, p| {
        for &h in &p.heads {
            if let Some(s) = heads.steps.get_mut(h as usize) {
                *s += 1;
            }
        }
        if k == 0 {
            heads.first_path = p.obs.clone();
        }
    })?;
    if ev.returns != r.eval.returns {
        bail!(
            "{}: the checkpoint's policy does not replay the run's evaluation",
            r.dir.display()
        );
    }
    Ok(heads)
}

/// The runs of `task` with policy options `layout`, in seed order.
fn rows<'a>(
    task: EnvId,
    layout: Option<PolicyOptions>,
    results: &'a [RunResult],
) -> Result<Vec<Row<'a>>> {
    let group = table1_group(task, &optiongan_method(layout));
    results
        .iter()
        .filter(|r| r.job.group == group)
        .map(|run| {
            let heads = match layout {
                None => None,
                Some(_) => {
                    let state = final_state(run)?;
                    let used = head_use(run, &state)?;
                    Some((state, used))
                }
            };
            Ok(Row { run, heads })
        })
        .collect()
}

/// Writes `policy-options.md`, `policy-options.csv`, `curves.csv`,
/// `policy-options-curves.svg` and, per layout, the MountainCar-v0 state map.
pub fn write(
    out: &mut Written<'_>,
    scale: &Scale,
    experts: &[Expert],
    results: &[RunResult],
) -> Result<()> {
    let mut md = intro(scale, results)?;
    let mut csv = String::from(
        "env,method,seed,mean,std,episodes,final_batch,holds,train_time_s,heads_acting,head_step_shares\n",
    );
    let mut maps = String::from("env,method,seed,head,share_of_grid\n");
    for task in TABLE1_TASKS {
        let _ = writeln!(md, "## {}\n", task.gym_id());
        let mut table = Vec::new();
        let mut mapped = Vec::new();
        for layout in methods() {
            let rows = rows(task, layout, results)?;
            table.push(table_row(task, layout, &rows));
            csv_rows(&mut csv, task, layout, &rows);
            if task == EnvId::MountainCarV0
                && let Some(l) = layout
            {
                mapped.push((l, map_rows(&rows, scale)?));
            }
        }
        md.push_str(&super::report::rows::md_table(&headers(), &table));
        md.push('\n');
        for (l, m) in &mapped {
            let file = format!("state-map-{}-{}.svg", task.name(), l.name());
            out.grid_figure(&file, &map_figure(task, *l, m))?;
            map_section(&mut md, &mut maps, task, *l, m, &file);
        }
    }
    md.push_str(NOTES);
    let figure = curve_figure(scale);
    out.text("policy-options.md", &md)?;
    out.text("policy-options.csv", &csv)?;
    out.text("state-map.csv", &maps)?;
    out.text(
        "curves.csv",
        &curves_csv(std::slice::from_ref(&figure), results),
    )?;
    out.curves(&figure, results, experts)
}

fn headers() -> Vec<String> {
    [
        "Method",
        "Final true return, across seeds (per seed)",
        "Pooled episodes",
        "Seeds holding the threshold",
        "Train time per seed (s)",
        "Heads' shares of evaluation steps (pooled)",
        "Heads acting (≥ 1% of steps), per seed",
    ]
    .map(String::from)
    .to_vec()
}

fn table_row(task: EnvId, layout: Option<PolicyOptions>, rows: &[Row<'_>]) -> Vec<String> {
    let runs: Vec<&RunResult> = rows.iter().map(|r| r.run).collect();
    let (m, s) = across_seeds(&runs);
    let per_seed: Vec<String> = runs.iter().map(|r| format!("{:.1}", r.eval.mean)).collect();
    let (pm_, ps, n) = pooled(&runs);
    let times: Vec<f64> = runs.iter().map(|r| r.train_time_s).collect();
    let (tm, ts, _, _) = eval::stats(&times);
    let (shares, acting) = match layout {
        None => ("one policy".to_string(), "1 (one policy)".to_string()),
        Some(_) => {
            let used: Vec<&HeadUse> = rows
                .iter()
                .filter_map(|r| r.heads.as_ref().map(|h| &h.1))
                .collect();
            let pooled = pooled_shares(&used);
            let acting: Vec<String> = used.iter().map(|u| u.acting().to_string()).collect();
            (shares_text(&pooled), acting.join(", "))
        }
    };
    vec![
        display_name(&optiongan_method(layout)),
        format!("{} ({})", pm(m, s), per_seed.join(", ")),
        format!("{} ({n})", pm(pm_, ps)),
        format!(
            "{} of {}",
            holding(&runs, task.reward_threshold()),
            runs.len()
        ),
        format!("{tm:.0} ± {ts:.0}"),
        shares,
        acting,
    ]
}

/// Each head's share of every evaluation step of `used` together.
fn pooled_shares(used: &[&HeadUse]) -> Vec<f64> {
    let omega = used.first().map_or(0, |u| u.steps.len());
    let steps: Vec<u64> = (0..omega)
        .map(|k| used.iter().map(|u| u.steps[k]).sum())
        .collect();
    HeadUse {
        steps,
        first_path: Vec::new(),
    }
    .shares()
}

/// `head 0 62%, head 1 30%, ...`.
fn shares_text(shares: &[f64]) -> String {
    let parts: Vec<String> = shares
        .iter()
        .enumerate()
        .map(|(k, s)| format!("{k}: {:.1}%", 100.0 * s))
        .collect();
    parts.join(", ")
}

fn csv_rows(csv: &mut String, task: EnvId, layout: Option<PolicyOptions>, rows: &[Row<'_>]) {
    let method = optiongan_method(layout);
    for row in rows {
        let r = row.run;
        let holds = u8::from(r.final_batch() >= task.reward_threshold());
        let (acting, shares) = match &row.heads {
            None => (String::new(), String::new()),
            Some((_, u)) => {
                let s: Vec<String> = u.shares().iter().map(f64::to_string).collect();
                (u.acting().to_string(), s.join(" "))
            }
        };
        let _ = writeln!(
            csv,
            "{},{method},{},{},{},{},{},{holds},{:.1},{acting},{shares}",
            task.name(),
            r.job.seed,
            r.eval.mean,
            r.eval.std,
            r.eval.episodes,
            r.final_batch(),
            r.train_time_s,
        );
    }
}

/// Grid points per dimension of the state maps (fewer at the quick scale).
fn map_points(scale: &Scale) -> usize {
    if scale.mode == "quick" { 12 } else { 60 }
}

/// MountainCar-v0's whole state space: position and velocity bounds.
const MOUNTAINCAR_BOX: ((f64, f64), (f64, f64)) = (
    (mountaincar::MIN_POSITION, mountaincar::MAX_POSITION),
    (-mountaincar::MAX_SPEED, mountaincar::MAX_SPEED),
);

/// MountainCar-v0's actions, in index order.
const MOUNTAINCAR_ACTIONS: [&str; 3] = ["push left", "no push", "push right"];

/// Per seed: the seed, the map, and the first evaluation episode's states.
type Mapped = Vec<(u64, HeadMap, Vec<f32>)>;

fn map_rows(rows: &[Row<'_>], scale: &Scale) -> Result<Mapped> {
    rows.iter()
        .filter_map(|row| row.heads.as_ref().map(|h| (row.run, h)))
        .map(|(run, (state, used))| {
            let shape = state.policy.options.as_ref().context("no options policy")?;
            let policy = (shape, &state.policy.params[..]);
            let reward = (&state.reward.shape, &state.reward.params[..]);
            let m = head_map::head_map(policy, reward, MOUNTAINCAR_BOX, map_points(scale))?;
            Ok((run.job.seed, m, used.first_path.clone()))
        })
        .collect()
}

/// Row 1: the selected head per seed; row 2: its greedy action; both with the first
/// evaluation episode's path.
fn map_figure(task: EnvId, layout: PolicyOptions, mapped: &Mapped) -> GridFigure {
    let panel = |seed: u64, m: &HeadMap, path: &[f32], actions: bool| GridPanel {
        title: format!(
            "seed {seed}: {}",
            if actions {
                "greedy action"
            } else {
                "selected head"
            }
        ),
        x: m.x,
        y: m.y,
        nx: m.points,
        cells: if actions {
            m.actions.clone()
        } else {
            m.heads.clone()
        },
        categories: if actions {
            MOUNTAINCAR_ACTIONS.map(String::from).to_vec()
        } else {
            (0..m.omega).map(|k| format!("head {k}")).collect()
        },
        path: path
            .chunks_exact(2)
            .map(|s| (s[0] as f64, s[1] as f64))
            .collect(),
    };
    let mut panels: Vec<GridPanel> = mapped
        .iter()
        .map(|(s, m, p)| panel(*s, m, p, false))
        .collect();
    panels.extend(mapped.iter().map(|(s, m, p)| panel(*s, m, p, true)));
    GridFigure {
        title: format!(
            "{}: OptionGan with policy options ({}): the gate's head and its action over the state space",
            task.gym_id(),
            layout.name()
        ),
        x_label: "position".into(),
        y_label: "velocity".into(),
        columns: mapped.len().max(1),
        panels,
        caption: map_caption(mapped),
    }
}

fn map_caption(mapped: &Mapped) -> String {
    let points = mapped.first().map_or(0, |(_, m, _)| m.points);
    format!(
        "Each cell: the state at its centre ({points} x {points} grid over MountainCar-v0's bounds, position {} to {}, velocity {} to {}). Window choice: the gate reads a window of n states, here the cell's state repeated n times (as at an episode's first step, a car at rest in that state); along a trajectory the window holds the last n states, so the selection there can differ. Top: the head the reward's gate selects (argmax, first on ties). Bottom: that head's most likely action. Line: the states of the first evaluation episode (sampled actions, the run's evaluation stream 0), its start a dot. Evaluated with gairl_core::policy_options::OptionsShape::forward on the run's final checkpoint.",
        MOUNTAINCAR_BOX.0.0, MOUNTAINCAR_BOX.0.1, MOUNTAINCAR_BOX.1.0, MOUNTAINCAR_BOX.1.1
    )
}

/// The map's paragraph in the report and its lines of `state-map.csv`.
fn map_section(
    md: &mut String,
    csv: &mut String,
    task: EnvId,
    layout: PolicyOptions,
    mapped: &Mapped,
    file: &str,
) {
    let _ = writeln!(
        md,
        "### State map, {}: [{file}]({file})\n\nShare of the {} grid states (the state repeated over the gate's window) each head is selected in, per seed:\n",
        layout.name(),
        mapped.first().map_or(0, |(_, m, _)| m.points * m.points)
    );
    let mut rows = Vec::new();
    for (seed, m, _) in mapped {
        let shares = m.head_shares();
        for (k, s) in shares.iter().enumerate() {
            let _ = writeln!(
                csv,
                "{},{},{seed},{k},{s}",
                task.name(),
                optiongan_method(Some(layout))
            );
        }
        rows.push(vec![format!("seed {seed}"), shares_text(&shares)]);
    }
    let h = ["Seed", "Heads' shares of the grid"].map(String::from);
    md.push_str(&super::report::rows::md_table(&h, &rows));
    md.push('\n');
}

fn intro(scale: &Scale, results: &[RunResult]) -> Result<String> {
    let first = results.first().context("no runs")?;
    let c = config(first)?;
    let (cp, mc) = (&scale.cartpole, &scale.mountaincar);
    Ok(format!(
        "<!-- written by `gairl experiment policy-options`; {} scale, seeds {:?} -->\n\n# Policy options on Table 1's tasks (issue 18)\n\nOptionGan with Table 1's settings (CartPole-v0: {} demonstrations, {} iterations of {}-step batches; MountainCar-v0: {} demonstrations, {} iterations of {}-step batches; window n = {}, {} options, importance weight 0.25), and the same runs with policy options: one policy head per reward option, the head acting in a state chosen by the reward's gate (`separate`: {} whole networks; `shared`: one trunk, {} output layers). Same seeds, same demonstrations; only the policy differs. Final true return: each run's sampled-action evaluation ({} episodes on CartPole-v0, {} on MountainCar-v0), as Table 1; across seeds is the mean ± std of the per-seed means. A seed holds the threshold if its final training batch reaches it (195, -110). The heads' shares come from replaying those evaluation episodes with the run's final checkpoint (they reproduce its returns exactly).\n\n",
        scale.mode,
        scale.seeds,
        cp.n_demos,
        cp.iterations,
        cp.batch_steps,
        mc.n_demos,
        mc.iterations,
        mc.batch_steps,
        c.window,
        c.options,
        c.options,
        c.options,
        cp.eval_episodes,
        mc.eval_episodes,
    ))
}

const NOTES: &str = "Notes: Table 1's OptionGan rows are the same runs as in Table 1 (reused from its folder when present, else trained with its exact settings). Train time is the wall time of each run's training (runs shared two cores, two at a time), mean ± std over seeds. The same runs in changed dynamics: [transfer.md](transfer.md).\n";

/// The learning curves: one panel per task, one line per method.
fn curve_figure(scale: &Scale) -> CurveFigure {
    let panels = TABLE1_TASKS
        .iter()
        .map(|&env| {
            let t = scale.task(env);
            let groups: Vec<String> = methods()
                .into_iter()
                .map(|l| table1_group(env, &optiongan_method(l)))
                .collect();
            let groups: Vec<&str> = groups.iter().map(String::as_str).collect();
            let title = format!(
                "{}: {} it. x {} steps",
                env.gym_id(),
                t.iterations,
                t.batch_steps
            );
            CurvePanel::of_groups(title, env, &groups)
        })
        .collect();
    CurveFigure {
        file: "policy-options-curves.svg".into(),
        title: "OptionGan with and without policy options: learning curves".into(),
        columns: 2,
        shared_y: false,
        panels,
    }
}
