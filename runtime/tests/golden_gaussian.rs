//! The Gaussian-policy golden fixtures (golden format version 2, `fixtures/README.md`):
//! the Pendulum-v1 dynamics, the runtime's `GaussianRunner` and (for the OptionGan
//! fixture) its `RewardRunner` reproduce every recorded value bit for bit, through the same
//! `golden::verify` as the discrete fixtures. Embedded with `include_bytes!`, so
//! `.ci/cross.sh` runs it on the Linux cross targets too.

use gairl_runtime::golden::{GoldenError, Quantity, verify};
use gairl_runtime::golden_gaussian::GaussianGolden;

const MODEL: &[u8] = include_bytes!("../../fixtures/pendulum-v1-expert.gairl");
const GOLDEN: &[u8] = include_bytes!("../../fixtures/pendulum-v1-expert.golden");
const IRL_MODEL: &[u8] = include_bytes!("../../fixtures/pendulum-v1-optiongan.gairl");
const IRL_GOLDEN: &[u8] = include_bytes!("../../fixtures/pendulum-v1-optiongan.golden");
/// The OptionGan fixture's gate outputs.
const OPTIONS: usize = 3;

/// Offsets walked by hand from `fixtures/README.md` (independently of the reader):
/// header 32 bytes, `T` (u32), the 2 f64 of Pendulum's state, then records of `obs` (3),
/// `z`, `mean`, `act`, `sampled` (1 each), f32.
const FIRST_RECORD: usize = 32 + 4 + 8 * 2;
const RECORD: usize = 4 * (3 + 4);

#[test]
fn the_pendulum_fixture_reproduces_bit_for_bit() {
    let r = verify(MODEL, GOLDEN).unwrap();
    println!(
        "pendulum-v1-expert: {} values compared over {} episodes, {} records, {} mismatches",
        r.checked, r.episodes, r.records, r.mismatches
    );
    assert_eq!(r.first_mismatch, None);
    assert!(r.passed());
    assert_eq!(r.episodes, 3);
    // Pendulum-v1 always runs to its 200-step limit: 201 records per episode.
    assert_eq!(r.records, 3 * 201);
    // obs (3), episode over, mean, act, sampled per record.
    assert_eq!(r.checked, r.records * (3 + 1 + 3));
    let h = *GaussianGolden::parse(GOLDEN).unwrap().header();
    assert_eq!((h.obs_dim, h.action_dim, h.state_dim), (3, 1, 2));
    // The recorded draws reach the torque bounds: the clip is exercised, not assumed.
    let g = GaussianGolden::parse(GOLDEN).unwrap();
    let (mut clipped, mut inside) = (0, 0);
    for e in g.episodes() {
        for rec in e.records() {
            let s = rec.sampled.get(0).unwrap();
            if s.abs() == 2.0 {
                clipped += 1;
            } else {
                inside += 1;
            }
        }
    }
    assert!(
        clipped > 0 && inside > 0,
        "{clipped} clipped, {inside} inside"
    );
}

/// Flips the lowest bit of byte `byte` of the value at `at`: `verify` reports first the
/// recorded value at `reported` (the flipped one itself, or what a flipped input changes),
/// of kind `what`.
fn flipped_is_caught(at: usize, byte: usize, what: Quantity, reported: usize) {
    let mut bad = GOLDEN.to_vec();
    bad[at + byte] ^= 1;
    let r = verify(MODEL, &bad).unwrap();
    let m = r
        .first_mismatch
        .unwrap_or_else(|| panic!("flipped bit at byte {at} not detected"));
    assert_eq!(m.what, what, "{m:?}");
    let want = u32::from_le_bytes(bad[reported..reported + 4].try_into().unwrap());
    assert_eq!(m.expected, want, "{m:?}");
    assert_eq!(m.episode, 0);
}

#[test]
fn a_flipped_bit_in_any_recorded_value_is_detected() {
    let r0 = FIRST_RECORD;
    let r1 = r0 + RECORD;
    for (at, what) in [
        (r1 + 4, Quantity::Obs),
        (r0 + 4 * 4, Quantity::Mean),
        (r0 + 4 * 5, Quantity::Action),
        (r0 + 4 * 6, Quantity::SampledAction),
    ] {
        flipped_is_caught(at, 0, what, at);
    }
    // A draw changed by 2^-7 of itself changes the (unclipped) sampled action it gives.
    let z = f32::from_le_bytes(GOLDEN[r0 + 12..r0 + 16].try_into().unwrap());
    let sampled = f32::from_le_bytes(GOLDEN[r0 + 24..r0 + 28].try_into().unwrap());
    assert!(
        z != 0.0 && sampled.abs() < 2.0,
        "record 0: z {z}, sampled {sampled}"
    );
    flipped_is_caught(r0 + 4 * 3, 2, Quantity::SampledAction, r0 + 4 * 6);
}

#[test]
fn malformed_or_mismatched_files_are_errors_not_panics() {
    for len in (0..GOLDEN.len()).step_by(7) {
        assert!(verify(MODEL, &GOLDEN[..len]).is_err(), "length {len}");
    }
    let mut long = GOLDEN.to_vec();
    long.push(0);
    assert_eq!(
        verify(MODEL, &long).unwrap_err(),
        GoldenError::TrailingBytes { extra: 1 }
    );
    // A discrete environment's tag, a wrong action size, too many reward options.
    for (at, v) in [(12, 1u32), (20, 2), (24, 4097)] {
        let mut bad = GOLDEN.to_vec();
        bad[at..at + 4].copy_from_slice(&v.to_le_bytes());
        assert!(
            matches!(
                verify(MODEL, &bad).unwrap_err(),
                GoldenError::UnknownEnv(_) | GoldenError::BadHeader
            ),
            "byte {at}"
        );
    }
    // A discrete model against the Gaussian golden file, and the reverse.
    let cartpole = include_bytes!("../../fixtures/cartpole-v0-expert.gairl");
    assert_eq!(
        verify(cartpole, GOLDEN).unwrap_err(),
        GoldenError::ModelMismatch
    );
    // Reward options in a policy-only file: its records no longer fit (the second
    // episode's step count is then read from record bytes: on 32-bit targets its size
    // overflows, TooLong).
    let mut bad = GOLDEN.to_vec();
    bad[24..28].copy_from_slice(&1u32.to_le_bytes());
    assert!(matches!(
        verify(MODEL, &bad).unwrap_err(),
        GoldenError::Truncated { .. } | GoldenError::TrailingBytes { .. } | GoldenError::TooLong
    ));
    let cartpole_golden = include_bytes!("../../fixtures/cartpole-v0-expert.golden");
    assert_eq!(
        verify(MODEL, cartpole_golden).unwrap_err(),
        GoldenError::ModelMismatch
    );
}

#[test]
fn the_pendulum_optiongan_fixture_reproduces_policy_and_reward_bit_for_bit() {
    let r = verify(IRL_MODEL, IRL_GOLDEN).unwrap();
    println!(
        "pendulum-v1-optiongan: {} values compared over {} episodes, {} records, {} mismatches",
        r.checked, r.episodes, r.records, r.mismatches
    );
    assert_eq!(r.first_mismatch, None);
    assert!(r.passed());
    assert_eq!((r.episodes, r.records), (3, 3 * 201));
    // obs (3), episode over, mean, act, sampled, then reward, top option and the gate.
    assert_eq!(r.checked, r.records * (3 + 1 + 3 + 2 + OPTIONS as u32));
    let g = GaussianGolden::parse(IRL_GOLDEN).unwrap();
    assert_eq!(g.header().options, OPTIONS);
    // The gate ranks every option first somewhere: the top option is exercised.
    let mut tops = [0u32; OPTIONS];
    for e in g.episodes() {
        for rec in e.records() {
            let top = rec.reward.unwrap().top as usize;
            tops[top] += 1;
        }
    }
    assert!(tops.iter().all(|&n| n > 0), "top options {tops:?}");
}

#[test]
fn a_flipped_bit_in_a_reward_record_is_detected() {
    // Episode 0's records start after the header, T and Pendulum's 2 f64 of state; the
    // reward's part follows obs (3), z, mean, act and sampled (1 each).
    let record1 = FIRST_RECORD + 4 * (3 + 4 + 2 + OPTIONS);
    let reward = record1 + RECORD;
    for (at, byte, what) in [
        (reward, 0, Quantity::Reward),
        (reward + 4, 0, Quantity::TopOption),
        (reward + 8, 0, Quantity::Gate),
        (reward + 8 + 4 * (OPTIONS - 1), 0, Quantity::Gate),
    ] {
        let mut bad = IRL_GOLDEN.to_vec();
        bad[at + byte] ^= 1;
        let m = verify(IRL_MODEL, &bad).unwrap().first_mismatch.unwrap();
        assert_eq!(
            (m.what, m.episode, m.step),
            (what, 0, 1),
            "byte {at}: {m:?}"
        );
    }
}

#[test]
fn a_reward_golden_file_needs_the_models_reward() {
    // The policy-only model against the reward file and the reverse.
    assert_eq!(
        verify(MODEL, IRL_GOLDEN).unwrap_err(),
        GoldenError::ModelMismatch
    );
    assert_eq!(
        verify(IRL_MODEL, GOLDEN).unwrap_err(),
        GoldenError::ModelMismatch
    );
    for len in (0..IRL_GOLDEN.len()).step_by(11) {
        assert!(
            verify(IRL_MODEL, &IRL_GOLDEN[..len]).is_err(),
            "length {len}"
        );
    }
}
