//! The int8 tensors of a policy and of a reward model, built from the float weights and
//! the calibrated ranges, owned until they are encoded.

use super::affine::{self, Affine, Range};
use super::calibrate;
use anyhow::{Result, bail};
use gairl_core::math::Activation;
use gairl_core::policy::PolicyShape;
use gairl_core::reward::RewardShape;
use gairl_runtime::int8::wire::{
    QFinalWire, QHiddenWire, QInputWire, QPolicyWire, QRewardWire, Tensor,
};

/// The observation quantiser and the real step of each observation value.
pub struct Input {
    inv_scale: Vec<u8>,
    zp: Vec<u8>,
    /// Real value of one step of each observation value.
    pub scale: Vec<f64>,
}

/// Codes each observation value over its calibrated range widened by 10% on each side
/// (policies leave the demonstrations' states a little).
pub fn input(ranges: &[Range]) -> Input {
    let (mut inv_scale, mut zp, mut scale) = (Vec::new(), Vec::new(), Vec::new());
    for r in ranges {
        let m = 0.1 * (r.hi - r.lo).max(0.0);
        let a = Affine::of(Range {
            lo: r.lo - m,
            hi: r.hi + m,
        });
        let inv = (1.0 / a.scale) as f32;
        inv_scale.extend_from_slice(&inv.to_le_bytes());
        zp.push(a.zp as u8);
        // The step the runtime applies is 1 / inv (f32), not a.scale.
        scale.push(1.0 / f64::from(inv));
    }
    Input {
        inv_scale,
        zp,
        scale,
    }
}

impl Input {
    fn wire(&self) -> QInputWire<'_> {
        QInputWire {
            inv_scale: Tensor(&self.inv_scale),
            zp: Tensor(&self.zp),
        }
    }
}

/// A hidden layer of every stacked network.
#[derive(Default)]
pub struct Hidden {
    in_zp: Vec<u8>,
    weights: Vec<u8>,
    bias: Vec<u8>,
    mult: Vec<u8>,
    shift: Vec<u8>,
    zp: Vec<u8>,
    table: Vec<u8>,
}

/// What one network's hidden layer passes on: the code of its output.
#[derive(Clone)]
pub struct Code {
    /// Real step per input of the next layer's rows.
    pub scale: Vec<f64>,
    /// Zero point per input value.
    pub zp: Vec<u8>,
}

impl Hidden {
    /// Appends one network's layer: weights `w` (`rows x out`), biases `b`, input code
    /// `x` (per row: `x.scale[r % x.scale.len()]`), pre-activation range `pre`. Returns
    /// the output's code (per output value of the layer).
    pub fn push(
        &mut self,
        w: &[f32],
        b: &[f32],
        x: &Code,
        pre: Range,
        act: Activation,
    ) -> Result<Affine> {
        let ch = x.scale.len();
        let rows = w.len() / b.len().max(1);
        let row_scale: Vec<f64> = (0..rows).map(|r| x.scale[r % ch]).collect();
        let q = affine::weights(w, b, &row_scale);
        let pre = Affine::of(affine::coded_range(act, pre));
        for a in &q.acc_scale {
            let Some((m, s)) = affine::multiplier(a / pre.scale) else {
                bail!(
                    "a requantisation multiplier {} is outside what int8 codes",
                    a / pre.scale
                );
            };
            self.mult.extend_from_slice(&m.to_le_bytes());
            self.shift.push(s as u8);
        }
        self.in_zp.extend_from_slice(&x.zp);
        self.weights.extend_from_slice(&q.w);
        self.bias.extend_from_slice(&q.b);
        self.zp.push(pre.zp as u8);
        self.table.extend(affine::table(act, pre));
        Ok(affine::output_code(act, pre))
    }

    fn wire(&self) -> QHiddenWire<'_> {
        QHiddenWire {
            in_zp: Tensor(&self.in_zp),
            weights: Tensor(&self.weights),
            bias: Tensor(&self.bias),
            mult: Tensor(&self.mult),
            shift: Tensor(&self.shift),
            zp: Tensor(&self.zp),
            table: Tensor(&self.table),
        }
    }
}

/// The last layer of every stacked network.
#[derive(Default)]
pub struct Final {
    in_zp: Vec<u8>,
    weights: Vec<u8>,
    bias: Vec<u8>,
    scale: Vec<u8>,
}

impl Final {
    /// Appends one network's output layer.
    pub fn push(&mut self, w: &[f32], b: &[f32], x: &Code) {
        let row_scale: Vec<f64> = (0..w.len() / b.len())
            .map(|r| x.scale[r % x.scale.len()])
            .collect();
        let q = affine::weights(w, b, &row_scale);
        self.in_zp.extend_from_slice(&x.zp);
        self.weights.extend_from_slice(&q.w);
        self.bias.extend_from_slice(&q.b);
        for a in q.acc_scale {
            self.scale.extend_from_slice(&(a as f32).to_le_bytes());
        }
    }

    fn wire(&self) -> QFinalWire<'_> {
        QFinalWire {
            in_zp: Tensor(&self.in_zp),
            weights: Tensor(&self.weights),
            bias: Tensor(&self.bias),
            scale: Tensor(&self.scale),
        }
    }
}

/// `n` copies of a code's per-value zero point and scale (a layer's output seen as the
/// `n` inputs of the next).
fn spread(a: Affine, n: usize) -> Code {
    Code {
        scale: vec![a.scale; n],
        zp: vec![a.zp as u8; n],
    }
}

/// The quantised policy.
pub struct Policy {
    shape: PolicyShape,
    input: Input,
    layers: [Hidden; 2],
    out: Final,
}

/// Quantises a policy calibrated on `states`.
pub fn policy(shape: &PolicyShape, w: &[f32], states: &[f32]) -> Result<Policy> {
    let input = input(&calibrate::inputs(states, shape.obs_dim));
    let pre = calibrate::policy(shape, w, states);
    let ls = shape.layers();
    let offs = shape.layer_offsets();
    let part = |i: usize| {
        let (o, b) = (offs[i], offs[i] + ls[i].bias_offset());
        (&w[o..b], &w[b..b + ls[i].output])
    };
    let mut code = Code {
        scale: input.scale.clone(),
        zp: input.zp.clone(),
    };
    let mut layers = [Hidden::default(), Hidden::default()];
    for (i, l) in layers.iter_mut().enumerate() {
        let (lw, lb) = part(i);
        code = spread(
            l.push(lw, lb, &code, pre[i], shape.activation)?,
            ls[i].output,
        );
    }
    let mut out = Final::default();
    let (lw, lb) = part(2);
    out.push(lw, lb, &code);
    Ok(Policy {
        shape: *shape,
        input,
        layers,
        out,
    })
}

impl Policy {
    /// The section as it goes into the file.
    pub(crate) fn wire(&self) -> QPolicyWire<'_> {
        QPolicyWire {
            hidden: self.shape.hidden.map(|h| h as u32),
            activation: self.shape.activation.tag(),
            input: self.input.wire(),
            layers: [self.layers[0].wire(), self.layers[1].wire()],
            out: self.out.wire(),
        }
    }
}

/// The quantised reward model.
pub struct Reward {
    shape: RewardShape,
    input: Input,
    layers: [Hidden; 3],
    out: Final,
}

/// Quantises a reward model calibrated on `windows`: each option and the gate with its
/// own ranges, all sharing one observation quantiser.
pub fn reward(shape: &RewardShape, w: &[f32], windows: &[f32]) -> Result<Reward> {
    let d = shape.disc;
    let input = input(&calibrate::inputs(windows, d.obs_dim));
    let nets = shape.options + usize::from(shape.has_gate());
    let mut layers = [Hidden::default(), Hidden::default(), Hidden::default()];
    let mut out = Final::default();
    for k in 0..nets {
        let (net, at) = if k < shape.options {
            (d, shape.option_offset(k))
        } else {
            (shape.gate(), shape.gate_offset())
        };
        let p = &w[at..at + net.param_count()];
        let pre = calibrate::disc(&net, p, windows);
        let [c1, c2] = net.convs();
        let [d1, d2] = net.denses();
        let offs = net.layer_offsets();
        let sizes = [
            (c1.bias_offset(), c1.out_ch),
            (c2.bias_offset(), c2.out_ch),
            (d1.bias_offset(), d1.output),
            (d2.bias_offset(), d2.output),
        ];
        let part = |i: usize| {
            let (o, b) = (offs[i], offs[i] + sizes[i].0);
            (&p[o..b], &p[b..b + sizes[i].1])
        };
        let acts = [d.conv_activation, d.conv_activation, Activation::Relu];
        // Conv codes are per channel (one per tensor here); the dense layer sees n * f1.
        let widths = [c1.out_ch, d1.input, d1.output];
        let mut code = Code {
            scale: input.scale.clone(),
            zp: input.zp.clone(),
        };
        for (i, l) in layers.iter_mut().enumerate() {
            let (lw, lb) = part(i);
            code = spread(l.push(lw, lb, &code, pre[i], acts[i])?, widths[i]);
        }
        let (lw, lb) = part(3);
        out.push(lw, lb, &code);
    }
    Ok(Reward {
        shape: *shape,
        input,
        layers,
        out,
    })
}

impl Reward {
    /// The section as it goes into the file.
    pub(crate) fn wire(&self) -> QRewardWire<'_> {
        let d = &self.shape.disc;
        QRewardWire {
            window: d.window as u32,
            filters: d.filters.map(|f| f as u32),
            conv_activation: d.conv_activation.tag(),
            hidden: d.hidden as u32,
            options: self.shape.options as u32,
            combine: self.shape.combine.tag(),
            form: self.shape.form.tag(),
            input: self.input.wire(),
            layers: [
                self.layers[0].wire(),
                self.layers[1].wire(),
                self.layers[2].wire(),
            ],
            out: self.out.wire(),
        }
    }
}
