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

/// The planner of one experiment run: formulation, comfort weight and per-step deadline.
///
/// ```
/// use corridor_experiments::RunSetup;
/// use corridor_planner::{Deadline, Formulation};
/// let setup = RunSetup::reproducible(Formulation::Paper, 10.0);
/// assert_eq!(setup.deadline, Deadline::Off);
/// assert_eq!(setup.settings().weights.steering, 10.0);
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RunSetup {
    /// The formulation and its options.
    pub formulation: corridor_planner::Formulation,
    /// Comfort weight `a` of the paper's cost weighting ([`corridor_mpc::CostWeights::paper`]).
    pub comfort_weight: f64,
    /// How long one planner step may take on the wall clock.
    pub deadline: corridor_planner::Deadline,
}

impl RunSetup {
    /// `formulation` with comfort weight `comfort_weight` and no deadline, so that the
    /// numbers depend on the scenario alone, not on the machine's speed (the setup of
    /// reproduction, comparisons and the vehicle comparison; their reports say so).
    pub fn reproducible(formulation: corridor_planner::Formulation, comfort_weight: f64) -> Self {
        Self {
            formulation,
            comfort_weight,
            deadline: corridor_planner::Deadline::Off,
        }
    }

    /// With a per-step deadline.
    pub fn with_deadline(mut self, deadline: corridor_planner::Deadline) -> Self {
        self.deadline = deadline;
        self
    }

    /// The planner settings: the defaults with this formulation, weighting and deadline.
    pub fn settings(&self) -> corridor_planner::PlannerSettings {
        corridor_planner::PlannerSettings::default()
            .with_comfort_weight(self.comfort_weight)
            .with_formulation(self.formulation)
            .with_deadline(self.deadline)
    }
}
