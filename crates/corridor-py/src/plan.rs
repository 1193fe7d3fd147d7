//! A planner step's result as a Python object: the trajectory as numpy arrays and the
//! diagnostics as plain values.

use corridor_api::State;
use corridor_planner::{Diagnostics, FallbackKind, FallbackReason, Plan, PlanStatus};
use numpy::ndarray::{Array1, Array2};
use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// The trajectory of one step, flattened for numpy (made without the GIL).
pub(crate) struct Trajectory {
    /// `(N + 1) x 4`, row-major: the measured state, then `z_1..z_N`.
    states: Vec<f64>,
    /// `N x 2`, row-major: `u_0..u_{N-1}`.
    controls: Vec<f64>,
    /// `N`: the model's lateral acceleration at each control, m/s².
    lateral_accel: Vec<f64>,
    control: (f64, f64),
    diagnostics: Diagnostics,
}

impl Trajectory {
    /// Copies what the Python plan shows out of the planner's `plan` (which the next step
    /// overwrites), with `measured` as the first state.
    pub(crate) fn of(measured: &State, plan: &Plan) -> Self {
        let mut states = Vec::with_capacity(4 * (plan.states.len() + 1));
        states.extend(measured.to_array());
        for z in &plan.states {
            states.extend(z.to_array());
        }
        let mut controls = Vec::with_capacity(2 * plan.controls.len());
        for u in &plan.controls {
            controls.extend(u.to_array());
        }
        Self {
            states,
            controls,
            lateral_accel: plan.lateral_accel.clone(),
            control: (plan.control.accel, plan.control.steer),
            diagnostics: plan.diagnostics.clone(),
        }
    }
}

/// What one `Planner.step` returned: the planned trajectory and what happened.
///
/// `states` (`(N + 1) x 4`: the measured state, then `z_1..z_N`, columns `x, y, psi, v`) and
/// `controls` (`N x 2`: `u_0..u_{N-1}`, columns `accel, steer`) are numpy arrays the plan owns
/// (copied once out of the planner, whose buffers the next step overwrites; handed to numpy
/// without a second copy). `control` is the one to apply now.
#[pyclass(module = "corridor", name = "Plan", frozen)]
pub struct PyPlan {
    states: Py<PyArray2<f64>>,
    controls: Py<PyArray2<f64>>,
    lateral_accel: Py<PyArray1<f64>>,
    control: (f64, f64),
    pub(crate) diagnostics: Diagnostics,
}

impl PyPlan {
    pub(crate) fn new(py: Python<'_>, t: Trajectory) -> PyResult<Self> {
        let n_states = t.states.len() / 4;
        let n_controls = t.controls.len() / 2;
        let shape_error = |e: numpy::ndarray::ShapeError| {
            crate::errors::PlanningError::new_err(format!("plan arrays: {e}"))
        };
        let states = Array2::from_shape_vec((n_states, 4), t.states).map_err(shape_error)?;
        let controls = Array2::from_shape_vec((n_controls, 2), t.controls).map_err(shape_error)?;
        Ok(Self {
            states: PyArray2::from_owned_array(py, states).unbind(),
            controls: PyArray2::from_owned_array(py, controls).unbind(),
            lateral_accel: PyArray1::from_owned_array(py, Array1::from_vec(t.lateral_accel))
                .unbind(),
            control: t.control,
            diagnostics: t.diagnostics,
        })
    }

    /// The control to apply, `(accel, steer)`.
    pub(crate) fn control_pair(&self) -> (f64, f64) {
        self.control
    }
}

/// A fallback reason as text: the solver's status label (`maxiterations`, `timelimit`,
/// `infeasible`, …), `solver-error: …`, `no-solve`, or `constraint-violation: …`.
fn reason_text(reason: &FallbackReason) -> String {
    match reason {
        FallbackReason::Solver(s) => s.label(),
        FallbackReason::SolverError(e) => format!("solver-error: {e}"),
        FallbackReason::Unusable(e) => format!("solver-error: {e}"),
        FallbackReason::NoSolve => "no-solve".into(),
        FallbackReason::Infeasible(v) => {
            format!("constraint-violation: a solution violated a constraint by {v}")
        }
        other => format!("{other:?}"),
    }
}

#[pymethods]
impl PyPlan {
    /// Planned states, numpy `(N + 1) x 4`: the measured state, then `z_1..z_N` (`k dt` s
    /// ahead); columns `x` (m), `y` (m), `psi` (rad), `v` (m/s).
    #[getter]
    fn states<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        self.states.bind(py).clone()
    }

    /// Planned controls, numpy `N x 2`: `u_0..u_{N-1}`; columns `accel` (m/s²), `steer`
    /// (rad).
    #[getter]
    fn controls<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        self.controls.bind(py).clone()
    }

    /// The model's lateral acceleration at each planned control, numpy `N`, m/s² (positive
    /// to the left): what the vehicle's lateral-acceleration limit bounds.
    #[getter]
    fn lateral_accel<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.lateral_accel.bind(py).clone()
    }

    /// The control to apply now, `(accel m/s², steer rad)`.
    #[getter]
    fn control(&self) -> (f64, f64) {
        self.control
    }

    /// The plan's status label: `solved`, `acceptable`, `step_taken`,
    /// `solved:corridor-softened`, `fallback-previous:maxiterations`,
    /// `fallback-braking:timelimit`, … (as in `corridor run`'s CSV and status counts).
    #[getter]
    fn status(&self) -> String {
        self.diagnostics.status.label()
    }

    /// Whether the plan is a fallback: the solver did not deliver a usable plan, and a safe
    /// one (the previous plan's controls, or braking in lane) was applied instead.
    #[getter]
    fn is_fallback(&self) -> bool {
        self.diagnostics.status.is_fallback()
    }

    /// Which fallback was applied: `"previous-plan"`, `"braking"`, or `None` (no fallback).
    #[getter]
    fn fallback_kind(&self) -> Option<&'static str> {
        match &self.diagnostics.status {
            PlanStatus::Fallback { kind, .. } => Some(match kind {
                FallbackKind::PreviousPlan => "previous-plan",
                FallbackKind::Braking => "braking",
            }),
            _ => None,
        }
    }

    /// Why a fallback was applied (`maxiterations`, `timelimit`, `infeasible`,
    /// `solver-error: …`, `constraint-violation: …`), or `None` (no fallback).
    #[getter]
    fn fallback_reason(&self) -> Option<String> {
        match &self.diagnostics.status {
            PlanStatus::Fallback { reason, .. } => Some(reason_text(reason)),
            _ => None,
        }
    }

    /// Solver iterations, summed over every start.
    #[getter]
    fn iterations(&self) -> usize {
        self.diagnostics.iterations
    }

    /// Wall time of the whole step (callables, problem building, solves, fallback), s.
    #[getter]
    fn step_time_s(&self) -> f64 {
        self.diagnostics.step_time.as_secs_f64()
    }

    /// Wall time inside the solver, summed over every start, s.
    #[getter]
    fn solve_time_s(&self) -> f64 {
        self.diagnostics.solve_time.as_secs_f64()
    }

    /// Number of solves this step (more than one with multi-start).
    #[getter]
    fn starts(&self) -> usize {
        self.diagnostics.starts
    }

    /// Starts not attempted because the deadline was spent.
    #[getter]
    fn skipped_starts(&self) -> usize {
        self.diagnostics.skipped_starts
    }

    /// Objective of the applied plan (NaN for a fallback).
    #[getter]
    fn objective(&self) -> f64 {
        self.diagnostics.objective
    }

    /// Largest constraint violation of the applied plan's optimisation point.
    #[getter]
    fn max_violation(&self) -> f64 {
        self.diagnostics.max_violation
    }

    /// Largest distance of a planned position outside the step's corridor, m (0 inside).
    #[getter]
    fn corridor_excess_m(&self) -> f64 {
        self.diagnostics.corridor_excess_m
    }

    /// Whether the step ran out of its deadline (always `False` without one).
    #[getter]
    fn deadline_missed(&self) -> bool {
        self.diagnostics.deadline_missed
    }

    /// Desired speeds beyond the vehicle's limits were clamped: a dict `{k, requested,
    /// used, steps}` (first step, what `desired_speed` returned and what was used, m/s, how
    /// many steps), or `None`.
    #[getter]
    fn desired_speed_clamped<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        let Some(c) = self.diagnostics.desired_speed_clamped else {
            return Ok(None);
        };
        let d = PyDict::new(py);
        d.set_item("k", c.k)?;
        d.set_item("requested", c.requested)?;
        d.set_item("used", c.used)?;
        d.set_item("steps", c.steps)?;
        Ok(Some(d))
    }

    fn __repr__(&self) -> String {
        format!(
            "corridor.Plan(status={:?}, control=(accel={}, steer={}), iterations={})",
            self.diagnostics.status.label(),
            self.control.0,
            self.control.1,
            self.diagnostics.iterations
        )
    }
}
