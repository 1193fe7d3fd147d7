//! One full evaluation set — f, grad f, g, Jacobian values, Hessian values — of the
//! transcribed double-lane-change MPC problem, for N = 10 … 200 (should scale linearly).

#![allow(missing_docs)] // criterion_group! generates undocumented public functions

use corridor_api::{Constraint, CorridorSample, Expr, State};
use corridor_models::KinematicBicycle;
use corridor_mpc::{MpcTranscription, Nlp, ProblemData, PAPER_DT};
use criterion::{black_box, criterion_group, criterion_main, BenchmarkId, Criterion};
use std::time::Duration;

fn dlc_corridor(x: f64, _y: f64, s: f64) -> CorridorSample {
    let xc = x + s;
    let c = corridor_test_problems::dlc::double_lane_change(xc);
    CorridorSample::new(xc, c.y, c.slope.atan(), 2.5, 2.5)
}

struct Buffers {
    w: Vec<f64>,
    grad: Vec<f64>,
    g: Vec<f64>,
    jac: Vec<f64>,
    hess: Vec<f64>,
    lambda: Vec<f64>,
}

fn setup(horizon: usize, with_user: bool) -> (MpcTranscription<KinematicBicycle>, Buffers) {
    let mut data = ProblemData::on_road(
        State::new(20.0, 0.0, 0.0, 10.0),
        &dlc_corridor,
        10.0,
        horizon,
        PAPER_DT,
        1.0,
    );
    if with_user {
        for step in &mut data.steps {
            step.constraints
                .push(Constraint::keep_out_circle(40.0, 1.0, 1.5));
            step.constraints.push(Constraint::custom(
                Expr::y().atan2(Expr::x()) * Expr::v() - Expr::psi().sin(),
            ));
        }
    }
    let nlp = MpcTranscription::new(KinematicBicycle::paper(), &data).expect("valid problem");
    let (n, m) = (nlp.num_variables(), nlp.num_constraints());
    let mut w = vec![0.0; n];
    nlp.initial_point(&mut w);
    let b = Buffers {
        w,
        grad: vec![0.0; n],
        g: vec![0.0; m],
        jac: vec![0.0; nlp.jacobian_pattern().nnz()],
        hess: vec![0.0; nlp.hessian_pattern().nnz()],
        lambda: (0..m).map(|i| 0.1 + (i % 7) as f64 * 0.05).collect(),
    };
    (nlp, b)
}

fn evaluate_all(nlp: &mut MpcTranscription<KinematicBicycle>, b: &mut Buffers) -> f64 {
    let f = nlp.objective(&b.w).expect("objective");
    nlp.objective_gradient(&b.w, &mut b.grad).expect("gradient");
    nlp.constraints(&b.w, &mut b.g).expect("constraints");
    nlp.jacobian_values(&b.w, &mut b.jac).expect("jacobian");
    nlp.hessian_values(&b.w, 1.0, &b.lambda, &mut b.hess)
        .expect("hessian");
    f + b.hess[0] + b.jac[0]
}

fn bench(c: &mut Criterion) {
    let mut group = c.benchmark_group("evaluation_set");
    for horizon in [10, 20, 30, 50, 100, 200] {
        let (mut nlp, mut b) = setup(horizon, false);
        group.bench_with_input(BenchmarkId::new("dlc", horizon), &horizon, |bench, _| {
            bench.iter(|| black_box(evaluate_all(&mut nlp, &mut b)))
        });
    }
    let (mut nlp, mut b) = setup(30, true);
    group.bench_function(BenchmarkId::new("dlc+circle+expr", 30), |bench| {
        bench.iter(|| black_box(evaluate_all(&mut nlp, &mut b)))
    });
    group.finish();

    let mut parts = c.benchmark_group("evaluation_parts_n30");
    let (mut nlp, mut b) = setup(30, false);
    parts.bench_function("objective", |bench| {
        bench.iter(|| black_box(nlp.objective(&b.w).expect("objective")))
    });
    parts.bench_function("gradient", |bench| {
        bench.iter(|| nlp.objective_gradient(&b.w, &mut b.grad).expect("gradient"))
    });
    parts.bench_function("constraints", |bench| {
        bench.iter(|| nlp.constraints(&b.w, &mut b.g).expect("constraints"))
    });
    parts.bench_function("jacobian", |bench| {
        bench.iter(|| nlp.jacobian_values(&b.w, &mut b.jac).expect("jacobian"))
    });
    parts.bench_function("hessian", |bench| {
        bench.iter(|| {
            nlp.hessian_values(&b.w, 1.0, &b.lambda, &mut b.hess)
                .expect("hessian")
        })
    });
    parts.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default()
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(2))
        .sample_size(40);
    targets = bench
}
criterion_main!(benches);
