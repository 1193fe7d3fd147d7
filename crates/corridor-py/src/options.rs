//! The names and numbers a Python caller chooses a planner or a run by.

use crate::errors::invalid;
use corridor_backends::Backend;
use corridor_models::VehicleConfig;
use corridor_planner::{Deadline, Formulation};
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::Borrowed;
use std::time::Duration;

/// The largest per-step budget accepted, ms (as `corridor run --deadline`).
const MAX_DEADLINE_MS: f64 = 1e6;

/// A `deadline=` argument: `"period"`, `None` / `"off"`, or milliseconds.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum DeadlineArg {
    /// The control period.
    ControlPeriod,
    /// No deadline.
    Off,
    /// A budget, ms.
    Milliseconds(f64),
}

impl<'a, 'py> FromPyObject<'a, 'py> for DeadlineArg {
    type Error = PyErr;

    fn extract(obj: Borrowed<'a, 'py, PyAny>) -> PyResult<Self> {
        if obj.is_none() {
            return Ok(Self::Off);
        }
        if let Ok(text) = obj.extract::<String>() {
            return match text.as_str() {
                "period" => Ok(Self::ControlPeriod),
                "off" => Ok(Self::Off),
                other => Err(invalid(format!(
                    "deadline `{other}`: use \"period\", None (or \"off\") or a number of \
                     milliseconds"
                ))),
            };
        }
        if obj.is_instance_of::<pyo3::types::PyBool>() {
            return Err(PyTypeError::new_err(
                "deadline: use \"period\", None (or \"off\") or a number of milliseconds, not a bool",
            ));
        }
        obj.extract::<f64>().map(Self::Milliseconds).map_err(|_| {
            PyTypeError::new_err(
                "deadline: use \"period\", None (or \"off\") or a number of milliseconds",
            )
        })
    }
}

/// The planner's deadline of `arg`.
pub(crate) fn deadline_of(arg: DeadlineArg) -> PyResult<Deadline> {
    match arg {
        DeadlineArg::ControlPeriod => Ok(Deadline::ControlPeriod),
        DeadlineArg::Off => Ok(Deadline::Off),
        DeadlineArg::Milliseconds(ms) if ms.is_finite() && ms > 0.0 && ms <= MAX_DEADLINE_MS => {
            Ok(Deadline::Budget(Duration::from_secs_f64(ms / 1e3)))
        }
        DeadlineArg::Milliseconds(ms) => Err(invalid(format!(
            "deadline must be a positive number of milliseconds (at most {MAX_DEADLINE_MS}), got {ms}"
        ))),
    }
}

/// The formulation called `name`.
pub(crate) fn formulation_of(name: &str) -> PyResult<Formulation> {
    Formulation::from_name(name).ok_or_else(|| {
        invalid(format!(
            "unknown formulation `{name}`; known: {}",
            corridor_planner::FORMULATION_NAMES.join(", ")
        ))
    })
}

/// The backend called `name`; `None`: the default (full SQP, or Ipopt in a build without it).
pub(crate) fn backend_of(name: Option<&str>) -> PyResult<Backend> {
    match name {
        Some(name) => name.parse().map_err(|e| invalid(format!("{e}"))),
        None => default_backend(),
    }
}

fn default_backend() -> PyResult<Backend> {
    #[cfg(any(feature = "sqp", feature = "ipopt"))]
    return Ok(Backend::default());
    #[cfg(not(any(feature = "sqp", feature = "ipopt")))]
    Err(invalid(
        "this build of corridor has no backend (features `ipopt`, `sqp`)",
    ))
}

/// The names of the backends this build has.
pub(crate) fn backend_names() -> Vec<&'static str> {
    Backend::all().iter().map(|b| b.name()).collect()
}

/// A vehicle preset by name, or a vehicle TOML file by path.
pub(crate) fn vehicle_config(name: &str) -> PyResult<VehicleConfig> {
    if let Some(preset) = VehicleConfig::preset(name) {
        return Ok(preset);
    }
    VehicleConfig::from_file(name).map_err(|e| {
        invalid(format!(
            "vehicle `{name}` is neither a preset ({}) nor a readable vehicle file: {e}",
            VehicleConfig::preset_names().join(", ")
        ))
    })
}
