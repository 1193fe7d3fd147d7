//! `corridor.Planner`: a planner for one vehicle, built from names, stepped with Python
//! callables without holding the GIL.

use crate::callables::PyCallables;
use crate::errors::{internal_panic, invalid, plan_error};
use crate::options::{backend_of, deadline_of, formulation_of, vehicle_config, DeadlineArg};
use crate::plan::{PyPlan, Trajectory};
use corridor_api::{Control, State};
use corridor_backends::Backend;
use corridor_models::{
    DynamicBicycle, KinematicBicycle, ModelKind, Plant, VehicleConfig, VehicleModel,
};
use corridor_planner::{Plan, PlanError, PlannerSettings, TrajectoryPlanner};
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::{Mutex, PoisonError};

/// RK4 substeps per control period of `Planner.simulate` (as `corridor run`'s plant).
const PLANT_SUBSTEPS: usize = 10;

/// The planner of either vehicle model.
enum AnyPlanner {
    Kinematic(
        Box<TrajectoryPlanner<KinematicBicycle, 6>>,
        Plant<KinematicBicycle>,
    ),
    Dynamic(Box<TrajectoryPlanner<DynamicBicycle, 8>>),
}

/// What the mutex guards: the planner and the plan buffer it reuses.
struct Inner {
    planner: AnyPlanner,
    plan: Plan,
}

impl Inner {
    fn step(&mut self, state: &State, c: &PyCallables) -> Result<(), PlanError> {
        match &mut self.planner {
            AnyPlanner::Kinematic(p, _) => p.step_into(state, c, c, c, &mut self.plan),
            AnyPlanner::Dynamic(p) => p.step_into(state, c, c, c, &mut self.plan),
        }
    }

    fn settings(&self) -> &PlannerSettings {
        match &self.planner {
            AnyPlanner::Kinematic(p, _) => p.settings(),
            AnyPlanner::Dynamic(p) => p.settings(),
        }
    }

    fn backend_name(&self) -> String {
        match &self.planner {
            AnyPlanner::Kinematic(p, _) => p.backend_name().to_string(),
            AnyPlanner::Dynamic(p) => p.backend_name().to_string(),
        }
    }
}

fn build(
    vehicle: &VehicleConfig,
    settings: PlannerSettings,
    backend: Backend,
) -> PyResult<AnyPlanner> {
    let solver = backend
        .build()
        .map_err(|e| invalid(format!("backend `{backend}`: {e}")))?;
    let config = |e: corridor_models::ConfigError| invalid(format!("vehicle: {e}"));
    let settings_error = |e: corridor_planner::SettingsError| invalid(e.to_string());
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
            return Err(invalid(format!(
                "vehicle model `{}` is not supported by the Python bindings",
                other.key()
            )))
        }
    })
}

/// A trajectory planner for one vehicle: nonlinear MPC (N = 30 steps of 0.075 s) behind the
/// paper's three callables.
///
/// `vehicle`: a preset (`paper-car`, `sedan`, `sedan-wet`, `truck`) or the path of a vehicle
/// TOML file. `formulation`: `default` or `paper`. `backend`: `sqp` (full SQP, the default),
/// `sqp-rti`, `ipopt`, `ipopt-mumps`, `ipopt-ldl`. `comfort_weight`: the paper's `a` (>= 0,
/// larger is smoother). `deadline`: the wall-clock budget of one step, `"period"` (the control
/// period, as in a vehicle; the default), `None` or `"off"` (none: a run depends on its
/// inputs alone), or a number of milliseconds.
///
/// A planner may be shared by several Python threads: steps are serialised by a lock inside
/// it, and the GIL is released while a step runs (the callables take it back when called).
#[pyclass(module = "corridor", name = "Planner", frozen)]
pub struct PyPlanner {
    inner: Mutex<Inner>,
    horizon: usize,
    dt: f64,
    backend: String,
    vehicle: String,
    formulation: &'static str,
}

impl PyPlanner {
    /// The lock, taken without the GIL held (a step holding it may be waiting for the GIL
    /// to call a callable). A panic while it was held is not possible (steps run inside
    /// `catch_unwind`), so a poisoned lock is still a consistent planner.
    fn lock(&self) -> std::sync::MutexGuard<'_, Inner> {
        self.inner.lock().unwrap_or_else(PoisonError::into_inner)
    }
}

/// The outcome of a step made without the GIL.
enum StepOutcome {
    Planned(Box<Trajectory>),
    Refused(PlanError),
    Panicked(Box<dyn std::any::Any + Send>),
}

#[pymethods]
impl PyPlanner {
    #[new]
    #[pyo3(signature = (vehicle = "paper-car", formulation = "default", backend = None, comfort_weight = 1.0, deadline = DeadlineArg::ControlPeriod))]
    fn new(
        vehicle: &str,
        formulation: &str,
        backend: Option<&str>,
        comfort_weight: f64,
        deadline: DeadlineArg,
    ) -> PyResult<Self> {
        let formulation = formulation_of(formulation)?;
        let backend = backend_of(backend)?;
        if !(comfort_weight.is_finite() && comfort_weight >= 0.0) {
            return Err(invalid(format!(
                "`comfort_weight` must be finite and non-negative, got {comfort_weight}"
            )));
        }
        let settings = PlannerSettings::default()
            .with_comfort_weight(comfort_weight)
            .with_formulation(formulation)
            .with_deadline(deadline_of(deadline)?);
        let config = vehicle_config(vehicle)?;
        let planner = build(&config, settings, backend)?;
        let inner = Inner {
            planner,
            plan: Plan::default(),
        };
        let (horizon, dt, backend) = (
            inner.settings().horizon.steps(),
            inner.settings().dt(),
            inner.backend_name(),
        );
        Ok(Self {
            inner: Mutex::new(inner),
            horizon,
            dt,
            backend,
            vehicle: config.label(),
            formulation: formulation.name(),
        })
    }

    /// One planner step from the measured `state` `(x, y, psi, v)`: samples the callables,
    /// solves, and returns the `Plan` (a fallback plan is flagged, not an error).
    ///
    /// `desired_speed(x, y, k) -> float` (m/s), `driveable_corridor(x, y, s) -> (x_c, y_c,
    /// psi_c, d_l, d_r)` (or a `CorridorSample`), `constraint_generator(z, k) ->
    /// list[Constraint]` with `z = (x, y, psi, v)` (optional).
    ///
    /// Raises `CallableError` when a callable raises or returns the wrong type (naming the
    /// callable, its arguments and `k`; the original exception is the `__cause__`),
    /// `InvalidInputError` when what it returned cannot be planned with (NaN, a negative
    /// corridor width, …); the planner stays usable after either.
    #[pyo3(signature = (state, desired_speed, driveable_corridor, constraint_generator = None))]
    fn step(
        &self,
        py: Python<'_>,
        state: [f64; 4],
        desired_speed: Py<PyAny>,
        driveable_corridor: Py<PyAny>,
        constraint_generator: Option<Py<PyAny>>,
    ) -> PyResult<PyPlan> {
        for (name, f) in [
            ("desired_speed", Some(&desired_speed)),
            ("driveable_corridor", Some(&driveable_corridor)),
            ("constraint_generator", constraint_generator.as_ref()),
        ] {
            if let Some(f) = f.filter(|f| !f.bind(py).is_callable()) {
                return Err(PyTypeError::new_err(format!(
                    "`{name}` must be callable, got {}",
                    crate::expr::type_name(f.bind(py))
                )));
            }
        }
        let callables = PyCallables::new(desired_speed, driveable_corridor, constraint_generator);
        let state = State::from_array(state);
        let outcome = py.detach(|| {
            let mut inner = self.lock();
            let inner = &mut *inner;
            match catch_unwind(AssertUnwindSafe(|| inner.step(&state, &callables))) {
                Ok(Ok(())) => StepOutcome::Planned(Box::new(Trajectory::of(&state, &inner.plan))),
                Ok(Err(e)) => StepOutcome::Refused(e),
                Err(payload) => StepOutcome::Panicked(payload),
            }
        });
        match outcome {
            StepOutcome::Planned(t) => {
                // A callable that failed only inside the braking fallback (which steers
                // straight then) leaves an error the step did not need.
                drop(callables.take_error(py, None));
                PyPlan::new(py, *t)
            }
            StepOutcome::Refused(e) => {
                let k = match &e {
                    PlanError::CallablePanicked { k, .. } => Some(*k),
                    _ => None,
                };
                Err(callables
                    .take_error(py, k)
                    .unwrap_or_else(|| plan_error(&e)))
            }
            StepOutcome::Panicked(payload) => Err(callables
                .take_error(py, None)
                .unwrap_or_else(|| internal_panic(&*payload))),
        }
    }

    /// The vehicle's state `dt` s after `state` `(x, y, psi, v)` under `control` `(accel,
    /// steer)` (saturated at the vehicle's limits; RK4 with 10 substeps, as `corridor run`'s
    /// plant): the simulated car of a closed loop. Kinematic-bicycle vehicles only (a dynamic
    /// bicycle's plant needs its lateral velocity and yaw rate, which `state` does not carry).
    fn simulate(
        &self,
        py: Python<'_>,
        state: [f64; 4],
        control: (f64, f64),
        dt: f64,
    ) -> PyResult<(f64, f64, f64, f64)> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(invalid(format!("`dt` must be positive, got {dt} s")));
        }
        let state = State::from_array(state);
        let control = Control::new(control.0, control.1);
        let next = py.detach(|| {
            let inner = self.lock();
            let AnyPlanner::Kinematic(p, plant) = &inner.planner else {
                return None;
            };
            let car = p.model();
            Some(car.api_state(&plant.step(&car.model_state(&state), &control, dt)))
        });
        let next = next.ok_or_else(|| {
            invalid("only kinematic-bicycle vehicles can be simulated from an API state")
        })?;
        Ok((next.x, next.y, next.psi, next.v))
    }

    /// Forgets the previous solution (the next step starts cold).
    fn reset(&self, py: Python<'_>) {
        py.detach(|| match &mut self.lock().planner {
            AnyPlanner::Kinematic(p, _) => p.reset(),
            AnyPlanner::Dynamic(p) => p.reset(),
        });
    }

    /// The horizon `N` (steps): a plan has `N + 1` states and `N` controls.
    #[getter]
    fn horizon(&self) -> usize {
        self.horizon
    }

    /// The control period and horizon step, s.
    #[getter]
    fn dt(&self) -> f64 {
        self.dt
    }

    /// The backend's name.
    #[getter]
    fn backend(&self) -> &str {
        &self.backend
    }

    /// The vehicle's label.
    #[getter]
    fn vehicle(&self) -> &str {
        &self.vehicle
    }

    /// The formulation's name (`default` or `paper`).
    #[getter]
    fn formulation(&self) -> &'static str {
        self.formulation
    }

    fn __repr__(&self) -> String {
        format!(
            "corridor.Planner(vehicle={:?}, formulation={:?}, backend={:?})",
            self.vehicle, self.formulation, self.backend
        )
    }
}
