//! The `gairl` command line: argument types and what each command does. `main.rs` only
//! parses and dispatches, so tests can drive the same functions. One file per command;
//! this one holds what they share: error lines, reading TOML settings, laying them over an
//! environment's recipe, the defaults `--help` shows, and the check that a run does not
//! overwrite its inputs.

mod bc;
mod demos;
mod eval;
mod expert;
mod export;
mod inspect;
mod quickstart;
mod train;

pub use bc::{BcArgs, bc};
pub use demos::{DemosArgs, demos};
pub use eval::{EvalArgs, eval};
pub use expert::{ExpertArgs, expert, expert_config_from_bytes};
pub use export::{ExportArgs, export};
pub use inspect::inspect;
pub use quickstart::{QuickstartArgs, quickstart};
pub use train::{TrainArgs, train};

use crate::formats::outputs::Files;
use crate::limits;
use crate::run;
use anyhow::{Context, Result, bail};
use serde::Serialize;
use serde::de::DeserializeOwned;
use std::path::{Path, PathBuf};

/// An error and its causes on one line: `outer: inner: root`. Control characters are
/// escaped: messages quote names from the input (JSON keys, zip members, environments),
/// and a newline or a terminal escape among them must not break the line.
pub fn one_line(e: &anyhow::Error) -> String {
    let mut parts: Vec<String> = Vec::new();
    for cause in e.chain() {
        let s = cause.to_string();
        if parts.iter().any(|p| p.contains(&s)) {
            continue;
        }
        // A cause that repeats the context it is wrapped in (`a.npz` then `a.npz: bad`).
        if parts.last().is_some_and(|p| s.starts_with(p.as_str())) {
            parts.pop();
        }
        parts.push(s);
    }
    parts
        .join(": ")
        .chars()
        .map(|c| match c {
            c if c.is_control() => c.escape_default().to_string(),
            c => c.to_string(),
        })
        .collect()
}

/// What a run's target stop did, in one line for the terminal.
fn target_line(t: &crate::run::target::TargetStop) -> String {
    match t.reached_at {
        Some(it) => format!(
            "reached the target {} at iteration {it} (judged on the {})",
            t.target, t.judged_on
        ),
        None => format!(
            "did not reach the target {} (judged on the {})",
            t.target, t.judged_on
        ),
    }
}

/// Reads a TOML config file into `T` (unknown keys are errors), or `T::default()`.
pub fn read_config<T: DeserializeOwned + Default>(path: Option<&Path>) -> Result<T> {
    match path {
        Some(path) => config_from_bytes(&read_config_bytes(path)?, path),
        None => Ok(T::default()),
    }
}

/// The bytes of the config file at `path`, at most [`limits::MAX_TOML_BYTES`] of them.
fn read_config_bytes(path: &Path) -> Result<Vec<u8>> {
    let mut bytes = Vec::new();
    std::fs::File::open(path)
        .and_then(|f| {
            let mut f = std::io::Read::take(f, limits::MAX_TOML_BYTES + 1);
            std::io::Read::read_to_end(&mut f, &mut bytes)
        })
        .with_context(|| format!("{}: cannot read config", path.display()))?;
    if bytes.len() as u64 > limits::MAX_TOML_BYTES {
        bail!(
            "{}: larger than the {} MiB limit of a config file",
            path.display(),
            limits::MAX_TOML_BYTES >> 20
        );
    }
    Ok(bytes)
}

/// Parses the TOML file held in `bytes` into `T`; `path` names it in errors.
pub fn config_from_bytes<T: DeserializeOwned>(bytes: &[u8], path: &Path) -> Result<T> {
    let text = std::str::from_utf8(bytes)
        .map_err(|e| anyhow::anyhow!("{}: not UTF-8 text: {e}", path.display()))?;
    parse_config(path, text)
}

/// Parses the TOML `text` of the file at `path` into `T`, naming the file in errors.
fn parse_config<T: DeserializeOwned>(path: &Path, text: &str) -> Result<T> {
    toml::from_str(text).map_err(|e| {
        anyhow::anyhow!(
            "{}: {}",
            path.display(),
            without_rust_types(e.to_string().trim()).replace('\n', " ")
        )
    })
}

/// serde's "expected struct ValueConfig" names a Rust type; a TOML user wants a table.
fn without_rust_types(message: &str) -> String {
    let mut out = String::with_capacity(message.len());
    let mut rest = message;
    while let Some(i) = rest.find("struct ") {
        out.push_str(&rest[..i]);
        rest = rest[i + "struct ".len()..].trim_start_matches(|c: char| c.is_alphanumeric());
        out.push_str("a table");
    }
    out.push_str(rest);
    out
}

/// Checks `merged` (the file's settings with flags laid over them) with `check`. A problem
/// the file's own settings already have is the file's: the message then names it.
fn validated<T, R>(
    merged: &T,
    file: Option<(&Path, &T)>,
    check: impl Fn(&T) -> Result<R>,
) -> Result<R> {
    check(merged).map_err(|e| match file {
        Some((path, f)) if check(f).is_err_and(|fe| fe.to_string() == e.to_string()) => {
            anyhow::anyhow!("{}: {e}", path.display())
        }
        _ => e,
    })
}

/// The value of the dotted `key` in `table`, as `--help` shows it: a schedule by its kind.
fn shown(table: &toml::Table, key: &str) -> Option<String> {
    let v = match key.split_once('.') {
        Some((head, rest)) => return shown(table.get(head)?.as_table()?, rest),
        None => table.get(key)?,
    };
    Some(match v {
        toml::Value::String(s) => s.clone(),
        toml::Value::Table(t) => t.get("kind")?.as_str()?.to_string(),
        v => v.to_string(),
    })
}

/// `cmd` with `[default: V]` after the help of each flag of `keys`, V from `defaults`.
fn show_defaults(
    mut cmd: clap::Command,
    defaults: &impl Serialize,
    keys: &[(&str, &str)],
) -> clap::Command {
    let Ok(table) = toml::Table::try_from(defaults) else {
        return cmd;
    };
    for (flag, key) in keys {
        if let Some(v) = shown(&table, key) {
            cmd = cmd.mut_arg(*flag, |a| {
                let help = a.get_help().map(ToString::to_string).unwrap_or_default();
                a.help(format!("{help} [default: {v}]"))
            });
        }
    }
    cmd
}

/// The `gairl` command with the defaults of the commands whose flags overlay a config.
pub fn with_defaults(cmd: clap::Command) -> clap::Command {
    cmd.mut_subcommand("train", |c| {
        show_defaults(
            c,
            &crate::adversarial::TrainConfig::default(),
            TrainArgs::KEYS,
        )
    })
}

/// Lays `top` over `base`: tables merge key by key, anything else replaces.
fn overlay(base: &mut toml::Table, top: toml::Table) {
    for (k, v) in top {
        match (base.get_mut(&k), v) {
            (Some(toml::Value::Table(b)), toml::Value::Table(t)) => overlay(b, t),
            (_, v) => {
                base.insert(k, v);
            }
        }
    }
}

/// Files every run folder holds besides its model.
const RUN_FILES: [&str; 6] = [
    "config.toml",
    "log.csv",
    "log.jsonl",
    "curve.svg",
    "summary.json",
    run::CHECKPOINT,
];

/// Refuses a `--demos` file that the run into `out` would overwrite.
fn check_run_inputs(demos: &Path, out: &Path, models: &[&str]) -> Result<()> {
    let outs: Vec<PathBuf> = models
        .iter()
        .chain(&RUN_FILES)
        .map(|f| out.join(f))
        .collect();
    outs.iter()
        .fold(Files::new().input("--demos", demos), |f, p| {
            f.output("--out", p)
        })
        .check()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every flag of `gairl train` but `--reward-form` (whose default depends on the
    /// environment) names a key the default config has, so `--help` shows its default.
    #[test]
    fn train_help_shows_every_default() {
        let table = toml::Table::try_from(crate::adversarial::TrainConfig::default()).unwrap();
        for (flag, key) in TrainArgs::KEYS {
            let v = shown(&table, key);
            assert_eq!(
                v.is_none(),
                *flag == "reward_form",
                "{flag} -> {key}: {v:?}"
            );
        }
        let cmd = with_defaults(clap::Command::new("gairl").subcommand(
            <TrainArgs as clap::Args>::augment_args(clap::Command::new("train")),
        ));
        let train = cmd.find_subcommand("train").unwrap();
        let help = |id: &str| {
            let a = train.get_arguments().find(|a| a.get_id() == id).unwrap();
            a.get_help().unwrap().to_string()
        };
        let d = crate::adversarial::TrainConfig::default();
        let iterations = format!("[default: {}]", d.iterations);
        assert!(
            help("iterations").ends_with(&iterations),
            "{}",
            help("iterations")
        );
        let importance = format!("[default: {:?}]", d.loss.importance_weight);
        assert!(
            help("importance").ends_with(&importance),
            "{}",
            help("importance")
        );
        assert!(
            help("schedule").ends_with("[default: fixed]"),
            "{}",
            help("schedule")
        );
    }
}
