//! The planner's unit tests: real-time iteration acceptance, the fallbacks, and the
//! multi-start's circle recovery.

use super::fallback::{PREVIOUS_PLAN_TOLERANCE, REPLAY_CORRIDOR_MARGIN_M};
use super::*;
use crate::plan::{FallbackKind, PlanStatus};
use corridor_api::{CorridorSample, NoConstraints};
use corridor_models::{rk4_step, NU};
use corridor_mpc::Layout;
use corridor_nlp::{Nlp, ProblemError, SolverError, SolverKind};
use std::time::Duration;

/// What the fake real-time iteration does to the start point before returning it.
#[derive(Clone, Copy)]
enum Fake {
    /// The start point as it is (a dynamically feasible rollout on the centre line).
    Start,
    /// The start point with a 5 cm jump in `x` at step 3 (a large dynamics residual).
    Residual,
    /// A slight left steering everywhere, states left as guessed: each step's residual is
    /// below 1 cm, but driven for the horizon the controls leave the corridor.
    SteerOff,
}

struct FakeRti(Fake);

impl NlpSolver for FakeRti {
    fn name(&self) -> &str {
        "fake"
    }
    fn kind(&self) -> SolverKind {
        SolverKind::RealTimeIteration
    }
    fn set_time_limit(&mut self, _: Option<Duration>) {
        // Returns at once: nothing to cut short.
    }
    fn solve(
        &mut self,
        nlp: &mut dyn Nlp,
        _warm: Option<&Multipliers>,
    ) -> Result<Solution, SolverError> {
        let mut x = vec![0.0; nlp.num_variables()];
        nlp.initial_point(&mut x);
        let layout = Layout::new(PLANNER_TEST_N, 4, NU, &[0; PLANNER_TEST_N]);
        match self.0 {
            Fake::Start => {}
            Fake::Residual => x[layout.state_index(3)] += 0.05,
            Fake::SteerOff => {
                for k in 0..PLANNER_TEST_N {
                    x[layout.control_index(k) + 1] = 0.025;
                }
            }
        }
        solution_at(nlp, x, SolveStatus::StepTaken)
    }
}

/// A fake backend's one-iteration answer `x` with `status`: its objective and
/// constraints evaluated, zero multipliers.
fn solution_at(
    nlp: &mut dyn Nlp,
    x: Vec<f64>,
    status: SolveStatus,
) -> Result<Solution, SolverError> {
    let (n, m) = (nlp.num_variables(), nlp.num_constraints());
    let mut g = vec![0.0; m];
    nlp.constraints(&x, &mut g)?;
    Ok(Solution {
        status,
        objective: nlp.objective(&x)?,
        x,
        g,
        multipliers: Multipliers::zeros(n, m),
        iterations: 1,
        solve_time: Duration::ZERO,
    })
}

const PLANNER_TEST_N: usize = 20;

fn plan_with(fake: Fake) -> Plan {
    // The 1 m wide road is narrower than the car: the reference point only.
    let settings = PlannerSettings::default()
        .with_horizon(PLANNER_TEST_N, 0.075)
        .with_deadline(crate::Deadline::Off)
        .with_footprint(crate::Footprint::ReferencePoint);
    let mut planner = TrajectoryPlanner::<KinematicBicycle>::new(
        KinematicBicycle::paper(),
        settings,
        Box::new(FakeRti(fake)),
    )
    .unwrap();
    let road = |x: f64, _y: f64, s: f64| CorridorSample::new(x + s, 0.0, 0.0, 0.5, 0.5);
    let speed = |_x: f64, _y: f64, _k: usize| 10.0;
    let state = State::new(0.0, 0.0, 0.0, 10.0);
    planner.step(&state, &speed, &road, &NoConstraints).unwrap()
}

#[test]
fn real_time_iterations_are_rolled_out_and_checked() {
    // Feasible: applied, and the plan's states are the model's rollout of its controls.
    let plan = plan_with(Fake::Start);
    assert_eq!(
        plan.diagnostics.status,
        PlanStatus::Optimal(SolveStatus::StepTaken)
    );
    let model = KinematicBicycle::paper();
    let mut z = model.model_state(&State::new(0.0, 0.0, 0.0, 10.0));
    for (u, planned) in plan.controls.iter().zip(&plan.states) {
        z = rk4_step(&model, &z, &[u.accel, u.steer], 0.075);
        let s = model.api_state(&z);
        assert!((s.x - planned.x).abs() < 1e-12 && (s.y - planned.y).abs() < 1e-12);
    }
    // A large dynamics residual: refused.
    let plan = plan_with(Fake::Residual);
    match plan.diagnostics.status {
        PlanStatus::Fallback {
            reason: FallbackReason::Infeasible(r),
            ..
        } => assert!((r - 0.05).abs() < 1e-9, "{r}"),
        other => panic!("{other:?}"),
    }
    // Controls that leave the corridor when driven: refused, whatever the QP's states said.
    let plan = plan_with(Fake::SteerOff);
    match plan.diagnostics.status {
        PlanStatus::Fallback {
            reason: FallbackReason::Infeasible(v),
            ..
        } => assert!(v > 0.1, "{v}"), // the rollout's excursion, not the residual

        other => panic!("{other:?}"),
    }
}

/// A backend that always fails: every step falls back.
struct Failing;

impl NlpSolver for Failing {
    fn name(&self) -> &str {
        "failing"
    }
    fn kind(&self) -> SolverKind {
        SolverKind::Converging
    }
    fn set_time_limit(&mut self, _: Option<Duration>) {
        // Fails at once: no time limit to honour.
    }
    fn solve(
        &mut self,
        _nlp: &mut dyn Nlp,
        _warm: Option<&Multipliers>,
    ) -> Result<Solution, SolverError> {
        Err(SolverError::InvalidProblem(ProblemError::NoVariables))
    }
}

/// The braking fallback of the paper car with `limits`, whose solver always fails, at
/// `speed` (m/s) on a straight road whose centre is 4 m to the left (braking steers hard
/// towards it), after `applied` steering (rad) if given. Asserts that it is the braking
/// fallback.
fn braking_fallback(limits: corridor_models::Limits, speed: f64, applied: Option<f64>) -> Plan {
    let car = KinematicBicycle::new(2.67, 2.10, limits).unwrap();
    let settings = PlannerSettings::default()
        .with_horizon(PLANNER_TEST_N, 0.075)
        .with_deadline(crate::Deadline::Off);
    let mut planner =
        TrajectoryPlanner::<KinematicBicycle>::new(car, settings, Box::new(Failing)).unwrap();
    let road = |x: f64, _y: f64, s: f64| CorridorSample::new(x + s, 4.0, 0.0, 6.0, 6.0);
    let desired = move |_x: f64, _y: f64, _k: usize| speed;
    if let Some(steer) = applied {
        planner.set_applied_control(Control::new(0.0, steer));
    }
    let state = State::new(0.0, 0.0, 0.0, speed);
    let plan = planner
        .step(&state, &desired, &road, &NoConstraints)
        .unwrap();
    assert!(matches!(
        plan.diagnostics.status,
        PlanStatus::Fallback {
            kind: FallbackKind::Braking,
            ..
        }
    ));
    plan
}

#[test]
fn a_failing_solve_is_a_fallback_carrying_the_solver_error() {
    let plan = braking_fallback(corridor_models::Limits::PAPER, 10.0, None);
    assert_eq!(
        plan.diagnostics.status,
        PlanStatus::Fallback {
            reason: FallbackReason::SolverError(SolverError::InvalidProblem(
                ProblemError::NoVariables
            )),
            kind: FallbackKind::Braking,
        }
    );
    assert_eq!(
        plan.diagnostics.status.label(),
        "fallback-braking:solver-error"
    );
}

#[test]
fn a_plan_no_step_has_written_is_not_run() {
    let plan = Plan::default();
    assert_eq!(plan.diagnostics.status, PlanStatus::NotRun);
    assert!(!plan.diagnostics.status.is_fallback());
    assert_eq!(plan.diagnostics.status.label(), "not-run");
}

#[test]
fn bad_settings_name_the_field_value_and_range() {
    let settings = PlannerSettings::default().with_horizon(0, 0.075);
    let err = TrajectoryPlanner::<KinematicBicycle>::new(
        KinematicBicycle::paper(),
        settings,
        Box::new(Failing),
    )
    .unwrap_err();
    assert_eq!(
        err,
        crate::SettingsError::new(
            "horizon",
            0.0,
            crate::AllowedRange::Count {
                min: 1,
                max: 10_000
            }
        )
    );
    let settings = PlannerSettings {
        deadline: crate::Deadline::Budget(Duration::ZERO),
        ..PlannerSettings::default()
    };
    let err = TrajectoryPlanner::<KinematicBicycle>::new(
        KinematicBicycle::paper(),
        settings,
        Box::new(Failing),
    )
    .unwrap_err();
    assert_eq!((err.field, err.value), ("deadline", 0.0));
}

#[test]
fn bad_formulation_options_are_named_by_their_path() {
    use crate::{CarefulOptions, Formulation, ReferenceSpeedSettings};
    let careful = |options: CarefulOptions| {
        let settings = PlannerSettings::default().with_formulation(Formulation::Careful(options));
        TrajectoryPlanner::<KinematicBicycle>::new(
            KinematicBicycle::paper(),
            settings,
            Box::new(Failing),
        )
        .map(|_| ())
    };
    let err = careful(CarefulOptions {
        lane_return_time_s: Some(-1.0),
        ..CarefulOptions::default()
    })
    .unwrap_err();
    assert_eq!(
        (err.field, err.value, err.allowed),
        (
            "formulation.lane_return_time_s",
            -1.0,
            crate::AllowedRange::Positive
        )
    );
    let err = careful(CarefulOptions {
        reference_speed: Some(ReferenceSpeedSettings {
            comfort_jerk_mps3: f64::NAN,
            ..ReferenceSpeedSettings::default()
        }),
        ..CarefulOptions::default()
    })
    .unwrap_err();
    assert_eq!(err.field, "formulation.reference_speed.comfort_jerk_mps3");
    assert!(err.to_string().contains("comfort_jerk_mps3"), "{err}");
    let soft =
        CarefulOptions::default().with_corridor(crate::CorridorConstraint::Soft { penalty: 0.0 });
    assert_eq!(
        careful(soft).unwrap_err().field,
        "formulation.corridor.penalty"
    );
    // The paper's formulation has no options to get wrong; the defaults are valid.
    let paper = PlannerSettings::default().with_formulation(Formulation::Paper);
    assert!(paper.validate().is_ok());
    assert!(careful(CarefulOptions::default()).is_ok());
}

#[test]
fn the_braking_fallback_respects_the_steering_rate_limit() {
    let rate = 0.3;
    let limits = corridor_models::Limits {
        steer_rate_max_radps: Some(rate),
        ..corridor_models::Limits::PAPER
    };
    let plan = braking_fallback(limits, 10.0, Some(-0.1));
    let step = rate * 0.075;
    let mut before = -0.1;
    for u in &plan.controls {
        assert!(
            (u.steer - before).abs() <= step + 1e-12,
            "{} after {before}",
            u.steer
        );
        before = u.steer;
    }
    // It does steer towards the centre, as fast as allowed at first.
    assert!((plan.controls[0].steer - (-0.1 + step)).abs() < 1e-12);
    assert_eq!(plan.lateral_accel.len(), PLANNER_TEST_N);
}

#[test]
fn the_braking_fallback_respects_the_lateral_acceleration_limit() {
    let limit = 2.0;
    let limits = corridor_models::Limits {
        lateral_accel_max_mps2: Some(limit),
        ..corridor_models::Limits::PAPER
    };
    // At 15 m/s, braking towards the centre would steer far past 2 m/s².
    let plan = braking_fallback(limits, 15.0, None);
    let peak = plan
        .lateral_accel
        .iter()
        .fold(0.0f64, |m, a| m.max(a.abs()));
    assert!(peak <= limit + 1e-9, "peak lateral acceleration {peak}");
    // The limit binds (the car still steers towards the centre as hard as allowed).
    assert!(peak > limit - 1e-3, "peak lateral acceleration {peak}");
    assert!(plan.controls[0].steer > 0.0);
}

/// A backend whose first solve "succeeds" with `control` held over the horizon (its point
/// the model's rollout of it, so every dynamics row holds) and whose later solves fail.
struct OnceThenFail {
    model: KinematicBicycle,
    control: Control,
    solves: usize,
}

impl NlpSolver for OnceThenFail {
    fn name(&self) -> &str {
        "once-then-fail"
    }
    fn kind(&self) -> SolverKind {
        SolverKind::Converging
    }
    fn set_time_limit(&mut self, _: Option<Duration>) {
        // Returns at once: nothing to cut short.
    }
    fn solve(
        &mut self,
        nlp: &mut dyn Nlp,
        _warm: Option<&Multipliers>,
    ) -> Result<Solution, SolverError> {
        self.solves += 1;
        if self.solves > 1 {
            return Err(SolverError::InvalidProblem(ProblemError::NoVariables));
        }
        let mut x = vec![0.0; nlp.num_variables()];
        nlp.initial_point(&mut x);
        let layout = Layout::new(PLANNER_TEST_N, 4, NU, &[0; PLANNER_TEST_N]);
        let u = [self.control.accel, self.control.steer];
        for k in 0..PLANNER_TEST_N {
            let s = layout.state_index(k);
            let z = [x[s], x[s + 1], x[s + 2], x[s + 3]];
            x[layout.control_range(k)].copy_from_slice(&u);
            let next = rk4_step(&self.model, &z, &u, 0.075);
            x[layout.state_range(k + 1)].copy_from_slice(&next);
        }
        solution_at(nlp, x, SolveStatus::Solved)
    }
}

/// Campaign run 1:95's failure, rebuilt: a plan is applied, then the measured state is
/// 0.29 m from the corridor's left edge heading out at 0.29 rad (the plant's mismatch and
/// the noise), no solve succeeds, and the previous plan's replay (too little steering
/// towards the centre) leaves the corridor further than braking does, though by less than
/// `PREVIOUS_PLAN_TOLERANCE`: the fallback must brake, not replay.
#[test]
fn a_replay_that_leaves_the_corridor_further_than_braking_is_refused() {
    let limits = corridor_models::Limits {
        lateral_accel_max_mps2: Some(4.0),
        steer_rate_max_radps: Some(0.5),
        ..corridor_models::Limits::PAPER
    };
    let car = KinematicBicycle::new(2.67, 2.10, limits).unwrap();
    let held = Control::new(2.5, -0.12);
    let settings = PlannerSettings::default()
        .with_horizon(PLANNER_TEST_N, 0.075)
        .with_deadline(crate::Deadline::Off);
    let solver = OnceThenFail {
        model: car,
        control: held,
        solves: 0,
    };
    let mut planner =
        TrajectoryPlanner::<KinematicBicycle>::new(car, settings, Box::new(solver)).unwrap();
    let speed = |_x: f64, _y: f64, _k: usize| 10.8;
    // 1. A wide road: the held control is a feasible plan, applied.
    let wide = |x: f64, _y: f64, s: f64| CorridorSample::new(x + s, 0.0, 0.0, 10.0, 10.0);
    let first = planner
        .step(
            &State::new(0.0, 0.0, 0.0, 5.3),
            &speed,
            &wide,
            &NoConstraints,
        )
        .unwrap();
    assert_eq!(
        first.diagnostics.status,
        PlanStatus::Optimal(SolveStatus::Solved)
    );
    // 2. The 3.05 m corridor of run 1:95 (1.25 m left, 1.80 m right of the centre line).
    let narrow = |x: f64, _y: f64, s: f64| CorridorSample::new(x + s, 0.0, 0.0, 1.25, 1.80);
    let state = State::new(0.4, 0.96, 0.29, 5.3);
    let z0 = planner.model().model_state(&state);
    let excess = |states: &[State]| states.iter().fold(0.0f64, |m, z| m.max(z.y - 1.25));
    let replay = planner.rollout(&z0, &narrow, Some(&[held; PLANNER_TEST_N]));
    let braking = planner.rollout(&z0, &narrow, None);
    let (replay_excess, braking_excess) = (excess(&replay.states), excess(&braking.states));
    // The situation: both leave, the replay by more, but within the 1 m tolerance.
    assert!(
        replay_excess > braking_excess + REPLAY_CORRIDOR_MARGIN_M
            && replay_excess < PREVIOUS_PLAN_TOLERANCE,
        "replay {replay_excess}, braking {braking_excess}"
    );
    let plan = planner
        .step(&state, &speed, &narrow, &NoConstraints)
        .unwrap();
    match plan.diagnostics.status {
        PlanStatus::Fallback { kind, .. } => assert_eq!(kind, FallbackKind::Braking),
        other => panic!("{other:?}"),
    }
    assert!((plan.diagnostics.corridor_excess_m - braking_excess).abs() < 1e-9);
}

#[test]
fn step_is_step_model_from_the_api_state() {
    let settings = PlannerSettings::default()
        .with_horizon(PLANNER_TEST_N, 0.075)
        .with_deadline(crate::Deadline::Off);
    let make = || {
        TrajectoryPlanner::<KinematicBicycle>::new(
            KinematicBicycle::paper(),
            settings.clone(),
            Box::new(FakeRti(Fake::Start)),
        )
        .unwrap()
    };
    let road = |x: f64, _y: f64, s: f64| CorridorSample::new(x + s, 0.0, 0.0, 0.5, 0.5);
    let speed = |_x: f64, _y: f64, _k: usize| 10.0;
    let state = State::new(0.0, 0.1, 0.0, 10.0);
    let a = make().step(&state, &speed, &road, &NoConstraints).unwrap();
    let mut p = make();
    let b = p
        .step_model(&state.to_array(), &speed, &road, &NoConstraints)
        .unwrap();
    assert_eq!(a.controls, b.controls);
    assert_eq!(a.states, b.states);
    assert_eq!(p.last_problem().initial_model_state, None);
    // A non-finite model state is refused naming the entry.
    let err = p
        .step_model(&[0.0, f64::NAN, 0.0, 1.0], &speed, &road, &NoConstraints)
        .unwrap_err();
    assert!(err.to_string().contains("entry 1"), "{err}");
}

#[test]
fn braking_rollout_survives_a_failing_corridor_and_stays_in_the_limits() {
    let settings = PlannerSettings::default()
        .with_horizon(PLANNER_TEST_N, 0.075)
        .with_deadline(crate::Deadline::Off);
    let planner = TrajectoryPlanner::<KinematicBicycle>::new(
        KinematicBicycle::paper(),
        settings,
        Box::new(FakeRti(Fake::Start)),
    )
    .unwrap();
    let limits = *planner.model().limits();
    let state = State::new(0.0, 4.0, 0.3, 10.0);
    let panics = |_x: f64, _y: f64, _s: f64| -> CorridorSample { panic!("map server down") };
    let nan = |_x: f64, _y: f64, _s: f64| CorridorSample::new(f64::NAN, 0.0, 0.0, 2.5, 2.5);
    let fine = |x: f64, _y: f64, s: f64| CorridorSample::new(x + s, 0.0, 0.0, 2.5, 2.5);
    for (name, corridor) in [
        ("panics", &panics as &dyn DriveableCorridor),
        ("nan", &nan),
        ("fine", &fine),
    ] {
        let z0 = planner.model().model_state(&state);
        let r = planner.rollout(&z0, corridor, None);
        let (states, controls) = (r.states, r.controls);
        assert_eq!(states.len(), PLANNER_TEST_N);
        let mut v_prev = state.v;
        for (z, u) in states.iter().zip(&controls) {
            assert!(
                z.x.is_finite() && z.y.is_finite() && z.psi.is_finite(),
                "{name}"
            );
            assert!(z.v >= 0.0 && z.v <= v_prev + 1e-12, "{name}: {z:?}");
            v_prev = z.v;
            assert!(u.accel >= limits.accel_min_mps2 && u.accel <= 0.0, "{name}");
            assert!(u.steer.abs() <= limits.steer_max_rad, "{name}: {u:?}");
        }
        assert_eq!(controls[0].accel, limits.accel_min_mps2, "{name}");
        if name == "fine" {
            // 4 m left of the centre line heading away from it: steers right, at the
            // bearing of the centre line 10 m (1 s) ahead.
            let expected = (-4.0f64).atan2(10.0) - 0.3;
            assert!((controls[0].steer - expected).abs() < 1e-12, "{controls:?}");
            assert!(controls.iter().all(|u| u.steer <= 0.0), "{controls:?}");
        } else {
            assert!(controls.iter().all(|u| u.steer == 0.0), "{name}");
        }
    }
}
