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
#![cfg_attr(docsrs, feature(doc_cfg))]
#![deny(missing_docs)]
#![forbid(unsafe_code)]

pub mod bench;
pub mod campaign;
pub mod campaign_dir;
#[cfg(all(feature = "ipopt", feature = "sqp"))]
#[cfg_attr(docsrs, doc(cfg(all(feature = "ipopt", feature = "sqp"))))]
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

/// The planner of one experiment run: formulation, comfort weight, per-step deadline and
/// footprint.
///
/// ```
/// use corridor_experiments::RunSetup;
/// use corridor_planner::{Deadline, Footprint, Formulation};
/// let setup = RunSetup::reproducible(Formulation::Paper, 10.0);
/// assert_eq!(setup.deadline, Deadline::Off);
/// assert_eq!(setup.settings().weights.steering, 10.0);
/// // The paper's runs keep its convention: the reference point, obstacles grown for it.
/// assert_eq!(setup.footprint, Footprint::ReferencePoint);
/// let careful = RunSetup::reproducible(Formulation::default(), 1.0);
/// assert_eq!(careful.footprint, Footprint::Body);
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RunSetup {
    /// The formulation and its options.
    pub formulation: corridor_planner::Formulation,
    /// Comfort weight `a` of the paper's cost weighting ([`corridor_mpc::CostWeights::paper`]).
    pub comfort_weight: f64,
    /// How long one planner step may take on the wall clock.
    pub deadline: corridor_planner::Deadline,
    /// What the planner keeps in the corridor and clear of obstacles.
    pub footprint: corridor_planner::Footprint,
    /// The planner's horizon (default: the paper's 30 stages of 0.075 s).
    pub horizon: corridor_planner::Horizon,
}

impl RunSetup {
    /// `formulation` with comfort weight `comfort_weight` and no deadline, so that the
    /// numbers depend on the scenario alone, not on the machine's speed (the setup of
    /// reproduction, comparisons and the vehicle comparison; their reports say so). The
    /// paper's formulation keeps the paper's convention, the reference point with obstacles
    /// grown for it by the scenario ([`corridor_planner::Footprint::ReferencePoint`]), so its
    /// numbers are the paper's; the default formulation keeps the vehicle's body in place.
    pub fn reproducible(formulation: corridor_planner::Formulation, comfort_weight: f64) -> Self {
        let footprint = match formulation {
            corridor_planner::Formulation::Paper => corridor_planner::Footprint::ReferencePoint,
            corridor_planner::Formulation::Careful(_) => corridor_planner::Footprint::Body,
        };
        Self {
            formulation,
            comfort_weight,
            deadline: corridor_planner::Deadline::Off,
            footprint,
            horizon: corridor_planner::Horizon::default(),
        }
    }

    /// With a footprint.
    pub fn with_footprint(mut self, footprint: corridor_planner::Footprint) -> Self {
        self.footprint = footprint;
        self
    }

    /// With a horizon (e.g. [`corridor_planner::Horizon::for_lookahead`]).
    pub fn with_horizon(mut self, horizon: corridor_planner::Horizon) -> Self {
        self.horizon = horizon;
        self
    }

    /// With a per-step deadline.
    pub fn with_deadline(mut self, deadline: corridor_planner::Deadline) -> Self {
        self.deadline = deadline;
        self
    }

    /// The planner settings: the defaults with this formulation, weighting, deadline,
    /// footprint and horizon.
    pub fn settings(&self) -> corridor_planner::PlannerSettings {
        corridor_planner::PlannerSettings::default()
            .with_comfort_weight(self.comfort_weight)
            .with_formulation(self.formulation)
            .with_deadline(self.deadline)
            .with_footprint(self.footprint)
            .with_time_horizon(self.horizon)
    }
}

/// The README's examples, compiled and run as doctests.
#[cfg(all(doctest, any(feature = "ipopt", feature = "sqp")))]
#[doc = include_str!("../README.md")]
struct ReadmeDoctests;
