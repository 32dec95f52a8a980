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

use crate::grad::cpu::{self, CpuPath, Kernel};
use core::ops::{Add, Mul};
use gairl_core::math::{self, Activation};

/// The element types of the products: `f32` (forward passes, bit-identical to the core's)
/// and `f64` (tangent and backward passes).
pub trait Real:
    Copy
    + PartialEq
    + core::fmt::Debug
    + Add<Output = Self>
    + Mul<Output = Self>
    + Send
    + Sync
    + PackBuffers
{
    /// `0.0`.
    const ZERO: Self;

    /// Runs `p` with this type's register blocks for the path `on` (see [`gemm_nn`]).
    fn product<A: Widen<Self>>(on: CpuPath, p: Product<'_, A, Self>);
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
// target) there are 16 128-bit registers: 2 x 8 f64 is 8 of them (plus 4 for a row of B and
// the value of A), 4 x 8 f32 also 8. `DUP` copies of each value of A are packed side by side
// (a whole register's worth), so the kernel loads them ready-broadcast instead of
// shuffling in the inner loop. Measured on this project's machine (SSE2, 256 x 100 x 100):
// 2 x 8 and 4 x 4 f64 within noise of each other (2 x 8 needs half the broadcasts), 4 x 6
// spills; the packed broadcasts gained 15-30% in the product benchmarks. Outputs of at most 2
// columns (the logits) use the narrow paths instead of padding to NR.
//
// With AVX2 (16 256-bit registers) a register holds 4 f64 or 8 f32: 4 x 8 f64 is 8 of them,
// 4 x 16 f32 also 8, and the copies of A fill a whole register (4 and 8 of them). Block
// sizes only choose which outputs are computed together, so both paths' sums are the same.
// (Only this one AVX2 configuration has been measured; it is not tuned further.)
const MR_F64: usize = 2;
const MR_F64_AVX2: usize = 4;
const DUP_F64_AVX2: usize = 4;
const NR_F32_AVX2: usize = 16;
const DUP_F32_AVX2: usize = 8;
const MR_F32: usize = 4;
const NR_F64: usize = 8;
const DUP_F64: usize = 2;
const DUP_F32: usize = 4;
const NR_F32: usize = 8;
const NR_NARROW: usize = 2;
const MR_NARROW: usize = 8;

impl Real for f64 {
    const ZERO: f64 = 0.0;

    #[inline(always)]
    fn product<A: Widen<f64>>(on: CpuPath, p: Product<'_, A, f64>) {
        match on {
            CpuPath::Portable => p.compute::<MR_F64, NR_F64, { NR_F64 / 2 }, DUP_F64>(),
            CpuPath::Avx2 => p.compute::<MR_F64_AVX2, NR_F64, { NR_F64 / 2 }, DUP_F64_AVX2>(),
        }
    }
}

impl Real for f32 {
    const ZERO: f32 = 0.0;

    #[inline(always)]
    fn product<A: Widen<f32>>(on: CpuPath, p: Product<'_, A, f32>) {
        match on {
            CpuPath::Portable => p.compute::<MR_F32, NR_F32, { NR_F32 / 2 }, DUP_F32>(),
            CpuPath::Avx2 => p.compute::<MR_F32, NR_F32_AVX2, { NR_F32_AVX2 / 2 }, DUP_F32_AVX2>(),
        }
    }
}

/// One product's operands (see [`gemm_nn`] and [`gemm_tn`]), and the packing buffers of
/// the wide products: a [`Kernel`] run on the chosen [`CpuPath`].
#[derive(Debug)]
pub struct Product<'a, A, T> {
    transposed_a: bool,
    m: usize,
    n: usize,
    k: usize,
    a: &'a [A],
    lda: usize,
    b: &'a [T],
    ldb: usize,
    c: &'a mut [T],
    ldc: usize,
    buffers: Option<(&'a mut Vec<T>, &'a mut Vec<T>)>,
}

impl<A: Widen<T>, T: Real> Product<'_, A, T> {
    /// The product with `R x C` register blocks (`D` packed copies of each value of `A`),
    /// or the narrow paths for at most [`NR_NARROW`] columns.
    #[inline(always)]
    fn compute<const R: usize, const C: usize, const CH: usize, const D: usize>(self) {
        let Product {
            transposed_a,
            m,
            n,
            k,
            a,
            lda,
            b,
            ldb,
            c,
            ldc,
            buffers,
        } = self;
        match (buffers, transposed_a) {
            (Some((ap, bp)), t) => {
                blocked::<A, T, R, C, CH, D>(t, m, n, k, a, lda, b, ldb, c, ldc, ap, bp);
            }
            (None, false) => narrow_nn::<A, T, MR_NARROW>(m, n, k, a, lda, b, ldb, c, ldc),
            (None, true) => narrow_tn::<A, T, MR_NARROW>(m, n, k, a, lda, b, ldb, c, ldc),
        }
    }
}

impl<A: Widen<T>, T: Real> Kernel for Product<'_, A, T> {
    type Output = ();

    #[inline(always)]
    fn run(self, on: CpuPath) {
        T::product(on, self);
    }
}

/// `C += A B` (or `A^T B`) on the chosen [`CpuPath`]: the wide products get this thread's
/// packing buffers, the narrow ones need none.
#[allow(clippy::too_many_arguments)]
fn product<A: Widen<T>, T: Real>(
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
    if n <= NR_NARROW {
        let p = Product {
            transposed_a,
            m,
            n,
            k,
            a,
            lda,
            b,
            ldb,
            c,
            ldc,
            buffers: None,
        };
        cpu::run(p);
    } else {
        T::with_buffers(|ap, bp| {
            let p = Product {
                transposed_a,
                m,
                n,
                k,
                a,
                lda,
                b,
                ldb,
                c,
                ldc,
                buffers: Some((ap, bp)),
            };
            cpu::run(p);
        });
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
    product(false, m, n, k, a, lda, b, ldb, c, ldc);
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
    product(true, m, n, k, a, lda, b, ldb, c, ldc);
}

/// The `R x C` register block: `acc[r][c] += a[p][r] * b[p][c]` for `p` ascending, with
/// `ap` packed as `[k][R][D]` (`D` equal copies of each value) and `bp` as `[k][C]`. Fully
/// unrolled over `r` and `c` (constant bounds), so `acc` lives in registers and each row of
/// it is one vector operation per register across `c`.
#[inline(always)]
fn micro<T: Real, const R: usize, const C: usize, const D: usize>(
    ap: &[T],
    bp: &[T],
    acc: &mut [[T; C]; R],
) {
    let mut s = *acc;
    for (a, b) in ap.chunks_exact(R * D).zip(bp.chunks_exact(C)) {
        for r in 0..R {
            for c in 0..C {
                s[r][c] = s[r][c] + a[r * D + c % D] * b[c];
            }
        }
    }
    *acc = s;
}

/// Per-thread packing buffers (reused: packing writes every value it later reads, padding
/// included, so nothing stale is ever used).
pub trait PackBuffers: Sized + 'static {
    /// Runs `f` with this thread's two buffers.
    fn with_buffers<R>(f: impl FnOnce(&mut Vec<Self>, &mut Vec<Self>) -> R) -> R;
}

thread_local! {
    static PACK_F64: core::cell::RefCell<(Vec<f64>, Vec<f64>)> =
        const { core::cell::RefCell::new((Vec::new(), Vec::new())) };
    static PACK_F32: core::cell::RefCell<(Vec<f32>, Vec<f32>)> =
        const { core::cell::RefCell::new((Vec::new(), Vec::new())) };
}

impl PackBuffers for f64 {
    fn with_buffers<R>(f: impl FnOnce(&mut Vec<f64>, &mut Vec<f64>) -> R) -> R {
        PACK_F64.with(|cell| match cell.try_borrow_mut() {
            Ok(mut b) => {
                let (x, y) = &mut *b;
                f(x, y)
            }
            // Only reachable if a product ran inside a product; use fresh buffers then.
            Err(_) => f(&mut Vec::new(), &mut Vec::new()),
        })
    }
}

impl PackBuffers for f32 {
    fn with_buffers<R>(f: impl FnOnce(&mut Vec<f32>, &mut Vec<f32>) -> R) -> R {
        PACK_F32.with(|cell| match cell.try_borrow_mut() {
            Ok(mut b) => {
                let (x, y) = &mut *b;
                f(x, y)
            }
            Err(_) => f(&mut Vec::new(), &mut Vec::new()),
        })
    }
}

/// `v` with at least `len` values (contents unspecified: the caller overwrites them).
#[inline(always)]
fn sized<T: Real>(v: &mut Vec<T>, len: usize) -> &mut [T] {
    if v.len() < len {
        v.resize(len, T::ZERO);
    }
    &mut v[..len]
}

/// Both wide products: `A` packed into row blocks of `R` (`[block][p][r][D]`, widened, zero
/// padded), `B` packed one `C`-wide column panel at a time (`[p][c]`, zero padded), then
/// one [`micro`] call per block of outputs. Padding only ever feeds outputs that are not
/// stored, so every stored output sees exactly its own `k` products in order.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn blocked<
    A: Widen<T>,
    T: Real,
    const R: usize,
    const C: usize,
    const CH: usize,
    const D: usize,
>(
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
    ap: &mut Vec<T>,
    bp: &mut Vec<T>,
) {
    let mb = m.div_ceil(R);
    let rd = R * D;
    let ap = sized(ap, mb * k * rd);
    if transposed_a {
        // A is k x m: row p holds R consecutive values of each block.
        for p in 0..k {
            let row = &a[p * lda..p * lda + m];
            for ib in 0..mb {
                let dst = &mut ap[(ib * k + p) * rd..(ib * k + p + 1) * rd];
                let vals = &row[ib * R..m.min(ib * R + R)];
                for (r, d) in dst.chunks_exact_mut(D).enumerate() {
                    let v = vals.get(r).map_or(T::ZERO, |&v| v.widen());
                    d.fill(v);
                }
            }
        }
    } else {
        for ib in 0..mb {
            let block = &mut ap[ib * k * rd..(ib + 1) * k * rd];
            for r in 0..R {
                let i = ib * R + r;
                if i < m {
                    let row = &a[i * lda..i * lda + k];
                    for (dst, &v) in block.chunks_exact_mut(rd).zip(row) {
                        let v = v.widen();
                        for d in &mut dst[r * D..r * D + D] {
                            *d = v;
                        }
                    }
                } else {
                    for dst in block.chunks_exact_mut(rd) {
                        for d in &mut dst[r * D..r * D + D] {
                            *d = T::ZERO;
                        }
                    }
                }
            }
        }
    }
    let ap = &ap[..];
    let mut j0 = 0;
    while j0 < n {
        let w = C.min(n - j0);
        if w <= CH {
            panel::<T, R, CH, D>(j0, w, m, k, ap, bp, b, ldb, c, ldc);
        } else {
            panel::<T, R, C, D>(j0, w, m, k, ap, bp, b, ldb, c, ldc);
        }
        j0 += C;
    }
}

/// The outputs in columns `j0..j0 + w` (`w <= C`): packs that panel of `B`, then one
/// [`micro`] call per block of `R` rows.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn panel<T: Real, const R: usize, const C: usize, const D: usize>(
    j0: usize,
    w: usize,
    m: usize,
    k: usize,
    ap: &[T],
    bp: &mut Vec<T>,
    b: &[T],
    ldb: usize,
    c: &mut [T],
    ldc: usize,
) {
    let rd = R * D;
    let mb = m.div_ceil(R);
    let bp = sized(bp, k * C);
    for (p, dst) in bp.chunks_exact_mut(C).enumerate() {
        let row = &b[p * ldb + j0..p * ldb + j0 + w];
        if let (Ok(dst), Ok(row)) = (<&mut [T; C]>::try_from(&mut *dst), <&[T; C]>::try_from(row)) {
            *dst = *row;
        } else {
            dst.fill(T::ZERO);
            dst[..w].copy_from_slice(row);
        }
    }
    for ib in 0..mb {
        let rows = R.min(m - ib * R);
        let mut acc = [[T::ZERO; C]; R];
        let ap = &ap[ib * k * rd..(ib + 1) * k * rd];
        if w == C {
            // Whole panel: fixed-size moves (no length-dependent copies).
            for (r, acc_r) in acc.iter_mut().enumerate().take(rows) {
                let i = ib * R + r;
                if let Ok(src) = <&[T; C]>::try_from(&c[i * ldc + j0..i * ldc + j0 + C]) {
                    *acc_r = *src;
                }
            }
            micro::<T, R, C, D>(ap, bp, &mut acc);
            for (r, acc_r) in acc.iter().enumerate().take(rows) {
                let i = ib * R + r;
                if let Ok(dst) = <&mut [T; C]>::try_from(&mut c[i * ldc + j0..i * ldc + j0 + C]) {
                    *dst = *acc_r;
                }
            }
        } else {
            for (r, acc_r) in acc.iter_mut().enumerate().take(rows) {
                let i = ib * R + r;
                for (a, &v) in acc_r.iter_mut().zip(&c[i * ldc + j0..i * ldc + j0 + w]) {
                    *a = v;
                }
            }
            micro::<T, R, C, D>(ap, bp, &mut acc);
            for (r, acc_r) in acc.iter().enumerate().take(rows) {
                let i = ib * R + r;
                for (d, &v) in c[i * ldc + j0..i * ldc + j0 + w].iter_mut().zip(acc_r) {
                    *d = v;
                }
            }
        }
    }
}

/// `C += A B` for `n <= 2` columns (logits), without packing `A` (each of its values is used
/// once or twice, so packing would cost as much as the products): blocks of `R` rows, the
/// two columns of a row in one vector.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn narrow_nn<A: Widen<T>, T: Real, const R: usize>(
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
    debug_assert!(n <= NR_NARROW);
    if m == 0 || n == 0 || k == 0 {
        return;
    }
    let mut i0 = 0;
    while i0 < m {
        if i0 + R <= m {
            narrow_nn_block::<A, T, R>(i0, n, k, a, lda, b, ldb, c, ldc);
            i0 += R;
        } else {
            narrow_nn_block::<A, T, 1>(i0, n, k, a, lda, b, ldb, c, ldc);
            i0 += 1;
        }
    }
}

#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn narrow_nn_block<A: Widen<T>, T: Real, const R: usize>(
    i0: usize,
    n: usize,
    k: usize,
    a: &[A],
    lda: usize,
    b: &[T],
    ldb: usize,
    c: &mut [T],
    ldc: usize,
) {
    let rows: [&[A]; R] = core::array::from_fn(|r| &a[(i0 + r) * lda..(i0 + r) * lda + k]);
    let mut acc = [[T::ZERO; NR_NARROW]; R];
    for (r, acc_r) in acc.iter_mut().enumerate() {
        let i = i0 + r;
        acc_r[..n].copy_from_slice(&c[i * ldc..i * ldc + n]);
    }
    for p in 0..k {
        let brow = &b[p * ldb..p * ldb + n];
        let bp: [T; NR_NARROW] = core::array::from_fn(|j| brow.get(j).copied().unwrap_or(T::ZERO));
        for r in 0..R {
            let av = rows[r][p].widen();
            for j in 0..NR_NARROW {
                acc[r][j] = acc[r][j] + av * bp[j];
            }
        }
    }
    for (r, acc_r) in acc.iter().enumerate() {
        let i = i0 + r;
        c[i * ldc..i * ldc + n].copy_from_slice(&acc_r[..n]);
    }
}

/// `C += A^T B` for `n <= 2` columns (a gradient w.r.t. weights feeding the logits),
/// vectorised across `R` consecutive output rows (which are consecutive values of each row
/// of `A`), without packing.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn narrow_tn<A: Widen<T>, T: Real, const R: usize>(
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
    debug_assert!(n <= NR_NARROW);
    if m == 0 || n == 0 || k == 0 {
        return;
    }
    let mut i0 = 0;
    while i0 < m {
        if i0 + R <= m {
            narrow_tn_block::<A, T, R>(i0, n, k, a, lda, b, ldb, c, ldc);
            i0 += R;
        } else {
            narrow_tn_block::<A, T, 1>(i0, n, k, a, lda, b, ldb, c, ldc);
            i0 += 1;
        }
    }
}

#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn narrow_tn_block<A: Widen<T>, T: Real, const R: usize>(
    i0: usize,
    n: usize,
    k: usize,
    a: &[A],
    lda: usize,
    b: &[T],
    ldb: usize,
    c: &mut [T],
    ldc: usize,
) {
    // acc[j][r] = C[i0 + r][j]
    let mut acc = [[T::ZERO; R]; NR_NARROW];
    for r in 0..R {
        for (j, acc_j) in acc.iter_mut().enumerate().take(n) {
            acc_j[r] = c[(i0 + r) * ldc + j];
        }
    }
    for p in 0..k {
        let Ok(av) = <&[A; R]>::try_from(&a[p * lda + i0..p * lda + i0 + R]) else {
            continue;
        };
        let av = av.map(Widen::widen);
        let brow = &b[p * ldb..p * ldb + n];
        let bp: [T; NR_NARROW] = core::array::from_fn(|j| brow.get(j).copied().unwrap_or(T::ZERO));
        for (acc_j, &bj) in acc.iter_mut().zip(&bp) {
            for r in 0..R {
                acc_j[r] = acc_j[r] + av[r] * bj;
            }
        }
    }
    for r in 0..R {
        for (j, acc_j) in acc.iter().enumerate().take(n) {
            c[(i0 + r) * ldc + j] = acc_j[r];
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

/// The core's activation applied to every value of `v` on the [`cpu::chosen`] path: each
/// value goes through the same per-value function as [`Activation::apply`]'s (no value
/// depends on another), so every path gives its bits; AVX2 takes eight values a step
/// instead of four. Spelled out here rather than calling `apply`, which is only
/// `#[inline]` and so may stay a portable call inside the AVX2 entry.
pub fn activate(activation: Activation, v: &mut [f32]) {
    cpu::run(Activate(activation, v));
}

struct Activate<'a>(Activation, &'a mut [f32]);

impl Kernel for Activate<'_> {
    type Output = ();

    #[inline(always)]
    fn run(self, _on: CpuPath) {
        let v = self.1;
        match self.0 {
            Activation::Identity => {}
            Activation::Tanh => v.iter_mut().for_each(|x| *x = math::tanh(*x)),
            Activation::Relu => v.iter_mut().for_each(|x| *x = math::relu(*x)),
            Activation::Sigmoid => v.iter_mut().for_each(|x| *x = math::sigmoid(*x)),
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

    fn bits<T: Real + Into<f64>>(v: &[T]) -> Vec<u64> {
        v.iter().map(|&x| x.into().to_bits()).collect()
    }

    /// One product on `path`: `C += A B` (or `A^T B`) onto `c0`, with leading dimensions
    /// larger than the shapes (blocks of larger matrices).
    #[allow(clippy::too_many_arguments)]
    fn on_path<A: Widen<T>, T: Real>(
        path: CpuPath,
        tn: bool,
        (m, n, k): (usize, usize, usize),
        a: &[A],
        lda: usize,
        b: &[T],
        ldb: usize,
        c0: &[T],
        ldc: usize,
    ) -> Vec<T> {
        let mut c = c0.to_vec();
        cpu::with_path(path, || {
            if tn {
                gemm_tn(m, n, k, a, lda, b, ldb, &mut c, ldc);
            } else {
                gemm_nn(m, n, k, a, lda, b, ldb, &mut c, ldc);
            }
        });
        c
    }

    /// Random shapes (odd sizes, every remainder of the register blocks, the narrow paths),
    /// random values over a wide range, in all three type pairings: every path gives the
    /// naive loop's bits.
    #[test]
    fn every_cpu_path_gives_the_naive_loops_bits_on_random_shapes() {
        use crate::rng::{Purpose, Streams};
        if !CpuPath::Avx2.available() {
            println!("note: this CPU lacks AVX2; only the portable path is compared");
        }
        let mut r = Streams::new(20).get(Purpose::Other, 2, 0);
        let mut wide = |len: usize| -> Vec<f64> {
            (0..len)
                .map(|_| r.normal() * libm::exp2(r.uniform_range(-20.0, 20.0)))
                .collect()
        };
        for case in 0..300u64 {
            let mut dims = Streams::new(20).get(Purpose::Other, 3, case);
            let m = 1 + dims.below(if case % 3 == 0 { 70 } else { 13 }) as usize;
            let n = 1 + dims.below(if case % 4 == 0 { 70 } else { 21 }) as usize;
            let k = 1 + dims.below(40) as usize;
            let tn = case % 2 == 1;
            let (lda, ldb, ldc) = (if tn { m } else { k } + (case % 3) as usize, n + 1, n + 2);
            let a64 = wide(if tn { k * lda } else { m * lda });
            let b64 = wide(k * ldb);
            let c64 = wide(m * ldc);
            let a32: Vec<f32> = a64.iter().map(|&v| v as f32).collect();
            let b32: Vec<f32> = b64.iter().map(|&v| v as f32).collect();
            let c32: Vec<f32> = c64.iter().map(|&v| v as f32).collect();
            let shape = (m, n, k);
            let mut want64 = c64.clone();
            naive(tn, m, n, k, &a64, lda, &b64, ldb, &mut want64, ldc);
            let mut want_mixed = c64.clone();
            naive(tn, m, n, k, &a32, lda, &b64, ldb, &mut want_mixed, ldc);
            let mut want32 = c32.clone();
            naive(tn, m, n, k, &a32, lda, &b32, ldb, &mut want32, ldc);
            for path in CpuPath::ALL.into_iter().filter(|p| p.available()) {
                let what = format!("{} {m}x{n}x{k} tn={tn}", path.name());
                let got = on_path(path, tn, shape, &a64, lda, &b64, ldb, &c64, ldc);
                assert_eq!(bits(&got), bits(&want64), "f64 {what}");
                let got = on_path(path, tn, shape, &a32, lda, &b64, ldb, &c64, ldc);
                assert_eq!(bits(&got), bits(&want_mixed), "f32 x f64 {what}");
                let got = on_path(path, tn, shape, &a32, lda, &b32, ldb, &c32, ldc);
                assert_eq!(bits(&got), bits(&want32), "f32 {what}");
            }
        }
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
            (19, 1, 9),
            (17, 2, 30),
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
