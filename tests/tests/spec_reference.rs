//! `runtime/FORMAT.md` section 12 is complete: `runtime/spec/reference.py`, written from it
//! with the Python standard library alone, computes `tanh`, `expf`, `log1pf`, `sigmoid`,
//! `softplus`, `relu`, the softmax and the reward forms with exactly gairl-core's bits over dense sweeps and every special value.
//! The same script also reads every committed fixture's model and golden file from
//! FORMAT.md sections 1-8 and `fixtures/README.md` alone and reproduces the recorded
//! probabilities, actions, rewards and gates: the layers, sums, windows, combine modes and
//! reward forms are specified completely too. FORMAT.md's int8 section is complete the same
//! way: the script reproduces every record of the int8 fixtures (format version 2), and
//! its sections of versions 3 and 4 every record of the two Gaussian fixtures (golden
//! format version 2: mean, deterministic and sampled actions of `pendulum-v1-expert`, and
//! those plus the reward, top option and gate of `pendulum-v1-optiongan`), and its section
//! of version 5 every record of the two options-policy fixtures (golden format version 3:
//! the selected head, its probabilities and actions, and the reward, top option and gate of
//! `options-separate` and `options-shared`).
//! (Needs `python3` on the PATH, as the machines that run CI have.)

use gairl_core::math;
use gairl_core::reward::RewardForm;
use std::io::Write;
use std::process::{Command, Stdio};

/// `count` values spread evenly over the bit patterns of `lo..=hi` (both positive), with
/// their negatives.
fn sweep(lo: f32, hi: f32, count: u32) -> Vec<f32> {
    let (a, b) = (lo.to_bits(), hi.to_bits());
    let step = ((b - a) / count).max(1);
    (a..=b)
        .step_by(step as usize)
        .map(f32::from_bits)
        .flat_map(|x| [x, -x])
        .collect()
}

/// `count` evenly spaced values from `lo` to `hi`, with their negatives.
fn linear(lo: f64, hi: f64, count: u32) -> Vec<f32> {
    (0..=count)
        .map(|i| (lo + (hi - lo) * f64::from(i) / f64::from(count)) as f32)
        .flat_map(|x| [x, -x])
        .collect()
}

fn specials() -> Vec<f32> {
    let mut v = vec![
        0.0,
        -0.0,
        f32::INFINITY,
        f32::NEG_INFINITY,
        f32::NAN,
        f32::MIN_POSITIVE,
        f32::from_bits(1),
        f32::MAX,
        1e-30,
        9.02,
        9.1,
        88.72,
        -87.33,
        -103.97,
        -104.0,
    ];
    for x in [9.1f32, 0.346_574, 1.039_720_8, 1.0] {
        v.extend([
            f32::from_bits(x.to_bits() - 1),
            f32::from_bits(x.to_bits() + 1),
        ]);
    }
    let neg: Vec<f32> = v.iter().map(|x| -x).collect();
    v.extend(neg);
    v
}

/// A small fixed generator for the softmax inputs (no dependency, same on every machine).
fn lcg(state: &mut u64) -> f32 {
    *state = state
        .wrapping_mul(6_364_136_223_846_793_005)
        .wrapping_add(1);
    ((*state >> 40) as f32 / (1u64 << 24) as f32 - 0.5) * 40.0
}

fn same(a: u32, b: u32) -> bool {
    a == b || (f32::from_bits(a).is_nan() && f32::from_bits(b).is_nan())
}

#[test]
fn the_spec_reproduces_the_core_bit_for_bit() {
    let mut cases: Vec<(&str, Vec<f32>, Vec<f32>)> = Vec::new();
    let one = |name: &'static str, f: fn(f32) -> f32, xs: Vec<f32>| {
        xs.into_iter()
            .map(move |x| (name, vec![x], vec![f(x)]))
            .collect::<Vec<_>>()
    };
    // Log-spaced bit patterns reach the tiny and huge inputs, the linear sweep the dense
    // middle, where a reassociated product (`r * (r * poly)`) would differ.
    let mut tanh_in = sweep(1e-8, 12.0, 12_000);
    tanh_in.extend(linear(0.0, 9.2, 40_000));
    tanh_in.extend(specials());
    cases.extend(one("tanh", math::tanh, tanh_in));
    let mut exp_in = sweep(1e-8, 104.0, 6_000);
    exp_in.extend(linear(0.0, 20.0, 10_000));
    exp_in.extend(specials());
    cases.extend(one("expf", libm::expf, exp_in));
    let mut sig_in = sweep(1e-6, 100.0, 3_000);
    sig_in.extend(specials());
    cases.extend(one("sigmoid", math::sigmoid, sig_in.clone()));
    let mut log_in = sweep(1e-8, 1e30, 6_000);
    log_in.extend(linear(0.0, 0.999, 6_000));
    log_in.extend(specials());
    cases.extend(one("log1pf", libm::log1pf, log_in));
    cases.extend(one("softplus", math::softplus, sig_in.clone()));
    for form in [
        RewardForm::D,
        RewardForm::DMinusOne,
        RewardForm::LogD,
        RewardForm::NegLogOneMinusD,
    ] {
        let name = match form {
            RewardForm::D => "form-d",
            RewardForm::DMinusOne => "form-d-minus-one",
            RewardForm::LogD => "form-log-d",
            RewardForm::NegLogOneMinusD => "form-neg-log-one-minus-d",
        };
        let of: Vec<(&str, Vec<f32>, Vec<f32>)> = sig_in
            .iter()
            .map(|&z| (name, vec![z], vec![form.of_logit(z)]))
            .collect();
        cases.extend(of);
    }
    cases.extend(one("relu", math::relu, specials()));
    let mut state = 7;
    for n in 0..300 {
        let z: Vec<f32> = (0..2 + n % 3).map(|_| lcg(&mut state)).collect();
        let mut p = vec![0.0f32; z.len()];
        math::softmax(&z, &mut p);
        cases.push(("softmax", z, p));
    }

    let input: String = cases
        .iter()
        .map(|(name, xs, _)| {
            let hex: Vec<String> = xs.iter().map(|x| format!("{:08x}", x.to_bits())).collect();
            format!("{name} {}\n", hex.join(" "))
        })
        .collect();
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/../runtime/spec/reference.py");
    let mut child = Command::new("python3")
        .arg(script)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .expect("python3 runs runtime/spec/reference.py");
    child
        .stdin
        .take()
        .unwrap()
        .write_all(input.as_bytes())
        .unwrap();
    let out = child.wait_with_output().unwrap();
    assert!(out.status.success(), "reference.py failed");
    let text = String::from_utf8(out.stdout).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), cases.len());
    let mut differ = Vec::new();
    for ((name, xs, want), line) in cases.iter().zip(&lines) {
        let got: Vec<u32> = line
            .split_whitespace()
            .map(|h| u32::from_str_radix(h, 16).unwrap())
            .collect();
        let ok =
            got.len() == want.len() && got.iter().zip(want).all(|(&g, w)| same(g, w.to_bits()));
        if !ok {
            differ.push(format!("{name}({xs:?}): spec {line}, core {want:?}"));
        }
    }
    assert!(
        differ.is_empty(),
        "{} of {} values differ, first: {:?}",
        differ.len(),
        cases.len(),
        &differ[..differ.len().min(5)]
    );
    println!(
        "{} values: the spec's reference equals gairl-core",
        cases.len()
    );
}

const FIXTURES: [&str; 8] = [
    "cartpole-v0-expert",
    "gairl-n4",
    "mixgan",
    "optiongan",
    "mixed-logit-log-d",
    "sigmoid-neg-log",
    "cartpole-v1-gairl",
    "mountaincar-gairl",
];

fn fixture(name: &str) -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../fixtures")
        .join(name)
}

/// `reference.py replay MODEL GOLDEN RECORDS`: (exit success, its first output line).
fn replay(model: &std::path::Path, golden: &std::path::Path, records: u32) -> (bool, String) {
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/../runtime/spec/reference.py");
    let out = Command::new("python3")
        .arg(script)
        .arg("replay")
        .args([model, golden])
        .arg(records.to_string())
        .output()
        .expect("python3 runs runtime/spec/reference.py");
    let text = String::from_utf8_lossy(&out.stdout);
    (
        out.status.success(),
        text.lines().next().unwrap_or("").to_string(),
    )
}

/// Values the golden file's first `records` records of each episode hold (fixtures/README.md).
fn expected_values(golden: &[u8], records: usize) -> usize {
    let g = gairl_runtime::golden::Golden::parse(golden).unwrap();
    let h = *g.header();
    let head = usize::from(h.heads);
    let per = h.n_actions + 2 + head + if h.options > 0 { 2 + h.options } else { 0 };
    g.episodes()
        .map(|e| (e.steps as usize + 1).min(records) * per)
        .sum()
}

#[test]
fn the_spec_alone_replays_every_fixture() {
    // Three records per episode: the window's fill at t = 0 and two shifts; every fixture
    // (2 cores: two at a time).
    let records = 3;
    let results: Vec<(&str, bool, String)> = std::thread::scope(|s| {
        let handles: Vec<_> = FIXTURES
            .chunks(4)
            .map(|names| {
                s.spawn(move || {
                    names
                        .iter()
                        .map(|n| {
                            let model = fixture(&format!("{n}.gairl"));
                            let golden = fixture(&format!("{n}.golden"));
                            let (ok, line) = replay(&model, &golden, records);
                            (*n, ok, line)
                        })
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        handles
            .into_iter()
            .flat_map(|h| h.join().unwrap())
            .collect()
    });
    for (name, ok, line) in &results {
        let golden = std::fs::read(fixture(&format!("{name}.golden"))).unwrap();
        let want = expected_values(&golden, records as usize);
        assert!(ok, "{name}: {line}");
        assert_eq!(
            *line,
            format!("{want} values compared, 0 mismatches"),
            "{name}"
        );
        println!("{name}: {line}");
    }
}

/// The Gaussian fixtures (model format version 4, golden format version 2), replayed
/// whole: per record the mean, the deterministic and the sampled action, and for the
/// OptionGan one the reward, top option and gate.
#[test]
fn the_spec_alone_replays_the_gaussian_fixtures() {
    for name in GAUSSIAN_FIXTURES {
        let model = fixture(&format!("{name}.gairl"));
        let golden = fixture(&format!("{name}.golden"));
        let bytes = std::fs::read(&golden).unwrap();
        let g = gairl_runtime::golden_gaussian::GaussianGolden::parse(&bytes).unwrap();
        let h = *g.header();
        let reward = if h.options > 0 { 2 + h.options } else { 0 };
        let per = 3 * h.action_dim + reward;
        let want: usize = g.episodes().map(|e| (e.steps as usize + 1) * per).sum();
        replays_whole(name, &model, &golden, want);
        // Episode 0, record 0 (after the header, T and the 2 f64 of the state): obs[3], z,
        // mean, act, then the sampled action, whose lowest bit is flipped; with a reward,
        // the last gate value's too.
        let record0 = 32 + 4 + 8 * 2;
        let mut flips = vec![record0 + 4 * (3 + 3)];
        if reward > 0 {
            flips.push(record0 + 4 * (3 + 4 + reward - 1));
        }
        for at in flips {
            one_flip_is_one_mismatch(name, &model, &bytes, at);
        }
    }
}

/// `golden` replayed whole against `model` by the script: `want` values, no mismatch.
fn replays_whole(name: &str, model: &std::path::Path, golden: &std::path::Path, want: usize) {
    let (ok, line) = replay(model, golden, u32::MAX);
    assert!(ok, "{name}: {line}");
    assert_eq!(
        line,
        format!("{want} values compared, 0 mismatches"),
        "{name}"
    );
    println!("{name}: {line}");
}

/// The golden file `bytes` with the lowest bit of byte `at` (a value of its first record)
/// flipped: the script's replay of that record must report exactly one mismatch.
fn one_flip_is_one_mismatch(name: &str, model: &std::path::Path, bytes: &[u8], at: usize) {
    let dir = std::env::temp_dir().join(format!("gairl-spec-flip-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut flipped = bytes.to_vec();
    flipped[at] ^= 1;
    let bad = dir.join("bad.golden");
    std::fs::write(&bad, &flipped).unwrap();
    let (ok, line) = replay(model, &bad, 1);
    assert!(!ok, "{name}: a flipped bit at byte {at} passed: {line}");
    assert!(line.ends_with(" 1 mismatches"), "{name}: {line}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The options-policy fixtures (model format version 5, golden format version 3).
const OPTIONS_FIXTURES: [&str; 2] = ["options-separate", "options-shared"];

/// The options fixtures, replayed whole: per record the head the gate picked, its
/// probabilities, greedy and sampled actions, then the reward, top option and gate.
#[test]
fn the_spec_alone_replays_the_options_fixtures() {
    for name in OPTIONS_FIXTURES {
        let model = fixture(&format!("{name}.gairl"));
        let golden = fixture(&format!("{name}.golden"));
        let bytes = std::fs::read(&golden).unwrap();
        let want = expected_values(&bytes, usize::MAX);
        replays_whole(name, &model, &golden, want);
        // Episode 0, record 0 (after the header, T and 4 f64): obs[4], u, the two
        // probabilities, greedy and sampled, then the head, whose lowest bit is flipped.
        one_flip_is_one_mismatch(name, &model, &bytes, 32 + 4 + 8 * 4 + 4 * (5 + 4));
    }
}

/// The continuous-action fixtures (golden format version 2).
const GAUSSIAN_FIXTURES: [&str; 2] = ["pendulum-v1-expert", "pendulum-v1-optiongan"];

/// The int8 fixtures (format version 2), replayed whole: every record of every episode.
const INT8_FIXTURES: [&str; 4] = [
    "int8/cartpole-v0-expert",
    "int8/gairl-n4",
    "int8/mixgan",
    "int8/optiongan",
];

#[test]
fn the_spec_alone_replays_every_int8_fixture() {
    for name in INT8_FIXTURES {
        let golden = fixture(&format!("{name}.golden"));
        let want = expected_values(&std::fs::read(&golden).unwrap(), usize::MAX);
        replays_whole(name, &fixture(&format!("{name}.gairl")), &golden, want);
    }
}

#[test]
fn a_flipped_bit_in_an_int8_fixture_fails_the_spec_replay() {
    let dir = std::env::temp_dir().join(format!("gairl-spec-int8-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let model = fixture("int8/gairl-n4.gairl");
    // Episode 0, record 0 (after the header, T and 4 f64): obs[4] and u, then the two
    // probabilities, greedy and sampled, then the reward, whose lowest bit is flipped.
    let mut golden = std::fs::read(fixture("int8/gairl-n4.golden")).unwrap();
    let at = 32 + 4 + 8 * 4 + 4 * (5 + 4);
    golden[at] ^= 1;
    let bad = dir.join("bad.golden");
    std::fs::write(&bad, &golden).unwrap();
    let (ok, line) = replay(&model, &bad, 1);
    assert!(!ok, "a flipped reward bit passed: {line}");
    assert!(line.ends_with(" 1 mismatches"), "{line}");
    // One int8 weight of the policy's first layer changed (its CRC-32 mended, so the file
    // is read): the policy's outputs no longer match.
    let mut m = std::fs::read(&model).unwrap();
    let at = {
        let q = gairl_runtime::int8::load(&m).unwrap();
        let w = q.policy.unwrap().hidden[0].0.weights;
        w.as_ptr() as usize - m.as_ptr() as usize + 7
    };
    m[at] ^= 0x40;
    let crc = gairl_runtime::crc::crc32(&m[28..]);
    m[24..28].copy_from_slice(&crc.to_le_bytes());
    let changed = dir.join("changed.gairl");
    std::fs::write(&changed, &m).unwrap();
    let (ok, line) = replay(&changed, &fixture("int8/gairl-n4.golden"), u32::MAX);
    assert!(!ok, "a changed int8 tensor byte passed: {line}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_flipped_bit_in_a_fixture_fails_the_spec_replay() {
    let dir = std::env::temp_dir().join(format!("gairl-spec-replay-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let model = fixture("mixed-logit-log-d.gairl");
    let mut golden = std::fs::read(fixture("mixed-logit-log-d.golden")).unwrap();
    // Episode 0, record 0 (after the 32-byte header, T and 4 f64): obs[4], u, then the
    // probability of action 0, whose lowest bit is flipped.
    let at = 32 + 4 + 8 * 4 + 4 * 5;
    golden[at] ^= 1;
    let bad = dir.join("bad.golden");
    std::fs::write(&bad, &golden).unwrap();
    let (ok, line) = replay(&model, &bad, 1);
    assert!(!ok, "a flipped probability bit passed: {line}");
    assert!(line.ends_with(" 1 mismatches"), "{line}");
    // A damaged model file is refused, not replayed.
    let mut m = std::fs::read(&model).unwrap();
    m[40] ^= 0x10;
    let bad_model = dir.join("bad.gairl");
    std::fs::write(&bad_model, &m).unwrap();
    let (ok, line) = replay(&bad_model, &fixture("mixed-logit-log-d.golden"), 1);
    assert!(!ok && line.starts_with("refused"), "{line}");
    std::fs::remove_dir_all(&dir).unwrap();
}
