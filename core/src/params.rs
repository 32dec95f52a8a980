//! Where a network's weights come from.
//!
//! The trainer keeps weights in a `Vec<f32>`; firmware keeps them in flash as the
//! little-endian bytes of a model file. Both implement [`Params`], and the layers only ever
//! ask for the two operations below, so both give the same bits: the arithmetic is the
//! same `acc[j] = acc[j] + x * w[j]`, in the same order, whatever the source.

/// A flat, read-only array of `f32` parameters.
///
/// Offsets are in values (not bytes). Out-of-range requests do nothing (`axpy`) or yield
/// zeros (`copy_to`); the networks check [`Params::len`] against their shape before any
/// evaluation, so this never happens in practice and no input can make the core panic.
pub trait Params {
    /// Number of `f32` values.
    fn len(&self) -> usize;

    /// `true` when there are no values.
    fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Value `i` (0.0 out of range).
    fn get(&self, i: usize) -> f32;

    /// `out[j] = w[offset + j]` for every `j` of `out`.
    fn copy_to(&self, offset: usize, out: &mut [f32]);

    /// `acc[j] = acc[j] + x * w[offset + j]` for every `j` of `acc`.
    fn axpy(&self, offset: usize, x: f32, acc: &mut [f32]);

    /// A matrix-vector product added to `acc`: for every `j`,
    /// `acc[j] = (...((acc[j] + x[0] W[0][j]) + x[1] W[1][j]) + ...) + x[m-1] W[m-1][j]`,
    /// where row `i` of `W` (`acc.len()` values) starts at `offset + i * acc.len()`.
    ///
    /// Bit-identical to one [`Params::axpy`] per row in order (the default does exactly
    /// that); faster implementations keep a block of `acc` in registers across all rows.
    fn gemv(&self, offset: usize, x: &[f32], acc: &mut [f32]) {
        let n = acc.len();
        for (i, &xi) in x.iter().enumerate() {
            self.axpy(offset + i * n, xi, acc);
        }
    }

    /// A dense layer: `out[j] = (...((b[j] + x[0] W[0][j]) + x[1] W[1][j]) + ...)` with the
    /// biases `b` (`out.len()` values) at `bias` and `W` as in [`Params::gemv`].
    ///
    /// Bit-identical to [`Params::copy_to`] of the biases then [`Params::gemv`] (the
    /// default does exactly that); faster implementations start their registers from the
    /// biases instead of storing and reloading them.
    fn gemv_bias(&self, offset: usize, bias: usize, x: &[f32], out: &mut [f32]) {
        self.copy_to(bias, out);
        self.gemv(offset, x, out);
    }
}

impl Params for [f32] {
    #[inline]
    fn len(&self) -> usize {
        <[f32]>::len(self)
    }

    #[inline]
    fn get(&self, i: usize) -> f32 {
        <[f32]>::get(self, i).copied().unwrap_or(0.0)
    }

    #[inline]
    fn copy_to(&self, offset: usize, out: &mut [f32]) {
        match self.get(offset..offset.saturating_add(out.len())) {
            Some(w) => out.copy_from_slice(w),
            None => out.fill(0.0),
        }
    }

    #[inline]
    fn axpy(&self, offset: usize, x: f32, acc: &mut [f32]) {
        if let Some(w) = self.get(offset..offset.saturating_add(acc.len())) {
            for (a, &w) in acc.iter_mut().zip(w) {
                *a += x * w;
            }
        }
    }

    fn gemv(&self, offset: usize, x: &[f32], acc: &mut [f32]) {
        let n = acc.len();
        let Some(w) = self.get(offset..offset.saturating_add(x.len().saturating_mul(n))) else {
            return;
        };
        blocked_gemv(w, x, None, acc);
    }

    fn gemv_bias(&self, offset: usize, bias: usize, x: &[f32], out: &mut [f32]) {
        let n = out.len();
        let w = self.get(offset..offset.saturating_add(x.len().saturating_mul(n)));
        match (w, self.get(bias..bias.saturating_add(n))) {
            (Some(w), Some(b)) => blocked_gemv(w, x, Some(b), out),
            // Out of range: exactly what the two separate calls do.
            _ => {
                self.copy_to(bias, out);
                self.gemv(offset, x, out);
            }
        }
    }
}

// ---------------------------------------------------------------------------------------
// The blocked matrix-vector product behind both sources' `gemv`.
//
// Every output keeps its own sum in the documented order (`acc[j]`, then row 0, row 1, ...):
// the kernels only choose which outputs are computed together. Wide outputs run in passes
// of `W` consecutive outputs (`W` a multiple of 4, so each pass is `W / 4` SSE / NEON
// registers of independent sums, kept across all rows); `W` is chosen per layer so that a
// pass has enough independent sums to hide the add latency without wasting lanes. When `W`
// does not divide the output count, the last pass is moved left to end at the last output
// (it overlaps the previous pass) and stores only the outputs no earlier pass computed;
// the overlapped lanes are thrown away. Fewer than 8 outputs (the logits, the
// convolutions' 5 filters) use one pass of scalar sums, one per output.

#[cfg(gairl_size_kernel)]
mod size_kernel;
#[cfg(gairl_size_kernel)]
use size_kernel::blocked_gemv;

#[cfg(not(gairl_size_kernel))]
/// Where the kernels read weights from: a matrix of `x.len()` rows of `n` values.
trait Source: Copy {
    /// One row of the matrix.
    type Row: Copy;
    /// The rows, in order (`n > 0`).
    fn rows(self, n: usize) -> impl Iterator<Item = Self::Row>;
    /// Values `j0..j0 + W` of a row (`None` out of range, which the callers rule out).
    fn block<const W: usize>(row: Self::Row, j0: usize) -> Option<[f32; W]>;
    /// Values `j0..j0 + 4` of a row, read without a closure per value (opt-level "z"
    /// calls `core::array::from_fn`'s closure out of line).
    #[cfg(feature = "narrow-kernel")]
    fn quad(row: Self::Row, j0: usize) -> Option<[f32; 4]>;
}

/// A value as a slice source stores it: an `f32`, or (aligned weights read straight from a
/// model file) the bits of a little-endian `f32` in a `u32` word.
trait Value: Copy {
    /// The `f32` it holds.
    fn value(self) -> f32;
}

impl Value for f32 {
    #[inline(always)]
    fn value(self) -> f32 {
        self
    }
}

impl Value for u32 {
    /// `from_le` is the identity on little-endian targets and a byte swap on big-endian ones.
    #[inline(always)]
    fn value(self) -> f32 {
        f32::from_bits(u32::from_le(self))
    }
}

#[cfg(not(gairl_size_kernel))]
impl<'a, V: Value> Source for &'a [V] {
    type Row = &'a [V];

    #[inline(always)]
    fn rows(self, n: usize) -> impl Iterator<Item = &'a [V]> {
        self.chunks_exact(n)
    }

    #[inline(always)]
    fn block<const W: usize>(row: &'a [V], j0: usize) -> Option<[f32; W]> {
        let b = row.get(j0..j0.checked_add(W)?)?;
        // An index loop, not `array::map`: opt-level "z" keeps `map` out of line.
        let mut out = [0.0; W];
        let mut j = 0;
        while let (Some(o), Some(v)) = (out.get_mut(j), b.get(j)) {
            *o = v.value();
            j += 1;
        }
        Some(out)
    }

    #[cfg(feature = "narrow-kernel")]
    #[inline(always)]
    fn quad(row: &'a [V], j0: usize) -> Option<[f32; 4]> {
        match row.get(j0..j0.checked_add(4)?)? {
            &[a, b, c, d] => Some([a.value(), b.value(), c.value(), d.value()]),
            _ => None,
        }
    }
}

#[cfg(not(gairl_size_kernel))]
/// Little-endian bytes, four per value.
#[derive(Clone, Copy)]
struct LeSource<'a>(&'a [u8]);

#[cfg(not(gairl_size_kernel))]
impl<'a> Source for LeSource<'a> {
    type Row = &'a [u8];

    #[inline(always)]
    fn rows(self, n: usize) -> impl Iterator<Item = &'a [u8]> {
        self.0.chunks_exact(4 * n)
    }

    #[inline(always)]
    fn block<const W: usize>(row: &'a [u8], j0: usize) -> Option<[f32; W]> {
        let b = row.get(4 * j0..4 * j0.checked_add(W)?)?;
        Some(core::array::from_fn(|j| le(&b[4 * j..4 * j + 4])))
    }

    #[cfg(feature = "narrow-kernel")]
    #[inline(always)]
    fn quad(row: &'a [u8], j0: usize) -> Option<[f32; 4]> {
        let b = row.get(4 * j0..4 * j0.checked_add(4)?)?;
        Some(quad_le(b.try_into().ok()?))
    }
}

/// Four little-endian `f32`.
#[cfg(all(feature = "narrow-kernel", not(gairl_size_kernel)))]
#[inline(always)]
fn quad_le(q: &[u8; 16]) -> [f32; 4] {
    let &[
        a0,
        a1,
        a2,
        a3,
        b0,
        b1,
        b2,
        b3,
        c0,
        c1,
        c2,
        c3,
        d0,
        d1,
        d2,
        d3,
    ] = q;
    [
        f32::from_le_bytes([a0, a1, a2, a3]),
        f32::from_le_bytes([b0, b1, b2, b3]),
        f32::from_le_bytes([c0, c1, c2, c3]),
        f32::from_le_bytes([d0, d1, d2, d3]),
    ]
}

/// `acc = init + x W` for the matrix `w` of `x.len()` rows and `acc.len()` columns (`w`
/// holds exactly that many values), where `init` is a row of `acc.len()` values (the
/// biases) or, for `None`, the old `acc`.
#[cfg(not(feature = "narrow-kernel"))]
#[inline]
fn blocked_gemv<S: Source>(w: S, x: &[f32], init: Option<S::Row>, acc: &mut [f32]) {
    let n = acc.len();
    if n == 0 {
        return;
    }
    match n {
        1 => small::<S, 1>(w, x, init, acc),
        2 => small::<S, 2>(w, x, init, acc),
        3 => small::<S, 3>(w, x, init, acc),
        4 => small::<S, 4>(w, x, init, acc),
        5 => small::<S, 5>(w, x, init, acc),
        6 => small::<S, 6>(w, x, init, acc),
        7 => small::<S, 7>(w, x, init, acc),
        _ => match pass_groups(n) {
            2 => passes::<S, 8>(w, x, init, acc),
            3 => passes::<S, 12>(w, x, init, acc),
            4 => passes::<S, 16>(w, x, init, acc),
            5 => passes::<S, 20>(w, x, init, acc),
            6 => passes::<S, 24>(w, x, init, acc),
            7 => passes::<S, 28>(w, x, init, acc),
            _ => passes::<S, 32>(w, x, init, acc),
        },
    }
}

/// The kernel for cores without vector registers (feature `narrow-kernel`: Cortex-M,
/// RISC-V) at opt-level 3: passes of 16 outputs held in sixteen scalars, then at most one
/// pass each of 8, 4, 2 and 1. A Cortex-M4F has 32 single-precision registers: sixteen
/// sums, the row's input and the loaded weights fit without spilling, and each input is
/// loaded once per 16 products (measured per width in `docs/embedded.md`). The desktop
/// kernel's 8-32 sums in vector registers would spill here.
#[cfg(all(feature = "narrow-kernel", not(gairl_size_kernel)))]
#[inline(never)]
fn blocked_gemv<S: Source>(w: S, x: &[f32], init: Option<S::Row>, acc: &mut [f32]) {
    let n = acc.len();
    let mut j0 = 0;
    while j0 + 16 <= n {
        pass::<S, 16>(w, x, init, j0, j0, acc);
        j0 += 16;
    }
    if j0 + 8 <= n {
        pass::<S, 8>(w, x, init, j0, j0, acc);
        j0 += 8;
    }
    if j0 + 4 <= n {
        quad_pass(w, x, init, j0, acc);
        j0 += 4;
    }
    if j0 + 2 <= n {
        pass::<S, 2>(w, x, init, j0, j0, acc);
        j0 += 2;
    }
    if j0 < n {
        pass::<S, 1>(w, x, init, j0, j0, acc);
    }
}

/// Outputs `j0..j0 + 4` over all rows, in four scalar sums.
#[cfg(all(feature = "narrow-kernel", not(gairl_size_kernel)))]
#[inline(always)]
fn quad_pass<S: Source>(w: S, x: &[f32], init: Option<S::Row>, j0: usize, acc: &mut [f32]) {
    let n = acc.len();
    let Some(Ok(dst)) = acc.get_mut(j0..j0 + 4).map(<&mut [f32; 4]>::try_from) else {
        return;
    };
    let Some(a) = init.map_or(Some(*dst), |b| S::quad(b, j0)) else {
        return;
    };
    let [mut a0, mut a1, mut a2, mut a3] = a;
    for (row, &xi) in w.rows(n).zip(x) {
        if let Some([w0, w1, w2, w3]) = S::quad(row, j0) {
            a0 += xi * w0;
            a1 += xi * w1;
            a2 += xi * w2;
            a3 += xi * w3;
        }
    }
    *dst = [a0, a1, a2, a3];
}

#[cfg(not(feature = "narrow-kernel"))]
/// Vectors of 4 outputs per pass for `n >= 8` outputs: the fewest lanes overall (passes
/// times vectors, each pass counted as at least 5 vectors, about what it takes to hide the
/// add latency), the widest on ties. 100 outputs: 5 passes of 20; 128: 4 of 32.
const fn pass_groups(n: usize) -> usize {
    let groups = n.div_ceil(4);
    let mut best = 2;
    let mut best_cost = usize::MAX;
    let mut g = 2;
    while g <= 8 && 4 * g <= n {
        let per_pass = if g < 5 { 5 } else { g };
        let cost = groups.div_ceil(g) * per_pass;
        if cost <= best_cost {
            best = g;
            best_cost = cost;
        }
        g += 1;
    }
    best
}

/// All outputs in passes of `W` (`8 <= W <= acc.len()`).
#[cfg(not(feature = "narrow-kernel"))]
#[inline(always)]
fn passes<S: Source, const W: usize>(w: S, x: &[f32], init: Option<S::Row>, acc: &mut [f32]) {
    let n = acc.len();
    if W > n {
        return;
    }
    let mut done = 0;
    while done < n {
        // The last pass ends at n, overlapping the previous one if W does not divide n.
        let j0 = if done + W <= n { done } else { n - W };
        pass::<S, W>(w, x, init, j0, done, acc);
        done = j0 + W;
    }
}

#[cfg(not(gairl_size_kernel))]
/// Outputs `j0..j0 + W` over all rows; stores those from `store_from` on.
#[inline(always)]
fn pass<S: Source, const W: usize>(
    w: S,
    x: &[f32],
    init: Option<S::Row>,
    j0: usize,
    store_from: usize,
    acc: &mut [f32],
) {
    let n = acc.len();
    let start = match init {
        Some(b) => S::block::<W>(b, j0),
        None => acc
            .get(j0..j0 + W)
            .and_then(|v| <[f32; W]>::try_from(v).ok()),
    };
    let Some(mut a) = start else {
        return;
    };
    for (row, &xi) in w.rows(n).zip(x) {
        if let Some(r) = S::block::<W>(row, j0) {
            for j in 0..W {
                a[j] += xi * r[j];
            }
        }
    }
    if store_from == j0 {
        if let Some(Ok(dst)) = acc.get_mut(j0..j0 + W).map(<&mut [f32; W]>::try_from) {
            *dst = a;
        }
    } else if let (Some(dst), Some(src)) = (
        acc.get_mut(store_from..j0 + W),
        a.get(store_from.saturating_sub(j0)..),
    ) {
        dst.copy_from_slice(src);
    }
}

/// `N < 8` outputs: one scalar sum each, all in one pass over the rows.
#[cfg(not(feature = "narrow-kernel"))]
#[inline(always)]
fn small<S: Source, const N: usize>(w: S, x: &[f32], init: Option<S::Row>, acc: &mut [f32]) {
    let Ok(a) = <&mut [f32; N]>::try_from(&mut *acc) else {
        return;
    };
    let Some(mut s) = init.map_or(Some(*a), |b| S::block::<N>(b, 0)) else {
        return;
    };
    for (row, &xi) in w.rows(N).zip(x) {
        if let Some(r) = S::block::<N>(row, 0) {
            for j in 0..N {
                s[j] += xi * r[j];
            }
        }
    }
    *a = s;
}

/// Parameters stored as consecutive little-endian `f32` bytes (how postcard writes `f32`),
/// read in place: firmware evaluates a model straight from flash without a RAM copy.
#[derive(Debug, Clone, Copy)]
pub struct LeBytes<'a>(&'a [u8]);

impl<'a> LeBytes<'a> {
    /// Wraps bytes whose length must be a multiple of 4.
    pub fn new(bytes: &'a [u8]) -> Option<Self> {
        if bytes.len() % 4 == 0 {
            Some(LeBytes(bytes))
        } else {
            None
        }
    }

    /// The wrapped bytes.
    pub fn bytes(&self) -> &'a [u8] {
        self.0
    }

    fn range(&self, offset: usize, n: usize) -> Option<&'a [u8]> {
        let start = offset.checked_mul(4)?;
        let end = start.checked_add(n.checked_mul(4)?)?;
        self.0.get(start..end)
    }
}

#[inline(always)]
fn le(chunk: &[u8]) -> f32 {
    match chunk {
        [a, b, c, d] => f32::from_le_bytes([*a, *b, *c, *d]),
        _ => 0.0,
    }
}

impl Params for LeBytes<'_> {
    fn len(&self) -> usize {
        self.0.len() / 4
    }

    fn get(&self, i: usize) -> f32 {
        self.range(i, 1).map(le).unwrap_or(0.0)
    }

    fn copy_to(&self, offset: usize, out: &mut [f32]) {
        match self.range(offset, out.len()) {
            Some(w) => le_into(w, out),
            None => out.fill(0.0),
        }
    }

    fn axpy(&self, offset: usize, x: f32, acc: &mut [f32]) {
        if let Some(w) = self.range(offset, acc.len()) {
            for (a, c) in acc.iter_mut().zip(w.chunks_exact(4)) {
                *a += x * le(c);
            }
        }
    }

    fn gemv(&self, offset: usize, x: &[f32], acc: &mut [f32]) {
        let Some(rows_n) = x.len().checked_mul(acc.len()) else {
            return;
        };
        let Some(w) = self.range(offset, rows_n) else {
            return;
        };
        #[cfg(feature = "narrow-kernel")]
        if let Some(w) = words(w) {
            return blocked_gemv(w, x, None, acc);
        }
        #[cfg(not(gairl_size_kernel))]
        blocked_gemv(LeSource(w), x, None, acc);
        #[cfg(gairl_size_kernel)]
        rowwise(w, x, acc);
    }

    fn gemv_bias(&self, offset: usize, bias: usize, x: &[f32], out: &mut [f32]) {
        let n = out.len();
        let w = x
            .len()
            .checked_mul(n)
            .and_then(|rows_n| self.range(offset, rows_n));
        match (w, self.range(bias, n)) {
            (Some(w), Some(b)) => {
                #[cfg(feature = "narrow-kernel")]
                if let (Some(w), Some(b)) = (words(w), words(b)) {
                    return blocked_gemv(w, x, Some(b), out);
                }
                #[cfg(not(gairl_size_kernel))]
                blocked_gemv(LeSource(w), x, Some(b), out);
                #[cfg(gairl_size_kernel)]
                {
                    le_into(b, out);
                    rowwise(w, x, out);
                }
            }
            _ => {
                self.copy_to(bias, out);
                self.gemv(offset, x, out);
            }
        }
    }
}

/// `out[j] = w[j]` from little-endian bytes (`4 * out.len()` of them): a loop that steps a
/// slice, which opt-level "z" keeps small (no iterator adaptors).
#[inline(always)]
fn le_into(w: &[u8], out: &mut [f32]) {
    let mut rest = w;
    for o in out {
        let Some((c, r)) = rest.split_first_chunk::<4>() else {
            return;
        };
        *o = f32::from_le_bytes(*c);
        rest = r;
    }
}

/// The size kernel's product for weights that are not word-aligned: row after row,
/// `acc[j] += x[i] W[i][j]`, every output's sum in row order as in the kernels, with the
/// least code (the size kernel itself reads aligned words only).
#[cfg(gairl_size_kernel)]
#[inline(never)]
fn rowwise(w: &[u8], x: &[f32], acc: &mut [f32]) {
    let mut rest = w;
    for &xi in x {
        for a in acc.iter_mut() {
            let Some((c, r)) = rest.split_first_chunk::<4>() else {
                return;
            };
            *a += xi * f32::from_le_bytes(*c);
            rest = r;
        }
    }
}

/// The bytes as words when they start at a 4-byte boundary (and their length is a multiple
/// of 4): then the narrow kernel reads each weight with one word load straight into a float
/// register (`vldr` on a Cortex-M4F) instead of an integer load and a move, about a third
/// of the instructions per product. A file embedded at the right address has its weights
/// aligned (`FORMAT.md` section 10); at any other address the byte kernel gives the same
/// bits.
#[cfg(feature = "narrow-kernel")]
#[inline(always)]
fn words(bytes: &[u8]) -> Option<&[u32]> {
    <[u32] as zerocopy::FromBytes>::ref_from_bytes(bytes).ok()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn byte_and_slice_sources_agree_bit_for_bit() {
        let w: [f32; 12] = [
            0.1, -2.5, 3.25, 1e-3, -7.0, 0.3, 1.7, -0.9, 2.2, 1e-20, -1e20, 0.5,
        ];
        let mut bytes = [0u8; 48];
        for (c, v) in bytes.chunks_exact_mut(4).zip(w) {
            c.copy_from_slice(&v.to_le_bytes());
        }
        let b = LeBytes::new(&bytes).unwrap();
        assert_eq!(Params::len(&b), 12);
        let (mut a1, mut a2) = ([0.25f32; 3], [0.25f32; 3]);
        w[..].gemv(0, &[1.5, -0.5, 2.0, 0.1], &mut a1);
        b.gemv(0, &[1.5, -0.5, 2.0, 0.1], &mut a2);
        assert_eq!(a1.map(f32::to_bits), a2.map(f32::to_bits));
        // gemv equals one axpy per row, in order.
        let mut a3 = [0.25f32; 3];
        for (r, x) in [1.5, -0.5, 2.0, 0.1].into_iter().enumerate() {
            w[..].axpy(r * 3, x, &mut a3);
        }
        assert_eq!(a1.map(f32::to_bits), a3.map(f32::to_bits));
    }

    #[test]
    fn blocked_gemv_equals_rowwise_axpy() {
        // 37 outputs: two full blocks of 16 and a remainder of 5.
        let (rows, n) = (7, 37);
        let w: [f32; 259] = core::array::from_fn(|i| libm::sinf(i as f32 * 1.3) * 3.0);
        let x: [f32; 7] = core::array::from_fn(|i| libm::cosf(i as f32) * 1e3);
        let mut fast: [f32; 37] = core::array::from_fn(|j| j as f32 * 0.1);
        let mut slow = fast;
        w[..].gemv(0, &x, &mut fast);
        for (i, &xi) in x.iter().enumerate() {
            w[..].axpy(i * n, xi, &mut slow);
        }
        assert_eq!(fast.map(f32::to_bits), slow.map(f32::to_bits));
        assert_eq!(rows * n, w.len());
    }

    #[test]
    fn gemv_bias_equals_copy_then_gemv() {
        let w: [f32; 128] = core::array::from_fn(|i| libm::sinf(i as f32 * 0.77) * 5.0);
        let mut bytes = [0u8; 512];
        for (c, v) in bytes.chunks_exact_mut(4).zip(w) {
            c.copy_from_slice(&v.to_le_bytes());
        }
        let le = LeBytes::new(&bytes).unwrap();
        let x: [f32; 7] = core::array::from_fn(|i| libm::cosf(i as f32 * 1.9) * 30.0);
        // 1..=12 outputs from offset 2, biases after the matrix; and biases out of range.
        for n in 1..=12 {
            for bias in [2 + 7 * n, 200] {
                let mut want = [1.0f32; 12];
                w[..].copy_to(bias, &mut want[..n]);
                w[..].gemv(2, &x, &mut want[..n]);
                let (mut a, mut b) = ([1.0f32; 12], [1.0f32; 12]);
                w[..].gemv_bias(2, bias, &x, &mut a[..n]);
                le.gemv_bias(2, bias, &x, &mut b[..n]);
                assert_eq!(a.map(f32::to_bits), want.map(f32::to_bits), "{n}");
                assert_eq!(b.map(f32::to_bits), a.map(f32::to_bits), "{n}");
            }
        }
    }

    #[test]
    fn aligned_and_unaligned_bytes_agree_with_the_slice_bit_for_bit() {
        // The same weights at the four byte offsets of a buffer: one of them is word-aligned
        // (the narrow kernel's aligned-word path), three are not (its byte path). Output
        // counts on both sides of every pass width (16, 8, 4, 2, 1).
        let w: [f32; 1200] = core::array::from_fn(|i| {
            libm::sinf(i as f32 * 0.61) * libm::expf(2.0 * libm::cosf(i as f32 * 1.7))
        });
        let x: [f32; 23] = core::array::from_fn(|i| libm::cosf(i as f32 * 2.3) * 40.0);
        let mut buf = [0u8; 4 * 1200 + 3];
        let mut aligned_seen = false;
        for shift in 0..4 {
            for (c, v) in buf[shift..].chunks_exact_mut(4).zip(w) {
                c.copy_from_slice(&v.to_le_bytes());
            }
            let bytes = &buf[shift..shift + 4 * 1200];
            aligned_seen |= bytes.as_ptr() as usize % 4 == 0;
            let le = LeBytes::new(bytes).unwrap();
            for n in [
                1, 2, 3, 4, 5, 7, 8, 9, 12, 15, 16, 17, 24, 31, 32, 33, 40, 47,
            ] {
                let bias = 3 + 23 * n;
                let (mut a, mut b) = ([0.5f32; 47], [0.5f32; 47]);
                w[..].gemv_bias(3, bias, &x, &mut a[..n]);
                le.gemv_bias(3, bias, &x, &mut b[..n]);
                assert_eq!(a.map(f32::to_bits), b.map(f32::to_bits), "{shift} {n}");
                w[..].gemv(3, &x, &mut a[..n]);
                le.gemv(3, &x, &mut b[..n]);
                assert_eq!(a.map(f32::to_bits), b.map(f32::to_bits), "{shift} {n} gemv");
            }
        }
        assert!(aligned_seen);
    }

    #[test]
    fn out_of_range_is_harmless() {
        let w = [1.0f32, 2.0];
        let mut acc = [5.0f32; 3];
        w[..].axpy(0, 1.0, &mut acc);
        assert_eq!(acc, [5.0; 3]);
        let mut out = [9.0f32; 2];
        w[..].copy_to(1, &mut out);
        assert_eq!(out, [0.0; 2]);
        assert_eq!(Params::get(&w[..], 7), 0.0);
        assert!(LeBytes::new(&[0u8; 3]).is_none());
    }
}
