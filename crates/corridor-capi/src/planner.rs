//! The planner handle: creation from names, one step into caller buffers, and a simulation
//! of the vehicle it plans for.

use crate::callables::{CCallables, CorridorCallables};
use crate::error::{guard, guard_value, CorridorStatus, Failure};
use crate::types::{CorridorControl, CorridorPlanBuffers, CorridorPlanInfo, CorridorState};
use corridor_backends::Backend;
use corridor_models::VehicleModel;
use corridor_models::{DynamicBicycle, KinematicBicycle, ModelKind, Plant, VehicleConfig};
use corridor_planner::{
    Deadline, Formulation, Plan, PlanError, PlannerSettings, TrajectoryPlanner,
};
use std::ffi::{c_char, CStr, CString};
use std::time::Duration;

/// RK4 substeps per control period of [`corridor_planner_simulate`] (as `corridor run`).
const PLANT_SUBSTEPS: usize = 10;

/// A planner for one vehicle (opaque): from [`corridor_planner_new`], freed by
/// [`corridor_planner_free`].
pub struct CorridorPlanner {
    planner: AnyPlanner,
    plan: Plan,
    status_label: CString,
}

/// The planner of either vehicle model.
enum AnyPlanner {
    Kinematic(
        Box<TrajectoryPlanner<KinematicBicycle, 6>>,
        Plant<KinematicBicycle>,
    ),
    Dynamic(Box<TrajectoryPlanner<DynamicBicycle, 8>>),
}

/// A C string argument as UTF-8; `None` for NULL.
///
/// # Safety
/// `s` is NULL or a NUL-terminated string valid for reads during the call.
unsafe fn text<'a>(s: *const c_char, name: &str) -> Result<Option<&'a str>, Failure> {
    if s.is_null() {
        return Ok(None);
    }
    // SAFETY: non-NULL and, by the caller's contract, NUL-terminated and readable for the
    // call; only read.
    let c = unsafe { CStr::from_ptr(s) };
    c.to_str()
        .map(Some)
        .map_err(|_| Failure::invalid(format!("`{name}` is not UTF-8")))
}

fn vehicle_config(name: Option<&str>) -> Result<VehicleConfig, Failure> {
    let name = name.unwrap_or("paper-car");
    if let Some(preset) = VehicleConfig::preset(name) {
        return Ok(preset);
    }
    VehicleConfig::from_file(name).map_err(|e| {
        Failure::invalid(format!(
            "vehicle `{name}` is neither a preset ({}) nor a readable vehicle file: {e}",
            VehicleConfig::preset_names().join(", ")
        ))
    })
}

fn build(
    vehicle: &VehicleConfig,
    settings: PlannerSettings,
    backend: Backend,
) -> Result<AnyPlanner, Failure> {
    let solver = backend
        .build()
        .map_err(|e| Failure::invalid(format!("backend `{backend}`: {e}")))?;
    let config = |e: corridor_models::ConfigError| Failure::invalid(format!("vehicle: {e}"));
    let settings_error = |e: corridor_planner::SettingsError| Failure::invalid(e.to_string());
    Ok(match vehicle.model {
        ModelKind::KinematicBicycle => {
            let car = KinematicBicycle::from_config(vehicle).map_err(config)?;
            let planner = TrajectoryPlanner::new(car, settings, solver).map_err(settings_error)?;
            let plant = Plant::new(car, PLANT_SUBSTEPS).map_err(config)?;
            AnyPlanner::Kinematic(Box::new(planner), plant)
        }
        ModelKind::DynamicBicycle => {
            let car = DynamicBicycle::from_config(vehicle).map_err(config)?;
            let planner = TrajectoryPlanner::new(car, settings, solver).map_err(settings_error)?;
            AnyPlanner::Dynamic(Box::new(planner))
        }
        other => {
            return Err(Failure::invalid(format!(
                "vehicle model `{}` is not supported by this library",
                other.key()
            )))
        }
    })
}

/// How long one planner step may take (codes for [`CorridorOptions::deadline`]).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CorridorDeadline {
    /// The control period (0.075 s), as a planner in a vehicle has.
    ControlPeriod = 0,
    /// [`CorridorOptions::deadline_budget_s`].
    Budget = 1,
    /// None: every step runs to the solver's own end, so a run depends on its inputs alone,
    /// not on the machine's speed.
    Off = 2,
}

/// What [`corridor_planner_new`] builds; start from [`corridor_options_default`].
#[repr(C)]
#[derive(Clone, Copy, Debug)]
pub struct CorridorOptions {
    /// A vehicle preset (`paper-car`, `sedan`, `sedan-wet`, `truck`) or the path of a vehicle
    /// TOML file; NULL: the paper's car.
    pub vehicle: *const c_char,
    /// `default` or `paper`; NULL: `default`.
    pub formulation: *const c_char,
    /// `ipopt`, `ipopt-mumps`, `ipopt-ldl`, `sqp` or `sqp-rti`; NULL: `sqp` (full SQP; `ipopt`
    /// in a build without the SQP backends).
    pub backend: *const c_char,
    /// Comfort weight `a` of the paper's cost weighting (≥ 0, default 1; larger is smoother).
    pub comfort_weight: f64,
    /// A [`CorridorDeadline`] code (default `CORRIDOR_DEADLINE_CONTROL_PERIOD`).
    pub deadline: u32,
    /// The budget of `CORRIDOR_DEADLINE_BUDGET`, s (> 0; ignored otherwise).
    pub deadline_budget_s: f64,
}

/// The default options: the paper's car, the default formulation, full SQP, comfort weight 1,
/// the control period as the deadline.
#[no_mangle]
pub extern "C" fn corridor_options_default() -> CorridorOptions {
    CorridorOptions {
        vehicle: std::ptr::null(),
        formulation: std::ptr::null(),
        backend: std::ptr::null(),
        comfort_weight: 1.0,
        deadline: CorridorDeadline::ControlPeriod as u32,
        deadline_budget_s: 0.0,
    }
}

fn deadline(o: &CorridorOptions) -> Result<Deadline, Failure> {
    match o.deadline {
        0 => Ok(Deadline::ControlPeriod),
        1 => Duration::try_from_secs_f64(o.deadline_budget_s)
            .ok()
            .filter(|d| !d.is_zero())
            .map(Deadline::Budget)
            .ok_or_else(|| {
                Failure::invalid(format!(
                    "`deadline_budget_s` must be a positive number of seconds, got {}",
                    o.deadline_budget_s
                ))
            }),
        2 => Ok(Deadline::Off),
        other => Err(Failure::invalid(format!(
            "unknown deadline code {other} (known: 0..=2)"
        ))),
    }
}

/// The backend of NULL `options->backend`: full SQP, or Ipopt in a build without it.
fn default_backend() -> Result<Backend, Failure> {
    #[cfg(any(feature = "sqp", feature = "ipopt"))]
    return Ok(Backend::default());
    #[cfg(not(any(feature = "sqp", feature = "ipopt")))]
    Err(Failure::invalid(
        "this build of corridor-capi has no backend (features `ipopt`, `sqp`)",
    ))
}

/// The planner settings and backend `o` asks for, and its vehicle's name.
///
/// # Safety
/// The strings of `o` are each NULL or NUL-terminated and readable.
unsafe fn settings_of(
    o: &CorridorOptions,
) -> Result<(PlannerSettings, Backend, Option<&str>), Failure> {
    // SAFETY: forwarded from this function's contract.
    let (vehicle, formulation, backend) = unsafe {
        (
            text(o.vehicle, "vehicle")?,
            text(o.formulation, "formulation")?,
            text(o.backend, "backend")?,
        )
    };
    let formulation = match formulation {
        None => Formulation::default(),
        Some(name) => Formulation::from_name(name).ok_or_else(|| {
            Failure::invalid(format!(
                "unknown formulation `{name}`; known: {}",
                corridor_planner::FORMULATION_NAMES.join(", ")
            ))
        })?,
    };
    let backend = match backend {
        None => default_backend()?,
        Some(name) => name.parse().map_err(|e| Failure::invalid(format!("{e}")))?,
    };
    if !(o.comfort_weight.is_finite() && o.comfort_weight >= 0.0) {
        return Err(Failure::invalid(format!(
            "`comfort_weight` must be finite and non-negative, got {}",
            o.comfort_weight
        )));
    }
    let settings = PlannerSettings::default()
        .with_comfort_weight(o.comfort_weight)
        .with_formulation(formulation)
        .with_deadline(deadline(o)?);
    Ok((settings, backend, vehicle))
}

/// Creates a planner as `options` say (NULL: [`corridor_options_default`]) into `*out`. The
/// planner has N = 30 steps of 0.075 s.
///
/// # Safety
/// `options` is NULL or readable, its strings each NULL or NUL-terminated and readable;
/// `out` is NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn corridor_planner_new(
    options: *const CorridorOptions,
    out: *mut *mut CorridorPlanner,
) -> CorridorStatus {
    guard(|| {
        if out.is_null() {
            return Err(Failure::null("out"));
        }
        // SAFETY: `options` is NULL or, by the contract, valid, aligned and initialised.
        let options = unsafe { options.as_ref() }
            .copied()
            .unwrap_or_else(|| corridor_options_default());
        // SAFETY: forwarded from this function's contract.
        let (settings, backend, vehicle) = unsafe { settings_of(&options) }?;
        let planner = build(&vehicle_config(vehicle)?, settings, backend)?;
        let handle = Box::new(CorridorPlanner {
            planner,
            plan: Plan::default(),
            status_label: CString::default(),
        });
        // SAFETY: `out` is non-NULL and, by the contract, valid for one aligned pointer write.
        unsafe { out.write(Box::into_raw(handle)) };
        Ok(())
    })
}

/// Frees a planner (NULL is ignored).
///
/// # Safety
/// `planner` is NULL or a planner from [`corridor_planner_new`] not yet freed; it must not be
/// used after.
#[no_mangle]
pub unsafe extern "C" fn corridor_planner_free(planner: *mut CorridorPlanner) {
    guard(|| {
        if !planner.is_null() {
            // SAFETY: by the contract a live `Box` from `corridor_planner_new` that nothing
            // else owns; taken back once.
            drop(unsafe { Box::from_raw(planner) });
        }
        Ok(())
    });
}

/// A shared reference to the planner behind `p`.
///
/// # Safety
/// `p` is NULL or a live planner not used by another thread during the call.
unsafe fn planner_ref<'a>(p: *const CorridorPlanner) -> Result<&'a CorridorPlanner, Failure> {
    // SAFETY: forwarded from this function's contract (valid, aligned, initialised, and no
    // mutable use elsewhere during the call).
    unsafe { p.as_ref() }.ok_or_else(|| Failure::null("planner"))
}

impl CorridorPlanner {
    fn settings(&self) -> &PlannerSettings {
        match &self.planner {
            AnyPlanner::Kinematic(p, _) => p.settings(),
            AnyPlanner::Dynamic(p) => p.settings(),
        }
    }
}

/// The horizon `N` (steps): a plan has `N + 1` states and `N` controls. 0 for a NULL planner.
///
/// # Safety
/// `planner` is NULL or a live planner.
#[no_mangle]
pub unsafe extern "C" fn corridor_planner_horizon(planner: *const CorridorPlanner) -> usize {
    guard_value(0, || {
        // SAFETY: forwarded from this function's contract.
        let handle = unsafe { planner_ref(planner) }?;
        Ok(handle.settings().horizon.steps())
    })
}

/// The control period and horizon step, s. NaN for a NULL planner.
///
/// # Safety
/// `planner` is NULL or a live planner.
#[no_mangle]
pub unsafe extern "C" fn corridor_planner_dt(planner: *const CorridorPlanner) -> f64 {
    guard_value(f64::NAN, || {
        // SAFETY: forwarded from this function's contract.
        let handle = unsafe { planner_ref(planner) }?;
        Ok(handle.settings().dt())
    })
}

/// One planner step from the measured `state`: samples the callables, solves, writes the
/// plan into `buffers` (NULL: not written) and its summary into `*info`.
///
/// Returns `CORRIDOR_STATUS_OK` whenever a plan was produced, a fallback included
/// (`info->fallback`); `CORRIDOR_STATUS_INVALID_INPUT` when a callable failed or returned
/// what cannot be planned with (the message names it and the step `k`).
///
/// # Safety
/// `planner` is NULL or a live planner used by no other thread during the call; `state`,
/// `callables` and `buffers` are NULL or readable; `info` is NULL or writable; the callables'
/// function pointers are valid for `callables->user_data`; each buffer pointer is NULL or
/// valid for writes of its `_len` elements and does not overlap the others.
#[no_mangle]
pub unsafe extern "C" fn corridor_planner_step(
    planner: *mut CorridorPlanner,
    state: *const CorridorState,
    callables: *const CorridorCallables,
    buffers: *const CorridorPlanBuffers,
    info: *mut CorridorPlanInfo,
) -> CorridorStatus {
    guard(|| {
        // SAFETY: forwarded from this function's contract (each pointer NULL or valid,
        // aligned, initialised; the planner not aliased during the call).
        let (handle, state, raw, buffers) = unsafe {
            (
                planner.as_mut().ok_or_else(|| Failure::null("planner"))?,
                *state.as_ref().ok_or_else(|| Failure::null("state"))?,
                *callables
                    .as_ref()
                    .ok_or_else(|| Failure::null("callables"))?,
                buffers.as_ref().copied(),
            )
        };
        if info.is_null() {
            return Err(Failure::null("info"));
        }
        let callables = CCallables {
            raw,
            desired_speed: raw
                .desired_speed
                .ok_or_else(|| Failure::null("callables->desired_speed"))?,
            corridor: raw
                .driveable_corridor
                .ok_or_else(|| Failure::null("callables->driveable_corridor"))?,
        };
        let n = handle.settings().horizon.steps();
        if let Some(b) = &buffers {
            check_buffers(b, n)?;
        }
        handle.step(&state.into(), &callables)?;
        if let Some(b) = &buffers {
            // SAFETY: forwarded from this function's contract; lengths checked above.
            unsafe { write_buffers(b, &state, &handle.plan) };
        }
        let summary = handle.info();
        // SAFETY: `info` is non-NULL and, by the contract, valid for one aligned write.
        unsafe { info.write(summary) };
        Ok(())
    })
}

fn check_buffers(b: &CorridorPlanBuffers, n: usize) -> Result<(), Failure> {
    let short = |what: &str, len: usize, need: usize| {
        Failure::new(
            CorridorStatus::BufferTooSmall,
            format!("`buffers->{what}` holds {len} elements; the horizon needs {need}"),
        )
    };
    if !b.states.is_null() && b.states_len < n + 1 {
        return Err(short("states", b.states_len, n + 1));
    }
    if !b.controls.is_null() && b.controls_len < n {
        return Err(short("controls", b.controls_len, n));
    }
    Ok(())
}

/// Copies the plan into the caller's buffers: the measured `start` and the planned states
/// `z_1..z_N` into `states` (`N + 1`, as documented), the controls into `controls`.
///
/// # Safety
/// Each non-NULL buffer pointer is valid for writes of at least as many elements as the
/// plan has (checked against its `_len` by [`check_buffers`]), aligned, and not overlapping
/// the other buffer or the plan.
unsafe fn write_buffers(b: &CorridorPlanBuffers, start: &CorridorState, plan: &Plan) {
    if !b.states.is_null() {
        let states = std::iter::once(*start).chain(plan.states.iter().map(|&s| s.into()));
        for (i, s) in states.enumerate().take(b.states_len) {
            // SAFETY: `i < states_len`, within the caller's buffer; `write` needs no prior
            // initialisation of the target.
            unsafe { b.states.add(i).write(s) };
        }
    }
    if !b.controls.is_null() {
        for (i, u) in plan.controls.iter().enumerate().take(b.controls_len) {
            // SAFETY: as above, for `controls`.
            unsafe { b.controls.add(i).write((*u).into()) };
        }
    }
}

impl CorridorPlanner {
    fn step(&mut self, state: &corridor_api::State, c: &CCallables) -> Result<(), Failure> {
        let result = match &mut self.planner {
            AnyPlanner::Kinematic(p, _) => p.step_into(state, c, c, c, &mut self.plan),
            AnyPlanner::Dynamic(p) => p.step_into(state, c, c, c, &mut self.plan),
        };
        result.map_err(plan_failure)?;
        let label = self.plan.diagnostics.status.label();
        self.status_label = CString::new(label).unwrap_or_default();
        Ok(())
    }

    fn info(&self) -> CorridorPlanInfo {
        let d = &self.plan.diagnostics;
        CorridorPlanInfo {
            control: self.plan.control.into(),
            fallback: d.status.is_fallback(),
            deadline_missed: d.deadline_missed,
            iterations: d.iterations,
            solve_time_s: d.solve_time.as_secs_f64(),
            objective: d.objective,
            max_violation: d.max_violation,
        }
    }
}

fn plan_failure(e: PlanError) -> Failure {
    let status = match e {
        PlanError::InvalidInput(_) | PlanError::CallablePanicked { .. } => {
            CorridorStatus::InvalidInput
        }
        _ => CorridorStatus::Failed,
    };
    Failure::new(status, e.to_string())
}

/// The status of the last step's plan (`solved`, `acceptable`, `fallback-braking:…`, …); an
/// empty string before the first step or for a NULL planner. Owned by the planner, valid
/// until its next step.
///
/// # Safety
/// `planner` is NULL or a live planner.
#[no_mangle]
pub unsafe extern "C" fn corridor_planner_status_label(
    planner: *const CorridorPlanner,
) -> *const c_char {
    static EMPTY: &CStr = c"";
    guard_value(EMPTY.as_ptr(), || {
        // SAFETY: forwarded from this function's contract.
        let handle = unsafe { planner_ref(planner) }?;
        Ok(handle.status_label.as_ptr())
    })
}

/// Simulates the planner's vehicle for `dt` s from `state` under `control` (RK4, 10
/// substeps), into `*next`: a plant for closed-loop tests and examples. Kinematic-bicycle
/// vehicles only (a dynamic bicycle's plant needs its lateral velocity and yaw rate, which an
/// API state does not carry): `CORRIDOR_STATUS_INVALID_ARGUMENT` for the others.
///
/// # Safety
/// `planner` is NULL or a live planner; `state` and `control` are NULL or readable; `next` is
/// NULL or writable (it may be `state` itself: the state is read before `next` is written).
#[no_mangle]
pub unsafe extern "C" fn corridor_planner_simulate(
    planner: *const CorridorPlanner,
    state: *const CorridorState,
    control: *const CorridorControl,
    dt: f64,
    next: *mut CorridorState,
) -> CorridorStatus {
    guard(|| {
        // SAFETY: forwarded from this function's contract.
        let (handle, state, control) = unsafe {
            (
                planner_ref(planner)?,
                *state.as_ref().ok_or_else(|| Failure::null("state"))?,
                *control.as_ref().ok_or_else(|| Failure::null("control"))?,
            )
        };
        if next.is_null() {
            return Err(Failure::null("next"));
        }
        if !(dt.is_finite() && dt > 0.0) {
            return Err(Failure::invalid(format!(
                "`dt` must be positive, got {dt} s"
            )));
        }
        let AnyPlanner::Kinematic(p, plant) = &handle.planner else {
            return Err(Failure::invalid(
                "only kinematic-bicycle vehicles can be simulated from an API state",
            ));
        };
        let car = p.model();
        let z = plant.step(&car.model_state(&state.into()), &control.into(), dt);
        // SAFETY: `next` is non-NULL and, by the contract, valid for one aligned write.
        unsafe { next.write(car.api_state(&z).into()) };
        Ok(())
    })
}
