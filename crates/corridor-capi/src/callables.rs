//! The paper's three callables as C function pointers.

use crate::expr::CorridorConstraints;
use crate::types::{CorridorSample, CorridorState};
use corridor_api::{Constraint, ConstraintGenerator, DesiredSpeed, DriveableCorridor, State};
use std::ffi::{c_int, c_void};

/// `desired_speed(x, y, k)`: writes the desired speed (m/s) at position `(x, y)` (m) for
/// horizon step `k` into `*speed`; returns 0, or non-zero on an error of its own.
pub type CorridorDesiredSpeedFn = Option<
    unsafe extern "C" fn(
        user_data: *mut c_void,
        x: f64,
        y: f64,
        k: usize,
        speed: *mut f64,
    ) -> c_int,
>;

/// `driveable_corridor(x, y, s)`: writes the corridor `s` m ahead along the road of the
/// vehicle at `(x, y)` (m) into `*sample`; returns 0, or non-zero on an error of its own.
pub type CorridorCorridorFn = Option<
    unsafe extern "C" fn(
        user_data: *mut c_void,
        x: f64,
        y: f64,
        s: f64,
        sample: *mut CorridorSample,
    ) -> c_int,
>;

/// `constraint_generator(z, k)`: adds the constraints `g(z) <= 0` of horizon step `k`, at the
/// guessed state `*z`, to `out` with the `corridor_constraints_*` functions (the list is only
/// valid during the call); returns 0, or non-zero on an error of its own.
pub type CorridorConstraintFn = Option<
    unsafe extern "C" fn(
        user_data: *mut c_void,
        z: *const CorridorState,
        k: usize,
        out: *mut CorridorConstraints,
    ) -> c_int,
>;

/// The callables of higher-level software and the pointer each is called with.
#[repr(C)]
#[derive(Clone, Copy, Debug)]
pub struct CorridorCallables {
    /// Passed unchanged as the first argument of every callable.
    pub user_data: *mut c_void,
    /// Required.
    pub desired_speed: CorridorDesiredSpeedFn,
    /// Required.
    pub driveable_corridor: CorridorCorridorFn,
    /// NULL: no constraints beyond the corridor.
    pub constraint_generator: CorridorConstraintFn,
}

/// Ends a callable's call with an error the planner reports as the callable's failure at
/// step `k` (it turns the unwinding payload into `PlanError::CallablePanicked`). It does not
/// run the panic hook: nothing is printed.
fn fail(callable: &str, code: c_int) -> ! {
    std::panic::resume_unwind(Box::new(format!(
        "the C callable `{callable}` returned {code}"
    )))
}

/// The C callables behind the planner's traits.
pub(crate) struct CCallables {
    pub(crate) raw: CorridorCallables,
    pub(crate) desired_speed: unsafe extern "C" fn(*mut c_void, f64, f64, usize, *mut f64) -> c_int,
    pub(crate) corridor:
        unsafe extern "C" fn(*mut c_void, f64, f64, f64, *mut CorridorSample) -> c_int,
}

impl DesiredSpeed for CCallables {
    fn desired_speed(&self, x: f64, y: f64, k: usize) -> f64 {
        let mut speed = f64::NAN;
        // SAFETY: the caller of `corridor_planner_step` promised valid function pointers that
        // accept its `user_data`; `speed` is a live, aligned, initialised local that only this
        // call writes.
        let code = unsafe { (self.desired_speed)(self.raw.user_data, x, y, k, &mut speed) };
        if code != 0 {
            fail("desired_speed", code);
        }
        speed
    }
}

impl DriveableCorridor for CCallables {
    fn driveable_corridor(&self, x: f64, y: f64, s: f64) -> corridor_api::CorridorSample {
        // NaN until written: a callable that returns 0 without writing is refused by the
        // planner's check of the sample, not read as zeros.
        let mut sample = CorridorSample {
            center_x: f64::NAN,
            center_y: f64::NAN,
            heading: f64::NAN,
            left: f64::NAN,
            right: f64::NAN,
        };
        // SAFETY: as for `desired_speed`; `sample` is a live, aligned, initialised local.
        let code = unsafe { (self.corridor)(self.raw.user_data, x, y, s, &mut sample) };
        if code != 0 {
            fail("driveable_corridor", code);
        }
        sample.into()
    }
}

impl ConstraintGenerator for CCallables {
    fn constraint_generator(&self, z: &State, k: usize) -> Vec<Constraint> {
        let Some(generate) = self.raw.constraint_generator else {
            return Vec::new();
        };
        let state = CorridorState::from(*z);
        let mut out = CorridorConstraints::default();
        // SAFETY: as for `desired_speed`; `state` and `out` are live, aligned, initialised
        // locals, `state` only read and `out` only reached through the pointer during the call.
        let code = unsafe { generate(self.raw.user_data, &state, k, &mut out) };
        if code != 0 {
            fail("constraint_generator", code);
        }
        out.list
    }
}
