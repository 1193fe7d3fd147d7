//! Expressions over the state (`x, y, psi, v`) and the constraint lists a constraint
//! generator fills, mirroring `corridor_api::Expr` and `corridor_api::Constraint`.
//!
//! Ownership: the `corridor_expr_*` builders return a new expression that the caller owns;
//! they **consume their operands** (also on failure, so a chain of calls never leaks), and
//! [`corridor_constraints_custom`] consumes its expression. An expression that was not
//! consumed is freed with [`corridor_expr_free`].

use crate::error::{guard, guard_value, Failure};
use corridor_api::{BinaryOp, Constraint, Expr, StateVar, UnaryOp, MAX_EXPR_DEPTH, MAX_EXPR_NODES};

/// An expression (opaque): built by the `corridor_expr_*` functions.
#[derive(Debug)]
pub struct CorridorExpr {
    expr: Expr,
    /// Levels of nesting (a constant or a variable is 1).
    depth: usize,
    /// Nodes of the tree.
    nodes: usize,
}

/// The constraints of one horizon step (opaque), filled by a constraint generator through
/// the `corridor_constraints_*` functions.
#[derive(Debug, Default)]
pub struct CorridorConstraints {
    pub(crate) list: Vec<Constraint>,
}

/// The state variables an expression may use (codes for [`corridor_expr_variable`]).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CorridorVariable {
    /// Position `x`, m.
    X = 0,
    /// Position `y`, m.
    Y = 1,
    /// Heading `psi`, rad.
    Psi = 2,
    /// Speed `v`, m/s.
    V = 3,
}

/// Functions of one argument (codes for [`corridor_expr_unary`]).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CorridorUnaryOp {
    /// `-a`
    Neg = 0,
    /// `sqrt(a)`
    Sqrt = 1,
    /// `sin(a)`, radians
    Sin = 2,
    /// `cos(a)`, radians
    Cos = 3,
    /// `tan(a)`, radians
    Tan = 4,
    /// `atan(a)`, radians
    Atan = 5,
    /// `exp(a)`
    Exp = 6,
    /// `ln(a)`
    Ln = 7,
    /// `tanh(a)`
    Tanh = 8,
}

/// Functions of two arguments (codes for [`corridor_expr_binary`]).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CorridorBinaryOp {
    /// `a + b`
    Add = 0,
    /// `a - b`
    Sub = 1,
    /// `a * b`
    Mul = 2,
    /// `a / b`
    Div = 3,
    /// `atan2(a, b)`
    Atan2 = 4,
}

/// Reads a code as one of `table` (a C enum may hold any integer: never transmute it).
fn code<T: Copy>(what: &str, value: u32, table: &[T]) -> Result<T, Failure> {
    usize::try_from(value)
        .ok()
        .and_then(|i| table.get(i).copied())
        .ok_or_else(|| {
            Failure::invalid(format!(
                "unknown {what} code {value} (known: 0..={})",
                table.len() - 1
            ))
        })
}

const VARIABLES: [StateVar; 4] = [StateVar::X, StateVar::Y, StateVar::Psi, StateVar::V];
const UNARY: [UnaryOp; 9] = [
    UnaryOp::Neg,
    UnaryOp::Sqrt,
    UnaryOp::Sin,
    UnaryOp::Cos,
    UnaryOp::Tan,
    UnaryOp::Atan,
    UnaryOp::Exp,
    UnaryOp::Ln,
    UnaryOp::Tanh,
];
const BINARY: [BinaryOp; 5] = [
    BinaryOp::Add,
    BinaryOp::Sub,
    BinaryOp::Mul,
    BinaryOp::Div,
    BinaryOp::Atan2,
];

impl CorridorExpr {
    fn leaf(expr: Expr) -> *mut CorridorExpr {
        Box::into_raw(Box::new(CorridorExpr {
            expr,
            depth: 1,
            nodes: 1,
        }))
    }

    /// The depth and size of a node over `children`, refused beyond the API's limits.
    fn grown(children: &[&CorridorExpr]) -> Result<(usize, usize), Failure> {
        let depth = 1 + children.iter().map(|c| c.depth).max().unwrap_or(0);
        let nodes = 1 + children.iter().map(|c| c.nodes).sum::<usize>();
        if depth > MAX_EXPR_DEPTH || nodes > MAX_EXPR_NODES {
            return Err(Failure::invalid(format!(
                "the expression would be {depth} levels deep with {nodes} nodes; at most \
                 {MAX_EXPR_DEPTH} levels and {MAX_EXPR_NODES} nodes are allowed"
            )));
        }
        Ok((depth, nodes))
    }

    fn boxed(expr: Expr, (depth, nodes): (usize, usize)) -> *mut CorridorExpr {
        Box::into_raw(Box::new(CorridorExpr { expr, depth, nodes }))
    }
}

/// Takes ownership of an expression handed over by C.
///
/// # Safety
/// `e` is NULL or a pointer returned by a `corridor_expr_*` builder that has been neither
/// consumed nor freed.
unsafe fn take(e: *mut CorridorExpr, name: &str) -> Result<Box<CorridorExpr>, Failure> {
    if e.is_null() {
        return Err(Failure::null(name));
    }
    // SAFETY: non-NULL, and by the caller's contract a live `Box<CorridorExpr>` from
    // `Box::into_raw` (valid, aligned, initialised) that nothing else owns or borrows, so
    // taking it back is sound and happens once.
    Ok(unsafe { Box::from_raw(e) })
}

/// The constant `value` (finite).
#[no_mangle]
pub extern "C" fn corridor_expr_constant(value: f64) -> *mut CorridorExpr {
    guard_value(std::ptr::null_mut(), || {
        if !value.is_finite() {
            return Err(Failure::invalid(format!(
                "an expression constant must be finite, got {value}"
            )));
        }
        Ok(CorridorExpr::leaf(Expr::constant(value)))
    })
}

/// The state variable `variable` (a [`CorridorVariable`] code); NULL for an unknown code.
#[no_mangle]
pub extern "C" fn corridor_expr_variable(variable: u32) -> *mut CorridorExpr {
    guard_value(std::ptr::null_mut(), || {
        let v = code("variable", variable, &VARIABLES)?;
        Ok(CorridorExpr::leaf(Expr::Var(v)))
    })
}

/// `op(a)` for a [`CorridorUnaryOp`] code; consumes `a`. NULL (and the error recorded) for a
/// NULL operand, an unknown code or an expression beyond the size limits.
///
/// # Safety
/// `a` is NULL or an unconsumed expression from this library.
#[no_mangle]
pub unsafe extern "C" fn corridor_expr_unary(op: u32, a: *mut CorridorExpr) -> *mut CorridorExpr {
    guard_value(std::ptr::null_mut(), || {
        // SAFETY: forwarded from this function's contract.
        let a = unsafe { take(a, "a") }?;
        let op = code("unary operator", op, &UNARY)?;
        let size = CorridorExpr::grown(&[&a])?;
        Ok(CorridorExpr::boxed(Expr::Unary(op, Box::new(a.expr)), size))
    })
}

/// `op(a, b)` for a [`CorridorBinaryOp`] code; consumes `a` and `b`. NULL (and the error
/// recorded) for a NULL operand, an unknown code or an expression beyond the size limits.
///
/// # Safety
/// `a` and `b` are each NULL or an unconsumed expression from this library, and not the same
/// one.
#[no_mangle]
pub unsafe extern "C" fn corridor_expr_binary(
    op: u32,
    a: *mut CorridorExpr,
    b: *mut CorridorExpr,
) -> *mut CorridorExpr {
    guard_value(std::ptr::null_mut(), || {
        if !a.is_null() && a == b {
            // Taking the same box twice would free it twice: consume it once and refuse.
            // SAFETY: forwarded from this function's contract.
            drop(unsafe { take(a, "a") });
            return Err(Failure::invalid(
                "`a` and `b` are the same expression: each operand is consumed, build two",
            ));
        }
        // SAFETY: forwarded from this function's contract; `a != b`.
        let (a, b) = unsafe { (take(a, "a"), take(b, "b")) };
        let (a, b) = (a?, b?);
        let op = code("binary operator", op, &BINARY)?;
        let size = CorridorExpr::grown(&[&a, &b])?;
        let expr = Expr::Binary(op, Box::new(a.expr), Box::new(b.expr));
        Ok(CorridorExpr::boxed(expr, size))
    })
}

/// `a^n`; consumes `a`.
///
/// # Safety
/// `a` is NULL or an unconsumed expression from this library.
#[no_mangle]
pub unsafe extern "C" fn corridor_expr_powi(a: *mut CorridorExpr, n: i32) -> *mut CorridorExpr {
    guard_value(std::ptr::null_mut(), || {
        // SAFETY: forwarded from this function's contract.
        let a = unsafe { take(a, "a") }?;
        let size = CorridorExpr::grown(&[&a])?;
        Ok(CorridorExpr::boxed(a.expr.powi(n), size))
    })
}

/// Frees an expression that was not consumed (NULL is ignored).
///
/// # Safety
/// `e` is NULL or an unconsumed expression from this library; it must not be used after.
#[no_mangle]
pub unsafe extern "C" fn corridor_expr_free(e: *mut CorridorExpr) {
    guard(|| {
        if !e.is_null() {
            // SAFETY: forwarded from this function's contract.
            drop(unsafe { take(e, "e") }?);
        }
        Ok(())
    });
}

/// Runs `f` on the list behind `out`.
///
/// # Safety
/// `out` is NULL or the list pointer a constraint generator was given, during that call.
unsafe fn with_list(
    out: *mut CorridorConstraints,
    f: impl FnOnce(&mut Vec<Constraint>) -> Result<(), Failure>,
) -> crate::CorridorStatus {
    guard(|| {
        // SAFETY: by the caller's contract `out` is NULL or the live, aligned, initialised
        // list the library lent the generator for this call, and the library holds no other
        // reference to it while the generator runs.
        let list = unsafe { out.as_mut() }.ok_or_else(|| Failure::null("out"))?;
        f(&mut list.list)
    })
}

fn finite(values: &[(&str, f64)]) -> Result<(), Failure> {
    match values.iter().find(|(_, v)| !v.is_finite()) {
        Some((name, v)) => Err(Failure::invalid(format!(
            "`{name}` must be finite, got {v}"
        ))),
        None => Ok(()),
    }
}

/// Adds the half-plane `ax * x + ay * y <= b` (m).
///
/// # Safety
/// `out` is NULL or the list a constraint generator was given, during that call.
#[no_mangle]
pub unsafe extern "C" fn corridor_constraints_half_plane(
    out: *mut CorridorConstraints,
    ax: f64,
    ay: f64,
    b: f64,
) -> crate::CorridorStatus {
    // SAFETY: forwarded from this function's contract.
    unsafe {
        with_list(out, |list| {
            finite(&[("ax", ax), ("ay", ay), ("b", b)])?;
            list.push(Constraint::half_plane(ax, ay, b));
            Ok(())
        })
    }
}

/// Adds a keep-out circle of `radius` (m) around `(center_x, center_y)` (m).
///
/// # Safety
/// `out` is NULL or the list a constraint generator was given, during that call.
#[no_mangle]
pub unsafe extern "C" fn corridor_constraints_keep_out_circle(
    out: *mut CorridorConstraints,
    center_x: f64,
    center_y: f64,
    radius: f64,
) -> crate::CorridorStatus {
    // SAFETY: forwarded from this function's contract.
    unsafe {
        with_list(out, |list| {
            finite(&[
                ("center_x", center_x),
                ("center_y", center_y),
                ("radius", radius),
            ])?;
            list.push(Constraint::keep_out_circle(center_x, center_y, radius));
            Ok(())
        })
    }
}

/// Adds a stop line through `(line_x, line_y)` (m), perpendicular to `heading` (rad).
///
/// # Safety
/// `out` is NULL or the list a constraint generator was given, during that call.
#[no_mangle]
pub unsafe extern "C" fn corridor_constraints_stop_line(
    out: *mut CorridorConstraints,
    line_x: f64,
    line_y: f64,
    heading: f64,
) -> crate::CorridorStatus {
    // SAFETY: forwarded from this function's contract.
    unsafe {
        with_list(out, |list| {
            finite(&[("line_x", line_x), ("line_y", line_y), ("heading", heading)])?;
            list.push(Constraint::stop_line(line_x, line_y, heading));
            Ok(())
        })
    }
}

/// Adds "stay at least `gap` (m) behind the vehicle at `(lead_x, lead_y)` (m) travelling along
/// `heading` (rad)".
///
/// # Safety
/// `out` is NULL or the list a constraint generator was given, during that call.
#[no_mangle]
pub unsafe extern "C" fn corridor_constraints_min_gap_behind(
    out: *mut CorridorConstraints,
    lead_x: f64,
    lead_y: f64,
    heading: f64,
    gap: f64,
) -> crate::CorridorStatus {
    // SAFETY: forwarded from this function's contract.
    unsafe {
        with_list(out, |list| {
            finite(&[
                ("lead_x", lead_x),
                ("lead_y", lead_y),
                ("heading", heading),
                ("gap", gap),
            ])?;
            list.push(Constraint::min_gap_behind(lead_x, lead_y, heading, gap));
            Ok(())
        })
    }
}

/// Adds the constraint `g(z) <= 0`; consumes `g` (also on failure).
///
/// # Safety
/// `out` is NULL or the list a constraint generator was given, during that call; `g` is NULL
/// or an unconsumed expression from this library.
#[no_mangle]
pub unsafe extern "C" fn corridor_constraints_custom(
    out: *mut CorridorConstraints,
    g: *mut CorridorExpr,
) -> crate::CorridorStatus {
    // SAFETY: forwarded from this function's contract.
    let g = unsafe { take(g, "g") };
    // SAFETY: forwarded from this function's contract.
    unsafe {
        with_list(out, |list| {
            list.push(Constraint::custom(g?.expr));
            Ok(())
        })
    }
}
