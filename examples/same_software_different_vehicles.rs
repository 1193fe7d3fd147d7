//! The paper's claim, demonstrated: the same higher-level software — the same
//! `DesiredSpeed`, `DriveableCorridor` and `ConstraintGenerator` values — drives the paper's
//! car, a mid-size sedan (dry and wet road) and a heavy truck through the double lane change
//! and the obstacle scenario. Only the planner knows the vehicle.
//!
//! Then model mismatch: a planner with the kinematic bicycle driving the dynamic sedan, at
//! 10 and 15 m/s on the double lane change, against the planner that knows the dynamics.
//!
//! ```text
//! cargo run --release --example same_software_different_vehicles [-- BACKEND]
//! ```
//!
//! Prints a Markdown table (speeds in m/s, accelerations in m/s², distances in m).

use corridor::backends::Backend;
use corridor::experiments::vehicles::{
    comparison_markdown, dlc_at, run_mismatch, run_vehicle, COMPARED_VEHICLES,
};
use corridor::experiments::RunSetup;
use corridor::models::VehicleConfig;
use corridor::planner::Formulation;
use corridor::sim::Scenario;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let backend: Backend = std::env::args()
        .nth(1)
        .as_deref()
        .unwrap_or("ipopt")
        .parse()?;
    let mut runs = Vec::new();
    for name in ["double-lane-change", "obstacle"] {
        // The higher-level software: built once per scenario, the same for every vehicle.
        let world = Scenario::paper_named(name)
            .ok_or("shipped scenario")?
            .world()?;
        for vehicle in COMPARED_VEHICLES {
            let vehicle = VehicleConfig::preset(vehicle).ok_or("preset")?;
            eprintln!("{name}: {}", vehicle.label());
            runs.push(run_vehicle(
                &world,
                &vehicle,
                &RunSetup::reproducible(Formulation::default(), 1.0),
                backend,
                &mut |_, _| {},
            )?);
        }
    }
    let sedan = VehicleConfig::preset("sedan").ok_or("preset")?;
    for speed in [10.0, 15.0] {
        let world = dlc_at(speed);
        eprintln!("model mismatch at {speed} m/s");
        runs.push(run_vehicle(
            &world,
            &sedan,
            &RunSetup::reproducible(Formulation::default(), 1.0),
            backend,
            &mut |_, _| {},
        )?);
        runs.push(run_mismatch(
            &world,
            &sedan,
            &RunSetup::reproducible(Formulation::default(), 1.0),
            backend,
            &mut |_, _| {},
        )?);
    }
    println!("{}", comparison_markdown(&runs));
    Ok(())
}
