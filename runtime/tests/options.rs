//! Format version 5, the options policy: a round trip keeps every byte, every truncation
//! and flipped byte is an error (never a panic), and the selection's rules are errors by
//! name: no reward, a reward without a top-1 gate, another option count, an unknown
//! layout, wrong weight lengths, an options head in a version-4 file.

use gairl_core::policy_options::Layout;
use gairl_core::reward::{Combine, RewardShape};
use gairl_runtime::{
    DecodeError, EncodeError, LoadError, ModelSpec, OptionsRunner, PolicySpec, Section,
    VERSION_OPTIONS, encode, load,
};

const FILES: [&[u8]; 2] = [
    include_bytes!("../../fixtures/options-separate.gairl"),
    include_bytes!("../../fixtures/options-shared.gairl"),
];

fn spec(i: usize) -> ModelSpec {
    load(FILES[i]).unwrap().to_spec()
}

fn refused(s: &ModelSpec) -> LoadError {
    match encode(s) {
        Err(EncodeError::Invalid(e)) => e,
        other => panic!("expected a refusal, got {other:?}"),
    }
}

#[test]
fn files_load_as_version_5_and_round_trip_byte_for_byte() {
    for (file, layout) in FILES.into_iter().zip([Layout::Separate, Layout::Shared]) {
        let m = load(file).unwrap();
        assert_eq!(m.header().version, VERSION_OPTIONS);
        assert!(m.policy().is_none());
        let o = m.options().unwrap();
        assert_eq!((o.heads(), o.shape().layout), (3, layout));
        assert_eq!(o.reward().options(), 3);
        assert_eq!(encode(&m.to_spec()).unwrap(), file);
    }
}

#[test]
fn the_runner_needs_an_observation_and_exposes_the_head() {
    let m = load(FILES[1]).unwrap();
    let mut r = OptionsRunner::<64, 256>::new(m.options().unwrap()).unwrap();
    assert!(r.probs().is_err());
    r.observe(&[0.01, -0.02, 0.03, 0.04]).unwrap();
    let p = r.probs().unwrap();
    let (head, probs) = (p.head, p.probs.to_vec());
    assert!(head < 3 && probs.len() == 2);
    let a = r.act().unwrap();
    assert_eq!(a.head, head);
    assert!(r.act_sampled(1.0).is_err());
    assert!(r.observe(&[f32::NAN, 0.0, 0.0, 0.0]).is_err());
    assert!(r.observe(&[0.0; 3]).is_err());
    // Buffers too small are refused when the runner is built.
    assert!(OptionsRunner::<64, 8>::new(m.options().unwrap()).is_err());
    assert!(OptionsRunner::<4, 256>::new(m.options().unwrap()).is_err());
}

#[test]
fn the_reward_must_select_the_heads() {
    let mut s = spec(0);
    s.reward = None;
    assert_eq!(refused(&s), LoadError::OptionsNeedTop1Gate);
    let mut s = spec(0);
    let r = s.reward.as_mut().unwrap();
    r.shape = RewardShape {
        combine: Combine::Mixture,
        ..r.shape
    };
    assert_eq!(refused(&s), LoadError::OptionsNeedTop1Gate);
    // Four options for three heads: a reward of the right size for four.
    let mut s = spec(1);
    let r = s.reward.as_mut().unwrap();
    r.shape.options = 4;
    r.weights = vec![0.1; r.shape.param_count()];
    assert_eq!(
        refused(&s),
        LoadError::OptionsCount {
            heads: 3,
            options: 4
        }
    );
}

#[test]
fn sizes_and_policies_are_checked() {
    let mut s = spec(0);
    s.options.as_mut().unwrap().weights.pop();
    assert!(matches!(
        refused(&s),
        LoadError::WeightLen {
            section: Section::Policy,
            ..
        }
    ));
    let mut s = spec(1);
    s.options.as_mut().unwrap().weights[7] = f32::INFINITY;
    assert_eq!(
        refused(&s),
        LoadError::NonFinite {
            section: Section::Policy,
            index: 7
        }
    );
    let mut s = spec(1);
    s.options.as_mut().unwrap().shape.heads = 1;
    assert!(matches!(refused(&s), LoadError::Shape { .. }));
    let mut s = spec(0);
    let head = s.options.as_ref().unwrap().shape.head;
    s.policy = Some(PolicySpec {
        shape: head,
        weights: vec![0.0; head.param_count()],
    });
    assert_eq!(encode(&s), Err(EncodeError::TwoPolicies));
}

/// Offset of the options head's layout byte in a fixture (header, `00 00 04 02`, the two
/// metadata strings and varints, then `01 h0 h1 act 02 layout heads`).
fn layout_at(file: &[u8]) -> usize {
    let at = file
        .windows(4)
        .position(|w| w == [0x08, 0x08, 0x01, 0x02])
        .unwrap();
    at + 4
}

/// The file with its payload's byte `at` set to `v` and the CRC fixed.
fn patched(file: &[u8], at: usize, v: u8) -> Vec<u8> {
    let mut f = file.to_vec();
    f[at] = v;
    let crc = gairl_runtime::crc::crc32(&f[28..]);
    f[24..28].copy_from_slice(&crc.to_le_bytes());
    f
}

#[test]
fn an_unknown_layout_and_a_version_4_options_head_are_refused() {
    let file = FILES[0];
    let at = layout_at(file);
    assert_eq!(file[at], Layout::Separate.tag());
    assert_eq!(
        load(&patched(file, at, 7)).err(),
        Some(LoadError::UnknownLayout(7))
    );
    // The same payload under a version-4 header: head variant 2 is not version 4's.
    let mut v4 = file.to_vec();
    v4[8..10].copy_from_slice(&4u16.to_le_bytes());
    v4[12..20].copy_from_slice(&gairl_runtime::SCHEMA_V4_HASH.to_le_bytes());
    assert_eq!(load(&v4).err(), Some(LoadError::Decode(DecodeError::Other)));
}

#[test]
fn truncations_and_damaged_bytes_are_errors_not_panics() {
    for file in FILES {
        for n in 0..file.len() {
            assert!(load(&file[..n]).is_err(), "prefix {n}");
        }
        // Every payload byte up to the weights, each value: with the CRC fixed, the
        // payload checks themselves answer (an error, or a valid file that evaluates).
        let end = layout_at(file) + 8;
        for at in 28..end {
            for v in [0x00, 0x01, 0x02, 0x03, 0x7f, 0x80, 0xff] {
                let f = patched(file, at, v);
                if let Ok(m) = load(&f) {
                    // A changed size may not fit the runner, a changed env not the state.
                    let runner = m.options().map(OptionsRunner::<64, 4096>::new);
                    if let Some(Ok(mut r)) = runner {
                        let _ = r.observe(&[0.0; 4]);
                        let _ = r.act();
                    }
                }
            }
        }
    }
}

/// FORMAT.md restates the version-5 schema string, its hash and its length.
#[test]
fn format_md_quotes_the_v5_schema() {
    let doc = include_str!("../FORMAT.md");
    let schema = gairl_runtime::SCHEMA_V5;
    let joined: String = schema.split(';').collect::<Vec<_>>().join(";\n");
    assert!(
        doc.contains(&joined),
        "FORMAT.md must hold the v5 schema string, split after each ';':\n{joined}"
    );
    let hash = gairl_runtime::SCHEMA_V5_HASH;
    assert!(doc.contains(&format!("0x{hash:016x}")));
    assert!(doc.contains(&format!("{} bytes, line breaks removed", schema.len())));
}
