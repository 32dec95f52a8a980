//! Outputs must not be inputs or each other: a command that writes over the file it reads
//! destroys it, and two outputs naming one file lose one of them silently.
//!
//! Two names are the same file when their canonical paths agree (a missing file is
//! canonicalised through its folder) or, where both exist, when they share device and inode
//! (hard links).

use anyhow::{Result, bail};
use std::path::{Path, PathBuf};

/// What a command reads and what it writes, each with the flag that named it.
#[derive(Default)]
pub struct Files<'a> {
    inputs: Vec<(&'a str, &'a Path)>,
    outputs: Vec<(&'a str, &'a Path)>,
}

impl<'a> Files<'a> {
    /// An empty set.
    pub fn new() -> Self {
        Files::default()
    }

    /// A file the command reads, named by `flag`.
    pub fn input(mut self, flag: &'a str, path: &'a Path) -> Self {
        self.inputs.push((flag, path));
        self
    }

    /// A file the command writes, named by `flag`.
    pub fn output(mut self, flag: &'a str, path: &'a Path) -> Self {
        self.outputs.push((flag, path));
        self
    }

    /// Refuses any output that is an input or another output.
    pub fn check(&self) -> Result<()> {
        for (i, (flag, out)) in self.outputs.iter().enumerate() {
            let earlier = self.inputs.iter().chain(&self.outputs[..i]);
            for (other_flag, other) in earlier {
                if same_file(out, other) {
                    bail!(
                        "{}: {flag} names the same file as {other_flag}; choose another",
                        out.display()
                    );
                }
            }
        }
        Ok(())
    }
}

/// The absolute, symlink-free form of `p`, also for a file that does not exist yet.
fn canonical(p: &Path) -> Option<PathBuf> {
    if let Ok(c) = p.canonicalize() {
        return Some(c);
    }
    let name = p.file_name()?;
    let dir = p.parent().filter(|d| !d.as_os_str().is_empty());
    let dir = dir.unwrap_or(Path::new(".")).canonicalize().ok()?;
    Some(dir.join(name))
}

/// Whether `a` and `b` name one file.
pub fn same_file(a: &Path, b: &Path) -> bool {
    let canonical_equal = matches!((canonical(a), canonical(b)), (Some(x), Some(y)) if x == y);
    canonical_equal || same_inode(a, b)
}

#[cfg(unix)]
fn same_inode(a: &Path, b: &Path) -> bool {
    use std::os::unix::fs::MetadataExt;
    match (std::fs::metadata(a), std::fs::metadata(b)) {
        (Ok(x), Ok(y)) => x.dev() == y.dev() && x.ino() == y.ino(),
        _ => false,
    }
}

#[cfg(not(unix))]
fn same_inode(_: &Path, _: &Path) -> bool {
    false
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spellings_links_and_missing_files_of_one_file_are_the_same() {
        let d = std::env::temp_dir().join(format!("gairl-outputs-{}", std::process::id()));
        std::fs::create_dir_all(d.join("sub")).unwrap();
        let a = d.join("a.bin");
        std::fs::write(&a, b"x").unwrap();
        assert!(same_file(&a, &d.join("sub/../a.bin")));
        std::fs::hard_link(&a, d.join("link.bin")).unwrap();
        assert!(same_file(&a, &d.join("link.bin")));
        assert!(same_file(&d.join("new.h"), &d.join("sub/../new.h")));
        assert!(!same_file(&a, &d.join("new.h")));
        let (header, again) = (d.join("m.h"), d.join("sub/../m.h"));
        let files = Files::new()
            .input("--model", &a)
            .output("--c-header", &header);
        assert!(files.check().is_ok());
        let files = files.output("--rust", &again);
        let e = files.check().unwrap_err().to_string();
        assert!(e.contains("--rust") && e.contains("--c-header"), "{e}");
        std::fs::remove_dir_all(&d).unwrap();
    }
}
