//! The narrow kernel at opt-level "s"/"z" (`cfg(gairl_size_kernel)`, set by `build.rs`):
//! the matrix-vector product over a slice of values (the trainer's `f32`, or a model
//! file's weights as aligned little-endian words), with the least code that still keeps
//! the sums in registers.
//!
//! "z" unrolls nothing and keeps iterator adaptors and `array::map` closures out of line,
//! so each pass is a hand-written loop with one named scalar per output that steps a slice
//! by one row. Passes of 16 outputs, then of 4, then single outputs: every output's sum is
//! `init[j] + x[0] W[0][j] + x[1] W[1][j] + ...` in row order, as in the other kernels.

use super::Value;

/// A pass over `W` consecutive outputs `j0..j0 + W`: each starts from its bias (`init`)
/// or, for `None`, from `acc`, then `+ x[0] W[0][j0 + c] + x[1] W[1][j0 + c] + ...` over
/// the rows of `n` values, and is stored back to `acc`.
macro_rules! pass {
    ($name:ident, $w:literal, $($a:ident $v:ident),+) => {
        #[inline(always)]
        fn $name<V: Value>(w: &[V], x: &[f32], init: Option<&[V]>, j0: usize, acc: &mut [f32]) {
            let n = acc.len();
            let Some((dst, _)) = acc.get_mut(j0..).and_then(|a| a.split_first_chunk_mut::<$w>())
            else {
                return;
            };
            let [$(mut $a),+] = match init.and_then(|b| b.get(j0..)) {
                Some(b) => match b.split_first_chunk::<$w>() {
                    Some((&[$($v),+], _)) => [$($v.value()),+],
                    None => return,
                },
                None => *dst,
            };
            let mut rest = w.get(j0..).unwrap_or(&[]);
            for &xi in x {
                let Some((&[$($v),+], _)) = rest.split_first_chunk::<$w>() else {
                    break;
                };
                $($a += xi * $v.value();)+
                rest = rest.get(n..).unwrap_or(&[]);
            }
            *dst = [$($a),+];
        }
    };
}

pass!(pass16, 16,
    a0 w0, a1 w1, a2 w2, a3 w3, a4 w4, a5 w5, a6 w6, a7 w7,
    a8 w8, a9 w9, a10 w10, a11 w11, a12 w12, a13 w13, a14 w14, a15 w15);
pass!(pass4, 4, a0 w0, a1 w1, a2 w2, a3 w3);
pass!(pass1, 1, a0 w0);

/// `acc = init + x W` for the matrix `w` of `x.len()` rows and `acc.len()` columns, where
/// `init` is a row of `acc.len()` values (the biases) or, for `None`, the old `acc`.
#[inline(never)]
pub(super) fn blocked_gemv<V: Value>(w: &[V], x: &[f32], init: Option<&[V]>, acc: &mut [f32]) {
    let n = acc.len();
    let mut j0 = 0;
    while j0 + 16 <= n {
        pass16(w, x, init, j0, acc);
        j0 += 16;
    }
    while j0 + 4 <= n {
        pass4(w, x, init, j0, acc);
        j0 += 4;
    }
    while j0 < n {
        pass1(w, x, init, j0, acc);
        j0 += 1;
    }
}
