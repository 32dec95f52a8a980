//! The bodies of the fuzz targets in `trainer/fuzz/`, shared with `tests/fuzz_corpus.rs`
//! so that CI replays exactly what the fuzzer runs. Each one hands the bytes to the very
//! function the commands use on a file's contents, and checks what a user would see on
//! bad input: one line that names the file. A panic or a failing assert is a bug.
//!
//! `config_toml` and `checkpoint` read their first byte to choose which kind of file the
//! rest is: for configs, modulo 3, expert, train or bc; for checkpoints, modulo 2, expert
//! or train.

use crate::adversarial::{TrainConfig, TrainState};
use crate::bc::BcConfig;
use crate::cli;
use crate::data::demos::Demos;
use crate::rl::expert::{ExpertConfig, ExpertState};
use crate::run;
use anyhow::Result;
use std::path::Path;

/// The name every fuzzed file goes by in error messages.
pub const NAME: &str = "fuzz-input";

/// `.npz` demonstrations, as `gairl train --demos x.npz` reads them.
pub fn npz(data: &[u8]) -> Result<()> {
    checked(Demos::from_npz_bytes(data, &path("npz")).map(drop))
}

/// JSON demonstrations, as `gairl train --demos x.json` reads them.
pub fn demos_json(data: &[u8]) -> Result<()> {
    checked(Demos::from_json_bytes(data, &path("json")).map(drop))
}

/// A TOML config, parsed and validated as its command does (without flags). Only parse
/// errors name the file: `validate` judges the settings after the flags are applied.
pub fn config_toml(data: &[u8]) -> Result<()> {
    let Some((&kind, text)) = data.split_first() else {
        return Ok(());
    };
    let p = path("toml");
    match kind % 3 {
        0 => {
            let c = checked(cli::expert_config_from_bytes(text, &p, None))?;
            one_line(c.validate().map(drop))
        }
        1 => {
            let c: TrainConfig = checked(cli::config_from_bytes(text, &p))?;
            one_line(c.validate().map(drop))
        }
        _ => {
            let c: BcConfig = checked(cli::config_from_bytes(text, &p))?;
            one_line(c.validate())
        }
    }
}

/// A `checkpoint.json`, parsed and checked as `--resume` does.
pub fn checkpoint(data: &[u8]) -> Result<()> {
    let Some((&kind, json)) = data.split_first() else {
        return Ok(());
    };
    let p = path("json");
    checked(if kind % 2 == 0 {
        run::parse_checkpoint::<ExpertConfig, ExpertState>(json, &p).map(drop)
    } else {
        run::parse_checkpoint::<TrainConfig, TrainState>(json, &p).map(drop)
    })
}

fn path(ext: &str) -> std::path::PathBuf {
    Path::new(NAME).with_extension(ext)
}

/// A refusal must read as one line that names the file, as the CLI prints it.
fn checked<T>(r: Result<T>) -> Result<T> {
    if let Err(e) = &r {
        let line = cli::one_line(e);
        assert!(
            line.contains(NAME),
            "message does not name the file: {line:?}"
        );
    }
    one_line(r)
}

/// A refusal must fit on one line.
fn one_line<T>(r: Result<T>) -> Result<T> {
    if let Err(e) = &r {
        let line = cli::one_line(e);
        assert!(!line.contains('\n'), "message of several lines: {line:?}");
    }
    r
}
