//! A small analytic saddle: `min x` on the unit circle `x^2 + y^2 = 1`. Its KKT points are
//! `(-1, 0)` (the minimum, `f = -1`) and `(1, 0)` (the maximum, `lambda = -1/2`, reduced
//! Hessian `-1` along the tangent `(0, 1)`). Started on the symmetry line `y = 0`, every SQP
//! iterate stays on it; only the second-order test leaves `(1, 0)`.
use corridor_nlp::{EvalError, Nlp, NlpSolver, SolveStatus, SparsityPattern};
use corridor_sqp::{verify_second_order, SecondOrder, SqpSettings, SqpSolver};

struct Circle {
    start: [f64; 2],
    jac: SparsityPattern,
    hess: SparsityPattern,
}

impl Circle {
    fn from(start: [f64; 2]) -> Self {
        Self {
            start,
            jac: SparsityPattern::try_new(1, 2, vec![0, 0], vec![0, 1]).expect("pattern"),
            hess: SparsityPattern::try_new_lower(2, vec![0, 1], vec![0, 1]).expect("pattern"),
        }
    }
}

impl Nlp for Circle {
    fn num_variables(&self) -> usize {
        2
    }
    fn num_constraints(&self) -> usize {
        1
    }
    fn variable_bounds(&self, lower: &mut [f64], upper: &mut [f64]) {
        lower.fill(f64::NEG_INFINITY);
        upper.fill(f64::INFINITY);
    }
    fn constraint_bounds(&self, lower: &mut [f64], upper: &mut [f64]) {
        lower[0] = 1.0;
        upper[0] = 1.0;
    }
    fn initial_point(&self, x: &mut [f64]) {
        x.copy_from_slice(&self.start);
    }
    fn objective(&mut self, x: &[f64]) -> Result<f64, EvalError> {
        Ok(x[0])
    }
    fn objective_gradient(&mut self, _: &[f64], g: &mut [f64]) -> Result<(), EvalError> {
        g.copy_from_slice(&[1.0, 0.0]);
        Ok(())
    }
    fn constraints(&mut self, x: &[f64], g: &mut [f64]) -> Result<(), EvalError> {
        g[0] = x[0] * x[0] + x[1] * x[1];
        Ok(())
    }
    fn jacobian_pattern(&self) -> &SparsityPattern {
        &self.jac
    }
    fn jacobian_values(&mut self, x: &[f64], v: &mut [f64]) -> Result<(), EvalError> {
        v.copy_from_slice(&[2.0 * x[0], 2.0 * x[1]]);
        Ok(())
    }
    fn hessian_pattern(&self) -> &SparsityPattern {
        &self.hess
    }
    fn hessian_values(
        &mut self,
        _: &[f64],
        _: f64,
        lambda: &[f64],
        v: &mut [f64],
    ) -> Result<(), EvalError> {
        v.fill(2.0 * lambda[0]);
        Ok(())
    }
}

#[test]
fn full_sqp_leaves_the_saddle_on_the_symmetry_line() {
    for start in [[1.0, 0.0], [2.0, 0.0], [1.5, 0.0]] {
        let mut nlp = Circle::from(start);
        let mut solver = SqpSolver::new(SqpSettings::default()).unwrap();
        let s = solver.solve(&mut nlp, None).unwrap();
        let report = *solver.last_report();
        assert_eq!(
            s.status,
            SolveStatus::Solved,
            "from {start:?}: {s:?} {report:?}"
        );
        assert!(
            (s.objective + 1.0).abs() <= 1e-6,
            "from {start:?}: f = {} at {:?}",
            s.objective,
            s.x
        );
        assert_eq!(report.second_order, SecondOrder::Verified);
        assert!(report.negative_curvature_steps >= 1, "{report:?}");
        assert!(verify_second_order(&mut nlp, &s).unwrap().is_verified());
    }
}

#[test]
fn without_the_test_full_sqp_stops_at_the_saddle() {
    let mut nlp = Circle::from([2.0, 0.0]);
    let settings = SqpSettings {
        second_order: false,
        ..SqpSettings::default()
    };
    let mut solver = SqpSolver::new(settings).unwrap();
    let s = solver.solve(&mut nlp, None).unwrap();
    assert_eq!(s.status, SolveStatus::Solved);
    assert!((s.objective - 1.0).abs() <= 1e-8, "f = {}", s.objective);
    // The independent check sees the saddle (a maximum on the circle): curvature -1 along
    // the tangent.
    match verify_second_order(&mut nlp, &s).unwrap() {
        SecondOrder::NegativeCurvature {
            curvature,
            residual,
        } => {
            assert!(curvature < -0.5, "{curvature}");
            assert!(residual < 1e-3, "{residual}");
        }
        other => panic!("{other:?}"),
    }
}
