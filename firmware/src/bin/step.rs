//! The footprint probe: what a controller needs for one control step of the paper-sized
//! models — the 4-100-100-2 tanh policy and the GAIRL n = 4 reward model of
//! `fixtures/gairl-n4.gairl` — and nothing else: `load`, a `PaperPolicyRunner`, a
//! `PaperRewardRunner`, one `act` and one `observe` + `value`.
//!
//! * Code size: `llvm-size` of the `size`-profile build (the model is the only large
//!   constant; subtract its 55,134 bytes from `.rodata`).
//! * RAM (Cortex-M): the free RAM is painted at boot; the high-water mark is printed after
//!   `load` and the runners' construction, then the RAM below `main`'s frame is painted
//!   again and the mark printed after the control steps. "Below main's frame" is what the
//!   calls needed; `main`'s frame holds the two runners (their size is printed too).
//! * Instructions per step: the step runs between `marker_begin`, `marker_policy` and
//!   `marker_end` (never inlined); `.ci/cross.sh` counts the instructions QEMU executes
//!   between them (`docs/embedded.md`).
#![no_std]
#![no_main]
#![deny(unsafe_code)]

use core::hint::black_box;

use gairl_firmware::{Out, check_fpu, exit};
use gairl_runtime::{EvalError, LoadError, Model, PaperPolicyRunner, PaperRewardRunner, load};

/// The paper-sized model: policy 4-100-100-2 (tanh) and a GAIRL reward, window 4, placed so
/// that both its weights fields are word-aligned (the kernel's aligned loads).
static MODEL: &[u8] = gairl_firmware::aligned_model!("../../../fixtures/gairl-n4.gairl");

/// First state of the fixture's episode 0 (any finite observation does).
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

/// `load`, kept out of line so that its code shows as one symbol in `llvm-nm`.
#[inline(never)]
fn load_model(file: &'static [u8]) -> Result<Model<'static>, LoadError> {
    load(file)
}

/// Both runners, built in their slots (left `None` if the model lacks the network or a
/// runner's buffers are too small).
#[inline(never)]
fn make_runners<'a>(
    pi_slot: &mut Option<PaperPolicyRunner<'a>>,
    rr_slot: &mut Option<PaperRewardRunner<'a>>,
    model: &Model<'a>,
) {
    if let Some(policy) = model.policy() {
        let _ = PaperPolicyRunner::new_in(pi_slot, policy);
    }
    if let Some(reward) = model.reward() {
        let _ = PaperRewardRunner::new_in(rr_slot, reward);
    }
}

/// One control step: the policy's greedy action and the reward after observing `obs`.
#[inline(never)]
fn control_step(
    pi: &mut PaperPolicyRunner<'_>,
    rr: &mut PaperRewardRunner<'_>,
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

/// Prints `what` (the line's start) and the stack used since the last paint: in all, and
/// below `sp0` (the caller's frame), i.e. what the calls made from there needed.
#[cfg(target_arch = "arm")]
fn stack_report(out: &mut Out, what: &str, sp0: usize, top: usize) {
    let used = gairl_firmware::stack::high_water();
    let below = used.saturating_sub(top.saturating_sub(sp0));
    out.str(what).u32(used as u32).str(" bytes, ");
    out.u32(below as u32).str(" below main's frame\n");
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
    out.str(concat!("step probe on ", env!("FW_TARGET"), "\n"));
    let fpu_ok = check_fpu(&mut out);
    // Used where it was returned: moving a `Model` out of its `Result` is a copy.
    let loaded = load_model(black_box(MODEL));
    let Ok(model) = &loaded else {
        out.str("model refused\n");
        exit(false)
    };
    let (Some(_), Some(_)) = (model.policy(), model.reward()) else {
        out.str("model needs a policy and a reward\n");
        exit(false)
    };
    // The runners are built by an out-of-line function into slots of this frame: the
    // `Result` temporaries then live in the callee's frame, which is gone before the
    // control steps (at opt-level "z" rustc keeps a second copy of each runner otherwise).
    let mut pi_slot = None;
    let mut rr_slot = None;
    make_runners(&mut pi_slot, &mut rr_slot, model);
    let (Some(pi), Some(rr)) = (pi_slot.as_mut(), rr_slot.as_mut()) else {
        out.str("runner buffers too small\n");
        exit(false)
    };
    #[cfg(target_arch = "arm")]
    {
        stack_report(&mut out, "stack load + runners: peak ", sp0, top);
        // Measure the control step alone: paint again below this frame (which holds the
        // runners' buffers, so they are counted).
        gairl_firmware::stack::paint();
    }
    rr.reset();
    let obs = black_box(OBS);
    // Two steps: the first fills the reward window (a start-of-episode step), the second is
    // a steady-state control step, the one measured.
    let first = control_step(pi, rr, &obs, false);
    let second = control_step(pi, rr, &obs, true);
    #[cfg(target_arch = "arm")]
    stack_report(&mut out, "stack 2 control steps: peak ", sp0, top);
    let (Ok(_), Ok((action, reward))) = (first, second) else {
        out.str("evaluation failed\n");
        exit(false)
    };
    out.str("action ").u32(action as u32);
    out.str(" reward ").hex(reward.to_bits());
    #[cfg(not(target_arch = "arm"))]
    out.str("\n");
    #[cfg(target_arch = "arm")]
    {
        // The reward line's end and the next line's start in one write.
        let statics = gairl_firmware::stack::statics(0x2000_0000);
        out.str("\nram statics: ")
            .u32(statics as u32)
            .str(" bytes\n");
        out.str("main's frame: ")
            .u32(top.saturating_sub(sp0) as u32)
            .str(" bytes\n");
        out.str("runners: ");
        out.u32((core::mem::size_of_val(pi) + core::mem::size_of_val(rr)) as u32);
        out.str(" bytes\n");
    }
    exit(fpu_ok)
}
