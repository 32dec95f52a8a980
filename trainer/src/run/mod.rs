//! What every long-running command shares: its output folder, checkpoints that make it
//! resumable bit for bit, Ctrl-C handling and a progress bar.
//!
//! A run writes `checkpoint.json` atomically after its iterations (after every one but
//! when iterations are short: [`driver::CHECKPOINT_SPACING`]). It holds the resolved
//! configuration, the iteration count and the complete learner state (parameters, baseline,
//! optimiser moments, log rows). Since every random stream is a function of (seed, purpose,
//! iteration, index), continuing from a checkpoint draws exactly what the uninterrupted run
//! would have drawn, so the two end with the same bytes.

pub mod driver;
pub mod target;

use crate::formats::fsio;
use anyhow::{Context, Result, bail};
use indicatif::{ProgressBar, ProgressStyle};
use serde::{Deserialize, Serialize, de::DeserializeOwned};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex, OnceLock};

/// Name of the checkpoint file inside a run folder.
pub const CHECKPOINT: &str = "checkpoint.json";

/// A run's saved state.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Checkpoint<C, S> {
    /// The configuration the run was started with (a resumed run must use the same).
    pub config: C,
    /// Iterations completed.
    pub iteration: u64,
    /// Wall time spent so far, in seconds.
    pub elapsed_s: f64,
    /// Learner state.
    pub state: S,
}

/// Name of the summary a finished run writes into its folder (what the experiment reads
/// as "done").
pub const SUMMARY: &str = "summary.json";

/// Name of the lock file inside a run folder.
pub const LOCK: &str = ".lock";

/// An output folder held by this process: an advisory lock on its `.lock` file. The OS
/// releases it when the process ends, however it ends, so a killed run never blocks the
/// next one.
#[derive(Debug)]
pub struct Lock {
    _file: std::fs::File,
}

/// Creates `out` if needed, locks it for this run, and removes the temporary files that
/// runs killed mid-write left behind (any live writer would hold the lock).
pub fn lock(out: &Path) -> Result<Lock> {
    std::fs::create_dir_all(out)
        .with_context(|| format!("{}: cannot create folder", out.display()))?;
    let path = out.join(LOCK);
    let file = std::fs::OpenOptions::new()
        .create(true)
        .truncate(false)
        .write(true)
        .open(&path)
        .with_context(|| format!("{}: cannot create lock file", path.display()))?;
    // A process that another thread of this one is starting holds a copy of the lock's
    // descriptor until it has started its program, so a run that just ended here can look
    // live for a moment: the lock is tried for up to `LOCK_WAIT` before it is refused.
    let deadline = std::time::Instant::now() + LOCK_WAIT;
    loop {
        match file.try_lock() {
            Ok(()) => break,
            Err(std::fs::TryLockError::WouldBlock) if std::time::Instant::now() < deadline => {
                std::thread::sleep(std::time::Duration::from_millis(10));
            }
            Err(std::fs::TryLockError::WouldBlock) => bail!(
                "{}: another gairl run is writing to this folder; wait for it or choose another --out",
                out.display()
            ),
            Err(std::fs::TryLockError::Error(e)) => {
                return Err(e).with_context(|| format!("{}: cannot lock", path.display()));
            }
        }
    }
    fsio::remove_stale_temporaries(out)?;
    Ok(Lock { _file: file })
}

/// How long [`lock`] keeps trying a folder that another holder has locked.
const LOCK_WAIT: std::time::Duration = std::time::Duration::from_secs(1);

/// The refusal to start a run in a folder that holds one.
pub fn holds_a_run(out: &Path, resumable: bool) -> anyhow::Error {
    let resume = if resumable {
        "pass --resume to continue it, or "
    } else {
        ""
    };
    anyhow::anyhow!(
        "{} already holds a run; {resume}choose another --out",
        out.display()
    )
}

/// Prepares `out` for a run: locks it, refuses to overwrite an existing run unless
/// resuming (with the same configuration, or one that changes only the iterations), and
/// returns the lock (hold it for the run) and the checkpoint to resume from.
pub fn open<C, S>(out: &Path, resume: bool, config: &C) -> Result<(Lock, Option<Checkpoint<C, S>>)>
where
    C: Serialize + DeserializeOwned + PartialEq + std::fmt::Debug,
    S: DeserializeOwned + Resumable<C>,
{
    let ckpt = out.join(CHECKPOINT);
    // Checked before the lock creates the folder, so that the refusal writes nothing.
    if resume && !ckpt.exists() {
        bail!("{}: no checkpoint to resume from", ckpt.display());
    }
    let lock = lock(out)?;
    // Before anything is written, so that Ctrl-C never kills a run mid-write.
    let _ = interrupt_flag();
    if !ckpt.exists() {
        return Ok((lock, None));
    }
    if !resume {
        return Err(holds_a_run(out, true));
    }
    let bytes = std::fs::read(&ckpt).with_context(|| format!("{}: cannot read", ckpt.display()))?;
    let c: Checkpoint<C, S> = parse_checkpoint(&bytes, &ckpt)?;
    if &c.config != config {
        let Some(more) = more_iterations(&c.config, config) else {
            bail!(
                "{}: the run was started with a different configuration; resume with the same settings (saved in {}/config.toml), or change only --iterations to train it longer",
                ckpt.display(),
                out.display()
            );
        };
        if more < c.iteration {
            bail!(
                "{}: the run has done {} iterations; to continue it, --iterations must be at least that (it is {more})",
                ckpt.display(),
                c.iteration
            );
        }
        say(&format!(
            "{}: continuing from iteration {} to {more}",
            out.display(),
            c.iteration
        ));
    }
    Ok((lock, Some(c)))
}

/// `new`'s iteration count if `new` is `old` with only its top-level `iterations` changed.
/// A run may be resumed for more (or fewer, but not fewer than done) iterations than it
/// was started with: no iteration's work depends on the total, so continuing a finished
/// 100-iteration run to 200 gives the bits of a run started with 200.
pub fn more_iterations<C: Serialize>(old: &C, new: &C) -> Option<u64> {
    let (mut old, mut new) = (
        serde_json::to_value(old).ok()?,
        serde_json::to_value(new).ok()?,
    );
    let more = new.get("iterations")?.as_u64()?;
    old.as_object_mut()?.remove("iterations")?;
    new.as_object_mut()?.remove("iterations");
    (old == new).then_some(more)
}

/// Checks a restored iteration count and log length against the configured iterations.
pub fn check_progress(iteration: u64, iterations: u64, log_rows: usize) -> Result<(), String> {
    if iteration > iterations {
        return Err(format!(
            "iteration {iteration} is past the run's {iterations} iterations"
        ));
    }
    if log_rows as u64 != iteration {
        return Err(format!("{log_rows} log rows after {iteration} iterations"));
    }
    Ok(())
}

/// The error of a run whose policy stopped producing finite outputs at iteration `it`
/// (training diverged): it names the run; its checkpoint still holds the last good
/// iteration.
pub fn diverged(out: &Path, it: u64, why: &str) -> anyhow::Error {
    anyhow::anyhow!(
        "{}: training diverged at iteration {it}: {why}",
        out.display()
    )
}

/// A learner state that checks itself against its run's configuration before a resume
/// trusts it.
pub trait Resumable<C> {
    /// Whether the state fits `config` after `iteration` iterations.
    fn check(&self, config: &C, iteration: u64) -> Result<()>;
}

/// Parses a checkpoint held in `bytes` and checks its state against its own
/// configuration; `path` names the file in errors.
pub fn parse_checkpoint<C, S>(bytes: &[u8], path: &Path) -> Result<Checkpoint<C, S>>
where
    C: DeserializeOwned,
    S: DeserializeOwned + Resumable<C>,
{
    let c: Checkpoint<C, S> = fsio::parse_json(bytes, path)?;
    c.state
        .check(&c.config, c.iteration)
        .with_context(|| format!("{}: damaged checkpoint", path.display()))?;
    Ok(c)
}

/// Writes a checkpoint atomically.
pub fn save<C: Serialize, S: Serialize>(out: &Path, c: &Checkpoint<C, S>) -> Result<()> {
    fsio::write_json(&out.join(CHECKPOINT), c)
}

static INTERRUPTED: OnceLock<Arc<AtomicBool>> = OnceLock::new();

/// Exit status of a process stopped by a second Ctrl-C (128 + SIGINT, as shells report).
pub const EXIT_INTERRUPTED: i32 = 130;

/// Installs the Ctrl-C handler (once per process) and returns the flag it sets. Long loops
/// check it between iterations, save, and stop cleanly. The first Ctrl-C says so on stderr;
/// a second one exits at once (the last checkpoint is whole: every write is atomic).
pub fn interrupt_flag() -> Arc<AtomicBool> {
    INTERRUPTED
        .get_or_init(|| {
            let flag = Arc::new(AtomicBool::new(false));
            let f = flag.clone();
            // Failing to install (e.g. a handler already present) only loses clean stops.
            let _ = ctrlc::set_handler(move || {
                if f.swap(true, Ordering::SeqCst) {
                    std::process::exit(EXIT_INTERRUPTED);
                }
                say("stopping after this iteration; Ctrl-C again to stop now");
            });
            flag
        })
        .clone()
}

/// `true` once Ctrl-C was pressed.
pub fn interrupted() -> bool {
    INTERRUPTED.get().is_some_and(|f| f.load(Ordering::SeqCst))
}

/// The progress bars alive, innermost last: messages are printed around the innermost.
static BARS: Mutex<Vec<(u64, ProgressBar)>> = Mutex::new(Vec::new());

/// Numbers the bars, to find one again in [`BARS`].
static NEXT_BAR: AtomicU64 = AtomicU64::new(0);

/// Prints `line` on stderr on a line of its own, above any progress bar.
pub fn say(line: &str) {
    let bar = BARS
        .lock()
        .ok()
        .and_then(|b| b.last().map(|(_, pb)| pb.clone()));
    match bar {
        Some(pb) => pb.suspend(|| eprintln!("{line}")),
        None => eprintln!("{line}"),
    }
}

/// A progress bar that clears itself when dropped, so that nothing printed after it (an
/// error line above all) lands on its line.
pub struct Bar(u64, ProgressBar);

impl std::ops::Deref for Bar {
    type Target = ProgressBar;
    fn deref(&self) -> &ProgressBar {
        &self.1
    }
}

impl Drop for Bar {
    fn drop(&mut self) {
        self.1.finish_and_clear();
        if let Ok(mut bars) = BARS.lock() {
            bars.retain(|(id, _)| *id != self.0);
        }
    }
}

/// A progress bar on stderr (drawn only on a terminal), counting `what`.
pub fn progress(total: u64, what: &str) -> Bar {
    let pb = ProgressBar::new(total);
    let style = ProgressStyle::with_template(&format!("{{spinner}} {what} {{pos}}/{{len}} [{{elapsed_precise}} < {{eta_precise}}] {{wide_bar}} {{msg}}"))
        .unwrap_or_else(|_| ProgressStyle::default_bar());
    pb.set_style(style);
    let id = NEXT_BAR.fetch_add(1, Ordering::SeqCst);
    if let Ok(mut bars) = BARS.lock() {
        bars.push((id, pb.clone()));
    }
    Bar(id, pb)
}

/// The path of a file in a run folder.
pub fn file(out: &Path, name: &str) -> PathBuf {
    out.join(name)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A lock let go of while [`lock`] waits is taken; one held past the wait is refused.
    #[test]
    fn lock_waits_briefly_for_a_holder_to_let_go() {
        let dir = std::env::temp_dir().join(format!("gairl-lock-{}", std::process::id()));
        let held = lock(&dir).unwrap();
        let release = std::thread::spawn(move || {
            std::thread::sleep(std::time::Duration::from_millis(100));
            drop(held);
        });
        let second = lock(&dir).expect("taken once the holder let go");
        release.join().unwrap();
        let t0 = std::time::Instant::now();
        let err = lock(&dir).unwrap_err().to_string();
        assert!(err.contains("another gairl run"), "{err}");
        assert!(t0.elapsed() >= LOCK_WAIT);
        drop(second);
        std::fs::remove_dir_all(dir).unwrap();
    }
}
