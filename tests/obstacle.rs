//! A keep-out circle in the lane (paper Fig. 6) in closed loop.

mod common;
use corridor::planner::Formulation;

#[test]
fn default_formulation_passes_the_obstacle_and_returns_to_the_lane() {
    let world = common::world("obstacle");
    let run = common::run(&world, Formulation::default(), 1.0);
    let m = &run.metrics;
    let circle = world.obstacles()[0];
    // The car's body stays clear of the obstacle's own circle (clearance to its edge).
    assert_eq!(run.footprint, "body");
    assert!(
        m.min_obstacle_clearance_m.unwrap() >= -0.01,
        "clearance {:?}",
        m.min_obstacle_clearance_m
    );
    assert!(
        m.max_corridor_violation_m <= 0.01,
        "corridor {}",
        m.max_corridor_violation_m
    );
    assert_eq!(m.fallbacks, 0, "{:?}", m.status_counts);
    let last = run.steps.last().unwrap();
    assert!(
        last.state.x > circle.x + 20.0,
        "did not pass: x = {}",
        last.state.x
    );
    assert!(
        m.final_speed_mps > 7.5,
        "slowed down: {}",
        m.final_speed_mps
    );
    // Back in its own 3.5 m lane: the 1.8 m wide car fully inside it (|offset| <= 1.75 - 0.9 m).
    assert!(
        last.lateral_error_m.abs() <= 0.85,
        "not back in lane: {}",
        last.lateral_error_m
    );
}
