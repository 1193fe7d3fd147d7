//! An `EvalError` from the problem stops the solve and comes back as a typed error.
#![cfg(feature = "ffi")]

mod common;

use common::{faulty, Fault, Hs071};
use corridor_ipopt::IpoptSolver;
use corridor_nlp::{NlpSolver, SolverError};

#[test]
fn eval_error_is_reported_never_as_success() {
    let mut solver = IpoptSolver::default();
    for from in [0, 3] {
        // Once only, at evaluation 3 a line-search trial: Ipopt alone would cut the step and
        // report success; the wrapper must not.
        let mut nlp = faulty(Fault::Error, from);
        nlp.hook.once = true;
        match solver.solve(&mut nlp, None) {
            Err(SolverError::Evaluation(e)) => {
                assert_eq!(e.what, "objective");
                assert!(e.message.contains(&format!("evaluation {from}")), "{e}");
            }
            other => panic!("error at evaluation {from}: expected Evaluation, got {other:?}"),
        }
        assert_eq!(nlp.hook.calls, from + 1);
    }
    common::assert_hs071_optimal(&solver.solve(&mut Hs071::default(), None).unwrap());
}
