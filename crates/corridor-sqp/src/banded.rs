//! [`BandedQp`]: a primal-dual interior-point QP solver that exploits a banded KKT system.
//!
//! # Problem
//!
//! In Clarabel's convention,
//!
//! ```text
//! minimise 1/2 x^T P x + q^T x   subject to  A x + s = b,  s_E = 0,  s_I >= 0
//! ```
//!
//! with `P` symmetric positive semidefinite given by its upper triangle (column-compressed),
//! `A` column-compressed with the `ne` equality rows first, then the inequality rows.
//! Multipliers `y` (one per row of `A`) satisfy `P x + q + A^T y = 0`, `y_I >= 0`, `s_I y_I = 0`.
//!
//! # Method
//!
//! Mehrotra predictor–corrector on the inequalities. Each iteration eliminates the slacks and
//! the inequality multipliers, which leaves the quasi-definite system
//!
//! ```text
//! [ P + A_I^T W A_I + delta I   A_E^T     ] [dx]   [r_x]
//! [ A_E                         -eps I    ] [dy] = [r_y],   W = diag(y_I / s_I)
//! ```
//!
//! It is factorised by an `LDL^T` without pivoting, in an order found from the sparsity
//! alone: the variables in their own order, each equality row placed right after the last
//! variable it touches. For an optimal-control problem whose variables are ordered by stage
//! (multiple shooting: dynamics rows couple `(z_k, u_k, z_{k+1})`, other rows and the cost
//! couple neighbouring stages), every row of that matrix reaches back a bounded number of
//! positions (the half bandwidth), so the envelope, the factorisation and each iteration cost
//! `O(N)`. No knowledge of the problem is used beyond that order; [`BandedQp::new`] refuses
//! structures whose envelope is too wide ([`BandedQpError::NotBanded`]) so the caller can use
//! a general sparse solver instead.
//!
//! Two kernels, chosen in [`BandedQp::new`] from the structure: when the half bandwidth is
//! below 32 and a dense band (columns of a constant stride, the smallest of a fixed list above
//! the half bandwidth) holds at most twice the envelope's entries, or the matrix is tiny
//! (dimension at most 64), a right-looking band `LDL^T` whose loops have compile-time bounds
//! (`crate::band`); otherwise an up-looking `LDL^T` in envelope (profile) storage, which
//! keeps irregular envelopes (one long row, say) at their own size.
//!
//! The vector work per iteration uses row-compressed copies of `A` and of `P` (both
//! triangles) for the products `A x` and `P x` (gathers, one dot product per row, instead of
//! scatters into the result), a column-compressed copy of the inequality rows of `A` alone
//! for `A_I^T t`, and one pass over the variables and one over the rows for the residuals and
//! all the norms and products of the convergence tests. The copies are filled once per solve.
//!
//! The regularisation `delta`, `eps` ([`BandedQpSettings::regularisation`]) keeps the pivots'
//! signs; iterative refinement against the unregularised matrix removes its effect on the
//! step. Pivots of the wrong sign or tiny size are replaced by a small one of the right sign
//! (dynamic regularisation) and refinement repairs the step.
//!
//! Everything is allocated in [`BandedQp::new`]; [`BandedQp::solve`] does not allocate.
//!
//! A warm-started solve ([`BandedQp::set_start`]) first tries the active set its start
//! suggests ([`BandedQpSettings::active_set_guess`]): the inequality rows whose start
//! multiplier exceeds their start slack are held at equality, the others dropped, and the
//! equality-constrained QP is solved with the same factorisation (the held rows as a large
//! penalty `W_j`, refined on the exact system). The point is accepted only if, with the
//! dropped rows' slacks and the held rows' multipliers clipped to be non-negative, it passes
//! the same convergence test as an interior-point iterate; it then is a KKT point to that
//! tolerance (zero multipliers on the dropped rows, slacks on the held rows at the level of
//! the refinement's residual: a tenth of the tolerance relative to those rows' right-hand
//! sides). Otherwise the interior point runs from the start as usual. In an SQP or MPC loop
//! the previous solution's active set is nearly always right, and one factorisation and two
//! or three solves replace the 4–5 interior-point iterations.
//!
//! Without a start given, the start point is the one of CVXOPT: the solution of the QP with
//! the inequality rows penalised quadratically, its slacks and multipliers shifted into the
//! interior. A primal
//! infeasible QP is detected by an approximate Farkas certificate `A^T y ~ 0`, `b^T y < 0`,
//! `y_I >= 0` among the diverging multipliers.

// Index loops over several parallel arrays (CSC pointers, rows, values, permutations) read
// as the formulas; iterator chains over four slices would not.
#![allow(clippy::needless_range_loop)]

use crate::band::{Band, MAX_STRIDE};
use crate::envelope::Envelope;
use thiserror::Error;

/// Why a [`BandedQp`] could not be built or run.
#[derive(Clone, Debug, Error, PartialEq, Eq)]
pub enum BandedQpError {
    /// An input slice has the wrong length.
    #[error("{what} has length {got}, expected {expected}")]
    Length {
        /// Which input.
        what: &'static str,
        /// Its length.
        got: usize,
        /// The expected length.
        expected: usize,
    },
    /// A column-compressed structure is malformed.
    #[error("{what}: {reason}")]
    Structure {
        /// Which matrix.
        what: &'static str,
        /// What is wrong with it.
        reason: &'static str,
    },
    /// More equality rows than rows.
    #[error("{ne} equality rows but only {m} rows")]
    EqualityRows {
        /// Equality rows asked for.
        ne: usize,
        /// Rows of `A`.
        m: usize,
    },
    /// The permuted KKT matrix is not narrow enough for the banded factorisation.
    #[error(
        "the permuted KKT matrix (dimension {dim}) has an envelope of {envelope} entries, above the limit {limit}"
    )]
    NotBanded {
        /// Dimension of the reduced KKT matrix (variables plus equality rows).
        dim: usize,
        /// Entries of its lower envelope.
        envelope: usize,
        /// The largest envelope accepted.
        limit: usize,
    },
    /// A value is NaN or infinite.
    #[error("{what}[{index}] is not finite")]
    NotFinite {
        /// Which input.
        what: &'static str,
        /// Index of the first bad entry.
        index: usize,
    },
}

/// Settings of [`BandedQp`].
#[derive(Clone, Debug, PartialEq)]
pub struct BandedQpSettings {
    /// Relative tolerance of the primal and dual residuals and of the complementarity gap
    /// (dimensionless, `> 0`).
    pub tolerance: f64,
    /// Interior-point iteration limit (count, `>= 1`).
    pub max_iterations: u32,
    /// Static regularisation `delta = eps` of the KKT matrix (in the units of `P`, `> 0`).
    pub regularisation: f64,
    /// Before a warm-started solve ([`BandedQp::set_start`]), try the active set the start
    /// suggests (rows whose start multiplier exceeds their start slack): one equality-
    /// constrained solve, accepted only when it passes the convergence test (see
    /// [`BandedQp::solve`]); the interior point runs from the start otherwise.
    pub active_set_guess: bool,
    /// Looser tolerance accepted when the iteration stops early
    /// ([`BandedQpStatus::AlmostSolved`]; dimensionless, `>= tolerance`).
    pub reduced_tolerance: f64,
    /// Iterative refinement steps per KKT solve at most (count).
    pub refinement_steps: u32,
    /// Accept a structure whose lower envelope holds at most this many entries per row of the
    /// KKT matrix on average (or any structure of dimension at most 64, where the envelope
    /// is a small dense matrix).
    pub max_mean_row_width: usize,
}

impl Default for BandedQpSettings {
    fn default() -> Self {
        Self {
            tolerance: 1e-10,
            reduced_tolerance: 1e-7,
            max_iterations: 100,
            regularisation: 1e-10,
            refinement_steps: 3,
            max_mean_row_width: 96,
            active_set_guess: true,
        }
    }
}

/// How a [`BandedQp::solve`] ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BandedQpStatus {
    /// Residuals and gap below the tolerance.
    Solved,
    /// The iteration could not continue (iteration limit or numerical trouble) at a point
    /// whose residuals and gap are below [`BandedQpSettings::reduced_tolerance`].
    AlmostSolved,
    /// An approximate Farkas certificate of primal infeasibility was found.
    Infeasible,
    /// The iteration limit was reached first.
    MaxIterations,
    /// The step became NaN or the iteration stalled (a step length of zero).
    NumericalError,
}

/// The KKT factorisation: dense band storage with a constant-stride kernel ([`Band`]) when
/// the band is not much larger than the envelope, the [`Envelope`] otherwise.
#[derive(Clone, Debug)]
enum Kkt {
    Band(Band),
    Envelope(Envelope),
}

impl Kkt {
    /// The values, in the layout that [`Kkt::index`] addresses.
    fn values(&mut self) -> &mut [f64] {
        match self {
            Kkt::Band(b) => &mut b.values,
            Kkt::Envelope(e) => e.values_mut(),
        }
    }

    fn len(&self) -> usize {
        match self {
            Kkt::Band(b) => b.len(),
            Kkt::Envelope(e) => e.len(),
        }
    }

    /// Storage index of the lower entry `(r, c)`, `r >= c` (an entry of the envelope).
    fn index(&self, r: usize, c: usize) -> usize {
        match self {
            Kkt::Band(b) => b.index(r, c),
            Kkt::Envelope(e) => e.index(r, c),
        }
    }

    fn factor(&mut self, sign: &[f64], tiny: f64, replace: f64) -> Option<usize> {
        match self {
            Kkt::Band(b) => b.factor(sign, tiny, replace),
            Kkt::Envelope(e) => e.ldl(sign, tiny, replace),
        }
    }

    /// Solves `L D L^T v = r` in place; `v` holds [`MAX_STRIDE`] zeros after the dimension.
    fn solve(&self, v: &mut [f64]) {
        match self {
            Kkt::Band(b) => b.solve(v),
            Kkt::Envelope(e) => e.ldl_solve(v),
        }
    }
}

fn check_csc(
    what: &'static str,
    nrows: usize,
    ncols: usize,
    colptr: &[usize],
    rowval: &[usize],
    upper: bool,
) -> Result<(), BandedQpError> {
    if colptr.len() != ncols + 1 {
        return Err(BandedQpError::Length {
            what,
            got: colptr.len(),
            expected: ncols + 1,
        });
    }
    let bad = |reason| Err(BandedQpError::Structure { what, reason });
    if colptr[0] != 0 || colptr[ncols] != rowval.len() {
        return bad("column pointers must start at 0 and end at the entry count");
    }
    for c in 0..ncols {
        if colptr[c] > colptr[c + 1] {
            return bad("column pointers decrease");
        }
        let rows = &rowval[colptr[c]..colptr[c + 1]];
        if rows.iter().any(|&r| r >= nrows) {
            return bad("row index out of range");
        }
        if upper && rows.iter().any(|&r| r > c) {
            return bad("entry below the diagonal (give the upper triangle)");
        }
        if rows.windows(2).any(|w| w[0] >= w[1]) {
            return bad("row indices in a column must be strictly increasing");
        }
    }
    Ok(())
}

fn first_non_finite(v: &[f64]) -> Option<usize> {
    v.iter().position(|x| !x.is_finite())
}

/// Row-compressed structure of the entries `(row, col, source index)` of a matrix with
/// `nrows` rows: row pointers, column indices and source indices, rows in order and each
/// row's entries in the order given.
fn by_rows(
    nrows: usize,
    entries: impl Iterator<Item = (usize, usize, usize)> + Clone,
) -> (Vec<usize>, Vec<usize>, Vec<usize>) {
    let mut rowptr = vec![0usize; nrows + 1];
    for (r, _, _) in entries.clone() {
        rowptr[r + 1] += 1;
    }
    for r in 0..nrows {
        rowptr[r + 1] += rowptr[r];
    }
    let mut next = rowptr.clone();
    let mut colidx = vec![0usize; rowptr[nrows]];
    let mut src = vec![0usize; rowptr[nrows]];
    for (r, c, k) in entries {
        colidx[next[r]] = c;
        src[next[r]] = k;
        next[r] += 1;
    }
    (rowptr, colidx, src)
}

/// `(M v)_r` for row `r` of a row-compressed matrix.
#[inline(always)]
fn row_dot(rowptr: &[usize], colidx: &[usize], vals: &[f64], v: &[f64], r: usize) -> f64 {
    let range = rowptr[r]..rowptr[r + 1];
    colidx[range.clone()]
        .iter()
        .zip(&vals[range])
        .map(|(&c, &a)| a * v[c])
        .sum()
}

/// Largest `alpha` in `(0, limit]` with `v + alpha dv >= 0`, over pairs `(v, dv)`; four
/// independent minima (the processor overlaps them), the quotient only where `dv < 0`.
fn ratio_test(limit: f64, v: &[f64], dv: &[f64]) -> f64 {
    let mut acc = [limit; 4];
    let (cv, cd) = (v.chunks_exact(4), dv.chunks_exact(4));
    let (rv, rd) = (cv.remainder(), cd.remainder());
    for (x, d) in cv.zip(cd) {
        for t in 0..4 {
            let r = if d[t] < 0.0 { -x[t] / d[t] } else { limit };
            acc[t] = acc[t].min(r);
        }
    }
    for (x, d) in rv.iter().zip(rd) {
        if *d < 0.0 {
            acc[0] = acc[0].min(-x / d);
        }
    }
    (acc[0].min(acc[1])).min(acc[2].min(acc[3]))
}

/// What one residual pass of [`BandedQp`] measured (infinity norms unless said otherwise).
#[derive(Clone, Copy, Debug)]
struct Pass {
    rd_norm: f64,
    rp_norm: f64,
    /// `s^T y`.
    gap: f64,
    /// `1/2 x^T P x + q^T x`.
    pobj: f64,
    aty_norm: f64,
    px_norm: f64,
    x_norm: f64,
    y_norm: f64,
    /// `b^T y`.
    bty: f64,
}

impl Pass {
    fn finite(&self) -> bool {
        self.rd_norm.is_finite() && self.rp_norm.is_finite() && self.gap.is_finite()
    }

    /// The convergence test at relative tolerance `tol` (`q_norm`, `b_norm`: the data's
    /// infinity norms).
    fn within(&self, tol: f64, q_norm: f64, b_norm: f64) -> bool {
        self.rp_norm <= tol * (1.0 + b_norm.max(self.x_norm))
            && self.rd_norm <= tol * (1.0 + q_norm.max(self.px_norm).max(self.aty_norm))
            && self.gap <= tol * (1.0 + self.pobj.abs())
    }
}

/// A banded interior-point QP solver, set up once for a fixed sparsity structure (see the
/// module docs for the problem and the method).
#[derive(Clone, Debug)]
pub struct BandedQp {
    settings: BandedQpSettings,
    n: usize,
    m: usize,
    ne: usize,
    p_rowval: Vec<usize>,
    a_colptr: Vec<usize>,
    a_rowval: Vec<usize>,
    /// KKT position of natural index `i` (`0..n` variables, `n..n+ne` equality rows).
    perm: Vec<usize>,
    /// Expected pivot sign per KKT position.
    sign: Vec<f64>,
    /// Storage index of each `P` entry.
    p_idx: Vec<usize>,
    /// Storage index of each `A` entry in an equality row, `None` for the others.
    ae_idx: Vec<Option<usize>>,
    /// `(storage index, A entry a, A entry b, inequality row)`: `K += w_row A_a A_b`.
    pairs: Vec<(usize, usize, usize, usize)>,
    /// Storage index of each KKT diagonal, by natural index.
    diag_idx: Vec<usize>,
    /// The factorisation (storage and kernel).
    kkt: Kkt,
    /// The `W`-independent part of the KKT matrix, in the storage of `kkt`.
    base: Vec<f64>,
    /// Entries of the lower envelope of the KKT matrix (diagonal included).
    envelope: usize,
    /// Half bandwidth of the KKT matrix.
    bandwidth: usize,
    /// `A` by rows (`a_rowptr`, `a_colidx`), `a_src[t]`: index in the column-compressed
    /// values of row-compressed entry `t`; `a_csr` the values of the current solve.
    a_rowptr: Vec<usize>,
    a_colidx: Vec<usize>,
    a_src: Vec<usize>,
    a_csr: Vec<f64>,
    /// `P` with both triangles, by rows, in the same layout as `A`'s.
    p_rowptr: Vec<usize>,
    p_colidx: Vec<usize>,
    p_src: Vec<usize>,
    p_csr: Vec<f64>,
    /// The inequality rows of `A` by columns (`ai_colptr`, `ai_rowval`), `ai_src` and
    /// `ai_val` as for the row-compressed copy.
    ai_colptr: Vec<usize>,
    ai_rowval: Vec<usize>,
    ai_src: Vec<usize>,
    ai_val: Vec<f64>,
    // Iterates and work vectors.
    x: Vec<f64>,
    y: Vec<f64>,
    s: Vec<f64>,
    w: Vec<f64>,
    rd: Vec<f64>,
    rp: Vec<f64>,
    rc: Vec<f64>,
    dx: Vec<f64>,
    dy: Vec<f64>,
    ds: Vec<f64>,
    tmp_m: Vec<f64>,
    t_m: Vec<f64>,
    tmp_n: Vec<f64>,
    rhs: Vec<f64>,
    sol: Vec<f64>,
    res: Vec<f64>,
    kv: Vec<f64>,
    perm_buf: Vec<f64>,
    iterations: u32,
    /// Whether the last solve was answered by the active-set guess.
    guess_accepted: bool,
    /// Pivots replaced by the dynamic regularisation in the last factorisation.
    replaced_pivots: usize,
    /// A start point for the next solve (`set_start`): `x`, `y`, and the floor of the
    /// slacks and inequality multipliers.
    start_x: Vec<f64>,
    start_y: Vec<f64>,
    start_floor: Option<f64>,
}

impl BandedQp {
    /// Sets up the solver for `P` (`n x n`, upper triangle, column-compressed `p_colptr`,
    /// `p_rowval`) and `A` (`m x n`, `a_colptr`, `a_rowval`) whose first `ne` rows are
    /// equalities.
    ///
    /// # Errors
    /// [`BandedQpError`] naming a malformed structure, or [`BandedQpError::NotBanded`] when
    /// the KKT matrix's envelope is wider than [`BandedQpSettings::max_mean_row_width`].
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        n: usize,
        m: usize,
        ne: usize,
        p_colptr: &[usize],
        p_rowval: &[usize],
        a_colptr: &[usize],
        a_rowval: &[usize],
        settings: BandedQpSettings,
    ) -> Result<Self, BandedQpError> {
        Self::build(
            n, m, ne, p_colptr, p_rowval, a_colptr, a_rowval, settings, false,
        )
    }

    /// [`BandedQp::new`]; `force_profile` selects the envelope kernel even for a narrow band
    /// (to test one kernel against the other).
    #[allow(clippy::too_many_arguments)]
    fn build(
        n: usize,
        m: usize,
        ne: usize,
        p_colptr: &[usize],
        p_rowval: &[usize],
        a_colptr: &[usize],
        a_rowval: &[usize],
        settings: BandedQpSettings,
        force_profile: bool,
    ) -> Result<Self, BandedQpError> {
        if ne > m {
            return Err(BandedQpError::EqualityRows { ne, m });
        }
        check_csc("P", n, n, p_colptr, p_rowval, true)?;
        check_csc("A", m, n, a_colptr, a_rowval, false)?;
        // Last column of each equality row (None: empty row).
        let mut last: Vec<Option<usize>> = vec![None; ne];
        let mut rows_of: Vec<Vec<(usize, usize)>> = vec![Vec::new(); m]; // (entry, col)
        for c in 0..n {
            for k in a_colptr[c]..a_colptr[c + 1] {
                let r = a_rowval[k];
                if r < ne {
                    last[r] = Some(c);
                }
                rows_of[r].push((k, c));
            }
        }
        // Order: empty equality rows, then each variable followed by the rows ending at it.
        let dim = n + ne;
        let mut perm = vec![0usize; dim];
        let mut sign = vec![1.0; dim];
        let mut ending: Vec<Vec<usize>> = vec![Vec::new(); n];
        let mut pos = 0;
        for (r, l) in last.iter().enumerate() {
            match l {
                None => {
                    perm[n + r] = pos;
                    sign[pos] = -1.0;
                    pos += 1;
                }
                Some(c) => ending[*c].push(r),
            }
        }
        for (c, rows) in ending.iter().enumerate() {
            perm[c] = pos;
            pos += 1;
            for &r in rows {
                perm[n + r] = pos;
                sign[pos] = -1.0;
                pos += 1;
            }
        }
        let lower = |a: usize, b: usize| (a.max(b), a.min(b));
        let mut entries = Vec::new();
        for c in 0..n {
            for k in p_colptr[c]..p_colptr[c + 1] {
                entries.push(lower(perm[p_rowval[k]], perm[c]));
            }
            for k in a_colptr[c]..a_colptr[c + 1] {
                let r = a_rowval[k];
                if r < ne {
                    entries.push(lower(perm[n + r], perm[c]));
                }
            }
        }
        for row in &rows_of[ne..] {
            for (a, &(_, ca)) in row.iter().enumerate() {
                for &(_, cb) in &row[..=a] {
                    entries.push(lower(perm[ca], perm[cb]));
                }
            }
        }
        let profile = Envelope::new(dim, entries);
        let envelope = profile.len();
        let bandwidth = profile.bandwidth();
        let limit = settings
            .max_mean_row_width
            .saturating_mul(dim)
            .max(64 * 65 / 2);
        if envelope > limit {
            return Err(BandedQpError::NotBanded {
                dim,
                envelope,
                limit,
            });
        }
        // The band kernel when its storage (hence work) is not much more than the
        // envelope's, or the matrix is tiny; else the envelope kernel.
        let kkt = match Band::new(dim, bandwidth) {
            Some(band) if !force_profile && (band.len() <= 2 * envelope || dim <= 64) => {
                Kkt::Band(band)
            }
            _ => Kkt::Envelope(profile),
        };
        let mut p_idx = Vec::with_capacity(p_rowval.len());
        let mut ae_idx = vec![None; a_rowval.len()];
        for c in 0..n {
            for k in p_colptr[c]..p_colptr[c + 1] {
                let (r, cc) = lower(perm[p_rowval[k]], perm[c]);
                p_idx.push(kkt.index(r, cc));
            }
            for (k, slot) in ae_idx
                .iter_mut()
                .enumerate()
                .take(a_colptr[c + 1])
                .skip(a_colptr[c])
            {
                let r = a_rowval[k];
                if r < ne {
                    let (rr, cc) = lower(perm[n + r], perm[c]);
                    *slot = Some(kkt.index(rr, cc));
                }
            }
        }
        let mut pairs = Vec::new();
        for (r, row) in rows_of.iter().enumerate().skip(ne) {
            for (a, &(ka, ca)) in row.iter().enumerate() {
                for &(kb, cb) in &row[..=a] {
                    let (rr, cc) = lower(perm[ca], perm[cb]);
                    pairs.push((kkt.index(rr, cc), ka, kb, r));
                }
            }
        }
        let diag_idx = (0..dim).map(|i| kkt.index(perm[i], perm[i])).collect();
        let (a_rowptr, a_colidx, a_src) = by_rows(
            m,
            (0..n).flat_map(|c| (a_colptr[c]..a_colptr[c + 1]).map(move |k| (a_rowval[k], c, k))),
        );
        let (ai_colptr, ai_rowval, ai_src) = by_rows(
            n,
            (0..n).flat_map(|c| {
                (a_colptr[c]..a_colptr[c + 1])
                    .filter(move |&k| a_rowval[k] >= ne)
                    .map(move |k| (c, a_rowval[k], k))
            }),
        );
        let (p_rowptr, p_colidx, p_src) = by_rows(
            n,
            (0..n).flat_map(|c| {
                (p_colptr[c]..p_colptr[c + 1]).flat_map(move |k| {
                    let r = p_rowval[k];
                    let mirror = (r != c).then_some((c, r, k));
                    std::iter::once((r, c, k)).chain(mirror)
                })
            }),
        );
        let len = kkt.len();
        Ok(Self {
            settings,
            n,
            m,
            ne,
            p_rowval: p_rowval.to_vec(),
            a_colptr: a_colptr.to_vec(),
            a_rowval: a_rowval.to_vec(),
            perm,
            sign,
            p_idx,
            ae_idx,
            pairs,
            diag_idx,
            kkt,
            base: vec![0.0; len],
            envelope,
            bandwidth,
            a_csr: vec![0.0; a_src.len()],
            a_rowptr,
            a_colidx,
            a_src,
            p_csr: vec![0.0; p_src.len()],
            p_rowptr,
            p_colidx,
            p_src,
            ai_val: vec![0.0; ai_src.len()],
            ai_colptr,
            ai_rowval,
            ai_src,
            x: vec![0.0; n],
            y: vec![0.0; m],
            s: vec![0.0; m],
            w: vec![0.0; m],
            rd: vec![0.0; n],
            rp: vec![0.0; m],
            rc: vec![0.0; m],
            dx: vec![0.0; n],
            dy: vec![0.0; m],
            ds: vec![0.0; m],
            tmp_m: vec![0.0; m],
            t_m: vec![0.0; m],
            tmp_n: vec![0.0; n],
            rhs: vec![0.0; dim],
            sol: vec![0.0; dim],
            res: vec![0.0; dim],
            kv: vec![0.0; dim],
            perm_buf: vec![0.0; dim + MAX_STRIDE],
            iterations: 0,
            guess_accepted: false,
            replaced_pivots: 0,
            start_x: vec![0.0; n],
            start_y: vec![0.0; m],
            start_floor: None,
        })
    }

    /// Entries of the lower envelope of the permuted KKT matrix (diagonal included), `O(N)`
    /// for a stage-ordered optimal-control problem: the factorisation's storage with the
    /// envelope kernel; the band kernel stores at most twice as many, or any number for a
    /// dimension up to 64 (see the module docs).
    pub fn envelope_size(&self) -> usize {
        self.envelope
    }

    /// Largest number of positions any KKT row reaches back (the half bandwidth).
    pub fn bandwidth(&self) -> usize {
        self.bandwidth
    }

    /// The primal solution `x` of the last solve.
    pub fn x(&self) -> &[f64] {
        &self.x
    }

    /// The multipliers `y` of the last solve, one per row of `A` (Clarabel's `z`).
    pub fn y(&self) -> &[f64] {
        &self.y
    }

    /// The slacks `s = b - A x` of the last solve (zero on the equality rows).
    pub fn s(&self) -> &[f64] {
        &self.s
    }

    /// Starts the next [`BandedQp::solve`] (only that one) from `x` and multipliers `y`
    /// instead of the default start: slacks `b - A x` and inequality multipliers are raised
    /// to at least `floor` (`> 0`) to be interior.
    ///
    /// # Errors
    /// [`BandedQpError::Length`] or [`BandedQpError::NotFinite`] on bad input.
    pub fn set_start(&mut self, x: &[f64], y: &[f64], floor: f64) -> Result<(), BandedQpError> {
        for (what, got, expected) in [("x", x.len(), self.n), ("y", y.len(), self.m)] {
            if got != expected {
                return Err(BandedQpError::Length {
                    what,
                    got,
                    expected,
                });
            }
        }
        for (what, v) in [("x", x), ("y", y), ("floor", std::slice::from_ref(&floor))] {
            if let Some(index) = first_non_finite(v) {
                return Err(BandedQpError::NotFinite { what, index });
            }
        }
        self.start_x.copy_from_slice(x);
        self.start_y.copy_from_slice(y);
        self.start_floor = Some(floor.max(f64::MIN_POSITIVE));
        Ok(())
    }

    /// Sets the tolerance of the following solves ([`BandedQpSettings::tolerance`]; the
    /// reduced tolerance is kept at least as loose). Ignored unless finite and `> 0`.
    pub fn set_tolerance(&mut self, tolerance: f64) {
        if tolerance.is_finite() && tolerance > 0.0 {
            self.settings.tolerance = tolerance;
        }
    }

    /// The tolerance of the following solves.
    pub fn tolerance(&self) -> f64 {
        self.settings.tolerance
    }

    /// Interior-point iterations of the last solve (an active-set guess counts as one).
    pub fn iterations(&self) -> u32 {
        self.iterations
    }

    /// Whether the last solve was answered by the active-set guess
    /// ([`BandedQpSettings::active_set_guess`]) without interior-point iterations.
    pub fn guess_accepted(&self) -> bool {
        self.guess_accepted
    }

    /// `out[r] = (A v)_r` for the rows `r` in `rows` (row-compressed copy of this solve).
    fn a_mul_rows(&self, v: &[f64], out: &mut [f64], rows: std::ops::Range<usize>) {
        for r in rows {
            out[r] = row_dot(&self.a_rowptr, &self.a_colidx, &self.a_csr, v, r);
        }
    }

    /// `(A_I^T t)_c` for the inequality rows' `t` in `t_m` (column-compressed copy of `A_I`).
    #[inline(always)]
    fn ai_t_dot(&self, c: usize) -> f64 {
        let range = self.ai_colptr[c]..self.ai_colptr[c + 1];
        self.ai_rowval[range.clone()]
            .iter()
            .zip(&self.ai_val[range])
            .map(|(&r, &v)| v * self.t_m[r])
            .sum()
    }

    /// `out = P v` (both triangles, row-compressed copy of this solve).
    fn p_mul(&self, v: &[f64], out: &mut [f64]) {
        for (r, o) in out.iter_mut().enumerate() {
            *o = row_dot(&self.p_rowptr, &self.p_colidx, &self.p_csr, v, r);
        }
    }

    /// `out += A^T v`.
    fn at_mul_add(colptr: &[usize], rowval: &[usize], a: &[f64], v: &[f64], out: &mut [f64]) {
        for (c, o) in out.iter_mut().enumerate() {
            let mut acc = 0.0;
            for k in colptr[c]..colptr[c + 1] {
                acc += a[k] * v[rowval[k]];
            }
            *o += acc;
        }
    }

    /// Writes the W-independent part of the KKT matrix (`P + delta I`, `A_E`, `-eps I`) and
    /// the row-compressed copies of `P` and `A`.
    fn assemble_base(&mut self, p: &[f64], a: &[f64]) {
        let base = &mut self.base;
        base.fill(0.0);
        for (&idx, &v) in self.p_idx.iter().zip(p) {
            base[idx] += v;
        }
        for (idx, &v) in self.ae_idx.iter().zip(a) {
            if let Some(idx) = *idx {
                base[idx] += v;
            }
        }
        let reg = self.settings.regularisation;
        for i in 0..self.n + self.ne {
            base[self.diag_idx[i]] += self.sign[self.perm[i]] * reg;
        }
        for (v, &k) in self.a_csr.iter_mut().zip(&self.a_src) {
            *v = a[k];
        }
        for (v, &k) in self.p_csr.iter_mut().zip(&self.p_src) {
            *v = p[k];
        }
        for (v, &k) in self.ai_val.iter_mut().zip(&self.ai_src) {
            *v = a[k];
        }
    }

    /// Factorises the KKT matrix at the current `w`.
    fn factor(&mut self, a: &[f64]) -> bool {
        let values = self.kkt.values();
        values.copy_from_slice(&self.base);
        for &(idx, ka, kb, r) in &self.pairs {
            values[idx] += self.w[r] * a[ka] * a[kb];
        }
        let reg = self.settings.regularisation;
        match self.kkt.factor(&self.sign, 1e-3 * reg, reg.sqrt()) {
            Some(replaced) => {
                self.replaced_pivots = replaced;
                true
            }
            None => false,
        }
    }

    /// `kv = K v` for the unregularised KKT matrix at the current `w` (natural order), `v`
    /// in `sol`.
    fn kkt_mul(&mut self, a: &[f64]) {
        let (n, ne, m) = (self.n, self.ne, self.m);
        let mut kv = std::mem::take(&mut self.kv);
        let mut tmp_m = std::mem::take(&mut self.tmp_m);
        let (vx, vy) = self.sol.split_at(n);
        let (kx, ky) = kv.split_at_mut(n);
        self.p_mul(vx, kx);
        self.a_mul_rows(vx, &mut tmp_m, 0..m);
        ky.copy_from_slice(&tmp_m[..ne]);
        tmp_m[..ne].copy_from_slice(vy);
        for (t, &w) in tmp_m[ne..].iter_mut().zip(&self.w[ne..]) {
            *t *= w;
        }
        Self::at_mul_add(&self.a_colptr, &self.a_rowval, a, &tmp_m, kx);
        self.kv = kv;
        self.tmp_m = tmp_m;
    }

    /// Solves `K sol = rhs` (natural order) with the current factorisation and refinement.
    fn kkt_solve(&mut self, a: &[f64], refine: bool) {
        let dim = self.n + self.ne;
        for i in 0..dim {
            self.perm_buf[self.perm[i]] = self.rhs[i];
        }
        self.kkt.solve(&mut self.perm_buf);
        for i in 0..dim {
            self.sol[i] = self.perm_buf[self.perm[i]];
        }
        if !refine {
            return;
        }
        let scale = 1.0 + self.rhs.iter().fold(0.0f64, |acc, v| acc.max(v.abs()));
        let mut last_err = f64::INFINITY;
        for _ in 0..self.settings.refinement_steps {
            self.kkt_mul(a);
            let mut err = 0.0f64;
            for i in 0..dim {
                self.res[i] = self.rhs[i] - self.kv[i];
                err = err.max(self.res[i].abs());
            }
            // Stop when accurate, or when refinement no longer helps (rounding level).
            if err <= 1e-13 * scale || err > 0.5 * last_err {
                break;
            }
            last_err = err;
            for i in 0..dim {
                self.perm_buf[self.perm[i]] = self.res[i];
            }
            self.kkt.solve(&mut self.perm_buf);
            for i in 0..dim {
                self.sol[i] += self.perm_buf[self.perm[i]];
            }
        }
    }

    /// Newton direction for the complementarity target in `rc` (`rc_j = s_j y_j - target`,
    /// inequality rows): writes `dx`, `dy` (all rows) and `ds`, and returns the largest step
    /// `alpha <= 1` with `s + alpha ds >= 0` and `y_I + alpha dy_I >= 0`.
    fn direction(&mut self, a: &[f64], refine: bool) -> f64 {
        let (n, ne, m) = (self.n, self.ne, self.m);
        // t_j = (y_j rp_j - rc_j) / s_j on the inequality rows (zero on the equality rows,
        // never written).
        for ((((t, &y), &rp), &rc), &s) in self.t_m[ne..]
            .iter_mut()
            .zip(&self.y[ne..])
            .zip(&self.rp[ne..])
            .zip(&self.rc[ne..])
            .zip(&self.s[ne..])
        {
            *t = (y * rp - rc) / s;
        }
        // rhs_x = -rd - A_I^T t
        for c in 0..n {
            let r = -self.rd[c] - self.ai_t_dot(c);
            self.rhs[c] = r;
            self.perm_buf[self.perm[c]] = r;
        }
        for j in 0..ne {
            let r = -self.rp[j];
            self.rhs[n + j] = r;
            self.perm_buf[self.perm[n + j]] = r;
        }
        if refine {
            self.kkt_solve(a, true);
            self.dx.copy_from_slice(&self.sol[..n]);
            self.dy[..ne].copy_from_slice(&self.sol[n..]);
        } else {
            // The right-hand side is already in place: solve and read the step directly.
            self.kkt.solve(&mut self.perm_buf);
            for (d, &p) in self.dx.iter_mut().zip(&self.perm[..n]) {
                *d = self.perm_buf[p];
            }
            for (d, &p) in self.dy[..ne].iter_mut().zip(&self.perm[n..]) {
                *d = self.perm_buf[p];
            }
        }
        for j in ne..m {
            let adx = row_dot(&self.a_rowptr, &self.a_colidx, &self.a_csr, &self.dx, j);
            self.dy[j] = self.w[j] * adx + self.t_m[j];
            self.ds[j] = -self.rp[j] - adx;
        }
        let alpha = ratio_test(1.0, &self.s[ne..], &self.ds[ne..]);
        ratio_test(alpha, &self.y[ne..], &self.dy[ne..])
    }

    fn check_inputs(
        &self,
        p: &[f64],
        a: &[f64],
        q: &[f64],
        b: &[f64],
    ) -> Result<(), BandedQpError> {
        for (what, got, expected) in [
            ("P values", p.len(), self.p_rowval.len()),
            ("A values", a.len(), self.a_rowval.len()),
            ("q", q.len(), self.n),
            ("b", b.len(), self.m),
        ] {
            if got != expected {
                return Err(BandedQpError::Length {
                    what,
                    got,
                    expected,
                });
            }
        }
        for (what, v) in [("P values", p), ("A values", a), ("q", q), ("b", b)] {
            if let Some(index) = first_non_finite(v) {
                return Err(BandedQpError::NotFinite { what, index });
            }
        }
        Ok(())
    }

    /// CVXOPT's start: the QP with the inequalities penalised quadratically (`W = I`), its
    /// slacks and multipliers shifted into the interior. `false` on a failed factorisation.
    fn default_start(&mut self, a: &[f64], q: &[f64], b: &[f64]) -> bool {
        let (n, ne, m) = (self.n, self.ne, self.m);
        let mi = m - ne;
        // Start: W = I, rhs = (-q + A_I^T b_I, b_E).
        for j in 0..m {
            self.w[j] = if j < ne { 0.0 } else { 1.0 };
            self.tmp_m[j] = if j < ne { 0.0 } else { b[j] };
        }
        for (i, v) in self.tmp_n.iter_mut().enumerate() {
            *v = -q[i];
        }
        Self::at_mul_add(
            &self.a_colptr,
            &self.a_rowval,
            a,
            &self.tmp_m,
            &mut self.tmp_n,
        );
        self.rhs[..n].copy_from_slice(&self.tmp_n);
        self.rhs[n..].copy_from_slice(&b[..ne]);
        if !self.factor(a) {
            return false;
        }
        self.kkt_solve(a, true);
        self.x.copy_from_slice(&self.sol[..n]);
        self.y[..ne].copy_from_slice(&self.sol[n..]);
        self.s[..ne].fill(0.0);
        for j in ne..m {
            let ax = row_dot(&self.a_rowptr, &self.a_colidx, &self.a_csr, &self.x, j);
            self.y[j] = ax - b[j];
            self.s[j] = -self.y[j];
        }
        if mi > 0 {
            let min_s = self.s[ne..]
                .iter()
                .fold(f64::INFINITY, |acc, &v| acc.min(v));
            let min_y = self.y[ne..]
                .iter()
                .fold(f64::INFINITY, |acc, &v| acc.min(v));
            let shift_s = if min_s < 1e-8 { 1.0 - min_s } else { 0.0 };
            let shift_y = if min_y < 1e-8 { 1.0 - min_y } else { 0.0 };
            for j in ne..m {
                self.s[j] += shift_s;
                self.y[j] += shift_y;
            }
        }

        true
    }

    /// Residuals `rd = P x + q + A^T y` and `rp = A x + s - b` at the current iterate, and the
    /// norms and products of the convergence test, in one pass over the variables and one
    /// over the rows.
    fn residual_pass(&mut self, a: &[f64], q: &[f64], b: &[f64]) -> Pass {
        let (mut aty_norm, mut rd_norm, mut px_norm, mut x_norm) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
        let (mut xpx, mut qx) = (0.0, 0.0);
        for c in 0..self.n {
            let mut aty = 0.0;
            for k in self.a_colptr[c]..self.a_colptr[c + 1] {
                aty += a[k] * self.y[self.a_rowval[k]];
            }
            let pxc = row_dot(&self.p_rowptr, &self.p_colidx, &self.p_csr, &self.x, c);
            let xc = self.x[c];
            let rd = (q[c] + pxc) + aty;
            self.rd[c] = rd;
            aty_norm = aty_norm.max(aty.abs());
            rd_norm = rd_norm.max(rd.abs());
            px_norm = px_norm.max(pxc.abs());
            x_norm = x_norm.max(xc.abs());
            xpx += xc * pxc;
            qx += q[c] * xc;
        }
        let (mut bty, mut gap, mut y_norm, mut rp_norm) = (0.0, 0.0, 0.0f64, 0.0f64);
        for j in 0..self.m {
            let ax = row_dot(&self.a_rowptr, &self.a_colidx, &self.a_csr, &self.x, j);
            let (sj, yj) = (self.s[j], self.y[j]);
            let rp = ax + (sj - b[j]);
            self.rp[j] = rp;
            bty += b[j] * yj;
            gap += sj * yj;
            y_norm = y_norm.max(yj.abs());
            rp_norm = rp_norm.max(rp.abs());
        }
        Pass {
            rd_norm,
            rp_norm,
            gap,
            pobj: 0.5 * xpx + qx,
            aty_norm,
            px_norm,
            x_norm,
            y_norm,
            bty,
        }
    }

    /// The active-set guess of a warm-started solve: takes the inequality rows whose start
    /// multiplier exceeds their start slack as active, solves the equality-constrained QP with
    /// those rows held at equality (rows `E` and the guessed ones; the others dropped) and
    /// accepts its solution when it passes the interior point's own convergence test at the
    /// current tolerance, with the dropped rows' slacks `b - A x` and the held rows'
    /// multipliers clipped to be non-negative. Then `(x, y, s)` is a KKT point of the QP to
    /// the same tolerance as an interior-point solution (primal and dual feasible,
    /// complementarity), and `true` is returned; otherwise the iterate is left for the caller
    /// to overwrite.
    ///
    /// The held rows enter the reduced KKT matrix as `W_j a_j a_j^T` with a large
    /// `W_j = 1e8 (1 + |P|_diag) / |a_j|^2` (a penalty whose error `y_j / W_j` in the row is
    /// removed by refinement: each correction solves the penalised system for the residuals
    /// of the exact equality-constrained KKT system, so the error contracts by about
    /// `1 / W_j` per step) until the residuals are a tenth of the tolerance (see the code for
    /// the scale). The test's row terms are then updated for the clipped slacks without a new pass
    /// (unless a multiplier was clipped). One factorisation and two or three solves and
    /// passes, about the cost of one
    /// interior-point iteration; on the closed-loop MPC QPs the active set of the previous
    /// solution is usually right, and the 4–5 interior-point iterations are saved.
    fn try_active_set(
        &mut self,
        a: &[f64],
        q: &[f64],
        b: &[f64],
        q_norm: f64,
        b_norm: f64,
    ) -> bool {
        let (n, ne, m) = (self.n, self.ne, self.m);
        let tol = self.settings.tolerance;
        // The diagonal scale of P, for W.
        let mut p_diag = 0.0f64;
        for c in 0..n {
            for k in self.p_rowptr[c]..self.p_rowptr[c + 1] {
                if self.p_colidx[k] == c {
                    p_diag = p_diag.max(self.p_csr[k].abs());
                }
            }
        }
        let penalty = 1e8 * (1.0 + p_diag);
        // The held and equality rows' right-hand sides, the scale of the refinement's test.
        let mut b_held = b[..ne].iter().fold(0.0f64, |acc, v| acc.max(v.abs()));
        for j in ne..m {
            let ax = row_dot(
                &self.a_rowptr,
                &self.a_colidx,
                &self.a_csr,
                &self.start_x,
                j,
            );
            let range = self.a_rowptr[j]..self.a_rowptr[j + 1];
            let norm2: f64 = self.a_csr[range].iter().map(|v| v * v).sum();
            let active = self.start_y[j] > b[j] - ax && norm2 > 0.0;
            self.w[j] = if active { penalty / norm2 } else { 0.0 };
            if active {
                b_held = b_held.max(b[j].abs());
            }
        }
        if !self.factor(a) {
            return false;
        }
        // From x = 0, y = 0, s = 0: rd = q, rp = -b.
        self.x.fill(0.0);
        self.y.fill(0.0);
        self.s.fill(0.0);
        self.rd.copy_from_slice(q);
        for (rp, &bj) in self.rp.iter_mut().zip(b) {
            *rp = -bj;
        }
        let mut last = f64::INFINITY;
        // The pass at the current `x` (none after a correction).
        let mut pass = None;
        for step in 0..=self.settings.refinement_steps {
            if step > 0 {
                let p = self.residual_pass(a, q, b);
                if !p.finite() {
                    return false;
                }
                // Refinement error on the held and equality rows (the dropped rows' rp is
                // their slack), against a tenth of the tolerance relative to those rows' own
                // right-hand sides: the convergence test's bound `1 + max(|b|, |x|)` would
                // accept the first solve's residual `eps |y_E|` from the static
                // regularisation (~1e-8 on the dynamics rows of a DLC step, where |x| is a
                // position of 100 m), which the SQP step then carries as a constraint
                // violation at its own tolerance; the interior point's answers are far more
                // accurate than its test demands.
                let mut rp_held = 0.0f64;
                for j in 0..m {
                    if j < ne || self.w[j] > 0.0 {
                        rp_held = rp_held.max(self.rp[j].abs());
                    }
                }
                let done = rp_held <= 0.1 * tol * (1.0 + b_held)
                    && p.rd_norm <= 0.1 * tol * (1.0 + q_norm.max(p.px_norm).max(p.aty_norm));
                let err = p.rd_norm.max(rp_held);
                pass = Some(p);
                if done || err > 0.5 * last {
                    break;
                }
                last = err;
            }
            self.guess_correction();
            pass = None;
        }
        let mut pass = match pass {
            Some(p) => p,
            None => {
                let p = self.residual_pass(a, q, b);
                if !p.finite() {
                    return false;
                }
                p
            }
        };
        // Clip to a point of the interior point's cone: the dropped rows' slacks `b - A x`
        // (violations stay in `rp`), the held rows' multipliers non-negative. Unless a
        // multiplier was clipped, `x` and `A^T y` are unchanged, so only the row terms of the
        // convergence test change and are updated here; else a new pass.
        let mut clipped = false;
        let (mut gap, mut rp_norm) = (0.0, 0.0f64);
        for j in 0..ne {
            rp_norm = rp_norm.max(self.rp[j].abs());
        }
        for j in ne..m {
            let sj = (-self.rp[j]).max(0.0);
            self.s[j] = sj;
            self.rp[j] += sj;
            rp_norm = rp_norm.max(self.rp[j].abs());
            if self.w[j] > 0.0 {
                if self.y[j] < 0.0 {
                    self.y[j] = 0.0;
                    clipped = true;
                }
                gap += sj * self.y[j];
            }
        }
        if clipped {
            pass = self.residual_pass(a, q, b);
        } else {
            pass.rp_norm = rp_norm;
            pass.gap = gap;
        }
        pass.finite() && pass.within(tol, q_norm, b_norm)
    }

    /// One correction of [`BandedQp::try_active_set`] for the residuals in `rd`, `rp` (with
    /// `s = 0`): the penalised system's step, added to `x` and `y`.
    fn guess_correction(&mut self) {
        let (n, ne, m) = (self.n, self.ne, self.m);
        for j in ne..m {
            self.t_m[j] = self.w[j] * self.rp[j];
        }
        for c in 0..n {
            self.perm_buf[self.perm[c]] = -self.rd[c] - self.ai_t_dot(c);
        }
        for j in 0..ne {
            self.perm_buf[self.perm[n + j]] = -self.rp[j];
        }
        self.kkt.solve(&mut self.perm_buf);
        for c in 0..n {
            self.dx[c] = self.perm_buf[self.perm[c]];
            self.x[c] += self.dx[c];
        }
        for j in 0..ne {
            self.y[j] += self.perm_buf[self.perm[n + j]];
        }
        for j in ne..m {
            if self.w[j] > 0.0 {
                let adx = row_dot(&self.a_rowptr, &self.a_colidx, &self.a_csr, &self.dx, j);
                self.y[j] += self.w[j] * adx + self.t_m[j];
            }
        }
    }

    /// Solves the QP with values `p` (of the `P` structure), `a` (of the `A` structure), `q`
    /// and `b`. The solution is in [`BandedQp::x`], [`BandedQp::y`], [`BandedQp::s`].
    ///
    /// # Errors
    /// [`BandedQpError::Length`] or [`BandedQpError::NotFinite`] on bad input.
    pub fn solve(
        &mut self,
        p: &[f64],
        a: &[f64],
        q: &[f64],
        b: &[f64],
    ) -> Result<BandedQpStatus, BandedQpError> {
        self.check_inputs(p, a, q, b)?;
        let (ne, m) = (self.ne, self.m);
        let mi = m - ne;
        let tol = self.settings.tolerance;
        self.iterations = 0;
        self.guess_accepted = false;
        self.assemble_base(p, a);

        let q_norm = q.iter().fold(0.0f64, |acc, v| acc.max(v.abs()));
        let b_norm = b.iter().fold(0.0f64, |acc, v| acc.max(v.abs()));
        if let Some(floor) = self.start_floor.take() {
            if self.settings.active_set_guess {
                self.iterations = 1;
                self.guess_accepted = self.try_active_set(a, q, b, q_norm, b_norm);
                if self.guess_accepted {
                    return Ok(BandedQpStatus::Solved);
                }
            }
            self.x.copy_from_slice(&self.start_x);
            self.y.copy_from_slice(&self.start_y);
            self.s[..ne].fill(0.0);
            for j in ne..m {
                let ax = row_dot(&self.a_rowptr, &self.a_colidx, &self.a_csr, &self.x, j);
                self.s[j] = (b[j] - ax).max(floor);
                self.y[j] = self.y[j].max(floor);
            }
        } else if !self.default_start(a, q, b) {
            return Ok(BandedQpStatus::NumericalError);
        }
        loop {
            let pass = self.residual_pass(a, q, b);
            if !pass.finite() {
                return Ok(BandedQpStatus::NumericalError);
            }
            let within = |tol: f64| pass.within(tol, q_norm, b_norm);
            if within(tol) {
                return Ok(BandedQpStatus::Solved);
            }
            let (y_norm, bty, aty_norm, x_norm, gap) =
                (pass.y_norm, pass.bty, pass.aty_norm, pass.x_norm, pass.gap);
            let failed = if within(self.settings.reduced_tolerance.max(tol)) {
                BandedQpStatus::AlmostSolved
            } else {
                BandedQpStatus::NumericalError
            };
            // Farkas: A^T y ~ 0 with b^T y < 0 among large multipliers.
            if y_norm > 1e6 * (1.0 + q_norm)
                && bty < 0.0
                && aty_norm * (1.0 + x_norm) <= 1e-6 * -bty
            {
                return Ok(BandedQpStatus::Infeasible);
            }
            if self.iterations >= self.settings.max_iterations {
                return Ok(if failed == BandedQpStatus::AlmostSolved {
                    failed
                } else {
                    BandedQpStatus::MaxIterations
                });
            }
            self.iterations += 1;
            let mu = if mi > 0 { gap / mi as f64 } else { 0.0 };
            // Predictor.
            for (((w, rc), &sj), &yj) in self.w[ne..]
                .iter_mut()
                .zip(&mut self.rc[ne..])
                .zip(&self.s[ne..])
                .zip(&self.y[ne..])
            {
                *w = yj / sj;
                *rc = sj * yj;
            }
            if !self.factor(a) {
                return Ok(failed);
            }
            // The static regularisation changes the step only at rounding level (the
            // iteration converges on the true residuals anyway): refinement only after
            // pivots were replaced. Measured on the DLC QPs: same iteration counts, 20 %
            // less time per QP than refining every solve.
            let refine = self.replaced_pivots > 0;
            let alpha_aff = self.direction(a, refine);
            // Corrector: the target sigma mu, and the second-order term ds_aff dy_aff.
            let mut sigma = 0.0;
            if mi > 0 {
                let gap_aff: f64 = (self.s[ne..].iter().zip(&self.ds[ne..]))
                    .zip(self.y[ne..].iter().zip(&self.dy[ne..]))
                    .map(|((&s, &ds), (&y, &dy))| (s + alpha_aff * ds) * (y + alpha_aff * dy))
                    .sum();
                sigma = (gap_aff / gap).clamp(0.0, 1.0).powi(3);
            }
            for ((rc, (&s, &ds)), (&y, &dy)) in self.rc[ne..]
                .iter_mut()
                .zip(self.s[ne..].iter().zip(&self.ds[ne..]))
                .zip(self.y[ne..].iter().zip(&self.dy[ne..]))
            {
                *rc = s * y + ds * dy - sigma * mu;
            }
            let alpha = (0.99 * self.direction(a, refine)).min(1.0);
            if alpha.is_nan()
                || alpha <= 0.0
                || self.dx.iter().chain(&self.dy).any(|v| !v.is_finite())
            {
                return Ok(failed);
            }
            for (x, &dx) in self.x.iter_mut().zip(&self.dx) {
                *x += alpha * dx;
            }
            for (y, &dy) in self.y[..ne].iter_mut().zip(&self.dy[..ne]) {
                *y += alpha * dy;
            }
            for ((s, y), (&ds, &dy)) in (self.s[ne..].iter_mut().zip(&mut self.y[ne..]))
                .zip(self.ds[ne..].iter().zip(&self.dy[ne..]))
            {
                // In exact arithmetic the step keeps 1 % of each slack and multiplier;
                // rounding must not take them to zero.
                let y_new = *y + alpha * dy;
                *s = (*s + alpha * ds).max(1e-4 * *s);
                *y = y_new.max(1e-4 * (y_new - alpha * dy));
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Column-compressed structure and values from `(row, col, value)` triplets.
    fn csc(ncols: usize, mut t: Vec<(usize, usize, f64)>) -> (Vec<usize>, Vec<usize>, Vec<f64>) {
        t.sort_by_key(|&(r, c, _)| (c, r));
        let mut colptr = vec![0; ncols + 1];
        for &(_, c, _) in &t {
            colptr[c + 1] += 1;
        }
        for c in 0..ncols {
            colptr[c + 1] += colptr[c];
        }
        let rows = t.iter().map(|e| e.0).collect();
        let vals = t.iter().map(|e| e.2).collect();
        (colptr, rows, vals)
    }

    /// A stage-structured QP: `x_k = (z_k, u_k)`, dynamics `z_{k+1} = 0.9 z_k + 0.1 u_k`,
    /// `z_0 = 1`, box `|u_k| <= 0.3`, cost pulling `z` to 2 with a rate term on `u`; with
    /// `arrow`, a weak coupling of every variable to the first one as well.
    #[allow(clippy::type_complexity)]
    fn stage_qp(
        stages: usize,
        arrow: bool,
    ) -> (
        usize,
        usize,
        usize,
        (Vec<usize>, Vec<usize>, Vec<f64>),
        (Vec<usize>, Vec<usize>, Vec<f64>),
        Vec<f64>,
        Vec<f64>,
    ) {
        let n = 2 * stages;
        let mut p = Vec::new();
        for k in 0..stages {
            p.push((2 * k, 2 * k, 1.0));
            p.push((2 * k + 1, 2 * k + 1, 0.2));
            if k + 1 < stages {
                p.push((2 * k + 1, 2 * k + 3, -0.1));
            }
        }
        if arrow {
            for c in 2..n {
                p.push((0, c, 1e-3));
            }
        }
        let mut a = vec![(0, 0, 1.0)];
        let mut b = vec![1.0];
        for k in 0..stages - 1 {
            let r = b.len();
            a.extend([(r, 2 * k + 2, 1.0), (r, 2 * k, -0.9), (r, 2 * k + 1, -0.1)]);
            b.push(0.0);
        }
        let ne = b.len();
        for k in 0..stages {
            let r = b.len();
            a.extend([(r, 2 * k + 1, 1.0), (r + 1, 2 * k + 1, -1.0)]);
            b.extend([0.3, 0.3]);
        }
        let m = b.len();
        let q = (0..n)
            .map(|i| if i % 2 == 0 { -2.0 } else { 0.0 })
            .collect();
        (n, m, ne, csc(n, p), csc(n, a), q, b)
    }

    fn setup(stages: usize, arrow: bool, force_profile: bool) -> (BandedQp, BandedQpStatus) {
        let (n, m, ne, p, a, q, b) = stage_qp(stages, arrow);
        let mut qp = BandedQp::build(
            n,
            m,
            ne,
            &p.0,
            &p.1,
            &a.0,
            &a.1,
            BandedQpSettings::default(),
            force_profile,
        )
        .unwrap();
        let status = qp.solve(&p.2, &a.2, &q, &b).unwrap();
        (qp, status)
    }

    #[test]
    fn band_and_envelope_kernels_give_the_same_solution() {
        let (band, st_band) = setup(30, false, false);
        let (profile, st_profile) = setup(30, false, true);
        assert!(matches!(band.kkt, Kkt::Band(_)));
        assert!(matches!(profile.kkt, Kkt::Envelope(_)));
        assert_eq!(st_band, BandedQpStatus::Solved);
        assert_eq!(st_profile, BandedQpStatus::Solved);
        assert_eq!(band.iterations(), profile.iterations());
        let dx = band
            .x()
            .iter()
            .zip(profile.x())
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(dx <= 1e-12, "|x_band - x_profile| = {dx:e}");
        // Some box rows are active: the test exercises the inequality path.
        assert!(band.s().iter().skip(30).any(|&s| s < 1e-6));
    }

    #[test]
    fn an_arrow_envelope_takes_the_envelope_kernel() {
        let (arrow, st) = setup(40, true, false);
        assert!(matches!(arrow.kkt, Kkt::Envelope(_)));
        assert_eq!(st, BandedQpStatus::Solved);
        // Same structure without the arrow: the band kernel.
        let (plain, _) = setup(40, false, false);
        assert!(matches!(plain.kkt, Kkt::Band(_)));
        assert!(arrow.bandwidth() > 64 && plain.bandwidth() < 12);
    }
}
