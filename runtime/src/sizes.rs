//! Parameter counts with checked arithmetic: u32 per network, u64 for the whole model.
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
#[cfg(feature = "options")]
use gairl_core::policy_options::{Layout, OptionsShape};
use gairl_core::reward::RewardShape;

// Each network's count is taken in u32 (checked): with every size at most 4096 it is below
// 2^28, and 32-bit products are cheap on a Cortex-M, where u64
// ones are library calls. Only `options * disc` needs u64 (it can reach 2^40).

fn u(v: usize) -> Option<u32> {
    u32::try_from(v).ok()
}

/// `input * output + output`, [`gairl_core::layers::Dense::param_count`].
fn dense(input: u32, output: u32) -> Option<u32> {
    input.checked_mul(output)?.checked_add(output)
}

/// `KERNEL * in_ch * out_ch + out_ch`, [`gairl_core::layers::Conv1d::param_count`].
fn conv(in_ch: u32, out_ch: u32) -> Option<u32> {
    u(KERNEL)?
        .checked_mul(in_ch)?
        .checked_mul(out_ch)?
        .checked_add(out_ch)
}

/// [`PolicyShape::param_count`] without overflow.
pub(crate) fn policy_params(s: &PolicyShape) -> Option<u64> {
    let (h0, h1) = (u(s.hidden[0])?, u(s.hidden[1])?);
    let n = dense(u(s.obs_dim)?, h0)?
        .checked_add(dense(h0, h1)?)?
        .checked_add(dense(h1, u(s.n_actions)?)?)?;
    Some(u64::from(n))
}

/// [`OptionsShape::param_count`] without overflow: the trunk once, then each head's own
/// parameters (for [`gairl_core::policy_options::Layout::Separate`] the trunk is empty).
#[cfg(feature = "options")]
pub(crate) fn options_params(s: &OptionsShape) -> Option<u64> {
    let whole = policy_params(&s.head)?;
    let trunk = match s.layout {
        Layout::Separate => 0,
        Layout::Shared => {
            let (h0, h1) = (u(s.head.hidden[0])?, u(s.head.hidden[1])?);
            u64::from(dense(u(s.head.obs_dim)?, h0)?.checked_add(dense(h0, h1)?)?)
        }
    };
    let own = whole.checked_sub(trunk)?;
    own.checked_mul(s.heads as u64)?.checked_add(trunk)
}

/// [`DiscShape::param_count`] without overflow.
pub(crate) fn disc_params(d: &DiscShape) -> Option<u64> {
    let (f0, f1, hidden) = (u(d.filters[0])?, u(d.filters[1])?, u(d.hidden)?);
    let flat = u(d.window)?.checked_mul(f1)?;
    let n = conv(u(d.obs_dim)?, f0)?
        .checked_add(conv(f0, f1)?)?
        .checked_add(dense(flat, hidden)?)?
        .checked_add(dense(hidden, u(d.outputs)?)?)?;
    Some(u64::from(n))
}

/// [`RewardShape::param_count`] without overflow.
pub(crate) fn reward_params(r: &RewardShape) -> Option<u64> {
    let options = disc_params(&r.disc)?.checked_mul(r.options as u64)?;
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

    #[test]
    fn the_largest_sizes_are_counted_not_wrapped() {
        // Every size 4096: a discriminator of 3*4096^2 + 4096 + 3*4096^2 + 4096 +
        // (4096^2 + 4096) + (4096 + 1) values, times 4096 options, plus the gate (4096 outputs).
        let m = 4096usize;
        let disc = DiscShape {
            window: 1,
            obs_dim: m,
            filters: [m, m],
            conv_activation: Activation::Identity,
            hidden: m,
            outputs: 1,
        };
        let r = RewardShape {
            disc,
            options: m,
            combine: Combine::Top1,
            form: RewardForm::D,
        };
        // (validate refuses it for its total; the count must still be exact, not wrapped.)
        let m = m as u64;
        let one = 2 * (3 * m * m + m) + (m * m + m) + (m + 1);
        let gate = 2 * (3 * m * m + m) + (m * m + m) + (m * m + m);
        assert_eq!(reward_params(&r), Some(m * one + gate));
        assert!(reward_params(&r).unwrap() > u64::from(u32::MAX));
    }
}
