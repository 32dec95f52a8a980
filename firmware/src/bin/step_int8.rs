//! The int8 footprint probe: [`step`](step.rs)'s measurement for the int8 model of the
//! same paper-sized networks, `fixtures/int8/gairl-n4.gairl` (4-100-100-2 tanh policy and
//! GAIRL n = 4 reward, quantised by `gairl quantize`): `int8::load`, a
//! `PaperQPolicyRunner`, a `PaperQRewardRunner`, one `act` and one `observe` + `value`
//! between the markers `.ci/cross.sh` counts.
#![no_std]
#![no_main]
#![deny(unsafe_code)]

use core::hint::black_box;

use gairl_firmware::{Out, TARGET, check_fpu, exit};
use gairl_runtime::EvalError;
use gairl_runtime::int8::{PaperQPolicyRunner, PaperQRewardRunner, QLoadError, QModel, load};

static MODEL: &[u8] = include_bytes!("../../../fixtures/int8/gairl-n4.gairl");

/// The float probe's observation.
const OBS: [f32; 4] = [0.0273, -0.0061, 0.0318, 0.0176];

#[inline(never)]
fn marker_begin() {
    black_box(0u32);
}

#[inline(never)]
fn marker_policy() {
    black_box(1u32);
}

#[inline(never)]
fn marker_end() {
    black_box(2u32);
}

#[inline(never)]
fn load_model(file: &'static [u8]) -> Result<QModel<'static>, QLoadError> {
    load(file)
}

#[inline(never)]
fn control_step(
    pi: &mut PaperQPolicyRunner<'_>,
    rr: &mut PaperQRewardRunner<'_>,
    obs: &[f32],
    measured: bool,
) -> Result<(usize, f32), EvalError> {
    if measured {
        marker_begin();
    }
    let action = pi.act(obs)?;
    if measured {
        marker_policy();
    }
    rr.observe(obs)?;
    let reward = rr.value()?.reward;
    if measured {
        marker_end();
    }
    Ok((action, reward))
}

#[cfg_attr(target_arch = "arm", cortex_m_rt::entry)]
#[cfg_attr(target_arch = "riscv32", riscv_rt::entry)]
fn main() -> ! {
    #[cfg(target_arch = "arm")]
    let top = gairl_firmware::stack::top();
    #[cfg(target_arch = "arm")]
    gairl_firmware::stack::paint();
    #[cfg(target_arch = "arm")]
    let sp0 = gairl_firmware::stack::sp();
    let mut out = Out::new();
    out.str("int8 step probe on ").str(TARGET).str("\n");
    let fpu_ok = check_fpu(&mut out);
    let Ok(model) = load_model(black_box(MODEL)) else {
        out.str("model refused\n");
        exit(false)
    };
    let (Some(policy), Some(reward)) = (model.policy, model.reward) else {
        out.str("model needs a policy and a reward\n");
        exit(false)
    };
    let (Ok(mut pi), Ok(mut rr)) = (
        PaperQPolicyRunner::new(policy),
        PaperQRewardRunner::new(reward),
    ) else {
        out.str("runner buffers too small\n");
        exit(false)
    };
    #[cfg(target_arch = "arm")]
    gairl_firmware::stack::paint();
    rr.reset();
    let obs = black_box(OBS);
    let first = control_step(&mut pi, &mut rr, &obs, false);
    let second = control_step(&mut pi, &mut rr, &obs, true);
    let (Ok(_), Ok((action, reward))) = (first, second) else {
        out.str("evaluation failed\n");
        exit(false)
    };
    out.str("action ").u32(black_box(action) as u32);
    out.str(" reward ")
        .hex(black_box(reward).to_bits())
        .str("\n");
    #[cfg(target_arch = "arm")]
    {
        let used = gairl_firmware::stack::high_water();
        let below = used.saturating_sub(top.saturating_sub(sp0));
        out.str("stack 2 control steps: peak ")
            .u32(used as u32)
            .str(" bytes, ");
        out.u32(below as u32).str(" below main's frame\n");
        out.str("runners: ");
        out.u32((core::mem::size_of_val(&pi) + core::mem::size_of_val(&rr)) as u32);
        out.str(" bytes\n");
    }
    exit(fpu_ok)
}
