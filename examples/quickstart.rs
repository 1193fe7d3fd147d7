//! The README's example, kept identical to it: a planner built from a backend
//! (`corridor_backends::Backend`) and the three callables of the paper's API, driving a
//! simulated car past a parked one. Run with `cargo run --release --example quickstart`.

use corridor_api::{Constraint, CorridorSample, State};
use corridor_backends::Backend;
use corridor_models::{KinematicBicycle, Plant, VehicleModel};
use corridor_planner::{KinematicPlanner, PlannerSettings};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    // Higher-level software: a straight road along +x, 5 m wide, 10 m/s, and a parked car
    // (a keep-out circle of radius 1.5 m) 40 m ahead on the right half of the road.
    let corridor = |x: f64, _y: f64, s: f64| CorridorSample::new(x + s, 0.0, 0.0, 2.5, 2.5);
    let desired_speed = |_x: f64, _y: f64, _k: usize| 10.0;
    let constraints = |_z: &State, _k: usize| vec![Constraint::keep_out_circle(40.0, -1.5, 1.5)];

    // The planner alone knows the vehicle; the backend is chosen by name at run time.
    let car = KinematicBicycle::paper();
    let backend = "ipopt".parse::<Backend>()?.build()?;
    let mut planner = KinematicPlanner::new(car, PlannerSettings::default(), backend)?;

    // Closed loop: plan, apply the first control for one period, repeat.
    let plant = Plant::new(car, 10)?;
    let dt = planner.settings().dt();
    let mut state = State::new(0.0, 0.0, 0.0, 10.0);
    for _ in 0..80 {
        let plan = planner.step(&state, &desired_speed, &corridor, &constraints)?;
        let z = plant.step(&car.model_state(&state), &plan.control, dt);
        state = car.api_state(&z);
    }
    let (x, y, v) = (state.x, state.y, state.v);
    println!("after 6 s: x = {x:.1} m, y = {y:.2} m, v = {v:.2} m/s");
    Ok(())
}
