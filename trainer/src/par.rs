//! Parallel work with results that do not depend on the thread count.
//!
//! Work is cut into chunks of a fixed size (never "one chunk per thread"), each chunk is
//! computed on whatever thread rayon picks, and results are combined in chunk order. So a
//! run on 1 thread and on 16 threads adds the same numbers in the same order.

use rayon::prelude::*;

/// Samples per chunk for gradient sums. Fixed: changing it changes the bits of every sum.
pub const CHUNK: usize = 256;

/// Maps every index in `0..n` in parallel, returning results in index order.
pub fn map_indexed<T: Send, F: Fn(usize) -> T + Sync + Send>(n: usize, f: F) -> Vec<T> {
    (0..n).into_par_iter().map(f).collect()
}

/// Sums `f(range)` over consecutive chunks of `0..n` of [`CHUNK`] items. Each call returns
/// a vector of length `len` (e.g. a gradient); the chunk results are added element-wise
/// in chunk order. Returns zeros for `n == 0`.
pub fn chunked_sum<F>(n: usize, len: usize, f: F) -> Vec<f64>
where
    F: Fn(core::ops::Range<usize>) -> Vec<f64> + Sync + Send,
{
    let chunks = n.div_ceil(CHUNK);
    let parts: Vec<Vec<f64>> = (0..chunks)
        .into_par_iter()
        .map(|c| f(c * CHUNK..((c + 1) * CHUNK).min(n)))
        .collect();
    let mut total = vec![0.0; len];
    for part in parts {
        for (t, p) in total.iter_mut().zip(part) {
            *t += p;
        }
    }
    total
}

/// Runs `a` and `b`, side by side when a thread is free, and returns both results. Each
/// computes what it would alone (neither sees the other's data), so the results do not
/// depend on the thread count.
pub fn join<A: Send, B: Send>(
    a: impl FnOnce() -> A + Send,
    b: impl FnOnce() -> B + Send,
) -> (A, B) {
    rayon::join(a, b)
}

/// Runs `f` on a pool of exactly `threads` threads (0 = rayon's default).
pub fn with_threads<T: Send>(threads: usize, f: impl FnOnce() -> T + Send) -> T {
    match rayon::ThreadPoolBuilder::new().num_threads(threads).build() {
        Ok(pool) => pool.install(f),
        Err(_) => f(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sums_are_identical_for_any_thread_count() {
        let n = 3000;
        let f = |r: core::ops::Range<usize>| {
            let mut v = vec![0.0f64; 2];
            for i in r {
                v[0] += 1.0 / (i as f64 + 1.0);
                v[1] += (i as f64).sqrt() * 1e-3;
            }
            v
        };
        let one = with_threads(1, || chunked_sum(n, 2, f));
        let two = with_threads(2, || chunked_sum(n, 2, f));
        let four = with_threads(4, || chunked_sum(n, 2, f));
        assert_eq!(
            one.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
            two.iter().map(|x| x.to_bits()).collect::<Vec<_>>()
        );
        assert_eq!(one, four);
        assert_eq!(chunked_sum(0, 3, f), vec![0.0; 3]);
    }
}
