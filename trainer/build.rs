//! Records the git commit the trainer is built from (`GAIRL_BUILD_COMMIT`, with `-dirty`
//! when tracked files differ from it), so experiments can say which code made them
//! without anyone setting a variable. Outside a git checkout (or without git) it records
//! "unknown".

use std::path::Path;
use std::process::Command;

fn git(dir: &Path, args: &[&str]) -> Option<String> {
    let out = Command::new("git")
        .arg("-C")
        .arg(dir)
        .args(args)
        .output()
        .ok()?;
    out.status
        .success()
        .then(|| String::from_utf8_lossy(&out.stdout).trim().to_string())
}

fn main() {
    let manifest = std::env::var("CARGO_MANIFEST_DIR").unwrap_or_default();
    let dir = Path::new(&manifest);
    // Rebuild when the commit or the sources that decide a run's results change.
    for src in ["src", "../core/src", "../runtime/src"] {
        println!("cargo:rerun-if-changed={}", dir.join(src).display());
    }
    let Some(commit) = git(dir, &["rev-parse", "HEAD"]) else {
        println!("cargo:rustc-env=GAIRL_BUILD_COMMIT=unknown");
        return;
    };
    for flag in ["--git-dir", "--git-common-dir"] {
        if let Some(g) = git(dir, &["rev-parse", "--path-format=absolute", flag]) {
            for f in ["HEAD", "index", "refs", "packed-refs"] {
                println!("cargo:rerun-if-changed={g}/{f}");
            }
        }
    }
    let dirty =
        git(dir, &["status", "--porcelain", "--untracked-files=no"]).is_some_and(|s| !s.is_empty());
    let suffix = if dirty { "-dirty" } else { "" };
    println!("cargo:rustc-env=GAIRL_BUILD_COMMIT={commit}{suffix}");
}
