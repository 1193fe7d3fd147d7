//! [`SqpSettings`]: a plain struct with defaults, validated before a solve runs.

use corridor_nlp::{InvalidSetting, SolverError};
use std::time::Duration;

/// Which Hessian the QP subproblems use.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum HessianMode {
    /// The exact Hessian of the Lagrangian `f + lambda^T g` from
    /// [`corridor_nlp::Nlp::hessian_values`], convexified where needed (see the crate docs).
    #[default]
    Exact,
    /// Gauss–Newton: the Hessian of the objective alone (`sigma = 1`, `lambda = 0`), so the
    /// constraints' curvature is dropped. For an objective that is a sum of squares of affine
    /// functions (the paper's MPC cost with corridor-mpc's `SpeedTerm::Paper`) this is exactly
    /// the Gauss–Newton Hessian, positive semidefinite by construction.
    GaussNewton,
}

/// Which QP solver the SQP iterations use.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum QpSolver {
    /// [`crate::banded::BandedQp`] (interior point on the banded KKT system, `O(N)`) when
    /// the problem's KKT structure is banded in the given variable order; Clarabel otherwise,
    /// and for any QP the banded solver does not finish (iteration limit, numerical trouble).
    #[default]
    Banded,
    /// Clarabel (general sparse interior point) for every QP.
    Clarabel,
}

/// Settings of [`crate::SqpSolver`].
#[derive(Clone, Debug, PartialEq)]
pub struct SqpSettings {
    /// Convergence tolerance of the scaled KKT error (dimensionless, `> 0`; Ipopt's `tol` scaling, see the crate docs).
    pub tolerance: f64,
    /// Looser tolerance: a solve stopped by the iteration or time limit whose KKT error is below it reports `Acceptable` (dimensionless, `>= tolerance`).
    pub acceptable_tolerance: f64,
    /// Largest primal infeasibility accepted at convergence, in the constraints' own units (`> 0`).
    pub constraint_tolerance: f64,
    /// Iteration limit: number of QP subproblems per solve (count, `>= 1`).
    pub max_iterations: u32,
    /// Wall-clock limit of one solve (`None`: no limit).
    pub time_limit: Option<Duration>,
    /// Which Hessian the QPs use.
    pub hessian: HessianMode,
    /// Armijo constant of the l1-merit line search (dimensionless, in `(0, 0.5)`).
    pub armijo: f64,
    /// Backtracking factor of the line search (dimensionless, in `(0, 1)`).
    pub backtrack: f64,
    /// Smallest step length tried before the line search fails (dimensionless, in `(0, 1)`).
    pub min_step: f64,
    /// Try a second-order correction when the full step is rejected (fights the Maratos effect).
    pub second_order_correction: bool,
    /// At a first-order point, test second-order optimality (the Lagrangian's Hessian on the
    /// null space of the active constraints, [`crate::second_order`]) and, where it finds
    /// negative curvature, take a step along it (accepted by the l1 merit function, like
    /// every step) and continue; `Solved` then means a verified second-order point. Default
    /// on: without it a solve started on a symmetry line (a lead car or a stop line dead
    /// ahead, a straight guess) stops at the saddle on it. Off: `Solved` at any
    /// first-order point.
    pub second_order: bool,
    /// Real-time iteration: one QP per solve, full step, no line search (see the crate docs for what it returns).
    pub rti: bool,
    /// Tolerance of the QP solvers (the banded solver's relative residual and gap tolerance,
    /// Clarabel's gap and feasibility tolerances; dimensionless, `> 0`).
    pub qp_tolerance: f64,
    /// Inexact-Newton forcing of the banded QP's tolerance: the QP at an iterate whose scaled
    /// KKT error is `err` is solved to the relative tolerance
    /// `clamp(qp_forcing * err^2, qp_tolerance, qp_tolerance_max)` (dimensionless, `>= 0`;
    /// `0` always uses [`SqpSettings::qp_tolerance`]). The QP's error is then a fraction
    /// `qp_forcing` of the step's own linearisation error `O(err^2)`, and termination is
    /// decided on the NLP's KKT error, never on the QP's, so a full SQP still stops only at
    /// a point meeting [`SqpSettings::tolerance`]. Default 1e-2: fewer interior-point
    /// iterations per QP at no cost in the solution (measurements:
    /// `docs/measurements/sqp.md`, "Warm-start floor and tolerance forcing"). Clarabel
    /// (fallback) always uses `qp_tolerance`.
    pub qp_forcing: f64,
    /// The loosest banded QP tolerance [`SqpSettings::qp_forcing`] may choose (dimensionless,
    /// `> 0`; below `qp_tolerance` it has no effect). Default 1e-9 for full SQP, 1e-6 for
    /// [`SqpSettings::rti`]: from the planner's rolled-out warm start one QP solved to 1e-9
    /// usually ends a full SQP solve (`docs/decisions/0011-rolled-out-warm-start.md`).
    pub qp_tolerance_max: f64,
    /// Iteration limit of one QP solve, per QP solver (count, `>= 1`).
    pub qp_max_iterations: u32,
    /// Let Clarabel equilibrate (rescale) each QP before solving it (the elastic QPs always
    /// are, see `Qp::solve_elastic`). Off by default: the MPC QPs are already scaled by the
    /// convexification's equality penalty, and rescaling them cost interior-point iterations
    /// (`benches/qp_tuning.rs`; `docs/measurements/sqp.md`, "Clarabel settings").
    pub qp_equilibration: bool,
    /// Which QP solver to use (the elastic QPs always use Clarabel).
    pub qp_solver: QpSolver,
    /// Warm start of the banded QP solver: start each QP from the step `d = 0` and the current
    /// multipliers (in RTI the planner's shifted ones), slacks and inequality multipliers
    /// raised to this floor (in the QP's units, `> 0`); `None`: CVXOPT's cold start. Default
    /// `Some(1e-6)`: the fewest iterations without mis-centring a poor warm start
    /// (`docs/measurements/sqp.md`, "Warm-start floor and tolerance forcing"). Clarabel
    /// ignores it.
    pub qp_warm_start: Option<f64>,
    /// Before each warm-started banded QP, try the active set its start suggests (the rows
    /// whose multiplier exceeds their slack: the previous iterate's, or in the first QP of an
    /// MPC step the planner's shifted ones): one equality-constrained solve, accepted only if
    /// it passes the interior point's own convergence test, else the interior point runs
    /// ([`crate::banded::BandedQpSettings::active_set_guess`]). Default on: in the MPC the
    /// active set rarely changes between steps, so most QPs take one factorisation
    /// (`docs/decisions/0003-banded-qp-with-active-set-guess.md`).
    pub qp_active_set_guess: bool,
}

impl Default for SqpSettings {
    fn default() -> Self {
        Self {
            tolerance: 1e-8,
            acceptable_tolerance: 1e-6,
            constraint_tolerance: 1e-8,
            max_iterations: 200,
            time_limit: None,
            hessian: HessianMode::Exact,
            armijo: 1e-4,
            backtrack: 0.5,
            min_step: 1e-12,
            second_order_correction: true,
            second_order: true,
            rti: false,
            qp_tolerance: 1e-10,
            qp_forcing: 1e-2,
            qp_tolerance_max: 1e-9,
            qp_max_iterations: 200,
            qp_equilibration: false,
            qp_solver: QpSolver::Banded,
            qp_warm_start: Some(1e-6),
            qp_active_set_guess: true,
        }
    }
}

impl SqpSettings {
    /// The default settings with real-time iteration switched on.
    pub fn rti() -> Self {
        Self {
            rti: true,
            // RTI's one QP sits at `err` ≈ 1e-2, where 1e-6 is already far below the step's
            // own error (see `qp_forcing`); full SQP's tighter cap would only add iterations.
            qp_tolerance_max: 1e-6,
            ..Self::default()
        }
    }

    /// Sets [`SqpSettings::max_iterations`].
    pub fn with_max_iterations(mut self, n: u32) -> Self {
        self.max_iterations = n;
        self
    }

    /// Sets [`SqpSettings::time_limit`].
    pub fn with_time_limit(mut self, limit: Duration) -> Self {
        self.time_limit = Some(limit);
        self
    }

    /// Sets [`SqpSettings::hessian`].
    pub fn with_hessian(mut self, mode: HessianMode) -> Self {
        self.hessian = mode;
        self
    }

    /// Sets [`SqpSettings::qp_solver`].
    pub fn with_qp_solver(mut self, solver: QpSolver) -> Self {
        self.qp_solver = solver;
        self
    }

    /// Checks every field's range.
    ///
    /// # Errors
    /// [`SolverError::InvalidSettings`] naming the first bad field.
    pub fn validate(&self) -> Result<(), SolverError> {
        let bad = |field: &str, value: &dyn std::fmt::Display, allowed: &str| {
            Err(SolverError::InvalidSettings(InvalidSetting::new(
                field,
                value,
                format!("out of range (allowed: {allowed})"),
            )))
        };
        let positive = |x: f64| x.is_finite() && x > 0.0;
        const POSITIVE: &str = "finite and > 0";
        if !positive(self.tolerance) {
            return bad("tolerance", &self.tolerance, POSITIVE);
        }
        if !(positive(self.acceptable_tolerance) && self.acceptable_tolerance >= self.tolerance) {
            return bad(
                "acceptable_tolerance",
                &self.acceptable_tolerance,
                "finite and >= tolerance",
            );
        }
        if !positive(self.constraint_tolerance) {
            return bad("constraint_tolerance", &self.constraint_tolerance, POSITIVE);
        }
        if self.max_iterations == 0 {
            return bad("max_iterations", &self.max_iterations, ">= 1");
        }
        if !(self.armijo > 0.0 && self.armijo < 0.5) {
            return bad("armijo", &self.armijo, "in (0, 0.5)");
        }
        if !(self.backtrack > 0.0 && self.backtrack < 1.0) {
            return bad("backtrack", &self.backtrack, "in (0, 1)");
        }
        if !(self.min_step > 0.0 && self.min_step < 1.0) {
            return bad("min_step", &self.min_step, "in (0, 1)");
        }
        if !positive(self.qp_tolerance) {
            return bad("qp_tolerance", &self.qp_tolerance, POSITIVE);
        }
        if !(self.qp_forcing.is_finite() && self.qp_forcing >= 0.0) {
            return bad("qp_forcing", &self.qp_forcing, "finite and >= 0");
        }
        if !positive(self.qp_tolerance_max) {
            return bad("qp_tolerance_max", &self.qp_tolerance_max, POSITIVE);
        }
        if self.qp_max_iterations == 0 {
            return bad("qp_max_iterations", &self.qp_max_iterations, ">= 1");
        }
        if let Some(floor) = self.qp_warm_start {
            if !positive(floor) {
                return bad("qp_warm_start", &floor, POSITIVE);
            }
        }
        Ok(())
    }
}
