//! Sets `cfg(gairl_opt_size)` when this crate is built at opt-level "s" or "z" (the
//! firmware's size profile), and `cfg(gairl_size_kernel)` when the `narrow-kernel` feature
//! is on too: the matrix kernel is then the one for small code (`src/params/size_kernel.rs`).
//! The bits are the same either way.

fn main() {
    println!("cargo::rustc-check-cfg=cfg(gairl_opt_size)");
    println!("cargo::rustc-check-cfg=cfg(gairl_size_kernel)");
    println!("cargo::rerun-if-changed=build.rs");
    let opt = std::env::var("OPT_LEVEL").unwrap_or_default();
    if opt == "s" || opt == "z" {
        println!("cargo::rustc-cfg=gairl_opt_size");
        if std::env::var_os("CARGO_FEATURE_NARROW_KERNEL").is_some() {
            println!("cargo::rustc-cfg=gairl_size_kernel");
        }
    }
}
