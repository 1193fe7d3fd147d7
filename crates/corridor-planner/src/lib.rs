//! The trajectory planner of Soroka & Lall's Listing 1: a nonlinear MPC planner behind the
//! paper's three-callable API.
//!
//! ```no_run
//! use corridor_api::{CorridorSample, NoConstraints, State};
//! use corridor_models::KinematicBicycle;
//! use corridor_planner::{PlannerSettings, TrajectoryPlanner};
//! # fn backend() -> Box<dyn corridor_nlp::NlpSolver + Send> { unimplemented!() }
//!
//! let mut planner = TrajectoryPlanner::<KinematicBicycle>::new(
//!     KinematicBicycle::paper(),
//!     PlannerSettings::default(),
//!     backend(), // e.g. corridor_planner::backend_from_name("ipopt")
//! )?;
//! let road = |x: f64, _y: f64, s: f64| CorridorSample::new(x + s, 0.0, 0.0, 2.5, 2.5);
//! let speed = |_x: f64, _y: f64, _k: usize| 10.0;
//! let plan = planner.step(&State::new(0.0, 0.5, 0.0, 10.0), &speed, &road, &NoConstraints)?;
//! println!("apply a = {} m/s², delta = {} rad", plan.control.accel, plan.control.steer);
//! # Ok::<(), corridor_planner::PlanError>(())
//! ```
//!
//! A model with more states than the API's four (the dynamic bicycle's lateral velocity and
//! yaw rate) is best driven with [`TrajectoryPlanner::step_model`], which takes the full
//! measured model state as the plan's `z_0`; [`TrajectoryPlanner::step`] starts from the API
//! state (the extra states at their straight-driving values). The vehicle's
//! lateral-acceleration and steering-rate limits ([`corridor_models::Limits`]) are
//! constraints of every MPC problem, and the fallback plans respect the steering rate too.
//! # Infeasible situations
//!
//! When no solve is usable (not converged, infeasible, an error) the step still returns a plan
//! that is safe to apply, flagged [`PlanStatus::Fallback`]: the previous plan's remaining
//! controls when they still fit this step's constraints, else braking at the limit while
//! steering towards the corridor's centre line. With
//! [`PlannerSettings::corridor`] = [`CorridorConstraint::Soft`] the corridor rows get an
//! exact L1 penalty, so a car that is outside the corridor (or cannot stay inside) still gets an
//! optimal plan back into it, flagged [`PlanStatus::CorridorSoftened`]
//! (`solved:corridor-softened`) while it leaves the corridor by more than
//! [`CORRIDOR_SOFTENED_FLAG_M`]; a soft plan further out than the car already is, is refused
//! (the fallback brakes instead). [`Diagnostics::corridor_excess_m`] reports the planned
//! excess in metres. The default is [`CorridorConstraint::Hard`]; see `docs/architecture.md`,
//! "Soft corridor", for the measurements behind the choice and the penalty.
#![deny(missing_docs)]
#![forbid(unsafe_code)]

mod backend;
mod plan;
mod planner;
mod settings;

pub use backend::{backend_from_name, backend_names, PLANNER_MAX_ITERATIONS};
pub use corridor_nlp::CorridorConstraint;
pub use plan::{
    Diagnostics, FallbackKind, FallbackReason, Plan, PlanError, PlanStatus, StartKind,
    CORRIDOR_SOFTENED_FLAG_M,
};
pub use planner::TrajectoryPlanner;
pub use settings::{DrivingMode, Formulation, PlannerSettings, DEFAULT_CORRIDOR_PENALTY};
