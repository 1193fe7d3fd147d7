//! Structural nonzero counts of the Jacobian and the Hessian of the Lagrangian at N = 30,
//! against counts derived here, independently, from the layout and the model's equations.

mod common;

use common::*;
use corridor_api::{Constraint, Expr, State};
use corridor_mpc::{Nlp, SpeedTerm};
use std::collections::HashSet;

/// Jacobian entries of the RK4 step of the kinematic bicycle, per stage, derived by hand:
/// `x+ = x + ...(psi, v, a, delta)` and the same for `y`: 5 each; `psi+ = psi +
/// ...(v, a, delta)` (psi enters linearly) but psi+ contains psi: 4; `v+ = v + a dt`: 2.
/// Plus the identity on `z_{k+1}`: 4.
const DYNAMICS_JACOBIAN_PER_STAGE: usize = 5 + 5 + 4 + 2 + 4;

/// Lower Hessian entries of a stage `(z_k, u_k)` from the dynamics: x and y enter
/// linearly, every pair of (psi, v, a, delta) meets nonlinearly in RK4: 4·5/2 = 10.
const DYNAMICS_HESSIAN_PER_STAGE: usize = 10;

/// Lower Hessian entries the directional speed term adds through its centre-line factor
/// `exp(kappa n)`, `n` linear in `(x, y)`: at every stage with a control, `(y, x)` and `x`, `y`
/// each with `psi`, `v` and `delta` (the velocity `vel(z_k, u_k)`; `a` does not enter it): 7;
/// the pattern holds it at stage 0 too, where `(x, x)` and `(y, y)` are then new as well:
/// 2; at `z_N` (velocity along the yaw): `(y, x)` and `x`, `y` with `psi`, `v`: 5.
fn centre_line_factor_entries(n_steps: usize) -> usize {
    7 * n_steps + 2 + 5
}

#[test]
fn counts_at_n30_without_user_constraints() {
    let n_steps = 30;
    for speed in [SpeedTerm::Paper, SpeedTerm::VelocityVector] {
        let mut data = dlc_problem(State::new(0.0, 0.0, 0.0, 10.0), n_steps, 1.0);
        data.speed_term = speed;
        let nlp = transcribe(&data);
        let l = nlp.layout();
        assert_eq!(l.num_variables(), 6 * n_steps + 4);
        assert_eq!(l.num_constraints(), 4 + 4 * n_steps + 2 * n_steps);
        // Initial rows (identity on z_0), dynamics, 2 corridor rows × (x, y) per step.
        let jac = 4 + DYNAMICS_JACOBIAN_PER_STAGE * n_steps + 2 * 2 * n_steps;
        assert_eq!(nlp.jacobian_pattern().nnz(), jac);
        // Stage 0: dynamics only. Stages 1..N-1: dynamics + (x,x) and (y,y) of the accuracy
        // term (the speed terms' (v,v), (psi,psi), (psi,v) are already there). Final z_N:
        // (x,x), (y,y), (v,v), and (psi,psi), (psi,v) — the pattern holds both speed terms so
        // it does not change with the choice. Jerk and steering couple a_k with a_{k-1} and
        // delta_k with delta_{k-1}: 2 per k = 1..N-1 (their diagonals are already there).
        let hess = DYNAMICS_HESSIAN_PER_STAGE
            + (DYNAMICS_HESSIAN_PER_STAGE + 2) * (n_steps - 1)
            + 5
            + 2 * (n_steps - 1)
            + centre_line_factor_entries(n_steps);
        assert_eq!(nlp.hessian_pattern().nnz(), hess, "{speed:?}");
        assert!(nlp.hessian_pattern().iter().all(|(r, c)| r >= c));
        // The couplings sit where the layout says.
        let set: HashSet<_> = nlp.hessian_pattern().iter().collect();
        for k in 1..n_steps {
            assert!(set.contains(&(l.control_index(k), l.control_index(k - 1))));
            assert!(set.contains(&(l.control_index(k) + 1, l.control_index(k - 1) + 1)));
        }
    }
}

#[test]
fn counts_at_n30_with_user_constraints() {
    let n_steps = 30;
    let mut data = dlc_problem(State::new(0.0, 0.0, 0.0, 10.0), n_steps, 1.0);
    for step in &mut data.steps {
        step.constraints
            .push(Constraint::keep_out_circle(40.0, 0.0, 2.0));
        step.constraints.push(Constraint::custom(
            Expr::y().atan2(Expr::x()) * Expr::v() - Expr::psi().sin(),
        ));
    }
    data.steps[4]
        .constraints
        .push(Constraint::stop_line(60.0, 0.0, 0.0));
    let nlp = transcribe(&data);
    let l = nlp.layout();
    assert_eq!(l.num_constraints(), 4 + 6 * n_steps + 2 * n_steps + 1);
    assert_eq!(l.user_rows(5).len(), 3);
    // Circle: (x, y); expression: (x, y, psi, v); stop line: (x, y) but its sin(0)·y
    // coefficient is structurally there: 2.
    let jac = 4 + DYNAMICS_JACOBIAN_PER_STAGE * n_steps + 4 * n_steps + (2 + 4) * n_steps + 2;
    assert_eq!(nlp.jacobian_pattern().nnz(), jac);
    // The circle's (x,x), (y,y) exist already; the expression's atan2(y, x)·v adds nothing
    // either: (y,x), (v,x), (v,y) are the speed term's at every step (and its sin(psi)).
    let base = DYNAMICS_HESSIAN_PER_STAGE
        + (DYNAMICS_HESSIAN_PER_STAGE + 2) * (n_steps - 1)
        + 5
        + 2 * (n_steps - 1)
        + centre_line_factor_entries(n_steps);
    assert_eq!(nlp.hessian_pattern().nnz(), base);
}
