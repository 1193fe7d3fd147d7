//! One double-lane-change MPC step (N = 30, 10 m/s, paper weights a = 1) warm started from the
//! previous step's solution shifted by one step: Ipopt vs full SQP vs one RTI step, in the
//! same run, each with the banded QP solver (default) and with Clarabel. Also prints the RTI
//! step's preparation and feedback times, and medians and minima of all five interleaved in
//! one loop (with the ratios to Ipopt).
//!
//! ```text
//! cargo bench -p corridor-sqp --bench dlc_step
//! ```
#![allow(missing_docs)] // criterion_group! generates undocumented public functions

#[path = "../tests/common/mod.rs"]
mod common;

use common::{dlc_problem, transcribe};
use corridor_ipopt::{IpoptSettings, IpoptSolver};
use corridor_mpc::KinematicTranscription;
use corridor_nlp::{Multipliers, NlpSolver};
use corridor_sqp::{QpSolver, SqpSettings, SqpSolver};
use criterion::{criterion_group, criterion_main, Criterion};
use std::time::Duration;

/// The problem at 20.75 m (one step after 20 m), its shifted warm start and multipliers.
fn next_step() -> (KinematicTranscription, Vec<f64>, Multipliers) {
    let mut first = transcribe(&dlc_problem(20.0, 0.3, 1.0));
    let mut sqp = SqpSolver::new(SqpSettings::default()).expect("settings");
    let s = sqp.solve(&mut first, None).expect("first step solves");
    let layout = first.layout().clone();
    let z1 = first.state_at(&s.x, 1).expect("state 1");
    let road = common::dlc_corridor;
    let data = corridor_mpc::ProblemData::on_road(
        z1,
        &road,
        10.0,
        corridor_mpc::PAPER_HORIZON,
        corridor_mpc::PAPER_DT,
        1.0,
    );
    let mut nlp = transcribe(&data);
    let mut guess = vec![0.0; s.x.len()];
    layout.shift_guess(&s.x, &mut guess);
    nlp.set_initial_guess(&guess).expect("guess");
    (nlp, guess, s.multipliers)
}

fn median(mut v: Vec<Duration>) -> Duration {
    v.sort();
    v[v.len() / 2]
}

fn bench(c: &mut Criterion) {
    let (mut nlp, guess, warm) = next_step();
    let mut ipopt = IpoptSolver::new(IpoptSettings::default()).expect("settings");
    let mut sqp = SqpSolver::new(SqpSettings::default()).expect("settings");
    let mut rti = SqpSolver::new(SqpSettings::rti()).expect("settings");
    let mut sqp_c = SqpSolver::new(SqpSettings::default().with_qp_solver(QpSolver::Clarabel))
        .expect("settings");
    let mut rti_c =
        SqpSolver::new(SqpSettings::rti().with_qp_solver(QpSolver::Clarabel)).expect("settings");

    let mut group = c.benchmark_group("dlc_step_n30");
    group
        .sample_size(30)
        .measurement_time(Duration::from_secs(4));
    group.bench_function("ipopt", |b| {
        b.iter(|| {
            nlp.set_initial_guess(&guess).expect("guess");
            ipopt.solve(&mut nlp, Some(&warm)).expect("solve")
        })
    });
    group.bench_function("sqp", |b| {
        b.iter(|| {
            nlp.set_initial_guess(&guess).expect("guess");
            sqp.solve(&mut nlp, Some(&warm)).expect("solve")
        })
    });
    group.bench_function("sqp_rti", |b| {
        b.iter(|| {
            nlp.set_initial_guess(&guess).expect("guess");
            rti.solve(&mut nlp, Some(&warm)).expect("solve")
        })
    });
    group.bench_function("sqp_clarabel", |b| {
        b.iter(|| {
            nlp.set_initial_guess(&guess).expect("guess");
            sqp_c.solve(&mut nlp, Some(&warm)).expect("solve")
        })
    });
    group.bench_function("sqp_rti_clarabel", |b| {
        b.iter(|| {
            nlp.set_initial_guess(&guess).expect("guess");
            rti_c.solve(&mut nlp, Some(&warm)).expect("solve")
        })
    });
    group.finish();

    for (name, solver) in [("banded", &mut rti), ("clarabel", &mut rti_c)] {
        let (mut prep, mut feed, mut total) = (Vec::new(), Vec::new(), Vec::new());
        for _ in 0..200 {
            nlp.set_initial_guess(&guess).expect("guess");
            let t = std::time::Instant::now();
            solver.solve(&mut nlp, Some(&warm)).expect("solve");
            total.push(t.elapsed());
            let r = solver.last_report();
            prep.push(r.preparation);
            feed.push(r.feedback);
        }
        let r = *solver.last_report();
        eprintln!(
            "RTI step ({name} QP): median total {:?} (min {:?}), preparation {:?}, feedback {:?} (min {:?}); {} QP iterations, QPs banded/Clarabel {}/{}",
            median(total.clone()),
            total.iter().min().copied().unwrap_or_default(),
            median(prep),
            median(feed.clone()),
            feed.iter().min().copied().unwrap_or_default(),
            r.qp_iterations,
            r.banded_qps,
            r.clarabel_qps
        );
    }
    // Whole-step times of all five in one loop (median and minimum of 100, interleaved so
    // that the machine's load hits them alike).
    let mut times: [Vec<Duration>; 5] = Default::default();
    for _ in 0..100 {
        let solvers: [&mut dyn NlpSolver; 5] =
            [&mut ipopt, &mut sqp, &mut rti, &mut sqp_c, &mut rti_c];
        for (t, solver) in times.iter_mut().zip(solvers) {
            nlp.set_initial_guess(&guess).expect("guess");
            let start = std::time::Instant::now();
            solver.solve(&mut nlp, Some(&warm)).expect("solve");
            t.push(start.elapsed());
        }
    }
    let names = [
        "ipopt",
        "sqp",
        "sqp_rti",
        "sqp_clarabel",
        "sqp_rti_clarabel",
    ];
    let ipopt_median = median(times[0].clone());
    for (name, t) in names.iter().zip(times) {
        let min = t.iter().min().copied().unwrap_or_default();
        let med = median(t);
        eprintln!(
            "{name}: median {med:?} (min {min:?}), Ipopt / this = {:.2}",
            ipopt_median.as_secs_f64() / med.as_secs_f64()
        );
    }
    for (name, solver) in [("banded", &mut sqp), ("clarabel", &mut sqp_c)] {
        nlp.set_initial_guess(&guess).expect("guess");
        let s = solver.solve(&mut nlp, Some(&warm)).expect("solve");
        let r = *solver.last_report();
        eprintln!(
            "full SQP ({name} QP): {:?}, {} iterations, f = {:.12e}, {} QP iterations, QPs banded/Clarabel {}/{}, preparation {:?}, feedback {:?}",
            s.status,
            s.iterations,
            s.objective,
            r.qp_iterations,
            r.banded_qps,
            r.clarabel_qps,
            r.preparation,
            r.feedback
        );
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
