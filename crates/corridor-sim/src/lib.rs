//! The paper's scenarios as data, closed-loop simulation, metrics, output and figures.
#![deny(missing_docs)]
#![forbid(unsafe_code)]

pub mod road;
pub mod scenario;

pub use road::{Road, RoadPoint};
pub use scenario::{
    Circle, ConstraintSpec, RoadSpec, Scenario, ScenarioError, SpeedSpec, World,
    MAX_SCENARIO_MAGNITUDE,
};
pub mod metrics;

pub use metrics::{Metrics, StepRecord, TimeStats};
pub mod output;
pub mod plot;

pub use output::{RunRecord, RunSummary};
pub mod closed_loop;
pub mod run;
mod staged;

pub use closed_loop::{ClosedLoop, Observer, Period, Sensor, PLANT_SUBSTEPS};
pub use run::{simulate, simulate_measured, SimError};
pub mod bench;
pub mod campaign;
pub mod compare;
pub mod figures;
pub mod reproduce;
pub mod vehicles;

pub use reproduce::{
    reproduce, reproduce_with_vehicles, ReproduceError, ReproducePlan, RunSpec, VehicleOptions,
};
