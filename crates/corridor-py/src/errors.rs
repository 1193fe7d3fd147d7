//! The exceptions of the module and the conversions of the planner's errors into them.

use corridor_planner::PlanError;
use pyo3::create_exception;
use pyo3::exceptions::{PyException, PyValueError};
use pyo3::PyErr;

create_exception!(
    corridor,
    CorridorError,
    PyException,
    "Base class of the errors raised by corridor."
);
create_exception!(
    corridor,
    InvalidInputError,
    CorridorError,
    "What the callables returned (or the state given) cannot be planned with: a NaN or \
     negative-width corridor, a non-finite desired speed, a constraint that is not finite. \
     The message names the callable and the horizon step `k`; the planner stays usable."
);
create_exception!(
    corridor,
    CallableError,
    InvalidInputError,
    "A callable raised an exception or returned a value of the wrong type. The message names \
     the callable, the horizon step `k` and the arguments it was called with; the original \
     exception is the `__cause__`. The planner stays usable."
);
create_exception!(
    corridor,
    PlanningError,
    CorridorError,
    "The planner could not produce a plan (invalid problem data or settings) or a run failed."
);

/// An invalid argument of a constructor or function (unknown name, out-of-range number).
pub(crate) fn invalid(message: impl Into<String>) -> PyErr {
    PyValueError::new_err(message.into())
}

/// A planner error as the exception that says what went wrong.
pub(crate) fn plan_error(e: &PlanError) -> PyErr {
    match e {
        PlanError::InvalidInput(_) | PlanError::CallablePanicked { .. } => {
            InvalidInputError::new_err(e.to_string())
        }
        _ => PlanningError::new_err(e.to_string()),
    }
}

/// A panic inside the bindings (a bug), caught before it reaches Python.
pub(crate) fn internal_panic(payload: &(dyn std::any::Any + Send)) -> PyErr {
    PlanningError::new_err(format!(
        "internal error in corridor (a bug; please report it): {}",
        corridor_api::panic_message(payload)
    ))
}
