//! Bad input at every boundary of `TrajectoryPlanner::step`, with the Ipopt and SQP backends:
//! each case is a typed error naming the horizon step `k` and the value (or, for a desired
//! speed above the vehicle's limit, a plan with the clamp reported), never a panic or a NaN
//! control, and the next step with good input is solved.

use corridor::api::{ApiError, Constraint, CorridorSample, Expr, ExprError, NoConstraints, State};
use corridor::backends::Backend;
use corridor::models::{KinematicBicycle, VehicleModel};
use corridor::planner::{
    CarefulOptions, Footprint, Formulation, Plan, PlanError, PlanStatus, PlannerSettings,
    TrajectoryPlanner,
};
use std::cell::Cell;

const BACKENDS: [Backend; 2] = [Backend::Ipopt, Backend::Sqp];
const N: usize = 30;

/// A planner on the paper car that keeps its reference point in the corridor, so that it
/// samples the corridor once per horizon step and a callable's `k`-th call is step `k`.
fn planner(backend: Backend) -> TrajectoryPlanner {
    planner_with(backend, Footprint::ReferencePoint)
}

fn planner_with(backend: Backend, footprint: Footprint) -> TrajectoryPlanner {
    TrajectoryPlanner::new(
        KinematicBicycle::paper(),
        PlannerSettings::default()
            .with_deadline(corridor::planner::Deadline::Off)
            .with_footprint(footprint),
        backend.build().expect("backend"),
    )
    .expect("valid settings")
}

/// A straight road along `x`, 2.5 m either side.
fn road(x: f64, _y: f64, s: f64) -> CorridorSample {
    CorridorSample::new(x + s, 0.0, 0.0, 2.5, 2.5)
}

fn speed(_x: f64, _y: f64, _k: usize) -> f64 {
    10.0
}

fn state(i: usize) -> State {
    State::new(0.75 * i as f64, 0.3, 0.0, 10.0)
}

fn assert_usable(plan: &Plan, what: &str) {
    assert!(
        matches!(plan.diagnostics.status, PlanStatus::Optimal(_)),
        "{what}: {:?}",
        plan.diagnostics.status
    );
    assert!(plan.control.accel.is_finite() && plan.control.steer.is_finite());
    assert!(plan
        .states
        .iter()
        .all(|s| s.to_array().iter().all(|v| v.is_finite())));
}

/// A good step, then `bad` (which must fail with an error `check` accepts), then a good step.
fn around(
    backend: Backend,
    what: &str,
    bad: impl FnOnce(&mut TrajectoryPlanner) -> Result<Plan, PlanError>,
    check: impl FnOnce(&PlanError) -> bool,
) {
    let mut p = planner(backend);
    let first = p.step(&state(0), &speed, &road, &NoConstraints).unwrap();
    assert_usable(&first, what);
    let err = bad(&mut p).expect_err(what);
    assert!(check(&err), "{backend} {what}: {err:?}");
    let next = p.step(&state(2), &speed, &road, &NoConstraints).unwrap();
    assert_usable(&next, &format!("{backend} {what}: the step after"));
}

#[test]
fn non_finite_states_are_refused_by_field() {
    for b in BACKENDS {
        for (field, s) in [
            ("x", State::new(f64::NAN, 0.0, 0.0, 10.0)),
            ("y", State::new(0.0, f64::INFINITY, 0.0, 10.0)),
            ("psi", State::new(0.0, 0.0, f64::NEG_INFINITY, 10.0)),
            ("v", State::new(0.0, 0.0, 0.0, f64::NAN)),
        ] {
            around(
                b,
                field,
                |p| p.step(&s, &speed, &road, &NoConstraints),
                |e| {
                    matches!(e, PlanError::InvalidInput(ApiError::NonFiniteState { field: f, .. }) if *f == field)
                        && e.to_string().contains(field)
                },
            );
        }
    }
}

/// The corridor's `call`-th answer of a warm step (its horizon step `k = call`) is `bad`.
fn corridor_bad_at(
    k: usize,
    bad: fn(CorridorSample) -> CorridorSample,
) -> impl Fn(f64, f64, f64) -> CorridorSample {
    let calls = Cell::new(0usize);
    move |x, y, s| {
        calls.set(calls.get() + 1);
        let c = road(x, y, s);
        if calls.get() == k {
            bad(c)
        } else {
            c
        }
    }
}

#[test]
fn bad_corridor_samples_name_the_step_and_value() {
    for b in BACKENDS {
        around(
            b,
            "NaN centre",
            |p| {
                let bad = corridor_bad_at(7, |c| CorridorSample {
                    center_y: f64::NAN,
                    ..c
                });
                p.step(&state(1), &speed, &bad, &NoConstraints)
            },
            |e| {
                matches!(e, PlanError::InvalidInput(ApiError::NonFiniteCorridor { k: 7, field: "center_y", value }) if value.is_nan())
                    && e.to_string().contains("step 7")
            },
        );
        around(
            b,
            "infinite heading",
            |p| {
                let bad = corridor_bad_at(3, |c| CorridorSample {
                    heading: f64::INFINITY,
                    ..c
                });
                p.step(&state(1), &speed, &bad, &NoConstraints)
            },
            |e| {
                matches!(
                    e,
                    PlanError::InvalidInput(ApiError::NonFiniteCorridor {
                        k: 3,
                        field: "heading",
                        ..
                    })
                )
            },
        );
        around(
            b,
            "negative width",
            |p| {
                let bad = corridor_bad_at(5, |c| CorridorSample { left: -0.5, ..c });
                p.step(&state(1), &speed, &bad, &NoConstraints)
            },
            |e| {
                matches!(e, PlanError::InvalidInput(ApiError::NegativeCorridorWidth { k: 5, side: "left", value }) if *value == -0.5)
                    && e.to_string().contains("-0.5")
            },
        );
        around(
            b,
            "zero width",
            |p| {
                let bad = corridor_bad_at(N, |c| CorridorSample {
                    left: 0.0,
                    right: 0.0,
                    ..c
                });
                p.step(&state(1), &speed, &bad, &NoConstraints)
            },
            |e| {
                matches!(
                    e,
                    PlanError::InvalidInput(ApiError::EmptyCorridor { k: N, .. })
                )
            },
        );
    }
}

#[test]
fn a_bad_sample_at_a_body_station_names_its_step() {
    // With the body outline a step samples the corridor three times: at its own arc length,
    // then at the front and the rear bumper's stations. Call 3 (k - 1) + 2 is step k's front.
    for b in BACKENDS {
        let mut p = planner_with(b, Footprint::Body);
        p.step(&state(0), &speed, &road, &NoConstraints).unwrap();
        let bad = corridor_bad_at(3 * 4 + 2, |c| CorridorSample {
            right: f64::NAN,
            ..c
        });
        let err = p
            .step(&state(1), &speed, &bad, &NoConstraints)
            .expect_err("a NaN right width");
        assert!(
            matches!(
                err,
                PlanError::InvalidInput(ApiError::NonFiniteCorridor {
                    k: 5,
                    field: "right",
                    ..
                })
            ),
            "{b}: {err:?}"
        );
        let next = p.step(&state(2), &speed, &road, &NoConstraints).unwrap();
        assert_usable(&next, &format!("{b} body station: the step after"));
    }
}

#[test]
fn bad_desired_speeds_name_the_step_and_value() {
    for b in BACKENDS {
        for (what, k, v) in [("NaN", 4, f64::NAN), ("infinite", 1, f64::INFINITY)] {
            around(
                b,
                what,
                |p| {
                    let bad = move |_: f64, _: f64, j: usize| if j == k { v } else { 10.0 };
                    p.step(&state(1), &bad, &road, &NoConstraints)
                },
                |e| {
                    matches!(e, PlanError::InvalidInput(ApiError::NonFiniteDesiredSpeed { k: kk, .. }) if *kk == k)
                        && e.to_string().contains(&format!("step {k}"))
                },
            );
        }
        around(
            b,
            "negative",
            |p| {
                let bad = |_: f64, _: f64, j: usize| if j == 6 { -1.5 } else { 10.0 };
                p.step(&state(1), &bad, &road, &NoConstraints)
            },
            |e| {
                matches!(e, PlanError::InvalidInput(ApiError::DesiredSpeedOutOfRange { k: 6, value, .. }) if *value == -1.5)
                    && e.to_string().contains("-1.5")
            },
        );
    }
}

#[test]
fn a_desired_speed_above_the_vehicle_limit_is_clamped_and_reported() {
    let limit = KinematicBicycle::paper().limits().speed_max_mps;
    for b in BACKENDS {
        let mut p = planner(b);
        // Above the limit from step 11 on: planned as the limit, reported.
        let fast = |_: f64, _: f64, k: usize| if k > 10 { 80.0 } else { 10.0 };
        let plan = p.step(&state(0), &fast, &road, &NoConstraints).unwrap();
        assert_usable(&plan, b.name());
        let c = plan
            .diagnostics
            .desired_speed_clamped
            .expect("clamp reported");
        assert_eq!(
            (c.k, c.requested, c.used, c.steps),
            (11, 80.0, limit, N - 10)
        );
        // The default formulation tracks the longitudinal stage's reference, which starts
        // from the measured speed and stays within the clamped desired speed.
        let steps = &p.last_problem().steps;
        assert!(steps.iter().all(|s| s.desired_speed <= limit), "{steps:?}");
        // Without the stage the problem holds the clamped desired speed itself.
        let mut raw: TrajectoryPlanner = TrajectoryPlanner::new(
            KinematicBicycle::paper(),
            PlannerSettings::default().with_formulation(Formulation::Careful(CarefulOptions {
                reference_speed: None,
                ..CarefulOptions::default()
            })),
            b.build().expect("backend"),
        )
        .expect("valid settings");
        raw.step(&state(0), &fast, &road, &NoConstraints).unwrap();
        assert_eq!(raw.last_problem().steps[10].desired_speed, limit);
        assert_eq!(raw.last_problem().steps[9].desired_speed, 10.0);
        // Within the limits: nothing reported.
        let plan = p.step(&state(1), &speed, &road, &NoConstraints).unwrap();
        assert_usable(&plan, b.name());
        assert_eq!(plan.diagnostics.desired_speed_clamped, None);
    }
}

#[test]
fn bad_constraints_name_step_index_and_value() {
    for b in BACKENDS {
        around(
            b,
            "NaN constant",
            |p| {
                let gen = |_: &State, k: usize| {
                    let mut c = vec![Constraint::half_plane(0.0, 1.0, 5.0)];
                    if k == 9 {
                        c.push(Constraint::custom(Expr::x() - f64::NAN));
                    }
                    c
                };
                p.step(&state(1), &speed, &road, &gen)
            },
            |e| {
                matches!(e, PlanError::InvalidInput(ApiError::Constraint { k: 9, index: 1, source: ExprError::NonFiniteConstant { value } }) if value.is_nan())
                    && e.to_string().contains("step 9")
            },
        );
        around(
            b,
            "infinite constant",
            |p| {
                let gen = |_: &State, k: usize| {
                    if k == 2 {
                        vec![Constraint::stop_line(f64::INFINITY, 0.0, 0.0)]
                    } else {
                        Vec::new()
                    }
                };
                p.step(&state(1), &speed, &road, &gen)
            },
            |e| {
                matches!(
                    e,
                    PlanError::InvalidInput(ApiError::Constraint {
                        k: 2,
                        index: 0,
                        source: ExprError::NonFiniteConstant { .. }
                    })
                )
            },
        );
        around(
            b,
            "NaN at the guess",
            |p| {
                // ln(x - 1000) - 1 <= 0: finite constants, NaN where the car is (x < 1000 m).
                let gen = |_: &State, k: usize| {
                    if k == 3 {
                        vec![Constraint::custom((Expr::x() - 1000.0).ln() - 1.0)]
                    } else {
                        Vec::new()
                    }
                };
                p.step(&state(1), &speed, &road, &gen)
            },
            |e| {
                matches!(e, PlanError::InvalidInput(ApiError::Constraint { k: 3, index: 0, source: ExprError::NonFiniteValue { value, .. } }) if value.is_nan())
                    && e.to_string().contains("NaN")
            },
        );
    }
}

#[test]
fn panicking_callables_are_errors_naming_the_callable_and_step() {
    for b in BACKENDS {
        around(
            b,
            "desired_speed",
            |p| {
                let bad = |_: f64, _: f64, k: usize| {
                    assert!(k != 5, "no speed for step {k}");
                    10.0
                };
                p.step(&state(1), &bad, &road, &NoConstraints)
            },
            |e| matches!(e, PlanError::CallablePanicked { callable: "desired_speed", k: 5, message } if message.contains("no speed for step 5")),
        );
        around(
            b,
            "driveable_corridor",
            |p| {
                let calls = Cell::new(0usize);
                let bad = move |x: f64, y: f64, s: f64| {
                    calls.set(calls.get() + 1);
                    if calls.get() == 12 {
                        panic!("map lookup failed");
                    }
                    road(x, y, s)
                };
                p.step(&state(1), &speed, &bad, &NoConstraints)
            },
            |e| matches!(e, PlanError::CallablePanicked { callable: "driveable_corridor", k: 12, message } if message == "map lookup failed"),
        );
        around(
            b,
            "constraint_generator",
            |p| {
                let bad = |_: &State, k: usize| -> Vec<Constraint> {
                    if k == N {
                        panic!("{}", String::from("tracker crashed"));
                    }
                    Vec::new()
                };
                p.step(&state(1), &speed, &road, &bad)
            },
            |e| matches!(e, PlanError::CallablePanicked { callable: "constraint_generator", k: N, message } if message == "tracker crashed"),
        );
    }
}

/// Finite but unusable states (faster than the vehicle may go, rolling backwards, far off the
/// road, turned by a huge angle): the solve cannot succeed, the step returns a flagged
/// fallback plan that is finite, and the planner solves the next good step.
#[test]
fn extreme_finite_states_give_flagged_finite_plans() {
    for b in BACKENDS {
        for (what, s) in [
            ("above the speed limit", State::new(0.0, 0.0, 0.0, 60.0)),
            ("rolling backwards", State::new(0.0, 0.0, 0.0, -3.0)),
            ("far off the road", State::new(0.0, 1e12, 0.0, 10.0)),
            ("huge heading", State::new(0.0, 0.0, 1e10, 10.0)),
        ] {
            let mut p = planner(b);
            let plan = p.step(&s, &speed, &road, &NoConstraints).unwrap();
            assert!(
                plan.diagnostics.status.is_fallback(),
                "{b} {what}: {:?}",
                plan.diagnostics.status
            );
            assert!(plan.control.accel.is_finite() && plan.control.steer.is_finite());
            assert!(
                plan.states
                    .iter()
                    .all(|s| s.to_array().iter().all(|v| v.is_finite())),
                "{b} {what}"
            );
            let next = p.step(&state(0), &speed, &road, &NoConstraints).unwrap();
            assert_usable(&next, &format!("{b} {what}: the step after"));
        }
    }
}

/// An expression nested far past the limit (built by higher-level software with a loop) is
/// refused naming the step and index, and freed without overflowing the stack.
#[test]
fn a_constraint_nested_far_too_deep_is_refused_not_a_stack_overflow() {
    for b in BACKENDS {
        around(
            b,
            "deep expression",
            |p| {
                let gen = |_: &State, k: usize| {
                    if k != 4 {
                        return Vec::new();
                    }
                    let mut g = Expr::x();
                    for _ in 0..200_000 {
                        g = g.sin();
                    }
                    vec![Constraint::half_plane(0.0, 1.0, 5.0), Constraint::custom(g)]
                };
                p.step(&state(1), &speed, &road, &gen)
            },
            |e| {
                matches!(
                    e,
                    PlanError::InvalidInput(ApiError::Constraint {
                        k: 4,
                        index: 1,
                        source: ExprError::TooDeep { .. }
                    })
                )
            },
        );
    }
}
