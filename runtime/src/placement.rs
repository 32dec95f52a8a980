//! Where to put a model file in flash so that its weights are word-aligned.
//!
//! The `weights` fields of a version-1 file start at whatever offset the fields before
//! them leave (`FORMAT.md` section 10): `load` reads them at any address. When a weights
//! field starts at a multiple of 4 in memory, the firmware's matrix kernel (`gairl-core`
//! feature `narrow-kernel`) reads each weight with one aligned load instead of byte loads
//! (on a Cortex-M4F `vldr` instead of `ldr` + `vmov`: about a third fewer instructions
//! per product), with the same bits. [`aligning_pad`] says how many bytes to place before
//! the file for that, at compile time:
//!
//! ```
//! const FILE: &[u8] = include_bytes!("../../fixtures/gairl-n4.gairl");
//! const PAD: usize = gairl_runtime::placement::aligning_pad(FILE);
//! #[repr(C, align(4))]
//! struct Placed([u8; PAD], [u8; FILE.len()]);
//! static PLACED: Placed = Placed([0; PAD], *include_bytes!("../../fixtures/gairl-n4.gairl"));
//! let model = gairl_runtime::load(&PLACED.1).unwrap(); // both weights fields aligned here
//! assert_eq!(gairl_runtime::placement::weights_offsets(FILE), [Some(66), Some(43286)]);
//! # let _ = model;
//! ```
//!
//! The policy's and the reward's fields are aligned together only when their offsets agree
//! modulo 4 (they do in `gairl-n4.gairl`); otherwise the larger one is.

use crate::schema::HEADER_LEN;

/// A varint at `i`: its value and the index after it (`None` past the end or past 10 bytes).
const fn varint(file: &[u8], mut i: usize) -> Option<(u64, usize)> {
    let mut value = 0u64;
    let mut shift = 0;
    while i < file.len() && shift < 70 {
        let b = file[i];
        i += 1;
        value |= ((b & 0x7f) as u64) << shift;
        if b < 0x80 {
            return Some((value, i));
        }
        shift += 7;
    }
    None
}

/// Skips `count` varints from `i`.
const fn skip_varints(file: &[u8], mut i: usize, mut count: usize) -> Option<usize> {
    while count > 0 {
        match varint(file, i) {
            Some((_, next)) => i = next,
            None => return None,
        }
        count -= 1;
    }
    Some(i)
}

/// A `bytes` field at `i`: the offset of its first byte and its length.
const fn bytes_field(file: &[u8], i: usize) -> Option<(usize, usize)> {
    match varint(file, i) {
        Some((n, start)) if (n as usize) as u64 == n => Some((start, n as usize)),
        _ => None,
    }
}

/// The file offsets of the policy's and the reward's `weights` bytes in a version-1 file,
/// `None` for an absent section (or any file this cannot parse: only `load` checks files).
pub const fn weights_offsets(file: &[u8]) -> [Option<usize>; 2] {
    let mut out = [None, None];
    if file.len() < HEADER_LEN || file[8] != 1 || file[9] != 0 {
        return out;
    }
    // env, obs_dim, n_actions, then the two metadata strings, seed and iterations.
    let Some(mut i) = skip_varints(file, HEADER_LEN + 1, 2) else {
        return out;
    };
    let mut s = 0;
    while s < 2 {
        let Some((start, n)) = bytes_field(file, i) else {
            return out;
        };
        i = start.saturating_add(n);
        s += 1;
    }
    let Some(next) = skip_varints(file, i, 2) else {
        return out;
    };
    i = next;
    // policy: option byte, hidden (2 varints), activation (u8), weights.
    if i < file.len() && file[i] == 1 {
        let Some(next) = skip_varints(file, i + 1, 2) else {
            return out;
        };
        let Some((start, n)) = bytes_field(file, next + 1) else {
            return out;
        };
        out[0] = Some(start);
        i = start.saturating_add(n);
    } else {
        i += 1;
    }
    // reward: option byte, window, filters (2), conv activation (u8), hidden, options,
    // combine and form (u8 each), weights.
    if i < file.len() && file[i] == 1 {
        let Some(next) = skip_varints(file, i + 1, 3) else {
            return out;
        };
        let Some(next) = skip_varints(file, next + 1, 2) else {
            return out;
        };
        if let Some((start, _)) = bytes_field(file, next + 2) {
            out[1] = Some(start);
        }
    }
    out
}

/// Bytes to place before `file` (itself placed at a multiple of 4) so that its larger
/// `weights` field starts at a multiple of 4; 0 when there is none.
pub const fn aligning_pad(file: &[u8]) -> usize {
    let offset = match weights_offsets(file) {
        // The policy's field ends where the reward section starts, a few bytes before the
        // reward's weights: compare the distances to the next field's start.
        [Some(p), Some(r)] => {
            if r - p >= file.len() - r {
                p
            } else {
                r
            }
        }
        [Some(p), None] => p,
        [None, Some(r)] => r,
        [None, None] => return 0,
    };
    (4 - offset % 4) % 4
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn offsets_of_the_fixtures_weights() {
        // The reference: the weights slices `load` returns, as offsets into the file.
        for file in [
            &include_bytes!("../../fixtures/gairl-n4.gairl")[..],
            include_bytes!("../../fixtures/cartpole-v0-expert.gairl"),
            include_bytes!("../../fixtures/mixgan.gairl"),
            include_bytes!("../../fixtures/mountaincar-gairl.gairl"),
        ] {
            let model = crate::load(file).unwrap();
            let at = |b: &[u8]| b.as_ptr() as usize - file.as_ptr() as usize;
            let want = [
                model.policy().map(|p| at(p.weights().bytes())),
                model.reward().map(|r| at(r.weights().bytes())),
            ];
            assert_eq!(weights_offsets(file), want);
            let pad = aligning_pad(file);
            assert!(
                want.iter().flatten().any(|o| (o + pad) % 4 == 0),
                "{want:?} {pad}"
            );
        }
    }

    #[test]
    fn other_files_get_no_pad() {
        assert_eq!(weights_offsets(&[]), [None, None]);
        assert_eq!(aligning_pad(&[0; 40]), 0);
        assert_eq!(
            aligning_pad(include_bytes!("../../fixtures/int8/gairl-n4.gairl")),
            0
        );
    }
}
