//! Property tests for the pieces whose invariants matter more than single values: softmax,
//! the gate's combination modes and the state window.

use gairl_core::math::{self, log_softmax, softmax};
use gairl_core::reward::{Combine, RewardForm};
use gairl_core::window::{StateWindow, path_window};
use proptest::prelude::*;

fn logits() -> impl Strategy<Value = Vec<f32>> {
    prop::collection::vec(-50.0f32..50.0, 1..12)
}

proptest! {
    #[test]
    fn softmax_is_a_distribution(z in logits()) {
        let mut p = vec![0.0; z.len()];
        softmax(&z, &mut p);
        let sum: f32 = p.iter().sum();
        prop_assert!((sum - 1.0).abs() < 1e-5);
        prop_assert!(p.iter().all(|&v| (0.0..=1.0).contains(&v)));
        // The largest logit has the largest probability.
        prop_assert_eq!(math::argmax(&p), math::argmax(&z));
        // Shifting every logit leaves the distribution (almost) unchanged.
        let shifted: Vec<f32> = z.iter().map(|v| v + 3.0).collect();
        let mut q = vec![0.0; z.len()];
        softmax(&shifted, &mut q);
        for (a, b) in p.iter().zip(&q) {
            prop_assert!((a - b).abs() < 1e-5);
        }
        let mut lp = vec![0.0; z.len()];
        log_softmax(&z, &mut lp);
        for (l, pi) in lp.iter().zip(&p) {
            prop_assert!(*l <= 0.0);
            prop_assert!((libm::expf(*l) - pi).abs() < 1e-5);
        }
    }

    #[test]
    fn gate_modes_agree_where_they_must(z in logits(), gl in logits()) {
        let n = z.len().min(gl.len());
        let (z, gl) = (&z[..n], &gl[..n]);
        let mut g = vec![0.0; n];
        softmax(gl, &mut g);
        for form in [RewardForm::D, RewardForm::DMinusOne, RewardForm::LogD, RewardForm::NegLogOneMinusD] {
            let rs: Vec<f32> = z.iter().map(|&v| form.of_logit(v)).collect();
            let lo = rs.iter().cloned().fold(f32::INFINITY, f32::min);
            let hi = rs.iter().cloned().fold(f32::NEG_INFINITY, f32::max);
            // A mixture lies between the smallest and the largest option reward.
            let mix = Combine::Mixture.reward(form, z, &g);
            let tol = 1e-4 * (1.0 + lo.abs().max(hi.abs()));
            prop_assert!(mix >= lo - tol && mix <= hi + tol, "{mix} not in [{lo}, {hi}]");
            // Top-1 is exactly the reward of the gate's first choice.
            let top = Combine::Top1.reward(form, z, &g);
            prop_assert_eq!(top.to_bits(), rs[math::argmax(&g)].to_bits());
            // A one-hot gate makes every mode the chosen option's reward.
            let mut one_hot = vec![0.0; n];
            let k = n / 2;
            one_hot[k] = 1.0;
            prop_assert_eq!(Combine::Top1.reward(form, z, &one_hot), rs[k]);
            prop_assert!((Combine::Mixture.reward(form, z, &one_hot) - rs[k]).abs() <= tol);
            prop_assert!((Combine::MixedLogit.reward(form, z, &one_hot) - rs[k]).abs() <= tol);
        }
    }

    #[test]
    fn step_window_equals_path_window(
        n in 1usize..=8,
        obs_dim in 1usize..=4,
        steps in 1usize..30,
        seed in any::<u32>(),
    ) {
        let states: Vec<f32> = (0..steps * obs_dim)
            .map(|i| ((i as u32).wrapping_mul(2654435761) ^ seed) as f32 * 1e-9)
            .collect();
        let mut w = StateWindow::<32>::new(n, obs_dim).unwrap();
        let mut out = vec![0.0; n * obs_dim];
        for t in 0..steps {
            w.push(&states[t * obs_dim..(t + 1) * obs_dim]).unwrap();
            path_window(&states, obs_dim, n, t, &mut out).unwrap();
            prop_assert_eq!(w.window().unwrap(), &out[..]);
            // The newest row is s_t.
            prop_assert_eq!(&out[(n - 1) * obs_dim..], &states[t * obs_dim..(t + 1) * obs_dim]);
        }
    }
}
