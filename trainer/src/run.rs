//! What every long-running command shares: its output folder, checkpoints that make it
//! resumable bit for bit, Ctrl-C handling and a progress bar.
//!
//! A run writes `checkpoint.json` atomically after every iteration. It holds the resolved
//! configuration, the iteration count and the complete learner state (parameters, baseline,
//! optimiser moments, log rows). Since every random stream is a function of (seed, purpose,
//! iteration, index), continuing from a checkpoint draws exactly what the uninterrupted run
//! would have drawn, so the two end with the same bytes.

use crate::fsio;
use anyhow::{Context, Result, bail};
use indicatif::{ProgressBar, ProgressStyle};
use serde::{Deserialize, Serialize, de::DeserializeOwned};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, OnceLock};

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

/// Prepares `out` for a run: refuses to overwrite an existing run unless resuming, and
/// returns the checkpoint to resume from, if any.
pub fn open<C, S>(out: &Path, resume: bool, config: &C) -> Result<Option<Checkpoint<C, S>>>
where
    C: Serialize + DeserializeOwned + PartialEq + std::fmt::Debug,
    S: DeserializeOwned + Resumable<C>,
{
    let ckpt = out.join(CHECKPOINT);
    if !ckpt.exists() {
        if resume {
            bail!("{}: no checkpoint to resume from", ckpt.display());
        }
        std::fs::create_dir_all(out)
            .with_context(|| format!("{}: cannot create folder", out.display()))?;
        return Ok(None);
    }
    if !resume {
        bail!(
            "{} already holds a run; pass --resume to continue it, or choose another --out",
            out.display()
        );
    }
    let bytes = std::fs::read(&ckpt).with_context(|| format!("{}: cannot read", ckpt.display()))?;
    let c: Checkpoint<C, S> = parse_checkpoint(&bytes, &ckpt)?;
    if &c.config != config {
        bail!(
            "{}: the run was started with a different configuration; resume with the same settings (saved in {}/config.toml)",
            ckpt.display(),
            out.display()
        );
    }
    Ok(Some(c))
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

/// A run logs one row per iteration.
pub fn check_log_len(rows: usize, iteration: u64) -> Result<()> {
    if rows as u64 != iteration {
        bail!("{rows} log rows after {iteration} iterations");
    }
    Ok(())
}

/// Writes a checkpoint atomically.
pub fn save<C: Serialize, S: Serialize>(out: &Path, c: &Checkpoint<C, S>) -> Result<()> {
    fsio::write_json(&out.join(CHECKPOINT), c)
}

static INTERRUPTED: OnceLock<Arc<AtomicBool>> = OnceLock::new();

/// Installs the Ctrl-C handler (once per process) and returns the flag it sets. Long loops
/// check it between iterations, save, and stop cleanly.
pub fn interrupt_flag() -> Arc<AtomicBool> {
    INTERRUPTED
        .get_or_init(|| {
            let flag = Arc::new(AtomicBool::new(false));
            let f = flag.clone();
            // Failing to install (e.g. a handler already present) only loses clean stops.
            let _ = ctrlc::set_handler(move || f.store(true, Ordering::SeqCst));
            flag
        })
        .clone()
}

/// `true` once Ctrl-C was pressed.
pub fn interrupted() -> bool {
    INTERRUPTED.get().is_some_and(|f| f.load(Ordering::SeqCst))
}

/// A progress bar on stderr (drawn only on a terminal), counting `what`.
pub fn progress(total: u64, what: &str) -> ProgressBar {
    let pb = ProgressBar::new(total);
    let style = ProgressStyle::with_template(&format!("{{spinner}} {what} {{pos}}/{{len}} [{{elapsed_precise}} < {{eta_precise}}] {{wide_bar}} {{msg}}"))
        .unwrap_or_else(|_| ProgressStyle::default_bar());
    pb.set_style(style);
    pb
}

/// The path of a file in a run folder.
pub fn file(out: &Path, name: &str) -> PathBuf {
    out.join(name)
}
