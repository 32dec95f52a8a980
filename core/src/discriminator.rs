//! The paper's discriminator over a window of `n` states, and the gate built the same way.
//!
//! `window [n][obs_dim] -> conv1d(f1, kernel 3, same) -> act -> conv1d(f2) -> act ->
//! flatten (n * f2, time-major) -> dense(hidden) -> ReLU -> dense(outputs)`.
//! A reward option has one output (a logit); the gate has one output per option (logits of
//! a softmax, see [`crate::reward`]).
//!
//! Parameters, in order: conv 1, conv 2, dense 1, dense 2 (layouts in [`crate::layers`]).
//! Scratch layout (length [`DiscShape::scratch_len`]): `[conv 1 outputs | conv 2 outputs |
//! hidden outputs | output logits]`, all after their activations.

use crate::error::{self, Error, check_dim};
use crate::layers::{Conv1d, Dense};
use crate::math::{Activation, relu};
use crate::params::Params;

/// Sizes of a discriminator (or gate) network.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct DiscShape {
    /// Window length `n` (states per input).
    pub window: usize,
    /// Observation size (the convolutions' input channels).
    pub obs_dim: usize,
    /// Filters of the two convolutions.
    pub filters: [usize; 2],
    /// Activation after each convolution: identity in the authors' code, ReLU as an option.
    pub conv_activation: Activation,
    /// Units of the dense hidden layer (ReLU).
    pub hidden: usize,
    /// Outputs: 1 for a reward option, the number of options for a gate.
    pub outputs: usize,
}

impl DiscShape {
    /// The paper's discriminator: filters 5 and 5, 128 hidden units, one logit, identity
    /// convolutions as in the authors' code.
    pub const fn paper(window: usize, obs_dim: usize) -> Self {
        DiscShape {
            window,
            obs_dim,
            filters: [5, 5],
            conv_activation: Activation::Identity,
            hidden: 128,
            outputs: 1,
        }
    }

    /// The same network with `outputs` outputs (a gate over that many options).
    pub const fn with_outputs(self, outputs: usize) -> Self {
        DiscShape { outputs, ..self }
    }

    /// Checks every size.
    pub fn validate(&self) -> Result<(), Error> {
        check_dim(self.window, "discriminator window")?;
        check_dim(self.obs_dim, "discriminator obs_dim")?;
        check_dim(self.filters[0], "discriminator filters[0]")?;
        check_dim(self.filters[1], "discriminator filters[1]")?;
        check_dim(self.hidden, "discriminator hidden")?;
        check_dim(self.outputs, "discriminator outputs")?;
        // n * f2 feeds a dense layer: keep it within the per-dimension limit too.
        check_dim(
            error::mul(self.window, self.filters[1])?,
            "window * filters[1]",
        )
    }

    /// Values in one input window.
    pub const fn input_len(&self) -> usize {
        self.window * self.obs_dim
    }

    /// The two convolutions.
    pub const fn convs(&self) -> [Conv1d; 2] {
        [
            Conv1d {
                length: self.window,
                in_ch: self.obs_dim,
                out_ch: self.filters[0],
            },
            Conv1d {
                length: self.window,
                in_ch: self.filters[0],
                out_ch: self.filters[1],
            },
        ]
    }

    /// The two dense layers.
    pub const fn denses(&self) -> [Dense; 2] {
        [
            Dense {
                input: self.window * self.filters[1],
                output: self.hidden,
            },
            Dense {
                input: self.hidden,
                output: self.outputs,
            },
        ]
    }

    /// Offsets of conv 1, conv 2, dense 1 and dense 2 within the parameters.
    pub const fn layer_offsets(&self) -> [usize; 4] {
        let [c1, c2] = self.convs();
        let [d1, _] = self.denses();
        let o1 = c1.param_count();
        let o2 = o1 + c2.param_count();
        [0, o1, o2, o2 + d1.param_count()]
    }

    /// Total parameters (valid after [`DiscShape::validate`]).
    pub const fn param_count(&self) -> usize {
        let [c1, c2] = self.convs();
        let [d1, d2] = self.denses();
        c1.param_count() + c2.param_count() + d1.param_count() + d2.param_count()
    }

    /// Lengths of the four scratch parts (conv 1, conv 2, hidden, outputs).
    pub const fn scratch_parts(&self) -> [usize; 4] {
        [
            self.window * self.filters[0],
            self.window * self.filters[1],
            self.hidden,
            self.outputs,
        ]
    }

    /// Scratch values a forward pass needs.
    pub const fn scratch_len(&self) -> usize {
        let [a, b, c, d] = self.scratch_parts();
        a + b + c + d
    }

    /// Checks a parameter source and scratch length against the shape.
    pub fn check<P: Params + ?Sized>(&self, p: &P, scratch_len: usize) -> Result<(), Error> {
        self.validate()?;
        error::expect_len(self.param_count(), p.len(), error::param_len)?;
        error::check_scratch(self.scratch_len(), scratch_len)
    }

    /// Forward pass over one window (`[s_{t-n+1} .. s_t]`, time-major). Fills `scratch` and
    /// returns the output logits, a slice of it.
    pub fn forward<'s, P: Params + ?Sized>(
        &self,
        p: &P,
        window: &[f32],
        scratch: &'s mut [f32],
    ) -> Result<&'s [f32], Error> {
        self.check(p, scratch.len())?;
        error::expect_len(self.input_len(), window.len(), error::input_len)?;
        self.forward_unchecked(p, window, scratch);
        let start = self.scratch_len() - self.outputs;
        Ok(scratch.get(start..start + self.outputs).unwrap_or(&[]))
    }

    /// The forward pass once [`DiscShape::check`] has passed.
    pub fn forward_unchecked<P: Params + ?Sized>(
        &self,
        p: &P,
        window: &[f32],
        scratch: &mut [f32],
    ) {
        let [c1, c2] = self.convs();
        let [d1, d2] = self.denses();
        let [o1, o2, o3, o4] = self.layer_offsets();
        let [n1, n2, n3, _] = self.scratch_parts();
        let (a1, rest) = scratch.split_at_mut(n1.min(scratch.len()));
        let (a2, rest) = rest.split_at_mut(n2.min(rest.len()));
        let (h, out) = rest.split_at_mut(n3.min(rest.len()));
        c1.forward(p, o1, window, a1);
        self.conv_activation.apply(a1);
        c2.forward(p, o2, a1, a2);
        self.conv_activation.apply(a2);
        d1.forward(p, o3, a2, h);
        h.iter_mut().for_each(|v| *v = relu(*v));
        d2.forward(p, o4, h, out);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_sizes() {
        let d = DiscShape::paper(4, 4);
        d.validate().unwrap();
        // conv1 3*4*5+5, conv2 3*5*5+5, dense 20*128+128, out 128+1
        assert_eq!(d.param_count(), 65 + 80 + 2688 + 129);
        assert_eq!(d.scratch_len(), 20 + 20 + 128 + 1);
        assert_eq!(d.with_outputs(4).param_count(), 65 + 80 + 2688 + 516);
    }

    #[test]
    fn hand_computed_forward() {
        // n = 2, obs 1, filters [1, 1], hidden 1, one output: small enough to do by hand.
        let d = DiscShape {
            window: 2,
            obs_dim: 1,
            filters: [1, 1],
            conv_activation: Activation::Identity,
            hidden: 1,
            outputs: 1,
        };
        #[rustfmt::skip]
        let p = [
            1.0, 2.0, 3.0, 0.0,   // conv1 K[0..3], b
            0.0, 1.0, 1.0, 0.5,   // conv2 K, b
            1.0, -1.0, 0.0,       // dense1 W (2x1), b
            2.0, 0.25,            // dense2 W, b
        ];
        assert_eq!(d.param_count(), p.len());
        let mut s = [0.0; 6];
        let z = d.forward(&p[..], &[1.0, 2.0], &mut s).unwrap()[0];
        // conv1: y0 = 2*1 + 3*2 = 8; y1 = 1*1 + 2*2 = 5
        // conv2: y0 = 0.5 + 1*8 + 1*5 = 13.5; y1 = 0.5 + 0*8 + 1*5 = 5.5
        // dense1: 13.5 - 5.5 = 8 -> relu 8; out = 0.25 + 16 = 16.25
        assert_eq!(&s[..5], &[8.0, 5.0, 13.5, 5.5, 8.0]);
        assert_eq!(z, 16.25);
        // ReLU convolutions clip a negative conv output.
        let d_relu = DiscShape {
            conv_activation: Activation::Relu,
            ..d
        };
        let mut p2 = p;
        p2[3] = -100.0;
        let z2 = d_relu.forward(&p2[..], &[1.0, 2.0], &mut s).unwrap()[0];
        // conv1 -> [0, 0] after relu; conv2 -> [0.5, 0.5]; dense1 0; out 0.25
        assert_eq!(z2, 0.25);
    }

    #[test]
    fn rejects_wrong_window_length() {
        let d = DiscShape::paper(4, 4);
        let p = [0.0f32; 2962];
        let mut s = [0.0f32; 169];
        assert_eq!(
            d.forward(&p[..], &[0.0; 15], &mut s),
            Err(Error::InputLen {
                expected: 16,
                got: 15
            })
        );
        assert!(d.forward(&p[..], &[0.0; 16], &mut s).is_ok());
    }
}
