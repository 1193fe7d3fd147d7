//! The closed loop: the planner drives a simulated plant through a scenario.

use crate::metrics::{Metrics, StepRecord};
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
/// after each period with `(done, total)`.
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
    simulate_measured(
        world,
        planner,
        plant,
        formulation,
        comfort_weight,
        &mut |_, state| *state,
        progress,
    )
}

/// As [`simulate`], with a measurement in between: in period `i` the planner is given
/// `measure(i, &true_state)` (e.g. the true state plus sensor noise) instead of the plant's
/// state. The plant may have another model of the same type (model mismatch). Everything
/// recorded and every metric is about the *true* plant state ([`StepRecord::state`],
/// lateral error, desired speed at the true position).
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
    let dt = planner.settings().dt;
    let periods = (world.scenario.duration_s / dt).round() as usize;
    let model = plant.model().clone();
    let mut z = model.model_state(&world.initial_state());
    let mut steps = Vec::with_capacity(periods);
    let speed = world.desired_speed();
    for i in 0..periods {
        let t = i as f64 * dt;
        let state = model.api_state(&z);
        let measured = measure(i, &state);
        let constraints = world.constraint_generator(t, dt);
        let plan = planner
            .step(&measured, &speed, &world.road, &constraints)
            .map_err(|source| SimError::Plan { t, source })?;
        steps.push(StepRecord::of_plan(world, t, state, &plan));
        z = plant.step(&z, &plan.control, dt);
        progress(i + 1, periods);
    }
    let final_state = model.api_state(&z);
    let metrics = Metrics::compute(world, dt, &steps, &final_state);
    Ok(RunRecord {
        scenario: world.scenario.name.clone(),
        formulation: formulation.to_string(),
        comfort_weight,
        backend: planner.backend_name().to_string(),
        dt,
        steps,
        final_state,
        metrics,
    })
}
