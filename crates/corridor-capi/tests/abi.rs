//! What a careless C caller gets: a status and a message naming what was wrong, never a crash
//! and never a panic across the boundary.
#![cfg(feature = "ipopt")]

use corridor_capi::*;
use std::ffi::{c_int, c_void, CStr, CString};
use std::ptr::{null, null_mut};

fn last_error() -> String {
    // SAFETY: the library returns a valid NUL-terminated string that lives until this
    // thread's next call; it is copied at once.
    unsafe { CStr::from_ptr(corridor_last_error()) }
        .to_string_lossy()
        .into_owned()
}

fn no_deadline() -> CorridorOptions {
    CorridorOptions {
        deadline: CorridorDeadline::Off as u32,
        ..corridor_options_default()
    }
}

fn new_planner(
    options: &CorridorOptions,
) -> Result<*mut CorridorPlanner, (CorridorStatus, String)> {
    let mut p = null_mut();
    // SAFETY: `options` and `p` are valid locals; the strings in `options` are NULL or
    // CStrings that outlive the call.
    match unsafe { corridor_planner_new(options, &mut p) } {
        CorridorStatus::Ok => Ok(p),
        s => Err((s, last_error())),
    }
}

unsafe extern "C" fn speed(_: *mut c_void, _: f64, _: f64, _: usize, v: *mut f64) -> c_int {
    // SAFETY: the library passes a valid pointer to write.
    unsafe { v.write(10.0) };
    0
}

unsafe extern "C" fn straight(
    _: *mut c_void,
    x: f64,
    _: f64,
    s: f64,
    c: *mut CorridorSample,
) -> c_int {
    let sample = CorridorSample {
        center_x: x + s,
        center_y: 0.0,
        heading: 0.0,
        left: 2.5,
        right: 2.5,
    };
    // SAFETY: the library passes a valid pointer to write.
    unsafe { c.write(sample) };
    0
}

/// Fails at step `*user_data` (a `usize`).
unsafe extern "C" fn failing_speed(u: *mut c_void, _: f64, _: f64, k: usize, v: *mut f64) -> c_int {
    // SAFETY: the tests pass a pointer to a live `usize`, and a valid `v`.
    let at = unsafe { *(u as *const usize) };
    if k == at {
        return 7;
    }
    // SAFETY: as above.
    unsafe { v.write(10.0) };
    0
}

/// Returns 0 without writing the sample.
unsafe extern "C" fn silent(
    _: *mut c_void,
    _: f64,
    _: f64,
    _: f64,
    _: *mut CorridorSample,
) -> c_int {
    0
}

/// A parked car 30 m ahead, as an expression `1.5² - (x - 30)² - (y + 1.5)² <= 0` built
/// through the expression functions, plus a half-plane.
unsafe extern "C" fn parked_car(
    _: *mut c_void,
    _: *const CorridorState,
    _: usize,
    out: *mut CorridorConstraints,
) -> c_int {
    // SAFETY: (whole body) `out` is the list the library lent for this call; every
    // expression is passed on exactly once.
    unsafe {
        let dx = corridor_expr_binary(
            CorridorBinaryOp::Sub as u32,
            corridor_expr_variable(CorridorVariable::X as u32),
            corridor_expr_constant(30.0),
        );
        let dy = corridor_expr_binary(
            CorridorBinaryOp::Add as u32,
            corridor_expr_variable(CorridorVariable::Y as u32),
            corridor_expr_constant(1.5),
        );
        let dist2 = corridor_expr_binary(
            CorridorBinaryOp::Add as u32,
            corridor_expr_powi(dx, 2),
            corridor_expr_powi(dy, 2),
        );
        let g = corridor_expr_binary(
            CorridorBinaryOp::Sub as u32,
            corridor_expr_constant(2.25),
            dist2,
        );
        if corridor_constraints_custom(out, g) != CorridorStatus::Ok {
            return 1;
        }
        corridor_constraints_half_plane(out, 0.0, 1.0, 2.5) as c_int
    }
}

fn callables(
    desired_speed: CorridorDesiredSpeedFn,
    corridor: CorridorCorridorFn,
    constraints: CorridorConstraintFn,
    user_data: *mut c_void,
) -> CorridorCallables {
    CorridorCallables {
        user_data,
        desired_speed,
        driveable_corridor: corridor,
        constraint_generator: constraints,
    }
}

fn step(
    p: *mut CorridorPlanner,
    c: &CorridorCallables,
    buffers: Option<&CorridorPlanBuffers>,
) -> Result<CorridorPlanInfo, (CorridorStatus, String)> {
    let state = CorridorState {
        v: 10.0,
        ..CorridorState::default()
    };
    let mut info = CorridorPlanInfo::default();
    let b = buffers.map_or(null(), |b| b as *const _);
    // SAFETY: `p` is a live planner; the other pointers are valid locals.
    match unsafe { corridor_planner_step(p, &state, c, b, &mut info) } {
        CorridorStatus::Ok => Ok(info),
        s => Err((s, last_error())),
    }
}

#[test]
fn bad_options_name_the_option_and_its_value() {
    let name = |s: &str| CString::new(s).unwrap();
    let (nope, slow, wrong) = (name("nonesuch"), name("slowest"), name("/no/such/car.toml"));
    for (options, status, needle) in [
        (
            CorridorOptions {
                backend: nope.as_ptr(),
                ..no_deadline()
            },
            CorridorStatus::InvalidArgument,
            "nonesuch",
        ),
        (
            CorridorOptions {
                formulation: slow.as_ptr(),
                ..no_deadline()
            },
            CorridorStatus::InvalidArgument,
            "slowest",
        ),
        (
            CorridorOptions {
                vehicle: wrong.as_ptr(),
                ..no_deadline()
            },
            CorridorStatus::InvalidArgument,
            "/no/such/car.toml",
        ),
        (
            CorridorOptions {
                comfort_weight: -1.0,
                ..no_deadline()
            },
            CorridorStatus::InvalidArgument,
            "comfort_weight",
        ),
        (
            CorridorOptions {
                deadline: 9,
                ..no_deadline()
            },
            CorridorStatus::InvalidArgument,
            "deadline code 9",
        ),
        (
            CorridorOptions {
                deadline: CorridorDeadline::Budget as u32,
                deadline_budget_s: 0.0,
                ..no_deadline()
            },
            CorridorStatus::InvalidArgument,
            "deadline_budget_s",
        ),
    ] {
        let err = new_planner(&options).unwrap_err();
        assert_eq!(err.0, status, "{err:?}");
        assert!(err.1.contains(needle), "{err:?}");
    }
    // SAFETY: NULL `out` is refused before anything is written.
    let status = unsafe { corridor_planner_new(null(), null_mut()) };
    assert_eq!(status, CorridorStatus::NullArgument);
    assert!(last_error().contains("out"));
    // NULL options are the defaults.
    let mut p = null_mut();
    // SAFETY: `p` is a valid local.
    let status = unsafe { corridor_planner_new(null(), &mut p) };
    assert_eq!(status, CorridorStatus::Ok);
    // SAFETY: `p` is live; NULL handles are harmless.
    unsafe {
        assert_eq!(corridor_planner_horizon(p), 30);
        assert_eq!(corridor_planner_dt(p), 0.075);
        corridor_planner_free(p);
        corridor_planner_free(null_mut());
        assert_eq!(corridor_planner_horizon(null()), 0);
        assert!(corridor_planner_dt(null()).is_nan());
    }
}

#[test]
fn a_failing_or_silent_callable_is_reported_with_its_name_and_step() {
    let p = new_planner(&no_deadline()).unwrap();
    let mut at: usize = 4;
    let c = callables(
        Some(failing_speed),
        Some(straight),
        None,
        (&mut at as *mut usize).cast(),
    );
    let (status, message) = step(p, &c, None).unwrap_err();
    assert_eq!(status, CorridorStatus::InvalidInput);
    assert!(
        message.contains("desired_speed")
            && message.contains("returned 7")
            && message.contains('4'),
        "{message}"
    );
    let c = callables(Some(speed), Some(silent), None, null_mut());
    let (status, message) = step(p, &c, None).unwrap_err();
    assert_eq!(status, CorridorStatus::InvalidInput, "{message}");
    let c = callables(None, Some(straight), None, null_mut());
    let (status, message) = step(p, &c, None).unwrap_err();
    assert_eq!(status, CorridorStatus::NullArgument);
    assert!(message.contains("desired_speed"), "{message}");
    // SAFETY: `p` is live and not used after.
    unsafe { corridor_planner_free(p) };
}

#[test]
fn a_plan_goes_into_the_callers_buffers_and_short_ones_are_refused() {
    let p = new_planner(&no_deadline()).unwrap();
    let c = callables(Some(speed), Some(straight), Some(parked_car), null_mut());
    let mut states = vec![CorridorState::default(); 31];
    let mut controls = vec![CorridorControl::default(); 30];
    let buffers = CorridorPlanBuffers {
        states: states.as_mut_ptr(),
        states_len: states.len(),
        controls: controls.as_mut_ptr(),
        controls_len: controls.len(),
    };
    let info = step(p, &c, Some(&buffers)).expect("a plan");
    assert!(!info.fallback);
    assert_eq!(controls[0], info.control);
    // The measured state first, then z_1..z_N: the last one planned, ahead of the start.
    assert_eq!(states[0].v, 10.0);
    assert_eq!((states[0].x, states[0].y), (0.0, 0.0));
    assert!(states[30].x > 15.0, "{:?}", states[30]);
    // The parked car is avoided on every planned state (the constraint built in C terms).
    assert!(states
        .iter()
        .all(|s| (s.x - 30.0).powi(2) + (s.y + 1.5).powi(2) >= 2.25 - 1e-4));
    // SAFETY: `p` is live; the label is copied at once.
    let label = unsafe { CStr::from_ptr(corridor_planner_status_label(p)) };
    assert_eq!(label.to_str().unwrap(), "solved");
    let short = CorridorPlanBuffers {
        states_len: 30,
        ..buffers
    };
    let (status, message) = step(p, &c, Some(&short)).unwrap_err();
    assert_eq!(status, CorridorStatus::BufferTooSmall);
    assert!(message.contains("31"), "{message}");
    // SAFETY: `p` is live and not used after.
    unsafe { corridor_planner_free(p) };
}

#[test]
fn bad_expressions_are_refused_and_never_leak_or_double_free() {
    // SAFETY: (whole test) every expression is consumed or freed exactly once.
    unsafe {
        assert!(corridor_expr_constant(f64::NAN).is_null());
        assert!(last_error().contains("finite"));
        assert!(corridor_expr_variable(4).is_null());
        assert!(last_error().contains("variable code 4"));
        // An unknown operator still consumes its operand (no leak; the handle is gone).
        assert!(corridor_expr_unary(99, corridor_expr_constant(1.0)).is_null());
        assert!(last_error().contains("unary operator code 99"));
        assert!(corridor_expr_binary(0, null_mut(), corridor_expr_constant(1.0)).is_null());
        assert!(last_error().contains("`a` is NULL"));
        let x = corridor_expr_variable(0);
        assert!(corridor_expr_binary(0, x, x).is_null());
        assert!(last_error().contains("same expression"));
        // Deeper than the API allows: refused with the limit named, nothing overflows.
        let mut e = corridor_expr_variable(0);
        let mut depth = 1;
        while !e.is_null() {
            e = corridor_expr_unary(CorridorUnaryOp::Sin as u32, e);
            depth += 1;
        }
        assert_eq!(depth, corridor_api::MAX_EXPR_DEPTH + 1);
        assert!(last_error().contains("levels deep"), "{}", last_error());
        corridor_expr_free(null_mut());
        assert_eq!(
            corridor_constraints_half_plane(null_mut(), 1.0, 0.0, 1.0),
            CorridorStatus::NullArgument
        );
        assert_eq!(
            corridor_constraints_custom(null_mut(), corridor_expr_constant(1.0)),
            CorridorStatus::NullArgument
        );
    }
}
