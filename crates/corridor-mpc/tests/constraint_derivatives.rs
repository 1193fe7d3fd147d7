//! Corridor rows, the keep-out circle and an arbitrary user expression: Jacobian and
//! curvature against central finite differences at random points.

mod common;

use common::*;
use corridor_api::{Constraint, Expr, State};
use corridor_mpc::{Nlp, ProblemData};

fn with_constraints(horizon: usize) -> ProblemData {
    let mut data = dlc_problem(State::new(25.0, 0.5, 0.1, 10.0), horizon, 1.0);
    for (i, step) in data.steps.iter_mut().enumerate() {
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

fn check_rows(rows_of: impl Fn(&corridor_mpc::Layout) -> Vec<usize>, seeds: u64) {
    let data = with_constraints(8);
    let mut nlp = transcribe(&data);
    let layout = nlp.layout().clone();
    let rows = rows_of(&layout);
    for seed in 1..=seeds {
        let w = random_point(&layout, &data, &mut Rng::new(seed));
        for &r in &rows {
            let e = jacobian_error(&mut nlp, &w, Some(r..r + 1));
            assert!(
                e <= TOL,
                "row {r:?} ({:?}): Jacobian error {e:e}",
                layout.row_kind(r)
            );
        }
        let mut rng = Rng::new(seed + 50);
        let mut lambda = vec![0.0; nlp.num_constraints()];
        for &r in &rows {
            lambda[r] = rng.uniform(0.0, 3.0);
        }
        let (h, asym) = hessian_error(&mut nlp, &w, 0.0, &lambda);
        assert!(h <= TOL, "Hessian error {h:e}");
        assert!(asym <= TOL, "asymmetry {asym:e}");
    }
}

#[test]
fn corridor_rows() {
    check_rows(|l| l.all_corridor_rows().collect(), 3);
}

#[test]
fn keep_out_circle_rows() {
    check_rows(
        |l| {
            (1..=l.horizon())
                .step_by(2)
                .map(|k| l.user_rows(k).start)
                .collect()
        },
        3,
    );
}

#[test]
fn user_expression_rows() {
    check_rows(
        |l| (1..=l.horizon()).map(|k| l.user_rows(k).end - 1).collect(),
        3,
    );
}

#[test]
fn the_full_lagrangian_at_n30() {
    let data = with_constraints(30);
    let mut nlp = transcribe(&data);
    let layout = nlp.layout().clone();
    let w = random_point(&layout, &data, &mut Rng::new(5));
    let e = jacobian_error(&mut nlp, &w, None);
    assert!(e <= TOL, "Jacobian error {e:e}");
    let mut rng = Rng::new(6);
    let lambda: Vec<f64> = (0..nlp.num_constraints())
        .map(|_| rng.uniform(-1.0, 1.0))
        .collect();
    let (h, asym) = hessian_error(&mut nlp, &w, 0.7, &lambda);
    assert!(h <= TOL, "Hessian error {h:e}");
    assert!(asym <= TOL, "asymmetry {asym:e}");
}

#[test]
fn constraint_values_are_the_expressions() {
    let data = with_constraints(4);
    let mut nlp = transcribe(&data);
    let layout = nlp.layout().clone();
    let w = random_point(&layout, &data, &mut Rng::new(3));
    let mut g = vec![0.0; nlp.num_constraints()];
    nlp.constraints(&w, &mut g).unwrap();
    for k in 1..=layout.horizon() {
        let s = layout.state_index(k);
        let z = State::new(w[s], w[s + 1], w[s + 2], w[s + 3]);
        let step = &data.steps[k - 1];
        for (r, c) in layout.user_rows(k).zip(&step.constraints) {
            assert_eq!(g[r], c.evaluate(&z));
        }
        let [left, right] = step.corridor.boundaries();
        let rows = layout.corridor_rows(k);
        assert_eq!(g[rows.start], left.residual(z.x, z.y));
        assert_eq!(g[rows.start + 1], right.residual(z.x, z.y));
    }
    let s0 = layout.state_index(0);
    assert_eq!(g[0], w[s0] - data.initial_state.x);
    assert_eq!(g[3], w[s0 + 3] - data.initial_state.v);
}
