//! The paper's three callables as Python callables behind the planner's traits.
//!
//! The planner calls them without the GIL held (the step runs inside `Python::detach`); each
//! call takes the GIL for the duration of the Python call. A callable that raises, or returns
//! something that is not what its signature says, ends the planner's sampling the way a
//! panicking Rust callable does (the planner catches the unwind and reports
//! `PlanError::CallablePanicked`); the Python exception is kept here and raised by the step,
//! with its `__cause__`.

use crate::constraint::PyConstraint;
use crate::expr::type_name;
use corridor_api::{
    Constraint, ConstraintGenerator, CorridorSample, DesiredSpeed, DriveableCorridor, State,
};
use pyo3::exceptions::{PyException, PyTypeError};
use pyo3::prelude::*;
use std::sync::Mutex;

/// One answer of `driveable_corridor(x, y, s)`: the corridor `s` m ahead along the road, the
/// paper's `(x_c, y_c, psi_c, d_l, d_r)`. A callable may return this or a plain tuple of the
/// five numbers.
#[pyclass(module = "corridor", name = "CorridorSample", frozen)]
#[derive(Clone, Copy, Debug)]
pub struct PyCorridorSample {
    /// Centre point `x_c`, m.
    #[pyo3(get)]
    center_x: f64,
    /// Centre point `y_c`, m.
    #[pyo3(get)]
    center_y: f64,
    /// Direction of travel along the centre line at the centre point `psi_c`, rad.
    #[pyo3(get)]
    heading: f64,
    /// Distance from the centre point to the left boundary `d_l`, m (>= 0).
    #[pyo3(get)]
    left: f64,
    /// Distance from the centre point to the right boundary `d_r`, m (>= 0).
    #[pyo3(get)]
    right: f64,
}

#[pymethods]
impl PyCorridorSample {
    /// A sample from the centre point (m), heading (rad) and the left and right distances (m).
    #[new]
    fn new(center_x: f64, center_y: f64, heading: f64, left: f64, right: f64) -> Self {
        Self {
            center_x,
            center_y,
            heading,
            left,
            right,
        }
    }

    fn __repr__(&self) -> String {
        format!(
            "corridor.CorridorSample(center_x={}, center_y={}, heading={}, left={}, right={})",
            self.center_x, self.center_y, self.heading, self.left, self.right
        )
    }
}

impl From<PyCorridorSample> for CorridorSample {
    fn from(c: PyCorridorSample) -> Self {
        CorridorSample::new(c.center_x, c.center_y, c.heading, c.left, c.right)
    }
}

/// What a failed callable call left behind for the step to raise.
pub(crate) struct CallableFailure {
    /// `desired_speed`, `driveable_corridor` or `constraint_generator`.
    pub(crate) callable: &'static str,
    /// The arguments it was called with, as text (`x = …, y = …, k = …`).
    pub(crate) arguments: String,
    /// The exception it raised, or the `TypeError` of its return value.
    pub(crate) error: PyErr,
}

/// The Python callables of one step.
pub(crate) struct PyCallables {
    desired_speed: Py<PyAny>,
    corridor: Py<PyAny>,
    constraints: Option<Py<PyAny>>,
    /// The first failure of this step (later ones are not reached: the step ends).
    pub(crate) failure: Mutex<Option<CallableFailure>>,
}

impl PyCallables {
    pub(crate) fn new(
        desired_speed: Py<PyAny>,
        corridor: Py<PyAny>,
        constraints: Option<Py<PyAny>>,
    ) -> Self {
        Self {
            desired_speed,
            corridor,
            constraints,
            failure: Mutex::new(None),
        }
    }

    /// Keeps `error` and ends the planner's call of the callable (the planner catches the
    /// unwind; `resume_unwind` does not run the panic hook, so nothing is printed).
    fn fail(&self, callable: &'static str, arguments: String, error: PyErr) -> ! {
        let message = format!("the Python callable `{callable}` failed ({arguments})");
        let mut slot = self
            .failure
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        if slot.is_none() {
            *slot = Some(CallableFailure {
                callable,
                arguments,
                error,
            });
        }
        drop(slot);
        std::panic::resume_unwind(Box::new(message))
    }

    /// The failure this step left, as the exception to raise: a `corridor.CallableError`
    /// naming the callable, the horizon step `k` (when the planner reported it) and the
    /// arguments, with the original exception as its `__cause__`; an exception that is not an
    /// `Exception` (e.g. `KeyboardInterrupt`) is raised as it is.
    pub(crate) fn take_error(&self, py: Python<'_>, k: Option<usize>) -> Option<PyErr> {
        let failure = self
            .failure
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
            .take()?;
        if !failure.error.is_instance_of::<PyException>(py) {
            return Some(failure.error);
        }
        let step = k
            .map(|k| format!(" at horizon step {k}"))
            .unwrap_or_default();
        let err = crate::errors::CallableError::new_err(format!(
            "`{}` raised {}{step} (called with {})",
            failure.callable,
            describe(py, &failure.error),
            failure.arguments,
        ));
        err.set_cause(py, Some(failure.error));
        Some(err)
    }
}

/// `TypeName: message` of an exception.
fn describe(py: Python<'_>, e: &PyErr) -> String {
    let name = e
        .get_type(py)
        .name()
        .map(|n| n.to_string())
        .unwrap_or_else(|_| "exception".into());
    format!("{name}: {}", e.value(py))
}

/// The `TypeError` of a callable that returned `value` instead of `expected`.
fn wrong_return(callable: &str, value: &Bound<'_, PyAny>, expected: &str) -> PyErr {
    PyTypeError::new_err(format!(
        "`{callable}` returned {} where {expected} was expected",
        type_name(value)
    ))
}

impl DesiredSpeed for PyCallables {
    fn desired_speed(&self, x: f64, y: f64, k: usize) -> f64 {
        let result = Python::attach(|py| -> PyResult<f64> {
            let value = self.desired_speed.bind(py).call1((x, y, k))?;
            value
                .extract::<f64>()
                .map_err(|_| wrong_return("desired_speed", &value, "a float (m/s)"))
        });
        result
            .unwrap_or_else(|e| self.fail("desired_speed", format!("x = {x}, y = {y}, k = {k}"), e))
    }
}

/// A corridor sample from a `CorridorSample` or a sequence of five numbers.
fn corridor_sample(value: &Bound<'_, PyAny>) -> PyResult<CorridorSample> {
    if let Ok(c) = value.cast::<PyCorridorSample>() {
        return Ok((*c.get()).into());
    }
    let [x, y, h, l, r] = value.extract::<[f64; 5]>().map_err(|_| {
        wrong_return(
            "driveable_corridor",
            value,
            "a corridor.CorridorSample or a tuple (x_c, y_c, psi_c, d_l, d_r) of five floats",
        )
    })?;
    Ok(CorridorSample::new(x, y, h, l, r))
}

impl DriveableCorridor for PyCallables {
    fn driveable_corridor(&self, x: f64, y: f64, s: f64) -> CorridorSample {
        let result = Python::attach(|py| -> PyResult<CorridorSample> {
            let value = self.corridor.bind(py).call1((x, y, s))?;
            corridor_sample(&value)
        });
        result.unwrap_or_else(|e| {
            self.fail(
                "driveable_corridor",
                format!("x = {x}, y = {y}, s = {s} m"),
                e,
            )
        })
    }
}

/// The constraints of an iterable of `Constraint`s (`None`: none).
fn constraint_list(value: &Bound<'_, PyAny>) -> PyResult<Vec<Constraint>> {
    if value.is_none() {
        return Ok(Vec::new());
    }
    let items = value.try_iter().map_err(|_| {
        wrong_return(
            "constraint_generator",
            value,
            "a list of corridor.Constraint",
        )
    })?;
    let mut out = Vec::new();
    for (index, item) in items.enumerate() {
        let item = item?;
        let c = item.cast::<PyConstraint>().map_err(|_| {
            PyTypeError::new_err(format!(
                "`constraint_generator` returned {} as item {index}, where a \
                 corridor.Constraint was expected (write `g <= 0` or corridor.Constraint(g))",
                type_name(&item)
            ))
        })?;
        out.push(c.get().constraint.clone());
    }
    Ok(out)
}

impl ConstraintGenerator for PyCallables {
    fn constraint_generator(&self, z: &State, k: usize) -> Vec<Constraint> {
        let Some(generate) = &self.constraints else {
            return Vec::new();
        };
        let result = Python::attach(|py| -> PyResult<Vec<Constraint>> {
            let value = generate.bind(py).call1(((z.x, z.y, z.psi, z.v), k))?;
            constraint_list(&value)
        });
        result.unwrap_or_else(|e| {
            self.fail(
                "constraint_generator",
                format!("z = ({}, {}, {}, {}), k = {k}", z.x, z.y, z.psi, z.v),
                e,
            )
        })
    }
}
