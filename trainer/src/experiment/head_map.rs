//! Where an options policy's heads act: over a grid on a box of a 2-D state space
//! (MountainCar's position x velocity), the head the reward's gate selects and the action
//! that head takes greedily, both through the core's [`OptionsShape::forward`], the
//! function the rollouts act with.
//!
//! The gate reads a window of `n` states; a grid point is one state, so its window is that
//! state repeated `n` times: the window of an episode's first step (`path_window` repeats
//! `s_0`), or of a car held still there. Along a trajectory the window holds the last `n`
//! states instead, so the map is the selection at rest, not along every path.

use anyhow::{Result, bail};
use gairl_core::policy;
use gairl_core::policy_options::OptionsShape;
use gairl_core::reward::RewardShape;

/// The selected head and its greedy action at every grid point.
#[derive(Debug, Clone, PartialEq)]
pub struct HeadMap {
    /// Range of the first state dimension.
    pub x: (f64, f64),
    /// Range of the second state dimension.
    pub y: (f64, f64),
    /// Grid points per dimension.
    pub points: usize,
    /// The policy's heads Ω.
    pub omega: usize,
    /// `heads[iy * points + ix]`: the head selected at grid point `(ix, iy)`.
    pub heads: Vec<usize>,
    /// The greedy action of that head there.
    pub actions: Vec<usize>,
}

impl HeadMap {
    /// Each head's share of the grid points.
    pub fn head_shares(&self) -> Vec<f64> {
        let mut count = vec![0usize; self.omega];
        for &k in &self.heads {
            if let Some(c) = count.get_mut(k) {
                *c += 1;
            }
        }
        let n = self.heads.len().max(1) as f64;
        count.into_iter().map(|c| c as f64 / n).collect()
    }
}

/// The map of the options policy `shape` (parameters `params`) whose heads the gate of
/// `reward` selects, over `points` x `points` cell centres of the box `x` by `y`.
pub fn head_map(
    (shape, params): (&OptionsShape, &[f32]),
    reward: (&RewardShape, &[f32]),
    (x, y): ((f64, f64), (f64, f64)),
    points: usize,
) -> Result<HeadMap> {
    let d = shape.head.obs_dim;
    if d != 2 {
        bail!("a state map needs 2 state dimensions, the policy has {d}");
    }
    if points == 0 {
        bail!("a state map needs at least one grid point per dimension");
    }
    let n = reward.0.disc.window;
    let mut scratch = vec![0.0f32; shape.scratch_len(reward.0)];
    let centre = |(lo, hi): (f64, f64), i: usize| lo + (i as f64 + 0.5) * (hi - lo) / points as f64;
    let mut map = HeadMap {
        x,
        y,
        points,
        omega: shape.heads,
        heads: Vec::with_capacity(points * points),
        actions: Vec::with_capacity(points * points),
    };
    for iy in 0..points {
        for ix in 0..points {
            let s = [centre(x, ix) as f32, centre(y, iy) as f32];
            let window: Vec<f32> = s.iter().copied().cycle().take(n * d).collect();
            let (k, probs) = shape
                .forward(params, reward, (&window, &s), &mut scratch)
                .map_err(|e| anyhow::anyhow!("state map at {s:?}: {e}"))?;
            map.heads.push(k);
            map.actions.push(policy::greedy(probs));
        }
    }
    Ok(map)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::adversarial::{Algo, PolicyOptions, TrainConfig};
    use crate::rng::{Purpose, Streams};
    use gairl_core::env::EnvId;

    #[test]
    fn each_point_is_the_forward_pass_on_its_state_repeated_over_the_window() {
        let env = EnvId::MountainCarV0;
        let c = TrainConfig {
            algo: Algo::Optiongan,
            env: env.into(),
            policy_options: Some(PolicyOptions::Shared),
            ..TrainConfig::default()
        };
        let rs = c.reward_shape(env);
        let mut rng = Streams::new(3).get(Purpose::Init, 0, 0);
        let rp: Vec<f32> = (0..rs.param_count())
            .map(|_| rng.uniform_f32() - 0.5)
            .collect();
        let (omega, layout) = c.options_policy().unwrap();
        let shape = OptionsShape {
            head: gairl_core::policy::PolicyShape::paper(2, 3),
            heads: omega,
            layout,
        };
        let pp: Vec<f32> = (0..shape.param_count())
            .map(|_| rng.uniform_f32() - 0.5)
            .collect();
        let m = head_map((&shape, &pp), (&rs, &rp), ((-1.2, 0.6), (-0.07, 0.07)), 5).unwrap();
        assert_eq!((m.heads.len(), m.actions.len()), (25, 25));
        // Point (ix 3, iy 1): the centres of cell 3 of 5 in position, 1 of 5 in velocity.
        let centre = |lo: f64, hi: f64, i: f64| lo + (i + 0.5) * (hi - lo) / 5.0;
        let s = [
            centre(-1.2, 0.6, 3.0) as f32,
            centre(-0.07, 0.07, 1.0) as f32,
        ];
        let window: Vec<f32> = (0..c.window).flat_map(|_| s).collect();
        let mut scratch = vec![0.0f32; shape.scratch_len(&rs)];
        let (k, probs) = shape
            .forward(&pp[..], (&rs, &rp[..]), (&window, &s), &mut scratch)
            .unwrap();
        assert_eq!(
            (m.heads[5 + 3], m.actions[5 + 3]),
            (k, policy::greedy(probs))
        );
        let shares = m.head_shares();
        assert_eq!(shares.len(), omega);
        assert!(
            (shares.iter().sum::<f64>() - 1.0).abs() < 1e-12,
            "{shares:?}"
        );
        let cartpole = OptionsShape {
            head: gairl_core::policy::PolicyShape::paper(4, 2),
            ..shape
        };
        let e = head_map((&cartpole, &pp), (&rs, &rp), ((0.0, 1.0), (0.0, 1.0)), 5);
        assert!(e.unwrap_err().to_string().contains("2 state dimensions"));
    }
}
