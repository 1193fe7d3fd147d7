//! The paper's car following (section VI-C, Figs. 13–14) in closed loop.

mod common;
use corridor::planner::Formulation;

#[test]
fn default_formulation_keeps_the_gap_without_weaving() {
    let world = common::world("following");
    assert!(world.scenario.duration_s >= 30.0);
    let run = common::run(&world, Formulation::default(), 1.0);
    let m = &run.metrics;
    // The gap is kept, and measured, from the car's front bumper.
    let sizes = corridor::sim::ObstacleSizes::Own;
    let (_, _, bumper_gap) = world.lead_at_sized(0.0, sizes).unwrap();
    assert!(
        m.min_gap_m.unwrap() >= bumper_gap - 0.01,
        "gap {:?}",
        m.min_gap_m
    );
    // Between the reference points that is the paper's gap: the one the stage keeps below.
    let (_, min_gap) = world.lead_s(0.0).unwrap();
    assert!(
        m.max_lateral_error_m <= 0.05,
        "weaving: lateral error {}",
        m.max_lateral_error_m
    );
    assert!(
        (m.final_speed_mps - 3.75).abs() < 0.02,
        "final speed {}",
        m.final_speed_mps
    );
    assert_eq!(m.fallbacks, 0, "{:?}", m.status_counts);
    // The car closes up by the end to a careful driver's distance: the minimum gap, the
    // margin the longitudinal stage keeps short of it (so that the NLP's gap row stays
    // inactive) and what braking that builds up at the comfort jerk loses, at the lead's
    // speed, on a lead that brakes at the comfort deceleration at once.
    let stage = corridor::planner::longitudinal::ReferenceSpeedSettings::default();
    let (d, j, v) = (stage.comfort_decel_mps2, stage.comfort_jerk_mps3, 3.75);
    let ramp = d / j;
    let build_up_lag = d * ramp * ramp / 3.0
        + 0.5 * d * ramp * (v / d - ramp)
        + (0.5 * d * ramp).powi(2) / (2.0 * d);
    let careful = min_gap + stage.cap_margin_m + build_up_lag;
    let last = run.steps.last().unwrap();
    let gap = world.lead_s(last.t).unwrap().0 - world.road.project(last.state.x, last.state.y).s;
    assert!(
        (gap - careful).abs() < 0.1,
        "gap {gap} at the end, a careful distance is {careful}"
    );
}

#[test]
fn paper_formulation_keeps_the_gap() {
    // The literal formulation keeps the hard gap, but its |v| speed term makes swerving
    // cheaper than braking once the gap binds (reported in summary.md, not asserted here).
    let world = common::world("following");
    let run = common::run(&world, Formulation::Paper, 1.0);
    let (_, min_gap) = world.lead_s(0.0).unwrap();
    assert!(
        run.metrics.min_gap_m.unwrap() >= min_gap - 0.01,
        "gap {:?}",
        run.metrics.min_gap_m
    );
    assert!(run.metrics.max_corridor_violation_m <= 0.01);
}
