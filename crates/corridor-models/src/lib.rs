//! Vehicle models for corridor — the hardware-specific side of the planner.
//!
//! - [`Scalar`]: the number type models are written over (`f64`, or a dual number that
//!   carries exact derivatives).
//! - [`VehicleModel`]: state dimension, continuous dynamics written **once**, generic over
//!   the scalar type, bounds and limits, mapping to and from the API's
//!   [`corridor_api::State`], and the model's own lateral acceleration
//!   ([`VehicleModel::lateral_accel`], also generic).
//! - [`Limits`]: speed, acceleration and steering bounds, and the limits the planner enforces
//!   as model-owned constraints: lateral acceleration (m/s²) and steering rate (rad/s).
//! - [`KinematicBicycle`]: the paper's model (eq. 1–2), with the paper's car as a preset.
//! - [`DynamicBicycle`]: the dynamic bicycle with linear tyres (state
//!   `[x, y, psi, v_x, v_y, r]`), blended smoothly to the kinematic bicycle below
//!   ≈ 6 m/s; presets for a mid-size sedan (dry, wet) and a heavy truck ([`PRESETS`]).
//! - [`rk4_step`]: the discretisation the planner uses (one RK4 step per `dt`);
//!   [`Plant`]: RK4 with substeps, for simulation.
//! - [`VehicleConfig`]: vehicle parameters from TOML, validated, with typed errors naming
//!   the key.
//!
//! # Conventions
//!
//! State `z = [x, y, psi, v]` (m, m, rad, m/s) for the kinematic bicycle; every model's
//! state maps to that API state. Control `u = [a, delta_f]` (m/s², rad) for every model.
//! Angles in radians, counter-clockwise positive; time in seconds.
//!
//! # Example
//!
//! ```
//! use corridor_models::{rk4_step, KinematicBicycle, VehicleConfig, VehicleModel};
//!
//! let car = KinematicBicycle::from_config(&VehicleConfig::paper_car()?)?;
//! assert_eq!(car, KinematicBicycle::paper());
//! // Driving straight at 10 m/s for 0.075 s moves the car 0.75 m along x.
//! let z1 = rk4_step(&car, &[0.0, 0.0, 0.0, 10.0], &[0.0, 0.0], 0.075);
//! assert!((z1[0] - 0.75).abs() < 1e-12);
//! # Ok::<(), corridor_models::ConfigError>(())
//! ```
#![deny(missing_docs)]
#![forbid(unsafe_code)]

mod body;
mod config;
mod dynamic;
mod integrate;
mod kinematic;
mod model;
mod scalar;

pub use body::{Body, BodyCircle, MAX_BODY_DIMENSION_M};
pub use config::{
    validate_limits, ConfigError, DynamicParams, Geometry, ModelKind, RoadCondition, VehicleConfig,
    FRICTION_UTILISATION, GRAVITY_MPS2, PAPER_CAR_TOML, PRESETS, SEDAN_TOML, SEDAN_WET_TOML,
    TRUCK_TOML,
};
pub use dynamic::{
    DynamicBicycle, BLEND_SPEED_MPS, BLEND_WIDTH_MPS, RELAXATION_TIME_S, SLIP_SPEED_FLOOR_MPS,
};
pub use integrate::{rk4_step, Plant};
pub use kinematic::KinematicBicycle;
pub use model::{Limits, VehicleModel, NU};
pub use scalar::Scalar;

/// The README's examples, compiled and run as doctests.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeDoctests;
