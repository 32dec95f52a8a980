//! Parameter counts in `u64` with checked arithmetic.
//!
//! The core's `param_count()`s are `usize` `const fn`s that assume the product of the sizes
//! fits: true on 64-bit hosts, but a reward model of 4096 options with 4096-wide layers
//! passes `validate()` and still overflows a 32-bit `usize`. The loader compares these
//! counts with the file's weight bytes first; once they match, the count fits in `usize`
//! (it is at most the file's length), so every sum and product inside the core's own
//! `usize` counts fits as well (each is at most the total).

use gairl_core::discriminator::DiscShape;
use gairl_core::layers::KERNEL;
use gairl_core::policy::PolicyShape;
use gairl_core::reward::RewardShape;

fn u(v: usize) -> u64 {
    v as u64
}

/// `input * output + output`, [`gairl_core::layers::Dense::param_count`].
fn dense(input: u64, output: u64) -> Option<u64> {
    input.checked_mul(output)?.checked_add(output)
}

/// `KERNEL * in_ch * out_ch + out_ch`, [`gairl_core::layers::Conv1d::param_count`].
fn conv(in_ch: u64, out_ch: u64) -> Option<u64> {
    u(KERNEL)
        .checked_mul(in_ch)?
        .checked_mul(out_ch)?
        .checked_add(out_ch)
}

/// [`PolicyShape::param_count`] without overflow.
pub(crate) fn policy_params(s: &PolicyShape) -> Option<u64> {
    let [h0, h1] = s.hidden.map(u);
    dense(u(s.obs_dim), h0)?
        .checked_add(dense(h0, h1)?)?
        .checked_add(dense(h1, u(s.n_actions))?)
}

/// [`DiscShape::param_count`] without overflow.
pub(crate) fn disc_params(d: &DiscShape) -> Option<u64> {
    let [f0, f1] = d.filters.map(u);
    let flat = u(d.window).checked_mul(f1)?;
    conv(u(d.obs_dim), f0)?
        .checked_add(conv(f0, f1)?)?
        .checked_add(dense(flat, u(d.hidden))?)?
        .checked_add(dense(u(d.hidden), u(d.outputs))?)
}

/// [`RewardShape::param_count`] without overflow.
pub(crate) fn reward_params(r: &RewardShape) -> Option<u64> {
    let options = disc_params(&r.disc)?.checked_mul(u(r.options))?;
    let gate = if r.has_gate() {
        disc_params(&r.gate())?
    } else {
        0
    };
    options.checked_add(gate)
}

#[cfg(test)]
mod tests {
    use super::*;
    use gairl_core::math::Activation;
    use gairl_core::reward::{Combine, RewardForm};

    #[test]
    fn counts_equal_the_cores() {
        for (obs, h0, h1, a) in [(4, 100, 100, 2), (2, 3, 7, 3), (1, 1, 1, 2)] {
            let s = PolicyShape {
                obs_dim: obs,
                hidden: [h0, h1],
                n_actions: a,
                activation: Activation::Tanh,
            };
            assert_eq!(policy_params(&s), Some(s.param_count() as u64));
        }
        for (window, obs, f0, f1, hidden, options) in
            [(4, 4, 5, 5, 128, 1), (8, 2, 3, 4, 9, 3), (1, 1, 1, 1, 1, 2)]
        {
            let disc = DiscShape {
                window,
                obs_dim: obs,
                filters: [f0, f1],
                conv_activation: Activation::Identity,
                hidden,
                outputs: 1,
            };
            let r = RewardShape {
                disc,
                options,
                combine: if options == 1 {
                    Combine::Single
                } else {
                    Combine::Top1
                },
                form: RewardForm::D,
            };
            r.validate().unwrap();
            assert_eq!(reward_params(&r), Some(r.param_count() as u64));
        }
    }
}
