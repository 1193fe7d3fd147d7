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
//! waits on store forwarding every column (measured: 15.1 µs for the envelope kernel, 11.7 µs
//! with such a buffer, 5.2 µs this way, dimension 308, half bandwidth 11).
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
    // Backward with the diagonal: x_j = y_j / d_j - sum_t L(j+t, j) x_{j+t}.
    for j in (0..n).rev() {
        let col = &v[j * S..j * S + S];
        let xs = &x[j..j + S];
        let mut acc = [0.0; 4];
        for t in 2..S {
            acc[t % 4] += col[t] * xs[t];
        }
        let s = (acc[0] + acc[1]) + (acc[2] + acc[3]);
        x[j] = (x[j] / col[0] - s) - col[1] * xs[1];
    }
}
