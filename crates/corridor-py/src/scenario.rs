//! Scenario files from Python: their road and desired speed as callables, the metrics of a
//! closed loop run in Python, and whole runs as `corridor run` makes them.

use crate::errors::{invalid, PlanningError};
use crate::options::{backend_of, deadline_of, formulation_of, vehicle_config, DeadlineArg};
use crate::plan::PyPlan;
use corridor_api::{Control, DesiredSpeed, DriveableCorridor, State};
use corridor_experiments::RunSetup;
use corridor_sim::output::RunRecord;
use corridor_sim::{Metrics, Scenario, StepRecord, World};
use numpy::ndarray::{Array1, Array2};
use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::Path;

/// The control period of the scenarios' planner, s (`PlannerSettings::default().dt()`).
fn planner_dt() -> f64 {
    corridor_planner::PlannerSettings::default().dt()
}

fn load_world(path: &str) -> PyResult<World> {
    let scenario = Scenario::from_file(Path::new(path)).map_err(|e| invalid(e.to_string()))?;
    scenario.world().map_err(|e| invalid(e.to_string()))
}

/// A scenario file (`examples/scenarios/*.toml`) as `corridor run` reads it: its road and
/// desired speed as ready-made callables, its initial state and duration, and the metrics
/// of a closed loop driven through it.
#[pyclass(module = "corridor", name = "Scenario", frozen)]
pub struct PyScenario {
    world: World,
}

#[pymethods]
impl PyScenario {
    /// Reads and checks the scenario file at `path`.
    #[new]
    fn new(path: &str) -> PyResult<Self> {
        Ok(Self {
            world: load_world(path)?,
        })
    }

    /// The scenario's name.
    #[getter]
    fn name(&self) -> &str {
        &self.world.scenario.name
    }

    /// How long the scenario runs, s.
    #[getter]
    fn duration_s(&self) -> f64 {
        self.world.scenario.duration_s
    }

    /// Control periods `corridor run` drives it for: `round(duration_s / dt)`.
    #[getter]
    fn periods(&self) -> usize {
        (self.world.scenario.duration_s / planner_dt()).round() as usize
    }

    /// The initial state `(x, y, psi, v)`.
    #[getter]
    fn initial_state(&self) -> (f64, f64, f64, f64) {
        let s = self.world.initial_state();
        (s.x, s.y, s.psi, s.v)
    }

    /// The scenario's `desired_speed(x, y, k)`, m/s.
    fn desired_speed(&self, x: f64, y: f64, k: usize) -> f64 {
        self.world.desired_speed().desired_speed(x, y, k)
    }

    /// The scenario's road as `driveable_corridor(x, y, s) -> (x_c, y_c, psi_c, d_l, d_r)`.
    fn driveable_corridor(&self, x: f64, y: f64, s: f64) -> (f64, f64, f64, f64, f64) {
        let c = self.world.road.driveable_corridor(x, y, s);
        (c.center_x, c.center_y, c.heading, c.left, c.right)
    }

    /// The metrics of a closed loop through this scenario, as `corridor run` computes them
    /// (the keys of its `summary.json`): `states` holds the state at the start of every
    /// period and, last, the final state (`len(plans) + 1` rows of `(x, y, psi, v)`);
    /// `plans[i]` is the plan whose control was applied in period `i`; `dt` the period, s.
    #[pyo3(signature = (states, plans, dt = None))]
    fn metrics<'py>(
        &self,
        py: Python<'py>,
        states: Vec<[f64; 4]>,
        plans: Vec<PyRef<'py, PyPlan>>,
        dt: Option<f64>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let dt = dt.unwrap_or_else(planner_dt);
        if states.len() != plans.len() + 1 {
            return Err(invalid(format!(
                "`states` needs one row per plan and the final state ({} rows), got {}",
                plans.len() + 1,
                states.len()
            )));
        }
        let steps: Vec<StepRecord> = plans
            .iter()
            .zip(&states)
            .enumerate()
            .map(|(i, (plan, z))| self.record(i as f64 * dt, State::from_array(*z), plan))
            .collect();
        let final_state = State::from_array(states[states.len() - 1]);
        let metrics = Metrics::compute(&self.world, dt, &steps, &final_state);
        to_python(py, &metrics)
    }

    fn __repr__(&self) -> String {
        format!("corridor.Scenario({:?})", self.world.scenario.name)
    }
}

impl PyScenario {
    /// The record of the period starting at `t` (as `StepRecord::of_plan`).
    fn record(&self, t: f64, state: State, plan: &PyPlan) -> StepRecord {
        let d = &plan.diagnostics;
        let (accel, steer) = plan.control_pair();
        StepRecord {
            t,
            state,
            control: Control::new(accel, steer),
            desired_speed: self
                .world
                .desired_speed()
                .desired_speed(state.x, state.y, 0),
            lateral_error_m: self.world.road.project(state.x, state.y).lateral,
            solve_time_ms: d.step_time.as_secs_f64() * 1e3,
            iterations: d.iterations,
            status: d.status.label(),
            fallback: d.status.is_fallback(),
            deadline_missed: d.deadline_missed,
        }
    }
}

/// A serde value as the Python object `json.loads` makes of it.
fn to_python<'py, T: serde::Serialize>(py: Python<'py>, value: &T) -> PyResult<Bound<'py, PyAny>> {
    let text = serde_json::to_string(value)
        .map_err(|e| PlanningError::new_err(format!("cannot encode: {e}")))?;
    py.import("json")?.call_method1("loads", (text,))
}

/// Runs the scenario file `path` in closed loop as `corridor run` does (same planner, plant
/// and metrics) and returns a dict: `metrics` (the keys of `summary.json`), `time` (`P + 1`
/// instants, s), `states` (`(P + 1) x 4`: the state at each instant, the last the final one),
/// `controls` (`P x 2`, applied in each period), `status` (the `P` plan status labels),
/// `scenario`, `formulation`, `comfort_weight`, `backend`, `dt`, `deadline_ms`, `footprint`
/// (`body` or `reference-point`: what the planner kept in place and the metrics measure),
/// `lookahead_s` (how far ahead the planner looked, s).
///
/// `vehicle=None` is the paper's car (as `corridor run` without `--vehicle`). The GIL is
/// released while it runs.
#[pyfunction]
#[pyo3(signature = (path, backend = None, formulation = "default", vehicle = None, comfort_weight = 1.0, deadline = DeadlineArg::ControlPeriod))]
pub(crate) fn run_scenario<'py>(
    py: Python<'py>,
    path: &str,
    backend: Option<&str>,
    formulation: &str,
    vehicle: Option<&str>,
    comfort_weight: f64,
    deadline: DeadlineArg,
) -> PyResult<Bound<'py, PyDict>> {
    if !(comfort_weight.is_finite() && comfort_weight >= 0.0) {
        return Err(invalid(format!(
            "`comfort_weight` must be finite and non-negative, got {comfort_weight}"
        )));
    }
    let setup = RunSetup::reproducible(formulation_of(formulation)?, comfort_weight)
        .with_deadline(deadline_of(deadline)?);
    let backend = backend_of(backend)?;
    let vehicle = vehicle.map(vehicle_config).transpose()?;
    let world = load_world(path)?;
    let record = py.detach(|| {
        let mut progress = |_: usize, _: usize| {};
        match &vehicle {
            None => corridor_experiments::reproduce::run_scenario(
                &world,
                &setup,
                backend,
                &mut progress,
            ),
            Some(v) => corridor_experiments::vehicles::run_vehicle(
                &world,
                v,
                &setup,
                backend,
                &mut progress,
            )
            .map(|r| r.record),
        }
    });
    let record = record.map_err(|e| PlanningError::new_err(e.to_string()))?;
    run_dict(py, &record)
}

/// The dict of `run_scenario`.
fn run_dict<'py>(py: Python<'py>, r: &RunRecord) -> PyResult<Bound<'py, PyDict>> {
    let p = r.steps.len();
    let time: Vec<f64> = r
        .steps
        .iter()
        .map(|s| s.t)
        .chain(std::iter::once(p as f64 * r.dt))
        .collect();
    let states: Vec<f64> = r
        .steps
        .iter()
        .map(|s| s.state)
        .chain(std::iter::once(r.final_state))
        .flat_map(|z| z.to_array())
        .collect();
    let controls: Vec<f64> = r.steps.iter().flat_map(|s| s.control.to_array()).collect();
    let shape = |e: numpy::ndarray::ShapeError| PlanningError::new_err(e.to_string());
    let d = PyDict::new(py);
    d.set_item("metrics", to_python(py, &r.metrics)?)?;
    d.set_item(
        "time",
        PyArray1::from_owned_array(py, Array1::from_vec(time)),
    )?;
    d.set_item(
        "states",
        PyArray2::from_owned_array(
            py,
            Array2::from_shape_vec((p + 1, 4), states).map_err(shape)?,
        ),
    )?;
    d.set_item(
        "controls",
        PyArray2::from_owned_array(py, Array2::from_shape_vec((p, 2), controls).map_err(shape)?),
    )?;
    let status: Vec<&str> = r.steps.iter().map(|s| s.status.as_str()).collect();
    d.set_item("status", status)?;
    d.set_item("scenario", &r.scenario)?;
    d.set_item("formulation", &r.formulation)?;
    d.set_item("comfort_weight", r.comfort_weight)?;
    d.set_item("backend", &r.backend)?;
    d.set_item("dt", r.dt)?;
    d.set_item("deadline_ms", r.deadline_ms)?;
    d.set_item("footprint", &r.footprint)?;
    d.set_item("lookahead_s", r.lookahead_s)?;
    Ok(d)
}
