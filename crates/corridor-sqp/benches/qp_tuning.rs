//! Clarabel tolerance against RTI / SQP step time and accuracy on one DLC step (N = 30).
//!
//! ```text
//! cargo bench -p corridor-sqp --bench qp_tuning
//! ```
#![allow(missing_docs)]

#[path = "../tests/common/mod.rs"]
mod common;

use common::{dlc_problem, relative, transcribe};
use corridor_ipopt::{IpoptSettings, IpoptSolver};
use corridor_mpc::{ProblemData, PAPER_DT, PAPER_HORIZON};
use corridor_nlp::NlpSolver;
use corridor_sqp::{SqpSettings, SqpSolver};
use std::time::{Duration, Instant};

fn main() {
    let mut first = transcribe(&dlc_problem(20.0, 0.3, 1.0));
    let mut sqp = SqpSolver::new(SqpSettings::default()).expect("settings");
    let s = sqp.solve(&mut first, None).expect("solve");
    let layout = first.layout().clone();
    let z1 = first.state_at(&s.x, 1).expect("state");
    let road = common::dlc_corridor;
    let data = ProblemData::on_road(z1, &road, 10.0, PAPER_HORIZON, PAPER_DT, 1.0);
    let mut nlp = transcribe(&data);
    let mut guess = vec![0.0; s.x.len()];
    layout.shift_guess(&s.x, &mut guess);
    let warm = s.multipliers;
    nlp.set_initial_guess(&guess).expect("guess");
    let mut ipopt = IpoptSolver::new(IpoptSettings::default()).expect("settings");
    let reference = ipopt.solve(&mut nlp, None).expect("solve").objective;
    for tol in [1e-10, 1e-8, 1e-6, 1e-4] {
        for rti in [true, false] {
            let settings = SqpSettings {
                qp_tolerance: tol,
                rti,
                ..SqpSettings::default()
            };
            let mut solver = SqpSolver::new(settings).expect("settings");
            let mut times: Vec<Duration> = Vec::new();
            let mut last = None;
            for _ in 0..300 {
                nlp.set_initial_guess(&guess).expect("guess");
                let t = Instant::now();
                let s = solver.solve(&mut nlp, Some(&warm)).expect("solve");
                times.push(t.elapsed());
                last = Some(s);
            }
            times.sort();
            let s = last.expect("solved");
            println!(
                "{} qp_tol {tol:e}: median {:?}, status {:?}, {} iterations, {} Clarabel iterations, objective rel. diff {:.1e}",
                if rti { "rti" } else { "sqp" },
                times[times.len() / 2],
                s.status,
                s.iterations,
                solver.last_report().qp_iterations,
                relative(s.objective, reference)
            );
        }
    }
}
