//! The one closed-loop driver: the planner drives a simulated plant through a world, one
//! control period at a time.
//!
//! Every experiment runs its loop through [`ClosedLoop`]. What differs between them is not
//! the loop but what they give the planner ([`Sensor`]) and what they watch
//! ([`Observer`]): per-step timing, the stored MPC problems of some steps, the plant's
//! lateral acceleration between control instants, contacts with obstacles. The driver
//! always records the run ([`RunRecord`]) about the *true* plant state.

use crate::metrics::{Metrics, StepRecord};
use crate::output::RunRecord;
use crate::run::SimError;
use crate::scenario::{ObstacleSizes, ScenarioSpeed, World};
use corridor_api::{Control, State};
use corridor_models::{Plant, VehicleModel};
use corridor_planner::{Plan, TrajectoryPlanner};

/// RK4 substeps per control period of the simulated plant in the paper's experiments (the
/// plant is integrated more finely than the planner's one-step RK4).
pub const PLANT_SUBSTEPS: usize = 10;

/// Maps the plant's full state to the planner's model state, when the planner's model is the
/// plant's (the role of a state estimator that measures lateral velocity and yaw rate too).
pub type FullState<'a, P, M> =
    &'a dyn Fn(&<P as VehicleModel>::Vector<f64>) -> <M as VehicleModel>::Vector<f64>;

/// What the planner is given each period, from the plant's true state.
pub enum Sensor<'a, P: VehicleModel, M: VehicleModel> {
    /// The plant's API state `[x, y, psi, v]` as it is ([`TrajectoryPlanner::step`]).
    Exact,
    /// `measure(i, &true_state)` in period `i` (e.g. the true state plus sensor noise;
    /// [`TrajectoryPlanner::step`]).
    Measured(&'a mut dyn FnMut(usize, &State) -> State),
    /// The plant's full model state mapped to the planner's model state, for a planner whose
    /// model is the plant's (the role of a state estimator that measures lateral velocity and
    /// yaw rate too; [`TrajectoryPlanner::step_model`]).
    FullState(FullState<'a, P, M>),
}

/// One finished control period, as an [`Observer`] sees it.
#[derive(Clone, Copy, Debug)]
pub struct Period<'a> {
    /// Period index, from 0.
    pub index: usize,
    /// Periods in the whole run.
    pub periods: usize,
    /// Simulation time at the start of the period, s.
    pub t: f64,
    /// Control period, s.
    pub dt: f64,
    /// The plant's true state at `t`.
    pub state: &'a State,
    /// The plan whose control was applied (its diagnostics carry status, iterations and
    /// the step's and solve's wall-clock times).
    pub plan: &'a Plan,
    /// The plant's true state at the end of the period.
    pub next_state: &'a State,
}

/// Watches a closed loop run by [`ClosedLoop::run`]; every method does nothing by default.
/// `M`, `NS`: the planner's model and its state size; `P`: the plant's model.
pub trait Observer<M: VehicleModel, const NS: usize, P: VehicleModel> {
    /// Before the planner step of period `index` (e.g. to cold-start it).
    fn before_step(&mut self, _index: usize, _planner: &mut TrajectoryPlanner<M, NS>) {}

    /// Before each RK4 substep of the plant, at its state `z` under the saturated control
    /// `u` (what the actuators apply).
    fn substep(&mut self, _plant: &P, _z: &P::Vector<f64>, _u: &Control) {}

    /// After the period, with the planner as the step left it (e.g. its stored problem).
    fn period(&mut self, _period: &Period<'_>, _planner: &TrajectoryPlanner<M, NS>) {}
}

/// The observer that watches nothing.
impl<M: VehicleModel, const NS: usize, P: VehicleModel> Observer<M, NS, P> for () {}

/// A closed loop of a planner (model `M`) and a plant (model `P`, possibly another one, which
/// meet through the API state or through [`Sensor::FullState`]) through a world.
///
/// Defaults: the plant's exact API state for the planner, as many periods as the world's
/// duration holds (`round(duration / dt)`, `dt` the planner's control period), and the run
/// recorded with the planner's formulation name and comfort weight 1.
pub struct ClosedLoop<'a, M: VehicleModel, const NS: usize, P: VehicleModel> {
    world: &'a World,
    planner: &'a mut TrajectoryPlanner<M, NS>,
    plant: &'a Plant<P>,
    sensor: Sensor<'a, P, M>,
    periods: Option<usize>,
    formulation: Option<String>,
    comfort_weight: f64,
}

impl<'a, M: VehicleModel, const NS: usize, P: VehicleModel> ClosedLoop<'a, M, NS, P> {
    /// `planner` driving `plant` through `world`, with the defaults above.
    pub fn new(
        world: &'a World,
        planner: &'a mut TrajectoryPlanner<M, NS>,
        plant: &'a Plant<P>,
    ) -> Self {
        Self {
            world,
            planner,
            plant,
            sensor: Sensor::Exact,
            periods: None,
            formulation: None,
            comfort_weight: 1.0,
        }
    }

    /// What the planner is given each period.
    pub fn with_sensor(mut self, sensor: Sensor<'a, P, M>) -> Self {
        self.sensor = sensor;
        self
    }

    /// Runs `periods` control periods instead of the world's duration.
    pub fn with_periods(mut self, periods: usize) -> Self {
        self.periods = Some(periods);
        self
    }

    /// Records the run as `formulation` with comfort weight `comfort_weight` (labels only:
    /// the planner's settings decide what it solves).
    pub fn recorded_as(mut self, formulation: &str, comfort_weight: f64) -> Self {
        self.formulation = Some(formulation.to_string());
        self.comfort_weight = comfort_weight;
        self
    }

    /// Runs the loop: each period the planner steps on the sensed state, the period is
    /// recorded, the plant is integrated over the period with the plan's control (saturated
    /// at its limits), and `observer` and then `progress(done, total)` are told.
    ///
    /// # Errors
    /// [`SimError::Plan`] when the planner refuses its input (a fallback plan is not an
    /// error: it is recorded and applied); [`SimError::Plant`] for a plant that cannot be
    /// substepped.
    pub fn run(
        mut self,
        observer: &mut dyn Observer<M, NS, P>,
        progress: &mut dyn FnMut(usize, usize),
    ) -> Result<RunRecord, SimError> {
        let world = self.world;
        let dt = self.planner.settings().dt();
        // The horizon's step times on a non-uniform grid (the constraint generator's times).
        let horizon = self.planner.settings().horizon;
        let grid = horizon.grid();
        let times = (!grid.is_uniform()).then(|| {
            let mut times = Vec::new();
            grid.fill_times(horizon.steps(), &mut times);
            times
        });
        let periods = self
            .periods
            .unwrap_or_else(|| (world.scenario.duration_s / dt).round() as usize);
        let model = self.plant.model().clone();
        let substep = Plant::new(model.clone(), 1).map_err(|e| SimError::Plant(e.to_string()))?;
        let h = dt / self.plant.substeps() as f64;
        let mut z = model.model_state(&world.initial_state());
        let mut steps = Vec::with_capacity(periods);
        let speed = world.desired_speed();
        for index in 0..periods {
            let t = index as f64 * dt;
            let state = model.api_state(&z);
            observer.before_step(index, self.planner);
            let plan = self.plan(index, t, times.as_deref(), &speed, &state, &z)?;
            steps.push(StepRecord::of_plan(world, t, state, &plan));
            // The plant substep by substep, as `Plant::step` integrates (the same arithmetic),
            // so that observers see it between control instants.
            let u = model.limits().clamp_control(&plan.control);
            for _ in 0..self.plant.substeps() {
                observer.substep(&model, &z, &u);
                z = substep.step(&z, &u, h);
            }
            let next_state = model.api_state(&z);
            let period = Period {
                index,
                periods,
                t,
                dt,
                state: &state,
                plan: &plan,
                next_state: &next_state,
            };
            observer.period(&period, self.planner);
            progress(index + 1, periods);
        }
        let final_state = model.api_state(&z);
        let body = self.planner.outline().map(|o| *o.body());
        let metrics = Metrics::compute_for(world, dt, &steps, &final_state, body.as_ref());
        let footprint = match body {
            Some(_) => corridor_planner::Footprint::Body,
            None => corridor_planner::Footprint::ReferencePoint,
        };
        let formulation = match self.formulation {
            Some(f) => f,
            None => self.planner.settings().formulation.name().to_string(),
        };
        Ok(RunRecord {
            scenario: world.scenario.name.clone(),
            formulation,
            comfort_weight: self.comfort_weight,
            backend: self.planner.backend_name().to_string(),
            dt,
            deadline_ms: (self.planner.settings().step_budget()).map(|d| d.as_secs_f64() * 1e3),
            footprint: footprint.name().to_string(),
            lookahead_s: self.planner.settings().horizon.lookahead_s(),
            steps,
            final_state,
            metrics,
        })
    }

    /// The planner's step of period `index` at time `t` on what the sensor makes of the plant's true API
    /// `state` and model state `z`; `times`: the horizon's step times on a non-uniform grid.
    fn plan(
        &mut self,
        index: usize,
        t: f64,
        times: Option<&[f64]>,
        speed: &ScenarioSpeed<'_>,
        state: &State,
        z: &P::Vector<f64>,
    ) -> Result<Plan, SimError> {
        let world = self.world;
        // The scenario sizes obstacles as the planner expects: their own size for one that
        // keeps its body clear, grown for one that keeps only its reference point clear.
        let sizes = ObstacleSizes::for_outline(self.planner.outline().is_some());
        let constraints = match times {
            Some(times) => world.constraint_generator_on_grid(t, times),
            None => world.constraint_generator(t, self.planner.settings().dt()),
        }
        .sized(sizes);
        match &mut self.sensor {
            Sensor::Exact => self.planner.step(state, speed, &world.road, &constraints),
            Sensor::Measured(measure) => {
                let measured = measure(index, state);
                self.planner
                    .step(&measured, speed, &world.road, &constraints)
            }
            Sensor::FullState(full) => {
                self.planner
                    .step_model(&full(z), speed, &world.road, &constraints)
            }
        }
        .map_err(|source| SimError::Plan { t, source })
    }
}
