//! The problem on a non-uniform time grid: gradient, Jacobian and Hessian of the Lagrangian
//! against central differences (every row kind, every cost term, both soft and hard
//! corridors, the model-owned rows), the per-stage interval in the dynamics and the
//! steering-rate bounds, the cost's time weights, and the uniform grid written as explicit
//! intervals giving the very numbers of `dt`.

mod common;

use common::*;
use corridor_api::{Constraint, Control, Expr, State};
use corridor_models::{rk4_step, KinematicBicycle, Limits, VehicleModel};
use corridor_mpc::{
    CorridorConstraint, KinematicTranscription, Nlp, ProblemData, SpeedTerm, TimeGrid,
};

/// A graded grid of 8 stages: three control periods, then growing to 0.4 s.
const GRADED: [f64; 8] = [0.075, 0.075, 0.075, 0.1, 0.15, 0.22, 0.3, 0.4];

fn limited() -> KinematicBicycle {
    let limits = Limits {
        lateral_accel_max_mps2: Some(2.0),
        steer_rate_max_radps: Some(0.4),
        ..Limits::PAPER
    };
    KinematicBicycle::new(2.67, 2.10, limits).unwrap()
}

/// The double lane change on `grid` with user constraints, a previous control and the
/// directional speed term's bends.
fn graded_problem(grid: TimeGrid, speed_term: SpeedTerm, soft: bool) -> ProblemData {
    let horizon = GRADED.len();
    let start = State::new(25.0, 0.5, 0.1, 10.0);
    let mut data = ProblemData::on_road_with_grid(start, &dlc_corridor, 10.0, grid, horizon, 1.0);
    data.speed_term = speed_term;
    data.previous_control = Some(Control::new(0.3, -0.02));
    data.directional_margin_mps = 0.5;
    data.directional_deficit_weight = 0.7;
    if soft {
        data.corridor = CorridorConstraint::Soft { penalty: 40.0 };
    }
    for (i, step) in data.steps.iter_mut().enumerate() {
        step.curvature = [0.04, -0.06, 0.0, 0.1][i % 4];
        let c = &step.corridor;
        if i % 2 == 0 {
            step.constraints.push(Constraint::keep_out_circle(
                c.center_x + 3.0,
                c.center_y - 1.0,
                1.5,
            ));
        }
        step.constraints.push(Constraint::custom(
            Expr::y().atan2(Expr::x()) * Expr::v() - Expr::psi().sin(),
        ));
    }
    data
}

#[test]
fn derivatives_on_a_graded_grid_match_finite_differences() {
    for speed_term in [SpeedTerm::Paper, SpeedTerm::Directional] {
        for soft in [false, true] {
            let data = graded_problem(TimeGrid::Intervals(GRADED.to_vec()), speed_term, soft);
            let mut nlp = KinematicTranscription::new(limited(), &data).unwrap();
            assert!(!nlp.layout().all_model_rows().is_empty());
            for seed in 1..=2 {
                let mut rng = Rng::new(seed);
                let mut w = random_point(nlp.layout(), &data, &mut rng);
                for i in nlp.layout().slack_range() {
                    w[i] = rng.uniform(0.0, 0.5);
                }
                let what = format!("{speed_term:?} soft={soft} seed={seed}");
                let g = gradient_error(&mut nlp, &w);
                assert!(g <= TOL, "{what}: gradient error {g:e}");
                let j = jacobian_error(&mut nlp, &w, None);
                assert!(j <= TOL, "{what}: Jacobian error {j:e}");
                let m = nlp.num_constraints();
                let lambda: Vec<f64> = (0..m).map(|_| rng.uniform(-2.0, 2.0)).collect();
                let (h, asym) = hessian_error(&mut nlp, &w, 0.7, &lambda);
                assert!(h <= TOL, "{what}: Hessian error {h:e}");
                assert!(asym <= TOL, "{what}: FD Hessian asymmetry {asym:e}");
            }
        }
    }
}

#[test]
fn each_stage_steps_and_rate_limits_over_its_own_interval() {
    let data = graded_problem(
        TimeGrid::Intervals(GRADED.to_vec()),
        SpeedTerm::Paper,
        false,
    );
    let car = limited();
    let mut nlp = KinematicTranscription::new(car, &data).unwrap();
    assert_eq!(nlp.intervals(), &GRADED);
    let l = nlp.layout().clone();
    let w = random_point(&l, &data, &mut Rng::new(5));
    let m = nlp.num_constraints();
    let mut g = vec![0.0; m];
    nlp.constraints(&w, &mut g).unwrap();
    let (mut lo, mut up) = (vec![0.0; m], vec![0.0; m]);
    nlp.constraint_bounds(&mut lo, &mut up);
    for (k, &dt) in GRADED.iter().enumerate() {
        let z: [f64; 4] = std::array::from_fn(|i| w[l.state_index(k) + i]);
        let u = [w[l.control_index(k)], w[l.control_index(k) + 1]];
        let f = rk4_step(&car, &z, &u, dt);
        let rows = l.dynamics_rows(k);
        for i in 0..4 {
            assert_eq!(g[rows.start + i], w[l.state_index(k + 1) + i] - f[i]);
        }
        let lat = l.lateral_accel_rows(k);
        assert_eq!(g[lat.start + 1], car.lateral_accel(&f, &u));
        let row = l.steer_rate_row(k).unwrap();
        assert_eq!(up[row], 0.4 * dt, "stage {k}");
    }
}

#[test]
fn the_cost_weighs_each_stage_by_its_time() {
    // One term at a time, on a two-stage grid: the second stage lasts three times the first.
    let grid = TimeGrid::Intervals(vec![0.1, 0.3]);
    let start = State::new(25.0, 0.5, 0.1, 10.0);
    let mut data = ProblemData::on_road_with_grid(start, &dlc_corridor, 10.0, grid, 2, 1.0);
    data.previous_control = Some(Control::new(0.0, 0.0));
    let nlp = transcribe(&data);
    let l = nlp.layout().clone();
    let mut w = nlp.initial_guess().to_vec();
    // a_0 = 1, a_1 = 2: accel 1 + 3 * 4; jerk (1 - 0)² + (2 - 1)² 2 * 0.1 / 0.4.
    w[l.control_index(0)] = 1.0;
    w[l.control_index(1)] = 2.0;
    let t = nlp.cost_terms(&w).unwrap();
    assert!((t.accel - 13.0).abs() < 1e-12, "{}", t.accel);
    assert!((t.jerk - 1.5).abs() < 1e-12, "{}", t.jerk);
    // The state terms: step 2 counts three times.
    let mut one = data.clone();
    one.grid = TimeGrid::Uniform { dt: 0.1 };
    let u = transcribe(&one).cost_terms(&w).unwrap();
    let p = |k: usize| {
        let s = l.state_index(k);
        let c = &data.steps[k - 1].corridor;
        (w[s] - c.center_x).powi(2) + (w[s + 1] - c.center_y).powi(2)
    };
    assert!((t.accuracy - (p(1) + 3.0 * p(2))).abs() < 1e-9);
    assert!((u.accuracy - (p(1) + p(2))).abs() < 1e-9);
}

#[test]
fn a_uniform_grid_as_explicit_intervals_gives_the_numbers_of_dt() {
    for speed_term in [SpeedTerm::Paper, SpeedTerm::Directional] {
        let uniform = graded_problem(TimeGrid::Uniform { dt: 0.075 }, speed_term, true);
        let mut explicit = uniform.clone();
        explicit.grid = TimeGrid::Intervals(vec![0.075; uniform.horizon()]);
        let mut a = KinematicTranscription::new(limited(), &uniform).unwrap();
        let mut b = KinematicTranscription::new(limited(), &explicit).unwrap();
        assert_eq!(a.initial_guess(), b.initial_guess());
        let w = random_point(a.layout(), &uniform, &mut Rng::new(9));
        let (n, m) = (a.num_variables(), a.num_constraints());
        assert_eq!(a.objective(&w).unwrap(), b.objective(&w).unwrap());
        let (mut ga, mut gb) = (vec![0.0; n], vec![0.0; n]);
        a.objective_gradient(&w, &mut ga).unwrap();
        b.objective_gradient(&w, &mut gb).unwrap();
        assert_eq!(ga, gb);
        let (mut ca, mut cb) = (vec![0.0; m], vec![0.0; m]);
        a.constraints(&w, &mut ca).unwrap();
        b.constraints(&w, &mut cb).unwrap();
        assert_eq!(ca, cb);
        let (mut la, mut ua, mut lb, mut ub) =
            (vec![0.0; m], vec![0.0; m], vec![0.0; m], vec![0.0; m]);
        a.constraint_bounds(&mut la, &mut ua);
        b.constraint_bounds(&mut lb, &mut ub);
        assert_eq!((la, ua), (lb, ub));
        let nnz = a.jacobian_pattern().nnz();
        let (mut ja, mut jb) = (vec![0.0; nnz], vec![0.0; nnz]);
        a.jacobian_values(&w, &mut ja).unwrap();
        b.jacobian_values(&w, &mut jb).unwrap();
        assert_eq!(ja, jb);
        let lambda: Vec<f64> = (0..m).map(|i| (i as f64 * 0.37).sin()).collect();
        let nnz = a.hessian_pattern().nnz();
        let (mut ha, mut hb) = (vec![0.0; nnz], vec![0.0; nnz]);
        a.hessian_values(&w, 1.3, &lambda, &mut ha).unwrap();
        b.hessian_values(&w, 1.3, &lambda, &mut hb).unwrap();
        assert_eq!(ha, hb);
        assert_eq!(a.cost_terms(&w).unwrap(), b.cost_terms(&w).unwrap());
        let (mut sa, mut sb) = (vec![0.0; n], vec![0.0; n]);
        assert!(a.shift_guess(&w, &mut sa) && b.resample_guess(&w, 0.075, &mut sb));
        assert_eq!(sa, sb);
    }
}

#[test]
fn bad_intervals_are_refused_naming_the_stage() {
    let mut data = graded_problem(
        TimeGrid::Intervals(GRADED.to_vec()),
        SpeedTerm::Paper,
        false,
    );
    let mut bad = GRADED.to_vec();
    bad[4] = f64::NAN;
    data.grid = TimeGrid::Intervals(bad);
    let e = KinematicTranscription::new(limited(), &data).unwrap_err();
    assert!(e.to_string().contains("stage 4"), "{e}");
    data.grid = TimeGrid::Intervals(vec![0.1; 3]);
    let e = KinematicTranscription::new(limited(), &data).unwrap_err();
    assert!(e.to_string().contains("3 intervals"), "{e}");
}

#[test]
fn a_graded_problem_round_trips_through_json() {
    let data = graded_problem(
        TimeGrid::Intervals(GRADED.to_vec()),
        SpeedTerm::Directional,
        true,
    );
    let json = serde_json::to_string(&data).unwrap();
    assert!(json.contains("\"intervals\"") && !json.contains("\"dt\""));
    let back: ProblemData = serde_json::from_str(&json).unwrap();
    assert_eq!(back, data);
}
