//! Every committed golden fixture, replayed by `gairl_runtime::golden::verify`: the
//! dynamics, the policy and the reward model must reproduce every recorded value bit for
//! bit. The fixtures are embedded with `include_bytes!`, so the test binary needs no file
//! access: it is the one `.ci/cross.sh` runs on the Linux cross targets under qemu-user.

use gairl_runtime::golden::{Golden, GoldenError, Quantity, verify};

/// `(name, model, golden)` for every fixture in `fixtures/`.
const FIXTURES: [(&str, &[u8], &[u8]); 10] = [
    (
        "cartpole-v0-expert",
        include_bytes!("../../fixtures/cartpole-v0-expert.gairl"),
        include_bytes!("../../fixtures/cartpole-v0-expert.golden"),
    ),
    (
        "gairl-n4",
        include_bytes!("../../fixtures/gairl-n4.gairl"),
        include_bytes!("../../fixtures/gairl-n4.golden"),
    ),
    (
        "mixgan",
        include_bytes!("../../fixtures/mixgan.gairl"),
        include_bytes!("../../fixtures/mixgan.golden"),
    ),
    (
        "optiongan",
        include_bytes!("../../fixtures/optiongan.gairl"),
        include_bytes!("../../fixtures/optiongan.golden"),
    ),
    (
        "mixed-logit-log-d",
        include_bytes!("../../fixtures/mixed-logit-log-d.gairl"),
        include_bytes!("../../fixtures/mixed-logit-log-d.golden"),
    ),
    (
        "sigmoid-neg-log",
        include_bytes!("../../fixtures/sigmoid-neg-log.gairl"),
        include_bytes!("../../fixtures/sigmoid-neg-log.golden"),
    ),
    (
        "cartpole-v1-gairl",
        include_bytes!("../../fixtures/cartpole-v1-gairl.gairl"),
        include_bytes!("../../fixtures/cartpole-v1-gairl.golden"),
    ),
    (
        "mountaincar-gairl",
        include_bytes!("../../fixtures/mountaincar-gairl.gairl"),
        include_bytes!("../../fixtures/mountaincar-gairl.golden"),
    ),
    (
        "options-separate",
        include_bytes!("../../fixtures/options-separate.gairl"),
        include_bytes!("../../fixtures/options-separate.golden"),
    ),
    (
        "options-shared",
        include_bytes!("../../fixtures/options-shared.gairl"),
        include_bytes!("../../fixtures/options-shared.golden"),
    ),
];

/// Values each record holds: obs, episode-over flag, probs, greedy, sampled, an options
/// policy's head, and with a reward model reward, top and gate.
fn values_per_record(golden: &[u8]) -> u32 {
    let h = *Golden::parse(golden).unwrap().header();
    let reward = if h.options > 0 { 2 + h.options } else { 0 };
    (h.obs_dim + 1 + h.n_actions + 2 + usize::from(h.heads) + reward) as u32
}

#[test]
fn every_fixture_reproduces_bit_for_bit() {
    let mut total = 0u64;
    for (name, model, golden) in FIXTURES {
        let r = verify(model, golden).unwrap_or_else(|e| panic!("{name}: {e}"));
        println!(
            "{name}: {} values compared over {} episodes, {} records, {} mismatches",
            r.checked, r.episodes, r.records, r.mismatches
        );
        assert_eq!(
            r.mismatches, 0,
            "{name}: first mismatch {:?}",
            r.first_mismatch
        );
        assert_eq!(r.first_mismatch, None);
        assert!(r.passed());
        assert_eq!(r.episodes, 3, "{name}");
        // Every record of every episode was replayed, every value counted.
        assert!(r.records > 3 * 20, "{name}: only {} records", r.records);
        assert_eq!(r.checked, r.records * values_per_record(golden), "{name}");
        total += u64::from(r.checked);
    }
    assert!(total > 5_000, "only {total} values compared");
    println!("all fixtures: {total} values compared, 0 mismatches");
}

/// Byte offsets of every step record's fields in a golden file, walked by hand from the
/// format in `fixtures/README.md` (independently of the reader).
struct Layout {
    obs_dim: usize,
    n_actions: usize,
    options: usize,
    /// 1 when each record holds the selected head (golden version 3), else 0.
    head: usize,
}

impl Layout {
    fn of(g: &[u8]) -> Layout {
        let u = |at: usize| u32::from_le_bytes(g[at..at + 4].try_into().unwrap()) as usize;
        Layout {
            obs_dim: u(16),
            n_actions: u(20),
            options: u(24),
            head: usize::from(u(8) == 3),
        }
    }

    fn record_len(&self) -> usize {
        let reward = if self.options > 0 {
            2 + self.options
        } else {
            0
        };
        4 * (self.obs_dim + 1 + self.n_actions + 2 + self.head + reward)
    }

    /// Offset of the first record of the first episode.
    fn first_record(&self) -> usize {
        32 + 4 + 8 * self.obs_dim
    }
}

/// Flips one bit of the value at `at` and checks that `verify` reports exactly that value,
/// of kind `what`, as the first of its mismatches.
fn flipped_is_caught(name: &str, model: &[u8], golden: &[u8], at: usize, bit: u32, what: Quantity) {
    let mut bad = golden.to_vec();
    bad[at + (bit / 8) as usize] ^= 1 << (bit % 8);
    let r = verify(model, &bad).unwrap_or_else(|e| panic!("{name}: {e}"));
    let m = r
        .first_mismatch
        .unwrap_or_else(|| panic!("{name}: flipped bit {bit} at byte {at} not detected"));
    assert!(r.mismatches >= 1);
    assert_eq!(m.what, what, "{name}: {m:?}");
    let want = u32::from_le_bytes(bad[at..at + 4].try_into().unwrap());
    assert_eq!(m.expected, want, "{name}: {m:?}");
    assert_eq!(m.episode, 0);
}

#[test]
fn a_flipped_bit_in_an_expected_value_is_detected() {
    for (name, model, golden) in FIXTURES {
        let l = Layout::of(golden);
        let rec = l.first_record();
        // Record t = 1: observation value 2 (dynamics; MountainCar's last, 1), its lowest
        // mantissa bit.
        let r1 = rec + l.record_len();
        let v = 2.min(l.obs_dim - 1);
        flipped_is_caught(name, model, golden, r1 + 4 * v, 0, Quantity::Obs);
        // Record t = 0: probability of action 1, lowest bit.
        let probs = rec + 4 * (l.obs_dim + 1);
        flipped_is_caught(name, model, golden, probs + 4, 0, Quantity::Probs);
        // Record t = 0: greedy action.
        let greedy = probs + 4 * l.n_actions;
        flipped_is_caught(name, model, golden, greedy, 0, Quantity::Greedy);
        if l.head > 0 {
            // Record t = 0: the selected head (an options policy).
            flipped_is_caught(name, model, golden, greedy + 8, 0, Quantity::Head);
        }
        if l.options > 0 {
            // Record t = 0: the reward's sign bit and its lowest bit, and a gate value.
            let reward = greedy + 8 + 4 * l.head;
            flipped_is_caught(name, model, golden, reward, 31, Quantity::Reward);
            flipped_is_caught(name, model, golden, reward, 0, Quantity::Reward);
            flipped_is_caught(name, model, golden, reward + 8, 0, Quantity::Gate);
        }
    }
}

/// The fixtures together exercise every tag a version-1 file can hold: each environment,
/// each activation (policy or convolutions), each combine mode and each reward form.
#[test]
fn the_fixtures_cover_every_env_activation_combine_and_form() {
    use gairl_core::env::EnvId;
    use gairl_core::math::Activation;
    use gairl_core::policy_options::Layout as Heads;
    use gairl_core::reward::{Combine, RewardForm};
    let (mut envs, mut acts, mut combines, mut forms) = (vec![], vec![], vec![], vec![]);
    let mut layouts = vec![];
    for (_, model, _) in FIXTURES {
        let m = gairl_runtime::load(model).unwrap();
        envs.push(m.env_id().unwrap());
        if let Some(p) = m.policy() {
            acts.push(p.shape().activation);
        }
        if let Some(o) = m.options() {
            layouts.push(o.shape().layout);
        }
        if let Some(r) = m.reward() {
            acts.push(r.shape().disc.conv_activation);
            combines.push(r.shape().combine);
            forms.push(r.shape().form);
        }
    }
    for e in [EnvId::CartPoleV0, EnvId::CartPoleV1, EnvId::MountainCarV0] {
        assert!(envs.contains(&e), "no fixture in {e:?}");
    }
    for a in [
        Activation::Identity,
        Activation::Tanh,
        Activation::Relu,
        Activation::Sigmoid,
    ] {
        assert!(acts.contains(&a), "no fixture with {a:?}");
    }
    for c in [
        Combine::Single,
        Combine::Mixture,
        Combine::MixedLogit,
        Combine::Top1,
    ] {
        assert!(combines.contains(&c), "no fixture with {c:?}");
    }
    use RewardForm::*;
    for f in [D, DMinusOne, LogD, NegLogOneMinusD] {
        assert!(forms.contains(&f), "no fixture with {f:?}");
    }
    for l in [Heads::Separate, Heads::Shared] {
        assert!(layouts.contains(&l), "no options fixture with {l:?}");
    }
}

/// A flipped bit in the recorded `u` changes nothing that is compared unless it changes
/// the sampled action; a flipped bit in the recorded *input* initial state shows up as
/// a dynamics mismatch.
#[test]
fn a_flipped_bit_in_the_initial_state_is_detected() {
    let (name, model, golden) = FIXTURES[1];
    let mut bad = golden.to_vec();
    // Episode 0's initial x, lowest byte of the f64 mantissa... high enough to move the f32.
    bad[32 + 4 + 3] ^= 0x80;
    let r = verify(model, &bad).unwrap();
    let m = r
        .first_mismatch
        .unwrap_or_else(|| panic!("{name}: not detected"));
    assert_eq!((m.what, m.episode), (Quantity::Obs, 0), "{m:?}");
}

#[test]
fn malformed_golden_files_are_errors_not_panics() {
    let (_, model, golden) = FIXTURES[1];
    // Every truncation is refused.
    for len in 0..golden.len() {
        assert!(verify(model, &golden[..len]).is_err(), "length {len}");
    }
    let mut long = golden.to_vec();
    long.push(0);
    assert_eq!(
        verify(model, &long).unwrap_err(),
        GoldenError::TrailingBytes { extra: 1 }
    );
    let mut bad = golden.to_vec();
    bad[0] ^= 1;
    assert_eq!(verify(model, &bad).unwrap_err(), GoldenError::BadMagic);
    // A huge step count overflows or runs past the end.
    let mut bad = golden.to_vec();
    bad[32..36].copy_from_slice(&u32::MAX.to_le_bytes());
    assert!(verify(model, &bad).is_err());
    // A policy-only model against a golden file with reward records.
    let (_, expert, _) = FIXTURES[0];
    assert_eq!(
        verify(expert, golden).unwrap_err(),
        GoldenError::ModelMismatch
    );
    // A corrupt model file.
    let mut m = model.to_vec();
    m[40] ^= 1;
    assert!(matches!(verify(&m, golden), Err(GoldenError::Load(_))));
    // Random garbage, including a valid header with garbage after it.
    let mut x = 0x1234_5678_9abc_def0u64;
    for len in [0usize, 8, 31, 32, 33, 100, 1000] {
        let mut buf = golden[..32.min(golden.len())].to_vec();
        while buf.len() < len {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            buf.push(x as u8);
        }
        let _ = verify(model, &buf);
    }
}

#[test]
fn reader_iterates_without_copying() {
    for (name, _, golden) in FIXTURES {
        let g = Golden::parse(golden).unwrap();
        let h = *g.header();
        let mut records = 0usize;
        for ep in g.episodes() {
            assert_eq!(ep.initial_state.len(), h.obs_dim);
            let n = ep.records().count();
            assert_eq!(n, ep.steps as usize + 1, "{name}");
            for r in ep.records() {
                assert_eq!(r.obs.len(), h.obs_dim);
                assert_eq!(r.probs.len(), h.n_actions);
                assert!((0.0..1.0).contains(&r.u));
                let p: f32 = r.probs.iter().sum();
                assert!((p - 1.0).abs() < 1e-5);
                // The slices point into the input.
                let range = golden.as_ptr_range();
                assert!(range.contains(&r.obs.bytes().as_ptr()));
                if let Some(rw) = r.reward {
                    assert_eq!(rw.gate.len(), h.options);
                }
            }
            records += n;
        }
        assert_eq!(g.episodes().count(), h.episodes as usize);
        assert!(records > 60, "{name}");
    }
}
