//! [`Hooked`]: an [`Nlp`] that forwards every call to another one and runs a hook around each
//! evaluation (timing, injected faults, artificial slowness), so wrappers do not forward the
//! trait by hand.

use crate::{EvalError, Nlp, SparsityPattern};
use std::time::{Duration, Instant};

/// One of the five evaluations of an [`Nlp`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Evaluation {
    /// [`Nlp::objective`].
    Objective,
    /// [`Nlp::objective_gradient`].
    Gradient,
    /// [`Nlp::constraints`].
    Constraints,
    /// [`Nlp::jacobian_values`].
    Jacobian,
    /// [`Nlp::hessian_values`].
    Hessian,
}

impl Evaluation {
    /// The name used in [`EvalError::what`] (`"objective"`, `"gradient"`, …).
    pub fn name(self) -> &'static str {
        match self {
            Evaluation::Objective => "objective",
            Evaluation::Gradient => "gradient",
            Evaluation::Constraints => "constraints",
            Evaluation::Jacobian => "jacobian",
            Evaluation::Hessian => "hessian",
        }
    }
}

/// What a [`Hooked`] problem does around each evaluation of the problem it wraps. Every
/// method has a do-nothing default; sizes, bounds, the start point and the patterns are
/// always forwarded untouched.
pub trait EvalHook {
    /// Runs before evaluation `what`. `Err` fails the evaluation with that error without
    /// calling the inner problem; a panic here is a panicking evaluation.
    ///
    /// # Errors
    /// The error the evaluation should fail with.
    fn before(&mut self, what: Evaluation) -> Result<(), EvalError> {
        let _ = what;
        Ok(())
    }

    /// Runs after evaluation `what` of the inner problem (whatever its result), with its wall time.
    fn after(&mut self, what: Evaluation, elapsed: Duration) {
        let _ = (what, elapsed);
    }

    /// The objective value to return in place of the inner problem's `f` (default: `f`).
    fn objective_value(&mut self, f: f64) -> f64 {
        f
    }
}

/// An [`Nlp`] that is `inner` with `hook` run around each evaluation.
///
/// ```
/// use corridor_nlp::{EvalHook, Evaluation, Hooked};
/// # use corridor_nlp::Nlp;
/// # fn demo(problem: impl Nlp) {
/// /// Counts the Hessian evaluations.
/// #[derive(Default)]
/// struct Count(usize);
/// impl EvalHook for Count {
///     fn before(&mut self, what: Evaluation) -> Result<(), corridor_nlp::EvalError> {
///         self.0 += usize::from(what == Evaluation::Hessian);
///         Ok(())
///     }
/// }
/// let counted = Hooked::new(problem, Count::default());
/// # }
/// ```
#[derive(Clone, Debug, Default)]
pub struct Hooked<N, H> {
    /// The problem every call is forwarded to.
    pub inner: N,
    /// What runs around each evaluation.
    pub hook: H,
}

impl<N: Nlp, H: EvalHook> Hooked<N, H> {
    /// `inner` with `hook` around its evaluations.
    pub fn new(inner: N, hook: H) -> Self {
        Self { inner, hook }
    }

    fn around<T>(
        &mut self,
        what: Evaluation,
        f: impl FnOnce(&mut N) -> Result<T, EvalError>,
    ) -> Result<T, EvalError> {
        self.hook.before(what)?;
        let started = Instant::now();
        let out = f(&mut self.inner);
        self.hook.after(what, started.elapsed());
        out
    }
}

impl<N: Nlp, H: EvalHook> Nlp for Hooked<N, H> {
    fn num_variables(&self) -> usize {
        self.inner.num_variables()
    }
    fn num_constraints(&self) -> usize {
        self.inner.num_constraints()
    }
    fn variable_bounds(&self, lower: &mut [f64], upper: &mut [f64]) {
        self.inner.variable_bounds(lower, upper)
    }
    fn constraint_bounds(&self, lower: &mut [f64], upper: &mut [f64]) {
        self.inner.constraint_bounds(lower, upper)
    }
    fn initial_point(&self, x: &mut [f64]) {
        self.inner.initial_point(x)
    }
    fn objective(&mut self, x: &[f64]) -> Result<f64, EvalError> {
        let f = self.around(Evaluation::Objective, |n| n.objective(x))?;
        Ok(self.hook.objective_value(f))
    }
    fn objective_gradient(&mut self, x: &[f64], grad: &mut [f64]) -> Result<(), EvalError> {
        self.around(Evaluation::Gradient, |n| n.objective_gradient(x, grad))
    }
    fn constraints(&mut self, x: &[f64], g: &mut [f64]) -> Result<(), EvalError> {
        self.around(Evaluation::Constraints, |n| n.constraints(x, g))
    }
    fn jacobian_pattern(&self) -> &SparsityPattern {
        self.inner.jacobian_pattern()
    }
    fn jacobian_values(&mut self, x: &[f64], values: &mut [f64]) -> Result<(), EvalError> {
        self.around(Evaluation::Jacobian, |n| n.jacobian_values(x, values))
    }
    fn hessian_pattern(&self) -> &SparsityPattern {
        self.inner.hessian_pattern()
    }
    fn hessian_values(
        &mut self,
        x: &[f64],
        sigma: f64,
        lambda: &[f64],
        values: &mut [f64],
    ) -> Result<(), EvalError> {
        self.around(Evaluation::Hessian, |n| {
            n.hessian_values(x, sigma, lambda, values)
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `f(x) = x²` with one constraint `g(x) = x`.
    struct Square {
        jac: SparsityPattern,
        hess: SparsityPattern,
    }

    impl Square {
        fn new() -> Self {
            Self {
                jac: SparsityPattern::try_new(1, 1, vec![0], vec![0]).unwrap(),
                hess: SparsityPattern::try_new_lower(1, vec![0], vec![0]).unwrap(),
            }
        }
    }

    impl Nlp for Square {
        fn num_variables(&self) -> usize {
            1
        }
        fn num_constraints(&self) -> usize {
            1
        }
        fn variable_bounds(&self, lower: &mut [f64], upper: &mut [f64]) {
            lower[0] = -1.0;
            upper[0] = 2.0;
        }
        fn constraint_bounds(&self, lower: &mut [f64], upper: &mut [f64]) {
            lower[0] = 0.0;
            upper[0] = 1.0;
        }
        fn initial_point(&self, x: &mut [f64]) {
            x[0] = 0.5;
        }
        fn objective(&mut self, x: &[f64]) -> Result<f64, EvalError> {
            Ok(x[0] * x[0])
        }
        fn objective_gradient(&mut self, x: &[f64], grad: &mut [f64]) -> Result<(), EvalError> {
            grad[0] = 2.0 * x[0];
            Ok(())
        }
        fn constraints(&mut self, x: &[f64], g: &mut [f64]) -> Result<(), EvalError> {
            g[0] = x[0];
            Ok(())
        }
        fn jacobian_pattern(&self) -> &SparsityPattern {
            &self.jac
        }
        fn jacobian_values(&mut self, _: &[f64], values: &mut [f64]) -> Result<(), EvalError> {
            values[0] = 1.0;
            Ok(())
        }
        fn hessian_pattern(&self) -> &SparsityPattern {
            &self.hess
        }
        fn hessian_values(
            &mut self,
            _: &[f64],
            sigma: f64,
            _: &[f64],
            values: &mut [f64],
        ) -> Result<(), EvalError> {
            values[0] = 2.0 * sigma;
            Ok(())
        }
    }

    #[derive(Default)]
    struct Log {
        before: Vec<Evaluation>,
        after: Vec<Evaluation>,
        fail: Option<Evaluation>,
    }

    impl EvalHook for Log {
        fn before(&mut self, what: Evaluation) -> Result<(), EvalError> {
            self.before.push(what);
            if self.fail == Some(what) {
                return Err(EvalError::new(what.name(), "injected"));
            }
            Ok(())
        }
        fn after(&mut self, what: Evaluation, _: Duration) {
            self.after.push(what);
        }
        fn objective_value(&mut self, f: f64) -> f64 {
            f + 100.0
        }
    }

    #[test]
    fn forwards_everything_and_hooks_each_evaluation() {
        let mut h = Hooked::new(Square::new(), Log::default());
        assert_eq!((h.num_variables(), h.num_constraints()), (1, 1));
        let (mut l, mut u) = ([0.0], [0.0]);
        h.variable_bounds(&mut l, &mut u);
        assert_eq!((l, u), ([-1.0], [2.0]));
        h.constraint_bounds(&mut l, &mut u);
        assert_eq!((l, u), ([0.0], [1.0]));
        let mut x = [0.0];
        h.initial_point(&mut x);
        assert_eq!(x, [0.5]);
        assert_eq!(h.jacobian_pattern().nnz(), 1);
        assert_eq!(h.hessian_pattern().nnz(), 1);
        assert!(h.hook.before.is_empty(), "no hook outside the evaluations");
        let x = [3.0];
        assert_eq!(h.objective(&x).unwrap(), 109.0);
        let mut v = [0.0];
        h.objective_gradient(&x, &mut v).unwrap();
        assert_eq!(v, [6.0]);
        h.constraints(&x, &mut v).unwrap();
        assert_eq!(v, [3.0]);
        h.jacobian_values(&x, &mut v).unwrap();
        assert_eq!(v, [1.0]);
        h.hessian_values(&x, 0.5, &[0.0], &mut v).unwrap();
        assert_eq!(v, [1.0]);
        use Evaluation::*;
        let all = vec![Objective, Gradient, Constraints, Jacobian, Hessian];
        assert_eq!(h.hook.before, all);
        assert_eq!(h.hook.after, all);
        // A failing `before` skips the inner evaluation and `after`.
        h.hook.fail = Some(Jacobian);
        let e = h.jacobian_values(&x, &mut v).unwrap_err();
        assert_eq!(e.what, "jacobian");
        assert_eq!(h.hook.after.len(), 5);
    }
}
