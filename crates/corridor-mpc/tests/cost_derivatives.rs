//! Each cost term's gradient and Hessian, both speed terms and the previous-control
//! coupling, against central finite differences at random points.

mod common;

use common::*;
use corridor_api::{Control, State};
use corridor_mpc::{CostWeights, Nlp, SpeedTerm};

const ZERO: CostWeights = CostWeights {
    accuracy: 0.0,
    speed: 0.0,
    jerk: 0.0,
    steering: 0.0,
    accel: 0.0,
};

fn only(term: &str) -> CostWeights {
    let mut w = ZERO;
    match term {
        "accuracy" => w.accuracy = 1.0,
        "speed" => w.speed = 1.0,
        "jerk" => w.jerk = 1.0,
        "steering" => w.steering = 1.0,
        "accel" => w.accel = 1.0,
        _ => unreachable!(),
    }
    w
}

fn check(term: &str, speed_term: SpeedTerm, previous: Option<Control>, seed: u64) {
    let mut data = dlc_problem(State::new(20.0, 0.1, 0.05, 9.0), 8, 1.0);
    data.weights = only(term);
    data.speed_term = speed_term;
    data.previous_control = previous;
    let mut nlp = transcribe(&data);
    let mut rng = Rng::new(seed);
    let w = random_point(nlp.layout(), &data, &mut rng);
    let what = format!("{term} {speed_term:?} previous={previous:?} seed={seed}");
    let g = gradient_error(&mut nlp, &w);
    assert!(g <= TOL, "{what}: gradient error {g:e}");
    let lambda = vec![0.0; nlp.num_constraints()];
    let (h, asym) = hessian_error(&mut nlp, &w, 1.0, &lambda);
    assert!(h <= TOL, "{what}: Hessian error {h:e}");
    assert!(asym <= TOL, "{what}: FD Hessian asymmetry {asym:e}");
    // sigma scales the objective's Hessian.
    let (h2, _) = hessian_error(&mut nlp, &w, 2.5, &lambda);
    assert!(h2 <= TOL, "{what}: Hessian error with sigma = 2.5: {h2:e}");
}

#[test]
fn accuracy_term() {
    for seed in 1..=3 {
        check("accuracy", SpeedTerm::Paper, None, seed);
    }
}

#[test]
fn paper_speed_term() {
    for seed in 1..=3 {
        check("speed", SpeedTerm::Paper, None, seed);
    }
}

#[test]
fn velocity_vector_speed_term() {
    for seed in 1..=3 {
        check("speed", SpeedTerm::VelocityVector, None, seed);
    }
}

#[test]
fn directional_speed_term() {
    for seed in 1..=3 {
        check("speed", SpeedTerm::Directional, None, seed);
    }
}

#[test]
fn directional_speed_term_on_a_bend_with_a_margin() {
    // The centre-line factor exp(kappa n) makes the term depend on x and y; the margin adds
    // 2 m D and the progress-deficit weight 2 w q D. Bends of both signs and one straight step.
    for seed in 1..=3 {
        let mut data = dlc_problem(State::new(20.0, 0.1, 0.05, 9.0), 8, 1.0);
        data.weights = only("speed");
        data.speed_term = SpeedTerm::Directional;
        data.directional_margin_mps = 0.5;
        data.directional_deficit_weight = 0.7;
        for (i, step) in data.steps.iter_mut().enumerate() {
            step.curvature = [0.04, -0.06, 0.0, 0.1][i % 4];
        }
        let mut nlp = transcribe(&data);
        let mut rng = Rng::new(seed);
        let w = random_point(nlp.layout(), &data, &mut rng);
        let g = gradient_error(&mut nlp, &w);
        assert!(g <= TOL, "seed {seed}: gradient error {g:e}");
        let lambda = vec![0.0; nlp.num_constraints()];
        let (h, asym) = hessian_error(&mut nlp, &w, 1.0, &lambda);
        assert!(h <= TOL, "seed {seed}: Hessian error {h:e}");
        assert!(asym <= TOL, "seed {seed}: FD Hessian asymmetry {asym:e}");
    }
}

#[test]
fn jerk_term_with_and_without_previous_control() {
    for seed in 1..=3 {
        check("jerk", SpeedTerm::Paper, None, seed);
        check(
            "jerk",
            SpeedTerm::Paper,
            Some(Control::new(0.7, -0.1)),
            seed,
        );
    }
}

#[test]
fn steering_term_with_and_without_previous_control() {
    for seed in 1..=3 {
        check("steering", SpeedTerm::Paper, None, seed);
        check(
            "steering",
            SpeedTerm::Paper,
            Some(Control::new(-0.3, 0.2)),
            seed,
        );
    }
}

#[test]
fn accel_term() {
    for seed in 1..=3 {
        check("accel", SpeedTerm::Paper, None, seed);
    }
}

#[test]
fn all_terms_at_paper_weights_n30() {
    let mut data = dlc_problem(State::new(15.0, 0.0, 0.0, 10.0), 30, 1.0);
    data.previous_control = Some(Control::new(0.2, 0.01));
    data.speed_term = SpeedTerm::VelocityVector;
    let mut nlp = transcribe(&data);
    let w = random_point(nlp.layout(), &data, &mut Rng::new(99));
    // |f| ~ 8e5 here: with the default step 1e-4 round-off alone is ~1.3e-6 relative (it
    // scales as 1/h); 1e-3 keeps truncation and round-off below the tolerance.
    let g = with_fd_step(1e-3, || gradient_error(&mut nlp, &w));
    assert!(g <= TOL, "gradient error {g:e}");
    let lambda = vec![0.0; nlp.num_constraints()];
    let (h, _) = with_fd_step(1e-3, || hessian_error(&mut nlp, &w, 1.0, &lambda));
    assert!(h <= TOL, "Hessian error {h:e}");
}

#[test]
fn cost_terms_are_the_unweighted_sums_of_the_definitions() {
    // A hand-computable point, N = 2, straight road along x.
    let road =
        |x: f64, _y: f64, s: f64| corridor_api::CorridorSample::new(x + s, 0.0, 0.0, 2.0, 2.0);
    let mut data = corridor_mpc::ProblemData::on_road(
        State::new(0.0, 0.0, 0.0, 10.0),
        &road,
        10.0,
        2,
        0.1,
        1.0,
    );
    data.previous_control = Some(Control::new(1.0, 0.0));
    let nlp = transcribe(&data);
    // w = [z0, u0, z1, u1, z2]; centres at x = 1 and 2.
    let deg = 180.0 / std::f64::consts::PI;
    let w = [
        0.0, 0.0, 0.0, 10.0, 0.5, 0.01, //
        1.5, 0.2, 0.0, 9.0, -0.5, 0.03, //
        2.0, -0.1, 0.1, 11.0,
    ];
    let t = nlp.cost_terms(&w).unwrap();
    assert!(
        (t.accuracy - (0.25 + 0.04 + 0.0 + 0.01)).abs() < 1e-12,
        "{t:?}"
    );
    assert!((t.speed - (1.0 + 1.0)).abs() < 1e-12);
    assert!((t.jerk - ((0.5f64 - 1.0).powi(2) + 1.0)).abs() < 1e-12);
    let steer = (0.01 * deg).powi(2) + (0.02 * deg).powi(2);
    assert!((t.steering - steer).abs() < 1e-9);
    assert!((t.accel - (0.25 + 0.25)).abs() < 1e-12);
    let mut nlp = nlp;
    let j = nlp.objective(&w).unwrap();
    assert!((j - t.weighted(&data.weights)).abs() < 1e-9 * j.abs());
    // Velocity-vector speed term: psi_c = 0, so it is |v (cos psi, sin psi) - (v_des, 0)|².
    data.speed_term = SpeedTerm::VelocityVector;
    let nlp = transcribe(&data);
    let t = nlp.cost_terms(&w).unwrap();
    // Step 1 has a control: its velocity comes from the dynamics, direction psi + beta with
    // beta = atan(l_r / (l_f + l_r) tan(delta_1)). Step N = 2 has none: along the yaw.
    let beta = (2.10 / (2.67 + 2.10) * 0.03f64.tan()).atan();
    let vv1 = (9.0 * beta.cos() - 10.0).powi(2) + (9.0 * beta.sin()).powi(2);
    let vv2 = (11.0 * 0.1f64.cos() - 10.0).powi(2) + (11.0 * 0.1f64.sin()).powi(2);
    assert!((t.speed - (vv1 + vv2)).abs() < 1e-12, "{t:?}");
}
