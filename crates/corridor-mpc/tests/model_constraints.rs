//! The model-owned constraint rows (lateral acceleration, steering rate): values, bounds,
//! Jacobian and curvature against central differences, structural counts, and that a model
//! without the limits gets exactly the paper's problem.

mod common;

use common::*;
use corridor_api::{Control, State};
use corridor_models::{rk4_step, KinematicBicycle, Limits, VehicleModel};
use corridor_mpc::{KinematicTranscription, Nlp, ProblemData, RowKind};

const A_MAX: f64 = 2.0;
const RATE: f64 = 0.4;

fn limited() -> KinematicBicycle {
    let limits = Limits {
        lateral_accel_max_mps2: Some(A_MAX),
        steer_rate_max_radps: Some(RATE),
        ..Limits::PAPER
    };
    KinematicBicycle::new(2.67, 2.10, limits).unwrap()
}

fn problem(previous: Option<Control>) -> ProblemData {
    let mut data = dlc_problem(State::new(25.0, 0.5, 0.1, 10.0), 8, 1.0);
    data.previous_control = previous;
    data
}

#[test]
fn rows_hold_the_models_lateral_acceleration_and_the_steering_change() {
    let car = limited();
    let prev = Control::new(0.2, 0.03);
    for previous in [None, Some(prev)] {
        let data = problem(previous);
        let mut nlp = KinematicTranscription::new(car, &data).unwrap();
        let l = nlp.layout().clone();
        let w = random_point(&l, &data, &mut Rng::new(3));
        let m = nlp.num_constraints();
        let mut g = vec![0.0; m];
        nlp.constraints(&w, &mut g).unwrap();
        let (mut lo, mut up) = (vec![0.0; m], vec![0.0; m]);
        nlp.constraint_bounds(&mut lo, &mut up);
        for k in 0..l.horizon() {
            let z: [f64; 4] = std::array::from_fn(|i| w[l.state_index(k) + i]);
            let u = [w[l.control_index(k)], w[l.control_index(k) + 1]];
            let rows = l.lateral_accel_rows(k);
            let end = rk4_step(&car, &z, &u, data.grid.control_period());
            assert_eq!(g[rows.start], car.lateral_accel(&z, &u));
            assert_eq!(g[rows.start + 1], car.lateral_accel(&end, &u));
            for row in rows {
                assert_eq!((lo[row], up[row]), (-A_MAX, A_MAX));
            }
            let row = l.steer_rate_row(k).unwrap();
            let before = match (k, previous) {
                (0, Some(p)) => p.steer,
                (0, None) => 0.0,
                _ => w[l.control_index(k - 1) + 1],
            };
            assert!((g[row] - (u[1] - before)).abs() < 1e-15);
            if k == 0 && previous.is_none() {
                // Nothing to be rate-limited against: the row is free.
                assert_eq!((lo[row], up[row]), (f64::NEG_INFINITY, f64::INFINITY));
            } else {
                let b = RATE * data.grid.control_period();
                assert_eq!((lo[row], up[row]), (-b, b));
            }
        }
        // max_violation sees the rows: a steering jump between two steps is reported there
        // (0.08 rad at 10 m/s: a_lat = 1.68 m/s², inside its limit).
        let mut v = nlp.initial_guess().to_vec();
        v[l.control_index(4) + 1] = 0.08;
        let viol = nlp.max_violation(&v).unwrap();
        assert!(
            (viol.max - (0.08 - RATE * data.grid.control_period())).abs() < 1e-12,
            "{viol:?}"
        );
        assert_eq!(
            viol.at,
            Some(corridor_mpc::ViolationAt::Row(RowKind::SteerRate { k: 4 }))
        );
    }
}

#[test]
fn derivatives_of_the_model_rows_match_finite_differences() {
    for previous in [None, Some(Control::new(0.2, 0.03))] {
        let data = problem(previous);
        let mut nlp = KinematicTranscription::new(limited(), &data).unwrap();
        let layout = nlp.layout().clone();
        let rows = layout.all_model_rows();
        assert_eq!(rows.len(), 3 * layout.horizon());
        for seed in 1..=3 {
            let w = random_point(&layout, &data, &mut Rng::new(seed));
            let e = jacobian_error(&mut nlp, &w, Some(rows.clone()));
            assert!(e <= TOL, "Jacobian error {e:e}");
            // Curvature of the model rows alone (sigma = 0, multipliers only on them), then
            // with everything else too.
            let mut rng = Rng::new(seed + 70);
            let mut lambda = vec![0.0; nlp.num_constraints()];
            for r in rows.clone() {
                lambda[r] = rng.uniform(-3.0, 3.0);
            }
            let (h, asym) = hessian_error(&mut nlp, &w, 0.0, &lambda);
            assert!(
                h <= TOL && asym <= TOL,
                "Hessian error {h:e}, asymmetry {asym:e}"
            );
            for l in lambda.iter_mut() {
                *l = rng.uniform(-2.0, 2.0);
            }
            let (h, asym) = hessian_error(&mut nlp, &w, 1e-3, &lambda);
            assert!(
                h <= TOL && asym <= TOL,
                "Hessian error {h:e}, asymmetry {asym:e}"
            );
        }
    }
}

#[test]
fn counts_with_limits_and_the_paper_problem_unchanged() {
    let n = 30;
    let data = dlc_problem(State::new(0.0, 0.0, 0.0, 10.0), n, 1.0);
    let paper = KinematicTranscription::new(KinematicBicycle::paper(), &data).unwrap();
    let with = KinematicTranscription::new(limited(), &data).unwrap();
    // The paper's car has neither limit: no rows, the same patterns entry for entry.
    assert!(paper.layout().all_model_rows().is_empty());
    assert_eq!(paper.num_constraints(), 4 + 4 * n + 2 * n);
    // With both limits: per stage, a_lat at the start on (v_k, delta_k) and at the end of
    // the interval, a_lat(F(z_k, u_k), u_k) = v_{k+1}² sin(beta(delta_k)) / l_r with
    // v_{k+1} = v_k + a_k dt, on (v_k, a_k, delta_k); N steering-rate rows on delta_k and
    // (k >= 1) delta_{k-1}.
    assert_eq!(with.num_constraints(), paper.num_constraints() + 3 * n);
    let jac_extra = (2 + 3) * n + (1 + 2 * (n - 1));
    assert_eq!(
        with.jacobian_pattern().nnz(),
        paper.jacobian_pattern().nnz() + jac_extra
    );
    // The rows the two share have the same entries in the same order.
    let shared = paper.jacobian_pattern().nnz();
    assert!(paper
        .jacobian_pattern()
        .iter()
        .eq(with.jacobian_pattern().iter().take(shared)));
    // a_lat = v² sin(beta(delta)) / l_r (v = v_k or v_k + a_k dt): its curvature among
    // (v, a, delta) is already in the RK4 step's pattern, and the steering-rate rows are
    // linear: no new Hessian entries.
    assert_eq!(with.hessian_pattern(), paper.hessian_pattern());
    let l = with.layout();
    for (r, c) in with.jacobian_pattern().iter().skip(shared) {
        match l.row_kind(r) {
            Some(RowKind::LateralAccel { k, end }) => {
                let a_k = end && c == l.control_index(k);
                assert!(c == l.state_index(k) + 3 || c == l.control_index(k) + 1 || a_k)
            }
            Some(RowKind::SteerRate { k }) => {
                assert!(c == l.control_index(k) + 1 || (k >= 1 && c == l.control_index(k - 1) + 1))
            }
            other => panic!("entry ({r}, {c}) of row {other:?} after the shared ones"),
        }
    }
}

#[test]
fn an_update_keeps_the_model_rows() {
    let data = problem(None);
    let mut nlp = KinematicTranscription::new(limited(), &data).unwrap();
    let before = nlp.jacobian_pattern().clone();
    // A user constraint appears: the user rows are rebuilt, the model rows stay last.
    let mut next = problem(Some(Control::new(0.0, 0.01)));
    next.steps[2]
        .constraints
        .push(corridor_api::Constraint::keep_out_circle(40.0, 0.0, 1.0));
    nlp.update(&next).unwrap();
    let l = nlp.layout().clone();
    assert_eq!(l.all_model_rows().start, l.all_user_rows().end);
    assert_eq!(nlp.jacobian_pattern().nnz(), before.nnz() + 2);
    let w = random_point(&l, &next, &mut Rng::new(9));
    assert!(jacobian_error(&mut nlp, &w, None) <= TOL);
}
