//! The test problems (feature `problems`): HS071, Rosenbrock, an infeasible problem.

use corridor_nlp::{EvalError, Nlp, SparsityPattern};

/// Hock–Schittkowski problem 71:
/// `min x1 x4 (x1 + x2 + x3) + x3` s.t. `x1 x2 x3 x4 >= 25`, `sum x_i^2 = 40`, `1 <= x <= 5`,
/// from `x0 = (1, 5, 5, 1)`. Optimum `f* = 17.0140173` at `(1, 4.743, 3.821, 1.379)`.
#[derive(Clone, Debug)]
pub struct Hs071 {
    jac: SparsityPattern,
    hess: SparsityPattern,
    /// Starting point (a warm start overwrites it with a previous solution).
    pub start: [f64; 4],
}

/// HS071's optimal objective.
pub const HS071_F: f64 = 17.014_017_3;
/// HS071's optimal point.
pub const HS071_X: [f64; 4] = [1.0, 4.742_999_64, 3.821_149_98, 1.379_408_29];

impl Default for Hs071 {
    fn default() -> Self {
        let (mut hr, mut hc) = (Vec::new(), Vec::new());
        for r in 0..4 {
            for c in 0..=r {
                hr.push(r);
                hc.push(c);
            }
        }
        Self {
            jac: SparsityPattern::try_new(
                2,
                4,
                vec![0, 0, 0, 0, 1, 1, 1, 1],
                vec![0, 1, 2, 3, 0, 1, 2, 3],
            )
            .expect("valid pattern"),
            hess: SparsityPattern::try_new_lower(4, hr, hc).expect("valid pattern"),
            start: [1.0, 5.0, 5.0, 1.0],
        }
    }
}

impl Hs071 {
    /// HS071 started at `x` (for a warm start from a previous solution).
    pub fn starting_at(x: &[f64]) -> Self {
        let mut p = Self::default();
        p.start.copy_from_slice(x);
        p
    }
}

impl Nlp for Hs071 {
    fn num_variables(&self) -> usize {
        4
    }
    fn num_constraints(&self) -> usize {
        2
    }
    fn variable_bounds(&self, lower: &mut [f64], upper: &mut [f64]) {
        lower.fill(1.0);
        upper.fill(5.0);
    }
    fn constraint_bounds(&self, lower: &mut [f64], upper: &mut [f64]) {
        lower.copy_from_slice(&[25.0, 40.0]);
        upper.copy_from_slice(&[f64::INFINITY, 40.0]);
    }
    fn initial_point(&self, x: &mut [f64]) {
        x.copy_from_slice(&self.start);
    }
    fn objective(&mut self, x: &[f64]) -> Result<f64, EvalError> {
        Ok(x[0] * x[3] * (x[0] + x[1] + x[2]) + x[2])
    }
    fn objective_gradient(&mut self, x: &[f64], g: &mut [f64]) -> Result<(), EvalError> {
        g[0] = x[0] * x[3] + x[3] * (x[0] + x[1] + x[2]);
        g[1] = x[0] * x[3];
        g[2] = x[0] * x[3] + 1.0;
        g[3] = x[0] * (x[0] + x[1] + x[2]);
        Ok(())
    }
    fn constraints(&mut self, x: &[f64], g: &mut [f64]) -> Result<(), EvalError> {
        g[0] = x[0] * x[1] * x[2] * x[3];
        g[1] = x.iter().map(|v| v * v).sum();
        Ok(())
    }
    fn jacobian_pattern(&self) -> &SparsityPattern {
        &self.jac
    }
    fn jacobian_values(&mut self, x: &[f64], v: &mut [f64]) -> Result<(), EvalError> {
        v.copy_from_slice(&[
            x[1] * x[2] * x[3],
            x[0] * x[2] * x[3],
            x[0] * x[1] * x[3],
            x[0] * x[1] * x[2],
            2.0 * x[0],
            2.0 * x[1],
            2.0 * x[2],
            2.0 * x[3],
        ]);
        Ok(())
    }
    fn hessian_pattern(&self) -> &SparsityPattern {
        &self.hess
    }
    fn hessian_values(
        &mut self,
        x: &[f64],
        s: f64,
        l: &[f64],
        v: &mut [f64],
    ) -> Result<(), EvalError> {
        // Lower triangle row by row: (0,0) (1,0) (1,1) (2,0) (2,1) (2,2) (3,0) (3,1) (3,2) (3,3).
        v.copy_from_slice(&[
            s * 2.0 * x[3] + l[1] * 2.0,
            s * x[3] + l[0] * x[2] * x[3],
            l[1] * 2.0,
            s * x[3] + l[0] * x[1] * x[3],
            l[0] * x[0] * x[3],
            l[1] * 2.0,
            s * (2.0 * x[0] + x[1] + x[2]) + l[0] * x[1] * x[2],
            s * x[0] + l[0] * x[0] * x[2],
            s * x[0] + l[0] * x[0] * x[1],
            l[1] * 2.0,
        ]);
        Ok(())
    }
}

/// The Rosenbrock function `100 (x2 - x1^2)^2 + (1 - x1)^2`, unconstrained, from (-1.2, 1).
#[derive(Clone, Debug)]
pub struct Rosenbrock {
    jac: SparsityPattern,
    hess: SparsityPattern,
}

impl Default for Rosenbrock {
    fn default() -> Self {
        Self {
            jac: SparsityPattern::empty(0, 2),
            hess: SparsityPattern::try_new_lower(2, vec![0, 1, 1], vec![0, 0, 1])
                .expect("valid pattern"),
        }
    }
}

impl Nlp for Rosenbrock {
    fn num_variables(&self) -> usize {
        2
    }
    fn num_constraints(&self) -> usize {
        0
    }
    fn variable_bounds(&self, lower: &mut [f64], upper: &mut [f64]) {
        lower.fill(f64::NEG_INFINITY);
        upper.fill(f64::INFINITY);
    }
    fn constraint_bounds(&self, _: &mut [f64], _: &mut [f64]) {}
    fn initial_point(&self, x: &mut [f64]) {
        x.copy_from_slice(&[-1.2, 1.0]);
    }
    fn objective(&mut self, x: &[f64]) -> Result<f64, EvalError> {
        Ok(100.0 * (x[1] - x[0] * x[0]).powi(2) + (1.0 - x[0]).powi(2))
    }
    fn objective_gradient(&mut self, x: &[f64], g: &mut [f64]) -> Result<(), EvalError> {
        g[0] = -400.0 * x[0] * (x[1] - x[0] * x[0]) - 2.0 * (1.0 - x[0]);
        g[1] = 200.0 * (x[1] - x[0] * x[0]);
        Ok(())
    }
    fn constraints(&mut self, _: &[f64], _: &mut [f64]) -> Result<(), EvalError> {
        Ok(())
    }
    fn jacobian_pattern(&self) -> &SparsityPattern {
        &self.jac
    }
    fn jacobian_values(&mut self, _: &[f64], _: &mut [f64]) -> Result<(), EvalError> {
        Ok(())
    }
    fn hessian_pattern(&self) -> &SparsityPattern {
        &self.hess
    }
    fn hessian_values(
        &mut self,
        x: &[f64],
        s: f64,
        _: &[f64],
        v: &mut [f64],
    ) -> Result<(), EvalError> {
        v[0] = s * (1200.0 * x[0] * x[0] - 400.0 * x[1] + 2.0);
        v[1] = s * (-400.0 * x[0]);
        v[2] = s * 200.0;
        Ok(())
    }
}

/// An infeasible problem: `min x^2` s.t. `x^2 <= -1` (no real x satisfies it), from x = 2.
#[derive(Clone, Debug)]
pub struct Infeasible {
    jac: SparsityPattern,
    hess: SparsityPattern,
}

impl Default for Infeasible {
    fn default() -> Self {
        Self {
            jac: SparsityPattern::try_new(1, 1, vec![0], vec![0]).expect("valid pattern"),
            hess: SparsityPattern::try_new_lower(1, vec![0], vec![0]).expect("valid pattern"),
        }
    }
}

impl Nlp for Infeasible {
    fn num_variables(&self) -> usize {
        1
    }
    fn num_constraints(&self) -> usize {
        1
    }
    fn variable_bounds(&self, lower: &mut [f64], upper: &mut [f64]) {
        lower[0] = f64::NEG_INFINITY;
        upper[0] = f64::INFINITY;
    }
    fn constraint_bounds(&self, lower: &mut [f64], upper: &mut [f64]) {
        lower[0] = f64::NEG_INFINITY;
        upper[0] = -1.0;
    }
    fn initial_point(&self, x: &mut [f64]) {
        x[0] = 2.0;
    }
    fn objective(&mut self, x: &[f64]) -> Result<f64, EvalError> {
        Ok(x[0] * x[0])
    }
    fn objective_gradient(&mut self, x: &[f64], g: &mut [f64]) -> Result<(), EvalError> {
        g[0] = 2.0 * x[0];
        Ok(())
    }
    fn constraints(&mut self, x: &[f64], g: &mut [f64]) -> Result<(), EvalError> {
        g[0] = x[0] * x[0];
        Ok(())
    }
    fn jacobian_pattern(&self) -> &SparsityPattern {
        &self.jac
    }
    fn jacobian_values(&mut self, x: &[f64], v: &mut [f64]) -> Result<(), EvalError> {
        v[0] = 2.0 * x[0];
        Ok(())
    }
    fn hessian_pattern(&self) -> &SparsityPattern {
        &self.hess
    }
    fn hessian_values(
        &mut self,
        _: &[f64],
        s: f64,
        l: &[f64],
        v: &mut [f64],
    ) -> Result<(), EvalError> {
        v[0] = 2.0 * s + 2.0 * l[0];
        Ok(())
    }
}
