//! Shared closed-loop helpers: the paper's scenarios run through the real planner and Ipopt.
#![allow(dead_code)]

use corridor::backends::Backend;
use corridor::models::{KinematicBicycle, Plant};
use corridor::planner::{Formulation, PlannerSettings, TrajectoryPlanner};
use corridor::sim::{simulate, RunRecord, Scenario, World};

/// The world of a shipped paper scenario.
pub fn world(name: &str) -> World {
    Scenario::paper_named(name)
        .expect("shipped scenario")
        .world()
        .expect("valid scenario")
}

/// Runs `world` in closed loop with the paper's car, Ipopt and comfort weight `a`.
pub fn run(world: &World, formulation: Formulation, a: f64) -> RunRecord {
    // Tests assert what a run does, not how fast this machine is: no deadline.
    // The paper's formulation with the paper's convention (the reference point, obstacles
    // grown for it by the scenario), the default one with the car's body.
    let footprint = match formulation {
        Formulation::Paper => corridor::planner::Footprint::ReferencePoint,
        Formulation::Careful(_) => corridor::planner::Footprint::Body,
    };
    let settings = PlannerSettings::default()
        .with_deadline(corridor::planner::Deadline::Off)
        .with_comfort_weight(a)
        .with_formulation(formulation)
        .with_footprint(footprint);
    let backend = Backend::Ipopt.build().expect("ipopt backend");
    let mut planner =
        TrajectoryPlanner::<KinematicBicycle>::new(KinematicBicycle::paper(), settings, backend)
            .expect("valid settings");
    let plant = Plant::new(KinematicBicycle::paper(), 10).expect("valid plant");
    simulate(
        world,
        &mut planner,
        &plant,
        formulation.name(),
        a,
        &mut |_, _| {},
    )
    .expect("closed loop runs")
}

/// Runs `world` in closed loop with the paper's car, `backend`, the default settings and
/// comfort weight 1.
pub fn run_backend(world: &World, backend: Backend) -> RunRecord {
    let settings = PlannerSettings::default().with_deadline(corridor::planner::Deadline::Off);
    let solver = backend.build().expect("backend builds");
    let mut planner =
        TrajectoryPlanner::<KinematicBicycle>::new(KinematicBicycle::paper(), settings, solver)
            .expect("valid settings");
    let plant = Plant::new(KinematicBicycle::paper(), 10).expect("valid plant");
    simulate(world, &mut planner, &plant, "default", 1.0, &mut |_, _| {}).expect("closed loop runs")
}
