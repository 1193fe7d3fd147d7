//! The per-step deadline (`PlannerSettings::deadline`): a slow problem under a tiny deadline
//! returns a flagged safe plan within a small multiple of the deadline, while the same step
//! without one takes far longer; the real double lane change under a 1 ms deadline keeps
//! producing finite, safe, flagged plans and the car stays in the corridor.

mod common;

use corridor::api::{Control, State};
use corridor::backends::Backend;
use corridor::models::{KinematicBicycle, Plant, VehicleModel};
use corridor::nlp::{
    EvalError, EvalHook, Evaluation, Hooked, Multipliers, Nlp, NlpSolver, Solution, SolveStatus,
    SolverError, SolverKind,
};
use corridor::planner::{
    Deadline, FallbackReason, Plan, PlanStatus, PlannerSettings, TrajectoryPlanner,
};
use corridor::sim::World;
use std::time::Duration;

/// The tests of this file run one at a time: Ipopt's solves are serialised process-wide, so a
/// solve of one test waiting for another's would count against the waiting step's deadline.
static ONE_AT_A_TIME: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn one_at_a_time() -> std::sync::MutexGuard<'static, ()> {
    ONE_AT_A_TIME
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner)
}

/// Sleeps before every objective and Hessian evaluation.
struct Nap(Duration);

impl EvalHook for Nap {
    fn before(&mut self, what: Evaluation) -> Result<(), EvalError> {
        if matches!(what, Evaluation::Objective | Evaluation::Hessian) {
            std::thread::sleep(self.0);
        }
        Ok(())
    }
}

/// A backend whose problems are made slow: every solve sees the planner's problem through
/// [`Nap`]. The time limit is forwarded to the real backend.
struct SlowProblems {
    inner: Box<dyn NlpSolver + Send>,
    nap: Duration,
}

impl NlpSolver for SlowProblems {
    fn name(&self) -> &str {
        self.inner.name()
    }
    fn kind(&self) -> SolverKind {
        self.inner.kind()
    }
    fn set_time_limit(&mut self, limit: Option<Duration>) {
        self.inner.set_time_limit(limit)
    }
    fn solve(
        &mut self,
        nlp: &mut dyn Nlp,
        warm: Option<&Multipliers>,
    ) -> Result<Solution, SolverError> {
        let mut slow = Hooked::new(nlp, Nap(self.nap));
        self.inner.solve(&mut slow, warm)
    }
}

fn slow_planner(
    backend: Backend,
    deadline: Option<Duration>,
    footprint: corridor::planner::Footprint,
) -> TrajectoryPlanner {
    let settings = PlannerSettings {
        deadline: deadline.map_or(Deadline::Off, Deadline::Budget),
        footprint,
        ..Default::default()
    };
    let solver = SlowProblems {
        inner: backend.build().unwrap(),
        nap: Duration::from_millis(3),
    };
    TrajectoryPlanner::new(KinematicBicycle::paper(), settings, Box::new(solver)).unwrap()
}

/// The first (cold) step of the double lane change, 1.5 m off the centre line and turned away.
fn first_step(planner: &mut TrajectoryPlanner, world: &World) -> Plan {
    let s = world.initial_state();
    let state = State::new(s.x, s.y + 1.5, s.psi + 0.3, s.v);
    planner
        .step(
            &state,
            &world.desired_speed(),
            &world.road,
            &world.constraint_generator(0.0, 0.075),
        )
        .unwrap()
}

#[test]
fn a_tiny_deadline_bounds_a_slow_step() {
    let _serial = one_at_a_time();
    let world = common::world("double-lane-change");
    let deadline = Duration::from_millis(2);
    // The reference point: the start is 1.5 m off the centre line turned 0.3 rad away, where
    // the paper car's 6.7 m body would already stick out of the corridor.
    let point = corridor::planner::Footprint::ReferencePoint;
    for backend in [Backend::Ipopt, Backend::Sqp] {
        let full = first_step(&mut slow_planner(backend, None, point), &world);
        let d = &full.diagnostics;
        assert!(
            matches!(d.status, PlanStatus::Optimal(_)),
            "{backend}: {d:?}"
        );
        assert!(!d.deadline_missed);
        assert!(d.iterations >= 3, "{backend}: {} iterations", d.iterations);
        // Each iteration evaluates the objective and the Hessian at least once (>= 6 ms).
        let per_iteration = d.solve_time / d.iterations as u32;

        let limited = first_step(&mut slow_planner(backend, Some(deadline), point), &world);
        let l = &limited.diagnostics;
        assert_eq!(
            l.status,
            PlanStatus::Fallback {
                reason: FallbackReason::Solver(SolveStatus::TimeLimit),
                kind: corridor::planner::FallbackKind::Braking,
            },
            "{backend}"
        );
        assert!(l.deadline_missed, "{backend}");
        assert!(l.iterations < d.iterations, "{backend}: {l:?}");
        // Stopped at the first check after the deadline: one iteration (plus the checks'
        // granularity) past it, and far sooner than the unlimited step.
        assert!(
            l.step_time < deadline + 2 * per_iteration,
            "{backend}: {:?} with a {deadline:?} deadline, {per_iteration:?} per iteration",
            l.step_time
        );
        // (The unlimited step is only a few iterations for the banded-QP SQP, so the ratio is
        // modest; that the limited one stops sooner is what matters.)
        assert!(
            l.step_time < d.step_time,
            "{backend}: limited {:?}, unlimited {:?}",
            l.step_time,
            d.step_time
        );
        assert!(limited.control.accel.is_finite() && limited.control.steer.is_finite());
    }
}

/// The multi-start solves share the step's budget: once the first solve has spent it, the
/// pushed starts are skipped (and reported).
#[test]
fn multi_start_guesses_are_skipped_once_the_budget_is_spent() {
    let _serial = one_at_a_time();
    let world = common::world("obstacle");
    // Step the obstacle scenario until the obstacle is within the horizon's reach (the
    // planner then tries the pushed starts), with no deadline.
    let mut free = TrajectoryPlanner::<KinematicBicycle>::new(
        KinematicBicycle::paper(),
        PlannerSettings::default(),
        Backend::Ipopt.build().unwrap(),
    )
    .unwrap();
    let plant = Plant::new(KinematicBicycle::paper(), 10).unwrap();
    let model = KinematicBicycle::paper();
    let mut z = model.model_state(&world.initial_state());
    let speed = world.desired_speed();
    let mut found = None;
    for i in 0..400 {
        let t = i as f64 * 0.075;
        let state = model.api_state(&z);
        let cons = world.constraint_generator(t, 0.075);
        let plan = free.step(&state, &speed, &world.road, &cons).unwrap();
        if plan.diagnostics.starts > 1 {
            found = Some((state, t));
            break;
        }
        z = plant.step(&z, &plan.control, 0.075);
    }
    let (state, t) = found.expect("the obstacle scenario reaches a multi-start step");
    let mut slow = slow_planner(
        Backend::Ipopt,
        Some(Duration::from_millis(5)),
        corridor::planner::Footprint::Body,
    );
    let plan = slow
        .step(
            &state,
            &speed,
            &world.road,
            &world.constraint_generator(t, 0.075),
        )
        .unwrap();
    let d = &plan.diagnostics;
    assert_eq!(d.starts, 1, "{d:?}");
    assert!(d.skipped_starts >= 1, "{d:?}");
    assert!(d.deadline_missed);
    assert!(d.status.is_fallback(), "{d:?}");
}

fn finite(plan: &Plan) -> bool {
    let c: &Control = &plan.control;
    c.accel.is_finite()
        && c.steer.is_finite()
        && plan
            .states
            .iter()
            .all(|s| s.to_array().iter().all(|v| v.is_finite()))
}

/// The real double lane change under a deadline that bites (1 ms for Ipopt; 0.15 ms for
/// full SQP, whose median step is about 0.3 ms, so that 1 ms no longer bites): every step
/// returns a finite plan, any fallback says it was the time limit, and the car stays in the
/// corridor.
#[test]
fn the_double_lane_change_under_a_deadline_that_bites_stays_safe() {
    let _serial = one_at_a_time();
    let world = common::world("double-lane-change");
    for (backend, deadline) in [
        (Backend::Ipopt, Duration::from_millis(1)),
        (Backend::Sqp, Duration::from_micros(150)),
    ] {
        let settings = PlannerSettings::default().with_deadline(Deadline::Budget(deadline));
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
        let mut fallbacks = 0;
        for i in 0..80 {
            let t = i as f64 * 0.075;
            let state = model.api_state(&z);
            let cons = world.constraint_generator(t, 0.075);
            let plan = planner.step(&state, &speed, &world.road, &cons).unwrap();
            assert!(finite(&plan), "{backend} step {i}: {plan:?}");
            if let PlanStatus::Fallback { reason, .. } = &plan.diagnostics.status {
                fallbacks += 1;
                assert_eq!(
                    *reason,
                    FallbackReason::Solver(SolveStatus::TimeLimit),
                    "{backend} step {i}"
                );
                assert!(plan.diagnostics.deadline_missed, "{backend} step {i}");
            }
            z = plant.step(&z, &plan.control, 0.075);
            let now = model.api_state(&z);
            let p = world.road.project(now.x, now.y);
            let c = world.road.at(p.s);
            let outside = (p.lateral - c.left).max(-p.lateral - c.right);
            assert!(
                outside <= 0.01,
                "{backend} step {i}: lateral {} m, {outside} m outside the corridor",
                p.lateral
            );
        }
        assert!(
            fallbacks > 0,
            "{backend}: a {deadline:?} deadline never bit"
        );
    }
}

/// Stops every solve "at the time limit" after moving the start point by +1 cm in `y`, and
/// records the start points it was given.
struct AlwaysOutOfTime {
    starts: std::sync::Arc<std::sync::Mutex<Vec<Vec<f64>>>>,
}

impl NlpSolver for AlwaysOutOfTime {
    fn name(&self) -> &str {
        "always-out-of-time"
    }
    fn kind(&self) -> SolverKind {
        SolverKind::Converging
    }
    fn set_time_limit(&mut self, _: Option<Duration>) {}
    fn solve(
        &mut self,
        nlp: &mut dyn Nlp,
        _: Option<&Multipliers>,
    ) -> Result<Solution, SolverError> {
        let (n, m) = (nlp.num_variables(), nlp.num_constraints());
        let mut x = vec![0.0; n];
        nlp.initial_point(&mut x);
        self.starts.lock().unwrap().push(x.clone());
        for k in 1..=30 {
            x[k * 6 + 1] += 0.01; // y of z_k (stride nx + nu = 6)
        }
        Ok(Solution {
            status: SolveStatus::TimeLimit,
            objective: 0.0,
            g: vec![0.0; m],
            multipliers: Multipliers::zeros(n, m),
            iterations: 1,
            solve_time: Duration::ZERO,
            x,
        })
    }
}

/// A solve stopped by the deadline is not applied, but the next step starts from its last
/// iterate (shifted by one step) rather than cold, so progress carries over between steps.
#[test]
fn the_next_step_continues_from_a_timed_out_iterate() {
    let _serial = one_at_a_time();
    let starts = std::sync::Arc::new(std::sync::Mutex::new(Vec::new()));
    let solver = AlwaysOutOfTime {
        starts: starts.clone(),
    };
    let settings =
        PlannerSettings::default().with_deadline(Deadline::Budget(Duration::from_secs(1)));
    let mut planner = TrajectoryPlanner::<KinematicBicycle>::new(
        KinematicBicycle::paper(),
        settings,
        Box::new(solver),
    )
    .unwrap();
    let road =
        |x: f64, _y: f64, s: f64| corridor::api::CorridorSample::new(x + s, 0.0, 0.0, 2.5, 2.5);
    let speed = |_: f64, _: f64, _: usize| 10.0;
    let none = corridor::api::NoConstraints;
    let a = planner
        .step(&State::new(0.0, 0.0, 0.0, 10.0), &speed, &road, &none)
        .unwrap();
    assert!(a.diagnostics.status.is_fallback());
    let b = planner
        .step(&State::new(0.75, 0.0, 0.0, 10.0), &speed, &road, &none)
        .unwrap();
    assert!(b.diagnostics.status.is_fallback());
    let starts = starts.lock().unwrap();
    assert_eq!(starts.len(), 2);
    // Step 2 started from step 1's iterate shifted: z_k(2) = z_{k+1}(1) + 1 cm in y.
    for k in 1..30 {
        let second = starts[1][k * 6 + 1];
        let first = starts[0][(k + 1) * 6 + 1] + 0.01;
        assert!(
            (second - first).abs() < 1e-12,
            "k = {k}: {second} vs {first}"
        );
    }
}

#[test]
fn a_planner_has_its_control_period_as_deadline_unless_told_otherwise() {
    let settings = PlannerSettings::default();
    assert_eq!(settings.deadline, Deadline::ControlPeriod);
    assert_eq!(
        settings.step_budget(),
        Some(Duration::from_secs_f64(settings.dt()))
    );
    assert_eq!(settings.with_deadline(Deadline::Off).step_budget(), None);
    // A backend that sleeps 30 ms before every objective and Hessian evaluation needs several
    // times the 75 ms period for a step: with the default deadline the step stops early and
    // hands over the flagged fallback instead.
    let _serial = one_at_a_time();
    let world = common::world("double-lane-change");
    let solver = SlowProblems {
        inner: Backend::Ipopt.build().unwrap(),
        nap: Duration::from_millis(30),
    };
    let mut planner = TrajectoryPlanner::new(
        KinematicBicycle::paper(),
        PlannerSettings::default(),
        Box::new(solver),
    )
    .unwrap();
    let d = first_step(&mut planner, &world).diagnostics;
    assert!(d.deadline_missed, "{d:?}");
    assert!(
        matches!(
            d.status,
            PlanStatus::Fallback {
                reason: FallbackReason::Solver(SolveStatus::TimeLimit),
                ..
            }
        ),
        "{d:?}"
    );
}
