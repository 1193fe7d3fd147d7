//! [`SqpSolver`]: the SQP loop (full SQP with an l1-merit line search, or one real-time
//! iteration), over the QP subproblems of [`crate::qp`].

use crate::qp::{Qp, QpOutcome, Shape};
use crate::second_order::{CurvatureTest, SecondOrder};
use crate::settings::{HessianMode, SqpSettings};
use crate::tracked::Tracked;
use corridor_nlp::{
    check_bounds, BackendFailure, BoundKind, Matrix, Multipliers, Nlp, NlpSolver, ProblemError,
    Solution, SolveStatus, SolverError, SolverKind,
};
use negative_curvature::Stage;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::time::{Duration, Instant};

mod negative_curvature;

/// QP multipliers larger than this times `max(1, ||grad f||_inf)` mark a linearisation that is
/// nearly degenerate (the linearised constraints are barely consistent): the step is then
/// taken from the elastic QP instead.
const DEGENERATE_MULTIPLIER: f64 = 1e8;
/// Ipopt's `nlp_scaling_max_gradient`: the objective is scaled so that its gradient at the
/// start is at most this large (for the termination test only).
const MAX_GRADIENT: f64 = 100.0;
/// Ipopt's `s_max` in the scaling of the dual infeasibility and complementarity.
const S_MAX: f64 = 100.0;
/// A full SQP step is taken whole, without a line search, when it is tiny: the point satisfies
/// the constraints to `constraint_tolerance` and `|d|_inf <= TINY_STEP (1 + |x|_inf)`. Why:
/// such a step is at the QP's own accuracy (the point is stationary for the QP model), so the
/// merit function's change along it is that noise, not a descent test, and an Armijo cut of
/// `alpha` would also cut the multiplier update, which is what such a step brings (compare
/// Ipopt's `tiny_step_tol`). The predicted merit change is not required to be at rounding
/// level: with wrong multipliers `grad f^T d` is `|grad f|` times the QP's noise, and the cut
/// then kept the multipliers from moving for hundreds of iterations (measured stalls:
/// `docs/measurements/sqp.md`, "Tiny steps near a solution", "Second-order points").
const TINY_STEP: f64 = 1e-8;
/// A solve whose iterates stayed within [`SqpSettings::acceptable_tolerance`] for more than
/// this many consecutive iterations without reaching [`SqpSettings::tolerance`] stops as
/// `Acceptable` (after the second-order stage), like Ipopt's `acceptable_iter` (15). Why:
/// where the KKT error has a floor just above the tolerance (2.1e-8 against 1e-8 on a
/// keep-out step of the paper's obstacle scenario, steps of 1e-14), the remaining iterations
/// up to the limit change nothing but the step's time (200 iterations, 30 ms).
const ACCEPTABLE_ITERATIONS: usize = 15;
/// After the second-order stage ran at an identity-shifted iterate near a first-order point
/// (see `run`), it runs there again only this many iterations later: where the test passes
/// (the shift was needed only for the convexification's smaller `rho`) it would otherwise
/// cost a factorisation every iteration.
const SHIFT_TEST_PERIOD: usize = 10;
/// The convexification probes `rho / 10` once every this many calls (see `convexify`).
const RHO_PROBE_PERIOD: u32 = 8;
/// An inequality row belongs to the estimated active set of [`ActiveRows`] when its
/// multiplier points at a finite bound and `|lambda_j| > ACTIVE_MULTIPLIER max(1, |lambda|_inf)`.
/// The interior-point QP solvers leave the multipliers of inactive rows at about `1e-14`
/// relative, those of active rows are `O(1)` relative: the test separates them by orders of
/// magnitude on either side.
const ACTIVE_MULTIPLIER: f64 = 1e-6;

/// The inequality rows that the convexification may treat like equality rows (stage 2 of
/// [`Workspace::convexify`]), set up once per problem shape.
///
/// Why: the equality-row term `rho J_E^T J_E` makes `B` positive definite when the Hessian of
/// the Lagrangian is so on the null space of `J_E`. At a solution where inequality rows bind,
/// second-order sufficiency only asks for that on the null space of the equality rows *and*
/// the (strongly) active inequality rows, and the MPC has such solutions: behind a lead car
/// the gap row binds with a large multiplier, the dynamics multipliers grow with it, and
/// their curvature makes `H` indefinite on the dynamics' null space for every `rho`, while
/// `H + rho (J_E^T J_E + J_A^T J_A)` with the binding rows in `A` is positive definite; the
/// identity shift `delta I` would make the step no longer Newton's (linear convergence;
/// `docs/measurements/sqp.md`, "Full SQP behind a binding lead gap"). The term added for
/// row `j` is `rho / 2 (J_j d + r_j)^2` with `r_j` the row's violation of that bound (0
/// inside it, see [`ActiveRows::offset`]), the same exact
/// augmented-Lagrangian term as for the equality rows: where the QP's solution has row `j`
/// at its bound (the estimate is right, as it is near a strictly complementary solution),
/// the term and its gradient vanish and the QP's primal and dual solution are exactly those of
/// the unmodified QP, so the step is the exact-Hessian SQP step again. Where the estimate is
/// wrong the QP is still a convex model whose step the line search checks; the row's
/// multiplier from that QP is then 0 and the row leaves the estimate at the next iteration.
///
/// Only rows whose `J_j^T J_j` lies inside the Hessian's pattern can be added (the QP
/// matrix's pattern is fixed per shape); on the multiple-shooting MPC every user, corridor,
/// lateral-acceleration and steering-rate row does, since each couples variables that the
/// objective or the dynamics' curvature already couple.
struct ActiveRows {
    /// Jacobian entries of row `j`: `entries[row_start[j]..row_start[j + 1]]`.
    row_start: Vec<usize>,
    entries: Vec<usize>,
    /// `J_j^T J_j` of row `j` as `(Hessian entry, Jacobian entry a, Jacobian entry b)`:
    /// `terms[term_start[j]..term_start[j + 1]]`, one per pair of row entries with
    /// `col(a) >= col(b)`.
    term_start: Vec<usize>,
    terms: Vec<(usize, usize, usize)>,
    /// Whether row `j` may enter the estimate: an inequality row with a finite bound whose
    /// `J_j^T J_j` fits the Hessian's pattern.
    fits: Vec<bool>,
    /// The active bound of row `j` in the current estimate (NaN: not in it).
    bound: Vec<f64>,
    /// Whether that bound is the row's upper one.
    upper: Vec<bool>,
    /// Rows in the current estimate.
    count: usize,
    /// `J_A^T J_A` in the Hessian's entries.
    hess_unit: Vec<f64>,
    /// `H + rho J_A^T J_A` in the Hessian's entries.
    hess_aug: Vec<f64>,
    /// `grad f + rho J_A^T r_A` (the QP's linear term before the equality rows' part).
    grad_aug: Vec<f64>,
}

impl ActiveRows {
    fn new(shape: &Shape, n: usize, m: usize, eq_rows: &[usize], gl: &[f64], gu: &[f64]) -> Self {
        let jp = &shape.jacobian;
        let mut row_start = vec![0usize; m + 1];
        for (r, _) in jp.iter() {
            row_start[r + 1] += 1;
        }
        for j in 0..m {
            row_start[j + 1] += row_start[j];
        }
        let mut fill = row_start.clone();
        let mut entries = vec![0usize; jp.nnz()];
        for (e, (r, _)) in jp.iter().enumerate() {
            entries[fill[r]] = e;
            fill[r] += 1;
        }
        let hess_index: std::collections::HashMap<(usize, usize), usize> = shape
            .hessian
            .iter()
            .enumerate()
            .map(|(e, rc)| (rc, e))
            .collect();
        let cols = jp.cols();
        let mut is_eq = vec![false; m];
        for &j in eq_rows {
            is_eq[j] = true;
        }
        let mut fits = vec![false; m];
        let mut term_start = vec![0usize; m + 1];
        let mut terms = Vec::new();
        for j in 0..m {
            let row = &entries[row_start[j]..row_start[j + 1]];
            let start = terms.len();
            let mut ok = !is_eq[j] && (gl[j].is_finite() || gu[j].is_finite()) && !row.is_empty();
            if ok {
                'pairs: for &a in row {
                    for &b in row {
                        if cols[a] < cols[b] {
                            continue;
                        }
                        match hess_index.get(&(cols[a], cols[b])) {
                            Some(&e) => terms.push((e, a, b)),
                            None => {
                                ok = false;
                                break 'pairs;
                            }
                        }
                    }
                }
            }
            if !ok {
                terms.truncate(start);
            }
            fits[j] = ok;
            term_start[j + 1] = terms.len();
        }
        let nh = shape.hessian.nnz();
        Self {
            row_start,
            entries,
            term_start,
            terms,
            fits,
            bound: vec![f64::NAN; m],
            upper: vec![false; m],
            count: 0,
            hess_unit: vec![0.0; nh],
            hess_aug: vec![0.0; nh],
            grad_aug: vec![0.0; n],
        }
    }

    /// Estimates the active set from the multipliers `lambda` (Ipopt's signs: positive at an
    /// upper bound) and writes `J_A^T J_A` into `hess_unit`.
    fn estimate(&mut self, lambda: &[f64], jac: &[f64], gl: &[f64], gu: &[f64]) {
        let threshold = ACTIVE_MULTIPLIER * inf_norm(lambda).max(1.0);
        self.hess_unit.fill(0.0);
        self.count = 0;
        for j in 0..lambda.len() {
            self.bound[j] = f64::NAN;
            if !self.fits[j] {
                continue;
            }
            let bound = if lambda[j] > threshold && gu[j].is_finite() {
                gu[j]
            } else if lambda[j] < -threshold && gl[j].is_finite() {
                gl[j]
            } else {
                continue;
            };
            self.bound[j] = bound;
            self.upper[j] = lambda[j] > 0.0;
            self.count += 1;
            for &(e, a, b) in &self.terms[self.term_start[j]..self.term_start[j + 1]] {
                self.hess_unit[e] += jac[a] * jac[b];
            }
        }
    }

    /// `hess_aug = hess + rho J_A^T J_A`.
    fn augment_hessian(&mut self, hess: &[f64], rho: f64) {
        for ((h, &v), &u) in self.hess_aug.iter_mut().zip(hess).zip(&self.hess_unit) {
            *h = v + rho * u;
        }
    }

    /// The offset `r_j` of row `j`'s term: its violation of the active bound, signed
    /// (`g_j - bound_j` beyond the bound, 0 inside it).
    ///
    /// At or beyond the bound this is the exact augmented-Lagrangian term. Inside it the
    /// exact offset `g_j - bound_j` would pull the step towards the bound with a force
    /// `rho |g_j - bound_j|`, and with a large `rho` that pull keeps the row at its bound in
    /// the QP's solution, so the row keeps its multiplier and stays in the estimate even where
    /// the problem's solution leaves it (a cold-started keep-out step of
    /// `tests/sqp_closed_loop.rs` failed its line search that way). With the offset 0 the
    /// term only penalises `J_j d`, in either direction;
    /// it vanishes as the row's slack does.
    fn offset(&self, j: usize, g: f64) -> f64 {
        let r = g - self.bound[j];
        if self.upper[j] {
            r.max(0.0)
        } else {
            r.min(0.0)
        }
    }

    /// `grad_aug = grad + rho J_A^T r_A` ([`ActiveRows::offset`]), with `g` the
    /// linearisation offset the QP uses (the constraint values, or the second-order
    /// correction's).
    fn augment_gradient(&mut self, grad: &[f64], jac: &[f64], g: &[f64], rho: f64, cols: &[usize]) {
        self.grad_aug.copy_from_slice(grad);
        for (j, &bound) in self.bound.iter().enumerate() {
            if bound.is_nan() {
                continue;
            }
            let r = rho * self.offset(j, g[j]);
            for &e in &self.entries[self.row_start[j]..self.row_start[j + 1]] {
                self.grad_aug[cols[e]] += r * jac[e];
            }
        }
    }

    /// `max_{j in A} |J_j d + r_j|`: the size of the augmented rows' extra multiplier
    /// `rho (J_j d + r_j)` after the step `d` (0 where the QP kept a row at its bound).
    fn residual_after(&self, jac: &[f64], g: &[f64], d: &[f64], cols: &[usize]) -> f64 {
        let mut worst: f64 = 0.0;
        for (j, &bound) in self.bound.iter().enumerate() {
            if bound.is_nan() {
                continue;
            }
            let mut v = self.offset(j, g[j]);
            for &e in &self.entries[self.row_start[j]..self.row_start[j + 1]] {
                v += jac[e] * d[cols[e]];
            }
            worst = worst.max(v.abs());
        }
        worst
    }
}

/// Where the time of the last solve went.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SolveReport {
    /// Preparation: function and derivative evaluations, Hessian convexification and the QP
    /// data (everything before a QP solve), summed over the iterations.
    pub preparation: Duration,
    /// Feedback: the QP solves and the step, summed over the iterations. In RTI mode this is
    /// the latency from "the linearisation is ready" to "the new plan is known".
    pub feedback: Duration,
    /// Total interior-point iterations over all QPs (banded solver and Clarabel).
    pub qp_iterations: u32,
    /// The equality penalty `rho` and the identity shift `delta` of the last QP Hessian.
    pub regularisation: (f64, f64),
    /// Whether any QP was replaced by its elastic version.
    pub elastic: bool,
    /// QPs answered by the banded solver ([`crate::banded::BandedQp`]).
    pub banded_qps: u32,
    /// Banded QPs answered by the active-set guess
    /// ([`crate::SqpSettings::qp_active_set_guess`]), counted in `banded_qps` too.
    pub active_set_guesses: u32,
    /// QPs answered by Clarabel (banded solver off, not applicable or not finished; elastic
    /// QPs).
    pub clarabel_qps: u32,
    /// Positive-definiteness tests (envelope Cholesky factorisations of the QP Hessian) made
    /// by the convexification, over all iterations.
    pub convexification_tests: u32,
    /// The second-order test's verdict at the point returned ([`SqpSettings::second_order`];
    /// `NotChecked` unless the solve ended at a first-order point).
    pub second_order: SecondOrder,
    /// Factorisations made by the second-order tests, over the solve.
    pub second_order_tests: u32,
    /// Negative-curvature steps taken (each one left a first-order point that failed the
    /// second-order test).
    pub negative_curvature_steps: u32,
}

/// The SQP backend: full SQP, or real-time iteration with [`SqpSettings::rti`].
pub struct SqpSolver {
    settings: SqpSettings,
    /// The limit set through [`NlpSolver::set_time_limit`] (the earlier of it and the
    /// settings' `time_limit` applies).
    extra_time_limit: Option<Duration>,
    work: Option<Workspace>,
    report: SolveReport,
}

impl std::fmt::Debug for SqpSolver {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SqpSolver")
            .field("settings", &self.settings)
            .field("report", &self.report)
            .finish_non_exhaustive()
    }
}

/// Everything sized from the problem's dimensions, kept between solves of the same shape.
struct Workspace {
    shape: Shape,
    qp: Qp,
    xl: Vec<f64>,
    xu: Vec<f64>,
    gl: Vec<f64>,
    gu: Vec<f64>,
    x: Vec<f64>,
    x_trial: Vec<f64>,
    g: Vec<f64>,
    g_trial: Vec<f64>,
    g_soc: Vec<f64>,
    grad: Vec<f64>,
    jac: Vec<f64>,
    hess: Vec<f64>,
    lambda: Vec<f64>,
    z_lower: Vec<f64>,
    z_upper: Vec<f64>,
    zeros_m: Vec<f64>,
    step: Vec<f64>,
    step_lambda: Vec<f64>,
    step_zl: Vec<f64>,
    step_zu: Vec<f64>,
    resid: Vec<f64>,
    rho: f64,
    delta: f64,
    /// Convexifications left until `rho / 10` is probed again.
    rho_probe_in: u32,
    /// The inequality rows the convexification may add (see [`ActiveRows`]).
    active: ActiveRows,
    /// Whether the current QP's `B` and linear term include the active rows' term.
    augmented: bool,
    /// Whether the last QP of this solve had a Hessian convexified without the identity
    /// shift (`delta = 0`): its factorisation then certified the Lagrangian's Hessian at the
    /// previous iterate positive definite on the null space of the equality rows (and of the
    /// estimated active rows), see `negative_curvature::second_order_stage`.
    unshifted: bool,
    /// The second-order test ([`crate::second_order`]).
    curvature: CurvatureTest,
    /// The negative-curvature direction being tried (length `n`).
    nc_dir: Vec<f64>,
    zeros_n: Vec<f64>,
}

impl Workspace {
    fn new(
        shape: Shape,
        n: usize,
        m: usize,
        gl: &[f64],
        gu: &[f64],
        settings: &SqpSettings,
    ) -> Self {
        let qp = Qp::new(&shape, n, m, settings);
        let nj = shape.jacobian.nnz();
        let nh = shape.hessian.nnz();
        let active = ActiveRows::new(&shape, n, m, &qp.eq_rows, gl, gu);
        let curvature = CurvatureTest::new(n, m, &shape.jacobian, &shape.hessian);
        Self {
            shape,
            qp,
            xl: vec![0.0; n],
            xu: vec![0.0; n],
            gl: vec![0.0; m],
            gu: vec![0.0; m],
            x: vec![0.0; n],
            x_trial: vec![0.0; n],
            g: vec![0.0; m],
            g_trial: vec![0.0; m],
            g_soc: vec![0.0; m],
            grad: vec![0.0; n],
            jac: vec![0.0; nj],
            hess: vec![0.0; nh],
            lambda: vec![0.0; m],
            z_lower: vec![0.0; n],
            z_upper: vec![0.0; n],
            zeros_m: vec![0.0; m],
            step: vec![0.0; n],
            step_lambda: vec![0.0; m],
            step_zl: vec![0.0; n],
            step_zu: vec![0.0; n],
            resid: vec![0.0; n],
            rho: 0.0,
            delta: 0.0,
            rho_probe_in: 0,
            active,
            augmented: false,
            unshifted: false,
            curvature,
            nc_dir: vec![0.0; n],
            zeros_n: vec![0.0; n],
        }
    }

    /// l1 norm of the constraint violation at `g`.
    fn violation(&self, g: &[f64]) -> f64 {
        g.iter()
            .zip(&self.gl)
            .zip(&self.gu)
            .map(|((&v, &l), &u)| (l - v).max(0.0) + (v - u).max(0.0))
            .sum()
    }

    /// Largest constraint violation at `g` (the variables always satisfy their bounds).
    fn max_violation(&self, g: &[f64]) -> f64 {
        g.iter()
            .zip(&self.gl)
            .zip(&self.gu)
            .fold(0.0f64, |acc, ((&v, &l), &u)| acc.max(l - v).max(v - u))
    }

    /// `||c_E||_2^2`: the sum of `(g - g_L)^2` over the equality rows.
    fn equality_violation_sq(&self) -> f64 {
        self.qp
            .eq_rows
            .iter()
            .map(|&j| (self.g[j] - self.gl[j]).powi(2))
            .sum()
    }

    /// The scaled KKT error of `(x, lambda, z)` (Ipopt's formula) and the primal infeasibility.
    fn kkt_error(&mut self, obj_scale: f64) -> (f64, f64) {
        let n = self.x.len();
        let m = self.g.len();
        self.resid.copy_from_slice(&self.grad);
        for ((r, c), v) in self.shape.jacobian.iter().zip(&self.jac) {
            self.resid[c] += v * self.lambda[r];
        }
        let mut stat: f64 = 0.0;
        let mut compl: f64 = 0.0;
        let mut z_sum = 0.0;
        for i in 0..n {
            let (zl, zu) = (self.z_lower[i], self.z_upper[i]);
            stat = stat.max((self.resid[i] - zl + zu).abs());
            z_sum += zl.abs() + zu.abs();
            if self.xl[i].is_finite() {
                compl = compl.max((zl * (self.x[i] - self.xl[i])).abs());
            }
            if self.xu[i].is_finite() {
                compl = compl.max((zu * (self.xu[i] - self.x[i])).abs());
            }
        }
        let mut l_sum = 0.0;
        for j in 0..m {
            let l = self.lambda[j];
            l_sum += l.abs();
            if self.gl[j] == self.gu[j] {
                continue;
            }
            if l > 0.0 && self.gu[j].is_finite() {
                compl = compl.max((l * (self.gu[j] - self.g[j])).abs());
            } else if l < 0.0 && self.gl[j].is_finite() {
                compl = compl.max((l * (self.g[j] - self.gl[j])).abs());
            }
        }
        let s_d = (S_MAX.max(obj_scale * (l_sum + z_sum) / ((n + m).max(1) as f64))) / S_MAX;
        let s_c = (S_MAX.max(obj_scale * z_sum / (n.max(1) as f64))) / S_MAX;
        let primal = self.max_violation(&self.g);
        let err = (obj_scale * stat / s_d)
            .max(primal)
            .max(obj_scale * compl / s_c);
        (err, primal)
    }

    /// Chooses `rho` (the exact augmented-Lagrangian term on the equality rows, and in
    /// stage 2 on the estimated active inequality rows too) and `delta` (an identity shift,
    /// the last resort) so that the QP Hessian is positive definite, and writes it into the
    /// QP. `None` if no shift up to a huge one works.
    ///
    /// Stage 1 adds `rho J_E^T J_E`; stage 2, tried when no `rho` of stage 1 works, adds
    /// `rho (J_E^T J_E + J_A^T J_A)` with `A` the inequality rows whose multipliers mark them
    /// active ([`ActiveRows`]); stage 3 adds `delta I` to stage 2's largest candidate. Within
    /// one solve, once stage 2 was needed the next iterations start there (the active set
    /// behind a binding lead does not change between iterations; this saves the failing
    /// stage-1 factorisations), and each solve starts again at stage 1.
    fn convexify(&mut self, tests: &mut u32) -> Option<(f64, f64)> {
        let (h_scale, j_scale) = self.qp.diagonal_scales(&self.hess, &self.jac);
        let scale = h_scale.max(1.0);
        let threshold = 1e-10 * scale;
        let has_eq = !self.qp.eq_rows.is_empty() && j_scale > 0.0;
        let rho_unit = if has_eq { scale / j_scale } else { 0.0 };
        // At most 2 + 7 candidates (a fixed array: no allocation per iteration).
        let mut rhos = [0.0f64; 10];
        let mut count = 0;
        let mut push = |r: f64| {
            if count < rhos.len() {
                rhos[count] = r;
                count += 1;
            }
        };
        // `rho / 10` is probed only every `RHO_PROBE_PERIOD` convexifications: `rho` is
        // kept across the iterations and MPC steps of one shape, where it is usually already
        // the smallest power-of-ten step that works, so the probe nearly always fails and
        // costs a factorisation (measured: 14 % of a full-SQP DLC step went to the
        // definiteness tests, two per iteration). The term is exact (the QP's solution does
        // not depend on `rho`), so a `rho` larger than needed for a few iterations only
        // costs some conditioning.
        let probe_down = self.rho > 0.0 && has_eq && self.rho_probe_in == 0;
        if probe_down {
            push(self.rho / 10.0);
        }
        self.rho_probe_in = if probe_down {
            RHO_PROBE_PERIOD - 1
        } else {
            self.rho_probe_in.saturating_sub(1)
        };
        push(if has_eq { self.rho } else { 0.0 });
        if has_eq {
            let mut r = rho_unit * 1e-2;
            while r <= rho_unit * 1e4 {
                if r > self.rho {
                    push(r);
                }
                r *= 10.0;
            }
        }
        // Stage 2 needs a positive `rho` on the scale of the equality rows, and rows to add.
        // The estimate is only made where it decides something: before stage 1 when the last
        // QP was augmented (stage 2 then goes first), else only after stage 1 failed — on the
        // DLC path stage 1 always works and the estimate (a pass over every row) is skipped.
        let estimate = |w: &mut Self| {
            has_eq && {
                w.active.estimate(&w.lambda, &w.jac, &w.gl, &w.gu);
                w.active.count > 0
            }
        };
        let first = self.augmented.then(|| estimate(self));
        if first != Some(true) {
            for &rho in &rhos[..count] {
                *tests += 1;
                self.qp.set_hessian(&self.hess, &self.jac, rho, 0.0);
                if self.qp.is_positive_definite(threshold) {
                    return Some(self.accept_rho(rho, false));
                }
            }
        }
        let use_active = first.unwrap_or_else(|| estimate(self));
        if use_active {
            for &rho in rhos[..count].iter().filter(|&&r| r > 0.0) {
                *tests += 1;
                self.active.augment_hessian(&self.hess, rho);
                self.qp
                    .set_hessian(&self.active.hess_aug, &self.jac, rho, 0.0);
                if self.qp.is_positive_definite(threshold) {
                    return Some(self.accept_rho(rho, true));
                }
            }
        }
        let rho = if has_eq { rho_unit * 1e2 } else { 0.0 };
        self.augmented = use_active;
        let hess: &[f64] = if use_active {
            self.active.augment_hessian(&self.hess, rho);
            &self.active.hess_aug
        } else {
            &self.hess
        };
        let mut delta = if self.delta > 0.0 {
            self.delta / 4.0
        } else {
            1e-4 * scale
        };
        while delta < 1e12 * scale {
            *tests += 1;
            self.qp.set_hessian(hess, &self.jac, rho, delta);
            if self.qp.is_positive_definite(threshold) {
                self.rho = rho;
                self.delta = delta;
                return Some((rho, delta));
            }
            delta *= 8.0;
        }
        None
    }

    /// Keeps `rho` (with `delta = 0`) as the convexification's choice, stage 2 if
    /// `augmented`; a `rho` below the last one was the `rho / 10` probe, which then is tried
    /// again next time.
    fn accept_rho(&mut self, rho: f64, augmented: bool) -> (f64, f64) {
        if rho < self.rho {
            self.rho_probe_in = 0;
        }
        self.rho = rho;
        self.delta = 0.0;
        self.augmented = augmented;
        (rho, 0.0)
    }

    fn set_qp_vectors(&mut self, use_soc: bool) {
        let g = if use_soc { &self.g_soc } else { &self.g };
        let grad = if self.augmented {
            self.active.augment_gradient(
                &self.grad,
                &self.jac,
                g,
                self.rho,
                self.shape.jacobian.cols(),
            );
            &self.active.grad_aug
        } else {
            &self.grad
        };
        self.qp.set_vectors(
            grad, &self.jac, self.rho, g, &self.gl, &self.gu, &self.x, &self.xl, &self.xu,
        );
    }

    /// `x_trial = x + alpha step`, kept inside the variable bounds (rounding).
    fn trial_point(&mut self, alpha: f64) {
        for i in 0..self.x.len() {
            let v = self.x[i] + alpha * self.step[i];
            self.x_trial[i] = v.max(self.xl[i]).min(self.xu[i]);
        }
    }

    fn save_qp_step(&mut self) {
        self.step.copy_from_slice(&self.qp.d);
        self.step_lambda.copy_from_slice(&self.qp.lambda);
        self.step_zl.copy_from_slice(&self.qp.z_lower);
        self.step_zu.copy_from_slice(&self.qp.z_upper);
    }
}

fn inf_norm(v: &[f64]) -> f64 {
    v.iter().fold(0.0f64, |a, &x| a.max(x.abs()))
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// What the core loop returns besides the workspace contents.
struct Outcome {
    status: SolveStatus,
    objective: f64,
    iterations: usize,
}

impl SqpSolver {
    /// An SQP solver with `settings`.
    ///
    /// # Errors
    /// [`SolverError::InvalidSettings`] when a field is out of range.
    pub fn new(settings: SqpSettings) -> Result<Self, SolverError> {
        settings.validate()?;
        Ok(Self {
            settings,
            extra_time_limit: None,
            work: None,
            report: SolveReport::default(),
        })
    }

    /// The settings.
    pub fn settings(&self) -> &SqpSettings {
        &self.settings
    }

    /// Where the time of the last solve went (preparation vs feedback, QP iterations).
    pub fn last_report(&self) -> &SolveReport {
        &self.report
    }

    fn check_problem(
        nlp: &dyn Nlp,
        warm: Option<&Multipliers>,
    ) -> Result<(usize, usize), SolverError> {
        let n = nlp.num_variables();
        let m = nlp.num_constraints();
        let shape = |matrix, p: &corridor_nlp::SparsityPattern, expected_rows| {
            if p.nrows() == expected_rows && p.ncols() == n {
                return Ok(());
            }
            Err(ProblemError::PatternShape {
                matrix,
                rows: p.nrows(),
                cols: p.ncols(),
                expected_rows,
                expected_cols: n,
            })
        };
        shape(Matrix::Jacobian, nlp.jacobian_pattern(), m)?;
        let hp = nlp.hessian_pattern();
        shape(Matrix::Hessian, hp, n)?;
        if let Some((entry, (row, col))) = hp.iter().enumerate().find(|(_, (r, c))| r < c) {
            return Err(ProblemError::HessianAboveDiagonal { entry, row, col }.into());
        }
        if let Some(w) = warm {
            w.check(n, m)?;
        }
        Ok((n, m))
    }

    /// Sets up the workspace for `nlp` (reusing it when the shape is unchanged) and loads the
    /// bounds, the start point and the multipliers.
    fn prepare(
        &mut self,
        nlp: &dyn Nlp,
        n: usize,
        m: usize,
        warm: Option<&Multipliers>,
    ) -> Result<(), SolverError> {
        // Reuse the workspace's bound vectors (no allocation per step when the size holds).
        let (mut xl, mut xu, mut gl, mut gu) = match self.work.as_mut() {
            Some(w) if w.xl.len() == n && w.gl.len() == m => (
                std::mem::take(&mut w.xl),
                std::mem::take(&mut w.xu),
                std::mem::take(&mut w.gl),
                std::mem::take(&mut w.gu),
            ),
            _ => (vec![0.0; n], vec![0.0; n], vec![0.0; m], vec![0.0; m]),
        };
        nlp.variable_bounds(&mut xl, &mut xu);
        nlp.constraint_bounds(&mut gl, &mut gu);
        check_bounds(BoundKind::Variable, &xl, &xu)?;
        check_bounds(BoundKind::Constraint, &gl, &gu)?;
        let (jp, hp) = (nlp.jacobian_pattern(), nlp.hessian_pattern());
        let reuse = self
            .work
            .as_ref()
            .is_some_and(|w| w.shape.matches(jp, hp, &gl, &gu, &xl, &xu));
        if !reuse {
            let shape = Shape::new(jp, hp, &gl, &gu, &xl, &xu);
            self.work = Some(Workspace::new(shape, n, m, &gl, &gu, &self.settings));
        }
        let Some(w) = self.work.as_mut() else {
            return Err(BackendFailure::WorkspaceMissing.into());
        };
        w.xl = xl;
        w.xu = xu;
        w.gl = gl;
        w.gu = gu;
        nlp.initial_point(&mut w.x);
        if let Some((index, &value)) = w.x.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(ProblemError::InitialPoint { index, value }.into());
        }
        for i in 0..n {
            w.x[i] = w.x[i].max(w.xl[i]).min(w.xu[i]);
        }
        match warm {
            Some(mult) => {
                w.lambda.copy_from_slice(&mult.g);
                w.z_lower.copy_from_slice(&mult.x_lower);
                w.z_upper.copy_from_slice(&mult.x_upper);
            }
            None => {
                w.lambda.fill(0.0);
                w.z_lower.fill(0.0);
                w.z_upper.fill(0.0);
            }
        }
        // `rho` is kept from the last solve of this shape (a new shape starts at 0): the next
        // MPC step's Hessian needs about the same, so the convexification usually tests
        // `rho / 10` and `rho` only, instead of climbing from 0 every step.
        w.delta = 0.0;
        w.augmented = false;
        w.unshifted = false;
        Ok(())
    }
}

/// The l1 merit penalty for the next line search, from the last one `mu` and the lower
/// bound `need` that makes the QP step a descent direction.
///
/// Below `1.1 need` it is raised to `2 need`, as always; above `2 need` it is halved towards
/// `2 need` (Powell's safeguarded update, `mu_k = max(need_k, (mu_{k-1} + need_k) / 2)`,
/// with `2 need` as the target) instead of being kept. A penalty that only grows stays at
/// the largest `need` of the whole solve, and one early iterate can make that huge (a warm
/// start that violates the dynamics while `rho` is large, a nearly degenerate QP answered
/// with large multipliers), after which the merit function is the violation alone and full
/// steps are rejected (`docs/measurements/sqp.md`, "Full SQP behind a binding lead gap").
fn penalty_update(mu: f64, need: f64) -> f64 {
    if mu < 1.1 * need + 1e-8 {
        (2.0 * need).max(1e-6)
    } else if mu > 2.0 * need {
        (0.5 * (mu + 2.0 * need)).max(1e-6)
    } else {
        mu
    }
}

/// The elastic QP's penalty per unit of linearised violation.
fn elastic_penalty(w: &Workspace, mu: f64) -> f64 {
    (10.0 * mu).max(1e3 * inf_norm(&w.grad).max(1.0))
}

fn count_qp(report: &mut SolveReport, qp: &Qp) {
    if qp.last_banded {
        report.banded_qps += 1;
        report.active_set_guesses += u32::from(qp.last_guess);
    } else {
        report.clarabel_qps += 1;
    }
}

fn time_left(start: Instant, limit: Option<Duration>) -> Option<f64> {
    limit.map(|l| l.saturating_sub(start.elapsed()).as_secs_f64())
}

/// Solves the QP at the current point, falling back on the elastic QP when it is infeasible
/// or its multipliers mark a degenerate linearisation. Returns the predicted linearised
/// violation after the step (0 unless elastic) or the status to stop with.
fn solve_qp(
    w: &mut Workspace,
    report: &mut SolveReport,
    mu: f64,
    start: Instant,
    limit: Option<Duration>,
) -> Result<f64, SolveStatus> {
    let t = Instant::now();
    let outcome = w.qp.solve(limit.map(|l| start + l));
    report.qp_iterations += w.qp.iterations;
    count_qp(report, &w.qp);
    let degenerate = outcome == QpOutcome::Solved
        && inf_norm(&w.qp.lambda) > DEGENERATE_MULTIPLIER * inf_norm(&w.grad).max(1.0);
    let result = match outcome {
        QpOutcome::Failed => {
            if limit.is_some_and(|l| start.elapsed() >= l) {
                Err(SolveStatus::TimeLimit)
            } else {
                Err(SolveStatus::NumericalError)
            }
        }
        QpOutcome::Solved if !degenerate => Ok(0.0),
        _ => {
            report.elastic = true;
            let theta = w.violation(&w.g);
            let penalty = elastic_penalty(w, mu);
            match w.qp.solve_elastic(penalty, time_left(start, limit)) {
                None => Err(SolveStatus::NumericalError),
                Some(theta_lin) => {
                    report.qp_iterations += w.qp.iterations;
                    report.clarabel_qps += 1;
                    if theta - theta_lin <= 1e-6 * theta.max(1.0) {
                        // The linearised constraints cannot be made less violated: a
                        // stationary point of the violation, locally infeasible.
                        Err(SolveStatus::Infeasible)
                    } else {
                        Ok(theta_lin)
                    }
                }
            }
        }
    };
    report.feedback += t.elapsed();
    result
}

impl SqpSolver {
    fn run(&mut self, nlp: &mut dyn Nlp, start: Instant) -> Result<Outcome, SolverError> {
        let settings = self.settings.clone();
        let report = &mut self.report;
        let Some(w) = self.work.as_mut() else {
            return Err(BackendFailure::WorkspaceMissing.into());
        };
        let limit = corridor_nlp::earlier_limit(settings.time_limit, self.extra_time_limit);
        let t_prep = Instant::now();
        let mut f = nlp.objective(&w.x)?;
        nlp.constraints(&w.x, &mut w.g)?;
        nlp.objective_gradient(&w.x, &mut w.grad)?;
        nlp.jacobian_values(&w.x, &mut w.jac)?;
        report.preparation += t_prep.elapsed();
        let finite = |w: &Workspace, f: f64| {
            f.is_finite()
                && w.g.iter().all(|v| v.is_finite())
                && w.grad.iter().all(|v| v.is_finite())
                && w.jac.iter().all(|v| v.is_finite())
        };
        if !finite(w, f) {
            return Ok(Outcome {
                status: SolveStatus::InvalidNumber,
                objective: f,
                iterations: 0,
            });
        }
        let g_max = inf_norm(&w.grad);
        let obj_scale = if g_max > MAX_GRADIENT {
            MAX_GRADIENT / g_max
        } else {
            1.0
        };
        let mut mu: f64 = 0.0;
        // The first iteration at which an identity-shifted QP near a first-order point may
        // trigger the second-order stage (see `SHIFT_TEST_PERIOD`).
        let mut next_shift_test = 0usize;
        // Consecutive iterates within the acceptable tolerance (see `ACCEPTABLE_ITERATIONS`).
        let mut acceptable_run = 0usize;
        let mut iter = 0usize;
        loop {
            let (err, primal) = w.kkt_error(obj_scale);
            let converged = err <= settings.tolerance && primal <= settings.constraint_tolerance;
            acceptable_run = if err <= settings.acceptable_tolerance
                && primal <= settings.acceptable_tolerance
            {
                acceptable_run + 1
            } else {
                0
            };
            let stalled = acceptable_run > ACCEPTABLE_ITERATIONS;
            if !settings.rti && (converged || stalled) {
                let done = if converged {
                    SolveStatus::Solved
                } else {
                    SolveStatus::Acceptable
                };
                if !settings.second_order {
                    return Ok(Outcome {
                        status: done,
                        objective: f,
                        iterations: iter,
                    });
                }
                let deadline = limit.map(|l| start + l);
                let t = Instant::now();
                let stage = negative_curvature::second_order_stage(
                    w, nlp, report, &settings, &mut mu, f, deadline,
                )?;
                report.preparation += t.elapsed();
                match stage {
                    Stage::Moved(f_new) if iter < settings.max_iterations as usize => {
                        f = f_new;
                        iter += 1;
                        acceptable_run = 0;
                        continue;
                    }
                    Stage::Moved(f_new) => {
                        report.second_order = SecondOrder::NotChecked;
                        return Ok(Outcome {
                            status: SolveStatus::MaxIterations,
                            objective: f_new,
                            iterations: iter,
                        });
                    }
                    Stage::Stop(verdict) => {
                        report.second_order = verdict;
                        // A first-order point with negative curvature that no step could
                        // leave: acceptable, not solved.
                        let status = if verdict == SecondOrder::Verified {
                            done
                        } else {
                            SolveStatus::Acceptable
                        };
                        return Ok(Outcome {
                            status,
                            objective: f,
                            iterations: iter,
                        });
                    }
                }
            }
            // (RTI returns right after its one QP, below.)
            let stop = if iter >= settings.max_iterations as usize {
                Some(SolveStatus::MaxIterations)
            } else if limit.is_some_and(|l| start.elapsed() >= l) {
                Some(SolveStatus::TimeLimit)
            } else {
                None
            };
            if let Some(status) = stop {
                let status = if err <= settings.acceptable_tolerance
                    && primal <= settings.acceptable_tolerance
                {
                    SolveStatus::Acceptable
                } else {
                    status
                };
                return Ok(Outcome {
                    status,
                    objective: f,
                    iterations: iter,
                });
            }

            // Preparation: Hessian, convexification, QP data.
            let t_prep = Instant::now();
            let lambda = match settings.hessian {
                HessianMode::Exact => &w.lambda,
                HessianMode::GaussNewton => &w.zeros_m,
            };
            nlp.hessian_values(&w.x, 1.0, lambda, &mut w.hess)?;
            if w.hess.iter().any(|v| !v.is_finite()) {
                return Ok(Outcome {
                    status: SolveStatus::InvalidNumber,
                    objective: f,
                    iterations: iter,
                });
            }
            let Some(reg) = w.convexify(&mut report.convexification_tests) else {
                return Ok(Outcome {
                    status: SolveStatus::NumericalError,
                    objective: f,
                    iterations: iter,
                });
            };
            report.regularisation = reg;
            w.unshifted = reg.1 == 0.0;
            // Near a first-order point where the convexification needed the identity shift
            // (negative curvature on its active-set estimate): a saddle is likely, and the
            // shifted QP would only creep towards it. Test and, if confirmed, leave it.
            let near_kkt =
                err <= settings.acceptable_tolerance && primal <= settings.acceptable_tolerance;
            if settings.second_order
                && !settings.rti
                && settings.hessian == HessianMode::Exact
                && reg.1 > 0.0
                && near_kkt
                && iter >= next_shift_test
            {
                next_shift_test = iter + SHIFT_TEST_PERIOD;
                let deadline = limit.map(|l| start + l);
                let stage = negative_curvature::second_order_stage(
                    w, nlp, report, &settings, &mut mu, f, deadline,
                )?;
                if let Stage::Moved(f_new) = stage {
                    f = f_new;
                    iter += 1;
                    report.preparation += t_prep.elapsed();
                    continue;
                }
                // No step: the stage may have overwritten the QP's data.
                if w.convexify(&mut report.convexification_tests).is_none() {
                    return Ok(Outcome {
                        status: SolveStatus::NumericalError,
                        objective: f,
                        iterations: iter,
                    });
                }
            }
            w.qp.set_jacobian(&w.jac);
            w.set_qp_vectors(false);
            report.preparation += t_prep.elapsed();

            // Feedback: the QP, solved as accurately as the Newton step is worth.
            // (A non-finite error uses the fixed tolerance: `f64::min` would turn NaN into the
            // loosest one.)
            let qp_tol = if err.is_finite() {
                (settings.qp_forcing * err * err)
                    .min(settings.qp_tolerance_max)
                    .max(settings.qp_tolerance)
            } else {
                settings.qp_tolerance
            };
            w.qp.set_tolerance(qp_tol);
            if let Some(floor) = settings.qp_warm_start {
                w.qp.warm_start(&w.lambda, &w.z_lower, &w.z_upper, floor);
            }
            let theta_lin = match solve_qp(w, report, mu, start, limit) {
                Ok(t) => t,
                Err(status) => {
                    return Ok(Outcome {
                        status,
                        objective: f,
                        iterations: iter,
                    })
                }
            };
            w.save_qp_step();
            iter += 1;

            if settings.rti {
                let t = Instant::now();
                w.trial_point(1.0);
                std::mem::swap(&mut w.x, &mut w.x_trial);
                w.lambda.copy_from_slice(&w.step_lambda);
                w.z_lower.copy_from_slice(&w.step_zl);
                w.z_upper.copy_from_slice(&w.step_zu);
                report.feedback += t.elapsed();
                f = nlp.objective(&w.x)?;
                nlp.constraints(&w.x, &mut w.g)?;
                let status = if theta_lin > 0.0 || report.elastic {
                    SolveStatus::Infeasible
                } else if f.is_finite() && w.g.iter().all(|v| v.is_finite()) {
                    SolveStatus::StepTaken
                } else {
                    SolveStatus::InvalidNumber
                };
                return Ok(Outcome {
                    status,
                    objective: f,
                    iterations: iter,
                });
            }

            // Merit penalty. With the QP's stationarity, grad f^T d = -d^T B d
            // + rho ||c_E||_2^2 - lambda_QP^T J d (the rho part comes from the equality
            // term), and -lambda_QP^T J d <= ||lambda_QP||_inf theta, so
            // mu > ||lambda_QP||_inf + rho ||c_E||_2^2 / theta keeps d a descent direction of
            // f + mu * violation. (The earlier bound `rho ||c_E||_inf` is never smaller and
            // with a large `rho` was far too large: see `penalty_update`.)
            let theta = w.violation(&w.g);
            // With the active rows' term (stage 2 of the convexification) a row the QP left
            // off its bound carries the extra multiplier `rho (J_j d + r_j)`.
            let active_term = if w.augmented {
                w.rho
                    * w.active
                        .residual_after(&w.jac, &w.g, &w.step, w.shape.jacobian.cols())
            } else {
                0.0
            };
            let eq_term = if theta > 0.0 {
                w.rho * w.equality_violation_sq() / theta
            } else {
                0.0
            };
            let need = inf_norm(&w.step_lambda) + eq_term + active_term;
            mu = penalty_update(mu, need);
            if theta_lin > 0.0 {
                mu = mu.max(elastic_penalty(w, 0.0).min(1e12));
            }
            let phi0 = f + mu * theta;
            let mut dphi = dot(&w.grad, &w.step) - mu * (theta - theta_lin);
            let x_norm = inf_norm(&w.x);
            let tiny = theta <= settings.constraint_tolerance
                && inf_norm(&w.step) <= TINY_STEP * (1.0 + x_norm);
            if dphi >= 0.0 {
                // Only rounding can make the QP step ascend; demand a decrease anyway.
                dphi = -1e-12 * (1.0 + phi0.abs());
            }

            let t_prep = Instant::now();
            let mut alpha = 1.0;
            let mut tried_soc = false;
            let mut accepted_soc = false;
            let f_new = loop {
                w.trial_point(alpha);
                let ft = nlp.objective(&w.x_trial)?;
                nlp.constraints(&w.x_trial, &mut w.g_trial)?;
                let phi = ft + mu * w.violation(&w.g_trial);
                if phi.is_finite() && (tiny || phi <= phi0 + settings.armijo * alpha * dphi) {
                    break Some(ft);
                }
                if alpha == 1.0 && settings.second_order_correction && !tried_soc && phi.is_finite()
                {
                    tried_soc = true;
                    // g_soc = g(x + d) - J d: the QP's linearisation shifted by the
                    // curvature seen along d.
                    w.g_soc.copy_from_slice(&w.g_trial);
                    for ((r, c), v) in w.shape.jacobian.iter().zip(&w.jac) {
                        w.g_soc[r] -= v * w.step[c];
                    }
                    w.set_qp_vectors(true);
                    let outcome = w.qp.solve(limit.map(|l| start + l));
                    report.qp_iterations += w.qp.iterations;
                    count_qp(report, &w.qp);
                    if outcome == QpOutcome::Solved {
                        std::mem::swap(&mut w.step, &mut w.qp.d);
                        w.trial_point(1.0);
                        std::mem::swap(&mut w.step, &mut w.qp.d);
                        let fs = nlp.objective(&w.x_trial)?;
                        nlp.constraints(&w.x_trial, &mut w.g_trial)?;
                        let phis = fs + mu * w.violation(&w.g_trial);
                        if phis.is_finite() && phis <= phi0 + settings.armijo * dphi {
                            accepted_soc = true;
                            break Some(fs);
                        }
                    }
                }
                alpha *= settings.backtrack;
                if alpha < settings.min_step {
                    break None;
                }
            };
            report.preparation += t_prep.elapsed();
            let Some(f_new) = f_new else {
                // No progress along d. At an infeasible point, ask the elastic QP whether the
                // violation can still be reduced to first order.
                let status = if theta > settings.constraint_tolerance {
                    w.set_qp_vectors(false);
                    let penalty = elastic_penalty(w, mu);
                    match w.qp.solve_elastic(penalty, time_left(start, limit)) {
                        Some(t) if theta - t <= 1e-6 * theta.max(1.0) => SolveStatus::Infeasible,
                        _ => SolveStatus::LineSearchFailed,
                    }
                } else {
                    SolveStatus::LineSearchFailed
                };
                return Ok(Outcome {
                    status,
                    objective: f,
                    iterations: iter,
                });
            };

            // Accept: x, multipliers (a convex combination of old and QP ones), f, g.
            std::mem::swap(&mut w.x, &mut w.x_trial);
            std::mem::swap(&mut w.g, &mut w.g_trial);
            f = f_new;
            let (a, b) = if accepted_soc {
                (1.0, 0.0)
            } else {
                (alpha, 1.0 - alpha)
            };
            let (lam_src, zl_src, zu_src) = if accepted_soc {
                (&w.qp.lambda, &w.qp.z_lower, &w.qp.z_upper)
            } else {
                (&w.step_lambda, &w.step_zl, &w.step_zu)
            };
            for (l, s) in w.lambda.iter_mut().zip(lam_src) {
                *l = b * *l + a * s;
            }
            for (l, s) in w.z_lower.iter_mut().zip(zl_src) {
                *l = b * *l + a * s;
            }
            for (l, s) in w.z_upper.iter_mut().zip(zu_src) {
                *l = b * *l + a * s;
            }
            let t_prep = Instant::now();
            nlp.objective_gradient(&w.x, &mut w.grad)?;
            nlp.jacobian_values(&w.x, &mut w.jac)?;
            report.preparation += t_prep.elapsed();
            if !finite(w, f) {
                return Ok(Outcome {
                    status: SolveStatus::InvalidNumber,
                    objective: f,
                    iterations: iter,
                });
            }
            if inf_norm(&w.x) > 1e20 {
                return Ok(Outcome {
                    status: SolveStatus::Diverging,
                    objective: f,
                    iterations: iter,
                });
            }
        }
    }
}

impl NlpSolver for SqpSolver {
    fn name(&self) -> &str {
        if self.settings.rti {
            "sqp-rti"
        } else {
            "sqp"
        }
    }

    fn kind(&self) -> SolverKind {
        if self.settings.rti {
            SolverKind::RealTimeIteration
        } else {
            SolverKind::Converging
        }
    }

    /// Checked before every QP and at every interior-point iteration of a QP: a solve
    /// overruns it by at most one interior-point iteration and the line search's evaluations.
    fn set_time_limit(&mut self, limit: Option<Duration>) {
        self.extra_time_limit = limit;
    }

    fn solve(
        &mut self,
        nlp: &mut dyn Nlp,
        warm: Option<&Multipliers>,
    ) -> Result<Solution, SolverError> {
        let mut out = Solution::empty();
        self.solve_into(nlp, warm, &mut out)?;
        Ok(out)
    }

    /// Allocation-free when `nlp` has the shape of the previous solve (the workspace is kept)
    /// and `out` already holds vectors of the right capacity (e.g. from a previous solve):
    /// the result is copied into them.
    fn solve_into(
        &mut self,
        nlp: &mut dyn Nlp,
        warm: Option<&Multipliers>,
        out: &mut Solution,
    ) -> Result<(), SolverError> {
        let start = Instant::now();
        self.report = SolveReport::default();
        let (n, m) = Self::check_problem(nlp, warm)?;
        self.prepare(nlp, n, m, warm)?;
        let mut tracked = Tracked::new(nlp);
        let outcome = catch_unwind(AssertUnwindSafe(|| self.run(&mut tracked, start)));
        let outcome = match outcome {
            Ok(result) => result?,
            Err(payload) => {
                // The workspace may be half-written: drop it.
                self.work = None;
                return Err(SolverError::CallbackPanic {
                    callback: tracked.callback(),
                    message: corridor_api::panic_message(&*payload),
                });
            }
        };
        let Some(w) = self.work.as_mut() else {
            return Err(BackendFailure::WorkspaceMissing.into());
        };
        if !outcome.status.is_success() {
            // The `rho` a failed solve climbed to is no guide for the next problem of this
            // shape: kept, it made the next solves' QPs ill-conditioned (see `prepare`).
            w.rho = 0.0;
            w.rho_probe_in = 0;
        }
        fn fill(dst: &mut Vec<f64>, src: &[f64]) {
            dst.clear();
            dst.extend_from_slice(src);
        }
        out.status = outcome.status;
        fill(&mut out.x, &w.x);
        out.objective = outcome.objective;
        fill(&mut out.g, &w.g);
        fill(&mut out.multipliers.g, &w.lambda);
        fill(&mut out.multipliers.x_lower, &w.z_lower);
        fill(&mut out.multipliers.x_upper, &w.z_upper);
        out.iterations = outcome.iterations;
        out.solve_time = start.elapsed();
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use corridor_nlp::SparsityPattern;

    /// Four rows over three variables: an equality (x0, x1), an upper-bounded row (x0, x2),
    /// a lower-bounded row (x1), and an upper-bounded row (x0, x1) whose cross term the
    /// Hessian's pattern lacks.
    fn rows() -> (ActiveRows, Vec<f64>, Vec<f64>, Vec<f64>) {
        let jp =
            SparsityPattern::try_new(4, 3, vec![0, 0, 1, 1, 2, 3, 3], vec![0, 1, 0, 2, 1, 0, 1])
                .expect("pattern");
        // Lower triangle without (1, 0).
        let hp = SparsityPattern::try_new_lower(3, vec![0, 1, 2, 2, 2], vec![0, 1, 0, 1, 2])
            .expect("pattern");
        let gl = vec![0.0, f64::NEG_INFINITY, -1.0, f64::NEG_INFINITY];
        let gu = vec![0.0, 1.0, f64::INFINITY, 2.0];
        let xl = vec![f64::NEG_INFINITY; 3];
        let xu = vec![f64::INFINITY; 3];
        let shape = Shape::new(&jp, &hp, &gl, &gu, &xl, &xu);
        let jac = vec![1.0, 2.0, 3.0, -4.0, 5.0, 0.5, 0.25];
        (ActiveRows::new(&shape, 3, 4, &[0], &gl, &gu), jac, gl, gu)
    }

    #[test]
    fn active_rows_add_exactly_the_active_rows_gram_matrix_and_offset() {
        let (mut a, jac, gl, gu) = rows();
        // Row 0 is an equality, row 3's product (1, 0) is outside the pattern.
        assert_eq!(a.fits, vec![false, true, true, false]);
        // Multipliers: row 1 at its upper bound, row 2 at its lower one, row 3 would be.
        let lambda = [7.0, 2.0, -3.0, 5.0];
        a.estimate(&lambda, &jac, &gl, &gu);
        assert_eq!(a.count, 2);
        // J_A^T J_A, dense: row 1 = (3, 0, -4), row 2 = (0, 5, 0).
        let j1 = [3.0, 0.0, -4.0];
        let j2 = [0.0, 5.0, 0.0];
        let hp = [(0, 0), (1, 1), (2, 0), (2, 1), (2, 2)];
        for (e, &(r, c)) in hp.iter().enumerate() {
            let want = j1[r] * j1[c] + j2[r] * j2[c];
            assert!((a.hess_unit[e] - want).abs() < 1e-15, "entry ({r}, {c})");
        }
        let rho = 10.0;
        let hess = [1.0, 2.0, 3.0, 4.0, 5.0];
        a.augment_hessian(&hess, rho);
        for ((&aug, &h), &unit) in a.hess_aug.iter().zip(&hess).zip(&a.hess_unit) {
            assert!((aug - (h + rho * unit)).abs() < 1e-12);
        }
        // Offsets: row 1 violated by 0.5 (g = 1.5 > 1), row 2 inside its bound (g = 0 > -1):
        // only the violation enters the linear term.
        let grad = [0.1, 0.2, 0.3];
        let cols = [0, 1, 0, 2, 1, 0, 1];
        let g = [0.0, 1.5, 0.0, 9.0];
        a.augment_gradient(&grad, &jac, &g, rho, &cols);
        for i in 0..3 {
            let want = grad[i] + rho * 0.5 * j1[i];
            assert!((a.grad_aug[i] - want).abs() < 1e-12, "component {i}");
        }
        // Extra multiplier after a step d: |J_1 d + 0.5| and |J_2 d + 0|.
        let d = [0.1, -0.2, 0.3];
        let r1: f64 = (0..3).map(|i| j1[i] * d[i]).sum::<f64>() + 0.5;
        let r2: f64 = (0..3).map(|i| j2[i] * d[i]).sum::<f64>();
        let got = a.residual_after(&jac, &g, &d, &cols);
        assert!((got - r1.abs().max(r2.abs())).abs() < 1e-12);
        // Multipliers below the threshold or pointing at an infinite bound: no rows.
        a.estimate(&[1e9, 1e-6, 3.0, 0.0], &jac, &gl, &gu);
        assert_eq!(a.count, 0);
    }

    #[test]
    fn penalty_rises_to_twice_its_bound_and_falls_back_halfway() {
        assert_eq!(penalty_update(0.0, 10.0), 20.0);
        // Between 1.1 and 2 times the bound: kept.
        assert_eq!(penalty_update(15.0, 10.0), 15.0);
        // Far above: halfway to 2 need, so a huge early penalty decays geometrically.
        assert_eq!(penalty_update(1020.0, 10.0), 520.0);
        let mut mu = 3.4e8;
        for _ in 0..20 {
            mu = penalty_update(mu, 2.8e5);
        }
        assert!(mu < 1.1 * 5.6e5, "{mu}");
        assert!(mu >= 5.6e5);
        assert_eq!(penalty_update(0.0, 0.0), 1e-6);
    }
}
