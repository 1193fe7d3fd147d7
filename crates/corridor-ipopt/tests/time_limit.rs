//! The wall-clock limit stops a slow problem with the time-limit status, promptly.
#![cfg(feature = "ffi")]

mod common;

use corridor_ipopt::{IpoptSettings, IpoptSolver};
use corridor_nlp::{EvalError, EvalHook, Evaluation, Hooked, NlpSolver, SolveStatus};
use std::time::{Duration, Instant};

/// Sleeps `delay` before every objective evaluation and records when each one started.
struct Delay {
    delay: Duration,
    evaluations: usize,
    started: Vec<Instant>,
}

impl EvalHook for Delay {
    fn before(&mut self, what: Evaluation) -> Result<(), EvalError> {
        if what == Evaluation::Objective {
            self.started.push(Instant::now());
            std::thread::sleep(self.delay);
            self.evaluations += 1;
        }
        Ok(())
    }
}

/// Rosenbrock (about 20 iterations) whose objective takes `delay` per evaluation.
type Slow = Hooked<common::Rosenbrock, Delay>;

fn slow(delay: Duration) -> Slow {
    Hooked::new(
        Default::default(),
        Delay {
            delay,
            evaluations: 0,
            started: Vec::new(),
        },
    )
}

#[test]
fn wall_clock_limit_stops_a_slow_solve_promptly() {
    let delay = Duration::from_millis(10);
    // Unlimited, the solve takes 20+ iterations with 1+ evaluation each: > 200 ms.
    let mut full = slow(delay);
    let unlimited = IpoptSolver::default().solve(&mut full, None).unwrap();
    assert_eq!(unlimited.status, SolveStatus::Solved);
    assert!(unlimited.iterations >= 15, "{}", unlimited.iterations);

    let limit = Duration::from_millis(60);
    let mut solver = IpoptSolver::new(IpoptSettings::default().with_time_limit(limit)).unwrap();
    let mut limited = slow(delay);
    let t = Instant::now();
    let s = solver.solve(&mut limited, None).unwrap();
    let elapsed = t.elapsed();
    assert_eq!(s.status, SolveStatus::TimeLimit);
    assert!(
        s.iterations < unlimited.iterations,
        "{} iterations",
        s.iterations
    );
    assert!(elapsed >= limit, "stopped before the limit: {elapsed:?}");
    // The limit is checked once per iteration: after it has passed, at most the iteration in
    // progress and the next one run (each evaluates the objective as often as the unlimited
    // solve's iterations did, line search included), plus the evaluations Ipopt makes when it
    // returns (2). Counted, not timed, so a loaded machine does not change the verdict.
    let per_iteration = full.hook.evaluations.div_ceil(unlimited.iterations);
    let late = limited
        .hook
        .started
        .iter()
        .filter(|&&e| e > t + limit)
        .count();
    assert!(
        late <= 2 * per_iteration + 2,
        "{late} objective evaluations started after the limit ({} in all, {per_iteration} per \
         iteration unlimited)",
        limited.hook.evaluations
    );
    // The last iterate is returned, finite.
    assert!(s.x.iter().all(|v| v.is_finite()));
}

#[test]
fn the_time_limit_is_no_user_stop_and_a_fast_solve_is_unaffected() {
    let mut solver =
        IpoptSolver::new(IpoptSettings::default().with_time_limit(Duration::from_secs(30)))
            .unwrap();
    let s = solver.solve(&mut common::Hs071::default(), None).unwrap();
    common::assert_hs071_optimal(&s);
}

#[test]
fn a_limit_set_per_solve_applies_and_can_be_removed() {
    let delay = Duration::from_millis(10);
    let limit = Duration::from_millis(60);
    // No limit in the settings: the one set through the trait stops the solve.
    let mut solver = IpoptSolver::default();
    solver.set_time_limit(Some(limit));
    let t = Instant::now();
    let s = solver.solve(&mut slow(delay), None).unwrap();
    assert_eq!(s.status, SolveStatus::TimeLimit);
    assert!(t.elapsed() >= limit);
    // The earlier of the settings' limit and the set one applies.
    let mut both =
        IpoptSolver::new(IpoptSettings::default().with_time_limit(Duration::from_secs(30)))
            .unwrap();
    both.set_time_limit(Some(limit));
    assert_eq!(
        both.solve(&mut slow(delay), None).unwrap().status,
        SolveStatus::TimeLimit
    );
    // Removed: the same solve runs to the optimum.
    solver.set_time_limit(None);
    let s = solver.solve(&mut slow(delay), None).unwrap();
    assert_eq!(s.status, SolveStatus::Solved);
}
