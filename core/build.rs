//! Sets `cfg(gairl_opt_size)` when this crate is built at opt-level "s" or "z" (the
//! firmware's size profile): the matrix kernel then takes its loop form for small code
//! (`src/params.rs`). The bits are the same either way.

fn main() {
    println!("cargo::rustc-check-cfg=cfg(gairl_opt_size)");
    println!("cargo::rerun-if-changed=build.rs");
    let opt = std::env::var("OPT_LEVEL").unwrap_or_default();
    if opt == "s" || opt == "z" {
        println!("cargo::rustc-cfg=gairl_opt_size");
    }
}
