//! Sparse symmetric *indefinite* LDLᵀ with exact inertia, for KKT matrices `[H Jᵀ; J −C]`
//! (H possibly indefinite, C ≥ 0 diagonal, often 0). Pure Rust; corridor-ipopt hands it to
//! Ipopt as MA27 (`LinearSolver::Ldl`).
//!
//! # Algorithm
//!
//! * **Static pivots.** A row whose diagonal is (numerically) zero — `|a_ii| ≤ pair_tolerance ·
//!   max_j |a_ij|`, e.g. a constraint row of a KKT matrix — is paired with a neighbour by a greedy
//!   matching on `|a_ij|` (largest first), giving a 2×2 pivot `[[h, a], [a, 0]]` with
//!   `det = −a² ≠ 0`. Every other row is a 1×1 pivot. There is no numerical pivoting during the
//!   factorisation: the pivots are fixed by the pairing and the ordering.
//! * **Ordering.** AMD (the `amd` crate) on the graph with each pair compressed to one node; a
//!   pair's two rows are adjacent in the order.
//! * **Symbolic.** The elimination tree of the pivot blocks and the column counts of L
//!   (QDLDL's algorithm on blocks; both columns of a 2×2 block share one row pattern).
//! * **Numeric.** Up-looking block LDLᵀ (row by row, a sparse triangular solve along the
//!   elimination tree per block row); L is unit lower triangular with identity 2×2 diagonal
//!   blocks, D block diagonal. No allocation: all storage is sized by the symbolic phase.
//! * **Scaling.** Symmetric ∞-norm equilibration (`S A S`, a few Ruiz rounds) before the
//!   factorisation: the tolerances below then act on a matrix whose rows have comparable scale
//!   (an interior-point KKT matrix's barrier terms span many orders near the solution). The
//!   inertia of `S A S` is that of `A`.
//! * **Failure = singular.** A 1×1 pivot with `|d| ≤ zero_pivot · max|a_ij|` (of the scaled
//!   matrix), a 2×2 pivot with
//!   `|det| ≤ (zero_pivot · max|a_ij|)²`, or an entry of L larger than `1 / pivot_tolerance`
//!   (default 1e12) ends the factorisation with [`LdlError::Singular`]. Ipopt then
//!   regularises the matrix and retries. The growth bound is deliberately loose and *not*
//!   MA27's threshold `CNTL(1)` = 1e-8: a bound of 1e8 reported matrices singular that MUMPS
//!   factorises fine, and Ipopt's regularisation then stalled a closed loop; iterative
//!   refinement recovers the accuracy that large L entries cost
//!   (`docs/measurements/linear-solvers.md`, "The growth bound of the static pivots"). The
//!   Ipopt adapter maps `CNTL(1)` to the number of refinement steps instead.
//! * **Inertia** = the signs of the D blocks (a 2×2 block: `det < 0` → one of each, else both
//!   with the sign of its trace). By Sylvester's law this is the inertia of the matrix when the
//!   factorisation succeeds.
//! * **Solve** with up to [`Settings::max_refinement_steps`] steps of iterative refinement
//!   against the stored matrix, taken while the componentwise backward error
//!   `max_i |r_i| / (|A||x| + |b|)_i` is above `2ε` and at least halves per step.
//!
//! Why static pivots: the KKT matrices of an interior-point method have the same pattern in every
//! iteration and a structure (zero diagonal exactly on the constraint rows) that a value-based
//! pairing captures; Ipopt's inertia correction regularises whenever a static pivot fails. The
//! ordering is kept while the pairing stays acceptable for new values (see [`Ldl::factor`]), so a
//! refactorisation costs the scatter and the numeric phase only.
//!
//! Triplet input follows MA27: 0-based `(row, col, value)` entries of either triangle; entries at
//! `(i, j)` and `(j, i)` and repeated entries are summed.
//!
//! ```
//! use corridor_ldl::{Ldl, Settings};
//! // [[2, 1], [1, 0]]: a KKT matrix with one constraint row.
//! let (rows, cols, vals) = (vec![0, 1, 1], vec![0, 0, 1], vec![2.0, 1.0, 0.0]);
//! let mut ldl = Ldl::new(2, &rows, &cols, &vals, Settings::default()).unwrap();
//! let inertia = ldl.factor(&vals).unwrap();
//! assert_eq!((inertia.positive, inertia.negative), (1, 1));
//! let mut b = vec![3.0, 1.0];
//! ldl.solve(&mut b).unwrap();
//! assert!((b[0] - 1.0).abs() < 1e-14 && (b[1] - 1.0).abs() < 1e-14);
//! ```
#![forbid(unsafe_code)]

mod numeric;
mod symbolic;

pub use numeric::FactorView;
use symbolic::Symbolic;

/// What went wrong in an analysis, factorisation or solve.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum LdlError {
    /// A triplet index is not below the dimension.
    #[error("entry {entry} at ({row}, {col}) is out of range for dimension {n}")]
    IndexOutOfRange {
        /// Index of the triplet.
        entry: usize,
        /// Its row (0-based).
        row: usize,
        /// Its column (0-based).
        col: usize,
        /// The dimension.
        n: usize,
    },
    /// A matrix value is NaN or infinite.
    #[error("entry {entry} at ({row}, {col}) is not finite")]
    NotFinite {
        /// Index of the triplet.
        entry: usize,
        /// Its row (0-based).
        row: usize,
        /// Its column (0-based).
        col: usize,
    },
    /// An array has the wrong length.
    #[error("{what}: expected length {expected}, got {got}")]
    LengthMismatch {
        /// Which array.
        what: &'static str,
        /// The length it must have.
        expected: usize,
        /// The length it has.
        got: usize,
    },
    /// The dimension or the factor is too large for 32-bit indices.
    #[error("dimension {n} (or its factor) is too large for 32-bit indices")]
    TooLarge {
        /// The dimension.
        n: usize,
    },
    /// A partner array is not a symmetric pairing.
    #[error("partner array is not a symmetric pairing at row {row}")]
    BadPairing {
        /// The first offending row.
        row: usize,
    },
    /// A permutation is not one, or splits a 2×2 pair.
    #[error("invalid permutation (or a 2x2 pair not adjacent) at position {position}")]
    BadPermutation {
        /// The first offending position.
        position: usize,
    },
    /// AMD refused the graph.
    #[error("AMD ordering failed: {0}")]
    Ordering(String),
    /// A pivot failed (zero, tiny, or too much growth in L): the matrix is singular or too
    /// ill-conditioned for the static pivot order.
    #[error("singular pivot at position {position} of the pivot order ({rank} pivots accepted)")]
    Singular {
        /// Position (in the pivot order) of the failed pivot.
        position: usize,
        /// Pivots accepted before it.
        rank: usize,
    },
    /// [`Ldl::solve`] before a successful [`Ldl::factor`].
    #[error("no factorisation to solve with")]
    NotFactored,
    /// Flat factor storage (see [`Ldl::export`]) that is not what [`Ldl::export`] wrote.
    #[error("flat factor storage is corrupt or too short: {0}")]
    BadStorage(&'static str),
}

/// Numbers of positive and negative eigenvalues (a successful factorisation has no zero ones).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Inertia {
    /// Positive eigenvalues.
    pub positive: usize,
    /// Negative eigenvalues.
    pub negative: usize,
}

/// Tolerances of the factorisation (all relative, dimensionless).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Settings {
    /// Growth threshold `u`: an entry of L (of the equilibrated matrix) above `1/u` in
    /// magnitude makes the factorisation fail as singular. In `(0, 1]`; default `1e-12`.
    /// Not MA27's `CNTL(1)` (1e-8 in Ipopt): see the crate docs.
    pub pivot_tolerance: f64,
    /// A 1×1 pivot `|d| ≤ zero_pivot · max|a_ij|` is zero. Default `1e-14`.
    pub zero_pivot: f64,
    /// A row with `|a_ii| ≤ pair_tolerance · max_j |a_ij|` gets a 2×2 pivot. Default `1e-8`.
    pub pair_tolerance: f64,
    /// Iterative-refinement steps at most per solve (taken only while the residual is large).
    /// Default 2.
    pub max_refinement_steps: usize,
    /// Rounds of symmetric ∞-norm equilibration (`S A S`, Ruiz) before factorising; 0 = none.
    /// Default 3.
    pub equilibration_passes: usize,
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            pivot_tolerance: 1e-12,
            zero_pivot: 1e-14,
            pair_tolerance: 1e-8,
            max_refinement_steps: 2,
            equilibration_passes: 3,
        }
    }
}

impl Settings {
    /// Sets [`Settings::pivot_tolerance`].
    pub fn with_pivot_tolerance(mut self, u: f64) -> Self {
        self.pivot_tolerance = u;
        self
    }
    /// Sets [`Settings::zero_pivot`].
    pub fn with_zero_pivot(mut self, z: f64) -> Self {
        self.zero_pivot = z;
        self
    }
    /// Sets [`Settings::pair_tolerance`].
    pub fn with_pair_tolerance(mut self, t: f64) -> Self {
        self.pair_tolerance = t;
        self
    }
    /// Sets [`Settings::equilibration_passes`].
    pub fn with_equilibration_passes(mut self, p: usize) -> Self {
        self.equilibration_passes = p;
        self
    }
    /// Sets [`Settings::max_refinement_steps`].
    pub fn with_max_refinement_steps(mut self, s: usize) -> Self {
        self.max_refinement_steps = s;
        self
    }
}

/// A sparse LDLᵀ of one triplet pattern: analyse once, [`Ldl::factor`] and [`Ldl::solve`] often.
#[derive(Clone, Debug)]
pub struct Ldl {
    settings: Settings,
    rows: Vec<u32>,
    cols: Vec<u32>,
    sym: Symbolic,
    ax: Vec<f64>,
    li: Vec<u32>,
    lx: Vec<f64>,
    dinv: Vec<f64>,
    scale: Vec<f64>,
    work: numeric::Work,
    solve_work: Vec<f64>,
    factored: bool,
    analyses: usize,
}

/// Magic number opening the flat integer storage of [`Ldl::export`].
const MAGIC: u32 = 0x4c44_4c31; // "LDL1"
/// Header length of the flat integer storage.
const HEADER: usize = 6;

impl Ldl {
    /// Analyses the pattern of `(rows, cols)` (0-based, n × n) with the pairing chosen from
    /// `values` (see the crate docs). Does not factorise.
    pub fn new(
        n: usize,
        rows: &[u32],
        cols: &[u32],
        values: &[f64],
        settings: Settings,
    ) -> Result<Self, LdlError> {
        symbolic::check_pattern(n, rows, cols)?;
        symbolic::check_values(rows, cols, values)?;
        let partner = symbolic::pair_by_value(n, rows, cols, values, settings.pair_tolerance);
        let sym = Symbolic::analyse(n, rows, cols, &partner)?;
        Ok(Self::from_symbolic(sym, rows, cols, settings))
    }

    /// Uses a given order and pairing (e.g. stored from an earlier analysis) without AMD.
    /// `perm[k]` is the original row at position `k`; `partner[i] == i` or a symmetric pairing
    /// whose members are adjacent in `perm`.
    pub fn with_order(
        n: usize,
        rows: &[u32],
        cols: &[u32],
        perm: &[u32],
        partner: &[u32],
        settings: Settings,
    ) -> Result<Self, LdlError> {
        let sym = Symbolic::with_order(n, rows, cols, perm, partner)?;
        Ok(Self::from_symbolic(sym, rows, cols, settings))
    }

    fn from_symbolic(sym: Symbolic, rows: &[u32], cols: &[u32], settings: Settings) -> Self {
        let n = sym.n;
        let nnz_l = sym.nnz_l();
        let mut work = numeric::Work::default();
        work.resize(n);
        Ldl {
            settings,
            rows: rows.to_vec(),
            cols: cols.to_vec(),
            ax: vec![0.0; sym.ai.len()],
            li: vec![0; nnz_l],
            lx: vec![0.0; nnz_l],
            dinv: vec![0.0; 2 * n],
            scale: vec![1.0; n],
            sym,
            work,
            solve_work: vec![0.0; 4 * n],
            factored: false,
            analyses: 1,
        }
    }

    /// Factorises with new values (same pattern). When the current pairing no longer suits the
    /// values (a zero diagonal appeared on a 1×1 pivot, or a pair's coupling vanished), pairs
    /// and orders again first. Returns the inertia.
    pub fn factor(&mut self, values: &[f64]) -> Result<Inertia, LdlError> {
        self.factored = false;
        symbolic::check_values(&self.rows, &self.cols, values)?;
        let scale = self.scatter(values);
        if !numeric::pairing_acceptable(
            &self.sym,
            &self.ax,
            self.settings.pair_tolerance,
            &mut self.work,
        ) {
            let n = self.sym.n;
            let partner = symbolic::pair_by_value(
                n,
                &self.rows,
                &self.cols,
                values,
                self.settings.pair_tolerance,
            );
            let sym = Symbolic::analyse(n, &self.rows, &self.cols, &partner)?;
            let (rows, cols) = (
                std::mem::take(&mut self.rows),
                std::mem::take(&mut self.cols),
            );
            let analyses = self.analyses + 1;
            *self = Self::from_symbolic(sym, &rows, &cols, self.settings);
            self.analyses = analyses;
            let scale = self.scatter(values);
            return self.factor_scattered(scale);
        }
        self.factor_scattered(scale)
    }

    /// Factorises with the current order and pairing, whatever the values (no re-analysis).
    pub fn factor_fixed(&mut self, values: &[f64]) -> Result<Inertia, LdlError> {
        self.factored = false;
        symbolic::check_values(&self.rows, &self.cols, values)?;
        let scale = self.scatter(values);
        self.factor_scattered(scale)
    }

    /// Sums the triplets into the permuted upper triangle and equilibrates it; returns the
    /// largest scaled magnitude.
    fn scatter(&mut self, values: &[f64]) -> f64 {
        numeric::scatter(&self.sym, values, &mut self.ax);
        numeric::equilibrate(
            &self.sym,
            &mut self.ax,
            self.settings.equilibration_passes,
            &mut self.work,
            &mut self.scale,
        )
    }

    fn factor_scattered(&mut self, scale: f64) -> Result<Inertia, LdlError> {
        let inertia = numeric::factor(
            &self.sym,
            &self.ax,
            scale,
            &self.settings,
            &mut self.work,
            &mut self.li,
            &mut self.lx,
            &mut self.dinv,
        )?;
        self.factored = true;
        Ok(inertia)
    }

    /// Solves `A x = b` in place with the last factorisation.
    pub fn solve(&mut self, b: &mut [f64]) -> Result<(), LdlError> {
        if !self.factored {
            return Err(LdlError::NotFactored);
        }
        let mut work = std::mem::take(&mut self.solve_work);
        let r = self.view().solve(b, &mut work);
        self.solve_work = work;
        r
    }

    /// The factors as a borrowed view (requires a successful factorisation).
    pub fn view(&self) -> FactorView<'_> {
        FactorView {
            n: self.sym.n,
            refine: self.settings.max_refinement_steps,
            perm: &self.sym.perm,
            bsize: &self.sym.bsize,
            ap: &self.sym.ap,
            ai: &self.sym.ai,
            lp: &self.sym.lp,
            li: &self.li,
            ax: &self.ax,
            lx: &self.lx,
            dinv: &self.dinv,
            scale: &self.scale,
        }
    }

    /// Dimension.
    pub fn n(&self) -> usize {
        self.sym.n
    }
    /// Entries of L strictly below the block diagonal.
    pub fn nnz_l(&self) -> usize {
        self.sym.nnz_l()
    }
    /// Entries of the merged upper triangle of A.
    pub fn nnz_a(&self) -> usize {
        self.sym.ai.len()
    }
    /// Number of 2×2 pivots.
    pub fn num_pairs(&self) -> usize {
        self.sym.bsize.iter().filter(|&&b| b == 2).count()
    }
    /// How many times this pattern was ordered (1 + re-analyses in [`Ldl::factor`]).
    pub fn analyses(&self) -> usize {
        self.analyses
    }
    /// The pivot order: position `k` holds original row `perm()[k]`.
    pub fn perm(&self) -> &[u32] {
        &self.sym.perm
    }
    /// The pairing: `partner()[i] == i` for a 1×1 pivot.
    pub fn partner(&self) -> &[u32] {
        &self.sym.partner
    }

    /// `(integers, reals)` that [`Ldl::export`] writes.
    pub fn flat_len(&self) -> (usize, usize) {
        flat_len(self.sym.n, self.nnz_a(), self.nnz_l())
    }

    /// Writes the factors (and the matrix, for refinement) into flat caller-owned storage —
    /// MA27's `IW`/`A` arrays in the Ipopt adapter — for [`FactorView::from_flat`].
    pub fn export(&self, ints: &mut [u32], reals: &mut [f64]) -> Result<(), LdlError> {
        if !self.factored {
            return Err(LdlError::NotFactored);
        }
        let (ni, nr) = self.flat_len();
        if ints.len() < ni || reals.len() < nr {
            return Err(LdlError::BadStorage("export storage too short"));
        }
        let n = self.sym.n;
        ints[..HEADER].copy_from_slice(&[
            MAGIC,
            n as u32,
            self.nnz_a() as u32,
            self.nnz_l() as u32,
            self.settings.max_refinement_steps.min(u32::MAX as usize) as u32,
            0,
        ]);
        let mut o = HEADER;
        for part in [
            &self.sym.perm[..],
            &self.sym.bsize,
            &self.sym.ap,
            &self.sym.ai,
            &self.sym.lp,
            &self.li,
        ] {
            ints[o..o + part.len()].copy_from_slice(part);
            o += part.len();
        }
        let mut o = 0;
        for part in [&self.ax[..], &self.lx, &self.dinv, &self.scale] {
            reals[o..o + part.len()].copy_from_slice(part);
            o += part.len();
        }
        Ok(())
    }
}

/// `(integers, reals)` of the flat storage for dimension `n`, `nnz_a` merged upper entries and
/// `nnz_l` entries of L.
pub fn flat_len(n: usize, nnz_a: usize, nnz_l: usize) -> (usize, usize) {
    (
        HEADER + n + n + (n + 1) + nnz_a + (n + 1) + nnz_l,
        nnz_a + nnz_l + 3 * n,
    )
}

impl<'a> FactorView<'a> {
    /// Reads what [`Ldl::export`] wrote; checks the header and the lengths.
    pub fn from_flat(ints: &'a [u32], reals: &'a [f64]) -> Result<Self, LdlError> {
        if ints.len() < HEADER || ints[0] != MAGIC {
            return Err(LdlError::BadStorage("missing header"));
        }
        let (n, nnz_a, nnz_l) = (ints[1] as usize, ints[2] as usize, ints[3] as usize);
        let refine = ints[4] as usize;
        let (ni, nr) = flat_len(n, nnz_a, nnz_l);
        if ints.len() < ni || reals.len() < nr {
            return Err(LdlError::BadStorage("shorter than its header says"));
        }
        let mut o = HEADER;
        let mut take = |len: usize| {
            let s = &ints[o..o + len];
            o += len;
            s
        };
        let (perm, bsize, ap, ai, lp, li) = (
            take(n),
            take(n),
            take(n + 1),
            take(nnz_a),
            take(n + 1),
            take(nnz_l),
        );
        // Indices are used unchecked by the solve's slice indexing (which panics, never reads
        // out of bounds); check the ones a corrupt store could get wrong cheaply.
        if perm.iter().any(|&p| p as usize >= n)
            || ap[n] as usize != nnz_a
            || lp[n] as usize != nnz_l
            || ai.iter().any(|&i| i as usize >= n)
            || li.iter().any(|&i| i as usize >= n)
        {
            return Err(LdlError::BadStorage("index out of range"));
        }
        Ok(FactorView {
            n,
            refine,
            perm,
            bsize,
            ap,
            ai,
            lp,
            li,
            ax: &reals[..nnz_a],
            lx: &reals[nnz_a..nnz_a + nnz_l],
            dinv: &reals[nnz_a + nnz_l..nnz_a + nnz_l + 2 * n],
            scale: &reals[nnz_a + nnz_l + 2 * n..nr],
        })
    }
}

/// The README's examples, compiled and run as doctests.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeDoctests;
