//! The int8 format (version 2): every committed int8 fixture replays bit for bit, old and
//! new versions are told apart, and every quantised tensor's bad value is refused by
//! `load` with a named error.

use gairl_runtime::error::{LoadError, Section};
use gairl_runtime::fuzzing::load_and_eval;
use gairl_runtime::int8::wire::{QPayload, Tensor};
use gairl_runtime::int8::{self, QLoadError, encode};

const FIXTURES: [(&str, &[u8], &[u8]); 4] = [
    (
        "cartpole-v0-expert",
        include_bytes!("../../fixtures/int8/cartpole-v0-expert.gairl"),
        include_bytes!("../../fixtures/int8/cartpole-v0-expert.golden"),
    ),
    (
        "gairl-n4",
        include_bytes!("../../fixtures/int8/gairl-n4.gairl"),
        include_bytes!("../../fixtures/int8/gairl-n4.golden"),
    ),
    (
        "mixgan",
        include_bytes!("../../fixtures/int8/mixgan.gairl"),
        include_bytes!("../../fixtures/int8/mixgan.golden"),
    ),
    (
        "optiongan",
        include_bytes!("../../fixtures/int8/optiongan.gairl"),
        include_bytes!("../../fixtures/int8/optiongan.golden"),
    ),
];

const N4: &[u8] = FIXTURES[1].1;

#[test]
fn every_int8_fixture_reproduces_bit_for_bit() {
    for (name, model, golden) in FIXTURES {
        let m = int8::load(model).unwrap_or_else(|e| panic!("{name}: {e}"));
        let r = int8::golden::verify(&m, golden).unwrap_or_else(|e| panic!("{name}: {e}"));
        println!("{name}: {} values over {} records", r.checked, r.records);
        assert_eq!(r.mismatches, 0, "{name}: {:?}", r.first_mismatch);
        assert!(r.passed() && r.episodes == 3 && r.records > 20, "{name}");
    }
}

#[test]
fn a_changed_bit_of_a_weight_is_a_golden_mismatch() {
    // The replay can fail: flip one int8 weight of the policy's first layer.
    let p = payload(N4);
    let pw = p.policy.unwrap();
    let mut w = pw.layers[0].weights.0.to_vec();
    w[7] ^= 0x40;
    let mut bad = p;
    let mut pw2 = pw;
    pw2.layers[0].weights = Tensor(&w);
    bad.policy = Some(pw2);
    let bytes = encode(&bad).unwrap();
    let m = int8::load(&bytes).unwrap();
    let r = int8::golden::verify(&m, FIXTURES[1].2).unwrap();
    assert!(r.mismatches > 0);
}

fn payload(file: &[u8]) -> QPayload<'_> {
    postcard::from_bytes(&file[28..]).unwrap()
}

#[test]
fn format_md_quotes_the_v2_schema_and_hash() {
    let doc = include_str!("../FORMAT.md");
    let joined: String = int8::SCHEMA.split(';').collect::<Vec<_>>().join(";\n");
    assert!(
        doc.contains(&joined),
        "FORMAT.md's int8 section lacks the schema"
    );
    assert!(doc.contains(&format!("0x{:016x}", int8::SCHEMA_HASH)));
    assert!(doc.contains(&format!("{} bytes", int8::SCHEMA.len())));
}

#[test]
fn versions_are_told_apart_and_the_encoding_is_canonical() {
    let v1 = include_bytes!("../../fixtures/gairl-n4.gairl");
    assert_eq!(
        int8::load(v1).unwrap_err(),
        QLoadError::Load(LoadError::UnsupportedVersion {
            found: 1,
            supported: 2
        })
    );
    assert_eq!(
        gairl_runtime::load(N4).unwrap_err(),
        LoadError::UnsupportedVersion {
            found: 2,
            supported: 5
        }
    );
    assert_eq!(encode(&payload(N4)).unwrap(), N4);
    for (name, model, _) in FIXTURES {
        let out = load_and_eval(&[&[0x1E], &7u64.to_le_bytes()[..], model].concat());
        assert!(out.loaded && out.policy_steps > 0, "{name}: {out:?}");
    }
    assert!(int8::SCHEMA.starts_with("gairl-model/2;"));
    assert_eq!(
        int8::SCHEMA_HASH,
        gairl_runtime::schema::fnv1a64(int8::SCHEMA.as_bytes())
    );
}

/// `f32` values as little-endian bytes with value `i` replaced by `v`.
fn with_f32(t: &[u8], i: usize, v: f32) -> Vec<u8> {
    let mut b = t.to_vec();
    b[4 * i..4 * i + 4].copy_from_slice(&v.to_le_bytes());
    b
}

/// Loads `p` re-encoded.
fn load_err(p: &QPayload<'_>) -> QLoadError {
    int8::load(&encode(p).unwrap()).unwrap_err()
}

#[test]
fn bad_scales_multipliers_shifts_and_tables_are_named() {
    let p = payload(N4);
    let (pol, rew) = (p.policy.unwrap(), p.reward.unwrap());
    let (s, r) = (Section::Policy, Section::Reward);
    for v in [0.0, -1.0, f32::NAN, f32::INFINITY] {
        let b = with_f32(pol.input.inv_scale.0, 2, v);
        let mut q = p;
        q.policy = Some(int8::wire::QPolicyWire {
            input: int8::wire::QInputWire {
                inv_scale: Tensor(&b),
                ..pol.input
            },
            ..pol
        });
        assert_eq!(
            load_err(&q),
            QLoadError::BadScale {
                section: s,
                tensor: "input inv_scale",
                index: 2
            }
        );
        let b = with_f32(rew.out.scale.0, 0, v);
        let mut q = p;
        q.reward = Some(int8::wire::QRewardWire {
            out: int8::wire::QFinalWire {
                scale: Tensor(&b),
                ..rew.out
            },
            ..rew
        });
        assert_eq!(
            load_err(&q),
            QLoadError::BadScale {
                section: r,
                tensor: "output scale",
                index: 0
            }
        );
    }
    for m in [0i32, -5] {
        let mut b = rew.layers[2].mult.0.to_vec();
        b[12..16].copy_from_slice(&m.to_le_bytes());
        let mut layers = rew.layers;
        layers[2].mult = Tensor(&b);
        let mut q = p;
        q.reward = Some(int8::wire::QRewardWire { layers, ..rew });
        assert_eq!(
            load_err(&q),
            QLoadError::BadMultiplier {
                section: r,
                layer: 3,
                index: 3
            }
        );
    }
    for sh in [31i8, -32, 127] {
        let mut b = pol.layers[1].shift.0.to_vec();
        b[5] = sh as u8;
        let mut layers = pol.layers;
        layers[1].shift = Tensor(&b);
        let mut q = p;
        q.policy = Some(int8::wire::QPolicyWire { layers, ..pol });
        assert_eq!(
            load_err(&q),
            QLoadError::BadShift {
                section: s,
                layer: 2,
                index: 5,
                shift: sh
            }
        );
    }
    // A tanh table of 255 entries, and a table on an identity convolution.
    let short = &pol.layers[0].table.0[..255];
    let mut layers = pol.layers;
    layers[0].table = Tensor(short);
    let mut q = p;
    q.policy = Some(int8::wire::QPolicyWire { layers, ..pol });
    assert_eq!(
        load_err(&q),
        QLoadError::TableLen {
            section: s,
            layer: 1,
            expected: 256,
            got: 255
        }
    );
    let mut layers = rew.layers;
    layers[0].table = pol.layers[0].table;
    let mut q = p;
    q.reward = Some(int8::wire::QRewardWire { layers, ..rew });
    assert_eq!(
        load_err(&q),
        QLoadError::TableLen {
            section: r,
            layer: 1,
            expected: 0,
            got: 256
        }
    );
    // A tensor one byte short.
    let w = &pol.out.weights.0[1..];
    let mut q = p;
    q.policy = Some(int8::wire::QPolicyWire {
        out: int8::wire::QFinalWire {
            weights: Tensor(w),
            ..pol.out
        },
        ..pol
    });
    assert_eq!(
        load_err(&q),
        QLoadError::TensorLen {
            section: s,
            tensor: "output weights",
            expected: 200,
            got: 199
        }
    );
    let msg = load_err(&q).to_string();
    assert!(
        msg.contains("policy") && msg.contains("output weights"),
        "{msg}"
    );
}
