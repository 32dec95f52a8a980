//! The one training loop every iterative method runs: open or resume the run folder, take
//! one iteration step at a time, checkpoint (after the first, then spaced by
//! [`CHECKPOINT_SPACING`], and always on a stop or at the end), show progress, stop cleanly
//! on Ctrl-C, and write the logs. A method says only what one iteration does ([`Method`]).

use super::{Checkpoint, Lock, Resumable};
use anyhow::{Context, Result, bail};
use serde::{Serialize, de::DeserializeOwned};
use std::path::Path;
use std::time::{Duration, Instant};

/// A checkpoint after the first is written once the wall time since the last one started
/// is at least this many times what the last one took, so checkpoints take at most about
/// 1/50 of a run. A checkpoint costs milliseconds (JSON of the whole state and an fsync),
/// which iterations of 50 ms paid every time (7% of a CartPole-v1 expert's run on a quiet
/// machine, 13% under load); iterations longer than that are still saved after each one.
/// A run killed without warning loses at most about 50 checkpoints' time of work. Ctrl-C,
/// `stop_after` and the last iteration always save, and resuming from any checkpoint gives
/// the same bits, so the spacing changes no result.
pub const CHECKPOINT_SPACING: u32 = 50;

/// Wall time of a run across resumptions: what earlier sessions spent plus this one's.
#[derive(Debug)]
pub struct Clock {
    before: f64,
    t0: Instant,
}

impl Clock {
    fn new(before: f64) -> Clock {
        Clock {
            before,
            t0: Instant::now(),
        }
    }

    /// Seconds spent on the run so far.
    pub fn seconds(&self) -> f64 {
        self.before + self.t0.elapsed().as_secs_f64()
    }
}

/// An iterative method: its configuration, its learner state (which a checkpoint holds
/// whole), and one iteration step.
pub trait Method {
    /// The run's configuration (a resumed run must be started with the same).
    type Config: Serialize + DeserializeOwned + PartialEq + std::fmt::Debug;
    /// Everything that changes from iteration to iteration.
    type State: Serialize + DeserializeOwned + Resumable<Self::Config>;

    /// The configuration.
    fn config(&self) -> &Self::Config;
    /// Iterations the run takes.
    fn iterations(&self) -> u64;
    /// What the progress bar counts, e.g. `expert iterations`.
    fn label(&self) -> String;
    /// Writes the run's `config.toml` (after the folder is locked, before training).
    fn write_config(&self, out: &Path) -> Result<()>;
    /// The state of a fresh run.
    fn initial_state(&self) -> Self::State;
    /// Checks a restored state beyond [`Resumable`] (e.g. against the inputs).
    fn check_resumed(&self, _state: &Self::State) -> Result<()> {
        Ok(())
    }
    /// Runs iteration `it`, updating `state` (its log row records `clock`); returns the
    /// batch's mean true return for the progress bar.
    fn step(&self, state: &mut Self::State, it: u64, clock: &Clock) -> Result<f64>;
    /// Writes the logs and curves of `state` so far.
    fn write_logs(&self, out: &Path, state: &Self::State) -> Result<()>;
    /// Whether `state` has reached the run's target, so the run ends before its last
    /// iteration (never, by default).
    fn target_reached(&self, _state: &Self::State) -> bool {
        false
    }
    /// Records in the latest log row of `state` the seconds its checkpoint took.
    fn record_checkpoint(&self, _state: &mut Self::State, _seconds: f64) {}
}

/// A run trained to its last iteration; the folder stays locked while `lock` lives.
#[derive(Debug)]
pub struct Trained<S> {
    /// The final learner state.
    pub state: S,
    /// Wall time over all sessions of the run, in seconds.
    pub train_time_s: f64,
    /// Seconds the final logs took to write.
    pub logs_s: f64,
    /// The run folder's lock.
    pub lock: Lock,
}

/// Trains `method` into `out` (continuing from its checkpoint if `resume`), stopping as an
/// interruption would once `stop_after` iterations are done (for tests of resumption).
pub fn train<M: Method>(
    out: &Path,
    method: &M,
    resume: bool,
    stop_after: Option<u64>,
) -> Result<Trained<M::State>> {
    let (lock, restored): (_, Option<Checkpoint<M::Config, M::State>>) =
        super::open(out, resume, method.config())?;
    // `open` has checked the state against the configuration (`Resumable`); the method's
    // own checks come before anything is written, so that a refused resume changes nothing.
    if let Some(c) = &restored {
        method.check_resumed(&c.state)?;
    }
    method.write_config(out)?;
    let (mut it, mut state, before) = match restored {
        Some(c) => (c.iteration, c.state, c.elapsed_s),
        None => (0, method.initial_state(), 0.0),
    };
    let clock = Clock::new(before);
    let total = method.iterations();
    if it > 0 && it < total && !method.target_reached(&state) {
        remove_stale_summary(out)?;
    }
    let pb = super::progress(total, &method.label());
    pb.set_position(it);
    // When the last checkpoint started, and what it took.
    let mut saved: Option<(Instant, Duration)> = None;
    while it < total && !method.target_reached(&state) {
        let mean = method.step(&mut state, it, &clock)?;
        it += 1;
        let stop = super::interrupted() || stop_after.is_some_and(|k| it >= k);
        let last = it >= total || method.target_reached(&state);
        let due = saved.is_none_or(|(at, took)| at.elapsed() >= took * CHECKPOINT_SPACING);
        if stop || last || due {
            let checkpoint = Checkpoint {
                config: method.config(),
                iteration: it,
                elapsed_s: clock.seconds(),
                state: &state,
            };
            let t0 = Instant::now();
            super::save(out, &checkpoint)?;
            let took = t0.elapsed();
            method.record_checkpoint(&mut state, took.as_secs_f64());
            saved = Some((t0, took));
        }
        pb.set_position(it);
        pb.set_message(format!("return {mean:.1}"));
        if stop && it < total {
            drop(pb);
            method.write_logs(out, &state)?;
            bail!("interrupted after iteration {it}; continue with --resume");
        }
    }
    pb.finish_and_clear();
    let train_time_s = clock.seconds();
    let t0 = Instant::now();
    method.write_logs(out, &state)?;
    Ok(Trained {
        state,
        train_time_s,
        logs_s: t0.elapsed().as_secs_f64(),
        lock,
    })
}

/// A finished run trained on past its old budget is unfinished until it writes a new
/// summary: its old one goes before the first new iteration, so that an interruption is
/// not taken for the end (the experiment reads a summary as "done").
fn remove_stale_summary(out: &Path) -> Result<()> {
    let summary = out.join(super::SUMMARY);
    match std::fs::remove_file(&summary) {
        Err(e) if e.kind() != std::io::ErrorKind::NotFound => {
            Err(e).with_context(|| format!("{}: cannot remove", summary.display()))
        }
        _ => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde::Deserialize;

    /// A toy method: iteration `it` logs `it * it`; its log is its whole state.
    struct Squares(u64);

    #[derive(Debug, PartialEq, Serialize, Deserialize)]
    struct Log(Vec<u64>);

    impl Resumable<u64> for Log {
        fn check(&self, _: &u64, iteration: u64) -> Result<()> {
            super::super::check_progress(iteration, u64::MAX, self.0.len())
                .map_err(anyhow::Error::msg)
        }
    }

    impl Method for Squares {
        type Config = u64;
        type State = Log;
        fn config(&self) -> &u64 {
            &self.0
        }
        fn iterations(&self) -> u64 {
            self.0
        }
        fn label(&self) -> String {
            "squares".into()
        }
        fn write_config(&self, out: &Path) -> Result<()> {
            crate::formats::fsio::write_atomic(&out.join("config.toml"), b"n = 5\n")
        }
        fn initial_state(&self) -> Log {
            Log(Vec::new())
        }
        fn step(&self, state: &mut Log, it: u64, _: &Clock) -> Result<f64> {
            state.0.push(it * it);
            Ok(it as f64)
        }
        fn write_logs(&self, out: &Path, state: &Log) -> Result<()> {
            crate::formats::fsio::write_json(&out.join("log.json"), state)
        }
    }

    /// Interrupted after 2 of 5 iterations and resumed, a run ends with the state and
    /// checkpoint of an uninterrupted one; a second start into its folder is refused.
    #[test]
    fn an_interrupted_run_resumes_to_the_same_end() {
        let tmp = std::env::temp_dir().join(format!("gairl-driver-{}", std::process::id()));
        let (whole, cut) = (tmp.join("whole"), tmp.join("cut"));
        let _ = std::fs::remove_dir_all(&tmp);
        let end = train(&whole, &Squares(5), false, None).unwrap().state;
        assert_eq!(end, Log(vec![0, 1, 4, 9, 16]));
        let e = train(&cut, &Squares(5), false, Some(2)).unwrap_err();
        assert_eq!(
            e.to_string(),
            "interrupted after iteration 2; continue with --resume"
        );
        let logged: Log = crate::formats::fsio::read_json(&cut.join("log.json")).unwrap();
        assert_eq!(logged, Log(vec![0, 1]));
        assert!(train(&cut, &Squares(5), false, None).is_err());
        let resumed = train(&cut, &Squares(5), true, None).unwrap().state;
        assert_eq!(resumed, end);
        let ckpt = |d: &Path| {
            let c: Checkpoint<u64, Log> =
                crate::formats::fsio::read_json(&d.join(super::super::CHECKPOINT)).unwrap();
            (c.config, c.iteration, c.state)
        };
        assert_eq!(ckpt(&cut), ckpt(&whole));
        let _ = std::fs::remove_dir_all(&tmp);
    }
}
