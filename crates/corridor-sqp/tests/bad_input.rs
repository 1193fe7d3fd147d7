//! Bad input is a typed error, never a status or a panic.
mod common;

use common::Hs071;
use corridor_nlp::{
    Callback, EvalHook, Evaluation, Hooked, MultiplierVector, Multipliers, NlpSolver, SolverError,
    WarmStartError,
};
use corridor_sqp::{SqpSettings, SqpSolver};

#[test]
fn wrong_length_warm_start_is_an_error() {
    let mut nlp = Hs071::default();
    let mut solver = SqpSolver::new(SqpSettings::default()).unwrap();
    let mut warm = Multipliers::zeros(4, 2);
    warm.g.push(0.0);
    let err = solver.solve(&mut nlp, Some(&warm)).unwrap_err();
    assert!(
        matches!(
            err,
            SolverError::InvalidWarmStart(WarmStartError::Length {
                vector: MultiplierVector::G,
                len: 3,
                expected: 2
            })
        ),
        "{err}"
    );
    let mut warm = Multipliers::zeros(4, 2);
    warm.x_upper.pop();
    let err = solver.solve(&mut nlp, Some(&warm)).unwrap_err();
    assert!(
        matches!(
            err,
            SolverError::InvalidWarmStart(WarmStartError::Length {
                vector: MultiplierVector::XUpper,
                ..
            })
        ),
        "{err}"
    );
    // The solver still works afterwards.
    assert!(solver.solve(&mut nlp, None).unwrap().status.is_success());
}

#[test]
fn non_finite_warm_start_is_an_error() {
    let mut nlp = Hs071::default();
    let mut solver = SqpSolver::new(SqpSettings::default()).unwrap();
    let mut warm = Multipliers::zeros(4, 2);
    warm.g[1] = f64::NAN;
    let err = solver.solve(&mut nlp, Some(&warm)).unwrap_err();
    assert!(
        matches!(
            err,
            SolverError::InvalidWarmStart(WarmStartError::NonFinite {
                vector: MultiplierVector::G,
                index: 1,
                ..
            })
        ),
        "{err}"
    );
}

#[test]
fn invalid_settings_are_refused() {
    for (field, s) in [
        (
            "tolerance",
            SqpSettings {
                tolerance: 0.0,
                ..SqpSettings::default()
            },
        ),
        (
            "max_iterations",
            SqpSettings {
                max_iterations: 0,
                ..SqpSettings::default()
            },
        ),
        (
            "backtrack",
            SqpSettings {
                backtrack: 1.0,
                ..SqpSettings::default()
            },
        ),
        (
            "acceptable_tolerance",
            SqpSettings {
                acceptable_tolerance: 1e-12,
                ..SqpSettings::default()
            },
        ),
    ] {
        match SqpSolver::new(s) {
            Err(SolverError::InvalidSettings(e)) => assert_eq!(e.setting, field, "{e}"),
            other => panic!("{field}: expected InvalidSettings, got {other:?}"),
        }
    }
}

/// Panics in one kind of evaluation.
struct PanicIn(Evaluation);

impl EvalHook for PanicIn {
    fn before(&mut self, what: Evaluation) -> Result<(), corridor_nlp::EvalError> {
        assert!(what != self.0, "boom in {}", what.name());
        Ok(())
    }
}

#[test]
fn a_panicking_evaluation_is_an_error_naming_it() {
    let mut solver = SqpSolver::new(SqpSettings::default()).unwrap();
    for what in [Evaluation::Objective, Evaluation::Hessian] {
        let mut nlp = Hooked::new(Hs071::default(), PanicIn(what));
        match solver.solve(&mut nlp, None) {
            Err(SolverError::CallbackPanic { callback, message }) => {
                assert_eq!(callback, Callback::Evaluation(what));
                assert!(message.contains("boom"), "{message}");
            }
            other => panic!("{what:?}: expected CallbackPanic, got {other:?}"),
        }
    }
    // The solver still works afterwards.
    assert!(solver
        .solve(&mut Hs071::default(), None)
        .unwrap()
        .status
        .is_success());
}
