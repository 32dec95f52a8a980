//! Every way a file or an evaluation call can be wrong gives its own error, never a panic.

mod common;

use common::*;
use gairl_core::env::EnvId;
use gairl_runtime::{
    DecodeError, EvalError, HEADER_LEN, LoadError, PaperPolicyRunner, PaperRewardRunner,
    PolicyRunner, RewardRunner, SCHEMA_HASH, SCHEMA_V3_HASH, Section, VERSION, VERSION_ENV,
    VERSION_OPTIONS, encode, load,
};

/// `payload` edited by `f`, re-wrapped with a correct header: the error is then about the
/// payload, not the checksum.
fn edit(f: impl FnOnce(&mut Vec<u8>)) -> Result<(), LoadError> {
    let mut p = payload(&tiny_file());
    f(&mut p);
    load(&with_header(&p)).map(|_| ())
}

#[test]
fn truncated_files() {
    let file = tiny_file();
    for n in 0..file.len() {
        let e = load(&file[..n]).unwrap_err();
        let want = if n < HEADER_LEN {
            LoadError::Truncated {
                needed: HEADER_LEN as u64,
                got: n as u64,
            }
        } else {
            LoadError::Truncated {
                needed: file.len() as u64,
                got: n as u64,
            }
        };
        assert_eq!(e, want, "prefix of {n} bytes");
    }
}

#[test]
fn every_flipped_bit_is_caught() {
    let file = tiny_file();
    for byte in 0..file.len() {
        for bit in 0..8 {
            let mut f = file.clone();
            f[byte] ^= 1 << bit;
            let e = load(&f).unwrap_err();
            match byte {
                0..8 => assert_eq!(e, LoadError::BadMagic),
                // Version 1 with bit 1 or 2 flipped is version 3 or 5, whose schema hashes
                // differ.
                8 if bit == 1 || bit == 2 => {
                    assert!(matches!(e, LoadError::SchemaMismatch { .. }))
                }
                8..10 => assert!(matches!(e, LoadError::UnsupportedVersion { .. })),
                10..12 => assert!(matches!(e, LoadError::Reserved(_))),
                12..20 => assert!(matches!(e, LoadError::SchemaMismatch { .. })),
                20..24 => assert!(matches!(
                    e,
                    LoadError::Truncated { .. } | LoadError::TrailingBytes { .. }
                )),
                // In the stored CRC or in the payload: the checksum catches it.
                _ => assert!(
                    matches!(e, LoadError::Checksum { .. }),
                    "{byte}.{bit}: {e:?}"
                ),
            }
        }
    }
}

#[test]
fn wrong_magic() {
    let mut f = tiny_file();
    f[..8].copy_from_slice(b"GAIRLMDX");
    assert_eq!(load(&f).unwrap_err(), LoadError::BadMagic);
    assert_eq!(load(&[0u8; 100]).unwrap_err(), LoadError::BadMagic);
}

#[test]
fn newer_and_unknown_versions() {
    for v in [0u16, 2, 6, u16::MAX] {
        let mut f = tiny_file();
        f[8..10].copy_from_slice(&v.to_le_bytes());
        assert_eq!(
            load(&f).unwrap_err(),
            LoadError::UnsupportedVersion {
                found: v,
                supported: VERSION_OPTIONS
            }
        );
    }
    // A version-1 payload under a version-3 header: the hashes tell the layouts apart.
    let mut f = tiny_file();
    f[8..10].copy_from_slice(&VERSION_ENV.to_le_bytes());
    assert_eq!(
        load(&f).unwrap_err(),
        LoadError::SchemaMismatch {
            found: SCHEMA_HASH,
            expected: SCHEMA_V3_HASH
        }
    );
    assert_eq!(VERSION, 1);
}

#[test]
fn schema_mismatch_and_reserved_field() {
    let mut f = tiny_file();
    f[12..20].copy_from_slice(&0x1234_5678_9abc_def0u64.to_le_bytes());
    assert_eq!(
        load(&f).unwrap_err(),
        LoadError::SchemaMismatch {
            found: 0x1234_5678_9abc_def0,
            expected: SCHEMA_HASH
        }
    );
    let mut f = tiny_file();
    f[10] = 1;
    assert_eq!(load(&f).unwrap_err(), LoadError::Reserved(1));
}

#[test]
fn trailing_bytes_after_the_file_or_the_payload() {
    let mut f = tiny_file();
    f.push(0);
    assert_eq!(load(&f).unwrap_err(), LoadError::TrailingBytes { extra: 1 });
    // Inside the declared payload, after the last field.
    assert_eq!(
        edit(|p| p.extend_from_slice(&[0, 0])),
        Err(LoadError::TrailingBytes { extra: 2 })
    );
}

#[test]
fn checksum_mismatch() {
    let mut f = tiny_file();
    let last = f.len() - 1;
    f[last] ^= 0xFF;
    assert!(matches!(load(&f), Err(LoadError::Checksum { .. })));
}

#[test]
fn payload_encoding_errors() {
    // Ends inside a field.
    assert_eq!(
        edit(|p| p.truncate(at::POLICY_WEIGHTS + 3)),
        Err(LoadError::Decode(DecodeError::UnexpectedEnd))
    );
    // An option tag of 2.
    assert_eq!(
        edit(|p| p[at::POLICY_TAG] = 2),
        Err(LoadError::Decode(DecodeError::BadOption))
    );
    // A string that is not UTF-8.
    assert_eq!(
        edit(|p| p[at::ALGORITHM_LEN + 1] = 0xFF),
        Err(LoadError::Decode(DecodeError::BadUtf8))
    );
    // A size that does not fit in u32: a 5-byte varint above u32::MAX.
    assert_eq!(
        edit(|p| {
            p.splice(
                at::POLICY_HIDDEN0..at::POLICY_HIDDEN0 + 1,
                [0xFF, 0xFF, 0xFF, 0xFF, 0x7F],
            );
        }),
        Err(LoadError::Decode(DecodeError::BadVarint))
    );
    // The same value 4 with a redundant continuation byte decodes, but is not canonical.
    assert_eq!(
        edit(|p| {
            p.splice(at::OBS_DIM..at::OBS_DIM + 1, [0x84, 0x00]);
        }),
        Err(LoadError::NonCanonical)
    );
}

/// Every varint of the payload, made one byte longer than it needs (same value), is
/// refused as non-canonical; the untouched payload loads. (The check compares the payload's
/// length with the minimal encoding's: this proves it sees every varint field.)
#[test]
fn every_varint_must_be_minimal() {
    assert_eq!(edit(|_| {}), Ok(()));
    let varints = [
        at::OBS_DIM,
        at::N_ACTIONS,
        at::ALGORITHM_LEN,
        at::VERSION_LEN,
        at::SEED,
        at::SEED + 1,
        at::POLICY_HIDDEN0,
        at::POLICY_HIDDEN0 + 1,
        at::POLICY_WEIGHTS_LEN,
        at::REWARD_WINDOW,
        at::REWARD_WINDOW + 1,
        at::REWARD_WINDOW + 2,
        at::REWARD_CONV_ACTIVATION + 1,
        at::REWARD_OPTIONS,
        at::REWARD_WEIGHTS_LEN,
    ];
    for pos in varints {
        let got = edit(|p| {
            // The varint's last byte gets a continuation bit and a zero group after it.
            let end = (pos..).find(|&i| p[i] < 0x80).unwrap();
            let b = p[end];
            p.splice(end..end + 1, [b | 0x80, 0x00]);
        });
        assert_eq!(got, Err(LoadError::NonCanonical), "varint at {pos}");
    }
}

#[test]
fn unknown_tags() {
    assert_eq!(edit(|p| p[at::ENV] = 9), Err(LoadError::UnknownEnv(9)));
    assert_eq!(
        edit(|p| p[at::POLICY_ACTIVATION] = 4),
        Err(LoadError::UnknownActivation(4))
    );
    assert_eq!(
        edit(|p| p[at::REWARD_CONV_ACTIVATION] = 200),
        Err(LoadError::UnknownActivation(200))
    );
    assert_eq!(
        edit(|p| p[at::REWARD_COMBINE] = 4),
        Err(LoadError::UnknownCombine(4))
    );
    assert_eq!(
        edit(|p| p[at::REWARD_FORM] = 4),
        Err(LoadError::UnknownForm(4))
    );
}

#[test]
fn sizes_that_disagree_with_the_environment() {
    assert_eq!(
        edit(|p| p[at::OBS_DIM] = 2),
        Err(LoadError::EnvMismatch {
            what: "obs_dim",
            expected: 4,
            found: 2
        })
    );
    assert_eq!(
        edit(|p| p[at::N_ACTIONS] = 3),
        Err(LoadError::EnvMismatch {
            what: "n_actions",
            expected: 2,
            found: 3
        })
    );
    // MountainCar's observation is 2 values, not 4.
    assert!(matches!(
        edit(|p| p[at::ENV] = 2),
        Err(LoadError::EnvMismatch { .. })
    ));
}

#[test]
fn sizes_the_core_refuses() {
    // hidden[0] = 5000 > MAX_DIM (varint 0x88 0x27).
    assert!(matches!(
        edit(|p| {
            p.splice(at::POLICY_HIDDEN0..at::POLICY_HIDDEN0 + 1, [0x88, 0x27]);
        }),
        Err(LoadError::Shape {
            section: Section::Policy,
            ..
        })
    ));
    assert!(matches!(
        edit(|p| p[at::POLICY_HIDDEN0] = 0),
        Err(LoadError::Shape {
            section: Section::Policy,
            ..
        })
    ));
    assert!(matches!(
        edit(|p| p[at::REWARD_WINDOW] = 0),
        Err(LoadError::Shape {
            section: Section::Reward,
            ..
        })
    ));
    // Mixture with a single option has no gate: refused.
    assert!(matches!(
        edit(|p| p[at::REWARD_OPTIONS] = 1),
        Err(LoadError::Shape {
            section: Section::Reward,
            ..
        })
    ));
    // A reward model whose sizes multiply far past 32 bits (4096 options of 4096-wide
    // layers) is refused by its weight length, with no overflow on any target.
    assert!(matches!(
        edit(|p| {
            p.splice(at::REWARD_OPTIONS..at::REWARD_OPTIONS + 1, [0x80, 0x20]);
            p.splice(at::REWARD_WINDOW..at::REWARD_WINDOW + 1, [0x80, 0x20]);
        }),
        Err(LoadError::WeightLen {
            section: Section::Reward,
            ..
        })
    ));
}

#[test]
fn weight_lengths() {
    // One policy weight byte too few (length varint 116 -> 115, one byte dropped).
    assert_eq!(
        edit(|p| {
            p[at::POLICY_WEIGHTS_LEN] = 115;
            p.remove(at::POLICY_WEIGHTS);
        }),
        Err(LoadError::WeightLen {
            section: Section::Policy,
            expected: 116,
            got: 115
        })
    );
    // Shape says 2 options, file has 3 options' worth fewer gate weights.
    assert!(matches!(
        edit(|p| p[at::REWARD_OPTIONS] = 3),
        Err(LoadError::WeightLen {
            section: Section::Reward,
            ..
        })
    ));
}

#[test]
fn nan_and_infinite_weights_are_refused() {
    for (k, bad) in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY, -f32::NAN]
        .into_iter()
        .enumerate()
    {
        let i = 3 + k;
        assert_eq!(
            edit(|p| {
                let o = at::POLICY_WEIGHTS + 4 * i;
                p[o..o + 4].copy_from_slice(&bad.to_le_bytes());
            }),
            Err(LoadError::NonFinite {
                section: Section::Policy,
                index: i
            })
        );
    }
    // f32::MAX and subnormals are fine.
    assert_eq!(
        edit(|p| {
            let o = at::POLICY_WEIGHTS;
            p[o..o + 4].copy_from_slice(&f32::MAX.to_le_bytes());
            p[o + 4..o + 8].copy_from_slice(&1e-40f32.to_le_bytes());
        }),
        Ok(())
    );
}

#[test]
fn metadata_bounds() {
    // A 65-byte algorithm name.
    assert_eq!(
        edit(|p| {
            p.splice(
                at::ALGORITHM_LEN..at::ALGORITHM_LEN + 6,
                [65u8].into_iter().chain([b'a'; 65]),
            );
        }),
        Err(LoadError::MetaTooLong {
            field: "algorithm",
            len: 65
        })
    );
}

#[test]
fn offsets_used_above_are_right() {
    let p = payload(&tiny_file());
    assert_eq!(p[at::ENV], 1);
    assert_eq!(&p[at::ALGORITHM_LEN..at::ALGORITHM_LEN + 6], b"\x05gairl");
    assert_eq!(&p[at::VERSION_LEN..at::VERSION_LEN + 5], b"\x04test");
    assert_eq!(&p[at::SEED..at::SEED + 2], &[7, 3]);
    assert_eq!(&p[at::POLICY_TAG..at::POLICY_WEIGHTS], &[1, 3, 2, 1, 116]);
    assert_eq!(
        &p[at::REWARD_TAG..at::REWARD_WEIGHTS_LEN],
        &[1, 2, 1, 1, 0, 2, 2, 1, 0]
    );
}

#[test]
fn observation_errors() {
    let file = tiny_file();
    let model = load(&file).unwrap();
    let mut pi = PaperPolicyRunner::new(model.policy().unwrap()).unwrap();
    assert_eq!(
        pi.act(&[0.0; 3]),
        Err(EvalError::ObsLen {
            expected: 4,
            got: 3
        })
    );
    assert_eq!(
        pi.probs(&[0.0; 5]).err(),
        Some(EvalError::ObsLen {
            expected: 4,
            got: 5
        })
    );
    assert_eq!(
        pi.act(&[0.0, f32::NAN, 0.0, 0.0]),
        Err(EvalError::NonFiniteObs { index: 1 })
    );
    assert_eq!(
        pi.act(&[0.0, 0.0, 0.0, f32::NEG_INFINITY]),
        Err(EvalError::NonFiniteObs { index: 3 })
    );
    for u in [-0.1, 1.0, f32::NAN, f32::INFINITY] {
        assert_eq!(pi.act_sampled(&[0.0; 4], u), Err(EvalError::BadUniform));
    }
    assert!(pi.act_sampled(&[0.0; 4], 0.0).is_ok());
    let mut scratch = [0.0f32; 4];
    assert!(matches!(
        model.policy().unwrap().probs_with(&[0.0; 4], &mut scratch),
        Err(EvalError::ScratchTooSmall { .. })
    ));

    let mut r = PaperRewardRunner::new(model.reward().unwrap()).unwrap();
    assert_eq!(r.value().err(), Some(EvalError::NoObservation));
    assert_eq!(
        r.observe(&[0.0; 2]),
        Err(EvalError::ObsLen {
            expected: 4,
            got: 2
        })
    );
    assert_eq!(
        r.observe(&[f32::NAN; 4]),
        Err(EvalError::NonFiniteObs { index: 0 })
    );
    // Refused observations left the runner empty.
    assert!(r.is_empty());
    r.observe(&[0.1; 4]).unwrap();
    assert!(r.value().is_ok());
    r.reset();
    assert_eq!(r.value().err(), Some(EvalError::NoObservation));
    let reward = model.reward().unwrap();
    assert_eq!(
        reward.value_of_window(&[0.0; 7], &mut [0.0; 64]).err(),
        Some(EvalError::WindowLen {
            expected: 8,
            got: 7
        })
    );
}

#[test]
fn runners_too_small_for_the_network() {
    let file = tiny_file();
    let model = load(&file).unwrap();
    let p = model.policy().unwrap();
    assert_eq!(p.scratch_len(), 3 + 2 + 2 * 2);
    assert_eq!(
        PolicyRunner::<'_, 8>::new(p).err(),
        Some(EvalError::ScratchTooSmall {
            needed: 9,
            capacity: 8
        })
    );
    assert!(PolicyRunner::<'_, 9>::new(p).is_ok());
    let r = model.reward().unwrap();
    assert!(matches!(
        RewardRunner::<'_, 7, 64>::new(r).err(),
        Some(EvalError::WindowTooSmall {
            needed: 8,
            capacity: 7
        })
    ));
    assert!(matches!(
        RewardRunner::<'_, 8, 4>::new(r).err(),
        Some(EvalError::ScratchTooSmall { .. })
    ));
    assert!(RewardRunner::<'_, 8, 64>::new(r).is_ok());

    // The paper's presets refuse a bigger-than-paper network instead of overflowing.
    let env = EnvId::CartPoleV1;
    let mut spec = tiny_spec();
    spec.policy = Some(policy_spec(
        env,
        [128, 100],
        gairl_core::math::Activation::Tanh,
        3,
    ));
    let f = encode(&spec).unwrap();
    let m = load(&f).unwrap();
    assert!(matches!(
        PaperPolicyRunner::new(m.policy().unwrap()).err(),
        Some(EvalError::ScratchTooSmall { .. })
    ));
}

/// `new_in` checks what `new` checks, leaves the slot as it was on an error, and builds a
/// runner that gives `new`'s bits.
#[test]
fn runners_built_in_their_slot() {
    let file = tiny_file();
    let model = load(&file).unwrap();
    let (p, r) = (model.policy().unwrap(), model.reward().unwrap());
    let obs = [0.1, -0.2, 0.3, 0.05];
    let mut slot = None;
    assert_eq!(
        PolicyRunner::<'_, 8>::new_in(&mut slot, p).err(),
        Some(EvalError::ScratchTooSmall {
            needed: 9,
            capacity: 8
        })
    );
    assert!(slot.is_none());
    let mut pi = PolicyRunner::<'_, 9>::new(p).unwrap();
    let mut slot = None;
    let built = PolicyRunner::<'_, 9>::new_in(&mut slot, p).unwrap();
    assert_eq!(built.probs(&obs).unwrap(), pi.probs(&obs).unwrap());
    assert!(slot.is_some());

    let mut slot = None;
    assert!(matches!(
        RewardRunner::<'_, 7, 64>::new_in(&mut slot, r).err(),
        Some(EvalError::WindowTooSmall {
            needed: 8,
            capacity: 7
        })
    ));
    assert!(slot.is_none());
    let mut rr = RewardRunner::<'_, 8, 64>::new(r).unwrap();
    let mut slot = None;
    let built = RewardRunner::<'_, 8, 64>::new_in(&mut slot, r).unwrap();
    for runner in [&mut rr, built] {
        runner.observe(&obs).unwrap();
    }
    let in_slot = slot.as_mut().unwrap();
    assert_eq!(in_slot.value().unwrap(), rr.value().unwrap());
    // A runner already in the slot is replaced by an empty one.
    let again = RewardRunner::<'_, 8, 64>::new_in(&mut slot, r).unwrap();
    assert_eq!(again.value().err(), Some(EvalError::NoObservation));
}

#[test]
fn errors_display_something() {
    let errors = [
        LoadError::BadMagic,
        LoadError::Empty,
        LoadError::Decode(DecodeError::BadVarint),
        LoadError::NonFinite {
            section: Section::Reward,
            index: 3,
        },
    ];
    for e in errors {
        assert!(e.to_string().len() > 8);
        let _: &dyn core::error::Error = &e;
    }
    assert!(EvalError::NoObservation.to_string().contains("observation"));
}

/// Random byte strings and random edits of a valid file: always an error or a model,
/// never a panic. (The fuzz target explores much further.)
#[test]
fn garbage_never_panics() {
    let file = tiny_file();
    let mut g = Gen(99);
    for _ in 0..20_000 {
        let len = (g.next_u64() % 700) as usize;
        let junk: Vec<u8> = (0..len).map(|_| g.next_u64() as u8).collect();
        let _ = load(&junk);
        // Junk with a valid header in front reaches the payload decoder.
        let _ = load(&with_header(&junk));
        // A valid payload with a few random edits, re-wrapped.
        let mut p = payload(&file);
        for _ in 0..1 + g.next_u64() % 4 {
            let i = (g.next_u64() as usize) % p.len();
            match g.next_u64() % 3 {
                0 => p[i] = g.next_u64() as u8,
                1 => {
                    p.remove(i);
                }
                _ => p.insert(i, g.next_u64() as u8),
            }
        }
        let f = with_header(&p);
        if let Ok(m) = load(&f) {
            // Whatever loads evaluates without panicking.
            gairl_runtime::fuzzing::load_and_eval(
                &[&[0x1Eu8][..], &g.next_u64().to_le_bytes()[..], &f[..]].concat(),
            );
            let _ = m.to_spec();
        }
    }
}
