//! Small dense matrix products in one fixed summation order, for the batched passes.
//!
//! No BLAS and no `matrixmultiply`: their kernels (and so their sums) change with the CPU.
//! These are plain loops that the compiler vectorises across independent outputs.
//!
//! ## Summation order (the contract)
//! Every product *adds into* its output `C`. For `C += A B` (and `C += A^T B`, with
//! `A[i][k]` read as `A[k][i]`), each output is
//!
//! `C[i][j] = (...((C[i][j] + A[i][0] B[0][j]) + A[i][1] B[1][j]) + ...) + A[i][K-1] B[K-1][j]`
//!
//! one rounding per multiply and per add, `k` ascending, no fused multiply-add. That is
//! exactly the naive triple loop, on every target, whatever the block sizes below: register
//! blocking only chooses which *independent* outputs are computed together (a block of
//! `MR x NR` outputs stays in registers for the whole `k` loop, vectorised across the `NR`
//! columns), never how one output's sum is associated. So a product over `K` split in two
//! calls (`C += A1 B1` then `C += A2 B2`) is the same as one call over the concatenated `k`.
//!
//! Matrices are row-major slices with a leading dimension (`lda` = distance between rows),
//! so a product can read or write a block of a larger matrix.

use core::ops::{Add, Mul};

/// The element types of the products: `f32` (forward passes, bit-identical to the core's)
/// and `f64` (tangent and backward passes).
pub trait Real:
    Copy + PartialEq + core::fmt::Debug + Add<Output = Self> + Mul<Output = Self> + Send + Sync
{
    /// `0.0`.
    const ZERO: Self;

    /// `C += A B` for this type's register block (see [`gemm_nn`]).
    #[allow(clippy::too_many_arguments)]
    fn gemm_nn<A: Widen<Self>>(
        m: usize,
        n: usize,
        k: usize,
        a: &[A],
        lda: usize,
        b: &[Self],
        ldb: usize,
        c: &mut [Self],
        ldc: usize,
    );

    /// `C += A^T B` for this type's register block (see [`gemm_tn`]).
    #[allow(clippy::too_many_arguments)]
    fn gemm_tn<A: Widen<Self>>(
        m: usize,
        n: usize,
        k: usize,
        a: &[A],
        lda: usize,
        b: &[Self],
        ldb: usize,
        c: &mut [Self],
        ldc: usize,
    );
}

/// An exact conversion into `T` (`f32 -> f32`, `f32 -> f64`, `f64 -> f64`): the left
/// operand may be stored narrower than the arithmetic (f32 activations in f64 products).
pub trait Widen<T>: Copy + Send + Sync {
    /// The same value as a `T`.
    fn widen(self) -> T;
}

impl Widen<f32> for f32 {
    #[inline(always)]
    fn widen(self) -> f32 {
        self
    }
}

impl Widen<f64> for f32 {
    #[inline(always)]
    fn widen(self) -> f64 {
        self as f64
    }
}

impl Widen<f64> for f64 {
    #[inline(always)]
    fn widen(self) -> f64 {
        self
    }
}

// Register blocks: MR rows x NR columns of accumulators. Without AVX (the default x86_64
// target) there are 16 128-bit registers: 4 x 4 f64 is 8 of them, 4 x 8 f32 also 8, which
// leaves room for the operands. Narrow outputs (the logits: 2 or 3 columns) use a narrow
// block instead of padding to NR.
const MR: usize = 4;
const NR_F64: usize = 4;
const NR_F32: usize = 8;
const NR_NARROW: usize = 2;
const MR_NARROW: usize = 8;

impl Real for f64 {
    const ZERO: f64 = 0.0;

    fn gemm_nn<A: Widen<f64>>(
        m: usize,
        n: usize,
        k: usize,
        a: &[A],
        lda: usize,
        b: &[f64],
        ldb: usize,
        c: &mut [f64],
        ldc: usize,
    ) {
        if n <= NR_NARROW {
            blocked::<A, f64, MR_NARROW, NR_NARROW>(false, m, n, k, a, lda, b, ldb, c, ldc);
        } else {
            blocked::<A, f64, MR, NR_F64>(false, m, n, k, a, lda, b, ldb, c, ldc);
        }
    }

    fn gemm_tn<A: Widen<f64>>(
        m: usize,
        n: usize,
        k: usize,
        a: &[A],
        lda: usize,
        b: &[f64],
        ldb: usize,
        c: &mut [f64],
        ldc: usize,
    ) {
        if n <= NR_NARROW {
            blocked::<A, f64, MR_NARROW, NR_NARROW>(true, m, n, k, a, lda, b, ldb, c, ldc);
        } else {
            blocked::<A, f64, MR, NR_F64>(true, m, n, k, a, lda, b, ldb, c, ldc);
        }
    }
}

impl Real for f32 {
    const ZERO: f32 = 0.0;

    fn gemm_nn<A: Widen<f32>>(
        m: usize,
        n: usize,
        k: usize,
        a: &[A],
        lda: usize,
        b: &[f32],
        ldb: usize,
        c: &mut [f32],
        ldc: usize,
    ) {
        if n <= NR_NARROW {
            blocked::<A, f32, MR_NARROW, NR_NARROW>(false, m, n, k, a, lda, b, ldb, c, ldc);
        } else {
            blocked::<A, f32, MR, NR_F32>(false, m, n, k, a, lda, b, ldb, c, ldc);
        }
    }

    fn gemm_tn<A: Widen<f32>>(
        m: usize,
        n: usize,
        k: usize,
        a: &[A],
        lda: usize,
        b: &[f32],
        ldb: usize,
        c: &mut [f32],
        ldc: usize,
    ) {
        if n <= NR_NARROW {
            blocked::<A, f32, MR_NARROW, NR_NARROW>(true, m, n, k, a, lda, b, ldb, c, ldc);
        } else {
            blocked::<A, f32, MR, NR_F32>(true, m, n, k, a, lda, b, ldb, c, ldc);
        }
    }
}

/// `C += A B`: `A` is `m x k` (row `i` at `a[i * lda..]`), `B` is `k x n` (row `p` at
/// `b[p * ldb..]`), `C` is `m x n` (row `i` at `c[i * ldc..]`). Each `C[i][j]` adds its `k`
/// products in ascending order onto its old value (see the module docs).
///
/// Panics if a slice is too short for its shape.
#[allow(clippy::too_many_arguments)]
#[inline]
pub fn gemm_nn<A: Widen<T>, T: Real>(
    m: usize,
    n: usize,
    k: usize,
    a: &[A],
    lda: usize,
    b: &[T],
    ldb: usize,
    c: &mut [T],
    ldc: usize,
) {
    T::gemm_nn(m, n, k, a, lda, b, ldb, c, ldc);
}

/// `C += A^T B`: `A` is `k x m` (row `p` at `a[p * lda..]`), so `C[i][j] += sum_p A[p][i]
/// B[p][j]`, `p` ascending; `B` is `k x n`, `C` is `m x n`. The reduction runs over the rows
/// of both operands, e.g. over the samples of a batch for a weight gradient.
///
/// Panics if a slice is too short for its shape.
#[allow(clippy::too_many_arguments)]
#[inline]
pub fn gemm_tn<A: Widen<T>, T: Real>(
    m: usize,
    n: usize,
    k: usize,
    a: &[A],
    lda: usize,
    b: &[T],
    ldb: usize,
    c: &mut [T],
    ldc: usize,
) {
    T::gemm_tn(m, n, k, a, lda, b, ldb, c, ldc);
}

/// The `MR x NR` register block: `acc[r][c] += a[p][r] * b[p][c]` for `p` ascending.
/// Fully unrolled over `r` and `c` (constant bounds), so `acc` lives in registers and each
/// row of it is one vector operation across `c`.
#[inline(always)]
fn micro<T: Real, const R: usize, const C: usize>(
    ap: &[[T; R]],
    bp: &[[T; C]],
    acc: &mut [[T; C]; R],
) {
    let mut s = *acc;
    for (a, b) in ap.iter().zip(bp) {
        for r in 0..R {
            for c in 0..C {
                s[r][c] = s[r][c] + a[r] * b[c];
            }
        }
    }
    *acc = s;
}

/// Both products: `A` packed into row blocks of `R` (`ap[block][p][r]`, widened, zero
/// padded), `B` packed one `C`-wide column panel at a time (`bp[p][c]`, zero padded), then
/// one [`micro`] call per block of outputs. Padding only ever feeds outputs that are not
/// stored, so every stored output sees exactly its own `k` products in order.
#[allow(clippy::too_many_arguments)]
fn blocked<A: Widen<T>, T: Real, const R: usize, const C: usize>(
    transposed_a: bool,
    m: usize,
    n: usize,
    k: usize,
    a: &[A],
    lda: usize,
    b: &[T],
    ldb: usize,
    c: &mut [T],
    ldc: usize,
) {
    if m == 0 || n == 0 || k == 0 {
        return;
    }
    let mb = m.div_ceil(R);
    let mut ap = vec![[T::ZERO; R]; mb * k];
    if transposed_a {
        // A is k x m: row p holds A^T's column p, i.e. R consecutive values per block.
        for p in 0..k {
            let row = &a[p * lda..p * lda + m];
            for (ib, vals) in row.chunks(R).enumerate() {
                let dst = &mut ap[ib * k + p];
                for (d, &v) in dst.iter_mut().zip(vals) {
                    *d = v.widen();
                }
            }
        }
    } else {
        for i in 0..m {
            let (ib, r) = (i / R, i % R);
            let row = &a[i * lda..i * lda + k];
            for (dst, &v) in ap[ib * k..(ib + 1) * k].iter_mut().zip(row) {
                dst[r] = v.widen();
            }
        }
    }
    let mut bp = vec![[T::ZERO; C]; k];
    for j0 in (0..n).step_by(C) {
        let w = C.min(n - j0);
        for (p, dst) in bp.iter_mut().enumerate() {
            let row = &b[p * ldb + j0..p * ldb + j0 + w];
            dst[..w].copy_from_slice(row);
        }
        for ib in 0..mb {
            let rows = R.min(m - ib * R);
            let mut acc = [[T::ZERO; C]; R];
            for (r, acc_r) in acc.iter_mut().enumerate().take(rows) {
                let i = ib * R + r;
                acc_r[..w].copy_from_slice(&c[i * ldc + j0..i * ldc + j0 + w]);
            }
            micro(&ap[ib * k..(ib + 1) * k], &bp, &mut acc);
            for (r, acc_r) in acc.iter().enumerate().take(rows) {
                let i = ib * R + r;
                c[i * ldc + j0..i * ldc + j0 + w].copy_from_slice(&acc_r[..w]);
            }
        }
    }
}

/// `out[j] += sum_p a[p][j]` over the `k` rows of `a` (row `p` at `a[p * lda..]`), `p`
/// ascending: the bias gradient of a batch. Vectorised across `j`.
pub fn add_column_sums(k: usize, n: usize, a: &[f64], lda: usize, out: &mut [f64]) {
    let out = &mut out[..n];
    for p in 0..k {
        for (o, &v) in out.iter_mut().zip(&a[p * lda..p * lda + n]) {
            *o += v;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The contract, written as the naive triple loop.
    #[allow(clippy::too_many_arguments)]
    fn naive<A: Widen<T>, T: Real>(
        tn: bool,
        m: usize,
        n: usize,
        k: usize,
        a: &[A],
        lda: usize,
        b: &[T],
        ldb: usize,
        c: &mut [T],
        ldc: usize,
    ) {
        for i in 0..m {
            for j in 0..n {
                let mut s = c[i * ldc + j];
                for p in 0..k {
                    let av = if tn { a[p * lda + i] } else { a[i * lda + p] };
                    s = s + av.widen() * b[p * ldb + j];
                }
                c[i * ldc + j] = s;
            }
        }
    }

    fn vals(n: usize, seed: f64) -> Vec<f64> {
        // Wide dynamic range, so that any change of summation order changes bits.
        (0..n)
            .map(|i| libm::sin(i as f64 * 0.917 + seed) * libm::exp(libm::cos(i as f64 * 3.1)))
            .collect()
    }

    #[test]
    fn f64_products_equal_the_naive_loop_bit_for_bit() {
        for &(m, n, k) in &[
            (1, 1, 1),
            (3, 2, 5),
            (5, 7, 3),
            (9, 13, 17),
            (4, 4, 0),
            (37, 101, 23),
            (8, 2, 100),
            (2, 3, 1),
        ] {
            for tn in [false, true] {
                // Leading dimensions larger than the shapes: blocks of larger matrices.
                let (lda, ldb, ldc) = (if tn { m + 3 } else { k + 2 }, n + 1, n + 5);
                let a = vals(if tn { k * lda } else { m * lda }, 0.1);
                let b = vals(k * ldb, 0.7);
                let c0 = vals(m * ldc, 1.3);
                let (mut fast, mut slow) = (c0.clone(), c0.clone());
                if tn {
                    gemm_tn(m, n, k, &a, lda, &b, ldb, &mut fast, ldc);
                } else {
                    gemm_nn(m, n, k, &a, lda, &b, ldb, &mut fast, ldc);
                }
                naive(tn, m, n, k, &a, lda, &b, ldb, &mut slow, ldc);
                let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                assert_eq!(bits(&fast), bits(&slow), "{m}x{n}x{k} tn={tn}");
            }
        }
    }

    #[test]
    fn mixed_and_f32_products_equal_the_naive_loop_bit_for_bit() {
        for &(m, n, k) in &[(5, 9, 7), (33, 17, 4), (6, 2, 11), (1, 100, 100)] {
            let a: Vec<f32> = vals(m * k, 0.2).iter().map(|&v| v as f32).collect();
            let b32: Vec<f32> = vals(k * n, 0.4).iter().map(|&v| v as f32).collect();
            let b64 = vals(k * n, 0.4);
            let mut c32 = vec![0.5f32; m * n];
            let mut s32 = c32.clone();
            gemm_nn(m, n, k, &a, k, &b32, n, &mut c32, n);
            naive(false, m, n, k, &a, k, &b32, n, &mut s32, n);
            assert_eq!(
                c32.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
                s32.iter().map(|x| x.to_bits()).collect::<Vec<_>>()
            );
            let mut c64 = vec![0.25f64; m * n];
            let mut s64 = c64.clone();
            gemm_nn(m, n, k, &a, k, &b64, n, &mut c64, n);
            naive(false, m, n, k, &a, k, &b64, n, &mut s64, n);
            assert_eq!(
                c64.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
                s64.iter().map(|x| x.to_bits()).collect::<Vec<_>>()
            );
        }
    }

    #[test]
    fn a_split_reduction_is_the_concatenated_one() {
        let (m, n, k1, k2) = (6, 10, 7, 9);
        let a = vals(m * (k1 + k2), 0.3);
        let b = vals((k1 + k2) * n, 0.9);
        let mut whole = vec![0.0; m * n];
        gemm_nn(m, n, k1 + k2, &a, k1 + k2, &b, n, &mut whole, n);
        let mut split = vec![0.0; m * n];
        gemm_nn(m, n, k1, &a, k1 + k2, &b, n, &mut split, n);
        gemm_nn(m, n, k2, &a[k1..], k1 + k2, &b[k1 * n..], n, &mut split, n);
        assert_eq!(whole, split);
    }

    #[test]
    fn column_sums() {
        let a = [1.0, 2.0, 9.0, 3.0, 4.0, 9.0];
        let mut out = [0.5, 0.25];
        add_column_sums(2, 2, &a, 3, &mut out);
        assert_eq!(out, [4.5, 6.25]);
    }
}
