//! The paper's MPC problem (section V) as a nonlinear program, with exact derivatives.
//!
//! - [`MpcTranscription`]: the problem for any [`corridor_models::VehicleModel`],
//!   transcribed by multiple shooting into a [`corridor_nlp::Nlp`] with exact sparse first
//!   and second derivatives by forward-mode automatic differentiation ([`ad`]). Its data is
//!   a [`ProblemData`] (serializable: one MPC problem can be stored as JSON and solved
//!   without the callables); where each variable and row sits is its [`Layout`]. When the
//!   vehicle's [`corridor_models::Limits`] have a lateral-acceleration or a steering-rate
//!   limit, their rows follow every other row (see [`MpcTranscription`], "Model-owned
//!   constraints").
//! - [`ad`]: the dual numbers; they implement [`corridor_api::ExprScalar`], so the constraint
//!   expressions are evaluated on them by `corridor-api`'s own interpreter
//!   ([`corridor_api::evaluate_postfix_with`]).
//!
//! The interface types a user of the transcription needs ([`Nlp`], [`EvalError`],
//! [`SparsityPattern`]) are re-exported from `corridor-nlp`; the backends depend on that
//! crate alone.
//!
//! # Example
//!
//! ```
//! use corridor_api::{CorridorSample, State};
//! use corridor_models::KinematicBicycle;
//! use corridor_mpc::{KinematicTranscription, Nlp, ProblemData, Rebuilt, PAPER_DT, PAPER_HORIZON};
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
#![deny(missing_docs)]
#![forbid(unsafe_code)]

pub mod ad;
mod data;
mod grid;
mod layout;
mod transcription;

pub use corridor_nlp::{EvalError, Nlp, SparsityPattern};

pub use data::{
    BodyStations, CorridorConstraint, CorridorFootprint, CostWeights, DataError, ProblemData,
    SpeedTerm, StepData, PAPER_DT, PAPER_HORIZON,
};
pub use grid::{locate, resample_guess, GridPoint, StageWeights, TimeGrid};
pub use layout::{CorridorPoint, Layout, RowKind};
pub use transcription::{
    CostTerms, KinematicTranscription, MpcTranscription, Rebuilt, Violation, ViolationAt,
    DIRECTIONAL_EPSILON_MPS,
};

/// The README's examples, compiled and run as doctests.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeDoctests;
