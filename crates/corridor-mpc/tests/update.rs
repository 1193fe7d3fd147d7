//! A new MPC step refills numbers only when the shape is unchanged, and rebuilds only what
//! must change otherwise; warm starts; diagnostics.

mod common;

use common::*;
use corridor_api::{Constraint, CorridorSample, State};
use corridor_mpc::{CorridorPoint, DataError, Nlp, Rebuilt, RowKind, ViolationAt};

#[test]
fn same_shape_refills_numbers_only() {
    let data = dlc_problem(State::new(0.0, 0.0, 0.0, 10.0), 30, 1.0);
    let mut nlp = transcribe(&data);
    let (jac, hess) = (
        nlp.jacobian_pattern().clone(),
        nlp.hessian_pattern().clone(),
    );
    let jac_ptr = nlp.jacobian_pattern().rows().as_ptr();
    let next = dlc_problem(State::new(3.0, 0.2, 0.05, 9.0), 30, 1.0);
    assert_eq!(nlp.update(&next).unwrap(), Rebuilt::NumbersOnly);
    assert_eq!(nlp.jacobian_pattern(), &jac);
    assert_eq!(nlp.hessian_pattern(), &hess);
    assert_eq!(
        nlp.jacobian_pattern().rows().as_ptr(),
        jac_ptr,
        "pattern reallocated"
    );
    // The numbers are the new ones: same as a fresh transcription.
    let mut fresh = transcribe(&next);
    let w = random_point(nlp.layout(), &next, &mut Rng::new(1));
    assert_eq!(nlp.objective(&w).unwrap(), fresh.objective(&w).unwrap());
    let m = nlp.num_constraints();
    let (mut a, mut b) = (vec![0.0; m], vec![0.0; m]);
    nlp.constraints(&w, &mut a).unwrap();
    fresh.constraints(&w, &mut b).unwrap();
    assert_eq!(a, b);
}

#[test]
fn changed_user_constraints_rebuild_the_user_part_only() {
    let data = dlc_problem(State::new(0.0, 0.0, 0.0, 10.0), 30, 1.0);
    let mut nlp = transcribe(&data);
    let base_jac = nlp.jacobian_pattern().nnz();
    let base_hess: Vec<_> = nlp.hessian_pattern().iter().collect();
    let mut next = data.clone();
    next.steps[9]
        .constraints
        .push(Constraint::keep_out_circle(20.0, 0.0, 1.0));
    assert_eq!(nlp.update(&next).unwrap(), Rebuilt::UserConstraints);
    assert_eq!(nlp.num_constraints(), data.horizon() * 6 + 4 + 1);
    assert_eq!(nlp.jacobian_pattern().nnz(), base_jac + 2);
    // The Hessian keeps its base entries, in the same order.
    let hess: Vec<_> = nlp.hessian_pattern().iter().collect();
    assert_eq!(&hess[..base_hess.len()], &base_hess[..]);
    let w = random_point(nlp.layout(), &next, &mut Rng::new(2));
    let e = jacobian_error(&mut nlp, &w, None);
    assert!(e <= TOL, "{e:e}");
    // Same count, new numbers: numbers only. A constraint of another shape: rebuilt.
    next.steps[9].constraints[0] = Constraint::keep_out_circle(25.0, 1.0, 2.0);
    assert_eq!(nlp.update(&next).unwrap(), Rebuilt::NumbersOnly);
    next.steps[9].constraints[0] =
        Constraint::custom(corridor_api::Expr::x() * corridor_api::Expr::y());
    assert_eq!(nlp.update(&next).unwrap(), Rebuilt::UserConstraints);
    let lambda = vec![0.5; nlp.num_constraints()];
    let (h, _) = hessian_error(&mut nlp, &w, 1.0, &lambda);
    assert!(h <= TOL, "{h:e}");
    // A new horizon rebuilds everything.
    let longer = dlc_problem(State::new(0.0, 0.0, 0.0, 10.0), 40, 1.0);
    assert_eq!(nlp.update(&longer).unwrap(), Rebuilt::Everything);
    assert_eq!(nlp.layout().horizon(), 40);
}

#[test]
fn a_failed_update_changes_nothing() {
    let data = dlc_problem(State::new(0.0, 0.0, 0.0, 10.0), 10, 1.0);
    let mut nlp = transcribe(&data);
    let w = random_point(nlp.layout(), &data, &mut Rng::new(3));
    let before = nlp.objective(&w).unwrap();
    let mut bad = dlc_problem(State::new(5.0, 0.0, 0.0, 10.0), 10, 1.0);
    bad.steps[4]
        .constraints
        .push(Constraint::custom(corridor_api::Expr::x() - 1e3).sqrt_of_negative());
    assert!(nlp.update(&bad).is_err());
    assert_eq!(nlp.objective(&w).unwrap(), before);
    assert_eq!(nlp.num_constraints(), 4 + 6 * 10);
}

trait SqrtOfNegative {
    fn sqrt_of_negative(self) -> Self;
}
impl SqrtOfNegative for Constraint {
    /// `sqrt(g)` — NaN wherever `g < 0`.
    fn sqrt_of_negative(self) -> Self {
        Constraint::custom(self.g().clone().sqrt())
    }
}

#[test]
fn warm_start_guess_is_set_checked_and_shifted() {
    let data = dlc_problem(State::new(0.0, 0.0, 0.0, 10.0), 5, 1.0);
    let mut nlp = transcribe(&data);
    let n = nlp.num_variables();
    // The default guess is a rollout with zero control: feasible dynamics.
    let mut x0 = vec![0.0; n];
    nlp.initial_point(&mut x0);
    let mut g = vec![0.0; nlp.num_constraints()];
    nlp.constraints(&x0, &mut g).unwrap();
    assert!(nlp.layout().all_dynamics_rows().all(|r| g[r].abs() < 1e-12));
    let prev: Vec<f64> = (0..n).map(|i| i as f64).collect();
    let mut shifted = vec![0.0; n];
    assert!(nlp.layout().shift_guess(&prev, &mut shifted));
    assert_eq!(&shifted[..n - 6], &prev[6..]);
    assert_eq!(&shifted[n - 6..n - 4], &prev[n - 6..n - 4]);
    assert_eq!(&shifted[n - 4..], &prev[n - 4..]);
    nlp.set_initial_guess(&shifted).unwrap();
    nlp.initial_point(&mut x0);
    assert_eq!(x0, shifted);
    assert!(matches!(
        nlp.set_initial_guess(&shifted[1..]),
        Err(DataError::GuessLength { .. })
    ));
    shifted[3] = f64::NAN;
    assert!(matches!(
        nlp.set_initial_guess(&shifted),
        Err(DataError::NonFiniteGuess { index: 3, .. })
    ));
    assert_eq!(nlp.initial_guess(), &x0[..]);
}

/// The transcription's shift rolls the new last state out through the model: from a point
/// whose dynamics hold, the shifted guess satisfies every dynamics row (the layout's shift,
/// repeating `z_N`, violates the last one by the last step's motion).
#[test]
fn transcription_shift_rolls_out_the_last_state() {
    let data = dlc_problem(State::new(0.0, 0.0, 0.0, 10.0), 8, 1.0);
    let mut nlp = transcribe(&data);
    let (n, m) = (nlp.num_variables(), nlp.num_constraints());
    let layout = nlp.layout().clone();
    // A dynamically feasible point with nonzero controls: the zero-control rollout, then
    // the controls changed and the states rolled out again through the dynamics rows.
    let mut prev = vec![0.0; n];
    nlp.initial_point(&mut prev);
    for k in 0..layout.horizon() {
        let c = layout.control_index(k);
        prev[c] = 0.3 * (k as f64).sin();
        prev[c + 1] = 0.02 * (k as f64).cos();
    }
    let mut g = vec![0.0; m];
    for k in 0..layout.horizon() {
        // z_{k+1} = F(z_k, u_k): the dynamics rows are `z_{k+1} - F(z_k, u_k) = 0`
        // (bounds 0), so subtracting the residual fixes one stage at a time.
        nlp.constraints(&prev, &mut g).unwrap();
        for (i, r) in layout.dynamics_rows(k).enumerate() {
            prev[layout.state_index(k + 1) + i] -= g[r];
        }
    }
    nlp.constraints(&prev, &mut g).unwrap();
    let dyn_residual = |g: &[f64]| {
        layout
            .all_dynamics_rows()
            .map(|r| g[r].abs())
            .fold(0.0f64, f64::max)
    };
    assert!(dyn_residual(&g) < 1e-12, "{}", dyn_residual(&g));
    let mut plain = vec![0.0; n];
    assert!(layout.shift_guess(&prev, &mut plain));
    nlp.constraints(&plain, &mut g).unwrap();
    assert!(dyn_residual(&g) > 0.5, "{}", dyn_residual(&g)); // ~ v dt
    let mut rolled = vec![0.0; n];
    assert!(nlp.shift_guess(&prev, &mut rolled));
    nlp.constraints(&rolled, &mut g).unwrap();
    assert!(dyn_residual(&g) < 1e-12, "{}", dyn_residual(&g));
    // Everything but z_N is the layout's shift.
    let last = layout.state_range(layout.horizon());
    assert_eq!(&rolled[..last.start], &plain[..last.start]);
    assert_eq!(&rolled[last.end..], &plain[last.end..]);
    assert!(!nlp.shift_guess(&prev[1..], &mut rolled));
}

#[test]
fn max_violation_finds_the_worst_row_or_bound() {
    let road = |x: f64, _y: f64, s: f64| CorridorSample::new(x + s, 0.0, 0.0, 2.0, 2.0);
    let data = corridor_mpc::ProblemData::on_road(
        State::new(0.0, 0.0, 0.0, 10.0),
        &road,
        10.0,
        3,
        0.1,
        1.0,
    );
    let mut nlp = transcribe(&data);
    let mut w = vec![0.0; nlp.num_variables()];
    nlp.initial_point(&mut w);
    let v = nlp.max_violation(&w).unwrap();
    assert!(v.max < 1e-12 && v.at.is_none(), "{v:?}");
    // Start 3.5 m left of the centre line: the rollout guess is 1.5 m beyond the left
    // boundary at every step, with exact dynamics; the first such row is reported.
    let mut off = data.clone();
    off.initial_state.y = 3.5;
    nlp.update(&off).unwrap();
    nlp.initial_point(&mut w);
    let v = nlp.max_violation(&w).unwrap();
    assert!((v.max - 1.5).abs() < 1e-12, "{v:?}");
    assert_eq!(
        v.at,
        Some(ViolationAt::Row(RowKind::Corridor {
            k: 1,
            side: 0,
            point: CorridorPoint::ReferencePoint
        }))
    );
    let l = nlp.layout().clone();
    w[l.control_index(1)] = -9.0; // 4 m/s² beyond the braking limit
    let v = nlp.max_violation(&w).unwrap();
    assert_eq!(v.at, Some(ViolationAt::Variable(l.control_index(1))));
    assert!((v.max - 4.0).abs() < 1e-12);
    assert_eq!(nlp.state_at(&w, 2).unwrap().y, 3.5);
    assert_eq!(nlp.state_at(&w, 2).unwrap().x, w[l.state_index(2)]);
    assert_eq!(nlp.control_at(&w, 1).unwrap().accel, -9.0);
    assert!(nlp.control_at(&w, 3).is_none());
}
