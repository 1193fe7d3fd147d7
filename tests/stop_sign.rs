//! The paper's stop sign (section VI-B, Figs. 11–12) in closed loop.

mod common;
use corridor::planner::Formulation;

fn check(formulation: Formulation) {
    let world = common::world("stop-sign");
    assert!(world.scenario.duration_s >= 20.0);
    let run = common::run(&world, formulation, 1.0);
    let m = &run.metrics;
    let name = formulation.name();
    assert!(
        m.stop_overshoot_m.unwrap() <= 0.01,
        "{name}: overshoot {:?}",
        m.stop_overshoot_m
    );
    assert!(
        m.final_speed_mps < 0.05,
        "{name}: final speed {}",
        m.final_speed_mps
    );
    assert_eq!(m.fallbacks, 0, "{name}: {:?}", m.status_counts);
    assert!(
        m.max_lateral_error_m < 0.01,
        "{name}: lateral error {}",
        m.max_lateral_error_m
    );
    // Accelerations within the vehicle's limits, and no oscillation: once braking starts the
    // speed never rises again and the acceleration never turns positive.
    assert!(m.max_abs_accel_mps2 <= 5.0);
    let start = run
        .steps
        .iter()
        .position(|s| s.control.accel < -0.05)
        .expect("the car brakes");
    for w in run.steps[start..].windows(2) {
        assert!(
            w[1].state.v <= w[0].state.v + 1e-6,
            "{name}: speed rises at t = {}",
            w[1].t
        );
        assert!(
            w[1].control.accel <= 1e-3,
            "{name}: accelerates at t = {}",
            w[1].t
        );
    }
}

#[test]
fn paper_formulation_stops_smoothly_behind_the_line() {
    check(Formulation::Paper);
}

#[test]
fn default_formulation_stops_smoothly_behind_the_line() {
    check(Formulation::default());
}
