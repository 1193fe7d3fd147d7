//! Real-time iteration: one QP per call, `StepTaken`, and repeated calls on the same problem
//! converge to the optimum (full-step SQP); preparation and feedback are timed.
mod common;

use common::{dlc_problem, relative, transcribe};
use corridor_ipopt::{IpoptSettings, IpoptSolver};
use corridor_nlp::{Nlp, NlpSolver, SolveStatus};
use corridor_sqp::{SqpSettings, SqpSolver};

#[test]
fn rti_takes_one_step_and_repeated_steps_converge() {
    let data = dlc_problem(20.0, 0.5, 1.0);
    let mut nlp = transcribe(&data);
    let mut ipopt = IpoptSolver::new(IpoptSettings::default()).unwrap();
    let reference = ipopt.solve(&mut nlp, None).unwrap();
    let w0: Vec<f64> = nlp.initial_guess().into();
    let f0 = nlp.objective(&w0).unwrap();

    let mut rti = SqpSolver::new(SqpSettings::rti()).unwrap();
    assert_eq!(rti.name(), "sqp-rti");
    let mut warm = None;
    let mut errors = Vec::new();
    for _ in 0..6 {
        let s = rti.solve(&mut nlp, warm.as_ref()).unwrap();
        assert_eq!(s.status, SolveStatus::StepTaken);
        assert_eq!(s.iterations, 1);
        let report = *rti.last_report();
        assert!(report.feedback > std::time::Duration::ZERO);
        assert!(report.preparation > std::time::Duration::ZERO);
        assert!(report.qp_iterations > 0);
        errors.push(relative(s.objective, reference.objective));
        nlp.set_initial_guess(&s.x).unwrap();
        warm = Some(s.multipliers);
    }
    // The first step already removes most of the gap; full steps then converge fast.
    assert!(errors[0] < relative(f0, reference.objective), "{errors:?}");
    assert!(errors[5] <= 1e-6, "{errors:?}");
}
