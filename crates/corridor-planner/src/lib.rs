//! The trajectory planner of Soroka & Lall's Listing 1: a nonlinear MPC planner behind the
//! paper's three-callable API.
//!
//! ```no_run
//! use corridor_api::{CorridorSample, NoConstraints, State};
//! use corridor_models::KinematicBicycle;
//! use corridor_planner::{KinematicPlanner, PlannerSettings};
//! # fn backend() -> Box<dyn corridor_nlp::NlpSolver + Send> { unimplemented!() }
//!
//! let mut planner = KinematicPlanner::new(
//!     KinematicBicycle::paper(),
//!     PlannerSettings::default(),
//!     backend(), // any NlpSolver, e.g. from corridor_backends::Backend::build
//! )?;
//! let road = |x: f64, _y: f64, s: f64| CorridorSample::new(x + s, 0.0, 0.0, 2.5, 2.5);
//! let speed = |_x: f64, _y: f64, _k: usize| 10.0;
//! let plan = planner.step(&State::new(0.0, 0.5, 0.0, 10.0), &speed, &road, &NoConstraints)?;
//! println!("apply a = {} m/s², delta = {} rad", plan.control.accel, plan.control.steer);
//! # Ok::<(), corridor_planner::PlanError>(())
//! ```
//!
//! In a control loop, [`TrajectoryPlanner::step_into`] writes each period's plan into the same
//! [`Plan`] (start with [`Plan::default`]) and, once warm, allocates nothing with the SQP
//! backends and callables that do not allocate (see its docs for what still may).
//!
//! A model with more states than the API's four (the dynamic bicycle's lateral velocity and
//! yaw rate) is best driven with [`TrajectoryPlanner::step_model`], which takes the full
//! measured model state as the plan's `z_0`; [`TrajectoryPlanner::step`] starts from the API
//! state (the extra states at their straight-driving values). The vehicle's
//! lateral-acceleration and steering-rate limits ([`corridor_models::Limits`]) are
//! constraints of every MPC problem, and the fallback plans respect the steering rate too.
//!
//! # Infeasible situations
//!
//! When no solve is usable (not converged, infeasible, an error) the step still returns a plan
//! that is safe to apply, flagged [`PlanStatus::Fallback`]: the previous plan's remaining
//! controls when they still fit this step's constraints, else braking at the limit while
//! steering towards the corridor's centre line. With
//! [`CarefulOptions::corridor`] = [`CorridorConstraint::Soft`] the corridor rows get an
//! exact L1 penalty, so a car that is outside the corridor (or cannot stay inside) still gets an
//! optimal plan back into it, flagged [`PlanStatus::CorridorSoftened`]
//! (`solved:corridor-softened`) while it leaves the corridor by more than
//! [`CORRIDOR_SOFTENED_FLAG_M`]; a soft plan further out than the car already is, is refused
//! (the fallback brakes instead). [`Diagnostics::corridor_excess_m`] reports the planned
//! excess in metres. The default is [`CorridorConstraint::Hard`]; why, and the penalty:
//! `docs/decisions/0005-hard-corridor-by-default.md`.
//!
//! # Failure policy
//!
//! [`TrajectoryPlanner::step`] either refuses its input or returns a plan that is safe to
//! apply; it never panics on bad input and never returns a NaN control.
//!
//! - **Unusable input is an error** ([`PlanError`]), and the planner stays usable for the next
//!   step: a non-finite state component ([`PlanError::InvalidInput`] with
//!   `ApiError::NonFiniteState`, naming the field and value); a corridor sample that is not
//!   finite, has a negative width or no width; a desired speed that is NaN, infinite, or
//!   negative for a vehicle that does not reverse; a constraint with a non-finite constant,
//!   nested or sized past the limits, or evaluating to NaN/inf at the guessed state — each
//!   naming the horizon step `k`, the value, and for constraints their index; a callable that
//!   panics ([`PlanError::CallablePanicked`], naming the callable, `k` and the message).
//! - **A desired speed the vehicle cannot drive** (finite, above its `speed_max_mps`) is
//!   clamped to the limit — higher-level software does not know the vehicle — and reported in
//!   [`Diagnostics::desired_speed_clamped`] (first step, value, how many steps).
//! - **A solve that does not deliver** (not converged, a backend error, a "success" violating a
//!   constraint by more than [`PlannerSettings::feasibility_tolerance`], the deadline spent) is
//!   not applied: the step returns a flagged fallback ([`PlanStatus::Fallback`]) — the last
//!   optimal plan's remaining controls re-simulated from the measured state, or, when those are
//!   used up, braking as hard as the limits allow while steering towards the corridor centre.
//!   Finite but absurd states (faster than the vehicle may go, far off the road) end here.
//!
//! # Horizon
//!
//! The lookahead is a time: [`PlannerSettings::horizon`] is a [`Horizon`], the paper's
//! `Uniform { steps: 30, dt_s: 0.075 }` (2.25 s; [`PlannerSettings::with_horizon`]) by default,
//! or [`Horizon::Graded`]: control periods first, then stages growing geometrically up to the
//! lookahead ([`GradedHorizon::FIVE_SECONDS`]: 5 s in 30 stages, about the per-step cost of
//! the paper's 30; `docs/measurements/horizon-grid.md`). The first interval is the control
//! period [`PlannerSettings::dt`]. Every per-step time follows the grid: the problem's
//! [`TimeGrid`](corridor_mpc::TimeGrid), the reference speed's steps, the warm start (the
//! previous plan at each step's time plus the control period), the fallbacks' rollouts and
//! [`Plan::times`].
//!
//! # Deadline
//!
//! A step has a wall-clock budget from its call, by default the control period `dt`
//! ([`Deadline::ControlPeriod`]; [`Deadline::Budget`] sets another, [`Deadline::Off`] none,
//! for runs that must not depend on the machine's speed).
//! Every solve gets what is left of it as its time limit
//! ([`NlpSolver::set_time_limit`](corridor_nlp::NlpSolver::set_time_limit)); the multi-start
//! solves share it and are skipped (counted in [`Diagnostics::skipped_starts`]) once it is
//! spent. A step whose budget runs out before a solve converges returns the fallback plan with
//! [`FallbackReason::Solver`]`(SolveStatus::TimeLimit)`; [`Diagnostics::deadline_missed`] says
//! whether the budget ran out or the step took longer than it. The deadline is a budget, not a
//! hard real-time guarantee: the callables, the problem update and the fallback's rollout run
//! whatever is left, Ipopt checks its limit once per iteration (so it overruns by its
//! initialisation and at most one iteration), the SQP backend before every QP and at every
//! interior-point iteration of a QP. Measured overruns: `docs/measurements/reliability.md`.
//!
//! # Threads
//!
//! A planner is `Send`; planners in different threads are independent and give bit-identical
//! plans to the same runs done serially (Ipopt's solves are serialised behind a process-wide
//! lock, the SQP backend has no shared state) — `tests/threads.rs`.
#![cfg_attr(docsrs, feature(doc_cfg))]
#![deny(missing_docs)]
#![forbid(unsafe_code)]

pub mod footprint;
mod horizon;
pub mod longitudinal;
#[cfg(feature = "nalgebra")]
#[cfg_attr(docsrs, doc(cfg(feature = "nalgebra")))]
pub mod nalgebra;
mod plan;
mod planner;
mod settings;
mod settings_error;

pub use corridor_mpc::CorridorConstraint;
pub use footprint::{BodyOutline, Footprint, FOOTPRINT_NAMES};
pub use horizon::{GradedHorizon, Horizon};
pub use longitudinal::ReferenceSpeedSettings;
pub use plan::{
    Diagnostics, FallbackKind, FallbackReason, Plan, PlanError, PlanStatus, SpeedClamp, StartKind,
    UnusableSolve, CORRIDOR_SOFTENED_FLAG_M,
};
pub use planner::TrajectoryPlanner;

/// The planner for the kinematic bicycle ([`corridor_models::KinematicBicycle`], 4 states
/// and 2 controls).
pub type KinematicPlanner = TrajectoryPlanner<corridor_models::KinematicBicycle, 6>;

/// The planner for the dynamic bicycle ([`corridor_models::DynamicBicycle`], 6 states and
/// 2 controls).
pub type DynamicPlanner = TrajectoryPlanner<corridor_models::DynamicBicycle, 8>;
pub use settings::{
    CarefulOptions, Deadline, DrivingMode, Formulation, PlannerSettings, DEFAULT_CORRIDOR_PENALTY,
    FORMULATION_NAMES,
};
pub use settings_error::{AllowedRange, SettingsError};

/// The README's examples, compiled and run as doctests.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeDoctests;
