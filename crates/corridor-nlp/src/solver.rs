//! The [`NlpSolver`] trait that every backend implements, and what a solve returns.

use crate::{MultiplierVector, Nlp, SolverError, WarmStartError};
use std::time::Duration;

/// How a solve that ran ended. A termination is a status, not an error: only
/// [`SolveStatus::Solved`] and [`SolveStatus::Acceptable`] mean the point is optimal;
/// [`SolveStatus::StepTaken`] is a real-time iteration's one step.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum SolveStatus {
    /// Converged to the requested tolerance.
    Solved,
    /// Converged to the backend's looser "acceptable" tolerance.
    Acceptable,
    /// A real-time iteration ([`SolverKind::RealTimeIteration`]) took its one step from the
    /// start point and stopped, as designed, without checking convergence. The point is not
    /// an optimum; the caller decides whether to use it.
    StepTaken,
    /// Stopped at the iteration limit.
    MaxIterations,
    /// Stopped at the wall-clock (or CPU) time limit.
    TimeLimit,
    /// The problem appears locally infeasible.
    Infeasible,
    /// Ipopt's feasibility restoration failed (or the SQP's elastic phase did).
    RestorationFailed,
    /// The line search (or filter) could not make progress.
    LineSearchFailed,
    /// The search direction became too small to make progress.
    SearchDirectionTooSmall,
    /// The iterates diverged (grew without bound).
    Diverging,
    /// The caller (or a callback) asked the solver to stop.
    UserStop,
    /// A function value or derivative was NaN or infinite and the solver could not recover.
    InvalidNumber,
    /// The linear algebra (factorisation, QP subproblem) failed numerically.
    NumericalError,
    /// Any other backend-specific termination; the code is the backend's own.
    Other(i32),
    /// No solve has written this solution yet ([`Solution::empty`]).
    NotSolved,
}

impl SolveStatus {
    /// Whether the point returned satisfies the optimality conditions (to the requested or
    /// the acceptable tolerance).
    pub fn is_success(self) -> bool {
        matches!(self, SolveStatus::Solved | SolveStatus::Acceptable)
    }

    /// Whether the backend delivered the point it is designed to return: a converged one
    /// ([`is_success`](Self::is_success)) or a real-time iteration's step
    /// ([`SolveStatus::StepTaken`]).
    pub fn delivered(self) -> bool {
        self.is_success() || self == SolveStatus::StepTaken
    }

    /// The status's name in reports: its variant in lower case (`solved`, `acceptable`,
    /// `maxiterations`, `timelimit`, `other(3)`, …), and `step_taken` for
    /// [`SolveStatus::StepTaken`], `not_solved` for [`SolveStatus::NotSolved`].
    pub fn label(self) -> String {
        match self {
            SolveStatus::StepTaken => "step_taken".into(),
            SolveStatus::NotSolved => "not_solved".into(),
            other => format!("{other:?}").to_lowercase(),
        }
    }
}

/// What a backend's solve is: the acceptance rule a caller applies to its result depends on
/// it, so it is declared by the backend, never inferred from its name.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum SolverKind {
    /// Iterates until it converges or a limit stops it (Ipopt, full SQP): a point is
    /// optimal when its status [`is_success`](SolveStatus::is_success).
    Converging,
    /// Takes one step from the start point per solve and returns
    /// [`SolveStatus::StepTaken`] (SQP real-time iteration): the caller checks the point.
    RealTimeIteration,
}

/// Lagrange multipliers, in the sign convention of the crate docs.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Multipliers {
    /// `lambda`, one per constraint (length `m`).
    pub g: Vec<f64>,
    /// `z_L >= 0`, one per variable (length `n`; zero where there is no lower bound).
    pub x_lower: Vec<f64>,
    /// `z_U >= 0`, one per variable (length `n`; zero where there is no upper bound).
    pub x_upper: Vec<f64>,
}

impl Multipliers {
    /// All-zero multipliers for `n` variables and `m` constraints.
    pub fn zeros(n: usize, m: usize) -> Self {
        Self {
            g: vec![0.0; m],
            x_lower: vec![0.0; n],
            x_upper: vec![0.0; n],
        }
    }

    /// Checks that these multipliers fit a problem with `n` variables and `m` constraints
    /// and are finite (what a backend checks before a warm start).
    ///
    /// # Errors
    /// [`WarmStartError`] for the first vector of the wrong length or with a non-finite
    /// entry (in the order `g`, `x_lower`, `x_upper`).
    pub fn check(&self, n: usize, m: usize) -> Result<(), WarmStartError> {
        for (v, expected, vector) in [
            (&self.g, m, MultiplierVector::G),
            (&self.x_lower, n, MultiplierVector::XLower),
            (&self.x_upper, n, MultiplierVector::XUpper),
        ] {
            if v.len() != expected {
                return Err(WarmStartError::Length {
                    vector,
                    len: v.len(),
                    expected,
                });
            }
            if let Some(index) = v.iter().position(|x| !x.is_finite()) {
                return Err(WarmStartError::NonFinite {
                    vector,
                    index,
                    value: v[index],
                });
            }
        }
        Ok(())
    }
}

/// What a solve returns: the last iterate, whatever the status.
#[derive(Clone, Debug, PartialEq)]
pub struct Solution {
    /// How the solve ended.
    pub status: SolveStatus,
    /// The final primal point (length `n`).
    pub x: Vec<f64>,
    /// Objective value `f(x)` at the final point.
    pub objective: f64,
    /// Constraint values `g(x)` at the final point (length `m`).
    pub g: Vec<f64>,
    /// Multipliers at the final point.
    pub multipliers: Multipliers,
    /// Number of (major) iterations taken.
    pub iterations: usize,
    /// Wall-clock time of the solve.
    pub solve_time: Duration,
}

impl Solution {
    /// A solution with empty vectors, to be filled by [`NlpSolver::solve_into`] (its status is
    /// [`SolveStatus::NotSolved`] until then).
    pub fn empty() -> Self {
        Self {
            status: SolveStatus::NotSolved,
            x: Vec::new(),
            objective: f64::NAN,
            g: Vec::new(),
            multipliers: Multipliers::default(),
            iterations: 0,
            solve_time: Duration::ZERO,
        }
    }
}

/// A backend that solves an [`Nlp`]: Ipopt, SQP, … chosen by value at run time.
///
/// The primal start is [`Nlp::initial_point`]; `warm` optionally supplies multipliers for a
/// warm start (backends that cannot use them ignore them).
///
/// # Time limits
///
/// [`set_time_limit`](NlpSolver::set_time_limit) is required (no default that could silently
/// ignore it): a caller with a deadline (the MPC planner's per-step budget) sets the wall-clock
/// limit of the following solves. A solve stopped by it returns `Ok` with
/// [`SolveStatus::TimeLimit`] (or `Acceptable` when the backend's acceptable tolerance holds)
/// and its last iterate. The clock starts when [`solve`](NlpSolver::solve) is called, so time
/// spent waiting for a lock inside the backend counts. How promptly a backend stops is its own:
/// Ipopt checks between iterations, the SQP backend between QPs and inside each QP.
pub trait NlpSolver {
    /// Short name of the backend (`"ipopt"`, `"sqp"`, …), for reports only.
    fn name(&self) -> &str;

    /// Whether the backend converges or takes one real-time iteration per solve. Required,
    /// so that a wrapper cannot silently change how its results are judged.
    fn kind(&self) -> SolverKind;

    /// Sets an extra wall-clock limit for every following solve (`None` removes it). A backend
    /// whose own settings also hold a limit stops at the earlier of the two.
    fn set_time_limit(&mut self, limit: Option<Duration>);

    /// Solves `nlp` from its initial point.
    ///
    /// # Errors
    /// [`SolverError`] when the solve could not run or a callback failed; a solve that ran
    /// and stopped returns `Ok` with its [`SolveStatus`].
    fn solve(
        &mut self,
        nlp: &mut dyn Nlp,
        warm: Option<&Multipliers>,
    ) -> Result<Solution, SolverError>;

    /// Solves `nlp` like [`solve`](NlpSolver::solve), writing the result into the
    /// caller-owned `out` (its vectors are resized to `n` and `m`; a backend that overrides
    /// this reuses their capacity, so a repeated solve of the same size need not allocate).
    ///
    /// The default implementation calls [`solve`](NlpSolver::solve) and moves its result
    /// into `out`. On `Err`, `out` holds unspecified (but valid) contents.
    ///
    /// # Errors
    /// As [`solve`](NlpSolver::solve).
    fn solve_into(
        &mut self,
        nlp: &mut dyn Nlp,
        warm: Option<&Multipliers>,
        out: &mut Solution,
    ) -> Result<(), SolverError> {
        *out = self.solve(nlp, warm)?;
        Ok(())
    }
}

impl<T: NlpSolver + ?Sized> NlpSolver for Box<T> {
    fn name(&self) -> &str {
        (**self).name()
    }
    fn kind(&self) -> SolverKind {
        (**self).kind()
    }
    fn set_time_limit(&mut self, limit: Option<Duration>) {
        (**self).set_time_limit(limit)
    }
    fn solve(
        &mut self,
        nlp: &mut dyn Nlp,
        warm: Option<&Multipliers>,
    ) -> Result<Solution, SolverError> {
        (**self).solve(nlp, warm)
    }
    fn solve_into(
        &mut self,
        nlp: &mut dyn Nlp,
        warm: Option<&Multipliers>,
        out: &mut Solution,
    ) -> Result<(), SolverError> {
        (**self).solve_into(nlp, warm, out)
    }
}

/// The earlier of two optional wall-clock limits (what a backend applies when both its settings
/// and [`NlpSolver::set_time_limit`] give one).
pub fn earlier_limit(a: Option<Duration>, b: Option<Duration>) -> Option<Duration> {
    match (a, b) {
        (Some(a), Some(b)) => Some(a.min(b)),
        (a, None) => a,
        (None, b) => b,
    }
}
