//! Loading an int8 (version 2) file: the version-1 checks on the header and the payload's
//! encoding and sizes, then every quantised tensor's length and values.

use gairl_core::discriminator::DiscShape;
use gairl_core::env::EnvId;
use gairl_core::int8::{QDisc, QInput, QLinear, QOutput, QPolicy};
use gairl_core::math::Activation;
use gairl_core::policy::PolicyShape;
use gairl_core::reward::{Combine, RewardForm, RewardShape};

use super::error::QLoadError;
use super::schema::{SCHEMA_HASH, VERSION};
use super::wire::{QFinalWire, QHiddenWire, QInputWire, QPayload, QPolicyWire, QRewardWire};
use crate::error::{LoadError, Section};
use crate::header::Header;
use crate::model::{Meta, activation, dim, meta, same_as_env};

/// A loaded, fully validated int8 model file.
#[derive(Debug, Clone, Copy)]
pub struct QModel<'a> {
    /// The file's header.
    pub header: Header,
    /// The environment.
    pub env: EnvId,
    /// Provenance.
    pub meta: Meta<'a>,
    /// The int8 policy, if any.
    pub policy: Option<QPolicy<'a>>,
    /// The int8 reward model, if any.
    pub reward: Option<QReward<'a>>,
}

/// A validated int8 reward model: its shape, input quantiser and stacked networks.
#[derive(Debug, Clone, Copy)]
pub struct QReward<'a> {
    /// Sizes, options, combination and form.
    pub shape: RewardShape,
    /// The observation quantiser.
    pub input: QInput<'a>,
    layers: [QHiddenWire<'a>; 3],
    out: QFinalWire<'a>,
}

/// Reads an int8 model file, checking everything first: the header (version 2, its own
/// schema hash), checksum, encoding and sizes as version 1 does (`FORMAT.md`), then each
/// section's tensors in file order: lengths, then positive finite scales, positive
/// multipliers, shifts in `-31..=30` and activation tables of 256 entries.
pub fn load(bytes: &[u8]) -> Result<QModel<'_>, QLoadError> {
    let header = Header::parse_as(bytes, VERSION, SCHEMA_HASH)?;
    let payload = header.payload(bytes)?;
    let (p, rest) = postcard::take_from_bytes::<QPayload<'_>>(payload)
        .map_err(|e| LoadError::Decode(e.into()))?;
    if !rest.is_empty() {
        return Err(LoadError::TrailingBytes {
            extra: rest.len() as u64,
        }
        .into());
    }
    if !super::wire::is_canonical(&p, payload) {
        return Err(LoadError::NonCanonical.into());
    }
    let env = crate::schema::env_from_v1_tag(p.env).ok_or(LoadError::UnknownEnv(p.env))?;
    same_as_env("obs_dim", env.obs_dim(), p.obs_dim)?;
    same_as_env("n_actions", env.n_actions(), p.n_actions)?;
    let meta = meta(p.meta.as_v1())?;
    if p.policy.is_none() && p.reward.is_none() {
        return Err(LoadError::Empty.into());
    }
    let policy = p.policy.map(|w| policy(w, env)).transpose()?;
    let reward = p.reward.map(|w| reward(w, env)).transpose()?;
    Ok(QModel {
        header,
        env,
        meta,
        policy,
        reward,
    })
}

/// Per network: input zero points, weights and outputs of a layer.
#[derive(Clone, Copy)]
struct Dims {
    in_zp: u64,
    weights: u64,
    outputs: u64,
}

const fn dense(input: usize, output: usize) -> Dims {
    Dims {
        in_zp: input as u64,
        weights: input as u64 * output as u64,
        outputs: output as u64,
    }
}

const fn conv(in_ch: usize, out_ch: usize) -> Dims {
    Dims {
        in_zp: in_ch as u64,
        weights: 3 * in_ch as u64 * out_ch as u64,
        outputs: out_ch as u64,
    }
}

fn len(s: Section, tensor: &'static str, b: &[u8], expected: u64) -> Result<(), QLoadError> {
    let got = b.len() as u64;
    if got == expected {
        Ok(())
    } else {
        Err(QLoadError::TensorLen {
            section: s,
            tensor,
            expected,
            got,
        })
    }
}

fn words(b: &[u8]) -> impl Iterator<Item = u32> + '_ {
    b.chunks_exact(4)
        .map(|c| u32::from_le_bytes([c[0], c[1], c[2], c[3]]))
}

fn scales(s: Section, tensor: &'static str, b: &[u8]) -> Result<(), QLoadError> {
    match words(b).position(|w| {
        let v = f32::from_bits(w);
        !(v > 0.0 && v.is_finite())
    }) {
        Some(index) => Err(QLoadError::BadScale {
            section: s,
            tensor,
            index,
        }),
        None => Ok(()),
    }
}

fn input(s: Section, w: &QInputWire<'_>, d: usize) -> Result<(), QLoadError> {
    len(s, "input inv_scale", w.inv_scale.0, 4 * d as u64)?;
    len(s, "input zero points", w.zp.0, d as u64)?;
    scales(s, "input inv_scale", w.inv_scale.0)
}

/// Checks hidden layer `layer` (1-based) of `nets` stacked networks.
fn hidden(
    s: Section,
    layer: usize,
    w: &QHiddenWire<'_>,
    d: Dims,
    nets: u64,
    act: Activation,
) -> Result<(), QLoadError> {
    len(s, "in_zp", w.in_zp.0, nets * d.in_zp)?;
    len(s, "weights", w.weights.0, nets * d.weights)?;
    len(s, "bias", w.bias.0, 4 * nets * d.outputs)?;
    len(s, "mult", w.mult.0, 4 * nets * d.outputs)?;
    len(s, "shift", w.shift.0, nets * d.outputs)?;
    len(s, "zp", w.zp.0, nets)?;
    let expected = match act {
        Activation::Tanh | Activation::Sigmoid => 256 * nets,
        Activation::Identity | Activation::Relu => 0,
    };
    let got = w.table.0.len() as u64;
    if got != expected {
        return Err(QLoadError::TableLen {
            section: s,
            layer,
            expected,
            got,
        });
    }
    if let Some(index) = words(w.mult.0).position(|m| m as i32 <= 0) {
        return Err(QLoadError::BadMultiplier {
            section: s,
            layer,
            index,
        });
    }
    let range = gairl_core::int8::requant::SHIFT_MIN..=gairl_core::int8::requant::SHIFT_MAX;
    if let Some(index) = w.shift.0.iter().position(|&v| !range.contains(&(v as i8))) {
        let shift = w.shift.0.get(index).map_or(0, |&v| v as i8);
        return Err(QLoadError::BadShift {
            section: s,
            layer,
            index,
            shift,
        });
    }
    Ok(())
}

fn last(
    s: Section,
    w: &QFinalWire<'_>,
    in_zp: u64,
    weights: u64,
    outputs: u64,
) -> Result<(), QLoadError> {
    len(s, "output in_zp", w.in_zp.0, in_zp)?;
    len(s, "output weights", w.weights.0, weights)?;
    len(s, "output bias", w.bias.0, 4 * outputs)?;
    len(s, "output scale", w.scale.0, 4 * outputs)?;
    scales(s, "output scale", w.scale.0)
}

fn shape_err(section: Section) -> impl Fn(gairl_core::Error) -> QLoadError {
    move |error| LoadError::Shape { section, error }.into()
}

fn policy(w: QPolicyWire<'_>, env: EnvId) -> Result<QPolicy<'_>, QLoadError> {
    let s = Section::Policy;
    let shape = PolicyShape {
        obs_dim: env.obs_dim(),
        hidden: w.hidden.map(dim),
        n_actions: env.n_actions(),
        activation: activation(w.activation)?,
    };
    shape.validate().map_err(shape_err(s))?;
    input(s, &w.input, shape.obs_dim)?;
    let [l1, l2, l3] = shape.layers();
    for (i, (lw, l)) in w.layers.iter().zip([l1, l2]).enumerate() {
        hidden(s, i + 1, lw, dense(l.input, l.output), 1, shape.activation)?;
    }
    let d = dense(l3.input, l3.output);
    last(s, &w.out, d.in_zp, d.weights, d.outputs)?;
    let [a, b] = w.layers;
    Ok(QPolicy {
        shape,
        input: input_view(&w.input),
        hidden: [
            net_hidden(&a, dense(l1.input, l1.output), 0, shape.activation),
            net_hidden(&b, dense(l2.input, l2.output), 0, shape.activation),
        ],
        out: (
            QLinear {
                in_zp: w.out.in_zp.0,
                weights: w.out.weights.0,
                bias: w.out.bias.0,
            },
            w.out.scale.0,
        ),
    })
}

fn input_view<'a>(w: &QInputWire<'a>) -> QInput<'a> {
    QInput {
        inv_scale: w.inv_scale.0,
        zp: w.zp.0,
    }
}

/// `len` bytes of `b` from `at` (empty out of range, which the checks rule out).
fn part(b: &[u8], at: u64, len: u64) -> &[u8] {
    let (at, len) = (at as usize, len as usize);
    b.get(at..at.saturating_add(len)).unwrap_or(&[])
}

/// Network `k`'s view of a stacked hidden layer.
fn net_hidden<'a>(
    w: &QHiddenWire<'a>,
    d: Dims,
    k: u64,
    act: Activation,
) -> (QLinear<'a>, QOutput<'a>) {
    let o = d.outputs;
    let table = match act {
        Activation::Tanh | Activation::Sigmoid => part(w.table.0, 256 * k, 256),
        _ => &[],
    };
    (
        QLinear {
            in_zp: part(w.in_zp.0, k * d.in_zp, d.in_zp),
            weights: part(w.weights.0, k * d.weights, d.weights),
            bias: part(w.bias.0, 4 * k * o, 4 * o),
        },
        QOutput {
            mult: part(w.mult.0, 4 * k * o, 4 * o),
            shift: part(w.shift.0, k * o, o),
            zp: part(w.zp.0, k, 1).first().map_or(0, |&v| v as i8),
            activation: act,
            table,
        },
    )
}

fn disc_dims(d: &DiscShape) -> [Dims; 3] {
    let [c1, c2] = d.convs();
    let [d1, _] = d.denses();
    [
        conv(c1.in_ch, c1.out_ch),
        conv(c2.in_ch, c2.out_ch),
        dense(d1.input, d1.output),
    ]
}

fn reward(w: QRewardWire<'_>, env: EnvId) -> Result<QReward<'_>, QLoadError> {
    let s = Section::Reward;
    let disc = DiscShape {
        window: dim(w.window),
        obs_dim: env.obs_dim(),
        filters: w.filters.map(dim),
        conv_activation: activation(w.conv_activation)?,
        hidden: dim(w.hidden),
        outputs: 1,
    };
    let shape = RewardShape {
        disc,
        options: dim(w.options),
        combine: Combine::from_tag(w.combine).ok_or(LoadError::UnknownCombine(w.combine))?,
        form: RewardForm::from_tag(w.form).ok_or(LoadError::UnknownForm(w.form))?,
    };
    shape.validate().map_err(shape_err(s))?;
    input(s, &w.input, disc.obs_dim)?;
    let nets = nets(&shape);
    let acts = [disc.conv_activation, disc.conv_activation, Activation::Relu];
    for (i, ((lw, d), act)) in w.layers.iter().zip(disc_dims(&disc)).zip(acts).enumerate() {
        hidden(s, i + 1, lw, d, nets, act)?;
    }
    let (h, omega) = (disc.hidden as u64, shape.options as u64);
    let outputs = omega * if shape.has_gate() { 2 } else { 1 };
    last(s, &w.out, nets * h, h * outputs, outputs)?;
    Ok(QReward {
        shape,
        input: input_view(&w.input),
        layers: w.layers,
        out: w.out,
    })
}

/// Stacked networks: Ω options, plus the gate when Ω > 1.
fn nets(shape: &RewardShape) -> u64 {
    shape.options as u64 + u64::from(shape.has_gate())
}

impl<'a> QReward<'a> {
    /// Network `k`: option `k` for `k < Ω`, the gate for `k == Ω`.
    pub fn net(&self, k: usize) -> QDisc<'a> {
        let d = &self.shape.disc;
        let dims = disc_dims(d);
        let acts = [d.conv_activation, d.conv_activation, Activation::Relu];
        let k64 = k as u64;
        let hidden = core::array::from_fn(|i| net_hidden(&self.layers[i], dims[i], k64, acts[i]));
        let (h, omega) = (d.hidden as u64, self.shape.options as u64);
        // Options have one output each; the gate, after them, Ω.
        let (outs, first_out) = if k64 < omega {
            (1, k64)
        } else {
            (omega, omega)
        };
        let o = &self.out;
        QDisc {
            hidden,
            out: (
                QLinear {
                    in_zp: part(o.in_zp.0, k64 * h, h),
                    weights: part(o.weights.0, first_out * h, outs * h),
                    bias: part(o.bias.0, 4 * first_out, 4 * outs),
                },
                part(o.scale.0, 4 * first_out, 4 * outs),
            ),
        }
    }
}
