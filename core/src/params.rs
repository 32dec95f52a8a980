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
}

/// Outputs kept in registers per pass of [`Params::gemv`] (4 SSE or 2 AVX registers).
const BLOCK: usize = 16;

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
        let rows = x.len();
        let Some(w) = self.get(offset..offset.saturating_add(rows.saturating_mul(n))) else {
            return;
        };
        let mut j0 = 0;
        for block in acc.chunks_mut(BLOCK) {
            if let Ok(block) = <&mut [f32; BLOCK]>::try_from(&mut *block) {
                let mut a = *block;
                for (row, &xi) in w.chunks_exact(n).zip(x) {
                    if let Some(wr) = row.get(j0..j0 + BLOCK) {
                        for (ak, &wk) in a.iter_mut().zip(wr) {
                            *ak += xi * wk;
                        }
                    }
                }
                *block = a;
            } else {
                for (row, &xi) in w.chunks_exact(n).zip(x) {
                    if let Some(wr) = row.get(j0..j0 + block.len()) {
                        for (ak, &wk) in block.iter_mut().zip(wr) {
                            *ak += xi * wk;
                        }
                    }
                }
            }
            j0 += BLOCK;
        }
    }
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
            Some(w) => {
                for (o, c) in out.iter_mut().zip(w.chunks_exact(4)) {
                    *o = le(c);
                }
            }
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
