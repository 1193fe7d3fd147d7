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
#![deny(missing_docs)]
#![forbid(unsafe_code)]

mod backend;
mod plan;
mod planner;
mod settings;

pub use backend::{backend_from_name, backend_names, PLANNER_MAX_ITERATIONS};
pub use plan::{
    Diagnostics, FallbackKind, FallbackReason, Plan, PlanError, PlanStatus, SpeedClamp, StartKind,
};
pub use planner::TrajectoryPlanner;
pub use settings::{DrivingMode, Formulation, PlannerSettings};
