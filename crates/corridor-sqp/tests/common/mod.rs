//! Problems shared by the integration tests and the benchmark: HS071, Rosenbrock, two
//! infeasible problems, and one MPC step of the double lane change.
#![allow(dead_code)]

use corridor_api::{Constraint, CorridorSample, State};
use corridor_models::KinematicBicycle;
use corridor_mpc::{KinematicTranscription, ProblemData, PAPER_DT, PAPER_HORIZON};
use corridor_nlp::{EvalError, Nlp, Solution, SparsityPattern};

// Each test binary uses a different subset.
#[allow(unused_imports)]
pub use corridor_test_problems::{Hs071, Infeasible, Rosenbrock, HS071_F, HS071_X};

/// Linear and inconsistent: `min (x - 3)^2` s.t. `x <= 0` and `x >= 1`, from x = 0.5. Every
/// QP is infeasible from the start.
#[derive(Clone, Debug)]
pub struct InconsistentRows {
    jac: SparsityPattern,
    hess: SparsityPattern,
}

impl Default for InconsistentRows {
    fn default() -> Self {
        Self {
            jac: SparsityPattern::try_new(2, 1, vec![0, 1], vec![0, 0]).expect("valid pattern"),
            hess: SparsityPattern::try_new_lower(1, vec![0], vec![0]).expect("valid pattern"),
        }
    }
}

impl Nlp for InconsistentRows {
    fn num_variables(&self) -> usize {
        1
    }
    fn num_constraints(&self) -> usize {
        2
    }
    fn variable_bounds(&self, lower: &mut [f64], upper: &mut [f64]) {
        lower[0] = f64::NEG_INFINITY;
        upper[0] = f64::INFINITY;
    }
    fn constraint_bounds(&self, lower: &mut [f64], upper: &mut [f64]) {
        lower.copy_from_slice(&[f64::NEG_INFINITY, 1.0]);
        upper.copy_from_slice(&[0.0, f64::INFINITY]);
    }
    fn initial_point(&self, x: &mut [f64]) {
        x[0] = 0.5;
    }
    fn objective(&mut self, x: &[f64]) -> Result<f64, EvalError> {
        Ok((x[0] - 3.0).powi(2))
    }
    fn objective_gradient(&mut self, x: &[f64], g: &mut [f64]) -> Result<(), EvalError> {
        g[0] = 2.0 * (x[0] - 3.0);
        Ok(())
    }
    fn constraints(&mut self, x: &[f64], g: &mut [f64]) -> Result<(), EvalError> {
        g[0] = x[0];
        g[1] = x[0];
        Ok(())
    }
    fn jacobian_pattern(&self) -> &SparsityPattern {
        &self.jac
    }
    fn jacobian_values(&mut self, _: &[f64], v: &mut [f64]) -> Result<(), EvalError> {
        v.copy_from_slice(&[1.0, 1.0]);
        Ok(())
    }
    fn hessian_pattern(&self) -> &SparsityPattern {
        &self.hess
    }
    fn hessian_values(
        &mut self,
        _: &[f64],
        s: f64,
        _: &[f64],
        v: &mut [f64],
    ) -> Result<(), EvalError> {
        v[0] = 2.0 * s;
        Ok(())
    }
}

/// The double-lane-change centre line (Falcone et al. 2007): `Y(X)` and `dY/dX`.
pub fn dlc_center(x: f64) -> (f64, f64) {
    let c = corridor_test_problems::dlc::double_lane_change(x);
    (c.y, c.slope)
}

/// A 5 m wide road along the double-lane-change centre line; `s` is measured along `X`.
pub fn dlc_corridor(x: f64, _y: f64, s: f64) -> CorridorSample {
    let xc = x + s;
    let (yc, dy) = dlc_center(xc);
    CorridorSample::new(xc, yc, dy.atan(), 2.5, 2.5)
}

/// One MPC step of the double lane change (10 m/s, N = 30, paper weights with comfort
/// weight `a`) from `x0` m along the road, `dy` m off the centre line.
pub fn dlc_problem(x0: f64, dy: f64, a: f64) -> ProblemData {
    let (y0, slope) = dlc_center(x0);
    let start = State::new(x0, y0 + dy, slope.atan(), 10.0);
    ProblemData::on_road(start, &dlc_corridor, 10.0, PAPER_HORIZON, PAPER_DT, a)
}

/// [`dlc_problem`] with the heading turned by `dpsi` rad, on a road `half_width` m either
/// side of the centre line (a narrow road and a car pointing off it make the corridor bind).
pub fn dlc_narrow(x0: f64, dy: f64, dpsi: f64, a: f64, half_width: f64) -> ProblemData {
    let mut data = dlc_problem(x0, dy, a);
    data.initial_state.psi += dpsi;
    for step in &mut data.steps {
        step.corridor.left = half_width;
        step.corridor.right = half_width;
    }
    data
}

/// [`dlc_problem`] with a keep-out circle of radius `r` at `(x0 + ahead, y_c + offset)` added
/// at every step.
pub fn dlc_with_obstacle(x0: f64, a: f64, ahead: f64, offset: f64, r: f64) -> ProblemData {
    let mut data = dlc_problem(x0, 0.0, a);
    let xo = x0 + ahead;
    let (yo, _) = dlc_center(xo);
    for step in &mut data.steps {
        step.constraints
            .push(Constraint::keep_out_circle(xo, yo + offset, r));
    }
    data
}

pub fn transcribe(data: &ProblemData) -> KinematicTranscription {
    KinematicTranscription::new(KinematicBicycle::paper(), data).expect("valid test problem")
}

/// The corridor rows whose value is within `tol` of their upper bound 0.
pub fn active_corridor_rows(nlp: &KinematicTranscription, s: &Solution, tol: f64) -> Vec<usize> {
    nlp.layout()
        .all_corridor_rows()
        .filter(|&r| s.g[r] > -tol)
        .collect()
}

/// The user rows whose value is within `tol` of their upper bound 0.
pub fn active_user_rows(nlp: &KinematicTranscription, s: &Solution, tol: f64) -> Vec<usize> {
    nlp.layout()
        .all_user_rows()
        .filter(|&r| s.g[r] > -tol)
        .collect()
}

/// `|a - b| / max(1, |a|, |b|)`.
pub fn relative(a: f64, b: f64) -> f64 {
    (a - b).abs() / 1f64.max(a.abs()).max(b.abs())
}
