//! Expressions over the state `(x, y, psi, v)` built with Python operators and functions,
//! mirroring `corridor_api::Expr`.

use crate::errors::invalid;
use corridor_api::{BinaryOp, Expr, StateVar, UnaryOp, MAX_EXPR_DEPTH, MAX_EXPR_NODES};
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;

/// An expression of the state `z = (x, y, psi, v)`: a constant, one of the variables
/// `corridor.x`, `corridor.y`, `corridor.psi`, `corridor.v`, or a combination of expressions
/// with `+ - * /`, `**` (integer exponents), unary minus and the functions `corridor.sin`,
/// `cos`, `tan`, `atan`, `atan2`, `exp`, `ln` (alias `log`), `sqrt`, `tanh`.
///
/// `g <= 0` (or `g <= h`, `g >= h`) makes a `Constraint`; the planner differentiates it
/// exactly. At most 256 levels deep and 4096 nodes.
#[pyclass(module = "corridor", name = "Expr", frozen)]
#[derive(Clone, Debug)]
pub struct PyExpr {
    pub(crate) expr: Expr,
    /// Levels of nesting (a constant or a variable is 1).
    depth: usize,
    /// Nodes of the tree.
    nodes: usize,
}

impl PyExpr {
    /// A constant or a variable.
    pub(crate) fn leaf(expr: Expr) -> Self {
        Self {
            expr,
            depth: 1,
            nodes: 1,
        }
    }

    /// `expr` with its depth and size counted.
    pub(crate) fn wrap(expr: Expr) -> Self {
        fn size(e: &Expr) -> (usize, usize) {
            let children: Vec<(usize, usize)> = match e {
                Expr::Const(_) | Expr::Var(_) => Vec::new(),
                Expr::Unary(_, a) | Expr::Powi(a, _) => vec![size(a)],
                Expr::Binary(_, a, b) => vec![size(a), size(b)],
            };
            let depth = 1 + children.iter().map(|c| c.0).max().unwrap_or(0);
            (depth, 1 + children.iter().map(|c| c.1).sum::<usize>())
        }
        let (depth, nodes) = size(&expr);
        Self { expr, depth, nodes }
    }

    /// A node over `children`, refused beyond the API's size limits.
    fn node(expr: Expr, children: &[&PyExpr]) -> PyResult<Self> {
        let depth = 1 + children.iter().map(|c| c.depth).max().unwrap_or(0);
        let nodes = 1 + children.iter().map(|c| c.nodes).sum::<usize>();
        if depth > MAX_EXPR_DEPTH || nodes > MAX_EXPR_NODES {
            return Err(invalid(format!(
                "the expression would be {depth} levels deep with {nodes} nodes; at most \
                 {MAX_EXPR_DEPTH} levels and {MAX_EXPR_NODES} nodes are allowed"
            )));
        }
        Ok(Self { expr, depth, nodes })
    }

    fn unary(&self, op: UnaryOp) -> PyResult<Self> {
        Self::node(Expr::Unary(op, Box::new(self.expr.clone())), &[self])
    }

    fn binary(a: &PyExpr, op: BinaryOp, b: &PyExpr) -> PyResult<Self> {
        let e = Expr::Binary(op, Box::new(a.expr.clone()), Box::new(b.expr.clone()));
        Self::node(e, &[a, b])
    }
}

/// `value` as an expression: an `Expr`, or a finite number (int or float).
pub(crate) fn operand(value: &Bound<'_, PyAny>) -> PyResult<PyExpr> {
    if let Ok(e) = value.cast::<PyExpr>() {
        return Ok(e.get().clone());
    }
    let Ok(c) = value.extract::<f64>() else {
        return Err(PyTypeError::new_err(format!(
            "expected a corridor.Expr or a number, got {}",
            type_name(value)
        )));
    };
    if !c.is_finite() {
        return Err(invalid(format!(
            "an expression constant must be finite, got {c}"
        )));
    }
    Ok(PyExpr::leaf(Expr::constant(c)))
}

/// The Python type name of `value`, for messages.
pub(crate) fn type_name(value: &Bound<'_, PyAny>) -> String {
    value
        .get_type()
        .name()
        .map(|n| n.to_string())
        .unwrap_or_else(|_| "?".into())
}

#[pymethods]
impl PyExpr {
    /// The constant `value` (finite), e.g. to start an expression from a number.
    #[new]
    fn new(value: &Bound<'_, PyAny>) -> PyResult<Self> {
        operand(value)
    }

    /// The value at the state `(x, y, psi, v)`.
    fn evaluate(&self, state: [f64; 4]) -> f64 {
        self.expr.evaluate(&corridor_api::State::from_array(state))
    }

    fn __add__(&self, other: &Bound<'_, PyAny>) -> PyResult<Self> {
        Self::binary(self, BinaryOp::Add, &operand(other)?)
    }
    fn __radd__(&self, other: &Bound<'_, PyAny>) -> PyResult<Self> {
        Self::binary(&operand(other)?, BinaryOp::Add, self)
    }
    fn __sub__(&self, other: &Bound<'_, PyAny>) -> PyResult<Self> {
        Self::binary(self, BinaryOp::Sub, &operand(other)?)
    }
    fn __rsub__(&self, other: &Bound<'_, PyAny>) -> PyResult<Self> {
        Self::binary(&operand(other)?, BinaryOp::Sub, self)
    }
    fn __mul__(&self, other: &Bound<'_, PyAny>) -> PyResult<Self> {
        Self::binary(self, BinaryOp::Mul, &operand(other)?)
    }
    fn __rmul__(&self, other: &Bound<'_, PyAny>) -> PyResult<Self> {
        Self::binary(&operand(other)?, BinaryOp::Mul, self)
    }
    fn __truediv__(&self, other: &Bound<'_, PyAny>) -> PyResult<Self> {
        Self::binary(self, BinaryOp::Div, &operand(other)?)
    }
    fn __rtruediv__(&self, other: &Bound<'_, PyAny>) -> PyResult<Self> {
        Self::binary(&operand(other)?, BinaryOp::Div, self)
    }
    fn __neg__(&self) -> PyResult<Self> {
        self.unary(UnaryOp::Neg)
    }
    fn __pos__(&self) -> Self {
        self.clone()
    }

    /// `self ** n` for an integer `n` (a float exponent is refused: use `exp` and `ln`).
    fn __pow__(
        &self,
        exponent: &Bound<'_, PyAny>,
        modulo: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        if modulo.is_some() {
            return Err(PyTypeError::new_err(
                "pow() with a modulus is not defined for Expr",
            ));
        }
        let n = exponent.extract::<i32>().map_err(|_| {
            PyTypeError::new_err(format!(
                "an Expr can only be raised to an integer power, got {}",
                type_name(exponent)
            ))
        })?;
        Self::node(Expr::Powi(Box::new(self.expr.clone()), n), &[self])
    }

    /// `self <= other` as the constraint `self - other <= 0`.
    fn __le__(&self, other: &Bound<'_, PyAny>) -> PyResult<crate::constraint::PyConstraint> {
        let g = Self::binary(self, BinaryOp::Sub, &operand(other)?)?;
        Ok(crate::constraint::PyConstraint::custom(g.expr))
    }

    /// `self >= other` as the constraint `other - self <= 0`.
    fn __ge__(&self, other: &Bound<'_, PyAny>) -> PyResult<crate::constraint::PyConstraint> {
        let g = Self::binary(&operand(other)?, BinaryOp::Sub, self)?;
        Ok(crate::constraint::PyConstraint::custom(g.expr))
    }

    /// An expression is not a truth value (`if g <= 0:` would not test anything).
    fn __bool__(&self) -> PyResult<bool> {
        Err(PyTypeError::new_err(
            "a corridor.Expr has no truth value; evaluate it with .evaluate(state)",
        ))
    }

    fn __repr__(&self) -> String {
        format!("corridor.Expr({:?})", self.expr)
    }

    /// Levels of nesting (a constant or a variable is 1).
    #[getter]
    fn depth(&self) -> usize {
        self.depth
    }

    /// Nodes of the expression tree.
    #[getter]
    fn nodes(&self) -> usize {
        self.nodes
    }
}

/// The state variable `x` (m), `y` (m), `psi` (rad) or `v` (m/s) as an expression.
pub(crate) fn variable(v: StateVar) -> PyExpr {
    PyExpr::leaf(Expr::Var(v))
}

macro_rules! unary_function {
    ($name:ident, $op:ident, $doc:literal) => {
        #[doc = $doc]
        #[pyfunction]
        pub(crate) fn $name(a: &Bound<'_, PyAny>) -> PyResult<PyExpr> {
            operand(a)?.unary(UnaryOp::$op)
        }
    };
}

unary_function!(sqrt, Sqrt, "`sqrt(a)` of an expression (or number).");
unary_function!(sin, Sin, "`sin(a)` of an expression, radians.");
unary_function!(cos, Cos, "`cos(a)` of an expression, radians.");
unary_function!(tan, Tan, "`tan(a)` of an expression, radians.");
unary_function!(atan, Atan, "`atan(a)` of an expression, radians.");
unary_function!(exp, Exp, "`exp(a)` of an expression.");
unary_function!(
    ln,
    Ln,
    "`ln(a)`, the natural logarithm of an expression (also `log`)."
);
unary_function!(tanh, Tanh, "`tanh(a)` of an expression.");

/// `atan2(a, b)` of two expressions (or numbers), radians.
#[pyfunction]
pub(crate) fn atan2(a: &Bound<'_, PyAny>, b: &Bound<'_, PyAny>) -> PyResult<PyExpr> {
    PyExpr::binary(&operand(a)?, BinaryOp::Atan2, &operand(b)?)
}
