//! Full SQP's tiny-step rule (`corridor-sqp`, `TINY_STEP`): near a solution, a QP step that
//! moves the point by rounding only is taken whole so that the QP's multipliers are taken too.
//! Before the rule, on the double lane change (a = 1, default formulation, the planner's
//! rolled-out warm start) with the QP tolerance cap of 1e-6 the Armijo test, deciding on the rounding noise of the merit
//! function's violation term, cut such steps to `alpha` ~ 1e-7; the dual error stalled at
//! 2.9e-8 (tolerance 1e-8) and four steps of the closed loop ran into the 200-iteration limit
//! (mean 4.91 SQP iterations per step instead of 2.44). Every step must now be solved in a few
//! iterations.

use corridor::models::{KinematicBicycle, Plant, VehicleModel};
use corridor::mpc::PAPER_DT;
use corridor::nlp::SolveStatus;
use corridor::planner::{Plan, PlanStatus, PlannerSettings, TrajectoryPlanner};
use corridor::sim::Scenario;
use corridor::sqp::{SqpSettings, SqpSolver};

#[test]
fn full_sqp_does_not_stall_on_rounding_sized_steps() {
    let world = Scenario::paper_named("double-lane-change")
        .expect("shipped scenario")
        .world()
        .expect("valid scenario");
    // The settings at which the stall was found (the default cap; the rolled-out warm start).
    let settings = SqpSettings {
        qp_tolerance_max: 1e-6,
        ..SqpSettings::default()
    };
    let solver = SqpSolver::new(settings).expect("valid settings");
    let mut planner = TrajectoryPlanner::<KinematicBicycle>::new(
        KinematicBicycle::paper(),
        PlannerSettings::default()
            .with_deadline(corridor::planner::Deadline::Off)
            .with_comfort_weight(1.0)
            .with_rolled_out_warm_start(true),
        Box::new(solver),
    )
    .expect("valid settings");
    let plant = Plant::new(KinematicBicycle::paper(), 10).expect("plant");
    let model = *plant.model();
    let speed = world.desired_speed();
    let mut z = model.model_state(&world.initial_state());
    let mut plan = Plan::default();
    let periods = (world.scenario.duration_s / PAPER_DT).round() as usize;
    let mut worst = (0, 0);
    for i in 0..periods {
        let generator = world.constraint_generator(i as f64 * PAPER_DT, PAPER_DT);
        planner
            .step_into(
                &model.api_state(&z),
                &speed,
                &world.road,
                &generator,
                &mut plan,
            )
            .expect("planner step");
        assert_eq!(
            plan.diagnostics.status,
            PlanStatus::Optimal(SolveStatus::Solved),
            "step {i}"
        );
        if plan.diagnostics.iterations > worst.0 {
            worst = (plan.diagnostics.iterations, i);
        }
        z = plant.step(&z, &plan.control, PAPER_DT);
    }
    assert!(
        worst.0 <= 6,
        "{} SQP iterations at step {}",
        worst.0,
        worst.1
    );
}
