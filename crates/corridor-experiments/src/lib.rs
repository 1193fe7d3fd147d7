//! The paper's experiments, run on the simulation library `corridor_sim`: every one drives
//! its closed loops through [`corridor_sim::ClosedLoop`] and watches them with its own
//! observer.
//!
//! - [`mod@reproduce`]: the paper's runs, their CSVs, summaries and figures (`corridor reproduce`);
//!   it uses [`figures`] and [`vehicles`].
//! - [`figures`]: the paper's figures from finished runs, picked by [`ScenarioKind`].
//! - [`vehicles`]: the same software on different vehicles, model mismatch, their table and
//!   figure.
//! - `compare` (features `ipopt` and `sqp`, both default): the backends side by side
//!   (`corridor compare`).
//! - [`mod@bench`]: per-step solve times, warm against cold starts, horizon scaling
//!   (`corridor bench`).
//! - [`output_dir`]: the output directories of every command, replaced or added to only
//!   where the command wrote before (the marker files).
//! - [`campaign`]: the robustness campaign over random feasible scenarios
//!   (`corridor campaign`).
#![deny(missing_docs)]
#![forbid(unsafe_code)]

pub mod bench;
pub mod campaign;
#[cfg(all(feature = "ipopt", feature = "sqp"))]
pub mod compare;
pub mod error;
pub mod figures;
pub mod output_dir;
pub mod reproduce;
pub mod scenario_kind;
pub mod vehicles;

pub use error::ReproduceError;
pub use reproduce::{reproduce, reproduce_with_vehicles, ReproducePlan, RunSpec, VehicleOptions};
pub use scenario_kind::ScenarioKind;

/// The planner settings of every experiment: `formulation` with comfort weight `a`, and no
/// deadline, so that the numbers depend on the scenario alone, not on the machine's speed
/// (the reports say so).
pub(crate) fn reproducible_settings(
    formulation: corridor_planner::Formulation,
    comfort_weight: f64,
) -> corridor_planner::PlannerSettings {
    corridor_planner::PlannerSettings::default()
        .with_comfort_weight(comfort_weight)
        .with_formulation(formulation)
        .with_deadline(corridor_planner::Deadline::Off)
}
