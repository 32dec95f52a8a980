//! Picks `memory/<target>.x` as `memory.x` and adds the runtime crate's linker script;
//! places the Gaussian probe's model (`step_gaussian`) in `OUT_DIR`.

use std::env;
use std::fs;
use std::path::PathBuf;

fn main() {
    let target = env::var("TARGET").unwrap_or_default();
    let out = PathBuf::from(env::var_os("OUT_DIR").expect("OUT_DIR"));
    let src = PathBuf::from("memory").join(format!("{target}.x"));
    println!("cargo:rerun-if-changed=build.rs");
    println!("cargo:rerun-if-changed={}", src.display());
    println!("cargo:rustc-env=FW_TARGET={target}");
    gaussian_probe_model(&out);
    let Ok(memory) = fs::read(&src) else {
        // Any other target (e.g. `cargo check` on the host): nothing to link.
        return;
    };
    fs::write(out.join("memory.x"), memory).expect("write memory.x");
    println!("cargo:rustc-link-search={}", out.display());
    if target.starts_with("riscv") {
        // riscv-rt's link.x expects the regions to be defined first.
        println!("cargo:rustc-link-arg=-Tmemory.x");
    }
    println!("cargo:rustc-link-arg=-Tlink.x");
}

/// The Gaussian probe's model: the file named by `GAIRL_PROBE_GAUSSIAN_MODEL` (a path,
/// absolute or relative to `firmware/`), by default the Pendulum-v1 fixture, copied to
/// `OUT_DIR/gaussian-probe.gairl`. A model with a reward model sets `cfg(probe_reward)`,
/// so the probe adds the reward step only then (the policy-only build keeps its code).
fn gaussian_probe_model(out: &std::path::Path) {
    const VAR: &str = "GAIRL_PROBE_GAUSSIAN_MODEL";
    println!("cargo:rerun-if-env-changed={VAR}");
    println!("cargo::rustc-check-cfg=cfg(probe_reward)");
    let path = env::var_os(VAR)
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from("../fixtures/pendulum-v1-expert.gairl"));
    println!("cargo:rerun-if-changed={}", path.display());
    let bytes =
        fs::read(&path).unwrap_or_else(|e| panic!("{VAR}: cannot read {}: {e}", path.display()));
    let model = gairl_runtime::load(&bytes)
        .unwrap_or_else(|e| panic!("{VAR}: {} is not a model file: {e}", path.display()));
    if model.gaussian().is_none() {
        panic!("{VAR}: {} has no Gaussian policy", path.display());
    }
    if model.reward().is_some() {
        println!("cargo:rustc-cfg=probe_reward");
    }
    fs::write(out.join("gaussian-probe.gairl"), &bytes).expect("write the probe's model");
}
