//! Four planners stepping in four threads at once produce bit-identical plans (every state
//! and control of every plan, by `f64::to_bits`) to the same four runs done one after the
//! other, with Ipopt (whose solves are serialised behind a process-wide lock) and with SQP.

mod common;

use corridor::backends::Backend;
use corridor::models::{KinematicBicycle, Plant, VehicleModel};
use corridor::planner::{PlannerSettings, TrajectoryPlanner};
use corridor::sim::World;

const STEPS: usize = 40;

/// Every number of every plan of one closed-loop run, as bits.
fn run(world: &World, backend: Backend, comfort: f64) -> Vec<u64> {
    let settings = PlannerSettings::default()
        .with_comfort_weight(comfort)
        .with_deadline(corridor::planner::Deadline::Off);
    let mut planner = TrajectoryPlanner::<KinematicBicycle>::new(
        KinematicBicycle::paper(),
        settings,
        backend.build().unwrap(),
    )
    .unwrap();
    let plant = Plant::new(KinematicBicycle::paper(), 10).unwrap();
    let model = KinematicBicycle::paper();
    let mut z = model.model_state(&world.initial_state());
    let speed = world.desired_speed();
    let mut bits = Vec::new();
    for i in 0..STEPS {
        let t = i as f64 * 0.075;
        let state = model.api_state(&z);
        let plan = planner
            .step(
                &state,
                &speed,
                &world.road,
                &world.constraint_generator(t, 0.075),
            )
            .unwrap();
        assert!(!plan.diagnostics.status.is_fallback(), "{backend} step {i}");
        for s in &plan.states {
            bits.extend(s.to_array().map(f64::to_bits));
        }
        for u in &plan.controls {
            bits.extend(u.to_array().map(f64::to_bits));
        }
        z = plant.step(&z, &plan.control, 0.075);
    }
    bits
}

/// Four different runs: two scenarios, two comfort weights.
fn jobs() -> Vec<(World, f64)> {
    vec![
        (common::world("double-lane-change"), 1.0),
        (common::world("double-lane-change"), 10.0),
        (common::world("obstacle"), 1.0),
        (common::world("stop-sign"), 1.0),
    ]
}

fn same_in_threads_as_serially(backend: Backend) {
    let jobs = jobs();
    let serial: Vec<Vec<u64>> = jobs.iter().map(|(w, a)| run(w, backend, *a)).collect();
    let parallel: Vec<Vec<u64>> = std::thread::scope(|scope| {
        let handles: Vec<_> = jobs
            .iter()
            .map(|(w, a)| scope.spawn(move || run(w, backend, *a)))
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    for (i, (s, p)) in serial.iter().zip(&parallel).enumerate() {
        assert_eq!(s.len(), STEPS * 30 * 6, "{backend} run {i}");
        assert!(
            s == p,
            "{backend} run {i}: plans differ between threads and serial"
        );
    }
    // The four runs are really different problems (the comparison is not trivial).
    assert!(serial[0] != serial[1] && serial[0] != serial[2] && serial[2] != serial[3]);
}

#[test]
fn ipopt_planners_in_four_threads_match_serial_runs_bit_for_bit() {
    same_in_threads_as_serially(Backend::Ipopt);
}

#[test]
fn sqp_planners_in_four_threads_match_serial_runs_bit_for_bit() {
    same_in_threads_as_serially(Backend::Sqp);
}
