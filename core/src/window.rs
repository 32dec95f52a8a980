//! The backward window of the last `n` states: `[s_{t-n+1}, ..., s_t]`, time-major.
//!
//! At the start of an episode there are fewer than `n` states; the first state fills the
//! missing ones (`[s_0, s_0, s_0, s_1]` at `t = 1` with `n = 4`). Training (over recorded
//! paths, [`path_window`]) and deployment (step by step, [`StateWindow`]) build the same
//! windows; a property test checks it.

use crate::error::{self, Error};

/// Writes the window ending at step `t` of a path into `out` (`n * obs_dim` values).
///
/// `states` holds the path's observations row by row (`[T][obs_dim]`).
pub fn path_window(
    states: &[f32],
    obs_dim: usize,
    n: usize,
    t: usize,
    out: &mut [f32],
) -> Result<(), Error> {
    if obs_dim == 0 || n == 0 {
        return Err(Error::BadShape("window needs n >= 1 and obs_dim >= 1"));
    }
    if states.len() % obs_dim != 0 {
        return Err(Error::InputLen {
            expected: (states.len() / obs_dim + 1) * obs_dim,
            got: states.len(),
        });
    }
    let steps = states.len() / obs_dim;
    if t >= steps {
        return Err(Error::InputLen {
            expected: (t + 1) * obs_dim,
            got: states.len(),
        });
    }
    error::expect_len(error::mul(n, obs_dim)?, out.len(), error::output_len)?;
    for (j, row) in out.chunks_exact_mut(obs_dim).enumerate() {
        // Row j holds s_{t - (n - 1 - j)}, clamped to s_0.
        let src = t.saturating_sub(n - 1 - j);
        if let Some(s) = states.get(src * obs_dim..(src + 1) * obs_dim) {
            row.copy_from_slice(s);
        }
    }
    Ok(())
}

/// A window kept step by step, in fixed storage of `CAP` values (`n * obs_dim <= CAP`).
///
/// State machine: after [`StateWindow::new`] or [`StateWindow::reset`] the window is
/// *empty*; the first [`StateWindow::push`] fills every row with that state; each later push
/// drops the oldest row. [`StateWindow::window`] is `None` while empty.
///
/// Storage is a mirrored ring: `2n` rows, every state written at row `i` and row `i + n`,
/// so the window is always the contiguous rows `head .. head + n` (oldest first) and a push
/// copies one state twice instead of moving the other `n - 1` (no `memmove`, whose code
/// was 1.5 KB of the firmware). The window's values, and so every sum over them, are the
/// same as with a shifting buffer.
#[derive(Debug, Clone)]
pub struct StateWindow<const CAP: usize> {
    buf: [[f32; CAP]; 2],
    n: usize,
    obs_dim: usize,
    /// Row of the oldest state, in `0..n`.
    head: usize,
    empty: bool,
}

impl<const CAP: usize> StateWindow<CAP> {
    /// A window of `n` states of `obs_dim` values each.
    pub fn new(n: usize, obs_dim: usize) -> Result<Self, Error> {
        if n == 0 || obs_dim == 0 {
            return Err(Error::BadShape("window needs n >= 1 and obs_dim >= 1"));
        }
        if error::mul(n, obs_dim)? > CAP {
            return Err(Error::BadShape("window larger than its storage"));
        }
        Ok(StateWindow {
            buf: [[0.0; CAP]; 2],
            n,
            obs_dim,
            head: 0,
            empty: true,
        })
    }

    /// Window length `n`.
    pub fn len(&self) -> usize {
        self.n
    }

    /// `true` before the first state of an episode.
    pub fn is_empty(&self) -> bool {
        self.empty
    }

    /// Observation size.
    pub fn obs_dim(&self) -> usize {
        self.obs_dim
    }

    /// Starts a new episode: the next push fills the whole window.
    pub fn reset(&mut self) {
        self.empty = true;
    }

    /// Appends the newest state.
    pub fn push(&mut self, obs: &[f32]) -> Result<(), Error> {
        let d = self.obs_dim;
        error::expect_len(d, obs.len(), error::input_len)?;
        let (n, total) = (self.n, self.n * d);
        let Some(rows) = self.buf.as_flattened_mut().get_mut(..2 * total) else {
            return Err(Error::BadShape("window larger than its storage"));
        };
        if self.empty {
            for row in rows.chunks_exact_mut(d) {
                row.copy_from_slice(obs);
            }
            self.head = 0;
            self.empty = false;
        } else {
            // The oldest row (and its mirror) takes the newest state; the window then
            // starts one row later.
            for at in [self.head, self.head + n] {
                if let Some(row) = rows.get_mut(at * d..(at + 1) * d) {
                    row.copy_from_slice(obs);
                }
            }
            self.head = if self.head + 1 == n { 0 } else { self.head + 1 };
        }
        Ok(())
    }

    /// The current window, oldest state first, or `None` before the first push.
    pub fn window(&self) -> Option<&[f32]> {
        if self.empty {
            None
        } else {
            let start = self.head * self.obs_dim;
            self.buf
                .as_flattened()
                .get(start..start + self.n * self.obs_dim)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hand_example() {
        // obs_dim 1, states 10, 11, 12; n = 4
        let states = [10.0, 11.0, 12.0];
        let mut out = [0.0; 4];
        path_window(&states, 1, 4, 0, &mut out).unwrap();
        assert_eq!(out, [10.0; 4]);
        path_window(&states, 1, 4, 2, &mut out).unwrap();
        assert_eq!(out, [10.0, 10.0, 11.0, 12.0]);
        assert!(path_window(&states, 1, 4, 3, &mut out).is_err());
        assert!(path_window(&states, 1, 4, 2, &mut out[..3]).is_err());
        assert!(path_window(&states[..], 2, 4, 0, &mut [0.0; 8]).is_err());

        let mut w = StateWindow::<8>::new(4, 1).unwrap();
        assert!(w.window().is_none());
        w.push(&[10.0]).unwrap();
        assert_eq!(w.window().unwrap(), &[10.0; 4]);
        w.push(&[11.0]).unwrap();
        w.push(&[12.0]).unwrap();
        assert_eq!(w.window().unwrap(), &[10.0, 10.0, 11.0, 12.0]);
        // Around the ring more than once: always the last four, oldest first.
        for v in 13..=22 {
            w.push(&[v as f32]).unwrap();
            let v = v as f32;
            assert_eq!(w.window().unwrap(), &[v - 3.0, v - 2.0, v - 1.0, v]);
        }
        assert!(w.push(&[1.0, 2.0]).is_err());
        w.reset();
        w.push(&[5.0]).unwrap();
        assert_eq!(w.window().unwrap(), &[5.0; 4]);
        assert!(StateWindow::<8>::new(3, 3).is_err());
        assert!(StateWindow::<8>::new(0, 3).is_err());
    }
}
