//! The nonlinear program (NLP) layer of corridor.
//!
//! - [`Nlp`]: a smooth NLP `min f(x) s.t. g_L <= g(x) <= g_U, x_L <= x <= x_U` with exact
//!   first and second derivatives in sparse triplet form.
//! - [`NlpSolver`]: what a backend (Ipopt, SQP) implements, so callers choose a backend by
//!   value at run time.
//! - [`Hooked`]: forwards every call to another [`Nlp`] with an [`EvalHook`] around each
//!   evaluation (timing, injected faults, slowness in tests).
//! - [`kkt`]: first-order optimality residuals of a solution, for checking any backend.
//! - [`MpcTranscription`]: the paper's MPC problem (section V) for any
//!   [`corridor_models::VehicleModel`], transcribed by multiple shooting into an [`Nlp`] with
//!   exact sparse first and second derivatives by automatic differentiation ([`ad`]). Its
//!   data is a [`ProblemData`] (serializable: one MPC problem can be stored as JSON and
//!   solved without the callables); where each variable and row sits is its [`Layout`].
//!   When the vehicle's [`corridor_models::Limits`] have a lateral-acceleration or a
//!   steering-rate limit, their rows follow every other row (see [`MpcTranscription`],
//!   "Model-owned constraints").
//!
//! # Example
//!
//! ```
//! use corridor_api::{CorridorSample, State};
//! use corridor_models::KinematicBicycle;
//! use corridor_nlp::{KinematicTranscription, Nlp, ProblemData, Rebuilt, PAPER_DT, PAPER_HORIZON};
//!
//! // A straight 5 m road along x; one MPC step at 10 m/s, paper weights with a = 1.
//! let road = |x: f64, _y: f64, s: f64| CorridorSample::new(x + s, 0.0, 0.0, 2.5, 2.5);
//! let start = State::new(0.0, 0.2, 0.0, 9.0);
//! let data = ProblemData::on_road(start, &road, 10.0, PAPER_HORIZON, PAPER_DT, 1.0);
//! let mut nlp = KinematicTranscription::new(KinematicBicycle::paper(), &data)?;
//! let layout = nlp.layout().clone();
//! assert_eq!(nlp.num_variables(), 6 * 30 + 4);
//!
//! // Diagnostics at the starting point.
//! let w = nlp.initial_guess().to_vec();
//! let terms = nlp.cost_terms(&w)?;
//! assert!(terms.speed > 0.0 && terms.jerk == 0.0);
//! assert!(nlp.max_violation(&w)?.max < 1e-9);
//!
//! // Next MPC step: new numbers, same shape, nothing reallocated; warm start by shifting.
//! let next = ProblemData::on_road(State::new(0.7, 0.2, 0.0, 9.1), &road, 10.0, 30, PAPER_DT, 1.0);
//! assert_eq!(nlp.update(&next)?, Rebuilt::NumbersOnly);
//! let mut shifted = vec![0.0; w.len()];
//! layout.shift_guess(&w, &mut shifted);
//! nlp.set_initial_guess(&shifted)?;
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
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

pub mod ad;
mod data;
mod hooked;
pub mod kkt;
mod layout;
mod problem;
pub mod program;
mod solver;
mod sparsity;
mod transcription;

pub use hooked::{EvalHook, Evaluation, Hooked};
pub use problem::{EvalError, Nlp};
pub use solver::{
    earlier_limit, Multipliers, NlpSolver, Solution, SolveStatus, SolverError, SolverKind,
};
pub use sparsity::{SparsityError, SparsityPattern};

pub use data::{
    CorridorConstraint, CostWeights, DataError, ProblemData, SpeedTerm, StepData, PAPER_DT,
    PAPER_HORIZON,
};
pub use layout::{Layout, RowKind};
pub use transcription::{
    CostTerms, KinematicTranscription, MpcTranscription, Rebuilt, Violation, ViolationAt,
    DIRECTIONAL_EPSILON_MPS,
};
