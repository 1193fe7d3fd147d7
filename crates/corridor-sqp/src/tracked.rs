//! [`Tracked`]: a problem that remembers which evaluation is running, so a panic caught
//! around the whole solve can name the callback it came from.

use corridor_nlp::{Callback, EvalError, Evaluation, Nlp, SparsityPattern};

/// Forwards every call to `inner`; `running` is the evaluation in progress (`None` between
/// evaluations, so a panic then came from the SQP itself).
pub(crate) struct Tracked<'a> {
    inner: &'a mut dyn Nlp,
    running: Option<Evaluation>,
}

impl<'a> Tracked<'a> {
    pub(crate) fn new(inner: &'a mut dyn Nlp) -> Self {
        Self {
            inner,
            running: None,
        }
    }

    /// The callback a panic caught now came from: the evaluation in progress, or the solve.
    pub(crate) fn callback(&self) -> Callback {
        self.running.map_or(Callback::Solve, Callback::Evaluation)
    }

    fn around<T>(
        &mut self,
        what: Evaluation,
        f: impl FnOnce(&mut dyn Nlp) -> Result<T, EvalError>,
    ) -> Result<T, EvalError> {
        self.running = Some(what);
        let out = f(&mut *self.inner);
        self.running = None;
        out
    }
}

impl Nlp for Tracked<'_> {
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
        self.around(Evaluation::Objective, |n| n.objective(x))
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
