//! A callback that returns NaN: Ipopt copes (status), nothing crashes.
#![cfg(feature = "ffi")]

mod common;

use common::{faulty, Fault};
use corridor_ipopt::IpoptSolver;
use corridor_nlp::{NlpSolver, SolveStatus};

#[test]
fn nan_at_the_starting_point_gives_invalid_number() {
    let mut nlp = faulty(Fault::Nan, 0);
    let s = IpoptSolver::default().solve(&mut nlp, None).unwrap();
    assert_eq!(s.status, SolveStatus::InvalidNumber);
    assert!(!s.status.is_success());
}

#[test]
fn a_single_nan_in_a_line_search_is_recovered_from() {
    // Evaluation 3 is a trial point of the line search; Ipopt cuts the step and goes on.
    let mut nlp = faulty(Fault::Nan, 3);
    nlp.hook.once = true;
    let s = IpoptSolver::default().solve(&mut nlp, None).unwrap();
    assert!(nlp.hook.calls > 3, "the faulty evaluation happened");
    common::assert_hs071_optimal(&s);
}

#[test]
fn nan_from_every_evaluation_after_a_few_stops_without_success() {
    let mut nlp = faulty(Fault::Nan, 3);
    let s = IpoptSolver::default().solve(&mut nlp, None).unwrap();
    assert!(!s.status.is_success(), "{:?}", s.status);
}
