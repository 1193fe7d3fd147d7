//! A small expression type over the state variables: what `constraint_generator` returns is
//! data the planner can differentiate exactly.

use crate::error::ExprError;
use crate::scalar::ExprScalar;
use crate::State;
use std::ops::{Add, Div, Mul, Neg, Sub};

/// Largest number of nodes accepted in one expression.
pub const MAX_EXPR_NODES: usize = 4096;
/// Deepest nesting accepted in one expression.
pub const MAX_EXPR_DEPTH: usize = 256;

/// A state variable of `z = [x, y, psi, v]`; its discriminant is its index in that order.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "lowercase"))]
pub enum StateVar {
    /// Position `x`, m.
    X = 0,
    /// Position `y`, m.
    Y = 1,
    /// Heading `psi`, rad.
    Psi = 2,
    /// Speed `v`, m/s.
    V = 3,
}

impl StateVar {
    /// Index of the variable in `[x, y, psi, v]`.
    pub const fn index(self) -> usize {
        self as usize
    }

    /// The variable's value in `z`.
    pub const fn of(self, z: &State) -> f64 {
        match self {
            StateVar::X => z.x,
            StateVar::Y => z.y,
            StateVar::Psi => z.psi,
            StateVar::V => z.v,
        }
    }
}

/// Functions of one argument.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "lowercase"))]
pub enum UnaryOp {
    /// `-a`
    Neg,
    /// `sqrt(a)`
    Sqrt,
    /// `sin(a)`, radians
    Sin,
    /// `cos(a)`, radians
    Cos,
    /// `tan(a)`, radians
    Tan,
    /// `atan(a)`, radians
    Atan,
    /// `exp(a)`
    Exp,
    /// natural logarithm `ln(a)`
    Ln,
    /// `tanh(a)`
    Tanh,
}

impl UnaryOp {
    /// Applies the function to `a` (an `f64`, or any [`ExprScalar`]).
    pub fn apply<S: ExprScalar>(self, a: S) -> S {
        match self {
            UnaryOp::Neg => -a,
            UnaryOp::Sqrt => a.sqrt(),
            UnaryOp::Sin => a.sin(),
            UnaryOp::Cos => a.cos(),
            UnaryOp::Tan => a.tan(),
            UnaryOp::Atan => a.atan(),
            UnaryOp::Exp => a.exp(),
            UnaryOp::Ln => a.ln(),
            UnaryOp::Tanh => a.tanh(),
        }
    }
}

/// Functions of two arguments.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "lowercase"))]
pub enum BinaryOp {
    /// `a + b`
    Add,
    /// `a - b`
    Sub,
    /// `a * b`
    Mul,
    /// `a / b`
    Div,
    /// `atan2(a, b)`: the angle of the point `(b, a)`, radians (as `f64::atan2`).
    Atan2,
}

impl BinaryOp {
    /// Applies the function to `(a, b)` (`f64`s, or any [`ExprScalar`]).
    pub fn apply<S: ExprScalar>(self, a: S, b: S) -> S {
        match self {
            BinaryOp::Add => a + b,
            BinaryOp::Sub => a - b,
            BinaryOp::Mul => a * b,
            BinaryOp::Div => a / b,
            BinaryOp::Atan2 => a.atan2(b),
        }
    }
}

/// An expression over the state variables `x, y, psi, v` and constants.
///
/// Build it with the constructors and the usual operators (`+ - * /` with other expressions
/// or with `f64`) and methods (`powi`, `sqrt`, `sin`, …). No derivative is ever written by
/// hand: the planner differentiates the expression exactly.
///
/// ```
/// use corridor_api::{Expr, State};
/// // atan2(y, x) * v - sin(psi)
/// let g = Expr::y().atan2(Expr::x()) * Expr::v() - Expr::psi().sin();
/// let z = State::new(1.0, 1.0, 0.0, 2.0);
/// assert!((g.evaluate(&z) - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
/// ```
#[derive(Clone, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "lowercase"))]
pub enum Expr {
    /// A constant.
    Const(f64),
    /// A state variable.
    Var(StateVar),
    /// A function of one argument.
    Unary(UnaryOp, Box<Expr>),
    /// A function of two arguments.
    Binary(BinaryOp, Box<Expr>, Box<Expr>),
    /// An integer power `a^n`.
    Powi(Box<Expr>, i32),
}

/// One instruction of an expression in postfix order (see [`Expr::postfix`]): evaluating the
/// instructions left to right on a value stack computes the expression.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PostfixOp {
    /// Push a constant.
    Const(f64),
    /// Push a state variable.
    Var(StateVar),
    /// Pop one value, push the function of it.
    Unary(UnaryOp),
    /// Pop `b`, then `a`, push the function of `(a, b)`.
    Binary(BinaryOp),
    /// Pop one value, push its integer power.
    Powi(i32),
}

impl Expr {
    /// The state variable `x` (m).
    pub const fn x() -> Self {
        Expr::Var(StateVar::X)
    }
    /// The state variable `y` (m).
    pub const fn y() -> Self {
        Expr::Var(StateVar::Y)
    }
    /// The state variable `psi` (rad).
    pub const fn psi() -> Self {
        Expr::Var(StateVar::Psi)
    }
    /// The state variable `v` (m/s).
    pub const fn v() -> Self {
        Expr::Var(StateVar::V)
    }
    /// A constant.
    pub const fn constant(c: f64) -> Self {
        Expr::Const(c)
    }

    fn unary(self, op: UnaryOp) -> Self {
        Expr::Unary(op, Box::new(self))
    }
    /// `sqrt(self)`
    pub fn sqrt(self) -> Self {
        self.unary(UnaryOp::Sqrt)
    }
    /// `sin(self)`
    pub fn sin(self) -> Self {
        self.unary(UnaryOp::Sin)
    }
    /// `cos(self)`
    pub fn cos(self) -> Self {
        self.unary(UnaryOp::Cos)
    }
    /// `tan(self)`
    pub fn tan(self) -> Self {
        self.unary(UnaryOp::Tan)
    }
    /// `atan(self)`
    pub fn atan(self) -> Self {
        self.unary(UnaryOp::Atan)
    }
    /// `exp(self)`
    pub fn exp(self) -> Self {
        self.unary(UnaryOp::Exp)
    }
    /// `ln(self)`
    pub fn ln(self) -> Self {
        self.unary(UnaryOp::Ln)
    }
    /// `tanh(self)`
    pub fn tanh(self) -> Self {
        self.unary(UnaryOp::Tanh)
    }
    /// `self^n`
    pub fn powi(self, n: i32) -> Self {
        Expr::Powi(Box::new(self), n)
    }
    /// `atan2(self, other)`: the angle of the point `(other, self)`.
    pub fn atan2(self, other: impl Into<Expr>) -> Self {
        Expr::Binary(BinaryOp::Atan2, Box::new(self), Box::new(other.into()))
    }

    /// The expression in postfix order, validated: constants finite, at most
    /// [`MAX_EXPR_NODES`] nodes, nesting at most [`MAX_EXPR_DEPTH`]. Iterative, so a deep
    /// expression is refused rather than overflowing the stack.
    ///
    /// # Errors
    /// [`ExprError::NonFiniteConstant`], [`ExprError::TooLarge`] or [`ExprError::TooDeep`].
    pub fn postfix(&self) -> Result<Vec<PostfixOp>, ExprError> {
        let mut out = Vec::new();
        self.postfix_into(&mut out)?;
        Ok(out)
    }

    /// As [`Expr::postfix`], appending to `out` (which is left unchanged on error).
    ///
    /// # Errors
    /// As [`Expr::postfix`].
    pub fn postfix_into(&self, out: &mut Vec<PostfixOp>) -> Result<(), ExprError> {
        let start = out.len();
        // (node, children already pushed?, depth of the node)
        let mut stack: Vec<(&Expr, bool, usize)> = vec![(self, false, 1)];
        let result = (|| {
            while let Some((node, expanded, depth)) = stack.pop() {
                if out.len() - start >= MAX_EXPR_NODES {
                    return Err(ExprError::TooLarge {
                        max: MAX_EXPR_NODES,
                    });
                }
                if depth > MAX_EXPR_DEPTH {
                    return Err(ExprError::TooDeep {
                        max: MAX_EXPR_DEPTH,
                    });
                }
                match node {
                    Expr::Const(c) => {
                        if !c.is_finite() {
                            return Err(ExprError::NonFiniteConstant { value: *c });
                        }
                        out.push(PostfixOp::Const(*c));
                    }
                    Expr::Var(v) => out.push(PostfixOp::Var(*v)),
                    Expr::Unary(op, a) => {
                        if expanded {
                            out.push(PostfixOp::Unary(*op));
                        } else {
                            stack.push((node, true, depth));
                            stack.push((a, false, depth + 1));
                        }
                    }
                    Expr::Powi(a, n) => {
                        if expanded {
                            out.push(PostfixOp::Powi(*n));
                        } else {
                            stack.push((node, true, depth));
                            stack.push((a, false, depth + 1));
                        }
                    }
                    Expr::Binary(op, a, b) => {
                        if expanded {
                            out.push(PostfixOp::Binary(*op));
                        } else {
                            stack.push((node, true, depth));
                            stack.push((b, false, depth + 1));
                            stack.push((a, false, depth + 1));
                        }
                    }
                }
            }
            Ok(())
        })();
        if result.is_err() {
            out.truncate(start);
        }
        result
    }

    /// Checks the expression (see [`Expr::postfix`]).
    ///
    /// # Errors
    /// As [`Expr::postfix`].
    pub fn validate(&self) -> Result<(), ExprError> {
        self.postfix().map(drop)
    }

    /// The value at state `z`. An invalid expression (see [`Expr::validate`]) evaluates to NaN.
    pub fn evaluate(&self, z: &State) -> f64 {
        match self.postfix() {
            Ok(ops) => evaluate_postfix(&ops, z),
            Err(_) => f64::NAN,
        }
    }
}

/// Evaluates postfix instructions (from [`Expr::postfix`]) at state `z`.
/// Returns NaN if the instructions are not a well-formed expression.
pub fn evaluate_postfix(ops: &[PostfixOp], z: &State) -> f64 {
    let mut stack: Vec<f64> = Vec::with_capacity(16);
    evaluate_postfix_with(ops, &[z.x, z.y, z.psi, z.v], &mut stack).unwrap_or(f64::NAN)
}

/// Evaluates postfix instructions (from [`Expr::postfix`]) at the state `p = [x, y, psi, v]`
/// on the scalar type `S`: on `f64` this is [`evaluate_postfix`]; on a number type carrying
/// derivatives it gives the expression's exact derivatives.
///
/// `stack` is scratch space (cleared first); it does not allocate once its capacity reaches
/// [`postfix_stack_depth`] of the instructions. Returns `None` if the instructions are not a
/// well-formed expression.
pub fn evaluate_postfix_with<S: ExprScalar>(
    ops: &[PostfixOp],
    p: &[S; 4],
    stack: &mut Vec<S>,
) -> Option<S> {
    stack.clear();
    for op in ops {
        let value = match *op {
            PostfixOp::Const(c) => S::constant(c),
            PostfixOp::Var(v) => p[v.index()],
            PostfixOp::Unary(f) => f.apply(stack.pop()?),
            PostfixOp::Powi(n) => stack.pop()?.powi(n),
            PostfixOp::Binary(f) => {
                let b = stack.pop()?;
                let a = stack.pop()?;
                f.apply(a, b)
            }
        };
        stack.push(value);
    }
    let out = stack.pop()?;
    stack.is_empty().then_some(out)
}

/// The largest stack [`evaluate_postfix_with`] needs for the instructions.
pub fn postfix_stack_depth(ops: &[PostfixOp]) -> usize {
    let (mut depth, mut max) = (0usize, 0usize);
    for op in ops {
        match op {
            PostfixOp::Const(_) | PostfixOp::Var(_) => depth += 1,
            PostfixOp::Unary(_) | PostfixOp::Powi(_) => {}
            PostfixOp::Binary(_) => depth = depth.saturating_sub(1),
        }
        max = max.max(depth);
    }
    max
}

/// Dropping is iterative: an expression nested far deeper than [`MAX_EXPR_DEPTH`] (refused by
/// validation, but still built and handed over by higher-level software) is freed without
/// overflowing the stack, which the derived recursive drop would do at ~10⁵ levels.
impl Drop for Expr {
    fn drop(&mut self) {
        fn has_grandchildren(e: &Expr) -> bool {
            let deep = |c: &Expr| !matches!(c, Expr::Const(_) | Expr::Var(_));
            match e {
                Expr::Const(_) | Expr::Var(_) => false,
                Expr::Unary(_, a) | Expr::Powi(a, _) => deep(a),
                Expr::Binary(_, a, b) => deep(a) || deep(b),
            }
        }
        // Moves the children's contents out (leaving leaves in their boxes) onto `stack`.
        fn detach(e: &mut Expr, stack: &mut Vec<Expr>) {
            let mut take = |c: &mut Box<Expr>| {
                if !matches!(**c, Expr::Const(_) | Expr::Var(_)) {
                    stack.push(std::mem::replace(&mut **c, Expr::Const(0.0)));
                }
            };
            match e {
                Expr::Const(_) | Expr::Var(_) => {}
                Expr::Unary(_, a) | Expr::Powi(a, _) => take(a),
                Expr::Binary(_, a, b) => {
                    take(a);
                    take(b);
                }
            }
        }
        if !has_grandchildren(self) {
            return; // shallow: the fields' own drops are bounded
        }
        let mut stack = Vec::new();
        detach(self, &mut stack);
        while let Some(mut node) = stack.pop() {
            detach(&mut node, &mut stack);
            // `node` now has only leaf children: its drop is shallow.
        }
    }
}

impl From<f64> for Expr {
    fn from(c: f64) -> Self {
        Expr::Const(c)
    }
}

impl From<StateVar> for Expr {
    fn from(v: StateVar) -> Self {
        Expr::Var(v)
    }
}

impl Neg for Expr {
    type Output = Expr;
    fn neg(self) -> Expr {
        self.unary(UnaryOp::Neg)
    }
}

macro_rules! binary_operator {
    ($trait:ident, $method:ident, $op:expr) => {
        impl<R: Into<Expr>> $trait<R> for Expr {
            type Output = Expr;
            fn $method(self, rhs: R) -> Expr {
                Expr::Binary($op, Box::new(self), Box::new(rhs.into()))
            }
        }
        impl $trait<Expr> for f64 {
            type Output = Expr;
            fn $method(self, rhs: Expr) -> Expr {
                Expr::Binary($op, Box::new(Expr::Const(self)), Box::new(rhs))
            }
        }
    };
}

binary_operator!(Add, add, BinaryOp::Add);
binary_operator!(Sub, sub, BinaryOp::Sub);
binary_operator!(Mul, mul, BinaryOp::Mul);
binary_operator!(Div, div, BinaryOp::Div);

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn operators_build_the_expected_values() {
        let z = State::new(3.0, 4.0, 0.5, 2.0);
        let e = (Expr::x().powi(2) + Expr::y().powi(2)).sqrt() * 2.0 - 1.0 / Expr::v()
            + (-Expr::psi()).tanh();
        let expect = 5.0 * 2.0 - 0.5 + (-0.5f64).tanh();
        assert!((e.evaluate(&z) - expect).abs() < 1e-12);
        let f = Expr::psi().cos().exp().ln() + Expr::x().atan() + Expr::y().tan() + Expr::x().sin();
        let expect = 0.5f64.cos() + 3f64.atan() + 4f64.tan() + 3f64.sin();
        assert!((f.evaluate(&z) - expect).abs() < 1e-12);
    }

    #[test]
    fn invalid_expressions_are_refused_not_overflowed() {
        assert!(matches!(
            (Expr::x() + f64::NAN).validate(),
            Err(ExprError::NonFiniteConstant { .. })
        ));
        let mut deep = Expr::x();
        for _ in 0..(MAX_EXPR_DEPTH + 10) {
            deep = deep.sin();
        }
        assert!(matches!(deep.validate(), Err(ExprError::TooDeep { .. })));
        assert!(deep.evaluate(&State::default()).is_nan());
        // A balanced tree: shallow (depth 14) but with 2^14 - 1 nodes.
        let mut wide = Expr::x();
        for _ in 0..13 {
            wide = wide.clone() + wide;
        }
        assert!(matches!(wide.validate(), Err(ExprError::TooLarge { .. })));
    }

    #[test]
    fn malformed_postfix_is_nan() {
        assert!(evaluate_postfix(&[PostfixOp::Binary(BinaryOp::Add)], &State::default()).is_nan());
        assert!(evaluate_postfix(
            &[PostfixOp::Const(1.0), PostfixOp::Const(2.0)],
            &State::default()
        )
        .is_nan());
        assert!(evaluate_postfix(&[], &State::default()).is_nan());
    }

    fn arb_expr() -> impl Strategy<Value = Expr> {
        let leaf = prop_oneof![
            (-10.0f64..10.0).prop_map(Expr::Const),
            Just(Expr::x()),
            Just(Expr::y()),
            Just(Expr::psi()),
            Just(Expr::v()),
        ];
        leaf.prop_recursive(5, 32, 2, |inner| {
            prop_oneof![
                (inner.clone(), inner.clone()).prop_map(|(a, b)| a + b),
                (inner.clone(), inner.clone()).prop_map(|(a, b)| a * b),
                (inner.clone(), inner.clone()).prop_map(|(a, b)| a - b),
                inner.clone().prop_map(|a| a.sin()),
                inner.clone().prop_map(|a| a.powi(2)),
            ]
        })
    }

    fn eval_tree(e: &Expr, z: &State) -> f64 {
        match e {
            Expr::Const(c) => *c,
            Expr::Var(v) => v.of(z),
            Expr::Unary(op, a) => op.apply(eval_tree(a, z)),
            Expr::Powi(a, n) => eval_tree(a, z).powi(*n),
            Expr::Binary(op, a, b) => op.apply(eval_tree(a, z), eval_tree(b, z)),
        }
    }

    proptest! {
        #[test]
        fn postfix_evaluation_matches_the_tree(e in arb_expr(), x in -5.0f64..5.0, y in -5.0f64..5.0) {
            let z = State::new(x, y, 0.3, 1.5);
            let a = e.evaluate(&z);
            let b = eval_tree(&e, &z);
            prop_assert!(a == b || (a.is_nan() && b.is_nan()), "{a} vs {b}");
        }
    }
}
