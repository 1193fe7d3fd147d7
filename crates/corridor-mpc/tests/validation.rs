//! Unusable problem data is refused with typed errors naming the step and the value.

mod common;

use common::*;
use corridor_api::{ApiError, Constraint, Control, Expr, ExprError, State};
use corridor_models::KinematicBicycle;
use corridor_mpc::{DataError, MpcTranscription, ProblemData};

fn base() -> ProblemData {
    dlc_problem(State::new(0.0, 0.0, 0.0, 10.0), 10, 1.0)
}

fn err(data: &ProblemData) -> DataError {
    MpcTranscription::<KinematicBicycle>::new(KinematicBicycle::paper(), data).unwrap_err()
}

#[test]
fn corridor_samples_name_the_step() {
    let mut d = base();
    d.steps[2].corridor.center_y = f64::NAN;
    let e = err(&d);
    assert!(matches!(
        e,
        DataError::Api(ApiError::NonFiniteCorridor {
            k: 3,
            field: "center_y",
            ..
        })
    ));
    assert!(e.to_string().contains("step 3"), "{e}");
    let mut d = base();
    d.steps[6].corridor.right = -0.5;
    assert!(matches!(
        err(&d),
        DataError::Api(ApiError::NegativeCorridorWidth { k: 7, side: "right", value }) if value == -0.5
    ));
    let mut d = base();
    d.steps[0].corridor.left = 0.0;
    d.steps[0].corridor.right = 0.0;
    assert!(matches!(
        err(&d),
        DataError::Api(ApiError::EmptyCorridor { k: 1, .. })
    ));
}

#[test]
fn desired_speeds_must_be_finite_and_drivable() {
    let mut d = base();
    d.steps[4].desired_speed = f64::INFINITY;
    assert!(matches!(
        err(&d),
        DataError::Api(ApiError::NonFiniteDesiredSpeed { k: 5, .. })
    ));
    d.steps[4].desired_speed = 80.0;
    assert!(matches!(
        err(&d),
        DataError::Api(ApiError::DesiredSpeedOutOfRange { k: 5, value, max, .. }) if value == 80.0 && max == 50.0
    ));
}

#[test]
fn constraint_expressions_name_step_and_index() {
    let mut d = base();
    d.steps[3]
        .constraints
        .push(Constraint::keep_out_circle(5.0, 0.0, 1.0));
    d.steps[3]
        .constraints
        .push(Constraint::custom(Expr::x() + f64::NAN));
    assert!(matches!(
        err(&d),
        DataError::Api(ApiError::Constraint {
            k: 4,
            index: 1,
            source: ExprError::NonFiniteConstant { .. }
        })
    ));
    let mut d = base();
    // ln(x - 100) is NaN at the guess (x < 100 m).
    d.steps[8]
        .constraints
        .push(Constraint::custom((Expr::x() - 100.0).ln()));
    let e = err(&d);
    assert!(matches!(
        e,
        DataError::Api(ApiError::Constraint {
            k: 9,
            index: 0,
            source: ExprError::NonFiniteValue { .. }
        })
    ));
    assert!(e.to_string().contains("step 9"), "{e}");
    let mut deep = Expr::x();
    for _ in 0..300 {
        deep = deep.sin();
    }
    let mut d = base();
    d.steps[0].constraints.push(Constraint::custom(deep));
    assert!(matches!(
        err(&d),
        DataError::Api(ApiError::Constraint {
            k: 1,
            source: ExprError::TooDeep { .. },
            ..
        })
    ));
}

#[test]
fn horizon_time_step_state_control_weights_and_guess() {
    let mut d = base();
    d.steps.clear();
    assert_eq!(err(&d), DataError::EmptyHorizon);
    let mut d = base();
    d.grid = corridor_mpc::TimeGrid::Uniform { dt: 0.0 };
    assert!(matches!(err(&d), DataError::InvalidTimeStep { .. }));
    let mut d = base();
    d.initial_state.psi = f64::NAN;
    assert!(matches!(
        err(&d),
        DataError::Api(ApiError::NonFiniteState { field: "psi", .. })
    ));
    let mut d = base();
    d.previous_control = Some(Control::new(0.0, f64::NEG_INFINITY));
    assert!(matches!(
        err(&d),
        DataError::NonFinitePreviousControl { field: "steer", .. }
    ));
    let mut d = base();
    d.weights.jerk = -1.0;
    assert!(matches!(
        err(&d),
        DataError::InvalidWeight { name: "jerk", .. }
    ));
    let mut d = base();
    d.initial_guess = Some(vec![0.0; 5]);
    assert!(matches!(
        err(&d),
        DataError::GuessLength {
            expected: 64,
            found: 5
        }
    ));
    let mut d = base();
    let mut g = vec![1.0; 64];
    g[17] = f64::NAN;
    d.initial_guess = Some(g);
    assert!(matches!(
        err(&d),
        DataError::NonFiniteGuess { index: 17, .. }
    ));
}

#[test]
fn evaluation_outside_the_domain_is_an_error_not_a_panic() {
    use corridor_mpc::Nlp;
    let mut d = base();
    d.steps[2]
        .constraints
        .push(Constraint::custom(Expr::x().sqrt()));
    let mut nlp = MpcTranscription::<KinematicBicycle>::new(KinematicBicycle::paper(), &d).unwrap();
    let mut w = vec![0.0; nlp.num_variables()];
    nlp.initial_point(&mut w);
    w[nlp.layout().state_index(3)] = -4.0;
    let mut g = vec![0.0; nlp.num_constraints()];
    let e = nlp.constraints(&w, &mut g).unwrap_err();
    assert!(e.message.contains("user constraint 0 at step k = 3"), "{e}");
    let mut jac = vec![0.0; nlp.jacobian_pattern().nnz()];
    assert!(nlp.jacobian_values(&w, &mut jac).is_err());
    let mut short = vec![0.0; 3];
    assert!(nlp.jacobian_values(&w, &mut short).is_err());
    assert!(nlp.objective(&w[1..]).is_err());
    let lambda = vec![0.0; 2];
    let mut h = vec![0.0; nlp.hessian_pattern().nnz()];
    assert!(nlp.hessian_values(&w, 1.0, &lambda, &mut h).is_err());
}

#[test]
fn desired_headings_must_be_finite() {
    let mut d = base();
    d.steps[2].desired_heading = Some(0.1);
    assert!(MpcTranscription::<KinematicBicycle>::new(KinematicBicycle::paper(), &d).is_ok());
    d.steps[2].desired_heading = Some(f64::NAN);
    assert!(matches!(
        err(&d),
        DataError::NonFiniteDesiredHeading { k: 3, .. }
    ));
}

#[test]
fn initial_model_states_name_the_entry() {
    let mut d = base();
    d.initial_model_state = Some(vec![0.0, 0.0, 0.0]);
    assert_eq!(
        err(&d),
        DataError::InitialModelStateLength {
            expected: 4,
            found: 3
        }
    );
    d.initial_model_state = Some(vec![0.0, 0.0, f64::INFINITY, 10.0]);
    assert!(matches!(
        err(&d),
        DataError::NonFiniteInitialModelState { index: 2, value } if value.is_infinite()
    ));
    // A valid one is z_init: the initial rows pin z_0 to it.
    d.initial_model_state = Some(vec![0.0, 0.3, 0.0, 10.0]);
    let mut nlp = MpcTranscription::<KinematicBicycle>::new(KinematicBicycle::paper(), &d).unwrap();
    let mut w = nlp.initial_guess().to_vec();
    assert_eq!(w[1], 0.3);
    let mut g = vec![0.0; corridor_mpc::Nlp::num_constraints(&nlp)];
    w[1] = 0.0;
    corridor_mpc::Nlp::constraints(&mut nlp, &w, &mut g).unwrap();
    assert!((g[1] + 0.3).abs() < 1e-15);
}
