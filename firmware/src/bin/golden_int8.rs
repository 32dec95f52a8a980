//! The int8 golden runner: replays every int8 fixture (`fixtures/int8/`, model and
//! `.golden` file in flash) with `gairl_runtime::int8::golden::verify` on the target and
//! prints `firmware-int8 TARGET: N passed, M failed`.
#![no_std]
#![no_main]
#![deny(unsafe_code)]

use core::hint::black_box;

use gairl_firmware::{Out, TARGET, check_fpu, exit};
use gairl_runtime::int8;

static FIXTURES: &[(&str, &[u8], &[u8])] = &[
    (
        "cartpole-v0-expert",
        include_bytes!("../../../fixtures/int8/cartpole-v0-expert.gairl"),
        include_bytes!("../../../fixtures/int8/cartpole-v0-expert.golden"),
    ),
    (
        "gairl-n4",
        include_bytes!("../../../fixtures/int8/gairl-n4.gairl"),
        include_bytes!("../../../fixtures/int8/gairl-n4.golden"),
    ),
    (
        "mixgan",
        include_bytes!("../../../fixtures/int8/mixgan.gairl"),
        include_bytes!("../../../fixtures/int8/mixgan.golden"),
    ),
    (
        "optiongan",
        include_bytes!("../../../fixtures/int8/optiongan.gairl"),
        include_bytes!("../../../fixtures/int8/optiongan.golden"),
    ),
];

#[cfg_attr(target_arch = "arm", cortex_m_rt::entry)]
#[cfg_attr(target_arch = "riscv32", riscv_rt::entry)]
fn main() -> ! {
    let mut out = Out::new();
    out.str("gairl int8 golden runner on ")
        .str(TARGET)
        .str("\n");
    let mut ok = check_fpu(&mut out);
    let (mut passed, mut failed) = (0u32, 0u32);
    for &(name, model, golden) in FIXTURES {
        out.str(name).str(": ");
        let report = int8::load(black_box(model))
            .ok()
            .and_then(|m| int8::golden::verify(&m, black_box(golden)).ok());
        match report {
            Some(r) => {
                let good = r.checked.saturating_sub(r.mismatches);
                out.u32(good)
                    .str(" passed, ")
                    .u32(r.mismatches)
                    .str(" failed\n");
                ok &= r.passed();
                passed = passed.saturating_add(good);
                failed = failed.saturating_add(r.mismatches);
            }
            None => {
                out.str("0 passed, 1 failed (load or golden error)\n");
                failed = failed.saturating_add(1);
                ok = false;
            }
        }
    }
    out.str("firmware-int8 ").str(TARGET).str(": ");
    out.u32(passed)
        .str(" passed, ")
        .u32(failed)
        .str(" failed\n");
    exit(ok && failed == 0)
}
