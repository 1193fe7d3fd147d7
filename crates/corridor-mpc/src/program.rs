//! Evaluation of the constraint expressions of `corridor-api` on any [`Scalar`].

use corridor_api::{BinaryOp, PostfixOp, UnaryOp};
use corridor_models::Scalar;

/// Evaluates a postfix program (from [`corridor_api::Expr::postfix`]) at the API state
/// `p = [x, y, psi, v]` on scalar type `S`: on `f64` it computes exactly what
/// [`corridor_api::evaluate_postfix`] computes; on the dual-number types of [`crate::ad`]
/// it gives exact derivatives.
///
/// `stack` is scratch space (cleared first); it does not allocate once its capacity reaches
/// [`stack_depth`] of the program. Returns `None` for a malformed program.
pub fn evaluate<S: Scalar>(ops: &[PostfixOp], p: &[S; 4], stack: &mut Vec<S>) -> Option<S> {
    stack.clear();
    for op in ops {
        let value = match *op {
            PostfixOp::Const(c) => S::constant(c),
            PostfixOp::Var(v) => p[v.index()],
            PostfixOp::Unary(f) => {
                let a = stack.pop()?;
                match f {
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
            PostfixOp::Powi(n) => stack.pop()?.powi(n),
            PostfixOp::Binary(f) => {
                let b = stack.pop()?;
                let a = stack.pop()?;
                match f {
                    BinaryOp::Add => a + b,
                    BinaryOp::Sub => a - b,
                    BinaryOp::Mul => a * b,
                    BinaryOp::Div => a / b,
                    BinaryOp::Atan2 => a.atan2(b),
                }
            }
        };
        stack.push(value);
    }
    let out = stack.pop()?;
    stack.is_empty().then_some(out)
}

/// The largest stack the program needs when evaluated by [`evaluate`].
pub fn stack_depth(ops: &[PostfixOp]) -> usize {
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
