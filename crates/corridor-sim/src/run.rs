//! Closed-loop runs of a scenario with the plant's model for the planner, and why one failed.

use crate::closed_loop::{ClosedLoop, Sensor};
use crate::output::RunRecord;
use crate::scenario::{ScenarioError, World};
use corridor_api::State;
use corridor_models::{Plant, VehicleModel};
use corridor_planner::{PlanError, TrajectoryPlanner};
use thiserror::Error;

/// A closed-loop run could not be completed.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum SimError {
    /// The scenario is unusable.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// The planner refused its input at time `t`.
    #[error("planner failed at t = {t:.3} s: {source}")]
    Plan {
        /// Simulation time, s.
        t: f64,
        /// What the planner said.
        #[source]
        source: PlanError,
    },
    /// The plant model or its settings are invalid.
    #[error("invalid plant: {0}")]
    Plant(String),
}

/// Runs `planner` in closed loop with `plant` through `world` for its duration, one control
/// period (`planner.settings().dt`) at a time, and records every period. `progress` is called
/// after each period with `(done, total)`. The run is recorded as `formulation` with
/// `comfort_weight`. (The [`ClosedLoop`] driver with the exact sensor and no observer.)
///
/// # Errors
/// [`SimError`] when the planner refuses its input (a fallback plan is not an error: it is
/// recorded and applied).
pub fn simulate<M: VehicleModel, const NS: usize>(
    world: &World,
    planner: &mut TrajectoryPlanner<M, NS>,
    plant: &Plant<M>,
    formulation: &str,
    comfort_weight: f64,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<RunRecord, SimError> {
    ClosedLoop::new(world, planner, plant)
        .recorded_as(formulation, comfort_weight)
        .run(&mut (), progress)
}

/// As [`simulate`], with a measurement in between: in period `i` the planner is given
/// `measure(i, &true_state)` (e.g. the true state plus sensor noise) instead of the plant's
/// state ([`Sensor::Measured`]). The plant may have another model of the same type (model
/// mismatch). Everything recorded and every metric is about the *true* plant state
/// ([`crate::StepRecord::state`], lateral error, desired speed at the true position).
///
/// # Errors
/// As [`simulate`].
pub fn simulate_measured<M: VehicleModel, const NS: usize>(
    world: &World,
    planner: &mut TrajectoryPlanner<M, NS>,
    plant: &Plant<M>,
    formulation: &str,
    comfort_weight: f64,
    measure: &mut dyn FnMut(usize, &State) -> State,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<RunRecord, SimError> {
    ClosedLoop::new(world, planner, plant)
        .with_sensor(Sensor::Measured(measure))
        .recorded_as(formulation, comfort_weight)
        .run(&mut (), progress)
}
