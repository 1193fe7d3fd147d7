//! A solve that runs out of time stops with `TimeLimit` and returns its last iterate.
mod common;

use common::Rosenbrock;
use corridor_nlp::{NlpSolver, SolveStatus};
use corridor_sqp::{SqpSettings, SqpSolver};
use std::time::Duration;

#[test]
fn time_limit_is_a_status() {
    let mut nlp = Rosenbrock::default();
    let settings = SqpSettings::default().with_time_limit(Duration::from_nanos(1));
    let mut solver = SqpSolver::new(settings).unwrap();
    let s = solver.solve(&mut nlp, None).unwrap();
    assert_eq!(s.status, SolveStatus::TimeLimit);
    assert_eq!(s.x, vec![-1.2, 1.0]);
}

#[test]
fn a_limit_set_per_solve_applies_and_can_be_removed() {
    let mut solver = SqpSolver::new(SqpSettings::default()).unwrap();
    solver.set_time_limit(Some(Duration::from_nanos(1)));
    let s = solver.solve(&mut Rosenbrock::default(), None).unwrap();
    assert_eq!(s.status, SolveStatus::TimeLimit);
    assert_eq!(s.x, vec![-1.2, 1.0]);
    // The earlier of the settings' limit and the set one applies.
    let settings = SqpSettings::default().with_time_limit(Duration::from_secs(30));
    let mut both = SqpSolver::new(settings).unwrap();
    both.set_time_limit(Some(Duration::from_nanos(1)));
    let s = both.solve(&mut Rosenbrock::default(), None).unwrap();
    assert_eq!(s.status, SolveStatus::TimeLimit);
    // Removed: the same solve converges.
    solver.set_time_limit(None);
    let s = solver.solve(&mut Rosenbrock::default(), None).unwrap();
    assert_eq!(s.status, SolveStatus::Solved);
    assert!(
        (s.x[0] - 1.0).abs() < 1e-6 && (s.x[1] - 1.0).abs() < 1e-6,
        "{:?}",
        s.x
    );
}
