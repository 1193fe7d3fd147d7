//! The nonlinear program (NLP) interface of corridor: what a backend needs, and nothing of
//! the MPC problem.
//!
//! - [`Nlp`]: a smooth NLP `min f(x) s.t. g_L <= g(x) <= g_U, x_L <= x <= x_U` with exact
//!   first and second derivatives in sparse triplet form.
//! - [`NlpSolver`]: what a backend (Ipopt, SQP) implements, so callers choose a backend by
//!   value at run time; a solve ends in a [`Solution`] with a [`SolveStatus`], or, when it
//!   could not run, in a [`SolverError`] whose reasons are typed ([`ProblemError`],
//!   [`InvalidSetting`], [`WarmStartError`], the [`Callback`] that panicked,
//!   [`BackendFailure`] with the backend's native status code where it has one).
//! - [`Hooked`]: forwards every call to another [`Nlp`] with an [`EvalHook`] around each
//!   evaluation (timing, injected faults, slowness in tests).
//! - [`kkt`]: first-order optimality residuals of a solution, for checking any backend.
//!
//! The paper's MPC problem transcribed into an [`Nlp`] is the crate `corridor-mpc`.
//!
//! # Conventions (shared by every backend)
//!
//! - Indices are 0-based. Sparse matrices are triplets `(row, col)` listed once each, in a
//!   fixed order given by a [`SparsityPattern`]; values are written in that order.
//! - The Hessian is that of the Lagrangian `L = sigma f(x) + lambda^T g(x)` (Ipopt's
//!   convention), lower triangle only (`row >= col`).
//! - Bound multipliers `z_L, z_U >= 0` and constraint multipliers `lambda` satisfy, at a
//!   KKT point, `grad f + J^T lambda - z_L + z_U = 0`.
//! - An infinite bound (`f64::INFINITY` / `f64::NEG_INFINITY`) means "no bound".
#![deny(missing_docs)]
#![forbid(unsafe_code)]

mod error;
mod hooked;
pub mod kkt;
mod problem;
mod solver;
mod sparsity;

pub use error::{
    check_bounds, ArgumentMismatch, BackendFailure, BoundKind, Callback, InvalidSetting, Matrix,
    MultiplierVector, ProblemError, SolverError, WarmStartError,
};
pub use hooked::{EvalHook, Evaluation, Hooked};
pub use problem::{EvalError, Nlp};
pub use solver::{earlier_limit, Multipliers, NlpSolver, Solution, SolveStatus, SolverKind};
pub use sparsity::{SparsityError, SparsityPattern};

/// The README's examples, compiled and run as doctests.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeDoctests;
