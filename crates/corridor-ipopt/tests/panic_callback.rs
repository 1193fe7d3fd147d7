//! A panicking callback: a typed error, the process survives, the solver works right after.
#![cfg(feature = "ffi")]

mod common;

use common::{faulty, Fault, Hs071};
use corridor_ipopt::IpoptSolver;
use corridor_nlp::{Callback, Evaluation, NlpSolver, SolverError};

fn quiet_panics() {
    // The panics below are expected; keep their default report off the test output.
    std::panic::set_hook(Box::new(|_| {}));
}

#[test]
fn panic_is_a_typed_error_and_the_solver_stays_usable() {
    quiet_panics();
    let mut solver = IpoptSolver::default();
    for from in [0, 1, 3, 7] {
        let mut nlp = faulty(Fault::Panic, from);
        nlp.hook.once = true; // one panic only: a lost failure would let the solve "succeed"
        match solver.solve(&mut nlp, None) {
            Err(SolverError::CallbackPanic { callback, message }) => {
                assert_eq!(callback, Callback::Evaluation(Evaluation::Objective));
                // The panic's own message, passed on unchanged.
                assert!(message.contains(&format!("evaluation {from}")), "{message}")
            }
            other => panic!("panic at evaluation {from}: expected CallbackPanic, got {other:?}"),
        }
        // No further evaluation reached the problem after the panic.
        assert_eq!(
            nlp.hook.calls,
            from + 1,
            "evaluations after the panic at {from}"
        );
        // The same solver, right after.
        let s = solver.solve(&mut Hs071::default(), None).unwrap();
        common::assert_hs071_optimal(&s);
    }
}
