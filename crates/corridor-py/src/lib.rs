//! Python bindings of the corridor trajectory planner: the extension module
//! `corridor._corridor`, re-exported by the Python package `corridor` (`python/`, built by
//! maturin; see its `pyproject.toml`).
//!
//! What the module offers mirrors the C ABI (`corridor-capi`), in Python's terms:
//!
//! - `Planner(vehicle=…, formulation=…, backend=…, comfort_weight=…, deadline=…)` and
//!   `Planner.step(state, desired_speed, driveable_corridor, constraint_generator=None)`,
//!   returning a `Plan` whose `states` and `controls` are numpy arrays; `Planner.simulate` is
//!   the plant of a closed loop.
//! - The paper's three callables are plain Python callables. An exception they raise, or a
//!   return value of the wrong type, is raised by `step` as `CallableError` naming the
//!   callable and `k` (or `s`), with the original as `__cause__`; it never crosses the planner
//!   as anything but an unwind that the planner catches.
//! - Expressions of the state (`x`, `y`, `psi`, `v`, operators, `sin`, `sqrt`, …) and
//!   `Constraint`s (`g <= 0`, `Constraint(g)`, the typed constructors of
//!   `corridor_api::Constraint`).
//! - `Scenario(path)` and `run_scenario(path, …)`: scenario files as `corridor run` reads
//!   and runs them.
//!
//! Threads: a step releases the GIL (`Python::detach`); each callable call takes it back.
//! A `Planner` is shared between Python threads behind a mutex inside it. No panic reaches
//! Python: steps run inside `catch_unwind`, and pyo3 turns any other panic into an exception.
#![deny(missing_docs)]

mod callables;
mod constraint;
mod errors;
mod expr;
mod options;
mod plan;
mod planner;
mod scenario;

use corridor_api::StateVar;
use pyo3::prelude::*;

/// The extension module `corridor._corridor`.
#[pymodule]
fn _corridor(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add_class::<planner::PyPlanner>()?;
    m.add_class::<plan::PyPlan>()?;
    m.add_class::<callables::PyCorridorSample>()?;
    m.add_class::<expr::PyExpr>()?;
    m.add_class::<constraint::PyConstraint>()?;
    m.add_class::<scenario::PyScenario>()?;
    m.add_function(wrap_pyfunction!(scenario::run_scenario, m)?)?;
    for f in [
        wrap_pyfunction!(expr::sqrt, m)?,
        wrap_pyfunction!(expr::sin, m)?,
        wrap_pyfunction!(expr::cos, m)?,
        wrap_pyfunction!(expr::tan, m)?,
        wrap_pyfunction!(expr::atan, m)?,
        wrap_pyfunction!(expr::exp, m)?,
        wrap_pyfunction!(expr::ln, m)?,
        wrap_pyfunction!(expr::tanh, m)?,
        wrap_pyfunction!(expr::atan2, m)?,
    ] {
        m.add_function(f)?;
    }
    m.add("x", expr::variable(StateVar::X))?;
    m.add("y", expr::variable(StateVar::Y))?;
    m.add("psi", expr::variable(StateVar::Psi))?;
    m.add("v", expr::variable(StateVar::V))?;
    m.add("CorridorError", py.get_type::<errors::CorridorError>())?;
    m.add(
        "InvalidInputError",
        py.get_type::<errors::InvalidInputError>(),
    )?;
    m.add("CallableError", py.get_type::<errors::CallableError>())?;
    m.add("PlanningError", py.get_type::<errors::PlanningError>())?;
    m.add("BACKENDS", options::backend_names())?;
    m.add("FORMULATIONS", corridor_planner::FORMULATION_NAMES.to_vec())?;
    m.add(
        "VEHICLE_PRESETS",
        corridor_models::VehicleConfig::preset_names(),
    )?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
