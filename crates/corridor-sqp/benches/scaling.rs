//! Per-step time against the horizon: one double-lane-change MPC step (10 m/s, a = 1,
//! dt = 0.075 s) for N = 10, 20, 50, 100, 200, warm started from the previous step's solution
//! shifted by one step, solved by Ipopt, full SQP and one RTI step, in the same run; then a
//! table of minima (whole step, QP time, interior-point iterations and time per iteration)
//! for both QP solvers.
//!
//! ```text
//! cargo bench -p corridor-sqp --bench scaling
//! ```
#![allow(missing_docs)] // criterion_group! generates undocumented public functions

#[path = "../tests/common/mod.rs"]
mod common;

use common::transcribe;
use corridor_ipopt::{IpoptSettings, IpoptSolver};
use corridor_mpc::{KinematicTranscription, ProblemData, PAPER_DT};
use corridor_nlp::{Multipliers, NlpSolver};
use corridor_sqp::{QpSolver, SqpSettings, SqpSolver};
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use std::time::Duration;

/// Horizons measured.
const HORIZONS: [usize; 5] = [10, 20, 50, 100, 200];

/// The step after the one at 20 m with horizon `n`: problem, shifted guess and multipliers.
fn next_step(n: usize) -> (KinematicTranscription, Vec<f64>, Multipliers) {
    let (y0, slope) = common::dlc_center(20.0);
    let start = corridor_api::State::new(20.0, y0 + 0.3, slope.atan(), 10.0);
    let road = common::dlc_corridor;
    let mut first = transcribe(&ProblemData::on_road(start, &road, 10.0, n, PAPER_DT, 1.0));
    let mut sqp = SqpSolver::new(SqpSettings::default()).expect("settings");
    let s = sqp.solve(&mut first, None).expect("first step solves");
    assert!(s.status.is_success(), "N = {n}: {:?}", s.status);
    let layout = first.layout().clone();
    let z1 = first.state_at(&s.x, 1).expect("state 1");
    let mut nlp = transcribe(&ProblemData::on_road(z1, &road, 10.0, n, PAPER_DT, 1.0));
    let mut guess = vec![0.0; s.x.len()];
    layout.shift_guess(&s.x, &mut guess);
    nlp.set_initial_guess(&guess).expect("guess");
    (nlp, guess, s.multipliers)
}

fn bench(c: &mut Criterion) {
    let mut group = c.benchmark_group("dlc_step_scaling");
    group
        .sample_size(15)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(2));
    for n in HORIZONS {
        let (mut nlp, guess, warm) = next_step(n);
        let mut ipopt = IpoptSolver::new(IpoptSettings::default()).expect("settings");
        let mut sqp = SqpSolver::new(SqpSettings::default()).expect("settings");
        let mut rti = SqpSolver::new(SqpSettings::rti()).expect("settings");
        let solvers: [(&str, &mut dyn NlpSolver); 3] = [
            ("ipopt", &mut ipopt),
            ("sqp", &mut sqp),
            ("sqp_rti", &mut rti),
        ];
        for (name, solver) in solvers {
            nlp.set_initial_guess(&guess).expect("guess");
            let s = solver.solve(&mut nlp, Some(&warm)).expect("solve");
            assert!(s.status.delivered(), "{name}, N = {n}: {:?}", s.status);
            group.bench_with_input(BenchmarkId::new(name, n), &n, |b, _| {
                b.iter(|| {
                    nlp.set_initial_guess(&guess).expect("guess");
                    solver.solve(&mut nlp, Some(&warm)).expect("solve")
                })
            });
        }
    }
    group.finish();
    // Medians (robust on a busy machine): whole step and the QP part (feedback) of the SQP
    // variants, banded QP vs Clarabel, Ipopt in the same run.
    eprintln!(
        "N | ipopt | sqp (QP) | sqp clarabel (QP) | rti (QP) | rti clarabel (QP)  [min us of 30; QP = feedback; QP iterations, us per QP iteration, preparation]"
    );
    for n in HORIZONS {
        let (mut nlp, guess, warm) = next_step(n);
        let mut ipopt = IpoptSolver::new(IpoptSettings::default()).expect("settings");
        let mut t_ipopt = Vec::new();
        for _ in 0..30 {
            nlp.set_initial_guess(&guess).expect("guess");
            let t = std::time::Instant::now();
            ipopt.solve(&mut nlp, Some(&warm)).expect("solve");
            t_ipopt.push(t.elapsed());
        }
        let mut line = format!("{n} | {:.0}", minimum(t_ipopt).as_secs_f64() * 1e6);
        for settings in [
            SqpSettings::default(),
            SqpSettings::default().with_qp_solver(QpSolver::Clarabel),
            SqpSettings::rti(),
            SqpSettings::rti().with_qp_solver(QpSolver::Clarabel),
        ] {
            let mut solver = SqpSolver::new(settings).expect("settings");
            let (mut total, mut feed, mut prep) = (Vec::new(), Vec::new(), Vec::new());
            for _ in 0..30 {
                nlp.set_initial_guess(&guess).expect("guess");
                let t = std::time::Instant::now();
                solver.solve(&mut nlp, Some(&warm)).expect("solve");
                total.push(t.elapsed());
                feed.push(solver.last_report().feedback);
                prep.push(solver.last_report().preparation);
            }
            let r = *solver.last_report();
            let iters = r.qp_iterations.max(1);
            let feed = minimum(feed).as_secs_f64() * 1e6;
            line += &format!(
                " | {:.0} ({:.0}; {iters} it, {:.1}/it; prep {:.0}; banded/Clarabel QPs {}/{})",
                minimum(total).as_secs_f64() * 1e6,
                feed,
                feed / f64::from(iters),
                minimum(prep).as_secs_f64() * 1e6,
                r.banded_qps,
                r.clarabel_qps
            );
        }
        eprintln!("{line}");
    }
}

fn minimum(v: Vec<Duration>) -> Duration {
    v.into_iter().min().unwrap_or_default()
}

criterion_group!(benches, bench);
criterion_main!(benches);
