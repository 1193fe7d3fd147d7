//! The soft corridor (exact L1 penalty): slacks at the end of the decision vector, softened
//! corridor rows, derivatives against central finite differences, warm-start shift of the
//! slacks, and the guess lifted onto the softened rows.

mod common;

use common::*;
use corridor_api::{Constraint, State};
use corridor_mpc::{CorridorConstraint, DataError, Layout, Nlp, ProblemData, Rebuilt};

const PENALTY: f64 = 250.0;

fn soft(mut data: ProblemData) -> ProblemData {
    data.corridor = CorridorConstraint::Soft { penalty: PENALTY };
    data
}

/// A short double-lane-change step with a keep-out circle at every other step, soft corridor.
fn problem(horizon: usize) -> ProblemData {
    let mut data = soft(dlc_problem(State::new(25.0, 0.5, 0.1, 10.0), horizon, 1.0));
    for (i, step) in data.steps.iter_mut().enumerate() {
        if i % 2 == 0 {
            let c = &step.corridor;
            step.constraints.push(Constraint::keep_out_circle(
                c.center_x + 3.0,
                c.center_y - 1.0,
                1.5,
            ));
        }
    }
    data
}

#[test]
fn slacks_sit_at_the_end_and_the_stage_indices_do_not_move() {
    let hard = Layout::new(5, 4, 2, &[0, 1, 0, 2, 0]);
    let soft = hard.clone().with_corridor_slacks(true);
    assert!(!hard.has_corridor_slacks() && soft.has_corridor_slacks());
    assert_eq!(soft.num_variables(), hard.num_variables() + 5);
    assert_eq!(soft.num_constraints(), hard.num_constraints());
    assert_eq!(soft.num_shooting_variables(), hard.num_variables());
    for k in 0..=5 {
        assert_eq!(soft.state_range(k), hard.state_range(k));
    }
    assert_eq!(
        soft.slack_range(),
        hard.num_variables()..hard.num_variables() + 5
    );
    assert_eq!(soft.slack_index(1), Some(hard.num_variables()));
    assert_eq!(soft.slack_index(5), Some(hard.num_variables() + 4));
    assert_eq!(soft.slack_index(0), None);
    assert_eq!(soft.slack_index(6), None);
    assert_eq!(hard.slack_index(1), None);
    assert!(hard.slack_range().is_empty());
}

#[test]
fn shift_moves_the_slacks_with_their_steps() {
    let l = Layout::new(4, 4, 2, &[0; 4]).with_corridor_slacks(true);
    let prev: Vec<f64> = (0..l.num_variables()).map(|i| i as f64).collect();
    let mut out = vec![f64::NAN; l.num_variables()];
    assert!(l.shift_guess(&prev, &mut out));
    for k in 1..4 {
        assert_eq!(
            out[l.slack_index(k).unwrap()],
            prev[l.slack_index(k + 1).unwrap()]
        );
    }
    assert_eq!(
        out[l.slack_index(4).unwrap()],
        prev[l.slack_index(4).unwrap()]
    );
    for k in 0..4 {
        assert_eq!(out[l.state_index(k)], prev[l.state_index(k + 1)]);
    }
    assert!(out.iter().all(|v| v.is_finite()));
}

#[test]
fn rows_objective_and_bounds_carry_the_slacks() {
    let data = problem(6);
    let mut nlp = transcribe(&data);
    let layout = nlp.layout().clone();
    assert_eq!(nlp.num_variables(), layout.num_shooting_variables() + 6);
    let mut w = random_point(&layout, &data, &mut Rng::new(7));
    let mut g_hard = vec![0.0; nlp.num_constraints()];
    nlp.constraints(&w, &mut g_hard).unwrap();
    let f0 = nlp.objective(&w).unwrap();
    for k in 1..=6 {
        w[layout.slack_index(k).unwrap()] = 0.1 * k as f64;
    }
    let mut g = vec![0.0; nlp.num_constraints()];
    nlp.constraints(&w, &mut g).unwrap();
    for k in 1..=6 {
        for r in layout.corridor_rows(k) {
            assert!((g[r] - (g_hard[r] - 0.1 * k as f64)).abs() < 1e-12);
        }
    }
    let sum: f64 = (1..=6).map(|k| 0.1 * k as f64).sum();
    let f1 = nlp.objective(&w).unwrap();
    assert!((f1 - f0 - PENALTY * sum).abs() < 1e-9 * f1.abs().max(1.0));
    let (mut lo, mut up) = (vec![0.0; w.len()], vec![0.0; w.len()]);
    nlp.variable_bounds(&mut lo, &mut up);
    for i in layout.slack_range() {
        assert_eq!((lo[i], up[i]), (0.0, f64::INFINITY));
    }
    // Positions outside: a softened row is no violation of the NLP once the slack covers it,
    // but the excess in metres is reported.
    let k = 3;
    let c = data.steps[k - 1].corridor;
    let (nx, ny) = c.left_normal();
    let s = layout.state_index(k);
    w[s] = c.center_x + nx * (c.left + 0.4);
    w[s + 1] = c.center_y + ny * (c.left + 0.4);
    nlp.fit_slacks(&mut w);
    assert!((w[layout.slack_index(k).unwrap()] - 0.4).abs() < 1e-9);
    let (excess, at) = nlp.corridor_excess(&w).unwrap();
    assert!(excess >= 0.4 - 1e-9, "{excess}");
    let nlp_rows = nlp.max_violation(&w).unwrap();
    let corridor_rows_ok = layout
        .all_corridor_rows()
        .all(|r| nlp_rows.at != Some(corridor_mpc::ViolationAt::Row(layout.row_kind(r).unwrap())));
    assert!(corridor_rows_ok, "{nlp_rows:?}");
    assert!(at.is_some());
}

#[test]
fn derivatives_match_finite_differences() {
    let data = problem(6);
    let mut nlp = transcribe(&data);
    let layout = nlp.layout().clone();
    for seed in 1..=3 {
        let mut rng = Rng::new(seed);
        let mut w = random_point(&layout, &data, &mut rng);
        for i in layout.slack_range() {
            w[i] = rng.uniform(0.0, 1.0);
        }
        // The paper's 1e3 speed weight makes |f| ~ 1e5 at random points: a larger FD step.
        let e = with_fd_step(1e-3, || gradient_error(&mut nlp, &w));
        assert!(e <= TOL, "gradient error {e:e}");
        let e = jacobian_error(&mut nlp, &w, None);
        assert!(e <= TOL, "Jacobian error {e:e}");
        let mut lambda = vec![0.0; nlp.num_constraints()];
        for l in &mut lambda {
            *l = rng.uniform(-2.0, 2.0);
        }
        let (h, asym) = with_fd_step(1e-3, || hessian_error(&mut nlp, &w, 0.7, &lambda));
        assert!(h <= TOL, "Hessian error {h:e}");
        assert!(asym <= TOL, "asymmetry {asym:e}");
    }
    // The rows are linear in the slacks: the Hessian pattern has no slack entry.
    let slacks = layout.slack_range();
    assert!(nlp
        .hessian_pattern()
        .iter()
        .all(|(r, c)| !slacks.contains(&r) && !slacks.contains(&c)));
    // And the Jacobian has exactly one -1 per corridor row in its slack column.
    let p = nlp.jacobian_pattern().clone();
    let in_slack = p.iter().filter(|(_, c)| slacks.contains(c)).count();
    assert_eq!(in_slack, layout.all_corridor_rows().len());
}

#[test]
fn the_guess_is_lifted_onto_the_softened_rows() {
    // The car starts 2 m outside the 2.5 m half-width corridor, to the left.
    let data = soft(dlc_problem(State::new(5.0, 4.5, 0.0, 10.0), 8, 1.0));
    let mut nlp = transcribe(&data);
    let layout = nlp.layout().clone();
    let w = nlp.initial_guess().to_vec();
    let mut g = vec![0.0; nlp.num_constraints()];
    nlp.constraints(&w, &mut g).unwrap();
    assert!(layout.all_corridor_rows().all(|r| g[r] <= 1e-12));
    assert!(w[layout.slack_index(1).unwrap()] > 1.5);
    assert!(nlp.max_violation(&w).unwrap().max < 1e-9);
    // set_initial_guess raises slacks, never lowers them.
    let mut low = w.clone();
    low[layout.slack_range()].fill(0.0);
    let big = layout.slack_index(2).unwrap();
    low[big] = 50.0;
    nlp.set_initial_guess(&low).unwrap();
    let lifted = nlp.initial_guess();
    assert_eq!(lifted[big], 50.0);
    assert!(
        (lifted[layout.slack_index(1).unwrap()] - w[layout.slack_index(1).unwrap()]).abs() < 1e-12
    );
}

#[test]
fn switching_hard_and_soft_rebuilds_and_bad_penalties_are_refused() {
    let hard = dlc_problem(State::new(25.0, 0.5, 0.1, 10.0), 6, 1.0);
    let mut nlp = transcribe(&hard);
    let n_hard = nlp.num_variables();
    assert_eq!(
        nlp.update(&soft(hard.clone())).unwrap(),
        Rebuilt::Everything
    );
    assert_eq!(nlp.num_variables(), n_hard + 6);
    let mut other = soft(hard.clone());
    other.corridor = CorridorConstraint::Soft { penalty: 10.0 };
    assert_eq!(nlp.update(&other).unwrap(), Rebuilt::NumbersOnly);
    assert_eq!(nlp.corridor(), CorridorConstraint::Soft { penalty: 10.0 });
    for penalty in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        let mut bad = hard.clone();
        bad.corridor = CorridorConstraint::Soft { penalty };
        let err = nlp.update(&bad).unwrap_err();
        assert!(
            matches!(err, DataError::InvalidCorridorPenalty { .. }),
            "{err}"
        );
    }
    assert_eq!(nlp.update(&hard).unwrap(), Rebuilt::Everything);
    assert_eq!(nlp.num_variables(), n_hard);
    // JSON: the field is optional (hard) and round-trips.
    let text = serde_json::to_string(&other).unwrap();
    let back: ProblemData = serde_json::from_str(&text).unwrap();
    assert_eq!(back.corridor, other.corridor);
}
