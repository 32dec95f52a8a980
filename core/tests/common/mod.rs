//! Shared by the reference replays: finding a vendored reference folder, reading its JSON,
//! and the hex bit patterns its files record.
#![allow(dead_code)]

use std::path::{Path, PathBuf};

use serde_json::Value;

/// The reference folder: `$var` if set, else `fixtures/reference/<folder>` in the
/// repository. A missing folder is a failure, not a skip.
pub fn reference_dir(var: &str, folder: &str) -> PathBuf {
    let dir = match std::env::var_os(var) {
        Some(d) => PathBuf::from(d),
        None => Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../fixtures/reference")
            .join(folder),
    };
    assert!(
        dir.is_dir(),
        "reference folder {} is missing (set {var})",
        dir.display()
    );
    dir
}

/// The JSON file `name` of the folder `dir`.
pub fn read_json(dir: &Path, name: &str) -> Value {
    let path = dir.join(name);
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

pub fn hex64(h: &str) -> u64 {
    u64::from_str_radix(h, 16).unwrap_or_else(|e| panic!("bad hex {h}: {e}"))
}

pub fn hex32(h: &str) -> u32 {
    u32::from_str_radix(h, 16).unwrap_or_else(|e| panic!("bad hex {h}: {e}"))
}

pub fn hex64s(hs: &[String]) -> Vec<u64> {
    hs.iter().map(|h| hex64(h)).collect()
}

pub fn hex32s(hs: &[String]) -> Vec<u32> {
    hs.iter().map(|h| hex32(h)).collect()
}

/// Checks `got == want`, or describes the difference for the failure report.
pub fn same<T: PartialEq + std::fmt::Debug>(what: &str, got: T, want: T) -> Result<(), String> {
    if got == want {
        Ok(())
    } else {
        Err(format!("{what}: got {got:x?}, want {want:x?}"))
    }
}
