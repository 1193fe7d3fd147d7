//! The planner keeps the vehicle's body, not its reference point, in the corridor and clear of
//! obstacles, from scenarios that give the world without knowing the vehicle:
//!
//! - the truck through a bend too tight for the road's desired speed slows before the bend
//!   and keeps its whole body inside the corridor;
//! - a wider vehicle than the one a scenario was written for passes the obstacle with its
//!   body clear of the obstacle's own circle, from the same scenario file;
//! - the paper's runs keep the paper's convention (the reference point, the scenario's grown
//!   radius) and say so.

use corridor::backends::Backend;
use corridor::experiments::vehicles::run_vehicle;
use corridor::experiments::RunSetup;
use corridor::models::VehicleConfig;
use corridor::planner::{Footprint, Formulation};
use corridor::sim::{ObstacleSizes, Scenario, World};

fn world(toml: &str) -> World {
    Scenario::from_toml_str(toml)
        .expect("valid scenario")
        .world()
        .expect("valid world")
}

/// A 60 m straight, a 90° bend of radius 35 m, and 60 m straight again, 6 m wide; the road
/// asks for 14 m/s, which the truck (lateral limit 2 m/s²) can drive only up to ~8.4 m/s in
/// the bend.
const TIGHT_BEND: &str = r#"
name = "tight-bend"
description = "14 m/s desired into a 35 m bend"
duration_s = 14.0

[initial_state]
s_m = 0.0
speed_mps = 12.0

[road]
kind = "curve"
straight_m = 60.0
radius_m = 35.0
angle_deg = 90.0
left_m = 3.0
right_m = 3.0

[desired_speed]
kind = "constant"
speed_mps = 14.0
"#;

#[test]
fn the_truck_slows_before_a_tight_bend_and_keeps_its_body_in_the_corridor() {
    let world = world(TIGHT_BEND);
    let truck = VehicleConfig::preset("truck").expect("preset");
    let setup = RunSetup::reproducible(Formulation::default(), 1.0);
    let run = run_vehicle(&world, &truck, &setup, Backend::Sqp, &mut |_, _| {}).expect("runs");
    let r = &run.record;
    assert_eq!(r.footprint, "body");
    let m = &r.metrics;
    assert!(
        m.max_corridor_violation_m <= 0.01,
        "the truck's body left the corridor by {} m",
        m.max_corridor_violation_m
    );
    // Slowed before the bend: at the bend's start (s = 60 m) within the lateral limit's
    // speed for R = 35 m, sqrt(2 * 35) = 8.4 m/s, give or take the corridor's room.
    let entry = r
        .steps
        .iter()
        .find(|st| world.road.project(st.state.x, st.state.y).s >= 60.0)
        .expect("reaches the bend");
    assert!(
        entry.state.v <= 9.0,
        "entered the bend at {} m/s",
        entry.state.v
    );
    assert_eq!(m.fallbacks, 0, "{:?}", m.status_counts);
}

/// A 2.5 m wide, 6 m long van: wider than the paper car the obstacle scenario's
/// point-mass radius was grown for.
const WIDE_VAN: &str = r#"
name = "wide van"
model = "kinematic_bicycle"

[geometry]
l_f_m = 1.8
l_r_m = 1.6

[body]
width_m = 2.5
front_m = 3.0
rear_m = 3.0

[limits]
speed_min_mps = 0.0
speed_max_mps = 30.0
accel_min_mps2 = -5.0
accel_max_mps2 = 2.0
steer_max_rad = 0.6
"#;

#[test]
fn a_wide_vehicle_passes_the_obstacle_with_its_body_clear_of_it() {
    let world = Scenario::paper_named("obstacle").unwrap().world().unwrap();
    let van = VehicleConfig::from_toml_str(WIDE_VAN).expect("valid vehicle");
    let setup = RunSetup::reproducible(Formulation::default(), 1.0);
    let run = run_vehicle(&world, &van, &setup, Backend::Sqp, &mut |_, _| {}).expect("runs");
    let m = &run.record.metrics;
    let clearance = m.min_obstacle_clearance_m.expect("an obstacle scenario");
    assert!(
        clearance >= -0.01,
        "the van's body reached {clearance} m into the obstacle"
    );
    assert!(m.max_corridor_violation_m <= 0.01, "{m:?}");
    assert_eq!(m.fallbacks, 0, "{:?}", m.status_counts);
    // It passed: the run ends beyond the obstacle (s = 35 m) at the road's speed.
    let end = world
        .road
        .project(run.record.final_state.x, run.record.final_state.y);
    assert!(
        end.s > 60.0 && (m.final_speed_mps - 8.0).abs() < 0.5,
        "{end:?}"
    );
    // The same van as a point, with the scenario's radius grown for the paper car, would
    // have brushed it: the point-mass radius (2 m) leaves 0.75 m for a 1.25 m half width.
    let point = world.obstacles_sized(ObstacleSizes::PointMass)[0].radius;
    let own = world.obstacles()[0].radius;
    assert!(point - own < 0.5 * 2.5, "{point} vs {own}");
}

#[test]
fn the_paper_runs_keep_the_reference_point_and_the_grown_radius() {
    let world = Scenario::paper_named("obstacle").unwrap().world().unwrap();
    let paper_car = VehicleConfig::preset("paper-car").unwrap();
    let setup = RunSetup::reproducible(Formulation::Paper, 1.0);
    assert_eq!(setup.footprint, Footprint::ReferencePoint);
    let run =
        run_vehicle(&world, &paper_car, &setup, Backend::Ipopt, &mut |_, _| {}).expect("runs");
    assert_eq!(run.record.footprint, "reference-point");
    // Measured from the reference point to the grown (2 m) circle's edge: it stays out.
    let clearance = run.record.metrics.min_obstacle_clearance_m.unwrap();
    assert!((-1e-6..0.5).contains(&clearance), "{clearance}");
}
