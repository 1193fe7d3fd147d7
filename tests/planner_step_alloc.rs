//! A warm planner step allocates nothing: the double lane change (a = 1, default formulation,
//! N = 30) in closed loop through `TrajectoryPlanner::step_into` with the SQP backends (`sqp`,
//! `sqp-rti`), whose callables do not allocate (the scenario's constraint generator returns
//! empty `Vec`s). Counted per thread by this test binary's own global allocator around each
//! `step_into` call (problem building, transcription update, solve, acceptance, plan): every
//! step after the first two (which size the buffers) must make **zero** allocations.
//! `step` (by value) is checked to return the same plans.

use corridor::api::{Control, State};
use corridor::backends::Backend;
use corridor::models::{KinematicBicycle, Plant, VehicleModel};
use corridor::mpc::PAPER_DT;
use corridor::planner::{Plan, PlannerSettings, TrajectoryPlanner};
use corridor::sim::{Scenario, World};
use corridor_test_problems::alloc_count::{
    thread_allocations as allocations, ThreadCountingAllocator,
};

#[global_allocator]
static GLOBAL: ThreadCountingAllocator = ThreadCountingAllocator;

/// Closed-loop periods (4.5 s of the double lane change: through both lane changes).
const PERIODS: usize = 60;
/// The first steps size every buffer (transcription, backend workspace, plan); not counted.
const WARM_UP: usize = 2;

fn dlc() -> World {
    Scenario::paper_named("double-lane-change")
        .expect("shipped scenario")
        .world()
        .expect("valid scenario")
}

fn planner(backend: Backend) -> TrajectoryPlanner<KinematicBicycle> {
    let settings = PlannerSettings::default().with_comfort_weight(1.0);
    let solver = backend.build().expect("backend builds");
    TrajectoryPlanner::new(KinematicBicycle::paper(), settings, solver).expect("valid settings")
}

/// Runs the closed loop with `step_into` (one `Plan` reused) and returns the allocations of
/// every step and the applied controls.
fn closed_loop_allocations(backend: Backend) -> (Vec<usize>, Vec<Control>) {
    let world = dlc();
    let mut planner = planner(backend);
    let plant = Plant::new(KinematicBicycle::paper(), 10).expect("plant");
    let model = *plant.model();
    let speed = world.desired_speed();
    let mut z = model.model_state(&world.initial_state());
    let mut plan = Plan::default();
    let (mut counts, mut controls) = (Vec::with_capacity(PERIODS), Vec::with_capacity(PERIODS));
    for i in 0..PERIODS {
        let state: State = model.api_state(&z);
        let generator = world.constraint_generator(i as f64 * PAPER_DT, PAPER_DT);
        let before = allocations();
        planner
            .step_into(&state, &speed, &world.road, &generator, &mut plan)
            .expect("planner step");
        counts.push(allocations() - before);
        assert!(
            !plan.diagnostics.status.is_fallback(),
            "{backend}: step {i} fell back: {:?}",
            plan.diagnostics.status
        );
        controls.push(plan.control);
        z = plant.step(&z, &plan.control, PAPER_DT);
    }
    (counts, controls)
}

fn assert_warm_steps_allocate_nothing(backend: Backend) {
    let (counts, _) = closed_loop_allocations(backend);
    let warm = &counts[WARM_UP..];
    let allocating: Vec<(usize, usize)> = warm
        .iter()
        .enumerate()
        .filter(|(_, &c)| c > 0)
        .map(|(i, &c)| (i + WARM_UP, c))
        .collect();
    assert!(
        allocating.is_empty(),
        "{backend}: warm planner steps that allocated (step, allocations): {allocating:?}"
    );
    // The warm-up did allocate (the counter works).
    assert!(counts[0] > 0, "{backend}: {counts:?}");
}

#[test]
fn a_warm_full_sqp_planner_step_allocates_nothing() {
    assert_warm_steps_allocate_nothing(Backend::Sqp);
}

#[test]
fn a_warm_rti_planner_step_allocates_nothing() {
    assert_warm_steps_allocate_nothing(Backend::SqpRti);
}

/// `step` is `step_into` a fresh plan: the same plans, and exactly the returned plan's four
/// vectors (states, their times, controls, lateral accelerations) allocated per warm step.
#[test]
fn step_by_value_returns_the_same_plans_and_allocates_only_the_plan() {
    let backend = Backend::Sqp;
    let world = dlc();
    let (_, reference) = closed_loop_allocations(backend);
    let mut planner = planner(backend);
    let plant = Plant::new(KinematicBicycle::paper(), 10).expect("plant");
    let model = *plant.model();
    let speed = world.desired_speed();
    let mut z = model.model_state(&world.initial_state());
    for (i, expected) in reference.iter().enumerate() {
        let state: State = model.api_state(&z);
        let generator = world.constraint_generator(i as f64 * PAPER_DT, PAPER_DT);
        let before = allocations();
        let plan = planner
            .step(&state, &speed, &world.road, &generator)
            .expect("planner step");
        let made = allocations() - before;
        assert_eq!(plan.control, *expected, "step {i}");
        assert_eq!(plan.states.len(), planner.settings().horizon.steps());
        if i >= WARM_UP {
            assert_eq!(made, 4, "step {i}");
        }
        z = plant.step(&z, &plan.control, PAPER_DT);
    }
}
