//! The Ipopt backend of corridor: [`IpoptSolver`] implements [`corridor_nlp::NlpSolver`] over
//! Ipopt's C interface (through `ipopt-sys`), soundly and silently.
//!
//! ```
//! use corridor_ipopt::{IpoptSettings, IpoptSolver};
//! use corridor_nlp::{EvalError, Nlp, NlpSolver, SolveStatus, SparsityPattern};
//!
//! /// min (x0 - 1)^2 + (x1 - 2)^2  s.t.  x0 + x1 = 1.
//! struct Small {
//!     jac: SparsityPattern,
//!     hess: SparsityPattern,
//! }
//! impl Nlp for Small {
//!     fn num_variables(&self) -> usize { 2 }
//!     fn num_constraints(&self) -> usize { 1 }
//!     fn variable_bounds(&self, lo: &mut [f64], hi: &mut [f64]) {
//!         lo.fill(f64::NEG_INFINITY);
//!         hi.fill(f64::INFINITY);
//!     }
//!     fn constraint_bounds(&self, lo: &mut [f64], hi: &mut [f64]) {
//!         lo[0] = 1.0;
//!         hi[0] = 1.0;
//!     }
//!     fn initial_point(&self, x: &mut [f64]) { x.fill(0.0); }
//!     fn objective(&mut self, x: &[f64]) -> Result<f64, EvalError> {
//!         Ok((x[0] - 1.0).powi(2) + (x[1] - 2.0).powi(2))
//!     }
//!     fn objective_gradient(&mut self, x: &[f64], g: &mut [f64]) -> Result<(), EvalError> {
//!         g[0] = 2.0 * (x[0] - 1.0);
//!         g[1] = 2.0 * (x[1] - 2.0);
//!         Ok(())
//!     }
//!     fn constraints(&mut self, x: &[f64], g: &mut [f64]) -> Result<(), EvalError> {
//!         g[0] = x[0] + x[1];
//!         Ok(())
//!     }
//!     fn jacobian_pattern(&self) -> &SparsityPattern { &self.jac }
//!     fn jacobian_values(&mut self, _x: &[f64], v: &mut [f64]) -> Result<(), EvalError> {
//!         v.fill(1.0);
//!         Ok(())
//!     }
//!     fn hessian_pattern(&self) -> &SparsityPattern { &self.hess }
//!     fn hessian_values(
//!         &mut self, _x: &[f64], sigma: f64, _l: &[f64], v: &mut [f64],
//!     ) -> Result<(), EvalError> {
//!         v.fill(2.0 * sigma);
//!         Ok(())
//!     }
//! }
//!
//! let mut nlp = Small {
//!     jac: SparsityPattern::try_new(1, 2, vec![0, 0], vec![0, 1]).unwrap(),
//!     hess: SparsityPattern::try_new_lower(2, vec![0, 1], vec![0, 1]).unwrap(),
//! };
//! let mut solver = IpoptSolver::new(IpoptSettings::default().with_tolerance(1e-10))?;
//! let cold = solver.solve(&mut nlp, None)?;
//! assert_eq!(cold.status, SolveStatus::Solved);
//! assert!((cold.x[0] - 0.0).abs() < 1e-8 && (cold.x[1] - 1.0).abs() < 1e-8);
//!
//! // Warm start: the primal start comes from `Nlp::initial_point`, the multipliers from here.
//! let warm = solver.solve(&mut nlp, Some(&cold.multipliers))?;
//! assert!(warm.status.is_success());
//! # Ok::<(), corridor_nlp::SolverError>(())
//! ```
//!
//! # What a solve does
//!
//! - **Validation first.** Sizes, patterns (the Hessian's lower triangle), bounds, the start
//!   point and warm-start multipliers are checked before C sees them:
//!   [`corridor_nlp::SolverError::InvalidProblem`] / `InvalidWarmStart`. Settings are checked
//!   when the solver is built ([`IpoptSolver::new`]); raw options against the option table of
//!   Ipopt 3.11.9 (name, type, range, allowed strings), because Ipopt prints to stdout for any
//!   option it rejects.
//! - **One problem per solve.** Ipopt 3.11 copies the bounds in `CreateIpoptProblem` and has
//!   no setter, and its C interface re-initialises everything inside every `IpoptSolve`, so
//!   creating, solving and freeing a problem per call costs the same as re-solving one
//!   (measured). An MPC loop therefore just calls [`corridor_nlp::NlpSolver::solve`] every
//!   step with the new data in its [`corridor_nlp::Nlp`]. Why not a persistent C++
//!   `IpoptApplication`: `docs/decisions/0016-one-ipopt-problem-per-solve.md`.
//! - **A process-wide lock** covers each problem's whole life — create, options, solve and
//!   free. Debian's Ipopt with sequential MUMPS is not thread-safe (two threads crash within
//!   ~100 solves, sometimes via MUMPS's `MPI_ABORT` with exit status 0), and a lock around
//!   `IpoptSolve` alone still crashed. Solves from several threads are safe and serialised.
//!   A solve started from inside a callback is refused ([`corridor_nlp::SolverError::Backend`]).
//! - **Callbacks** catch panics, never form a `&mut [f64]` over Ipopt's uninitialised output
//!   buffers before zeroing them, and handle `m == 0` and null pointers. Once one fails
//!   ([`corridor_nlp::EvalError`] or a panic), every later callback — the per-iteration one
//!   included — returns FALSE, so Ipopt stops with `User_Requested_Stop`, and the solve
//!   returns `SolverError::Evaluation` / `SolverError::CallbackPanic`: a failure is never
//!   reported as success (a FALSE during a line search alone would only shorten the step).
//! - **Termination is a status.** [`corridor_nlp::SolveStatus`] maps Ipopt's
//!   `ApplicationReturnStatus`; `Maximum_CpuTime_Exceeded` and the wall-clock limit of
//!   [`IpoptSettings::time_limit`] (checked at each iteration; 3.11 has no `max_wall_time`)
//!   are `TimeLimit`, an [`IpoptSolver::with_interrupt`] flag is `UserStop`.
//! - **Multipliers** follow `corridor_nlp`'s convention (Ipopt's signs). Ipopt 3.11 returns
//!   zero bound multipliers for fixed variables (`x_L = x_U`, which it removes); the wrapper
//!   reconstructs them from stationarity at the final point (one extra gradient and Jacobian
//!   evaluation, only when the problem has fixed variables), so warm starts and KKT checks
//!   stay right.
//! - **Linear solver.** [`LinearSolver::Ldl`] by default where the linked Ipopt has the HSL
//!   loader (Debian's 3.11.9 does), else MUMPS. `Ldl` registers corridor-ldl's sparse LDLᵀ
//!   with Ipopt's HSL loader as MA27 (once per process; the adapter keeps no global state —
//!   order, pairing and factors live in the arrays Ipopt passes) and sets
//!   `linear_solver ma27`: ~40 % fewer instructions per double-lane-change solve than MUMPS
//!   (`docs/decisions/0002-own-ldlt-behind-ma27-hooks.md`).
//! - **Silence.** `print_level 0`, `sb yes` and `option_file_name ""` by default: nothing
//!   reaches stdout, and a stray `ipopt.opt` changes nothing.
//! - **Warm start.** Given multipliers, the solve passes `mult_g`, `mult_x_L`, `mult_x_U`
//!   and sets `warm_start_init_point yes` with the small pushes and `mu_init` of
//!   [`WarmStart`]; HS071 from its solution then takes 1 iteration instead of 8.
//!
//! Without the default feature `ffi` only the settings types are built and no C library is
//! needed.
#![cfg_attr(docsrs, feature(doc_cfg))]
#![deny(missing_docs)]

#[cfg(all(feature = "ffi", ipopt_hsl_loader))]
mod ma27;
mod options;
mod settings;
#[cfg(feature = "ffi")]
mod solver;

pub use options::OptionValue;
pub use settings::{DerivativeTest, Hessian, IpoptSettings, LinearSolver, MuStrategy, WarmStart};
#[cfg(feature = "ffi")]
#[cfg_attr(docsrs, doc(cfg(feature = "ffi")))]
pub use solver::IpoptSolver;

/// The kind of an option in Ipopt's table (for the crate's own table test; not API).
#[doc(hidden)]
#[derive(Clone, Debug, PartialEq)]
pub enum __OptionKind {
    /// Allowed strings.
    Str(Vec<String>),
    /// Inclusive integer bounds.
    Int(Option<i32>, Option<i32>),
    /// Number bounds with strictness.
    Num(Option<(f64, bool)>, Option<(f64, bool)>),
}

/// The option table as plain data (for the crate's own table test; not API).
#[doc(hidden)]
pub fn __option_table() -> Vec<(&'static str, __OptionKind)> {
    use options::Kind;
    options::all()
        .iter()
        .map(|s| {
            let kind = match s.kind {
                Kind::Str(v) => __OptionKind::Str(v.iter().map(|s| s.to_string()).collect()),
                Kind::Int(lo, hi) => __OptionKind::Int(lo, hi),
                Kind::Num(lo, hi) => __OptionKind::Num(
                    lo.map(|b| (b.value, b.strict)),
                    hi.map(|b| (b.value, b.strict)),
                ),
            };
            (s.name, kind)
        })
        .collect()
}

/// The README's examples, compiled and run as doctests.
#[cfg(all(doctest, feature = "ffi"))]
#[doc = include_str!("../README.md")]
struct ReadmeDoctests;
