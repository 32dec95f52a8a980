//! Picks `memory/<target>.x` as `memory.x` and adds the runtime crate's linker script.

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
