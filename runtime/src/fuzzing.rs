//! The body of the `load_and_eval` fuzz target (feature `fuzzing`), shared with the
//! corpus-replay test so that CI runs exactly what the fuzzer runs.
//!
//! Input layout: `[control: u8][observation seed: u64 LE][model file bytes]`.
//! * control bit 0: before loading, rewrite the header's payload length and CRC-32 to match
//!   the bytes (otherwise almost every mutation dies at the checksum and the payload
//!   decoder is never reached);
//! * control bits 1-4: number of evaluation steps minus one.
//!
//! Inputs shorter than 9 bytes are loaded as they are. The asserts below are the
//! properties the fuzzer checks; a failing one is a bug.

use alloc::vec;

use crate::error::EvalError;
#[cfg(feature = "gaussian")]
use crate::gaussian::{GaussianPolicy, GaussianRunner};
use crate::header::Header;
#[cfg(feature = "gaussian")]
use crate::presets::PaperGaussianRunner;
use crate::presets::{PaperPolicyRunner, PaperRewardRunner};
use crate::schema::HEADER_LEN;
use crate::{PolicyRunner, RewardRunner, encode, load};

/// What one input exercised, so that the replay test can check its seeds reach evaluation.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Outcome {
    /// The model loaded.
    pub loaded: bool,
    /// Policy evaluations that succeeded.
    pub policy_steps: usize,
    /// Reward evaluations that succeeded.
    pub reward_steps: usize,
}

/// A small deterministic generator (xorshift64*) for observations.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        let mut x = self.0;
        x ^= x >> 12;
        x ^= x << 25;
        x ^= x >> 27;
        self.0 = x;
        x.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }

    /// Mostly ordinary values, sometimes the ones that break arithmetic.
    fn value(&mut self) -> f32 {
        let r = self.next();
        match r % 16 {
            0 => f32::NAN,
            1 => f32::INFINITY,
            2 => f32::NEG_INFINITY,
            3 => f32::MAX,
            4 => 1e-40,
            5 => -0.0,
            _ => ((r >> 40) as f32 / 16_777_216.0) * 20.0 - 10.0,
        }
    }

    fn uniform(&mut self) -> f32 {
        match self.next() % 8 {
            0 => 1.0,
            1 => -0.5,
            2 => f32::NAN,
            _ => (self.next() >> 40) as f32 / 16_777_216.0,
        }
    }
}

/// Fills `obs` (usually `dim` values, sometimes one more or one fewer).
fn observation(rng: &mut Rng, dim: usize, obs: &mut [f32; 8]) -> usize {
    let len = match rng.next() % 16 {
        0 => dim + 1,
        1 => dim.saturating_sub(1),
        _ => dim,
    };
    for v in obs.iter_mut() {
        *v = rng.value();
    }
    len.min(obs.len())
}

/// Loads `data` (see the module docs) and, if it loads, evaluates a few steps.
pub fn load_and_eval(data: &[u8]) -> Outcome {
    let mut out = Outcome::default();
    let Some((&control, rest)) = data.split_first() else {
        let _ = load(data);
        return out;
    };
    let Some((seed, file)) = rest.split_at_checked(8) else {
        let _ = load(data);
        return out;
    };
    let mut seed_bytes = [0u8; 8];
    seed_bytes.copy_from_slice(seed);
    let mut rng = Rng(u64::from_le_bytes(seed_bytes) | 1);
    let steps = usize::from((control >> 1) & 0xF) + 1;

    let mut file = file.to_vec();
    if control & 1 == 1 && file.len() >= HEADER_LEN {
        if let Some(h) = Header::for_payload(&file[HEADER_LEN..]) {
            let fixed = h.to_bytes();
            file[20..28].copy_from_slice(&fixed[20..28]);
        }
    }
    let Ok(model) = load(&file) else {
        int8_eval(&file, &mut rng, steps, &mut out);
        return out;
    };
    out.loaded = true;

    // A loaded file is canonical: writing it back gives the same bytes.
    let again = encode(&model.to_spec());
    assert_eq!(
        again.as_deref(),
        Ok(&file[..]),
        "re-encoding changed the file"
    );

    let mut obs = [0.0f32; 8];
    if let Some(policy) = model.policy() {
        let mut scratch = vec![0.0f32; policy.scratch_len()];
        let mut paper = PaperPolicyRunner::new(policy).ok();
        let mut big = PolicyRunner::<'_, 8192>::new(policy).ok();
        for _ in 0..steps {
            let len = observation(&mut rng, policy.obs_dim(), &mut obs);
            let o = &obs[..len];
            let want = match policy.probs_with(o, &mut scratch) {
                Ok(p) => {
                    assert_eq!(p.len(), policy.n_actions());
                    out.policy_steps += 1;
                    Some(p.to_vec())
                }
                Err(e) => {
                    assert!(matches!(
                        e,
                        EvalError::ObsLen { .. } | EvalError::NonFiniteObs { .. }
                    ));
                    None
                }
            };
            let u = rng.uniform();
            if let Some(r) = paper.as_mut() {
                check_policy_runner(r, o, u, want.as_deref());
            }
            if let Some(r) = big.as_mut() {
                check_policy_runner(r, o, u, want.as_deref());
            }
        }
    }
    #[cfg(feature = "gaussian")]
    if let Some(policy) = model.gaussian() {
        out.policy_steps += run_gaussian(policy, &mut rng, steps);
    }
    if let Some(reward) = model.reward() {
        let mut paper = PaperRewardRunner::new(reward).ok();
        let mut big = RewardRunner::<'_, 4096, 8192>::new(reward).ok();
        if let Some(r) = paper.as_mut() {
            out.reward_steps += run_reward(r, &mut rng, steps);
        }
        if let Some(r) = big.as_mut() {
            out.reward_steps += run_reward(r, &mut rng, steps);
        }
    }
    out
}

/// A runner gives the slice API's probabilities, bit for bit, and valid actions.
fn check_policy_runner<const S: usize>(
    r: &mut PolicyRunner<'_, S>,
    obs: &[f32],
    u: f32,
    want: Option<&[f32]>,
) {
    let n = r.policy().n_actions();
    match (r.probs(obs), want) {
        (Ok(p), Some(w)) => {
            assert!(p.iter().zip(w).all(|(a, b)| a.to_bits() == b.to_bits()));
        }
        (Err(_), None) => {}
        _ => panic!("runner and slice API disagree"),
    }
    if let Ok(a) = r.act(obs) {
        assert!(a < n);
    }
    match r.act_sampled(obs, u) {
        Ok(a) => assert!(a < n && (0.0..1.0).contains(&u)),
        Err(EvalError::BadUniform) => assert!(!(0.0..1.0).contains(&u)),
        Err(_) => {}
    }
}

/// A Gaussian policy's runners (the paper preset, if it fits, and a large one) give the
/// slice API's actions bit for bit, inside the file's bounds (or NaN, which the clip
/// passes through, from an overflowing network); bad draws and buffers are errors.
#[cfg(feature = "gaussian")]
fn run_gaussian(policy: GaussianPolicy<'_>, rng: &mut Rng, steps: usize) -> usize {
    let n = policy.action_dim();
    let mut scratch = vec![0.0f32; policy.scratch_len()];
    let mut paper = PaperGaussianRunner::new(policy).ok();
    let mut big = GaussianRunner::<'_, 8192>::new(policy).ok();
    let (mut want, mut got) = (vec![0.0f32; n], vec![0.0f32; n]);
    let mut z = vec![0.0f32; n];
    let mut obs = [0.0f32; 8];
    let mut ok = 0;
    for _ in 0..steps {
        let len = observation(rng, policy.obs_dim(), &mut obs);
        let o = &obs[..len];
        z.iter_mut().for_each(|v| *v = rng.value());
        let sampled = policy.sample_with(o, &z, &mut scratch, &mut want);
        match sampled {
            Ok(()) => {
                ok += 1;
                for (i, a) in want.iter().enumerate() {
                    let (lo, hi) = policy.bounds(i).unwrap_or((f32::NAN, f32::NAN));
                    assert!(
                        a.is_nan() || (lo..=hi).contains(a),
                        "{a} outside [{lo}, {hi}]"
                    );
                }
            }
            Err(e) => assert!(matches!(
                e,
                EvalError::ObsLen { .. }
                    | EvalError::NonFiniteObs { .. }
                    | EvalError::NonFiniteNormal { .. }
            )),
        }
        let same = |got: &[f32], want: &[f32]| {
            got.iter()
                .zip(want)
                .all(|(a, b)| a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan()))
        };
        if let Some(r) = paper.as_mut() {
            let res = r.act_sampled(o, &z, &mut got);
            assert_eq!(res.is_ok(), sampled.is_ok());
            assert!(res.is_err() || same(&got, &want));
            let _ = r.act(o, &mut got);
        }
        if let Some(r) = big.as_mut() {
            let res = r.act_sampled(o, &z, &mut got);
            assert_eq!(res.is_ok(), sampled.is_ok());
            assert!(res.is_err() || same(&got, &want));
            assert!(r.act(o, &mut got[..n.saturating_sub(1)]).is_err());
        }
    }
    ok
}

/// Steps a reward runner through one episode with a reset in the middle.
fn run_reward<const W: usize, const S: usize>(
    r: &mut RewardRunner<'_, W, S>,
    rng: &mut Rng,
    steps: usize,
) -> usize {
    let options = r.reward().options();
    let dim = r.reward().obs_dim();
    let mut obs = [0.0f32; 8];
    let mut ok = 0;
    r.reset();
    assert_eq!(r.value().err(), Some(EvalError::NoObservation));
    for t in 0..steps {
        if t == steps / 2 && rng.next() % 2 == 0 {
            r.reset();
        }
        let len = observation(rng, dim, &mut obs);
        let _ = r.observe(&obs[..len]);
        match r.value() {
            Ok(v) => {
                assert_eq!(v.gate.len(), options);
                assert_eq!(v.logits.len(), options);
                assert!(
                    v.top_option < options,
                    "{} {} {:?} {:?}",
                    v.top_option,
                    options,
                    v.gate,
                    v.logits
                );
                ok += 1;
            }
            Err(e) => assert_eq!(e, EvalError::NoObservation),
        }
    }
    ok
}

/// An int8 (version 2) file: loads or not without a panic; a loaded one re-encodes to its
/// own bytes, and its runners give valid actions and options.
fn int8_eval(file: &[u8], rng: &mut Rng, steps: usize, out: &mut Outcome) {
    use crate::int8::{PaperQPolicyRunner, PaperQRewardRunner, encode, load, wire::QPayload};
    let Ok(model) = load(file) else {
        return;
    };
    out.loaded = true;
    if let Some(payload) = file.get(HEADER_LEN..) {
        let p: Result<QPayload<'_>, _> = postcard::from_bytes(payload);
        let again = p.ok().and_then(|p| encode(&p).ok());
        assert_eq!(
            again.as_deref(),
            Some(file),
            "re-encoding changed the int8 file"
        );
    }
    let mut obs = [0.0f32; 8];
    if let Some(mut r) = model.policy.and_then(|p| PaperQPolicyRunner::new(p).ok()) {
        let n = model.env.n_actions();
        for _ in 0..steps {
            let len = observation(rng, model.env.obs_dim(), &mut obs);
            if let Ok(a) = r.act(&obs[..len]) {
                assert!(a < n);
                out.policy_steps += 1;
            }
            if let Ok(a) = r.act_sampled(&obs[..len], rng.uniform()) {
                assert!(a < n);
            }
        }
    }
    if let Some(mut r) = model.reward.and_then(|q| PaperQRewardRunner::new(q).ok()) {
        let options = model.reward.map_or(0, |q| q.shape.options);
        r.reset();
        assert_eq!(r.value().err(), Some(EvalError::NoObservation));
        for _ in 0..steps {
            let len = observation(rng, model.env.obs_dim(), &mut obs);
            let _ = r.observe(&obs[..len]);
            if let Ok(v) = r.value() {
                assert!(v.top_option < options);
                out.reward_steps += 1;
            }
        }
    }
}
