//! Symmetric `L D L^T` without pivoting in dense band storage with a compile-time column
//! stride: the kernel of [`crate::banded::BandedQp`] for KKT matrices with a narrow band.
//!
//! # Storage
//!
//! Column `j` occupies `values[j S..(j + 1) S]`: the diagonal entry at offset 0, then the
//! entries of rows `j + 1 ..= j + S - 1` (`S` is the stride, at least the half bandwidth plus
//! one; rows past the band or past the last row are zero). `S` further zero columns follow
//! the last one, so every column has `S - 1` columns after it in storage and the kernels need
//! no special case at the end. After [`Band::factor`] the same places hold `D` (offset 0) and
//! the strictly lower columns of `L`.
//!
//! # Kernels
//!
//! The factorisation is right-looking: column `j`, final once the columns before it have been
//! applied, gets its pivot and updates the next `S - 1` columns, `A(j+b+u, j+b) -= A(j+b, j)
//! A(j+b+u, j) / d_j`, reading the (still unscaled) column `j` and dividing by `d_j` only
//! afterwards. Every loop bound depends on the constant `S` only, so the compiler unrolls and
//! vectorises the update and drops the bounds checks. The variable-length dot products of an
//! up-looking envelope factorisation (the [`crate::banded`] fallback) spend most of their time
//! in index arithmetic, bounds checks and the latency of short sums instead; and a right-looking
//! update that first writes the scaled column to a buffer and reads it back at shifted offsets
//! waits on store forwarding every column (on the double lane change's band: 5.2 µs per
//! factorisation this way, 11.7 µs through a buffer, 15.1 µs for the envelope kernel;
//! `docs/measurements/sqp.md`, "Band kernels").
//!
//! The forward solve keeps the `S - 1` entries that column `j` updates in a local window
//! (registers) instead of updating them in memory, so step `j + 1` does not wait for step
//! `j`'s stores; the backward solve is one dot product per column, with the entry written in
//! the step before added last.

/// Strides with a kernel of their own; a band needing a larger one uses the envelope kernel.
pub(crate) const STRIDES: [usize; 12] = [2, 3, 4, 6, 8, 10, 12, 14, 16, 20, 24, 32];

/// The largest stride in [`STRIDES`]: a vector passed to [`Band::solve`] holds at least this
/// many zeros after the dimension.
pub(crate) const MAX_STRIDE: usize = 32;

/// A symmetric matrix (then its factor) in band storage; see the module docs.
#[derive(Clone, Debug)]
pub(crate) struct Band {
    n: usize,
    stride: usize,
    /// The columns (diagonal first), then `stride` zero columns.
    pub(crate) values: Vec<f64>,
}

impl Band {
    /// The storage for an `n x n` matrix with half bandwidth `bandwidth` (largest `r - c` of
    /// an entry), or `None` when no stride in [`STRIDES`] is wide enough.
    pub(crate) fn new(n: usize, bandwidth: usize) -> Option<Self> {
        let stride = *STRIDES.iter().find(|&&s| s > bandwidth)?;
        Some(Self {
            n,
            stride,
            values: vec![0.0; (n + stride) * stride],
        })
    }

    /// Entries stored (the band, its padding and the trailing zero columns).
    pub(crate) fn len(&self) -> usize {
        self.values.len()
    }

    /// Index in [`Band::values`] of the lower entry `(r, c)`, `r >= c`, which must lie inside
    /// the band.
    pub(crate) fn index(&self, r: usize, c: usize) -> usize {
        debug_assert!(r >= c && r - c < self.stride && r < self.n);
        c * self.stride + (r - c)
    }

    /// `L D L^T` in place; `sign[i]` is the expected sign of pivot `i`. Pivots with the wrong
    /// sign or below `tiny` in size become `sign * replace`. Returns how many were replaced,
    /// `None` on a non-finite pivot (the values are then partly factorised).
    pub(crate) fn factor(&mut self, sign: &[f64], tiny: f64, replace: f64) -> Option<usize> {
        let (n, v) = (self.n, &mut self.values[..]);
        match self.stride {
            2 => factor_s::<2>(v, n, sign, tiny, replace),
            3 => factor_s::<3>(v, n, sign, tiny, replace),
            4 => factor_s::<4>(v, n, sign, tiny, replace),
            6 => factor_s::<6>(v, n, sign, tiny, replace),
            8 => factor_s::<8>(v, n, sign, tiny, replace),
            10 => factor_s::<10>(v, n, sign, tiny, replace),
            12 => factor_s::<12>(v, n, sign, tiny, replace),
            14 => factor_s::<14>(v, n, sign, tiny, replace),
            16 => factor_s::<16>(v, n, sign, tiny, replace),
            20 => factor_s::<20>(v, n, sign, tiny, replace),
            24 => factor_s::<24>(v, n, sign, tiny, replace),
            _ => factor_s::<32>(v, n, sign, tiny, replace),
        }
    }

    /// Solves `L D L^T x = r` in place (after [`Band::factor`]). `x` holds `r` in its first
    /// `n` entries, followed by at least [`MAX_STRIDE`] zeros, which stay zero.
    pub(crate) fn solve(&self, x: &mut [f64]) {
        debug_assert!(x.len() >= self.n + MAX_STRIDE);
        let (n, v) = (self.n, &self.values[..]);
        match self.stride {
            2 => solve_s::<2>(v, n, x),
            3 => solve_s::<3>(v, n, x),
            4 => solve_s::<4>(v, n, x),
            6 => solve_s::<6>(v, n, x),
            8 => solve_s::<8>(v, n, x),
            10 => solve_s::<10>(v, n, x),
            12 => solve_s::<12>(v, n, x),
            14 => solve_s::<14>(v, n, x),
            16 => solve_s::<16>(v, n, x),
            20 => solve_s::<20>(v, n, x),
            24 => solve_s::<24>(v, n, x),
            _ => solve_s::<32>(v, n, x),
        }
    }
}

/// The factorisation for stride `S` (see the module docs).
fn factor_s<const S: usize>(
    v: &mut [f64],
    n: usize,
    sign: &[f64],
    tiny: f64,
    replace: f64,
) -> Option<usize> {
    let mut replaced = 0;
    for j in 0..n {
        let (head, tail) = v.split_at_mut((j + 1) * S);
        let col = &mut head[j * S..];
        let mut d = col[0];
        if !d.is_finite() {
            return None;
        }
        if d * sign[j] < tiny {
            d = sign[j] * replace;
            replaced += 1;
        }
        col[0] = d;
        let inv = 1.0 / d;
        // Column j + b (b = 1..S) holds rows j + b.. from offset 0; row j + b + u loses
        // A(j+b, j) A(j+b+u, j) / d. Rows past the band are zero in `col`, so the entries
        // the update reaches past the band stay zero.
        let tail = &mut tail[..(S - 1) * S];
        for b in 1..S {
            let s = col[b];
            let target = &mut tail[(b - 1) * S..(b - 1) * S + (S - b)];
            for (t, &c) in target.iter_mut().zip(&col[b..S]) {
                *t -= s * (c * inv);
            }
        }
        for c in &mut col[1..S] {
            *c *= inv;
        }
    }
    Some(replaced)
}

/// The solve for stride `S` (see the module docs).
fn solve_s<const S: usize>(v: &[f64], n: usize, x: &mut [f64]) {
    let x = &mut x[..n + S];
    // Forward, by columns: win[1..S] holds rows j..j+S-1 with the updates of the columns
    // before j applied.
    let mut win = [0.0f64; S];
    win[1..].copy_from_slice(&x[..S - 1]);
    for j in 0..n {
        let xj = win[1];
        x[j] = xj;
        let col = &v[j * S..j * S + S];
        let next = x[j + S - 1];
        for t in 1..S - 1 {
            win[t] = win[t + 1] - col[t] * xj;
        }
        win[S - 1] = next - col[S - 1] * xj;
    }
    // Backward with the diagonal: x_j = y_j / d_j - sum_t L(j+t, j) x_{j+t}, the x_{j+t}
    // from a local window (win[t] = x_{j+t}), the one of the step before added last.
    let mut win = [0.0f64; S];
    for j in (0..n).rev() {
        let col = &v[j * S..j * S + S];
        let mut acc = [0.0; 4];
        for t in 2..S {
            acc[t % 4] += col[t] * win[t];
        }
        let s = (acc[0] + acc[1]) + (acc[2] + acc[3]);
        let xj = (x[j] / col[0] - s) - col[1] * win[1];
        x[j] = xj;
        for t in (2..S).rev() {
            win[t] = win[t - 1];
        }
        win[1] = xj;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Deterministic numbers in `[-1, 1)`.
    struct Lcg(u64);
    impl Lcg {
        fn next(&mut self) -> f64 {
            self.0 = self
                .0
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((self.0 >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
        }
    }

    /// A random quasi-definite matrix of half bandwidth `bw` (dense, row-major) with the
    /// expected pivot signs: every third pivot negative.
    fn quasi_definite(n: usize, bw: usize, rng: &mut Lcg) -> (Vec<f64>, Vec<f64>) {
        let sign: Vec<f64> = (0..n)
            .map(|i| if i % 3 == 2 { -1.0 } else { 1.0 })
            .collect();
        let mut k = vec![0.0; n * n];
        for r in 0..n {
            for c in r.saturating_sub(bw)..r {
                let v = rng.next();
                k[r * n + c] = v;
                k[c * n + r] = v;
            }
        }
        for i in 0..n {
            k[i * n + i] = sign[i] * (2.0 * bw as f64 + 1.0 + rng.next());
        }
        (k, sign)
    }

    fn band_of(k: &[f64], n: usize, bw: usize) -> Band {
        let mut band = Band::new(n, bw).unwrap();
        for r in 0..n {
            for c in r.saturating_sub(bw)..=r {
                let idx = band.index(r, c);
                band.values[idx] = k[r * n + c];
            }
        }
        band
    }

    #[test]
    fn every_stride_solves_a_random_quasi_definite_band() {
        let mut rng = Lcg(7);
        for &stride in &STRIDES {
            for bw in [stride - 1, (stride - 1) / 2] {
                for n in [1, 2, stride - 1, stride, stride + 1, 3 * stride + 2, 61] {
                    let (k, sign) = quasi_definite(n, bw, &mut rng);
                    let mut band = band_of(&k, n, bw);
                    assert_eq!(
                        band.factor(&sign, 1e-14, 1e-7),
                        Some(0),
                        "stride {stride} n {n}"
                    );
                    let r: Vec<f64> = (0..n).map(|_| rng.next()).collect();
                    let mut x = vec![0.0; n + MAX_STRIDE];
                    x[..n].copy_from_slice(&r);
                    band.solve(&mut x);
                    assert!(x[n..].iter().all(|&v| v == 0.0), "padding written");
                    let res = (0..n)
                        .map(|i| {
                            let kx: f64 = (0..n).map(|j| k[i * n + j] * x[j]).sum();
                            (kx - r[i]).abs()
                        })
                        .fold(0.0, f64::max);
                    assert!(
                        res <= 1e-13,
                        "stride {stride} bw {bw} n {n}: residual {res:e}"
                    );
                    // A second factorisation of the same values gives the same factor.
                    let first = band.values.clone();
                    let mut again = band_of(&k, n, bw);
                    again.factor(&sign, 1e-14, 1e-7);
                    assert_eq!(again.values, first);
                }
            }
        }
    }

    #[test]
    fn the_stride_is_the_smallest_above_the_bandwidth() {
        assert_eq!(Band::new(10, 0).unwrap().stride, 2);
        assert_eq!(Band::new(10, 11).unwrap().stride, 12);
        assert_eq!(Band::new(10, 12).unwrap().stride, 14);
        assert_eq!(Band::new(10, 31).unwrap().stride, 32);
        assert!(Band::new(10, 32).is_none());
    }

    #[test]
    fn bad_pivots_are_replaced_and_non_finite_ones_stop() {
        // [[1, 1], [1, 1]] expected positive definite: the second pivot is 0.
        let k = [1.0, 1.0, 1.0, 1.0];
        let mut band = band_of(&k, 2, 1);
        assert_eq!(band.factor(&[1.0, 1.0], 1e-12, 1e-3), Some(1));
        assert_eq!(band.values[band.index(1, 1)], 1e-3);
        // A pivot of the wrong sign.
        let mut band = band_of(&[2.0, 0.0, 0.0, 1.0], 2, 1);
        assert_eq!(band.factor(&[1.0, -1.0], 1e-12, 1e-3), Some(1));
        assert_eq!(band.values[band.index(1, 1)], -1e-3);
        let mut band = band_of(&[f64::NAN, 0.0, 0.0, 1.0], 2, 1);
        assert_eq!(band.factor(&[1.0, 1.0], 1e-12, 1e-3), None);
    }
}
