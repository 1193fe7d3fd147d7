//! corridor: trajectory planning behind the API of Soroka & Lall, "Designing an API for
//! Autonomous Vehicle Steering Controllers" — a nonlinear MPC planner solved with Ipopt or
//! a pure-Rust SQP backend.
//!
//! This facade re-exports the workspace's crates:
//!
//! - [`api`]: the three callables higher-level software provides, and the data they return.
//! - [`backends`]: the planner's backends as a typed choice, [`backends::Backend`]
//!   (`ipopt`, `ipopt-mumps`, `ipopt-ldl` with the cargo feature `ipopt`; `sqp`, `sqp-rti`
//!   with `sqp`; both default); [`WithBackend`] builds a planner from one in one call.
//! - [`models`]: vehicle models (kinematic bicycle), RK4, vehicle parameters from TOML.
//! - [`nlp`]: the NLP interface every backend implements (`Nlp`, `NlpSolver`, `Solution`).
//! - [`mpc`]: the paper's MPC problem transcribed into an `Nlp` with exact derivatives.
//! - [`planner`]: the trajectory planner of the paper's Listing 1.
//! - [`sim`]: the paper's scenarios, roads, the closed loop, metrics, output; charts with
//!   the cargo feature `plots` (default).
//! - `experiments` (cargo feature `plots`, default): reproduce, figures, vehicle and backend
//!   comparisons, benchmark, campaign, `corridor_experiments`.
//! - [`sqp`]: the pure-Rust SQP backend (full SQP and real-time iteration), `corridor_sqp`.
//! - `ipopt` (cargo feature `ipopt`, default): the Ipopt backend, `corridor_ipopt`.
#![cfg_attr(docsrs, feature(doc_cfg))]
#![deny(missing_docs)]
#![forbid(unsafe_code)]

mod with_backend;

pub use corridor_api as api;
pub use corridor_backends as backends;
/// The paper's experiments (`corridor_experiments`). Available with feature `plots`.
#[cfg(feature = "plots")]
#[cfg_attr(docsrs, doc(cfg(feature = "plots")))]
pub use corridor_experiments as experiments;
/// The Ipopt backend (`corridor_ipopt`). Available with feature `ipopt`.
#[cfg(feature = "ipopt")]
#[cfg_attr(docsrs, doc(cfg(feature = "ipopt")))]
pub use corridor_ipopt as ipopt;
pub use corridor_models as models;
pub use corridor_mpc as mpc;
pub use corridor_nlp as nlp;
pub use corridor_planner as planner;
pub use corridor_sim as sim;
pub use corridor_sqp as sqp;

pub use corridor_planner::{DynamicPlanner, KinematicPlanner};
pub use with_backend::{SetupError, WithBackend};

/// The README's examples, compiled and run as doctests.
#[cfg(all(doctest, feature = "ipopt"))]
#[doc = include_str!("../README.md")]
struct ReadmeDoctests;
