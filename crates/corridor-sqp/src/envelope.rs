//! [`Envelope`]: the lower envelope (profile) of a symmetric matrix — for each row, the first
//! column its pattern reaches — with values stored in it, and the two factorisations the SQP
//! runs on it: `L L^T` to test whether the QP Hessian is positive definite
//! ([`Envelope::cholesky`], `crate::qp`) and `L D L^T` with pivot repair for the banded QP's
//! KKT systems ([`Envelope::ldl`], [`crate::banded`]).
//!
//! The envelope of a Cholesky or `LDL^T` factor equals that of the matrix, so the storage is
//! fixed by the pattern; for the multiple-shooting MPC the envelope is a band of width about
//! `2 nx + nu`, so a factorisation costs `O(N)`.

/// Lower envelope storage of a symmetric `dim x dim` matrix: row `i` holds columns
/// `first[i]..i` (strictly below the diagonal) contiguously from `start[i]` in `values`; the
/// diagonal follows at `values[lower_len..]` (one array, so that an entry is added by its
/// index alone).
#[derive(Clone, Debug, Default)]
pub(crate) struct Envelope {
    first: Vec<usize>,
    start: Vec<usize>,
    /// Entries strictly below the diagonal (the start of the diagonal in `values`).
    lower_len: usize,
    values: Vec<f64>,
}

impl Envelope {
    /// The envelope of the lower-triangle entries `(row, col)` (`row >= col`), plus the
    /// diagonal, with every value zero.
    pub(crate) fn new(dim: usize, entries: impl IntoIterator<Item = (usize, usize)>) -> Self {
        let mut first: Vec<usize> = (0..dim).collect();
        for (r, c) in entries {
            debug_assert!(r >= c);
            first[r] = first[r].min(c);
        }
        let mut start = Vec::with_capacity(dim + 1);
        let mut len = 0;
        for (i, &f) in first.iter().enumerate() {
            start.push(len);
            len += i - f;
        }
        start.push(len);
        Self {
            first,
            start,
            lower_len: len,
            values: vec![0.0; len + dim],
        }
    }

    /// Entries of the lower envelope, diagonal included.
    pub(crate) fn len(&self) -> usize {
        self.values.len()
    }

    /// The half bandwidth: the largest `r - c` in the envelope.
    pub(crate) fn bandwidth(&self) -> usize {
        self.first
            .iter()
            .enumerate()
            .map(|(i, &f)| i - f)
            .max()
            .unwrap_or(0)
    }

    /// Storage index of `(r, c)`, `r >= c`, inside the envelope.
    pub(crate) fn index(&self, r: usize, c: usize) -> usize {
        debug_assert!(r >= c && c >= self.first[r]);
        if r == c {
            self.lower_len + r
        } else {
            self.start[r] + (c - self.first[r])
        }
    }

    /// The values, in the layout that [`Envelope::index`] addresses.
    pub(crate) fn values_mut(&mut self) -> &mut [f64] {
        &mut self.values
    }

    /// Zeroes the values.
    pub(crate) fn clear(&mut self) {
        self.values.fill(0.0);
    }

    /// Adds `v` to the entry at storage index `idx`.
    pub(crate) fn add(&mut self, idx: usize, v: f64) {
        self.values[idx] += v;
    }

    /// `L L^T` in place; `false` when a pivot is `<= threshold` (not positive definite with
    /// that margin) or not finite.
    pub(crate) fn cholesky(&mut self, threshold: f64) -> bool {
        self.cholesky_until(threshold).is_none()
    }

    /// `L L^T` in place, stopping at the first pivot `<= threshold` or not finite: `None`
    /// when every pivot passed, else the failed pivot's index `k`. Rows `0..=k` then hold
    /// the factor's rows (row `k` without its diagonal), which
    /// [`Envelope::pivot_direction`] turns into a direction of non-positive curvature.
    pub(crate) fn cholesky_until(&mut self, threshold: f64) -> Option<usize> {
        let (lower, diag) = self.values.split_at_mut(self.lower_len);
        for i in 0..diag.len() {
            let fi = self.first[i];
            let ri = self.start[i];
            for j in fi..i {
                let fj = self.first[j];
                let rj = self.start[j];
                let mut s = lower[ri + (j - fi)];
                for k in fi.max(fj)..j {
                    s -= lower[ri + (k - fi)] * lower[rj + (k - fj)];
                }
                lower[ri + (j - fi)] = s / diag[j];
            }
            let mut s = diag[i];
            for k in fi..i {
                s -= lower[ri + (k - fi)] * lower[ri + (k - fi)];
            }
            if !(s > threshold && s.is_finite()) {
                return Some(i);
            }
            diag[i] = s.sqrt();
        }
        None
    }

    /// After [`Envelope::cholesky_until`] failed at pivot `k`: writes into `p` (length the
    /// dimension) the vector `p = (-M_11^{-1} m_12, 1, 0, ...)`, with `M_11` the leading
    /// `k x k` block of the matrix `M` and `m_12` the first `k` entries of its column `k`,
    /// for which `p^T M p` equals the failed pivot (the Schur complement of `M_11`): a
    /// direction of curvature at most `threshold`. `M_11^{-1} m_12 = L_11^{-T} l_k` with
    /// `l_k` the computed part of row `k` of the factor: one back substitution, `O(k b)` for
    /// half bandwidth `b`.
    pub(crate) fn pivot_direction(&self, k: usize, p: &mut [f64]) {
        let (lower, diag) = self.values.split_at(self.lower_len);
        p.fill(0.0);
        let fk = self.first[k];
        let rk = self.start[k];
        p[fk..k].copy_from_slice(&lower[rk..rk + (k - fk)]);
        // Solve L_11^T y = l_k, row-stored L: column sweep from the last row up.
        for i in (0..k).rev() {
            let yi = p[i] / diag[i];
            p[i] = yi;
            let fi = self.first[i];
            let ri = self.start[i];
            for (x, l) in p[fi..i].iter_mut().zip(&lower[ri..ri + (i - fi)]) {
                *x -= l * yi;
            }
        }
        for v in &mut p[..k] {
            *v = -*v;
        }
        p[k] = 1.0;
    }

    /// `LDL^T` in place; `sign[i]` is the expected sign of pivot `i`. Pivots with the wrong
    /// sign or below `tiny` in size become `sign * replace`. Returns how many were replaced,
    /// `None` on a non-finite pivot.
    pub(crate) fn ldl(&mut self, sign: &[f64], tiny: f64, replace: f64) -> Option<usize> {
        let mut replaced = 0;
        let (lower, diag) = self.values.split_at_mut(self.lower_len);
        let n = diag.len();
        for i in 0..n {
            let fi = self.first[i];
            let ri = self.start[i];
            let len_i = i - fi;
            // Row i holds s_j = L_ij D_j while it is computed.
            for j in fi..i {
                let fj = self.first[j];
                let k0 = fi.max(fj);
                let rj = self.start[j];
                let mut s = lower[ri + (j - fi)];
                let (a, b) = (
                    &lower[ri + (k0 - fi)..ri + (j - fi)],
                    &lower[rj + (k0 - fj)..rj + (j - fj)],
                );
                s -= a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();
                lower[ri + (j - fi)] = s;
            }
            let mut d = diag[i];
            for t in 0..len_i {
                let s = lower[ri + t];
                let l = s / diag[fi + t];
                lower[ri + t] = l;
                d -= s * l;
            }
            if !d.is_finite() {
                return None;
            }
            if d * sign[i] < tiny {
                d = sign[i] * replace;
                replaced += 1;
            }
            diag[i] = d;
        }
        Some(replaced)
    }

    /// Solves `L D L^T v = r` in place after [`Envelope::ldl`] (`v.len()` at least the
    /// dimension).
    pub(crate) fn ldl_solve(&self, v: &mut [f64]) {
        let (lower, diag) = self.values.split_at(self.lower_len);
        let n = diag.len();
        for i in 0..n {
            let fi = self.first[i];
            let ri = self.start[i];
            let row = &lower[ri..ri + (i - fi)];
            let s: f64 = row.iter().zip(&v[fi..i]).map(|(l, x)| l * x).sum();
            v[i] -= s;
        }
        for i in 0..n {
            v[i] /= diag[i];
        }
        for i in (0..n).rev() {
            let fi = self.first[i];
            let ri = self.start[i];
            let vi = v[i];
            let row = &lower[ri..ri + (i - fi)];
            for (x, l) in v[fi..i].iter_mut().zip(row) {
                *x -= l * vi;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[allow(clippy::needless_range_loop)]
    fn load(e: &mut Envelope, a: &[[f64; 3]; 3]) {
        e.clear();
        for r in 0..3 {
            for c in 0..=r {
                if a[r][c] != 0.0 || r == c {
                    let idx = e.index(r, c);
                    e.add(idx, a[r][c]);
                }
            }
        }
    }

    #[test]
    fn cholesky_detects_definiteness() {
        let entries = [(1, 0), (2, 1)];
        let mut e = Envelope::new(3, entries);
        load(
            &mut e,
            &[[2.0, -1.0, 0.0], [-1.0, 2.0, -1.0], [0.0, -1.0, 2.0]],
        );
        assert!(e.cholesky(1e-12));
        // L of the 1-D Laplacian: L_00 = sqrt 2.
        assert!((e.values[e.index(0, 0)] - 2f64.sqrt()).abs() < 1e-14);
        load(&mut e, &[[1.0, 2.0, 0.0], [2.0, 1.0, 0.0], [0.0, 0.0, 1.0]]);
        assert!(!e.cholesky(1e-12));
        load(&mut e, &[[1.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 1.0]]);
        assert!(!e.cholesky(1e-12));
    }

    #[test]
    fn a_failed_pivot_gives_a_direction_with_that_curvature() {
        // Tridiagonal [[2, 1, 0], [1, 0.25, 1], [0, 1, 2]]: the second pivot is
        // 0.25 - 1/2 = -0.25.
        let a = [[2.0, 1.0, 0.0], [1.0, 0.25, 1.0], [0.0, 1.0, 2.0]];
        let mut e = Envelope::new(3, [(1, 0), (2, 1)]);
        load(&mut e, &a);
        assert_eq!(e.cholesky_until(0.0), Some(1));
        let mut p = [0.0; 3];
        e.pivot_direction(1, &mut p);
        let curvature: f64 = (0..3)
            .map(|r| (0..3).map(|c| p[r] * a[r][c] * p[c]).sum::<f64>())
            .sum();
        assert!((curvature + 0.25).abs() < 1e-14, "{p:?}: {curvature}");
        assert_eq!(p[1], 1.0);
        assert_eq!(p[2], 0.0);
    }

    #[test]
    fn the_layout_keeps_each_row_from_its_first_column() {
        // Row 2 reaches column 0, row 1 only its diagonal: 2 entries below the diagonal.
        let e = Envelope::new(3, [(2, 0), (1, 1)]);
        assert_eq!((e.len(), e.bandwidth()), (5, 2));
        assert_eq!([e.index(2, 0), e.index(2, 1)], [0, 1]);
        assert_eq!([e.index(0, 0), e.index(1, 1), e.index(2, 2)], [2, 3, 4]);
    }

    #[test]
    fn ldl_solves_a_quasi_definite_system() {
        // [[4, 1], [1, -2]] with signs (+, -): x = A^-1 [5, -1] = [1, 1].
        let mut e = Envelope::new(2, [(1, 0)]);
        for (r, c, v) in [(0, 0, 4.0), (1, 0, 1.0), (1, 1, -2.0)] {
            let idx = e.index(r, c);
            e.add(idx, v);
        }
        assert_eq!(e.ldl(&[1.0, -1.0], 1e-12, 1e-8), Some(0));
        let mut v = [5.0, -1.0];
        e.ldl_solve(&mut v);
        assert!(
            (v[0] - 1.0).abs() < 1e-14 && (v[1] - 1.0).abs() < 1e-14,
            "{v:?}"
        );
    }
}
