//! The Gaussian head's footprint probe: what a controller needs for one control step of a
//! continuous-action policy (format version 4) — by default the Pendulum-v1 expert of
//! `fixtures/pendulum-v1-expert.gairl` (mean network 3-16-16-1, tanh, one `log_std`; the
//! fixture pairs no reward model) — and nothing else: `load`, a `PaperGaussianRunner` and
//! one deterministic `act` (the mean, clipped to the file's bounds).
//!
//! `GAIRL_PROBE_GAUSSIAN_MODEL=FILE` at build time embeds another version-4 model
//! (`build.rs`). If it holds a reward model, the build gets `cfg(probe_reward)`: a
//! `PaperRewardRunner` too, and each step also observes the state and evaluates the reward
//! (as `step.rs` does); without one the code is the policy-only probe's.
//!
//! Built with feature `gaussian` (`.ci/cross.sh`: `--no-default-features --features
//! gaussian`, no golden fixture). Measured like `step.rs`: code size by `llvm-size`, RAM by
//! stack painting, instructions between `marker_begin` and `marker_policy` (the policy),
//! then to `marker_end` (the reward; it follows at once without a reward model).
#![no_std]
#![no_main]
#![deny(unsafe_code)]

use core::hint::black_box;

use gairl_firmware::{Out, check_fpu, exit};
#[cfg(probe_reward)]
use gairl_runtime::PaperRewardRunner;
use gairl_runtime::{EvalError, LoadError, Model, PaperGaussianRunner, load};

/// The probe's model (`build.rs`), placed so that its weights field is word-aligned.
static MODEL: &[u8] =
    gairl_firmware::aligned_model!(concat!(env!("OUT_DIR"), "/gaussian-probe.gairl"));

/// First observation of the fixture's episode 0, `[cos theta, sin theta, theta_dot]` (any
/// finite Pendulum-v1 observation does).
const OBS: [f32; 3] = [-0.452_297_07, -0.891_867_34, -0.182_419_6];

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

/// The runner, built in its slot (left `None` if the model has no Gaussian policy or the
/// runner's buffer is too small). `make_runners`, as in `step.rs`, for `code_split.py`.
#[inline(never)]
fn make_runners<'a>(slot: &mut Option<PaperGaussianRunner<'a>>, model: &Model<'a>) {
    if let Some(policy) = model.gaussian() {
        *slot = PaperGaussianRunner::new(policy).ok();
    }
}

/// The reward runner, built in its slot (left `None` if its buffers are too small).
#[cfg(probe_reward)]
#[inline(never)]
fn make_reward_runner<'a>(slot: &mut Option<PaperRewardRunner<'a>>, model: &Model<'a>) {
    if let Some(reward) = model.reward() {
        *slot = PaperRewardRunner::new(reward).ok();
    }
}

/// One control step: the deterministic action for `obs` into `action`.
#[cfg(not(probe_reward))]
#[inline(never)]
fn control_step(
    pi: &mut PaperGaussianRunner<'_>,
    obs: &[f32],
    action: &mut [f32],
    measured: bool,
) -> Result<(), EvalError> {
    if measured {
        marker_begin();
    }
    let done = pi.act(obs, action);
    if measured {
        marker_policy();
        marker_end();
    }
    done
}

/// One control step with a reward model: the deterministic action for `obs` into
/// `action`, then `obs` observed and the window's reward evaluated (as in `step.rs`).
#[cfg(probe_reward)]
#[inline(never)]
fn control_step(
    pi: &mut PaperGaussianRunner<'_>,
    rr: &mut PaperRewardRunner<'_>,
    obs: &[f32],
    action: &mut [f32],
    measured: bool,
) -> Result<f32, EvalError> {
    if measured {
        marker_begin();
    }
    pi.act(obs, action)?;
    if measured {
        marker_policy();
    }
    rr.observe(obs)?;
    let reward = rr.value()?.reward;
    if measured {
        marker_end();
    }
    Ok(reward)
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
    out.str(concat!("gaussian step probe on ", env!("FW_TARGET"), "\n"));
    let fpu_ok = check_fpu(&mut out);
    let loaded = load_model(black_box(MODEL));
    let Ok(model) = &loaded else {
        out.str("model refused\n");
        exit(false)
    };
    let mut slot = None;
    make_runners(&mut slot, model);
    let Some(pi) = slot.as_mut() else {
        out.str("model needs a Gaussian policy that fits the runner\n");
        exit(false)
    };
    #[cfg(probe_reward)]
    let mut rr_slot = None;
    #[cfg(probe_reward)]
    make_reward_runner(&mut rr_slot, model);
    #[cfg(probe_reward)]
    let Some(rr) = rr_slot.as_mut() else {
        out.str("model's reward needs to fit the reward runner\n");
        exit(false)
    };
    #[cfg(target_arch = "arm")]
    {
        stack_report(&mut out, "stack load + runners: peak ", sp0, top);
        gairl_firmware::stack::paint();
    }
    let obs = black_box(OBS);
    let mut action = [0.0f32; 1];
    // Two steps, as in `step.rs`: the second is the one measured.
    #[cfg(not(probe_reward))]
    let first = control_step(pi, &obs, &mut action, false);
    #[cfg(not(probe_reward))]
    let second = control_step(pi, &obs, &mut action, true);
    #[cfg(probe_reward)]
    let first = control_step(pi, rr, &obs, &mut action, false).map(|_| ());
    #[cfg(probe_reward)]
    let reward = control_step(pi, rr, &obs, &mut action, true);
    #[cfg(probe_reward)]
    let second = reward.map(|_| ());
    #[cfg(target_arch = "arm")]
    stack_report(&mut out, "stack 2 control steps: peak ", sp0, top);
    let (Ok(()), Ok(())) = (first, second) else {
        out.str("evaluation failed\n");
        exit(false)
    };
    out.str("action ").hex(action[0].to_bits());
    #[cfg(probe_reward)]
    if let Ok(r) = reward {
        out.str(" reward ").hex(r.to_bits());
    }
    #[cfg(not(target_arch = "arm"))]
    out.str("\n");
    #[cfg(target_arch = "arm")]
    {
        let statics = gairl_firmware::stack::statics(0x2000_0000);
        out.str("\nram statics: ")
            .u32(statics as u32)
            .str(" bytes\n");
        out.str("main's frame: ")
            .u32(top.saturating_sub(sp0) as u32)
            .str(" bytes\n");
        out.str("runners: ");
        #[cfg(not(probe_reward))]
        out.u32(core::mem::size_of_val(pi) as u32);
        #[cfg(probe_reward)]
        out.u32((core::mem::size_of_val(pi) + core::mem::size_of_val(rr)) as u32);
        out.str(" bytes\n");
    }
    exit(fpu_ok)
}
