//! Full SQP on the MPC problems of a binding lead-car gap: campaign run 1:95 (seed 1, index
//! 95: a lead that brakes to a stop, a 3.05 m corridor, a 90 m bend, the plant's geometry off
//! by +21 % / +9 %, measurement noise).
//!
//! Ipopt drives the closed loop (so the sequence of problems does not depend on the SQP
//! backend), and every step's problem is also solved by full SQP from the same start point and
//! warm-start multipliers. While the gap binds, the Hessian of the Lagrangian is indefinite on
//! the null space of the dynamics for every `rho` (the gap row's multiplier is ~2e4 and the
//! dynamics multipliers grow with it); before the convexification also treated the active
//! inequality rows like equality rows, it added `delta I`, full SQP converged linearly and ran
//! into the 200-iteration limit, and a merit penalty that could only grow made the line search
//! creep at `alpha` ~ 5e-4. On this run's 173 steps SQP then failed on 147 of the 155 steps
//! Ipopt solved (in the SQP closed loop: 108 fallback steps, 103 of them `maxiterations`).

use corridor::experiments::campaign::{generate, run_case_with, Outcome, PlannerCar};
use corridor::nlp::{Multipliers, Nlp, NlpSolver, Solution, SolveStatus, SolverError, SolverKind};
use corridor::sqp::{SqpSettings, SqpSolver};
use std::sync::{Arc, Mutex};
use std::time::Duration;

/// What one step's two solves gave.
#[derive(Clone, Debug)]
struct Pair {
    ipopt: SolveStatus,
    ipopt_objective: f64,
    sqp: SolveStatus,
    sqp_objective: f64,
    sqp_iterations: usize,
}

/// Returns Ipopt's solution to the planner; solves the same problem with full SQP on the side.
struct Shadow {
    ipopt: Box<dyn NlpSolver + Send>,
    sqp: SqpSolver,
    log: Arc<Mutex<Vec<Pair>>>,
}

impl NlpSolver for Shadow {
    fn name(&self) -> &str {
        "ipopt"
    }

    fn kind(&self) -> SolverKind {
        self.ipopt.kind()
    }

    fn set_time_limit(&mut self, limit: Option<Duration>) {
        self.ipopt.set_time_limit(limit);
    }

    fn solve(
        &mut self,
        nlp: &mut dyn Nlp,
        warm: Option<&Multipliers>,
    ) -> Result<Solution, SolverError> {
        let sqp = self.sqp.solve(nlp, warm)?;
        let ipopt = self.ipopt.solve(nlp, warm)?;
        self.log.lock().expect("log lock").push(Pair {
            ipopt: ipopt.status,
            ipopt_objective: ipopt.objective,
            sqp: sqp.status,
            sqp_objective: sqp.objective,
            sqp_iterations: sqp.iterations,
        });
        Ok(ipopt)
    }
}

#[test]
fn full_sqp_solves_the_binding_gap_steps_ipopt_solves() {
    let case = generate(1, 95, &PlannerCar::default());
    let log = Arc::new(Mutex::new(Vec::new()));
    let factory_log = Arc::clone(&log);
    let factory = move || -> Result<Box<dyn NlpSolver + Send>, String> {
        Ok(Box::new(Shadow {
            ipopt: corridor::backends::Backend::Ipopt
                .build()
                .map_err(|e| e.to_string())?,
            sqp: SqpSolver::new(SqpSettings::default()).map_err(|e| e.to_string())?,
            log: Arc::clone(&factory_log),
        }))
    };
    let (_, result) = run_case_with(&case, None, &factory);
    assert!(
        matches!(result.outcome, Outcome::Completed),
        "{:?}",
        result.outcome
    );
    let pairs = log.lock().expect("log lock").clone();
    assert!(pairs.len() >= 150, "{} solves", pairs.len());

    let both: Vec<&Pair> = pairs.iter().filter(|p| p.ipopt.is_success()).collect();
    let sqp_failed: Vec<&&Pair> = both.iter().filter(|p| !p.sqp.is_success()).collect();
    // Where both succeed: the same local optimum, or (the problem is not convex) one at
    // least as good. Counted, and printed with the rest.
    let (mut same, mut better, mut worse) = (0, 0, 0);
    for p in both.iter().filter(|p| p.sqp.is_success()) {
        let scale = p.ipopt_objective.abs().max(1.0);
        let d = (p.sqp_objective - p.ipopt_objective) / scale;
        if d.abs() <= 1e-6 {
            same += 1;
        } else if d < 0.0 {
            better += 1;
        } else {
            worse += 1;
        }
    }
    let mut statuses = std::collections::BTreeMap::new();
    for p in &sqp_failed {
        *statuses.entry(format!("{:?}", p.sqp)).or_insert(0usize) += 1;
    }
    eprintln!(
        "{} solves, Ipopt solved {}; SQP failed on {} ({statuses:?}); objectives same {same}, \
         SQP lower {better}, SQP higher {worse}",
        pairs.len(),
        both.len(),
        sqp_failed.len()
    );
    let max_iterations = sqp_failed
        .iter()
        .filter(|p| p.sqp == SolveStatus::MaxIterations)
        .count();
    let iterations: usize = both.iter().map(|p| p.sqp_iterations).sum();
    let mean = iterations as f64 / both.len() as f64;
    // The gap binds on most of the run, so these are not vacuous. Measured: without the
    // convexification's stage 2 and the merit-penalty update SQP failed on 147 of the 155 steps
    // Ipopt solved (138 at the iteration limit, mean 184.5 iterations); with them on 66 (64 at
    // the limit, mean 98). The bounds below sit between the two: this guards those two, it
    // does not claim that full SQP solves this regime as reliably as Ipopt (it does not yet:
    // see docs/measurements/sqp.md, "Full SQP behind a binding lead gap").
    assert!(both.len() >= 140, "Ipopt solved {} steps", both.len());
    assert!(
        sqp_failed.len() * 2 <= both.len(),
        "full SQP failed on {} of the {} steps Ipopt solved ({max_iterations} at the \
         iteration limit; mean {mean:.1} iterations)",
        sqp_failed.len(),
        both.len()
    );
    assert!(mean <= 130.0, "mean {mean:.1} SQP iterations per step");
    // Where both succeed they mostly reach the same local optimum (the problem is not
    // convex: a few SQP solutions are lower than Ipopt's).
    assert!(
        same * 10 >= (same + better + worse) * 9,
        "same {same}, lower {better}, higher {worse}"
    );
}
