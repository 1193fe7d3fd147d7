//! Where an SQP / RTI step's time goes over a double-lane-change closed loop (N = 30, 10 m/s,
//! a = 1; the plant is the model itself: the next state is the plan's state 1), each step
//! warm started from the previous solution shifted by one stage with its multipliers, the
//! way the planner does. Every step is solved `REPEATS` times from the same input and the
//! minimum time is kept (a deterministic solve: the minimum is the noise-free cost).
//!
//! Prints, for full SQP and RTI: median and p90 of the per-step minima, SQP and
//! interior-point iterations (total and per step), the time in QP solves (feedback) and the
//! preparation (minima over the repeats, mean over the steps), and the sum of the objectives (a checksum that the solutions did not change).
//!
//! ```text
//! cargo run --release -p corridor-sqp --example step_profile [-- STEPS REPEATS]
//! ```
//!
//! Environment switches for comparisons: `QP_TOL`, `QP_FORCING`, `QP_TOL_MAX`, `QP_FLOOR`
//! (numbers: the settings of those names), `QP_GUESS=0` (no active-set guess),
//! `PRIMAL_ONLY=1` (warm start without multipliers).
#[path = "../tests/common/mod.rs"]
mod common;

use corridor_mpc::{ProblemData, PAPER_DT, PAPER_HORIZON};
use corridor_nlp::{NlpSolver, Solution};
use corridor_sqp::{SqpSettings, SqpSolver};
use std::time::Duration;

fn percentile(v: &mut [Duration], p: f64) -> Duration {
    v.sort();
    v[((v.len() - 1) as f64 * p).round() as usize]
}

fn run(name: &str, settings: SqpSettings, steps: usize, repeats: usize) {
    let mut solver = SqpSolver::new(settings).expect("settings");
    let data = common::dlc_problem(0.0, 0.0, 1.0);
    let mut nlp = common::transcribe(&data);
    // The first step converged by full SQP (RTI starts from a converged point, like the
    // planner after its first step).
    let mut first = SqpSolver::new(SqpSettings::default()).expect("settings");
    let mut sol = first.solve(&mut nlp, None).expect("first step");
    let layout = nlp.layout().clone();
    let mut times = Vec::new();
    let (mut sqp_it, mut qp_it, mut qps, mut guesses, mut pd_tests) =
        (0usize, 0u32, 0u32, 0u32, 0u32);
    let (mut prep, mut feed) = (Duration::ZERO, Duration::ZERO);
    let mut objective_sum = 0.0;
    let mut guess = vec![0.0; sol.x.len()];
    let mut out = Solution::empty();
    // PRIMAL_ONLY=1: the warm start without multipliers (as the planner's pushed starts).
    let primal_only = std::env::var("PRIMAL_ONLY").is_ok_and(|v| v == "1");
    for _ in 0..steps {
        let z1 = nlp.state_at(&sol.x, 1).expect("state 1");
        let data = ProblemData::on_road(
            z1,
            &common::dlc_corridor,
            10.0,
            PAPER_HORIZON,
            PAPER_DT,
            1.0,
        );
        nlp.update(&data).expect("update");
        layout.shift_guess(&sol.x, &mut guess);
        let mut best = Duration::MAX;
        let (mut best_prep, mut best_feed) = (Duration::MAX, Duration::MAX);
        for _ in 0..repeats {
            nlp.set_initial_guess(&guess).expect("guess");
            solver
                .solve_into(
                    &mut nlp,
                    (!primal_only).then_some(&sol.multipliers),
                    &mut out,
                )
                .expect("solve");
            best = best.min(out.solve_time);
            best_prep = best_prep.min(solver.last_report().preparation);
            best_feed = best_feed.min(solver.last_report().feedback);
        }
        assert!(out.status.delivered(), "{name}: {:?}", out.status);
        let r = solver.last_report();
        times.push(best);
        sqp_it += out.iterations;
        qp_it += r.qp_iterations;
        qps += r.banded_qps + r.clarabel_qps;
        guesses += r.active_set_guesses;
        pd_tests += r.convexification_tests;
        prep += best_prep;
        feed += best_feed;
        objective_sum += out.objective;
        std::mem::swap(&mut sol, &mut out);
    }
    let n = steps as f64;
    let med = percentile(&mut times, 0.5);
    let p90 = percentile(&mut times, 0.9);
    println!(
        "{name:8} median {:7.1} µs  p90 {:7.1} µs | SQP it/step {:.2}  QPs/step {:.2}  IP it/step {:.2} ({:.2} per QP, {:.0} % by the active-set guess; {:.2} definiteness tests per QP) | prep {:6.1} µs  QP+step {:6.1} µs per step (minima) | sum f = {objective_sum:.12e}",
        med.as_secs_f64() * 1e6,
        p90.as_secs_f64() * 1e6,
        sqp_it as f64 / n,
        qps as f64 / n,
        qp_it as f64 / n,
        qp_it as f64 / qps.max(1) as f64,
        100.0 * guesses as f64 / qps.max(1) as f64,
        pd_tests as f64 / qps.max(1) as f64,
        prep.as_secs_f64() * 1e6 / n,
        feed.as_secs_f64() * 1e6 / n,
    );
}

fn main() {
    let args: Vec<usize> = std::env::args()
        .skip(1)
        .filter_map(|a| a.parse().ok())
        .collect();
    let steps = args.first().copied().unwrap_or(60);
    let repeats = args.get(1).copied().unwrap_or(5);
    let tweak = |mut s: SqpSettings| {
        if let Some(t) = std::env::var("QP_TOL").ok().and_then(|v| v.parse().ok()) {
            s.qp_tolerance = t;
        }
        if let Some(t) = std::env::var("QP_FORCING")
            .ok()
            .and_then(|v| v.parse().ok())
        {
            s.qp_forcing = t;
        }
        if let Some(t) = std::env::var("QP_TOL_MAX")
            .ok()
            .and_then(|v| v.parse().ok())
        {
            s.qp_tolerance_max = t;
        }
        if let Some(t) = std::env::var("QP_FLOOR").ok().and_then(|v| v.parse().ok()) {
            s.qp_warm_start = Some(t);
        }
        if std::env::var("QP_GUESS").is_ok_and(|v| v == "0") {
            s.qp_active_set_guess = false;
        }
        s
    };
    run("sqp", tweak(SqpSettings::default()), steps, repeats);
    run("sqp-rti", tweak(SqpSettings::rti()), steps, repeats);
}
