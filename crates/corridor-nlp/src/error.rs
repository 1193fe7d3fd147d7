//! Why a solve could not run: [`SolverError`] and the typed reasons it carries.

use crate::{EvalError, Evaluation};
use std::fmt;
use thiserror::Error;

/// A solve could not run, or was corrupted by a failing callback.
#[derive(Clone, Debug, Error, PartialEq)]
#[non_exhaustive]
pub enum SolverError {
    /// The problem is malformed (dimensions, bounds, patterns, start point).
    #[error("invalid problem: {0}")]
    InvalidProblem(#[from] ProblemError),
    /// The settings are invalid or cannot work with this build of the backend.
    #[error("invalid settings: {0}")]
    InvalidSettings(#[from] InvalidSetting),
    /// The warm-start data has the wrong size or holds non-finite numbers.
    #[error("invalid warm start: {0}")]
    InvalidWarmStart(#[from] WarmStartError),
    /// An evaluation of the problem failed during the solve.
    #[error("evaluation failed during the solve: {0}")]
    Evaluation(#[from] EvalError),
    /// A problem callback panicked; the panic was caught and the solve stopped.
    #[error("a problem callback panicked ({callback}): {message}")]
    CallbackPanic {
        /// Which callback panicked.
        callback: Callback,
        /// The panic message.
        message: String,
    },
    /// The backend itself failed (e.g. the C library refused to create the problem).
    #[error("backend failure: {0}")]
    Backend(#[from] BackendFailure),
}

/// A callback a backend makes during a solve.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum Callback {
    /// An evaluation of the problem's functions or derivatives (their structure included).
    Evaluation(Evaluation),
    /// The backend's per-iteration callback (Ipopt's intermediate callback).
    Intermediate,
    /// Somewhere in the solve: the backend does not tell its callbacks apart there.
    Solve,
}

impl fmt::Display for Callback {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Callback::Evaluation(e) => write!(f, "{} evaluation", e.name()),
            Callback::Intermediate => f.write_str("per-iteration callback"),
            Callback::Solve => f.write_str("during the solve"),
        }
    }
}

/// A sparse matrix of the problem.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Matrix {
    /// The constraint Jacobian (`m x n`).
    Jacobian,
    /// The Hessian of the Lagrangian (`n x n`, lower triangle).
    Hessian,
}

impl fmt::Display for Matrix {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Matrix::Jacobian => "Jacobian",
            Matrix::Hessian => "Hessian",
        })
    }
}

/// Which bounds of the problem.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum BoundKind {
    /// Variable bounds `x_L <= x <= x_U`.
    Variable,
    /// Constraint bounds `g_L <= g(x) <= g_U`.
    Constraint,
}

impl fmt::Display for BoundKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            BoundKind::Variable => "variable",
            BoundKind::Constraint => "constraint",
        })
    }
}

/// What is malformed about a problem.
#[derive(Clone, Debug, Error, PartialEq)]
#[non_exhaustive]
pub enum ProblemError {
    /// The problem has no variables and the backend needs at least one.
    #[error("the backend needs at least one variable")]
    NoVariables,
    /// A size or index does not fit the backend's index type.
    #[error("{what} = {value} exceeds the backend's index range (at most {max})")]
    IndexRange {
        /// What it counts or indexes (`number of variables`, `Hessian row`, …).
        what: &'static str,
        /// Its value.
        value: usize,
        /// The largest value the backend takes.
        max: u64,
    },
    /// A sparsity pattern's shape is not the problem's.
    #[error(
        "the {matrix} pattern is {rows}x{cols}, the problem needs {expected_rows}x{expected_cols}"
    )]
    PatternShape {
        /// Which matrix.
        matrix: Matrix,
        /// Rows of the pattern.
        rows: usize,
        /// Columns of the pattern.
        cols: usize,
        /// Rows the problem needs (`m` for the Jacobian, `n` for the Hessian).
        expected_rows: usize,
        /// Columns the problem needs (`n`).
        expected_cols: usize,
    },
    /// A Hessian pattern entry above the diagonal (only the lower triangle is allowed).
    #[error("Hessian entry {entry} at ({row}, {col}) is above the diagonal (lower triangle only)")]
    HessianAboveDiagonal {
        /// Position of the entry in the pattern.
        entry: usize,
        /// Its row.
        row: usize,
        /// Its column.
        col: usize,
    },
    /// Bounds that are not an interval (NaN, `lower > upper`, `lower = +inf` or
    /// `upper = -inf`).
    #[error("{kind} {index} has bounds [{lower}, {upper}], not an interval")]
    Bounds {
        /// Variable or constraint bounds.
        kind: BoundKind,
        /// Index of the variable or constraint.
        index: usize,
        /// Its lower bound.
        lower: f64,
        /// Its upper bound.
        upper: f64,
    },
    /// An entry of the initial point is NaN or infinite.
    #[error("initial point entry {index} is not finite ({value})")]
    InitialPoint {
        /// Index of the entry.
        index: usize,
        /// Its value.
        value: f64,
    },
    /// The backend found more equality constraints than free variables; `status` is its
    /// native return code.
    #[error(
        "too few degrees of freedom (more equality constraints than free variables; \
         status {status})"
    )]
    TooFewDegreesOfFreedom {
        /// The backend's return code (Ipopt's `ApplicationReturnStatus`).
        status: i32,
    },
    /// The backend rejected the problem's definition; `status` is its native return code.
    #[error("the backend rejected the problem definition (status {status})")]
    Rejected {
        /// The backend's return code (Ipopt's `ApplicationReturnStatus`).
        status: i32,
    },
}

/// Checks that every `lower[i]..=upper[i]` of `kind` is an interval (not NaN, `lower <=
/// upper`, `lower < +inf`, `upper > -inf`; infinite bounds mean "no bound").
///
/// # Errors
/// [`ProblemError::Bounds`] for the first that is not.
pub fn check_bounds(kind: BoundKind, lower: &[f64], upper: &[f64]) -> Result<(), ProblemError> {
    for (index, (&l, &u)) in lower.iter().zip(upper).enumerate() {
        if l.is_nan() || u.is_nan() || l > u || l == f64::INFINITY || u == f64::NEG_INFINITY {
            return Err(ProblemError::Bounds {
                kind,
                index,
                lower: l,
                upper: u,
            });
        }
    }
    Ok(())
}

/// A setting a backend refuses: which one, its value, and why.
#[derive(Clone, Debug, Error, PartialEq, Eq)]
#[error("`{setting}` = {value}: {reason}")]
pub struct InvalidSetting {
    /// The setting: a field of the backend's settings (`tolerance`,
    /// `warm_start.bound_frac`) or one of the backend's own options (`mu_oracle`).
    pub setting: String,
    /// Its value as given, as text (quoted for strings).
    pub value: String,
    /// Why it is refused, in the backend's words (the allowed range or values, the field
    /// that manages it, …).
    pub reason: String,
}

impl InvalidSetting {
    /// `setting` = `value` refused for `reason`.
    pub fn new(
        setting: impl Into<String>,
        value: impl fmt::Display,
        reason: impl Into<String>,
    ) -> Self {
        Self {
            setting: setting.into(),
            value: value.to_string(),
            reason: reason.into(),
        }
    }
}

/// One of the multiplier vectors of a warm start ([`Multipliers`](crate::Multipliers)).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum MultiplierVector {
    /// `g`: the constraint multipliers `lambda` (length `m`).
    G,
    /// `x_lower`: the lower-bound multipliers `z_L` (length `n`).
    XLower,
    /// `x_upper`: the upper-bound multipliers `z_U` (length `n`).
    XUpper,
}

impl fmt::Display for MultiplierVector {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            MultiplierVector::G => "g",
            MultiplierVector::XLower => "x_lower",
            MultiplierVector::XUpper => "x_upper",
        })
    }
}

/// What is wrong with a warm start's multipliers.
#[derive(Clone, Debug, Error, PartialEq)]
#[non_exhaustive]
pub enum WarmStartError {
    /// A vector has the wrong length.
    #[error("multipliers.{vector} has length {len}, expected {expected}")]
    Length {
        /// Which vector.
        vector: MultiplierVector,
        /// Its length.
        len: usize,
        /// The length the problem needs.
        expected: usize,
    },
    /// An entry is NaN or infinite.
    #[error("multipliers.{vector}[{index}] = {value} is not finite")]
    NonFinite {
        /// Which vector.
        vector: MultiplierVector,
        /// Index of the entry.
        index: usize,
        /// Its value.
        value: f64,
    },
}

/// How a backend itself failed.
#[derive(Clone, Debug, Error, PartialEq)]
#[non_exhaustive]
pub enum BackendFailure {
    /// A solve was started from inside one of the backend's own callbacks (the backend is
    /// not reentrant).
    #[error(
        "a solve was started from inside a callback of the same backend (nested solves are \
         not supported)"
    )]
    Reentered,
    /// The backend's library could not create the problem.
    #[error("the backend's library could not create the problem")]
    ProblemNotCreated,
    /// A linear solver the settings name is not available at run time.
    #[error("the linear solver {solver} is not available: {reason}")]
    LinearSolverMissing {
        /// The linear solver (`MA27`, …).
        solver: &'static str,
        /// What is missing.
        reason: &'static str,
    },
    /// The backend's library failed internally; `status` is its native return code.
    #[error("the backend failed internally (status {status})")]
    Internal {
        /// The backend's return code (Ipopt's `ApplicationReturnStatus`).
        status: i32,
    },
    /// The backend's library called a problem callback with arguments that do not fit the
    /// problem.
    #[error("the {callback} was called with {mismatch}")]
    CallbackArguments {
        /// The callback.
        callback: Callback,
        /// What did not fit.
        mismatch: ArgumentMismatch,
    },
    /// The backend's per-problem workspace was missing where it must exist (a bug).
    #[error("the backend's workspace is missing")]
    WorkspaceMissing,
}

/// How a backend's callback arguments did not fit the problem.
#[derive(Clone, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum ArgumentMismatch {
    /// The problem's sizes as the backend passed them.
    Dimensions {
        /// `n` as passed.
        n: i64,
        /// `m` as passed, when the callback takes one.
        m: Option<i64>,
        /// The problem's `n`.
        expected_n: usize,
        /// The problem's `m`.
        expected_m: usize,
    },
    /// The number of nonzeros of a matrix as the backend asked for them.
    Entries {
        /// Which matrix.
        matrix: Matrix,
        /// The number asked for.
        asked: i64,
        /// The pattern's number.
        expected: usize,
    },
    /// A pointer argument that must not be null was null.
    NullPointer {
        /// The argument (`x`, `grad_f`, `lambda`, …).
        argument: &'static str,
    },
}

impl fmt::Display for ArgumentMismatch {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ArgumentMismatch::Dimensions {
                n,
                m,
                expected_n,
                expected_m,
            } => match m {
                Some(m) => write!(
                    f,
                    "n = {n}, m = {m}; the problem has n = {expected_n}, m = {expected_m}"
                ),
                None => write!(f, "n = {n}; the problem has n = {expected_n}"),
            },
            ArgumentMismatch::Entries {
                matrix,
                asked,
                expected,
            } => write!(
                f,
                "{asked} {matrix} entries asked for; the problem has {expected}"
            ),
            ArgumentMismatch::NullPointer { argument } => {
                write!(f, "a null `{argument}` pointer")
            }
        }
    }
}
