//! Heap allocations of one warm planner step, and where they are made: inside the backend's
//! solve, inside the three callables of higher-level software, and in the planner itself
//! (problem building, transcription update, the plan written by `step_into` into one `Plan`
//! reused from step to step). The double lane change
//! (a = 1, default formulation, N = 30) in closed loop; counted on the planner's thread by
//! the shared per-thread counting allocator (`corridor_test_problems::alloc_count`). A
//! measurement for the documentation; the test of the zero is the root
//! `tests/planner_step_alloc.rs`.
//!
//! ```text
//! cargo run --release -p corridor-sim --example step_allocations [-- BACKEND [PERIODS]]
//! ```
use corridor_api::{
    Constraint, ConstraintGenerator, CorridorSample, DesiredSpeed, DriveableCorridor, State,
};
use corridor_backends::Backend;
use corridor_models::{KinematicBicycle, Plant, VehicleModel};
use corridor_mpc::PAPER_DT;
use corridor_nlp::{Multipliers, Nlp, NlpSolver, Solution, SolverError, SolverKind};
use corridor_planner::{Plan, PlannerSettings, TrajectoryPlanner};
use corridor_sim::Scenario;
use corridor_test_problems::alloc_count::{
    thread_allocations as allocations, ThreadCountingAllocator,
};
use std::cell::Cell;
use std::time::Duration;

#[global_allocator]
static GLOBAL: ThreadCountingAllocator = ThreadCountingAllocator;

thread_local! {
    static IN_SOLVER: Cell<usize> = const { Cell::new(0) };
    static IN_CALLABLES: Cell<usize> = const { Cell::new(0) };
}

fn add(counter: &'static std::thread::LocalKey<Cell<usize>>, n: usize) {
    counter.with(|c| c.set(c.get() + n));
}

/// The backend, with the allocations of its solves counted.
struct CountedSolver(Box<dyn NlpSolver + Send>);

impl NlpSolver for CountedSolver {
    fn name(&self) -> &str {
        self.0.name()
    }
    fn kind(&self) -> SolverKind {
        self.0.kind()
    }
    fn set_time_limit(&mut self, limit: Option<Duration>) {
        self.0.set_time_limit(limit)
    }
    fn solve(
        &mut self,
        nlp: &mut dyn Nlp,
        warm: Option<&Multipliers>,
    ) -> Result<Solution, SolverError> {
        let before = allocations();
        let r = self.0.solve(nlp, warm);
        add(&IN_SOLVER, allocations() - before);
        r
    }
    fn solve_into(
        &mut self,
        nlp: &mut dyn Nlp,
        warm: Option<&Multipliers>,
        out: &mut Solution,
    ) -> Result<(), SolverError> {
        let before = allocations();
        let r = self.0.solve_into(nlp, warm, out);
        add(&IN_SOLVER, allocations() - before);
        r
    }
}

/// A callable with the allocations of its calls counted (the returned `Vec`s included).
struct Counted<'a, T>(&'a T);

impl<T: DriveableCorridor> DriveableCorridor for Counted<'_, T> {
    fn driveable_corridor(&self, x: f64, y: f64, s: f64) -> CorridorSample {
        let before = allocations();
        let r = self.0.driveable_corridor(x, y, s);
        add(&IN_CALLABLES, allocations() - before);
        r
    }
}

impl<T: DesiredSpeed> DesiredSpeed for Counted<'_, T> {
    fn desired_speed(&self, x: f64, y: f64, k: usize) -> f64 {
        let before = allocations();
        let r = self.0.desired_speed(x, y, k);
        add(&IN_CALLABLES, allocations() - before);
        r
    }
}

impl<T: ConstraintGenerator> ConstraintGenerator for Counted<'_, T> {
    fn constraint_generator(&self, z: &State, k: usize) -> Vec<Constraint> {
        let before = allocations();
        let r = self.0.constraint_generator(z, k);
        add(&IN_CALLABLES, allocations() - before);
        r
    }
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let backend = match args.get(1).map_or("sqp", String::as_str).parse::<Backend>() {
        Ok(b) => b,
        Err(e) => {
            eprintln!("{e}");
            std::process::exit(2);
        }
    };
    let periods: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(60);
    let world = Scenario::paper_named("double-lane-change")
        .expect("shipped scenario")
        .world()
        .expect("valid scenario");
    let settings = PlannerSettings::default().with_comfort_weight(1.0);
    let solver = match backend.build() {
        Ok(b) => CountedSolver(b),
        Err(e) => {
            eprintln!("{e}");
            std::process::exit(2);
        }
    };
    let mut planner = TrajectoryPlanner::<KinematicBicycle>::new(
        KinematicBicycle::paper(),
        settings,
        Box::new(solver),
    )
    .expect("valid settings");
    let plant = Plant::new(KinematicBicycle::paper(), 10).expect("plant");
    let model = *plant.model();
    let speed_source = world.desired_speed();
    let speed = Counted(&speed_source);
    let road = Counted(&world.road);
    let mut z = model.model_state(&world.initial_state());
    let (mut total, mut solver_sum, mut callables_sum, mut counted) = (0, 0, 0, 0);
    let mut fallbacks = 0;
    let mut plan = Plan::default();
    for i in 0..periods {
        let t = i as f64 * PAPER_DT;
        let state = model.api_state(&z);
        let generator = world.constraint_generator(t, PAPER_DT);
        let constraints = Counted(&generator);
        IN_SOLVER.with(|c| c.set(0));
        IN_CALLABLES.with(|c| c.set(0));
        let before = allocations();
        planner
            .step_into(&state, &speed, &road, &constraints, &mut plan)
            .expect("planner step");
        let all = allocations() - before;
        // The first steps set everything up; count the warm ones.
        if i >= 2 {
            total += all;
            solver_sum += IN_SOLVER.with(Cell::get);
            callables_sum += IN_CALLABLES.with(Cell::get);
            counted += 1;
            fallbacks += usize::from(plan.diagnostics.status.is_fallback());
        }
        z = plant.step(&z, &plan.control, PAPER_DT);
    }
    let n = counted.max(1) as f64;
    println!(
        "{backend}: {counted} warm planner steps ({fallbacks} fallbacks), allocations per step: \
         total {:.1} = backend solve {:.1} + callables {:.1} + planner {:.1}",
        total as f64 / n,
        solver_sum as f64 / n,
        callables_sum as f64 / n,
        (total - solver_sum - callables_sum) as f64 / n,
    );
}
