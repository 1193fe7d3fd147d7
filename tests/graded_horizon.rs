//! The planner on a 5 s graded horizon (10 control periods, then growing steps; 30 stages)
//! in closed loop with both Ipopt and full SQP: the double lane change and the following
//! scenario run without fallbacks, within the road, the plans' times span 5 s, and both
//! backends drive alike.

mod common;

use corridor::backends::Backend;
use corridor::models::{KinematicBicycle, Plant};
use corridor::planner::{
    Deadline, Formulation, GradedHorizon, Horizon, PlannerSettings, TrajectoryPlanner,
};
use corridor::sim::{simulate, RunRecord, World};

fn graded_run(world: &World, backend: Backend) -> RunRecord {
    let settings = PlannerSettings::default()
        .with_deadline(Deadline::Off)
        .with_time_horizon(Horizon::Graded(GradedHorizon::FIVE_SECONDS))
        .with_formulation(Formulation::default());
    let solver = backend.build().expect("backend builds");
    let mut planner =
        TrajectoryPlanner::<KinematicBicycle>::new(KinematicBicycle::paper(), settings, solver)
            .expect("valid settings");
    let plant = Plant::new(KinematicBicycle::paper(), 10).expect("valid plant");
    simulate(world, &mut planner, &plant, "default", 1.0, &mut |_, _| {}).expect("runs")
}

#[test]
fn a_graded_five_second_horizon_drives_the_scenarios_on_both_backends() {
    for name in ["double-lane-change", "following"] {
        let world = common::world(name);
        let ipopt = graded_run(&world, Backend::Ipopt);
        let sqp = graded_run(&world, Backend::Sqp);
        let uniform = common::run_backend(&world, Backend::Ipopt);
        for (backend, r) in [("ipopt", &ipopt), ("sqp", &sqp)] {
            let m = &r.metrics;
            assert_eq!(m.fallbacks, 0, "{name} {backend}: {:?}", m.status_counts);
            assert!(
                m.max_corridor_violation_m <= 1e-3,
                "{name} {backend}: left the corridor by {} m",
                m.max_corridor_violation_m
            );
            // As close to the centre line as the paper's horizon, or a little closer.
            assert!(
                m.max_lateral_error_m <= uniform.metrics.max_lateral_error_m + 0.1,
                "{name} {backend}: max lateral error {} vs {} on N = 30 uniform",
                m.max_lateral_error_m,
                uniform.metrics.max_lateral_error_m
            );
        }
        let (a, b) = (&ipopt.metrics, &sqp.metrics);
        assert!(
            (a.max_lateral_error_m - b.max_lateral_error_m).abs() <= 0.02,
            "{name}: {} vs {}",
            a.max_lateral_error_m,
            b.max_lateral_error_m
        );
        assert!(
            (a.final_speed_mps - b.final_speed_mps).abs() <= 0.05,
            "{name}"
        );
    }
}

#[test]
fn a_graded_plan_spans_its_lookahead_and_replays_per_control_period() {
    let corridor =
        |x: f64, _y: f64, s: f64| corridor::api::CorridorSample::new(x + s, 0.0, 0.0, 2.5, 2.5);
    let speed = |_x: f64, _y: f64, _k: usize| 10.0;
    let none = |_z: &corridor::api::State, _k: usize| Vec::new();
    let settings = PlannerSettings::default()
        .with_deadline(Deadline::Off)
        .with_time_horizon(Horizon::Graded(GradedHorizon::FIVE_SECONDS));
    let solver = Backend::Sqp.build().expect("backend builds");
    let mut planner =
        TrajectoryPlanner::<KinematicBicycle>::new(KinematicBicycle::paper(), settings, solver)
            .expect("valid settings");
    let mut state = corridor::api::State::new(0.0, 0.5, 0.0, 9.0);
    for _ in 0..5 {
        let plan = planner.step(&state, &speed, &corridor, &none).unwrap();
        assert_eq!(plan.times.len(), 30);
        assert!((plan.times[29] - 5.0).abs() < 1e-9, "{}", plan.times[29]);
        assert!((plan.times[0] - 0.075).abs() < 1e-15);
        // The last planned state is about 5 s of travel ahead.
        let last = plan.states[29];
        assert!(
            (last.x - state.x - 50.0).abs() < 5.0,
            "{}",
            last.x - state.x
        );
        state = plan.states[0];
    }
}
