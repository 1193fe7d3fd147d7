//! The interface between higher-level, hardware-independent driving software and the
//! trajectory planner, as specified by Soroka & Lall, "Designing an API for Autonomous
//! Vehicle Steering Controllers" (section IV).
//!
//! Higher-level software hands the planner three callables:
//!
//! | paper | trait | returns |
//! |---|---|---|
//! | `desired_speed(x, y, k)` | [`DesiredSpeed`] | `v_des,k` in m/s |
//! | `driveable_corridor(x, y, s)` | [`DriveableCorridor`] | a [`CorridorSample`] `(x_c, y_c, psi_c, d_l, d_r)` |
//! | `constraint_generator(z, k)` | [`ConstraintGenerator`] | inequalities `g(z_k) <= 0` as [`Constraint`]s |
//!
//! The planner alone knows the vehicle (its model and limits); nothing in this crate does.
//! Constraints are *data* (an [`Expr`] over the state variables), so the planner can
//! differentiate them exactly — a user never writes a derivative.
//!
//! # Conventions
//!
//! - Positions in metres in a fixed world frame (`x` east, `y` north, say), angles in
//!   **radians**, counter-clockwise positive from the `x` axis, speeds in m/s.
//! - The state order is `z = [x, y, psi, v]` everywhere in this project (the paper's eq. 1
//!   lists `[x, y, v, psi]`; we keep the order of [`State`]'s fields). See [`StateVar`].
//! - Horizon steps are `k = 1..=N`: step `k` is the state `k * dt` seconds after "now".
//! - A corridor's `left` and `right` are distances (m) from the centre point to the left
//!   and right boundaries, measured along the normal to the centre heading; left is the
//!   side reached by turning counter-clockwise from the heading.
//!
//! # Example
//!
//! Closures are the three callables directly:
//!
//! ```
//! use corridor_api::{Constraint, CorridorSample, DesiredSpeed, DriveableCorridor,
//!                    ConstraintGenerator, State};
//!
//! // A straight road along +x, 5 m wide, centred on y = 0.
//! let corridor = |x: f64, _y: f64, s: f64| CorridorSample::new(x + s, 0.0, 0.0, 2.5, 2.5);
//! let desired_speed = |_x: f64, _y: f64, _k: usize| 10.0;
//! // Stay behind a stop line at x = 40 m.
//! let constraints = |_z: &State, _k: usize| vec![Constraint::stop_line(40.0, 0.0, 0.0)];
//!
//! let here = State::new(0.0, 0.0, 0.0, 10.0);
//! assert_eq!(desired_speed.desired_speed(here.x, here.y, 1), 10.0);
//! let c = corridor.driveable_corridor(here.x, here.y, 0.75);
//! assert!(c.validate(1).is_ok());
//! let g = constraints.constraint_generator(&here, 1);
//! assert!(g[0].evaluate(&here) <= 0.0); // satisfied: 40 m before the line
//! ```
#![cfg_attr(docsrs, feature(doc_cfg))]
#![deny(missing_docs)]
#![forbid(unsafe_code)]

mod callables;
mod constraint;
mod error;
mod expr;
#[cfg(feature = "nalgebra")]
#[cfg_attr(docsrs, doc(cfg(feature = "nalgebra")))]
pub mod nalgebra;
mod panic;
mod scalar;
mod types;

pub use callables::{ConstraintGenerator, DesiredSpeed, DriveableCorridor, NoConstraints};
pub use constraint::{Constraint, ConstraintKind};
pub use error::{ApiError, ExprError};
pub use expr::{
    evaluate_postfix, evaluate_postfix_with, postfix_stack_depth, BinaryOp, Expr, PostfixOp,
    StateVar, UnaryOp, MAX_EXPR_DEPTH, MAX_EXPR_NODES,
};
pub use panic::panic_message;
pub use scalar::ExprScalar;
pub use types::{wrap_angle, Circle, Control, CorridorSample, HalfPlane, State};

/// The README's examples, compiled and run as doctests.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeDoctests;
