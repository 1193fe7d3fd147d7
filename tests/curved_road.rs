//! The default formulation on a curved road with binding longitudinal constraints: the speed
//! term must not make leaving the road's direction cheaper than braking (design pitfall:
//! "test it on curved roads and with binding longitudinal constraints").

mod common;
use corridor::planner::Formulation;
use corridor::sim::Scenario;

const CURVE: &str = r#"
name = "curve"
duration_s = 20.0
[initial_state]
s_m = 0.0
speed_mps = 8.0
[road]
kind = "curve"
straight_m = 20.0
radius_m = 40.0
angle_deg = 90.0
left_m = 2.5
right_m = 2.5
"#;

fn run(extra: &str, formulation: Formulation) -> corridor::sim::RunRecord {
    let world = Scenario::from_toml_str(&format!("{CURVE}{extra}"))
        .unwrap()
        .world()
        .unwrap();
    common::run(&world, formulation, 1.0)
}

#[test]
fn stops_at_a_line_in_the_curve_without_swerving() {
    // The stop line is 40 m along the road, in the middle of the arc.
    let run = run(
        r#"
[desired_speed]
kind = "stop_sign"
cruise_mps = 8.0
line_s_m = 40.0
detect_distance_m = 15.0
[[constraints]]
kind = "stop_line"
s_m = 40.0
"#,
        Formulation::default(),
    );
    let m = &run.metrics;
    assert!(
        m.stop_overshoot_m.unwrap() <= 0.01,
        "overshoot {:?}",
        m.stop_overshoot_m
    );
    assert!(
        m.final_speed_mps < 0.05,
        "final speed {}",
        m.final_speed_mps
    );
    assert!(m.max_corridor_violation_m <= 0.01);
    assert_eq!(m.fallbacks, 0, "{:?}", m.status_counts);
    assert!(
        m.max_lateral_error_m < 0.25,
        "swerved: lateral error {}",
        m.max_lateral_error_m
    );
}

#[test]
fn follows_a_slower_car_through_the_curve_on_the_centre_line() {
    // The paper's following speeds (4 m/s behind 3.75 m/s) on the 90° bend of radius 40 m.
    // A speed term that measured progress along the corridor heading instead of the centre
    // line let the car keep more speed on the outside edge at the same centre-line progress:
    // it drifted 1.4 m outwards. Measuring it along the centre line leaves about 8 cm (3 cm
    // with `directional_margin_mps` = 0.5). The gap is kept along the road.
    let text = CURVE
        .replace("duration_s = 20.0", "duration_s = 30.0")
        .replace("speed_mps = 8.0", "speed_mps = 4.0");
    let world = Scenario::from_toml_str(&format!(
        "{text}{}",
        r#"
[desired_speed]
kind = "constant"
speed_mps = 4.0
[[constraints]]
kind = "lead_vehicle"
start_s_m = 12.0
speed_mps = 3.75
min_gap_m = 8.0
"#
    ))
    .unwrap()
    .world()
    .unwrap();
    let run = common::run(&world, Formulation::default(), 1.0);
    let m = &run.metrics;
    assert!(m.min_gap_m.unwrap() >= 8.0 - 0.01, "gap {:?}", m.min_gap_m);
    assert!(
        m.max_lateral_error_m <= 0.1,
        "left the centre line: lateral error {}",
        m.max_lateral_error_m
    );
    assert!(
        (m.final_speed_mps - 3.75).abs() < 0.02,
        "final speed {}",
        m.final_speed_mps
    );
    assert_eq!(m.fallbacks, 0, "{:?}", m.status_counts);
}
