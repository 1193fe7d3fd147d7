//! The paper's scenarios as data, roads, the closed loop of planner and plant
//! ([`ClosedLoop`]), metrics, CSV/JSON output and (cargo feature `plots`, default) charts.
//!
//! The experiments built on it (reproduce, figures, vehicle and backend comparisons,
//! benchmark, campaign) are the `corridor-experiments` crate.
#![cfg_attr(docsrs, feature(doc_cfg))]
#![deny(missing_docs)]
#![forbid(unsafe_code)]

pub mod road;
pub mod scenario;

pub use road::{Road, RoadPoint};
pub use scenario::{
    Circle, ConstraintSpec, ObstacleSizes, RoadSpec, Scenario, ScenarioError, SpeedSpec, World,
    MAX_SCENARIO_MAGNITUDE,
};
pub mod metrics;

pub use metrics::{Metrics, StepRecord, TimeStats};
pub mod output;
#[cfg(feature = "plots")]
#[cfg_attr(docsrs, doc(cfg(feature = "plots")))]
pub mod plot;

pub use output::{RunRecord, RunSummary};
pub mod closed_loop;
pub mod run;

pub use closed_loop::{ClosedLoop, Observer, Period, Sensor, PLANT_SUBSTEPS};
pub use run::{simulate, simulate_measured, SimError};

/// The README's examples, compiled and run as doctests.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeDoctests;
