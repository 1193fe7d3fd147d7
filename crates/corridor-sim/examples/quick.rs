//! Runs one scenario in closed loop and prints its metrics (development aid).
use corridor_backends::Backend;
use corridor_models::{KinematicBicycle, Plant};
use corridor_planner::{Formulation, PlannerSettings, TrajectoryPlanner};
use corridor_sim::{simulate, Scenario};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let name = args.get(1).map_or("double-lane-change", |s| s.as_str());
    let formulation =
        Formulation::from_name(args.get(2).map_or("default", |s| s.as_str())).unwrap();
    let a: f64 = args.get(3).map_or(1.0, |s| s.parse().unwrap());
    let world = Scenario::paper_named(name).unwrap().world().unwrap();
    let settings = PlannerSettings::default()
        .with_comfort_weight(a)
        .with_formulation(formulation);
    let mut planner = TrajectoryPlanner::<KinematicBicycle>::new(
        KinematicBicycle::paper(),
        settings,
        Backend::Ipopt.build().unwrap(),
    )
    .unwrap();
    let plant = Plant::new(KinematicBicycle::paper(), 10).unwrap();
    let run = simulate(
        &world,
        &mut planner,
        &plant,
        formulation.name(),
        a,
        &mut |_, _| {},
    )
    .unwrap();
    println!("{:#?}", run.metrics);
    if let Some(path) = args.get(4) {
        std::fs::write(path, run.to_csv()).unwrap();
    }
}
