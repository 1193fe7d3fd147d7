//! The SQP backends in closed loop on every paper scenario (default formulation, a = 1):
//! full SQP drives like Ipopt, RTI keeps every safety result, and on sampled MPC steps full
//! SQP reaches Ipopt's optimum with the same active set.

mod common;

use corridor::backends::Backend;
use corridor::experiments::compare::{
    closed_loop, compare_problem, planner, sample_steps, SampledRun,
};
use corridor::models::KinematicBicycle;
use corridor::mpc::{KinematicTranscription, ProblemData};
use corridor::nlp::{Nlp, NlpSolver};
use corridor::planner::Formulation;
use corridor::sim::World;
use std::sync::OnceLock;

const SCENARIOS: [&str; 4] = ["double-lane-change", "stop-sign", "following", "obstacle"];

fn run(world: &World, backend: Backend, samples: &[usize]) -> SampledRun {
    let mut p = planner(backend, Formulation::default(), 1.0).expect("backend");
    closed_loop(world, &mut p, 1.0, samples, &mut |_, _| {}).expect("closed loop runs")
}

fn periods(world: &World) -> usize {
    (world.scenario.duration_s / 0.075).round() as usize
}

/// Ipopt's closed loop of every scenario, with the problems of 20 sampled steps (shared by
/// the tests of this file).
fn ipopt_runs() -> &'static Vec<(World, SampledRun)> {
    static RUNS: OnceLock<Vec<(World, SampledRun)>> = OnceLock::new();
    RUNS.get_or_init(|| {
        SCENARIOS
            .iter()
            .map(|name| {
                let world = common::world(name);
                let cl = run(&world, Backend::Ipopt, &sample_steps(periods(&world), 20));
                (world, cl)
            })
            .collect()
    })
}

#[test]
fn full_sqp_drives_like_ipopt_on_every_scenario() {
    full_sqp_drives_like_ipopt(|name| name != "stop-sign");
}

#[test]
fn full_sqp_drives_like_ipopt_at_the_stop_sign() {
    full_sqp_drives_like_ipopt(|name| name == "stop-sign");
}

fn full_sqp_drives_like_ipopt(which: impl Fn(&str) -> bool) {
    for (world, reference) in ipopt_runs() {
        let name = &world.scenario.name;
        if !which(name) {
            continue;
        }
        let sqp = run(world, Backend::Sqp, &[]);
        let (a, b) = (&sqp.record.metrics, &reference.record.metrics);
        assert_eq!(a.fallbacks, 0, "{name}: {:?}", a.status_counts);
        assert!(
            (a.max_lateral_error_m - b.max_lateral_error_m).abs() <= 0.01,
            "{name}: max lateral error {} vs Ipopt's {}",
            a.max_lateral_error_m,
            b.max_lateral_error_m
        );
        // Step by step, not only the maximum.
        let worst = sqp
            .record
            .steps
            .iter()
            .zip(&reference.record.steps)
            .map(|(s, r)| (s.lateral_error_m - r.lateral_error_m).abs())
            .fold(0.0f64, f64::max);
        assert!(worst <= 0.01, "{name}: lateral error differs by {worst} m");
        assert!(
            (a.final_speed_mps - b.final_speed_mps).abs() <= 0.01,
            "{name}"
        );
    }
}

#[test]
fn rti_keeps_every_safety_result() {
    for name in SCENARIOS {
        let world = common::world(name);
        // RTI keeps the reference point past the obstacle: with the body outline its one QP
        // per step is infeasible once the covering circles' rows bind, and it stops in front
        // of it (docs/decisions/0023-the-body-in-the-corridor.md, "Consequences").
        let rti = if name == "obstacle" {
            let settings =
                corridor::experiments::RunSetup::reproducible(Formulation::default(), 1.0)
                    .with_footprint(corridor::planner::Footprint::ReferencePoint)
                    .settings();
            let solver = Backend::SqpRti.build().expect("backend");
            let mut p = corridor::planner::TrajectoryPlanner::<KinematicBicycle>::new(
                KinematicBicycle::paper(),
                settings,
                solver,
            )
            .expect("valid settings");
            closed_loop(&world, &mut p, 1.0, &[], &mut |_, _| {}).expect("closed loop runs")
        } else {
            run(&world, Backend::SqpRti, &[])
        };
        let m = &rti.record.metrics;
        assert!(
            m.max_corridor_violation_m <= 0.01,
            "{name}: outside the corridor by {}",
            m.max_corridor_violation_m
        );
        if let Some(over) = m.stop_overshoot_m {
            assert!(over <= 0.01, "{name}: {over} m past the stop line");
        }
        // Gaps from the front bumper with the body, clearance from the footprint to the edge
        // of the circle it was given.
        let sizes = corridor::sim::ObstacleSizes::for_outline(rti.record.footprint == "body");
        if let Some((_, _, min_gap)) = world.lead_at_sized(0.0, sizes) {
            let gap = m.min_gap_m.expect("following scenario");
            assert!(gap >= min_gap - 0.01, "{name}: gap {gap} < {min_gap}");
        }
        for o in world.obstacles() {
            let c = m.min_obstacle_clearance_m.expect("obstacle scenario");
            assert!(c >= -0.01, "{name}: clearance {c} from the edge");
            // Passed, not stuck in front of it.
            let last = rti.record.final_state;
            assert!(
                last.x > o.x + 10.0 && m.final_speed_mps > 7.0,
                "{name}: {last:?}"
            );
        }
        // RTI plans are applied, not replaced by the fallback.
        assert_eq!(m.fallbacks, 0, "{name}: {:?}", m.status_counts);
    }
}

/// The inequality rows (corridor and user) within `tol` of a bound at `x`.
fn active_set(nlp: &mut KinematicTranscription, x: &[f64], tol: f64) -> Vec<usize> {
    let m = nlp.num_constraints();
    let (mut lo, mut up, mut g) = (vec![0.0; m], vec![0.0; m], vec![0.0; m]);
    nlp.constraint_bounds(&mut lo, &mut up);
    nlp.constraints(x, &mut g).unwrap();
    (0..m)
        .filter(|&j| lo[j] != up[j])
        .filter(|&j| (g[j] - lo[j]).abs() <= tol || (up[j] - g[j]).abs() <= tol)
        .collect()
}

fn solve(data: &ProblemData, backend: Backend) -> (KinematicTranscription, Vec<f64>) {
    let mut nlp = KinematicTranscription::new(KinematicBicycle::paper(), data).unwrap();
    let mut solver = backend.build().unwrap();
    let sol = solver.solve(&mut nlp, None).unwrap();
    assert!(sol.status.is_success(), "{backend}: {:?}", sol.status);
    (nlp, sol.x)
}

#[test]
fn full_sqp_reaches_ipopts_optimum_on_sampled_steps() {
    let backends = vec![Backend::Ipopt, Backend::Sqp];
    let mut active_rows = 0;
    for (world, reference) in ipopt_runs() {
        let name = &world.scenario.name;
        assert_eq!(reference.problems.len(), 20, "{name}");
        for (step, data) in &reference.problems {
            let r = compare_problem(name, *step, 0.0, data, &backends).unwrap();
            let sqp = &r.solves[1];
            assert!(
                r.solves[0].success,
                "{name} step {step}: Ipopt {:?}",
                r.solves[0]
            );
            assert!(sqp.success, "{name} step {step}: {sqp:?}");
            let d = sqp.relative_difference.expect("both succeeded");
            assert!(d <= 1e-6, "{name} step {step}: relative difference {d:e}");

            // Same active set: rows within 1e-6 of a bound at both optima.
            let (mut n1, x1) = solve(data, Backend::Ipopt);
            let (mut n2, x2) = solve(data, Backend::Sqp);
            let a1 = active_set(&mut n1, &x1, 1e-6);
            let a2 = active_set(&mut n2, &x2, 1e-6);
            assert_eq!(a1, a2, "{name} step {step}: active sets differ");
            active_rows += a1.len();
        }
    }
    // The comparison is not vacuous: constraints bind on some sampled steps.
    assert!(active_rows > 0);
}
