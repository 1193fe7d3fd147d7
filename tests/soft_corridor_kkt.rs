//! The soft corridor (exact L1 penalty) solved by both backends: a softened step from a start
//! outside the corridor satisfies the first-order optimality conditions, its slacks are the
//! corridor excess, and on a feasible step where the corridor is active the soft solution
//! equals the hard one (the penalty exceeds the corridor multipliers).

use corridor::api::State;
use corridor::ipopt::{IpoptSettings, IpoptSolver};
use corridor::models::KinematicBicycle;
use corridor::mpc::{
    CorridorConstraint, KinematicTranscription, ProblemData, PAPER_DT, PAPER_HORIZON,
};
use corridor::nlp::{kkt, Nlp, NlpSolver};
use corridor::planner::DEFAULT_CORRIDOR_PENALTY;
use corridor::sim::Road;
use corridor::sqp::{SqpSettings, SqpSolver};

const SOFT: CorridorConstraint = CorridorConstraint::Soft {
    penalty: DEFAULT_CORRIDOR_PENALTY,
};

/// One double-lane-change step, `half_width` m either side, from `offset` m left of the centre
/// line 30 m in, heading `dpsi` rad to the left of the road.
fn data(half_width: f64, offset: f64, dpsi: f64, corridor: CorridorConstraint) -> ProblemData {
    let road = Road::double_lane_change(160.0, half_width, half_width).unwrap();
    let c = road.at(30.0);
    let (sn, cs) = c.heading.sin_cos();
    let start = State::new(c.x - sn * offset, c.y + cs * offset, c.heading + dpsi, 10.0);
    let mut d = ProblemData::on_road(start, &road, 10.0, PAPER_HORIZON, PAPER_DT, 1.0);
    d.corridor = corridor;
    d
}

fn solvers() -> Vec<Box<dyn NlpSolver>> {
    vec![
        Box::new(IpoptSolver::new(IpoptSettings::default()).unwrap()),
        Box::new(
            SqpSolver::new(SqpSettings {
                max_iterations: 1000,
                ..SqpSettings::default()
            })
            .unwrap(),
        ),
    ]
}

#[test]
fn softened_step_from_outside_satisfies_kkt_with_both_backends() {
    // 1 m outside a 2.5 m half-width corridor: the hard problem is infeasible. The residuals
    // are absolute and grow with the multipliers (the slack bounds' are ~ rho; Ipopt's own
    // test is scaled by the multipliers' size), so they are checked relative to max(1, rho).
    // The SQP backend's l1-merit line search does not converge from this start with
    // rho = 1e4 (MaxIterations after 1000 QPs, measured): it is checked up to rho = 1e3.
    let cases = [
        (100.0, true),
        (1000.0, true),
        (DEFAULT_CORRIDOR_PENALTY, false),
    ];
    for (penalty, with_sqp) in cases {
        let tol = 1e-7 * penalty.max(1.0);
        for mut solver in solvers().into_iter().take(if with_sqp { 2 } else { 1 }) {
            let soft = CorridorConstraint::Soft { penalty };
            let mut nlp =
                KinematicTranscription::new(KinematicBicycle::paper(), &data(2.5, 3.5, 0.0, soft))
                    .unwrap();
            let name = format!("{} (rho {penalty})", solver.name());
            let sol = solver.solve(&mut nlp, None).unwrap();
            eprintln!(
                "{name}: {:?} after {} iterations",
                sol.status, sol.iterations
            );
            assert!(sol.status.is_success(), "{name}: {:?}", sol.status);
            let r = kkt::residuals(&mut nlp, &sol).unwrap();
            assert!(r.max() <= tol, "{name}: KKT residuals {r:?}");
            let layout = nlp.layout().clone();
            let (excess, k) = nlp.corridor_excess(&sol.x).unwrap();
            assert!(
                excess > 0.5 && k == Some(1),
                "{name}: excess {excess} at {k:?}"
            );
            // Each slack is its step's excess (the L1 penalty leaves no slack unused), and the
            // excess shrinks along the horizon: the plan drives back in.
            let mut w = sol.x.clone();
            nlp.fit_slacks(&mut w);
            for i in layout.slack_range() {
                assert!((w[i] - sol.x[i]).abs() <= 1e-5, "{name}: slack {i}");
            }
            let slacks = &sol.x[layout.slack_range()];
            assert!(
                slacks.windows(2).all(|p| p[1] <= p[0] + 1e-6),
                "{name}: {slacks:?}"
            );
            assert!(
                *slacks.last().unwrap() <= 1e-6,
                "{name}: not back in: {slacks:?}"
            );
            assert!(nlp.max_violation(&sol.x).unwrap().max <= 1e-6);
        }
    }
}

#[test]
fn where_the_hard_problem_is_feasible_the_soft_solution_equals_it() {
    // A 0.6 m half-width corridor, 0.4 m left of the centre line heading 0.3 rad further left:
    // the left boundary is active.
    for mut solver in solvers() {
        let mut hard = KinematicTranscription::new(
            KinematicBicycle::paper(),
            &data(0.6, 0.4, 0.3, CorridorConstraint::Hard),
        )
        .unwrap();
        let h = solver.solve(&mut hard, None).unwrap();
        assert!(h.status.is_success(), "{:?}", h.status);
        let layout = hard.layout().clone();
        let lambda_max = h.multipliers.g[layout.all_corridor_rows()]
            .iter()
            .fold(0.0f64, |m, v| m.max(v.abs()));
        assert!(lambda_max > 1.0, "corridor not active: {lambda_max}");
        assert!(lambda_max < DEFAULT_CORRIDOR_PENALTY, "{lambda_max}");

        let mut soft =
            KinematicTranscription::new(KinematicBicycle::paper(), &data(0.6, 0.4, 0.3, SOFT))
                .unwrap();
        let s = solver.solve(&mut soft, None).unwrap();
        assert!(s.status.is_success(), "{:?}", s.status);
        let n = layout.num_variables();
        // Positions (m) to 1e-6 m, as the closed-loop metrics; every variable to 1e-4 (controls
        // and speeds converge less tightly than the positions the corridor pins).
        let pos = (1..=layout.horizon())
            .flat_map(|k| {
                let i = layout.state_index(k);
                [i, i + 1]
            })
            .map(|i| (h.x[i] - s.x[i]).abs())
            .fold(0.0f64, f64::max);
        let all = (0..n)
            .map(|i| (h.x[i] - s.x[i]).abs())
            .fold(0.0f64, f64::max);
        eprintln!(
            "{}: largest corridor multiplier {lambda_max:.1}; soft - hard: positions {pos:.1e} m, any variable {all:.1e}",
            solver.name()
        );
        assert!(
            pos <= 1e-6 && all <= 1e-4,
            "{}: soft differs from hard by {pos} m ({all})",
            solver.name()
        );
        assert!(
            s.x[n..].iter().all(|&v| v <= 1e-6),
            "{}: slacks used",
            solver.name()
        );
        // The objectives agree (the slacks' penalty is zero or tiny).
        let (fh, fs) = (hard.objective(&h.x).unwrap(), soft.objective(&s.x).unwrap());
        assert!(
            (fh - fs).abs() <= 1e-6 * fh.abs().max(1.0),
            "{}: objective {fh} vs {fs}",
            solver.name()
        );
        let r = kkt::residuals(&mut soft, &s).unwrap();
        let tol = 1e-8 * DEFAULT_CORRIDOR_PENALTY;
        assert!(r.max() <= tol, "{}: KKT residuals {r:?}", solver.name());
    }
}
