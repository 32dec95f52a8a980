//! Fixed-point requantisation and input quantisation: the only places where a scale is
//! applied. Everything here is integer arithmetic (or one IEEE f32 multiply and `roundf`
//! for the observation), so every target computes the same bits.

/// Most negative and largest shifts a multiplier may carry (TFLite Micro's range): the
/// total right shift `31 - shift` is then in `1..=62`.
pub const SHIFT_MIN: i8 = -31;
/// See [`SHIFT_MIN`].
pub const SHIFT_MAX: i8 = 30;

/// `round(acc * mult * 2^(shift - 31))`, rounding halves up (towards +inf), computed as
/// `(acc * mult + 2^(30 - shift)) >> (31 - shift)` in 64-bit two's complement with an
/// arithmetic shift: TFLite Micro's single-rounding `MultiplyByQuantizedMultiplier`.
///
/// `mult` is in `1..=i32::MAX` and `shift` in [`SHIFT_MIN`]`..=`[`SHIFT_MAX`] (the loader
/// checks both); out-of-range values are clamped, never a panic. No overflow: `|acc * mult|
/// < 2^62` and the rounding term is at most `2^61`.
#[inline(always)]
pub fn requantize(acc: i32, mult: i32, shift: i8) -> i64 {
    let total = 31 - i32::from(shift.clamp(SHIFT_MIN, SHIFT_MAX));
    let round = 1i64 << (total - 1);
    (i64::from(acc) * i64::from(mult) + round) >> total
}

/// An int8 value from a requantised accumulator: `clamp(zp + v, floor, 127)`.
#[inline(always)]
pub fn to_i8(v: i64, zp: i8, floor: i8) -> i8 {
    (v + i64::from(zp)).clamp(i64::from(floor), 127) as i8
}

/// `to_i8(requantize(acc, mult, shift), zp, floor)` without 64-bit shifts or clamps (the
/// output stage's hot path; the same bits, checked against the definition in the tests).
///
/// With `s = 30 - shift` in `0..=61`, `requantize` is `floor((floor(p / 2^s) + 1) / 2)` for
/// `p = acc * mult`. `floor(p / 2^s)` is taken from the product's high word alone when
/// `s >= 32`, else as a 32-bit funnel shift saturated to i32 (saturation keeps the side of
/// the final clamp, whose bounds are far inside i32).
#[inline(always)]
pub fn requantize_i8(acc: i32, mult: i32, shift: i8, zp: i8, floor: i8) -> i8 {
    // Clamping `30 - shift` is clamping `shift` (one clamp fewer per output).
    let s =
        (30 - i32::from(shift)).clamp(30 - i32::from(SHIFT_MAX), 30 - i32::from(SHIFT_MIN)) as u32;
    let p = i64::from(acc) * i64::from(mult);
    let hi = (p >> 32) as i32;
    let q = if s >= 32 {
        hi >> (s - 32)
    } else {
        // floor(p / 2^s) for s < 32: the shift stays below 32 (a funnel shift).
        let q = p >> s;
        if q > i64::from(i32::MAX) {
            i32::MAX
        } else if q < i64::from(i32::MIN) {
            i32::MIN
        } else {
            q as i32
        }
    };
    // floor((q + 1) / 2) without overflow.
    let r = (q >> 1) + (q & 1);
    // |r| <= 2^30: adding an int8 cannot overflow. The clamp to int8 first (one `ssat`
    // on ARMv7E-M), then the floor (`floor` is at least -128: the same value).
    (r + i32::from(zp)).clamp(-128, 127).max(i32::from(floor)) as i8
}

/// One observation value to int8: `clamp(roundf(x * inv_scale) + zp, -128, 127)`, with
/// `roundf` rounding halves away from zero (`libm`), the f32 product rounded to nearest
/// even (IEEE). A non-finite `x` (the runtime refuses those) gives `zp` for NaN and the
/// clamp bound for an infinity.
#[inline]
pub fn quantize_input(x: f32, inv_scale: f32, zp: i8) -> i8 {
    // `as i32` saturates (and maps NaN to 0), so no value can overflow.
    let q = libm::roundf(x * inv_scale) as i32;
    q.saturating_add(i32::from(zp)).clamp(-128, 127) as i8
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rounding_is_half_up_and_matches_exact_rationals() {
        // mult = 2^30, shift 0: multiply by 1/2.
        let half = 1 << 30;
        assert_eq!(requantize(3, half, 0), 2); // 1.5 -> 2
        assert_eq!(requantize(-3, half, 0), -1); // -1.5 -> -1 (half up)
        assert_eq!(requantize(5, half, 0), 3); // 2.5 -> 3
        assert_eq!(requantize(-5, half, 0), -2);
        assert_eq!(requantize(4, half, 0), 2);
        // shift +1: multiply by 1; shift -31 and the largest acc: tiny.
        assert_eq!(requantize(i32::MIN, half, 1), i64::from(i32::MIN));
        assert_eq!(requantize(i32::MAX, i32::MAX, SHIFT_MAX), {
            let p = i128::from(i32::MAX) * i128::from(i32::MAX) + (1i128 << 0);
            (p >> 1) as i64
        });
        assert_eq!(requantize(1000, half, SHIFT_MIN), 0);
        // Against exact rational rounding over a spread of values.
        for acc in (-100_000..100_000).step_by(997) {
            for (mult, shift) in [(1_518_500_250, -7), (1_100_000_000, -3), (2_000_000_000, 2)] {
                let num = i128::from(acc) * i128::from(mult);
                let den = 1i128 << (31 - shift);
                // floor((num + den/2) / den)
                let want = (num + den / 2).div_euclid(den);
                assert_eq!(
                    i128::from(requantize(acc, mult, shift)),
                    want,
                    "{acc} {mult} {shift}"
                );
            }
        }
        // Out-of-range shifts are clamped, not a panic.
        assert_eq!(requantize(8, half, 100), requantize(8, half, SHIFT_MAX));
        assert_eq!(requantize(8, half, -100), requantize(8, half, SHIFT_MIN));
    }

    /// The fused output stage against the definition: every shift, edge accumulators and
    /// multipliers, a spread of values, every zero point and floor kind.
    #[test]
    fn fused_requantisation_equals_the_definition() {
        let mut accs = [0i32; 610];
        accs[..10].copy_from_slice(&[0, 1, -1, 2, -2, 3, -3, i32::MAX, i32::MIN, i32::MIN + 1]);
        let mut x = 0x9e37_79b9u32;
        for pair in accs[10..].chunks_exact_mut(2) {
            x ^= x << 13;
            x ^= x >> 17;
            x ^= x << 5;
            pair[0] = x as i32;
            pair[1] = (x as i32) >> (x % 31);
        }
        let mults = [
            1,
            2,
            3,
            1 << 30,
            (1 << 30) + 1,
            1_518_500_250,
            i32::MAX - 1,
            i32::MAX,
        ];
        for shift in -40..=40i32 {
            let shift = shift as i8;
            for &m in &mults {
                for &a in &accs {
                    for (zp, floor) in [(0, -128), (-128, -128), (127, -128), (5, 5), (-7, -7)] {
                        let want = to_i8(requantize(a, m, shift), zp, floor);
                        let got = requantize_i8(a, m, shift, zp, floor);
                        assert_eq!(got, want, "{a} {m} {shift} {zp} {floor}");
                    }
                }
            }
        }
    }

    #[test]
    fn int8_clamps_and_floors() {
        assert_eq!(to_i8(200, 0, -128), 127);
        assert_eq!(to_i8(-200, 3, -128), -128);
        assert_eq!(to_i8(-10, 5, 5), 5); // ReLU: floor at the zero point
        assert_eq!(to_i8(10, 5, 5), 15);
    }

    #[test]
    fn input_quantisation_rounds_away_and_saturates() {
        assert_eq!(quantize_input(0.25, 10.0, 0), 3); // 2.5 -> 3
        assert_eq!(quantize_input(-0.25, 10.0, 0), -3);
        assert_eq!(quantize_input(1.0, 10.0, -5), 5);
        assert_eq!(quantize_input(1e30, 10.0, 0), 127);
        assert_eq!(quantize_input(-1e30, 10.0, 100), -128);
        assert_eq!(quantize_input(f32::NAN, 10.0, 7), 7);
    }
}
