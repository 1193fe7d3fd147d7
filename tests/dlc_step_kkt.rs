//! One double-lane-change MPC step (N = 30, the paper's weights, a = 1) transcribed with
//! exact derivatives: solved with Ipopt it satisfies the first-order optimality conditions,
//! and Ipopt's own derivative checker finds no error.

use corridor::api::State;
use corridor::ipopt::{IpoptSettings, IpoptSolver};
use corridor::models::KinematicBicycle;
use corridor::mpc::{KinematicTranscription, ProblemData, PAPER_DT, PAPER_HORIZON};
use corridor::nlp::{kkt, NlpSolver};
use corridor::sim::Road;

fn problem() -> KinematicTranscription {
    let road = Road::double_lane_change(160.0, 2.5, 2.5).unwrap();
    // Mid-manoeuvre: 30 m in, where the centre line bends.
    let c = road.at(30.0);
    let start = State::new(c.x, c.y + 0.3, c.heading, 10.0);
    let data = ProblemData::on_road(start, &road, 10.0, PAPER_HORIZON, PAPER_DT, 1.0);
    KinematicTranscription::new(KinematicBicycle::paper(), &data).unwrap()
}

#[test]
fn ipopt_solution_satisfies_kkt() {
    let mut nlp = problem();
    let mut solver = IpoptSolver::new(IpoptSettings::default()).unwrap();
    let sol = solver.solve(&mut nlp, None).unwrap();
    assert!(sol.status.is_success(), "{:?}", sol.status);
    let r = kkt::residuals(&mut nlp, &sol).unwrap();
    assert!(r.max() <= 1e-6, "KKT residuals {r:?}");
}

/// Ipopt's second-order derivative checker finds no error on the step. It checks at a
/// randomly perturbed point where `f` is large (the 1e3 speed weight on random speeds), so
/// forward differences with Ipopt's default step of 1e-8 are dominated by round-off
/// (`eps |f| / h`, ~1e-1 here; it then flags gradient entries whose central differences
/// agree with ours to 1e-10). The step is 1e-6; the checker's tolerance stays Ipopt's 1e-4.
#[test]
fn ipopt_derivative_checker_is_clean() {
    let dir = std::env::temp_dir().join(format!("corridor-dlc-dertest-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let log = dir.join("ipopt.out");
    let settings = IpoptSettings::default()
        .with_derivative_test(corridor::ipopt::DerivativeTest::SecondOrder)
        .with_option("derivative_test_perturbation", 1e-6)
        .with_max_iterations(0)
        .with_output_file(&log, 5);
    let mut solver = IpoptSolver::new(settings).unwrap();
    let mut nlp = problem();
    let _ = solver.solve(&mut nlp, None).unwrap();
    let text = std::fs::read_to_string(&log).unwrap();
    std::fs::remove_dir_all(&dir).unwrap();
    assert!(
        text.contains("Starting derivative checker for second derivatives"),
        "{text}"
    );
    assert!(
        text.contains("No errors detected by derivative checker"),
        "{text}"
    );
    assert!(!text.contains("Derivative checker detected"), "{text}");
}
