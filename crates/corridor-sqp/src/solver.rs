//! [`SqpSolver`]: the SQP loop (full SQP with an l1-merit line search, or one real-time
//! iteration), over the QP subproblems of [`crate::qp`].

use crate::qp::{Qp, QpOutcome, Shape};
use crate::settings::{HessianMode, SqpSettings};
use corridor_nlp::{Multipliers, Nlp, NlpSolver, Solution, SolveStatus, SolverError};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::time::{Duration, Instant};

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
/// the constraints to `constraint_tolerance`, `|d|_inf <= TINY_STEP (1 + |x|_inf)`, and the
/// predicted change of the merit function is below the rounding error of evaluating it,
/// `10 eps (|f| + mu m (1 + |x|_inf + |g|_inf))` (each of the `m` rows of the violation term
/// carries rounding of the size of the numbers it is computed from). The primal point then moves by almost nothing and the
/// merit function cannot tell better from worse (its violation term is rounding noise), so the
/// Armijo test would cut `alpha` to ~1e-7 and with it the multiplier update: measured on a
/// closed-loop DLC step, the dual error then stalled at 2.9e-8 (tolerance 1e-8) for the
/// remaining 190 iterations. What such a step brings is the QP's multipliers (compare Ipopt's
/// `tiny_step_tol`, which takes the full dual step after a tiny primal one).
const TINY_STEP: f64 = 1e-8;
/// The convexification probes `rho / 10` once every this many calls (see `convexify`).
const RHO_PROBE_PERIOD: u32 = 8;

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
}

impl Workspace {
    fn new(shape: Shape, n: usize, m: usize, settings: &SqpSettings) -> Self {
        let qp = Qp::new(&shape, n, m, settings);
        let nj = shape.jacobian.nnz();
        let nh = shape.hessian.nnz();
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

    /// Largest |g - g_L| over the equality rows.
    fn equality_violation(&self) -> f64 {
        self.qp
            .eq_rows
            .iter()
            .fold(0.0f64, |acc, &j| acc.max((self.g[j] - self.gl[j]).abs()))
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

    /// Chooses `rho` (the exact augmented-Lagrangian term on the equality rows) and `delta`
    /// (an identity shift, the last resort) so that the QP Hessian is positive definite, and
    /// writes it into the QP. `None` if no shift up to a huge one works.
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
        for &rho in &rhos[..count] {
            *tests += 1;
            self.qp.set_hessian(&self.hess, &self.jac, rho, 0.0);
            if self.qp.is_positive_definite(threshold) {
                if rho < self.rho {
                    // The probe worked: probe further down next time.
                    self.rho_probe_in = 0;
                }
                self.rho = rho;
                self.delta = 0.0;
                return Some((rho, 0.0));
            }
        }
        let rho = if has_eq { rho_unit * 1e2 } else { 0.0 };
        let mut delta = if self.delta > 0.0 {
            self.delta / 4.0
        } else {
            1e-4 * scale
        };
        while delta < 1e12 * scale {
            *tests += 1;
            self.qp.set_hessian(&self.hess, &self.jac, rho, delta);
            if self.qp.is_positive_definite(threshold) {
                self.rho = rho;
                self.delta = delta;
                return Some((rho, delta));
            }
            delta *= 8.0;
        }
        None
    }

    fn set_qp_vectors(&mut self, use_soc: bool) {
        let g = if use_soc { &self.g_soc } else { &self.g };
        self.qp.set_vectors(
            &self.grad, &self.jac, self.rho, g, &self.gl, &self.gu, &self.x, &self.xl, &self.xu,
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
        let jp = nlp.jacobian_pattern();
        if jp.nrows() != m || jp.ncols() != n {
            return Err(SolverError::InvalidProblem(format!(
                "Jacobian pattern is {}x{}, the problem has {m} constraints and {n} variables",
                jp.nrows(),
                jp.ncols()
            )));
        }
        let hp = nlp.hessian_pattern();
        if hp.nrows() != n || hp.ncols() != n || hp.iter().any(|(r, c)| r < c) {
            return Err(SolverError::InvalidProblem(format!(
                "Hessian pattern must be a lower-triangular {n}x{n} pattern"
            )));
        }
        if let Some(w) = warm {
            for (what, len, want) in [
                ("g", w.g.len(), m),
                ("x_lower", w.x_lower.len(), n),
                ("x_upper", w.x_upper.len(), n),
            ] {
                if len != want {
                    return Err(SolverError::InvalidWarmStart(format!(
                        "multipliers `{what}` have {len} entries, expected {want}"
                    )));
                }
            }
            if w.g
                .iter()
                .chain(&w.x_lower)
                .chain(&w.x_upper)
                .any(|v| !v.is_finite())
            {
                return Err(SolverError::InvalidWarmStart(
                    "multipliers hold NaN or infinity".into(),
                ));
            }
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
        for (i, (&l, &u)) in xl.iter().zip(&xu).enumerate() {
            if l.is_nan() || u.is_nan() || l > u || l == f64::INFINITY || u == f64::NEG_INFINITY {
                return Err(SolverError::InvalidProblem(format!(
                    "variable {i} has bounds [{l}, {u}]"
                )));
            }
        }
        for (j, (&l, &u)) in gl.iter().zip(&gu).enumerate() {
            if l.is_nan() || u.is_nan() || l > u || l == f64::INFINITY || u == f64::NEG_INFINITY {
                return Err(SolverError::InvalidProblem(format!(
                    "constraint {j} has bounds [{l}, {u}]"
                )));
            }
        }
        let (jp, hp) = (nlp.jacobian_pattern(), nlp.hessian_pattern());
        let reuse = self
            .work
            .as_ref()
            .is_some_and(|w| w.shape.matches(jp, hp, &gl, &gu, &xl, &xu));
        if !reuse {
            let shape = Shape::new(jp, hp, &gl, &gu, &xl, &xu);
            self.work = Some(Workspace::new(shape, n, m, &self.settings));
        }
        let Some(w) = self.work.as_mut() else {
            return Err(SolverError::Backend("workspace missing".into()));
        };
        w.xl = xl;
        w.xu = xu;
        w.gl = gl;
        w.gu = gu;
        nlp.initial_point(&mut w.x);
        if let Some((i, v)) = w.x.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(SolverError::InvalidProblem(format!(
                "initial point entry {i} is not finite ({v})"
            )));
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
        Ok(())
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
            return Err(SolverError::Backend("workspace missing".into()));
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
        let mut iter = 0usize;
        loop {
            let (err, primal) = w.kkt_error(obj_scale);
            if !settings.rti && err <= settings.tolerance && primal <= settings.constraint_tolerance
            {
                return Ok(Outcome {
                    status: SolveStatus::Solved,
                    objective: f,
                    iterations: iter,
                });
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
                    SolveStatus::Acceptable
                } else {
                    SolveStatus::InvalidNumber
                };
                return Ok(Outcome {
                    status,
                    objective: f,
                    iterations: iter,
                });
            }

            // Merit penalty: mu >= ||lambda_QP||_inf + rho ||c_E||_inf keeps d a descent
            // direction of f + mu * violation (the rho part comes from the equality term).
            let theta = w.violation(&w.g);
            let need = inf_norm(&w.step_lambda) + w.rho * w.equality_violation();
            if mu < 1.1 * need + 1e-8 {
                mu = (2.0 * need).max(1e-6);
            }
            if theta_lin > 0.0 {
                mu = mu.max(elastic_penalty(w, 0.0).min(1e12));
            }
            let phi0 = f + mu * theta;
            let mut dphi = dot(&w.grad, &w.step) - mu * (theta - theta_lin);
            let x_norm = inf_norm(&w.x);
            let tiny = theta <= settings.constraint_tolerance
                && inf_norm(&w.step) <= TINY_STEP * (1.0 + x_norm)
                && dphi.abs()
                    <= 10.0
                        * f64::EPSILON
                        * (f.abs() + mu * (w.g.len() as f64) * (1.0 + x_norm + inf_norm(&w.g)));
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
        let outcome = catch_unwind(AssertUnwindSafe(|| self.run(nlp, start)));
        let outcome = match outcome {
            Ok(result) => result?,
            Err(payload) => {
                // The workspace may be half-written: drop it.
                self.work = None;
                let msg = payload
                    .downcast_ref::<&str>()
                    .map(|s| s.to_string())
                    .or_else(|| payload.downcast_ref::<String>().cloned())
                    .unwrap_or_else(|| "unknown panic".into());
                return Err(SolverError::CallbackPanic(msg));
            }
        };
        let Some(w) = self.work.as_ref() else {
            return Err(SolverError::Backend("workspace missing".into()));
        };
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
