//! The golden runner: replays the embedded fixtures (model file and `.golden` file, both in
//! flash) with `gairl_runtime::golden::verify` on the target itself — environment
//! dynamics, policy and reward model, every value compared bit for bit — prints
//! `NAME: N passed, M failed` per fixture over semihosting and exits with success only if
//! every value matched and the FPU modes are right.
#![no_std]
#![no_main]
#![deny(unsafe_code)]

use core::hint::black_box;

use gairl_firmware::{Out, TARGET, check_fpu, exit};
use gairl_runtime::golden::{GoldenError, Quantity, verify};

/// `(name, model file, golden file)`, as selected by the `fx-*` features. Each model is
/// placed so that its larger weights field is word-aligned (`aligned_model!`): the fixtures
/// whose two fields differ modulo 4 then run one network through the kernel's aligned
/// loads and the other through its byte loads, both replayed bit for bit.
static FIXTURES: &[(&str, &[u8], &[u8])] = &[
    #[cfg(feature = "fx-expert")]
    (
        "cartpole-v0-expert",
        gairl_firmware::aligned_model!("../../fixtures/cartpole-v0-expert.gairl"),
        include_bytes!("../../fixtures/cartpole-v0-expert.golden"),
    ),
    #[cfg(feature = "fx-gairl-n4")]
    (
        "gairl-n4",
        gairl_firmware::aligned_model!("../../fixtures/gairl-n4.gairl"),
        include_bytes!("../../fixtures/gairl-n4.golden"),
    ),
    #[cfg(feature = "fx-mixgan")]
    (
        "mixgan",
        gairl_firmware::aligned_model!("../../fixtures/mixgan.gairl"),
        include_bytes!("../../fixtures/mixgan.golden"),
    ),
    #[cfg(feature = "fx-optiongan")]
    (
        "optiongan",
        gairl_firmware::aligned_model!("../../fixtures/optiongan.gairl"),
        include_bytes!("../../fixtures/optiongan.golden"),
    ),
    #[cfg(feature = "fx-mixed-logit")]
    (
        "mixed-logit-log-d",
        gairl_firmware::aligned_model!("../../fixtures/mixed-logit-log-d.gairl"),
        include_bytes!("../../fixtures/mixed-logit-log-d.golden"),
    ),
    #[cfg(feature = "fx-sigmoid")]
    (
        "sigmoid-neg-log",
        gairl_firmware::aligned_model!("../../fixtures/sigmoid-neg-log.gairl"),
        include_bytes!("../../fixtures/sigmoid-neg-log.golden"),
    ),
    #[cfg(feature = "fx-cartpole-v1")]
    (
        "cartpole-v1-gairl",
        gairl_firmware::aligned_model!("../../fixtures/cartpole-v1-gairl.gairl"),
        include_bytes!("../../fixtures/cartpole-v1-gairl.golden"),
    ),
    #[cfg(feature = "fx-mountaincar")]
    (
        "mountaincar-gairl",
        gairl_firmware::aligned_model!("../../fixtures/mountaincar-gairl.gairl"),
        include_bytes!("../../fixtures/mountaincar-gairl.golden"),
    ),
    #[cfg(feature = "fx-pendulum")]
    (
        "pendulum-v1-expert",
        gairl_firmware::aligned_model!("../../fixtures/pendulum-v1-expert.gairl"),
        include_bytes!("../../fixtures/pendulum-v1-expert.golden"),
    ),
    #[cfg(feature = "fx-pendulum-optiongan")]
    (
        "pendulum-v1-optiongan",
        gairl_firmware::aligned_model!("../../fixtures/pendulum-v1-optiongan.gairl"),
        include_bytes!("../../fixtures/pendulum-v1-optiongan.golden"),
    ),
    #[cfg(feature = "fx-options-separate")]
    (
        "options-separate",
        gairl_firmware::aligned_model!("../../fixtures/options-separate.gairl"),
        include_bytes!("../../fixtures/options-separate.golden"),
    ),
    #[cfg(feature = "fx-options-shared")]
    (
        "options-shared",
        gairl_firmware::aligned_model!("../../fixtures/options-shared.gairl"),
        include_bytes!("../../fixtures/options-shared.golden"),
    ),
];

fn quantity(q: Quantity) -> &'static str {
    match q {
        Quantity::Obs => "obs",
        Quantity::EpisodeOver => "episode-over",
        Quantity::Probs => "probs",
        Quantity::Greedy => "greedy",
        Quantity::Sampled => "sampled",
        Quantity::Reward => "reward",
        Quantity::TopOption => "top-option",
        Quantity::Gate => "gate",
        Quantity::Head => "head",
        Quantity::Mean => "mean",
        Quantity::Action => "action",
        Quantity::SampledAction => "sampled-action",
        Quantity::Failed => "call failed",
    }
}

fn error(e: GoldenError) -> &'static str {
    match e {
        GoldenError::Truncated { .. } => "golden file truncated",
        GoldenError::BadMagic => "bad golden magic",
        GoldenError::UnsupportedVersion(_) => "unsupported golden version",
        GoldenError::UnknownEnv(_) => "unknown environment",
        GoldenError::BadHeader => "bad golden header",
        GoldenError::TrailingBytes { .. } => "trailing bytes",
        GoldenError::TooLong => "episode too long",
        GoldenError::Load(_) => "model file refused",
        GoldenError::NoPolicy => "model has no policy",
        GoldenError::ModelMismatch => "model and golden file disagree",
        GoldenError::Eval(_) => "runner buffers too small",
        _ => "error",
    }
}

#[cfg_attr(target_arch = "arm", cortex_m_rt::entry)]
#[cfg_attr(target_arch = "riscv32", riscv_rt::entry)]
fn main() -> ! {
    let mut out = Out::new();
    out.str("gairl-firmware on ").str(TARGET).str("\n");
    let mut ok = check_fpu(&mut out);
    let (mut passed, mut failed) = (0u32, 0u32);
    for &(name, model, golden) in FIXTURES {
        out.str(name).str(": ");
        // black_box: the replay must run on the target, not in LLVM's constant folder.
        match verify(black_box(model), black_box(golden)) {
            Ok(r) => {
                let good = r.checked.saturating_sub(r.mismatches);
                out.u32(good)
                    .str(" passed, ")
                    .u32(r.mismatches)
                    .str(" failed");
                out.str(" (")
                    .u32(r.episodes)
                    .str(" episodes, ")
                    .u32(r.records)
                    .str(" records)\n");
                if let Some(m) = r.first_mismatch {
                    out.str("  first mismatch: episode ")
                        .u32(m.episode)
                        .str(" step ")
                        .u32(m.step)
                        .str(" ")
                        .str(quantity(m.what))
                        .str("[")
                        .u32(m.index)
                        .str("] expected ")
                        .hex(m.expected)
                        .str(" got ")
                        .hex(m.got)
                        .str("\n");
                }
                ok &= r.passed();
                passed = passed.saturating_add(good);
                failed = failed.saturating_add(r.mismatches);
            }
            Err(e) => {
                out.str("0 passed, 1 failed (").str(error(e)).str(")\n");
                failed = failed.saturating_add(1);
                ok = false;
            }
        }
    }
    ok &= !FIXTURES.is_empty();
    out.str("firmware ").str(TARGET).str(": ");
    out.u32(passed)
        .str(" passed, ")
        .u32(failed)
        .str(" failed\n");
    exit(ok && failed == 0)
}
