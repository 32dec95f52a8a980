//! Which instruction set the batched kernels run on: the portable build (SSE2 on x86_64,
//! two f64 lanes) or AVX2 (four), chosen once per process. The only module of the trainer
//! with `unsafe`.
//!
//! A kernel is one Rust source, a [`Kernel`] whose `run` is `#[inline(always)]` down to
//! its innermost loop. [`run_on`] calls it either directly (the portable build) or through
//! a `#[target_feature(enable = "avx2")]` entry, into which the whole body is inlined, so
//! the compiler vectorises the same sums four lanes wide. Neither path enables `fma`, and
//! the compiler never reassociates or contracts floating-point operations on its own: each
//! output keeps its sum's order and its roundings, vectorisation only ever computes
//! independent outputs side by side, so both paths give the same bits (the tests in
//! [`crate::grad::linalg`] and `tests/cpu_paths.rs` check it).
//!
//! The path is [`CpuPath::best`] available unless `GAIRL_CPU` (`auto`, `portable` or
//! `avx2`) or the command line's `--cpu` ([`choose`]) asks otherwise; [`with_path`] overrides
//! it on one thread (tests, benchmarks). Targets other than x86 compile the portable path
//! only.

use serde::{Deserialize, Serialize};
use std::cell::Cell;
use std::sync::OnceLock;

/// The environment variable that chooses the path: `auto`, `portable` or `avx2`.
pub const ENV_VAR: &str = "GAIRL_CPU";

/// An instruction set the kernels can run on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum CpuPath {
    /// The target's baseline build (SSE2 on x86_64), available everywhere.
    Portable,
    /// The same kernels compiled with AVX2 (x86 CPUs that have it; never with FMA).
    Avx2,
}

impl CpuPath {
    /// Every path, portable first.
    pub const ALL: [CpuPath; 2] = [CpuPath::Portable, CpuPath::Avx2];

    /// The name `GAIRL_CPU`, `--cpu` and the summaries use.
    pub fn name(self) -> &'static str {
        match self {
            CpuPath::Portable => "portable",
            CpuPath::Avx2 => "avx2",
        }
    }

    /// Whether this CPU (and its operating system) can run the path.
    pub fn available(self) -> bool {
        match self {
            CpuPath::Portable => true,
            CpuPath::Avx2 => avx2_detected(),
        }
    }

    /// The widest path this CPU runs.
    pub fn best() -> CpuPath {
        if CpuPath::Avx2.available() {
            CpuPath::Avx2
        } else {
            CpuPath::Portable
        }
    }

    /// The path a request names: `auto` is [`CpuPath::best`]; a path this CPU lacks is an
    /// error.
    ///
    /// ```
    /// use gairl_trainer::grad::cpu::CpuPath;
    /// assert_eq!(CpuPath::request("portable"), Ok(CpuPath::Portable));
    /// assert_eq!(CpuPath::request("auto"), Ok(CpuPath::best()));
    /// assert!(CpuPath::request("avx512").is_err());
    /// ```
    pub fn request(name: &str) -> Result<CpuPath, String> {
        let path = match name {
            "auto" => return Ok(CpuPath::best()),
            "portable" => CpuPath::Portable,
            "avx2" => CpuPath::Avx2,
            other => {
                return Err(format!(
                    "unknown CPU path {other:?} (expected auto, portable or avx2)"
                ));
            }
        };
        if path.available() {
            Ok(path)
        } else {
            Err(format!("this CPU cannot run the {} path", path.name()))
        }
    }
}

#[cfg(any(target_arch = "x86_64", target_arch = "x86"))]
fn avx2_detected() -> bool {
    std::is_x86_feature_detected!("avx2")
}

#[cfg(not(any(target_arch = "x86_64", target_arch = "x86")))]
fn avx2_detected() -> bool {
    false
}

/// The process's path, once chosen.
static CHOSEN: OnceLock<CpuPath> = OnceLock::new();

thread_local! {
    /// [`with_path`]'s override on this thread.
    static OVERRIDE: Cell<Option<CpuPath>> = const { Cell::new(None) };
}

/// Chooses the process's path from `flag` (the command line's `--cpu`), else from
/// `GAIRL_CPU`, else `auto`, and returns it. An unknown name, a path this CPU lacks, or a
/// second choice different from the first is an error (and changes nothing).
pub fn choose(flag: Option<&str>) -> Result<CpuPath, String> {
    let (name, source) = match flag {
        Some(f) => (f.to_string(), "--cpu"),
        None => match std::env::var(ENV_VAR) {
            Ok(v) => (v, ENV_VAR),
            Err(std::env::VarError::NotPresent) => ("auto".to_string(), ENV_VAR),
            Err(std::env::VarError::NotUnicode(_)) => {
                return Err(format!("{ENV_VAR}: not UTF-8 text"));
            }
        },
    };
    let path = CpuPath::request(&name).map_err(|e| format!("{source}: {e}"))?;
    let now = *CHOSEN.get_or_init(|| path);
    if now == path {
        Ok(path)
    } else {
        Err(format!(
            "{source}: the CPU path is already {} in this process",
            now.name()
        ))
    }
}

/// The path the kernels run on: [`with_path`]'s on this thread, else the process's (chosen
/// by [`choose`], or on first use from `GAIRL_CPU`; a bad `GAIRL_CPU` seen first here is
/// reported once on stderr and `auto` used, since both paths give the same bits).
pub fn chosen() -> CpuPath {
    if let Some(p) = OVERRIDE.with(Cell::get) {
        return p;
    }
    *CHOSEN.get_or_init(|| {
        let name = std::env::var(ENV_VAR).unwrap_or_else(|_| "auto".to_string());
        CpuPath::request(&name).unwrap_or_else(|e| {
            eprintln!("warning: {ENV_VAR}: {e}; using auto");
            CpuPath::best()
        })
    })
}

/// Runs `f` with this thread's kernels on `path` (other threads keep theirs), then
/// restores the previous choice. A path the CPU lacks runs portable.
pub fn with_path<R>(path: CpuPath, f: impl FnOnce() -> R) -> R {
    struct Restore(Option<CpuPath>);
    impl Drop for Restore {
        fn drop(&mut self) {
            OVERRIDE.with(|o| o.set(self.0));
        }
    }
    let _restore = Restore(OVERRIDE.with(|o| o.replace(Some(path))));
    f()
}

/// A batched kernel: its arguments, and its body in [`Kernel::run`].
pub trait Kernel {
    /// What the kernel returns.
    type Output;

    /// The work. Implementations are `#[inline(always)]`, and so is everything they call
    /// in their loops, so that the body compiles into each path's entry with that path's
    /// instruction set. `on` is the path being compiled (a constant there): a kernel may
    /// choose its register blocks by it, never its sums.
    fn run(self, on: CpuPath) -> Self::Output;
}

/// Runs `kernel` on the [`chosen`] path.
#[inline]
pub fn run<K: Kernel>(kernel: K) -> K::Output {
    run_on(chosen(), kernel)
}

/// Runs `kernel` on `path` (portable if this CPU lacks it).
#[inline]
pub fn run_on<K: Kernel>(path: CpuPath, kernel: K) -> K::Output {
    #[cfg(any(target_arch = "x86_64", target_arch = "x86"))]
    if path == CpuPath::Avx2 && avx2_detected() {
        // SAFETY: `run_avx2` only requires AVX2, and `is_x86_feature_detected!("avx2")`
        // (which also checks that the OS saves the YMM registers) just returned true.
        return unsafe { run_avx2(kernel) };
    }
    let _ = path;
    kernel.run(CpuPath::Portable)
}

/// The AVX2 entry: `kernel`'s body inlined and compiled for AVX2 (not FMA).
#[cfg(any(target_arch = "x86_64", target_arch = "x86"))]
#[target_feature(enable = "avx2")]
fn run_avx2<K: Kernel>(kernel: K) -> K::Output {
    kernel.run(CpuPath::Avx2)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn requests_name_the_paths_and_refuse_others() {
        assert_eq!(CpuPath::request("portable"), Ok(CpuPath::Portable));
        assert_eq!(CpuPath::request("auto"), Ok(CpuPath::best()));
        assert_eq!(CpuPath::request("avx2").is_ok(), CpuPath::Avx2.available());
        for bad in ["", "AVX2", "sse2", "avx2 "] {
            assert!(CpuPath::request(bad).is_err(), "{bad:?}");
        }
        for p in CpuPath::ALL {
            let json = serde_json::to_string(&p).unwrap();
            assert_eq!(json, format!("\"{}\"", p.name()));
        }
    }

    struct Which;
    impl Kernel for Which {
        type Output = CpuPath;
        #[inline(always)]
        fn run(self, on: CpuPath) -> CpuPath {
            on
        }
    }

    #[test]
    fn with_path_overrides_this_thread_and_restores() {
        let outer = chosen();
        for p in CpuPath::ALL {
            let inner = with_path(p, || (chosen(), run(Which)));
            let ran = if p.available() { p } else { CpuPath::Portable };
            assert_eq!(inner, (p, ran));
        }
        assert_eq!(chosen(), outer);
    }
}
