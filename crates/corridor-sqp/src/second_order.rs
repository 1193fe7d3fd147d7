//! The second-order test at a first-order point: is the Hessian of the Lagrangian positive
//! definite on the null space of the active constraints? Full SQP runs it at the end of a
//! solve ([`crate::SqpSettings::second_order`]); [`verify_second_order`] runs it on any
//! solver's solution.
//!
//! # The test and its tolerance
//!
//! Let `H` be the Hessian of the Lagrangian `f + lambda^T g` at `(x, lambda)` and `A` the
//! Jacobian of the active set: the equality rows, the inequality rows that are active
//! (within [`ACTIVE_SLACK`] of a bound, or with a multiplier above [`ACTIVE_MULTIPLIER`]
//! relative), and the unit rows of the variables at an active bound (same rule with `z`). The point passes when
//!
//! ```text
//! M = H + rho A^T A + eps I
//! ```
//!
//! is positive definite (an envelope Cholesky factorisation, `O(N)` on the multiple-shooting
//! MPC's band) for one of the penalties `rho` tried, with
//! `eps = SECOND_ORDER_TOLERANCE max(1, max_i |H_ii|)`. That is a certificate: for `p` in
//! the null space of `A`, `p^T H p + eps |p|^2 = p^T M p > 0`, so **every eigenvalue of the
//! reduced Hessian `Z^T H Z` (`Z` an orthonormal null-space basis) is above `-eps`**, which
//! is the documented tolerance. Conversely, when `Z^T H Z + eps I` is positive definite, `M`
//! is so for all large `rho` (Finsler's lemma); the penalties tried are
//! `rho_0 10^{0, 2, 4, 6}` with `rho_0 = max(1, max_i |H_ii|) / max_i (A^T A)_ii`, after the
//! caller's own first guess (the SQP's convexification penalty, which usually already
//! passes). A failure at the largest `rho` yields, from the failed pivot, a direction `p`
//! with `p^T M p <= 0`, hence `p^T H p <= -eps |p|^2 - rho |A p|^2 < 0`: negative curvature
//! of the Lagrangian, with `|A p|` small by the size of `rho`. Weakly active inequality rows
//! (at the bound, zero multiplier) are treated as equalities, so the test is the
//! second-order sufficient condition on the smallest critical subspace that rows within the
//! slack tolerance allow: it never reports negative curvature along a direction that would
//! leave an active bound to first order.
//!
//! Inertia view: with `A` of full row rank `m_A`, the test passing is equivalent (up to
//! `eps`) to the KKT matrix `[[H, A^T], [A, 0]]` having `n` positive, `m_A` negative and no
//! zero eigenvalues.

use crate::envelope::Envelope;
use corridor_nlp::{Nlp, Solution, SolverError, SparsityPattern};

/// `eps / max(1, max_i |H_ii|)`: how negative the reduced Hessian's smallest eigenvalue may
/// be, relative to the Hessian's diagonal, for the point to pass (dimensionless). 1e-8: a
/// rounding-level margin on the Hessian's scale (the factorisation's own error is about
/// `1e-16 rho (A^T A)_ii <= 1e-10` of that scale at the largest `rho`), far below the
/// curvature of a genuine saddle of the MPC (measured in `docs/measurements/sqp.md`,
/// "Second-order points").
pub const SECOND_ORDER_TOLERANCE: f64 = 1e-8;
/// An inequality row or a variable bound is active when its slack is at most
/// `ACTIVE_SLACK (1 + |bound|)` (in the row's units).
pub const ACTIVE_SLACK: f64 = 1e-6;
/// ... or when its multiplier points at that bound with `|lambda_j| > ACTIVE_MULTIPLIER
/// max(1, |lambda|_inf)` (strongly active; the interior-point QPs leave inactive multipliers
/// at about 1e-14 relative).
pub const ACTIVE_MULTIPLIER: f64 = 1e-6;
/// The penalties tried beyond the caller's guess: `rho_0` times these.
const RHO_STEPS: [f64; 4] = [1.0, 1e2, 1e4, 1e6];

/// What the second-order test found at a point.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum SecondOrder {
    /// Not tested (not a first-order point, real-time iteration, or the test was switched
    /// off).
    #[default]
    NotChecked,
    /// The reduced Hessian's eigenvalues are all above `-eps` (see the module docs).
    Verified,
    /// A direction `p` of the active set's (near) null space with negative curvature of the
    /// Lagrangian: `curvature = p^T H p / |p|^2` (in the objective's units per squared
    /// variable unit, `< 0`), and `residual = |A p|_inf / |p|_inf` (how far `p` leaves the
    /// active constraints to first order).
    NegativeCurvature {
        /// `p^T H p / |p|_2^2`.
        curvature: f64,
        /// `|A p|_inf / |p|_inf`.
        residual: f64,
    },
}

impl SecondOrder {
    /// Whether the point passed the test.
    pub fn is_verified(self) -> bool {
        self == SecondOrder::Verified
    }
}

/// The active set of [`CurvatureTest`] at a point (see the module docs for the rule).
#[derive(Clone, Debug, Default)]
pub(crate) struct ActiveSet {
    /// Per constraint row: active (equality rows always).
    pub(crate) rows: Vec<bool>,
    /// Per variable: at an active bound.
    pub(crate) vars: Vec<bool>,
}

/// One point's data for the active set: the constraint values with their bounds and
/// multipliers, the variables with theirs.
pub(crate) struct PointData<'a> {
    pub(crate) g: &'a [f64],
    pub(crate) gl: &'a [f64],
    pub(crate) gu: &'a [f64],
    pub(crate) lambda: &'a [f64],
    pub(crate) x: &'a [f64],
    pub(crate) xl: &'a [f64],
    pub(crate) xu: &'a [f64],
    pub(crate) z_lower: &'a [f64],
    pub(crate) z_upper: &'a [f64],
}

impl ActiveSet {
    fn mark(&mut self, p: &PointData) {
        let active = |v: f64, lo: f64, up: f64, mult: f64, threshold: f64| {
            let near = |b: f64| b.is_finite() && (v - b).abs() <= ACTIVE_SLACK * (1.0 + b.abs());
            lo == up || near(lo) || near(up) || mult.abs() > threshold
        };
        let t_rows = ACTIVE_MULTIPLIER * inf_norm(p.lambda).max(1.0);
        self.rows.clear();
        self.rows.extend((0..p.g.len()).map(|j| {
            // A multiplier only counts towards a finite bound it points at.
            let mult = if (p.lambda[j] > 0.0 && p.gu[j].is_finite())
                || (p.lambda[j] < 0.0 && p.gl[j].is_finite())
            {
                p.lambda[j]
            } else {
                0.0
            };
            active(p.g[j], p.gl[j], p.gu[j], mult, t_rows)
        }));
        let t_vars = ACTIVE_MULTIPLIER * inf_norm(p.z_lower).max(inf_norm(p.z_upper)).max(1.0);
        self.vars.clear();
        self.vars.extend((0..p.x.len()).map(|i| {
            let mult = if p.xl[i].is_finite() {
                p.z_lower[i]
            } else {
                0.0
            } + if p.xu[i].is_finite() {
                p.z_upper[i]
            } else {
                0.0
            };
            active(p.x[i], p.xl[i], p.xu[i], mult, t_vars)
        }));
    }
}

/// The factorisation behind the test, set up once per problem shape: an envelope holding
/// the Hessian's pattern and every row's `J_j^T J_j` (on the multiple-shooting MPC every row
/// couples variables of one stage, so the envelope stays a band).
pub(crate) struct CurvatureTest {
    env: Envelope,
    /// Envelope index of each Hessian entry (lower triangle).
    hess_env: Vec<usize>,
    /// Envelope index of each diagonal entry.
    diag_env: Vec<usize>,
    /// Hessian entries on the diagonal.
    hess_diag: Vec<usize>,
    /// `J_j^T J_j` of row `j` as `(envelope index, Jacobian entry a, Jacobian entry b)`, one
    /// per pair with `col(a) >= col(b)`, doubled off the diagonal:
    /// `terms[term_start[j]..term_start[j + 1]]`.
    term_start: Vec<usize>,
    terms: Vec<(usize, usize, usize, f64)>,
    /// `(row, col)` of every Jacobian entry.
    jac_entries: Vec<(usize, usize)>,
    hess_entries: Vec<(usize, usize)>,
    pub(crate) active: ActiveSet,
    /// The direction of the last failed test (length `n`).
    pub(crate) direction: Vec<f64>,
    /// `A p` work buffer (length `m`).
    ap: Vec<f64>,
}

impl CurvatureTest {
    pub(crate) fn new(n: usize, m: usize, jac: &SparsityPattern, hess: &SparsityPattern) -> Self {
        let mut by_row: Vec<Vec<(usize, usize)>> = vec![Vec::new(); m];
        for (e, (r, c)) in jac.iter().enumerate() {
            by_row[r].push((e, c));
        }
        let mut pairs: Vec<(usize, usize)> = hess.iter().collect();
        for row in &by_row {
            for &(_, ca) in row {
                for &(_, cb) in row {
                    if ca >= cb {
                        pairs.push((ca, cb));
                    }
                }
            }
        }
        let env = Envelope::new(n, pairs.iter().copied());
        let hess_entries: Vec<(usize, usize)> = hess.iter().collect();
        let hess_env = hess_entries.iter().map(|&(r, c)| env.index(r, c)).collect();
        let diag_env = (0..n).map(|i| env.index(i, i)).collect();
        let hess_diag = hess_entries
            .iter()
            .enumerate()
            .filter(|(_, (r, c))| r == c)
            .map(|(e, _)| e)
            .collect();
        let mut term_start = vec![0usize; m + 1];
        let mut terms = Vec::new();
        for (j, row) in by_row.iter().enumerate() {
            for &(ea, ca) in row {
                for &(eb, cb) in row {
                    if ca > cb || (ca == cb && ea == eb) {
                        terms.push((env.index(ca, cb), ea, eb, 1.0));
                    } else if ca == cb && ea < eb {
                        // A repeated column in one row: both cross products on the diagonal.
                        terms.push((env.index(ca, cb), ea, eb, 2.0));
                    }
                }
            }
            term_start[j + 1] = terms.len();
        }
        Self {
            env,
            hess_env,
            diag_env,
            hess_diag,
            term_start,
            terms,
            jac_entries: jac.iter().collect(),
            hess_entries,
            active: ActiveSet::default(),
            direction: vec![0.0; n],
            ap: vec![0.0; m],
        }
    }

    /// Marks the active set at `point` (see the module docs).
    pub(crate) fn mark_active(&mut self, point: &PointData) {
        self.active.mark(point);
    }

    /// `max(1, max_i |H_ii|)` and `rho_0` (see the module docs).
    fn scales(&self, hess: &[f64], jac: &[f64]) -> (f64, f64) {
        let h = self
            .hess_diag
            .iter()
            .fold(1.0f64, |acc, &e| acc.max(hess[e].abs()));
        let mut a: f64 = if self.active.vars.iter().any(|&v| v) {
            1.0
        } else {
            0.0
        };
        for (j, _) in self.active.rows.iter().enumerate().filter(|(_, &on)| on) {
            for &(_, ea, eb, _) in &self.terms[self.term_start[j]..self.term_start[j + 1]] {
                if ea == eb {
                    a = a.max(jac[ea] * jac[ea]);
                }
            }
        }
        (h, if a > 0.0 { h / a } else { 0.0 })
    }

    /// Tests `M = H + rho A^T A + eps I` for `rho` = `first` (if positive), then the
    /// standard penalties. `Ok(())`: verified. `Err(verdict)`: the last factorisation failed;
    /// [`CurvatureTest::direction`] holds its direction and `verdict` what it shows.
    pub(crate) fn run(
        &mut self,
        hess: &[f64],
        jac: &[f64],
        first: f64,
        tests: &mut u32,
    ) -> Result<(), SecondOrder> {
        let (h_scale, rho0) = self.scales(hess, jac);
        let eps = SECOND_ORDER_TOLERANCE * h_scale;
        let mut failed = None;
        let candidates = std::iter::once(first)
            .filter(|&r| r > 0.0)
            .chain(RHO_STEPS.iter().map(|s| s * rho0));
        for rho in candidates {
            *tests += 1;
            self.load(hess, jac, rho, eps);
            match self.env.cholesky_until(0.0) {
                None => return Ok(()),
                Some(k) => failed = Some(k),
            }
            if rho0 == 0.0 {
                break;
            }
        }
        let Some(k) = failed else {
            return Ok(());
        };
        self.env.pivot_direction(k, &mut self.direction);
        Err(self.verdict(hess, jac))
    }

    fn load(&mut self, hess: &[f64], jac: &[f64], rho: f64, eps: f64) {
        self.env.clear();
        for (&idx, &v) in self.hess_env.iter().zip(hess) {
            self.env.add(idx, v);
        }
        for (i, &idx) in self.diag_env.iter().enumerate() {
            let bound = if self.active.vars[i] { rho } else { 0.0 };
            self.env.add(idx, eps + bound);
        }
        for (j, _) in self.active.rows.iter().enumerate().filter(|(_, &on)| on) {
            for &(idx, ea, eb, mult) in &self.terms[self.term_start[j]..self.term_start[j + 1]] {
                self.env.add(idx, rho * mult * jac[ea] * jac[eb]);
            }
        }
    }

    /// `p^T H p` for the Hessian values `hess` (lower triangle).
    pub(crate) fn curvature(&self, hess: &[f64], p: &[f64]) -> f64 {
        self.hess_entries
            .iter()
            .zip(hess)
            .map(|(&(r, c), &h)| {
                let v = h * p[r] * p[c];
                if r == c {
                    v
                } else {
                    2.0 * v
                }
            })
            .sum()
    }

    /// What the current [`CurvatureTest::direction`] shows.
    fn verdict(&mut self, hess: &[f64], jac: &[f64]) -> SecondOrder {
        let p = &self.direction;
        let norm2: f64 = p.iter().map(|v| v * v).sum();
        let curvature = self.curvature(hess, p) / norm2.max(f64::MIN_POSITIVE);
        self.ap.fill(0.0);
        for (&(r, c), &v) in self.jac_entries.iter().zip(jac) {
            self.ap[r] += v * p[c];
        }
        let mut residual: f64 = 0.0;
        for (j, &on) in self.active.rows.iter().enumerate() {
            if on {
                residual = residual.max(self.ap[j].abs());
            }
        }
        for (i, &on) in self.active.vars.iter().enumerate() {
            if on {
                residual = residual.max(p[i].abs());
            }
        }
        SecondOrder::NegativeCurvature {
            curvature,
            residual: residual / inf_norm(p).max(f64::MIN_POSITIVE),
        }
    }
}

fn inf_norm(v: &[f64]) -> f64 {
    v.iter().fold(0.0f64, |a, &x| a.max(x.abs()))
}

/// The second-order test of the module docs at a candidate solution of `nlp` (its `x` and
/// multipliers in the Ipopt convention), whatever solver produced it.
/// [`SecondOrder::NotChecked`] when `solution.x` does not have the problem's length (a
/// failed solve's empty solution). Allocates (set up per call): for comparisons and tests,
/// not for the control loop.
///
/// # Errors
/// [`SolverError`] when an evaluation fails or the multipliers' lengths do not match.
pub fn verify_second_order(
    nlp: &mut dyn Nlp,
    solution: &Solution,
) -> Result<SecondOrder, SolverError> {
    let n = nlp.num_variables();
    let m = nlp.num_constraints();
    let mult = &solution.multipliers;
    mult.check(n, m)?;
    let x = &solution.x;
    if x.len() != n {
        return Ok(SecondOrder::NotChecked);
    }
    let (mut xl, mut xu, mut gl, mut gu) = (vec![0.0; n], vec![0.0; n], vec![0.0; m], vec![0.0; m]);
    nlp.variable_bounds(&mut xl, &mut xu);
    nlp.constraint_bounds(&mut gl, &mut gu);
    let mut g = vec![0.0; m];
    nlp.constraints(x, &mut g)?;
    let mut jac = vec![0.0; nlp.jacobian_pattern().nnz()];
    nlp.jacobian_values(x, &mut jac)?;
    let mut hess = vec![0.0; nlp.hessian_pattern().nnz()];
    nlp.hessian_values(x, 1.0, &mult.g, &mut hess)?;
    let mut test = CurvatureTest::new(n, m, nlp.jacobian_pattern(), nlp.hessian_pattern());
    test.mark_active(&PointData {
        g: &g,
        gl: &gl,
        gu: &gu,
        lambda: &mult.g,
        x,
        xl: &xl,
        xu: &xu,
        z_lower: &mult.x_lower,
        z_upper: &mult.x_upper,
    });
    let mut tests = 0;
    Ok(match test.run(&hess, &jac, 0.0, &mut tests) {
        Ok(()) => SecondOrder::Verified,
        Err(verdict) => verdict,
    })
}
