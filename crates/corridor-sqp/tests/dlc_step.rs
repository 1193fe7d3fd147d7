//! One double-lane-change MPC step: full SQP reaches Ipopt's optimum (objective within
//! relative 1e-6, same active corridor rows), and its multipliers pass the KKT check.
mod common;

use common::{active_corridor_rows, dlc_narrow, relative, transcribe};
use corridor_ipopt::{IpoptSettings, IpoptSolver};
use corridor_nlp::{kkt, NlpSolver, SolveStatus};
use corridor_sqp::{HessianMode, QpSolver, SqpSettings, SqpSolver};

/// `(x0 along the road, lateral offset, heading offset, comfort weight a, half width of the
/// road)`: the paper's 2.5 m road, and narrower roads with the car pointing off them so that
/// the corridor binds.
const CASES: [(f64, f64, f64, f64, f64); 6] = [
    (0.0, 0.0, 0.0, 1.0, 2.5),
    (20.0, 0.5, 0.0, 1.0, 2.5),
    (35.0, -1.0, 0.0, 10.0, 2.5),
    (50.0, 0.0, 0.0, 100.0, 2.5),
    (20.0, 0.4, 0.3, 10.0, 0.5),
    (45.0, -1.0, -0.2, 100.0, 1.2),
];

fn compare(settings: SqpSettings, case: (f64, f64, f64, f64, f64)) -> usize {
    let (x0, dy, dpsi, a, w) = case;
    let data = dlc_narrow(x0, dy, dpsi, a, w);
    let mut nlp = transcribe(&data);
    let mut ipopt = IpoptSolver::new(IpoptSettings::default()).unwrap();
    let reference = ipopt.solve(&mut nlp, None).unwrap();
    assert_eq!(reference.status, SolveStatus::Solved);
    let banded = settings.qp_solver == QpSolver::Banded;
    let mut sqp = SqpSolver::new(settings).unwrap();
    let s = sqp.solve(&mut nlp, None).unwrap();
    let report = *sqp.last_report();
    if banded {
        // The MPC's KKT system is banded: every QP was answered by the banded solver.
        assert!(
            report.banded_qps > 0 && report.clarabel_qps == 0,
            "{report:?}"
        );
    } else {
        assert_eq!(report.banded_qps, 0, "{report:?}");
    }
    assert_eq!(
        s.status,
        SolveStatus::Solved,
        "x0 = {x0}, a = {a}, w = {w}: {:?} after {}",
        s.status,
        s.iterations
    );
    let rel = relative(s.objective, reference.objective);
    assert!(
        rel <= 1e-6,
        "x0 = {x0}, a = {a}: SQP f = {}, Ipopt f = {}, relative {rel:e}",
        s.objective,
        reference.objective
    );
    let active = active_corridor_rows(&nlp, &s, 1e-6);
    assert_eq!(
        active,
        active_corridor_rows(&nlp, &reference, 1e-6),
        "x0 = {x0}, a = {a}"
    );
    let r = kkt::residuals(&mut nlp, &s).unwrap();
    assert!(r.primal_infeasibility <= 1e-8, "{r:?}");
    assert!(r.dual_sign <= 1e-9 && r.complementarity <= 1e-6, "{r:?}");
    eprintln!(
        "x0 = {x0}, a = {a}: {} SQP iterations ({} Ipopt), f = {}, {} active corridor rows, KKT {r:?}",
        s.iterations,
        reference.iterations,
        s.objective,
        active.len()
    );
    active.len()
}

#[test]
fn exact_hessian_sqp_matches_ipopt_on_dlc_steps() {
    let active: usize = CASES
        .iter()
        .map(|&case| compare(SqpSettings::default(), case))
        .sum();
    // The cases are chosen so that some corridor rows bind: the active-set comparison
    // compares something.
    assert!(active > 0);
}

#[test]
fn gauss_newton_sqp_matches_ipopt_on_dlc_steps() {
    // Gauss–Newton drops the dynamics' curvature and converges linearly; with a large
    // comfort weight (a = 100) it needs more than the iteration limit, so it is checked on
    // the a <= 10 cases.
    for &case in CASES.iter().filter(|c| c.3 <= 10.0) {
        compare(
            SqpSettings::default().with_hessian(HessianMode::GaussNewton),
            case,
        );
    }
}

#[test]
fn clarabel_qp_sqp_matches_ipopt_on_dlc_steps() {
    for &case in &CASES {
        compare(
            SqpSettings::default().with_qp_solver(QpSolver::Clarabel),
            case,
        );
    }
}

#[test]
fn the_active_set_guess_leaves_full_sqp_at_the_same_point() {
    // The guess answers a QP only at a KKT point of that QP; a guess refined only to the
    // QP's relative tolerance left the dynamics rows violated by ~1e-8 (|x| is a position
    // of tens of metres there), and full SQP stopped 2.5e-8 away from the interior point's
    // answer. Both must give the same point to far below the NLP's tolerance.
    let (mut guesses, mut qps) = (0, 0);
    for &(x0, dy, dpsi, a, w) in &CASES {
        let mut nlp = transcribe(&dlc_narrow(x0, dy, dpsi, a, w));
        let mut solve = |guess: bool| {
            let settings = SqpSettings {
                qp_active_set_guess: guess,
                ..SqpSettings::default()
            };
            let mut sqp = SqpSolver::new(settings).unwrap();
            let s = sqp.solve(&mut nlp, None).unwrap();
            assert_eq!(s.status, SolveStatus::Solved, "x0 = {x0}, guess {guess}");
            (s, *sqp.last_report())
        };
        let (with, report) = solve(true);
        let (without, plain) = solve(false);
        assert_eq!(plain.active_set_guesses, 0);
        guesses += report.active_set_guesses;
        qps += report.banded_qps;
        let scale = 1.0 + without.x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let dx = with
            .x
            .iter()
            .zip(&without.x)
            .fold(0.0f64, |m, (p, q)| m.max((p - q).abs()));
        assert!(dx <= 1e-10 * scale, "x0 = {x0}, a = {a}: |dx| = {dx:e}");
        let rel = relative(with.objective, without.objective);
        assert!(
            rel <= 1e-9,
            "x0 = {x0}, a = {a}: objective relative {rel:e}"
        );
    }
    // Most QPs of these solves (binding corridors among them) are answered by the guess.
    assert!(2 * guesses > qps, "{guesses} of {qps} QPs by the guess");
    eprintln!("{guesses} of {qps} QPs answered by the active-set guess");
}
