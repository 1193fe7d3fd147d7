//! A pure-Rust SQP backend for corridor: [`SqpSolver`] implements
//! [`corridor_nlp::NlpSolver`], as full SQP (line search on an l1 merit function, iterated to
//! the KKT tolerance) or as real-time iteration (one QP per call, [`SqpSettings::rti`]).
//!
//! # Method
//!
//! Each iteration solves the QP
//!
//! ```text
//! minimise 1/2 d^T B d + grad f(x)^T d  s.t.  g_L <= g(x) + J(x) d <= g_U,  x_L <= x + d <= x_U
//! ```
//!
//! with the banded interior-point solver of [`banded`] when the problem's KKT system is banded
//! in its own variable order (the multiple-shooting MPC: `O(N)` per QP, no allocation after
//! setup), and with Clarabel (sparse interior point, set up once per problem shape and then
//! only updated) otherwise, for any QP the banded solver does not finish, and for the elastic
//! QPs ([`SqpSettings::qp_solver`], [`QpSolver`]). Both solve the same QP data in the same
//! convention; [`SolveReport`] counts which one answered.
//!
//! - **Hessian.** `B` is the exact Hessian of the Lagrangian `f + lambda^T g` at the current
//!   multipliers ([`HessianMode::Exact`]) or the objective's Hessian alone
//!   ([`HessianMode::GaussNewton`]). Both QP solvers need `B` positive semidefinite (the
//!   banded one factorises without pivoting), so it is
//!   convexified in two stages, each checked by a Cholesky factorisation of `B` in envelope
//!   storage (a band for the multiple-shooting MPC, so `O(N)`):
//!   1. add `rho J_E^T J_E` (and `rho J_E^T c_E` to the linear term), where `J_E`, `c_E` are the
//!      equality rows' Jacobian and residual. On the QP's feasible set
//!      `J_E d + c_E = 0` this term and its gradient vanish, so the QP's solution and
//!      multipliers are exactly those of the unmodified QP; it makes `B` positive definite
//!      whenever the Hessian is positive definite on the null space of `J_E` (Finsler's lemma).
//!      `rho` is tried from the last value / 10 upwards by factors of 10 (0 on the first
//!      solve of a problem shape; the value is kept between solves of the same shape, so an
//!      MPC step starts where the previous one ended).
//!   2. only if that fails, add the same term for the inequality rows whose multipliers
//!      mark them active, `rho (J_E^T J_E + J_A^T J_A)` (the offset of a row inside its bound
//!      taken as 0): second-order sufficiency asks for positive curvature only on the null
//!      space of the equality *and* active rows, and behind a binding lead gap the Hessian is
//!      indefinite on the dynamics' null space for every `rho`. Where the estimate is right
//!      the QP's solution is again exactly the unmodified QP's.
//!   3. only if that fails too (negative curvature along the active-set-feasible directions),
//!      add `delta I`, increased by factors of 8 from the last
//!      value / 4 (Ipopt-style). This changes the step but keeps it a descent direction.
//! - **Globalisation.** Backtracking (Armijo) line search on `f + mu ||violation||_1`, `mu`
//!   kept above `1.1 need`, `need = ||lambda_QP||_inf + rho ||c_E||_2^2 / ||violation||_1`
//!   (plus the active rows' term of stage 2), raised to `2 need` when below and halved towards
//!   `2 need` when above (Powell's update), with one second-order correction
//!   when the full step is rejected. Multipliers move with the step length.
//! - **Infeasible QPs.** When the QP solver certifies the QP infeasible (or its multipliers blow up,
//!   a nearly inconsistent linearisation), the elastic QP is solved instead: every constraint
//!   row may be violated at a linear cost; the variable bounds stay hard. If the elastic QP
//!   cannot reduce the linearised l1 violation, the point is a stationary point of the
//!   violation and the solve stops with [`corridor_nlp::SolveStatus::Infeasible`].
//! - **Termination** uses Ipopt's scaled error
//!   `max(stationarity / s_d, primal infeasibility, complementarity / s_c)` with Ipopt's `s_d`,
//!   `s_c` (`s_max = 100`) and its gradient-based objective scaling (the objective is scaled so
//!   that its gradient at the start has infinity norm at most 100). `Solved` needs it below
//!   [`SqpSettings::tolerance`] and the largest constraint violation below
//!   [`SqpSettings::constraint_tolerance`]. Multipliers follow the Ipopt convention
//!   (`grad f + J^T lambda - z_L + z_U = 0`), so [`corridor_nlp::kkt::residuals`] checks them.
//!
//! - **Second-order points** ([`SqpSettings::second_order`], on by default). At a point that
//!   meets the termination test, the Lagrangian's Hessian is tested on the null space of the
//!   active constraints ([`second_order`]: an envelope Cholesky of `H + rho A^T A + eps I`,
//!   which certifies that the reduced Hessian has no eigenvalue below
//!   `-eps = -1e-8 max(1, max_i |H_ii|)`). When the last QP's Hessian was convexified without
//!   the identity shift, that factorisation (at the previous iterate) already is the
//!   certificate and nothing is recomputed. Where the test fails, its failed pivot gives a
//!   direction of negative curvature; a step along it, pulled back onto the linearised
//!   constraints by a correction QP and accepted by the same l1 merit function, leaves the
//!   saddle, and the iterations continue. The same stage runs (at most every 10 iterations)
//!   at iterates within [`SqpSettings::acceptable_tolerance`] whose QP needed the identity
//!   shift: there the shifted QPs only creep towards a saddle.
//!
//! # Statuses
//!
//! `Solved` (with [`SqpSettings::second_order`]: a verified second-order point, see
//! [`SolveReport::second_order`]); `Acceptable` (iteration or time limit with the error below
//! [`SqpSettings::acceptable_tolerance`]; more than 15 consecutive iterates within it without
//! reaching the tolerance, like Ipopt's `acceptable_iter`; or a first-order point with negative
//! curvature that no negative-curvature step could leave); `MaxIterations`; `TimeLimit`; `Infeasible`;
//! `LineSearchFailed`; `NumericalError` (the QP solver failed, or no convexification worked);
//! `InvalidNumber` (a function value or derivative is NaN or infinite); `Diverging`.
//! Bad input (dimensions, patterns, bounds, warm-start lengths) is an `Err`, never a status.
//!
//! # Real-time iteration
//!
//! With [`SqpSettings::rti`] a solve takes exactly one full QP step from
//! [`corridor_nlp::Nlp::initial_point`] and the given multipliers (the planner's shifted warm
//! start), without line search, and returns [`corridor_nlp::SolveStatus::StepTaken`]: "one
//! Newton-type step was taken", **not** a convergence claim (the KKT error is not computed);
//! its [`kind`](corridor_nlp::NlpSolver::kind) is
//! [`SolverKind::RealTimeIteration`](corridor_nlp::SolverKind::RealTimeIteration).
//! It returns `Infeasible` if the QP needed the elastic mode, and the other failure statuses as
//! above. [`SqpSolver::last_report`] gives the preparation (evaluation, convexification, QP
//! data) and feedback (QP solve and step) times.
#![deny(missing_docs)]
#![forbid(unsafe_code)]

mod band;
pub mod banded;
mod envelope;
mod qp;
pub mod second_order;
mod settings;
mod solver;
mod tracked;

pub use second_order::{verify_second_order, SecondOrder};
pub use settings::{HessianMode, QpSolver, SqpSettings};
pub use solver::{SolveReport, SqpSolver};

/// The README's examples, compiled and run as doctests.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeDoctests;
