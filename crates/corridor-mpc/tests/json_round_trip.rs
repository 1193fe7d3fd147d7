//! A problem instance stored as JSON and read back is the same problem.

mod common;

use common::*;
use corridor_api::{Constraint, Control, Expr, State};
use corridor_mpc::{Nlp, ProblemData, SpeedTerm};

#[test]
fn a_problem_round_trips_through_json_and_transcribes_identically() {
    let mut data = dlc_problem(State::new(12.0, 0.3, 0.02, 9.5), 30, 0.5);
    data.previous_control = Some(Control::new(0.4, -0.02));
    data.speed_term = SpeedTerm::VelocityVector;
    data.steps[3]
        .constraints
        .push(Constraint::keep_out_circle(30.0, 1.0, 2.0));
    data.steps[7].constraints.push(Constraint::custom(
        Expr::y().atan2(Expr::x()) * Expr::v() - Expr::psi().sin(),
    ));
    let mut nlp = transcribe(&data);
    let w = random_point(nlp.layout(), &data, &mut Rng::new(4));
    data.initial_guess = Some(w.clone());

    let json = serde_json::to_string_pretty(&data).unwrap();
    let back: ProblemData = serde_json::from_str(&json).unwrap();
    assert_eq!(back, data);

    let mut again = transcribe(&back);
    let (n, m) = (nlp.num_variables(), nlp.num_constraints());
    assert_eq!((again.num_variables(), again.num_constraints()), (n, m));
    assert_eq!(again.jacobian_pattern(), nlp.jacobian_pattern());
    assert_eq!(again.hessian_pattern(), nlp.hessian_pattern());
    let mut start = vec![0.0; n];
    again.initial_point(&mut start);
    assert_eq!(start, w);
    assert_eq!(again.objective(&w).unwrap(), nlp.objective(&w).unwrap());
    let (mut g1, mut g2) = (vec![0.0; m], vec![0.0; m]);
    nlp.constraints(&w, &mut g1).unwrap();
    again.constraints(&w, &mut g2).unwrap();
    assert_eq!(g1, g2);
}

#[test]
fn optional_fields_may_be_left_out() {
    let json = r#"{
        "dt": 0.075,
        "initial_state": {"x": 0.0, "y": 0.0, "psi": 0.0, "v": 5.0},
        "steps": [
            {"corridor": {"center_x": 0.4, "center_y": 0.0, "heading": 0.0, "left": 2.5, "right": 2.5},
             "desired_speed": 5.0}
        ]
    }"#;
    let data: ProblemData = serde_json::from_str(json).unwrap();
    assert_eq!(data.horizon(), 1);
    assert_eq!(data.weights, corridor_mpc::CostWeights::paper(1.0));
    assert!(data.previous_control.is_none() && data.initial_guess.is_none());
    let nlp = transcribe(&data);
    assert_eq!(nlp.num_variables(), 10);
}
