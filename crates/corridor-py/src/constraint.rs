//! Constraints `g(z) <= 0` a constraint generator returns, mirroring
//! `corridor_api::Constraint`.

use crate::errors::invalid;
use crate::expr::{operand, PyExpr};
use corridor_api::{Constraint, ConstraintKind};
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;

/// A constraint `g(z) <= 0` on the state `z = (x, y, psi, v)` at one horizon step.
///
/// `Constraint(g)` (or `g <= 0`) for an expression `g`; the typed constructors
/// `keep_out_circle`, `stop_line`, `min_gap_behind` and `half_plane` build the paper's
/// constraints (and let the planner use their geometry for its start guesses).
#[pyclass(module = "corridor", name = "Constraint", frozen)]
#[derive(Clone, Debug)]
pub struct PyConstraint {
    pub(crate) constraint: Constraint,
}

impl PyConstraint {
    pub(crate) fn custom(g: corridor_api::Expr) -> Self {
        Self {
            constraint: Constraint::custom(g),
        }
    }
}

/// Refuses a non-finite argument, naming it.
fn finite(values: &[(&str, f64)]) -> PyResult<()> {
    for (name, value) in values {
        if !value.is_finite() {
            return Err(invalid(format!("`{name}` must be finite, got {value}")));
        }
    }
    Ok(())
}

#[pymethods]
impl PyConstraint {
    /// The constraint `g <= 0` for an expression (or number) `g`.
    #[new]
    fn new(g: &Bound<'_, PyAny>) -> PyResult<Self> {
        Ok(Self::custom(operand(g)?.expr))
    }

    /// Stay out of the circle of `radius` (m) around `(center_x, center_y)` (m):
    /// `r^2 - (x - x_o)^2 - (y - y_o)^2 <= 0`.
    #[staticmethod]
    fn keep_out_circle(center_x: f64, center_y: f64, radius: f64) -> PyResult<Self> {
        finite(&[
            ("center_x", center_x),
            ("center_y", center_y),
            ("radius", radius),
        ])?;
        Ok(Self {
            constraint: Constraint::keep_out_circle(center_x, center_y, radius),
        })
    }

    /// Stay behind the stop line through `(line_x, line_y)` (m), perpendicular to the
    /// direction of travel `heading` (rad): `cos(h) (x - x_s) + sin(h) (y - y_s) <= 0`.
    #[staticmethod]
    fn stop_line(line_x: f64, line_y: f64, heading: f64) -> PyResult<Self> {
        finite(&[("line_x", line_x), ("line_y", line_y), ("heading", heading)])?;
        Ok(Self {
            constraint: Constraint::stop_line(line_x, line_y, heading),
        })
    }

    /// Stay at least `gap` (m) behind the vehicle at `(lead_x, lead_y)` (m) travelling along
    /// `heading` (rad): `cos(h) (x - x_l) + sin(h) (y - y_l) + gap <= 0`.
    #[staticmethod]
    fn min_gap_behind(lead_x: f64, lead_y: f64, heading: f64, gap: f64) -> PyResult<Self> {
        finite(&[
            ("lead_x", lead_x),
            ("lead_y", lead_y),
            ("heading", heading),
            ("gap", gap),
        ])?;
        Ok(Self {
            constraint: Constraint::min_gap_behind(lead_x, lead_y, heading, gap),
        })
    }

    /// The half-plane `ax * x + ay * y <= b` on the position (m).
    #[staticmethod]
    fn half_plane(ax: f64, ay: f64, b: f64) -> PyResult<Self> {
        finite(&[("ax", ax), ("ay", ay), ("b", b)])?;
        Ok(Self {
            constraint: Constraint::half_plane(ax, ay, b),
        })
    }

    /// `g(z)` at the state `(x, y, psi, v)`: non-positive where the constraint holds.
    fn evaluate(&self, state: [f64; 4]) -> f64 {
        self.constraint
            .evaluate(&corridor_api::State::from_array(state))
    }

    /// The function `g` as an expression.
    #[getter]
    fn g(&self) -> PyExpr {
        PyExpr::wrap(self.constraint.g().clone())
    }

    /// What the constraint is: `custom`, `half_plane`, `keep_out_circle`, `stop_line` or
    /// `min_gap_behind` (the names of `corridor_api::ConstraintKind`).
    #[getter]
    fn kind(&self) -> &'static str {
        self.constraint.kind().name()
    }

    /// A constraint is not a truth value (`if g <= 0:` would not test anything).
    fn __bool__(&self) -> PyResult<bool> {
        Err(PyTypeError::new_err(
            "a corridor.Constraint has no truth value; evaluate it with .evaluate(state)",
        ))
    }

    fn __repr__(&self) -> String {
        match self.constraint.kind() {
            ConstraintKind::Custom => {
                format!("corridor.Constraint({:?} <= 0)", self.constraint.g())
            }
            kind => format!("corridor.Constraint({kind:?})"),
        }
    }
}
