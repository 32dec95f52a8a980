//! File output that never leaves a half-written file: everything is written to a temporary
//! file in the same folder, flushed, then renamed over the target (atomic on POSIX).

use anyhow::{Context, Result};
use std::io::{Read, Write};
use std::path::Path;

/// Writes `bytes` to `path` atomically.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let dir = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    std::fs::create_dir_all(dir)
        .with_context(|| format!("{}: cannot create folder", dir.display()))?;
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let tmp = dir.join(format!(".{name}.tmp-{}", std::process::id()));
    let result = (|| -> std::io::Result<()> {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result.with_context(|| format!("{}: cannot write", path.display()))
}

/// Whether `name` is a temporary of [`write_atomic`]: `.NAME.tmp-PID`.
fn is_temporary(name: &str) -> bool {
    let Some((head, pid)) = name.rsplit_once(".tmp-") else {
        return false;
    };
    head.len() > 1
        && head.starts_with('.')
        && !pid.is_empty()
        && pid.bytes().all(|b| b.is_ascii_digit())
}

/// Removes the temporaries of [`write_atomic`] in `dir` that a killed process left behind.
/// Call it only while holding the folder's lock, when no other writer can be at work.
pub fn remove_stale_temporaries(dir: &Path) -> Result<()> {
    let entries =
        std::fs::read_dir(dir).with_context(|| format!("{}: cannot list", dir.display()))?;
    for entry in entries.flatten() {
        if entry.file_name().to_str().is_some_and(is_temporary) {
            let p = entry.path();
            std::fs::remove_file(&p)
                .with_context(|| format!("{}: cannot remove stale temporary", p.display()))?;
        }
    }
    Ok(())
}

/// Serialises `value` as pretty JSON to `path`, atomically.
pub fn write_json<T: serde::Serialize>(path: &Path, value: &T) -> Result<()> {
    let mut text = serde_json::to_string_pretty(value).context("cannot serialise to JSON")?;
    text.push('\n');
    write_atomic(path, text.as_bytes())
}

/// Reads the UTF-8 text of `path`, refusing a file of more than `max` bytes before reading
/// further (so `/dev/zero` or a huge file costs at most `max`). `what` names the kind of
/// file in errors.
pub fn read_text(path: &Path, max: u64, what: &str) -> Result<String> {
    let mut text = String::new();
    std::fs::File::open(path)
        .and_then(|f| f.take(max + 1).read_to_string(&mut text))
        .with_context(|| format!("{}: cannot read {what}", path.display()))?;
    if text.len() as u64 > max {
        anyhow::bail!(
            "{}: larger than the {} MiB limit of a {what} file",
            path.display(),
            max >> 20
        );
    }
    Ok(text)
}

/// Reads JSON from `path` (at most [`crate::limits::MAX_DATA_BYTES`]), naming the file in
/// every error.
pub fn read_json<T: serde::de::DeserializeOwned>(path: &Path) -> Result<T> {
    let text = read_text(path, crate::limits::MAX_DATA_BYTES, "JSON")?;
    parse_json(text.as_bytes(), path)
}

/// Parses JSON held in memory; `path` only names it in errors.
pub fn parse_json<T: serde::de::DeserializeOwned>(bytes: &[u8], path: &Path) -> Result<T> {
    serde_json::from_slice(bytes)
        .with_context(|| format!("{}: not a valid file of this kind", path.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn atomic_write_replaces_and_leaves_no_temp_files() {
        let dir = std::env::temp_dir().join(format!("gairl-fsio-{}", std::process::id()));
        let p = dir.join("a.txt");
        write_atomic(&p, b"one").unwrap();
        write_atomic(&p, b"two").unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), b"two");
        let names: Vec<_> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names.len(), 1);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn only_temporaries_of_atomic_writes_count_as_stale() {
        let dir = std::env::temp_dir().join(format!("gairl-fsio-stale-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let names = [
            ".checkpoint.json.tmp-123",
            ".log.csv.tmp-9",
            "checkpoint.json",
            ".lock",
            "a.tmp-12",
            ".x.tmp-",
            ".x.tmp-12a",
        ];
        for n in names {
            std::fs::write(dir.join(n), b"x").unwrap();
        }
        remove_stale_temporaries(&dir).unwrap();
        let mut left: Vec<String> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().into_string().unwrap())
            .collect();
        left.sort();
        assert_eq!(
            left,
            [
                ".lock",
                ".x.tmp-",
                ".x.tmp-12a",
                "a.tmp-12",
                "checkpoint.json"
            ]
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
