//! The number type the expression interpreter runs on.

use std::ops::{Add, Div, Mul, Neg, Sub};

/// The operations [`evaluate_postfix_with`](crate::evaluate_postfix_with) needs of a scalar:
/// arithmetic, constants, the functions of [`UnaryOp`](crate::UnaryOp) and
/// [`BinaryOp`](crate::BinaryOp), integer powers. Implemented here for `f64`; a number type
/// that carries derivatives (the planner's dual numbers) implements it to differentiate
/// constraint expressions exactly, so one interpreter serves values and derivatives.
pub trait ExprScalar:
    Copy
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
{
    /// A constant (all derivatives zero).
    fn constant(c: f64) -> Self;
    /// `sqrt(self)`.
    fn sqrt(self) -> Self;
    /// `sin(self)`, radians.
    fn sin(self) -> Self;
    /// `cos(self)`, radians.
    fn cos(self) -> Self;
    /// `tan(self)`, radians.
    fn tan(self) -> Self;
    /// `atan(self)`, radians.
    fn atan(self) -> Self;
    /// `exp(self)`.
    fn exp(self) -> Self;
    /// Natural logarithm.
    fn ln(self) -> Self;
    /// `tanh(self)`.
    fn tanh(self) -> Self;
    /// `self^n` for an integer `n`.
    fn powi(self, n: i32) -> Self;
    /// `atan2(self, x)`: the angle of the point `(x, self)`, radians, as `f64::atan2`.
    fn atan2(self, x: Self) -> Self;
}

impl ExprScalar for f64 {
    #[inline]
    fn constant(c: f64) -> Self {
        c
    }
    #[inline]
    fn sqrt(self) -> Self {
        f64::sqrt(self)
    }
    #[inline]
    fn sin(self) -> Self {
        f64::sin(self)
    }
    #[inline]
    fn cos(self) -> Self {
        f64::cos(self)
    }
    #[inline]
    fn tan(self) -> Self {
        f64::tan(self)
    }
    #[inline]
    fn atan(self) -> Self {
        f64::atan(self)
    }
    #[inline]
    fn exp(self) -> Self {
        f64::exp(self)
    }
    #[inline]
    fn ln(self) -> Self {
        f64::ln(self)
    }
    #[inline]
    fn tanh(self) -> Self {
        f64::tanh(self)
    }
    #[inline]
    fn powi(self, n: i32) -> Self {
        f64::powi(self, n)
    }
    #[inline]
    fn atan2(self, x: Self) -> Self {
        f64::atan2(self, x)
    }
}
