//! Measures the largest corridor multiplier of every solved step of the paper's scenarios
//! with a HARD corridor, the number the soft corridor's exact penalty must exceed
//! (`CarefulOptions::corridor`, `docs/decisions/0005-hard-corridor-by-default.md`).
//!
//! Run with `cargo run --release --example corridor_multipliers`. For each scenario, formulation
//! and comfort weight of `corridor reproduce` it prints the largest `|lambda|` of a corridor row
//! (cost per metre of the boundary) over the closed loop, and the step where it occurred.

use corridor::backends::Backend;
use corridor::models::{KinematicBicycle, Plant, VehicleModel};
use corridor::planner::{Formulation, PlannerSettings, TrajectoryPlanner};
use corridor::sim::{RoadSpec, Scenario};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let model = KinematicBicycle::paper();
    let plant = Plant::new(model, 10)?;
    let mut overall: f64 = 0.0;
    println!("| scenario | formulation | a | max corridor multiplier | at t (s) | solved steps |");
    println!("|---|---|---|---|---|---|");
    // The paper's scenarios, and the double lane change narrowed to +-0.75 m (`double-lane-change-narrow`), where the
    // corridor is active (on the paper's 5 m road it never is).
    let mut scenarios = Scenario::paper();
    let mut narrow = Scenario::paper_named("double-lane-change").ok_or("no DLC scenario")?;
    narrow.name = "double-lane-change-narrow".into();
    if let RoadSpec::DoubleLaneChange {
        left_m, right_m, ..
    } = &mut narrow.road
    {
        (*left_m, *right_m) = (0.75, 0.75);
    }
    scenarios.push(narrow);
    for scenario in scenarios {
        let world = scenario.world()?;
        let comforts: &[f64] = if scenario.name.starts_with("double-lane-change") {
            &[0.01, 0.1, 1.0, 10.0, 100.0]
        } else {
            &[1.0]
        };
        for formulation in [Formulation::Paper, Formulation::default()] {
            for &a in comforts {
                let settings = PlannerSettings::default()
                    .with_comfort_weight(a)
                    .with_formulation(formulation); // hard corridor rows in both
                let dt = settings.dt();
                let mut planner = TrajectoryPlanner::<KinematicBicycle>::new(
                    model,
                    settings,
                    Backend::Ipopt.build()?,
                )?;
                let periods = (world.scenario.duration_s / dt).round() as usize;
                let mut z = model.model_state(&world.initial_state());
                let speed = world.desired_speed();
                let (mut worst, mut worst_t, mut solved) = (0.0f64, 0.0, 0);
                for i in 0..periods {
                    let t = i as f64 * dt;
                    let state = model.api_state(&z);
                    let constraints = world.constraint_generator(t, dt);
                    let plan = planner.step(&state, &speed, &world.road, &constraints)?;
                    let lambda = plan.diagnostics.corridor_multiplier_max;
                    if !plan.diagnostics.status.is_fallback() {
                        solved += 1;
                        if lambda > worst {
                            worst = lambda;
                            worst_t = t;
                        }
                    }
                    z = plant.step(&z, &plan.control, dt);
                }
                overall = overall.max(worst);
                println!(
                    "| {} | {} | {a} | {worst:.3e} | {worst_t:.2} | {solved} |",
                    scenario.name,
                    formulation.name()
                );
            }
        }
    }
    println!("\nlargest corridor multiplier over all runs: {overall:.3e}");
    Ok(())
}
