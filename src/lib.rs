//! corridor: trajectory planning behind the API of Soroka & Lall, "Designing an API for
//! Autonomous Vehicle Steering Controllers" — a nonlinear MPC planner solved with Ipopt or
//! a pure-Rust SQP backend.
//!
//! This facade re-exports the workspace's crates:
//!
//! - [`api`]: the three callables higher-level software provides, and the data they return.
//! - [`models`]: vehicle models (kinematic bicycle), RK4, vehicle parameters from TOML.
//! - [`nlp`]: the NLP interface every backend implements, and the MPC transcription.
//! - [`planner`]: the trajectory planner of the paper's Listing 1.
//! - [`sim`]: the paper's scenarios, closed-loop simulation, metrics, figures.
//! - [`sqp`]: the pure-Rust SQP backend (full SQP and real-time iteration), `corridor_sqp`.
//! - `ipopt` (cargo feature `ipopt`, default): the Ipopt backend, `corridor_ipopt`.
#![deny(missing_docs)]
#![forbid(unsafe_code)]

pub use corridor_api as api;
#[cfg(feature = "ipopt")]
pub use corridor_ipopt as ipopt;
pub use corridor_models as models;
pub use corridor_nlp as nlp;
pub use corridor_planner as planner;
pub use corridor_sim as sim;
pub use corridor_sqp as sqp;

pub use corridor_planner::{DynamicPlanner, KinematicPlanner};
