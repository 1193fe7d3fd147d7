//! The same higher-level software on different vehicles: runs with any vehicle file,
//! model mismatch, and the comparison table and figure.
//!
//! - [`load_vehicle`]: a preset name (`paper-car`, `sedan`, `sedan-wet`, `truck`) or a file.
//! - [`run_vehicle`]: one closed-loop run of a [`World`] with the planner and the plant both
//!   built from a [`VehicleConfig`], dispatching on its model kind (the planner is generic
//!   over the model *type*, so the choice is made here, once).
//! - [`run_mismatch`]: a planner with the kinematic bicycle driving a plant simulated with
//!   the dynamic bicycle of the same vehicle.
//! - [`closed_loop`]: the loop itself, generic over the planner's and the plant's model,
//!   which meet through the API state `[x, y, psi, v]`, or through the full model state
//!   ([`corridor_planner::TrajectoryPlanner::step_model`]) when they are the same model.
//!
//! The world's three callables are passed to the planner unchanged, for every vehicle. The
//! vehicle's limits, including its lateral-acceleration and steering-rate limits, are
//! constraints of the planner's problem (model-owned rows of the transcription, see
//! `corridor_mpc::MpcTranscription`); nothing on the scenario side changes with the vehicle.

use crate::error::ReproduceError;
use crate::RunSetup;
use corridor_api::Control;
use corridor_backends::Backend;
use corridor_models::{
    ConfigError, DynamicBicycle, KinematicBicycle, ModelKind, Plant, VehicleConfig, VehicleModel,
};
use corridor_planner::{Formulation, SettingsError, TrajectoryPlanner};
use corridor_sim::closed_loop::{ClosedLoop, FullState, Observer, Period, Sensor, PLANT_SUBSTEPS};
use corridor_sim::output::RunRecord;
use corridor_sim::plot::{Chart, PlotError, Series};
use corridor_sim::run::SimError;
use corridor_sim::scenario::World;
use std::fmt::Write as _;
use std::path::Path;

/// The vehicle `arg` names: an embedded preset ([`VehicleConfig::preset_names`]) or a TOML
/// file.
///
/// # Errors
/// [`ConfigError`] from the file (naming the key), or [`ConfigError::Io`] listing the
/// presets when `arg` is neither a preset nor a readable file.
pub fn load_vehicle(arg: &str) -> Result<VehicleConfig, ConfigError> {
    if let Some(cfg) = VehicleConfig::preset(arg) {
        return Ok(cfg);
    }
    let path = Path::new(arg);
    if !path.exists() {
        return Err(ConfigError::Io {
            path: arg.to_string(),
            message: format!(
                "no such file, and not a preset (presets: {})",
                VehicleConfig::preset_names().join(", ")
            ),
        });
    }
    VehicleConfig::from_file(path)
}

/// What [`closed_loop`] measured besides the run record.
#[derive(Clone, Debug, Default)]
pub struct LoopMeasurements {
    /// Per period: distance between the plan's predicted position one period ahead and the
    /// plant's, m.
    pub prediction_error_m: Vec<f64>,
    /// Per period: the largest |model lateral acceleration| of the applied plan
    /// ([`corridor_planner::Plan::lateral_accel`], all `k = 0..N-1`), m/s².
    pub planned_lateral_accel_mps2: Vec<f64>,
    /// Per period: the plant model's lateral acceleration
    /// ([`VehicleModel::lateral_accel`] of the plant) with the largest magnitude over the
    /// period's RK4 substeps, m/s² (signed).
    pub plant_lateral_accel_mps2: Vec<f64>,
}

/// A closed-loop run with a vehicle: the record and what only this comparison measures.
#[derive(Clone, Debug)]
pub struct VehicleRun {
    /// The vehicle's label.
    pub vehicle: String,
    /// The planner's model (`kinematic_bicycle`, `dynamic_bicycle`).
    pub planner_model: &'static str,
    /// The plant's model.
    pub plant_model: &'static str,
    /// The run (states, controls, metrics) as every other run.
    pub record: RunRecord,
    /// Per period: distance between where the plan said the vehicle would be after one
    /// period and where the plant took it, m.
    pub prediction_error_m: Vec<f64>,
    /// Per period: lateral acceleration of the plant's reference point, m/s² (from the
    /// recorded positions: `(v x a) / |v|` by central differences at the control period).
    pub lateral_accel_mps2: Vec<f64>,
    /// What the closed loop measured: planned and plant-model lateral acceleration.
    pub measured: LoopMeasurements,
    /// The vehicle's lateral-acceleration limit on its road (a constraint of the planner),
    /// m/s², if any.
    pub lateral_accel_limit_mps2: Option<f64>,
    /// The body outline the planner kept in place (`None`: its reference point).
    pub body: Option<corridor_models::Body>,
}

impl VehicleRun {
    /// Root mean square of [`VehicleRun::prediction_error_m`], m.
    pub fn rms_prediction_error_m(&self) -> f64 {
        rms(&self.prediction_error_m)
    }

    /// Largest |lateral acceleration| of the recorded path (central differences), m/s².
    pub fn max_lateral_accel_mps2(&self) -> f64 {
        max_abs(&self.lateral_accel_mps2)
    }

    /// Largest |lateral acceleration| the planner planned (over every applied plan), m/s².
    pub fn max_planned_lateral_accel_mps2(&self) -> f64 {
        max_abs(&self.measured.planned_lateral_accel_mps2)
    }

    /// Largest |lateral acceleration| of the plant model over every RK4 substep, m/s².
    pub fn max_plant_lateral_accel_mps2(&self) -> f64 {
        max_abs(&self.measured.plant_lateral_accel_mps2)
    }

    /// Lowest speed over the run, m/s.
    pub fn min_speed_mps(&self) -> f64 {
        self.record
            .steps
            .iter()
            .map(|s| s.state.v)
            .fold(self.record.final_state.v, f64::min)
    }

    /// Mean speed over the run, m/s.
    pub fn mean_speed_mps(&self) -> f64 {
        let n = self.record.steps.len().max(1) as f64;
        self.record.steps.iter().map(|s| s.state.v).sum::<f64>() / n
    }
}

fn max_abs(v: &[f64]) -> f64 {
    v.iter().fold(0.0, |m, a| m.max(a.abs()))
}

fn rms(v: &[f64]) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    (v.iter().map(|e| e * e).sum::<f64>() / v.len() as f64).sqrt()
}

/// Watches a vehicle run: the planned and the plant model's lateral acceleration, and how
/// far the plant ends up from the plan's prediction.
#[derive(Default)]
struct Measurer {
    out: LoopMeasurements,
    /// The plant's lateral acceleration of largest magnitude so far in this period, m/s².
    peak: f64,
}

impl<M: VehicleModel, const NS: usize, P: VehicleModel> Observer<M, NS, P> for Measurer {
    fn substep(&mut self, plant: &P, z: &P::Vector<f64>, u: &Control) {
        let a = plant.lateral_accel(z, &u.to_array());
        if a.abs() > self.peak.abs() {
            self.peak = a;
        }
    }

    fn period(&mut self, period: &Period<'_>, _: &TrajectoryPlanner<M, NS>) {
        let plan = period.plan;
        self.out
            .planned_lateral_accel_mps2
            .push(max_abs(&plan.lateral_accel));
        self.out.plant_lateral_accel_mps2.push(self.peak);
        self.peak = 0.0;
        let next = period.next_state;
        if let Some(p) = plan.states.first() {
            self.out
                .prediction_error_m
                .push(((p.x - next.x).powi(2) + (p.y - next.y).powi(2)).sqrt());
        }
    }
}

/// Runs `planner` (model `M`) in closed loop with `plant` (model `P`, possibly another one)
/// through `world`. Each period the planner gets the plant's full state through `full_state`
/// when given ([`TrajectoryPlanner::step_model`]; planner and plant share the model), else
/// its API state ([`TrajectoryPlanner::step`]). The plant's lateral acceleration is sampled
/// at every RK4 substep, between control instants too. `progress` gets `(done, total)`
/// periods.
///
/// # Errors
/// [`SimError::Plan`] when the planner refuses its input; [`SimError::Plant`] for a plant
/// that cannot be substepped.
#[allow(clippy::too_many_arguments)]
pub fn closed_loop<M: VehicleModel, const NS: usize, P: VehicleModel>(
    world: &World,
    planner: &mut TrajectoryPlanner<M, NS>,
    plant: &Plant<P>,
    full_state: Option<FullState<'_, P, M>>,
    formulation: &str,
    comfort_weight: f64,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<(RunRecord, LoopMeasurements), SimError> {
    let sensor = match full_state {
        Some(f) => Sensor::FullState(f),
        None => Sensor::Exact,
    };
    let mut measurer = Measurer::default();
    let record = ClosedLoop::new(world, planner, plant)
        .with_sensor(sensor)
        .recorded_as(formulation, comfort_weight)
        .run(&mut measurer, progress)?;
    Ok((record, measurer.out))
}

/// Lateral acceleration of a recorded path, m/s², per period (central differences of the
/// positions; the ends repeat their neighbour).
pub fn lateral_accel_of(record: &RunRecord) -> Vec<f64> {
    let dt = record.dt;
    let p: Vec<(f64, f64)> = record
        .steps
        .iter()
        .map(|s| (s.state.x, s.state.y))
        .chain(std::iter::once((
            record.final_state.x,
            record.final_state.y,
        )))
        .collect();
    let n = record.steps.len();
    let mut out = vec![0.0; n];
    for (i, slot) in out.iter_mut().enumerate().take(n.saturating_sub(1)).skip(1) {
        let v = (
            (p[i + 1].0 - p[i - 1].0) / (2.0 * dt),
            (p[i + 1].1 - p[i - 1].1) / (2.0 * dt),
        );
        let a = (
            (p[i + 1].0 - 2.0 * p[i].0 + p[i - 1].0) / (dt * dt),
            (p[i + 1].1 - 2.0 * p[i].1 + p[i - 1].1) / (dt * dt),
        );
        let speed = (v.0 * v.0 + v.1 * v.1).sqrt();
        *slot = if speed > 1e-6 {
            (v.0 * a.1 - v.1 * a.0) / speed
        } else {
            0.0
        };
    }
    if n >= 3 {
        out[0] = out[1];
        out[n - 1] = out[n - 2];
    }
    out
}

fn planner_error(label: &str) -> impl Fn(SettingsError) -> ReproduceError + '_ {
    move |source| ReproduceError::Settings {
        run: label.to_string(),
        source,
    }
}

fn plant_of<P: VehicleModel>(model: P, label: &str) -> Result<Plant<P>, ReproduceError> {
    Plant::new(model, PLANT_SUBSTEPS).map_err(|e| ReproduceError::Run {
        run: label.to_string(),
        source: SimError::Plant(e.to_string()),
    })
}

fn config_error(label: &str, e: ConfigError) -> ReproduceError {
    ReproduceError::InvalidPlan(format!("{label}: {e}"))
}

/// Runs `world` in closed loop with the vehicle `vehicle`: planner and plant of its model
/// (kinematic or dynamic bicycle, the plant with [`PLANT_SUBSTEPS`] RK4 substeps per period),
/// its limits on its road (lateral acceleration and steering rate as constraints of the
/// planner), the full plant state as the plan's `z_0`; the paper's cost with the formulation, comfort weight and deadline of `setup`, on `backend`.
///
/// # Errors
/// [`ReproduceError::Backend`] for a backend that refuses its settings,
/// [`ReproduceError::Run`] when the closed loop fails; [`ReproduceError::InvalidPlan`] for a
/// vehicle whose model this build cannot run.
pub fn run_vehicle(
    world: &World,
    vehicle: &VehicleConfig,
    setup: &RunSetup,
    backend: Backend,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<VehicleRun, ReproduceError> {
    let (formulation, comfort_weight) = (setup.formulation, setup.comfort_weight);
    let label = format!(
        "{}, {}, {}, a = {comfort_weight}",
        world.scenario.name,
        vehicle.label(),
        formulation.name()
    );
    let solver = backend.build()?;
    let limit = vehicle.lateral_accel_limit_mps2();
    let s = setup.settings();
    let run_err = |source| ReproduceError::Run {
        run: label.clone(),
        source,
    };
    let (record, measured, body) = match vehicle.model {
        ModelKind::KinematicBicycle => {
            let car =
                KinematicBicycle::from_config(vehicle).map_err(|e| config_error(&label, e))?;
            let mut planner = TrajectoryPlanner::<KinematicBicycle, 6>::new(car, s, solver)
                .map_err(planner_error(&label))?;
            let plant = plant_of(car, &label)?;
            let body = planner.outline().map(|o| *o.body());
            let (record, measured) = closed_loop(
                world,
                &mut planner,
                &plant,
                Some(&|z: &[f64; 4]| *z),
                formulation.name(),
                comfort_weight,
                progress,
            )
            .map_err(run_err)?;
            (record, measured, body)
        }
        ModelKind::DynamicBicycle => {
            let car = DynamicBicycle::from_config(vehicle).map_err(|e| config_error(&label, e))?;
            let mut planner = TrajectoryPlanner::<DynamicBicycle, 8>::new(car, s, solver)
                .map_err(planner_error(&label))?;
            let plant = plant_of(car, &label)?;
            let body = planner.outline().map(|o| *o.body());
            // The full measured state (lateral velocity and yaw rate too) is the plan's z_0.
            let (record, measured) = closed_loop(
                world,
                &mut planner,
                &plant,
                Some(&|z: &[f64; 6]| *z),
                formulation.name(),
                comfort_weight,
                progress,
            )
            .map_err(run_err)?;
            (record, measured, body)
        }
        other => {
            return Err(ReproduceError::InvalidPlan(format!(
                "{label}: model `{}` is not supported by this build",
                other.key()
            )))
        }
    };
    Ok(VehicleRun {
        vehicle: vehicle.label(),
        planner_model: vehicle.model.key(),
        plant_model: vehicle.model.key(),
        lateral_accel_mps2: lateral_accel_of(&record),
        record,
        prediction_error_m: measured.prediction_error_m.clone(),
        measured,
        lateral_accel_limit_mps2: limit,
        body,
    })
}

/// Model mismatch: the planner uses the kinematic bicycle with the geometry and limits of
/// the dynamic `vehicle` ([`DynamicBicycle::kinematic_equivalent`]), the plant is the
/// dynamic bicycle. Otherwise as [`run_vehicle`].
///
/// # Errors
/// As [`run_vehicle`]; [`ReproduceError::InvalidPlan`] if `vehicle` is not a dynamic bicycle.
pub fn run_mismatch(
    world: &World,
    vehicle: &VehicleConfig,
    setup: &RunSetup,
    backend: Backend,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<VehicleRun, ReproduceError> {
    let (formulation, comfort_weight) = (setup.formulation, setup.comfort_weight);
    let label = format!(
        "{}, {} (kinematic planner), {}, a = {comfort_weight}",
        world.scenario.name,
        vehicle.label(),
        formulation.name()
    );
    let car = DynamicBicycle::from_config(vehicle).map_err(|e| config_error(&label, e))?;
    let solver = backend.build()?;
    let limit = vehicle.lateral_accel_limit_mps2();
    let mut planner = TrajectoryPlanner::<KinematicBicycle, 6>::new(
        car.kinematic_equivalent(),
        setup.settings(),
        solver,
    )
    .map_err(planner_error(&label))?;
    let plant = plant_of(car, &label)?;
    let body = planner.outline().map(|o| *o.body());
    let (record, measured) = closed_loop(
        world,
        &mut planner,
        &plant,
        None,
        formulation.name(),
        comfort_weight,
        progress,
    )
    .map_err(|source| ReproduceError::Run {
        run: label.clone(),
        source,
    })?;
    Ok(VehicleRun {
        vehicle: vehicle.label(),
        planner_model: ModelKind::KinematicBicycle.key(),
        plant_model: ModelKind::DynamicBicycle.key(),
        lateral_accel_mps2: lateral_accel_of(&record),
        record,
        prediction_error_m: measured.prediction_error_m.clone(),
        measured,
        lateral_accel_limit_mps2: limit,
        body,
    })
}

/// The comparison table (Markdown): one row per run, the same scenario values for every
/// vehicle.
pub fn comparison_markdown(runs: &[VehicleRun]) -> String {
    let mut s = String::from(
        "| scenario | vehicle | planner / plant model | a_lat limit (m/s²) | min speed (m/s) | \
         mean speed (m/s) | max a_lat planned / plant / path (m/s²) | max lat. err (m) | \
         rms lat. err (m) | corridor viol. (m) | min clearance (m) | rms 1-step pred. err (m) | \
         median step (ms) | fallbacks |\n\
         |---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for r in runs {
        let m = &r.record.metrics;
        let models = if r.planner_model == r.plant_model {
            r.planner_model.to_string()
        } else {
            format!("{} / {}", r.planner_model, r.plant_model)
        };
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {:.2} | {:.2} | {:.2} / {:.2} / {:.2} | {:.3} | {:.3} | {:.3} | {} | {:.4} | {:.1} | {} |",
            r.record.scenario,
            r.vehicle,
            models,
            r.lateral_accel_limit_mps2
                .map_or_else(|| "–".to_string(), |a| format!("{a:.2}")),
            r.min_speed_mps(),
            r.mean_speed_mps(),
            r.max_planned_lateral_accel_mps2(),
            r.max_plant_lateral_accel_mps2(),
            r.max_lateral_accel_mps2(),
            m.max_lateral_error_m,
            m.rms_lateral_error_m,
            m.max_corridor_violation_m,
            m.min_obstacle_clearance_m
                .map_or_else(|| "–".to_string(), |c| format!("{c:.2}")),
            r.rms_prediction_error_m(),
            median_step_ms(&r.record),
            m.fallbacks,
        );
    }
    s
}

fn median_step_ms(record: &RunRecord) -> f64 {
    let mut t: Vec<f64> = record.steps.iter().map(|s| s.solve_time_ms).collect();
    if t.is_empty() {
        return 0.0;
    }
    t.sort_by(f64::total_cmp);
    t[t.len() / 2]
}

/// The figure of the comparison: speed over arc length along the road, one line per run of
/// `scenario` (the vehicles on the same scenario values).
pub fn speed_chart(runs: &[VehicleRun], world: &World) -> Chart {
    let series = runs
        .iter()
        .filter(|r| r.record.scenario == world.scenario.name)
        .enumerate()
        .map(|(i, r)| {
            let points = r
                .record
                .steps
                .iter()
                .map(|s| (world.road.project(s.state.x, s.state.y).s, s.state.v))
                .collect();
            let label = if r.planner_model == r.plant_model {
                r.vehicle.clone()
            } else {
                format!("{} ({} planner)", r.vehicle, r.planner_model)
            };
            Series::new(label, points, i)
        })
        .collect();
    Chart {
        title: format!("{}: speed of each vehicle", world.scenario.name),
        x_label: "arc length along the road (m)".into(),
        y_label: "speed v (m/s)".into(),
        series,
        circles: Vec::new(),
        vertical_lines: Vec::new(),
    }
}

/// Time between two drawn body outlines in [`path_chart`], s.
const OUTLINE_EVERY_S: f64 = 1.5;

/// The figure of the paths: each vehicle's reference-point path through `world` with the
/// road's boundaries, and its body outline (the rectangle the planner kept in the corridor)
/// every 1.5 s, in its colour. Axes are not to scale.
pub fn path_chart(runs: &[VehicleRun], world: &World) -> Chart {
    let own: Vec<&VehicleRun> = runs
        .iter()
        .filter(|r| r.record.scenario == world.scenario.name && r.planner_model == r.plant_model)
        .collect();
    let paths: Vec<Vec<(f64, f64)>> = own
        .iter()
        .map(|r| {
            r.record
                .steps
                .iter()
                .map(|s| (s.state.x, s.state.y))
                .collect()
        })
        .collect();
    let mut series = crate::figures::road_series(world, &paths, 5.0);
    for (i, (r, path)) in own.iter().zip(paths).enumerate() {
        series.push(Series::new(r.vehicle.clone(), path, i));
        if let Some(body) = &r.body {
            series.extend(outlines(&r.record, body, i));
        }
    }
    Chart {
        title: format!(
            "{}: paths and body outlines every {OUTLINE_EVERY_S} s (axes not to scale)",
            world.scenario.name
        ),
        x_label: "x (m)".into(),
        y_label: "y (m)".into(),
        series,
        circles: world
            .obstacles()
            .iter()
            .map(|c| (c.x, c.y, c.radius))
            .collect(),
        vertical_lines: Vec::new(),
    }
}

/// The body's outline (a closed, unlabelled line) at every [`OUTLINE_EVERY_S`] of `record`.
fn outlines(record: &RunRecord, body: &corridor_models::Body, color: usize) -> Vec<Series> {
    let every = (OUTLINE_EVERY_S / record.dt).round().max(1.0) as usize;
    record
        .steps
        .iter()
        .step_by(every)
        .map(|st| {
            let [fl, fr, rl, rr] = body.corners_at(st.state.x, st.state.y, st.state.psi);
            Series::new("", vec![fl, fr, rr, rl, fl], color)
        })
        .collect()
}

/// Writes [`speed_chart`] as `<dir>/<base>.png` and `.svg`.
///
/// # Errors
/// [`PlotError`] when drawing fails.
pub fn write_speed_chart(
    runs: &[VehicleRun],
    world: &World,
    dir: &Path,
    base: &str,
) -> Result<(), PlotError> {
    corridor_sim::plot::write_chart(&speed_chart(runs, world), &dir.join(base))
}

/// What [`compare_vehicles`] produced.
#[derive(Clone, Debug)]
pub struct Comparison {
    /// Every run: each vehicle on each scenario, then the model-mismatch runs.
    pub runs: Vec<VehicleRun>,
    /// The worlds of the speed figures (the double lane change at 10 m/s first).
    pub worlds: Vec<World>,
    /// The worlds of the path figures: the scenarios every vehicle drove.
    pub path_worlds: Vec<World>,
}

impl Comparison {
    /// The Markdown document: what was run, the table, how to read it.
    pub fn markdown(&self) -> String {
        let mut s = String::from(
            "# The same software on different vehicles\n\n\
             Every row of one scenario uses the **same** `DesiredSpeed`, `DriveableCorridor` and \
             `ConstraintGenerator` values; only the vehicle (`--vehicle`) changes. The planner \
             limits the vehicle's lateral acceleration (`a_lat limit`: the vehicle's own limit \
             and 0.5 mu g of the road) as a constraint on its model's `a_lat` at both ends of \
             every control interval, and its steering rate. `max a_lat`: the largest \
             |a_lat| of every applied plan (planned), of the plant model over every RK4 \
             substep (plant), and of the recorded path by central differences at the \
             control period (path; for the kinematic bicycle it includes the sideslip-rate \
             term the model's `v psidot` leaves out). The last rows \
             drive the dynamic sedan with a planner that uses the kinematic bicycle (model \
             mismatch), against the matched planner; `rms 1-step pred. err` is the distance \
             between the plan's predicted position one period ahead and the plant's.\n\n",
        );
        s.push_str(&comparison_markdown(&self.runs));
        s
    }
}

/// The vehicles of the comparison (presets), in table order.
pub const COMPARED_VEHICLES: [&str; 4] = ["paper-car", "sedan", "sedan-wet", "truck"];

/// The double lane change at `speed` m/s (start and desired speed), named
/// `double-lane-change-<speed>mps` unless it is the paper's 10 m/s.
pub fn dlc_at(speed: f64) -> World {
    let mut sc =
        corridor_sim::Scenario::paper_named("double-lane-change").expect("shipped scenario");
    if (speed - 10.0).abs() > 1e-12 {
        sc.name = format!("double-lane-change-{speed}mps");
        sc.initial_state.speed_mps = speed;
        sc.desired_speed = corridor_sim::SpeedSpec::Constant { speed_mps: speed };
    }
    sc.world().expect("shipped scenario builds")
}

/// Runs the comparison: every vehicle of [`COMPARED_VEHICLES`] through the paper's double
/// lane change and obstacle scenarios and the tight bend ([`corridor_sim::Scenario::tight_bend`];
/// default formulation, a = 1), then the model-mismatch
/// pair (kinematic vs dynamic planner, both on the dynamic sedan plant) on the double lane
/// change at 10 and 15 m/s. `max_duration` caps every run (s).
///
/// # Errors
/// The first failing run.
pub fn compare_vehicles(
    backend: Backend,
    max_duration: Option<f64>,
    progress: &mut dyn FnMut(&str),
) -> Result<Comparison, ReproduceError> {
    let cap = |mut w: World| {
        if let Some(d) = max_duration {
            w.scenario.duration_s = w.scenario.duration_s.min(d);
        }
        w
    };
    let scenarios: Vec<World> = ["double-lane-change", "obstacle"]
        .iter()
        .map(|n| corridor_sim::Scenario::paper_named(n).expect("shipped scenario"))
        .chain([corridor_sim::Scenario::tight_bend()])
        .map(|sc| cap(sc.world().expect("shipped scenario builds")))
        .collect();
    let mut runs = Vec::new();
    for world in &scenarios {
        for name in COMPARED_VEHICLES {
            let vehicle = VehicleConfig::preset(name).expect("preset");
            progress(&format!("{} with {}", world.scenario.name, vehicle.label()));
            runs.push(run_vehicle(
                world,
                &vehicle,
                &RunSetup::reproducible(Formulation::default(), 1.0),
                backend,
                &mut |_, _| {},
            )?);
        }
    }
    let sedan = VehicleConfig::preset("sedan").expect("preset");
    let mut worlds = scenarios.clone();
    for speed in [10.0, 15.0] {
        let world = cap(dlc_at(speed));
        progress(&format!("model mismatch at {speed} m/s"));
        runs.push(run_vehicle(
            &world,
            &sedan,
            &RunSetup::reproducible(Formulation::default(), 1.0),
            backend,
            &mut |_, _| {},
        )?);
        runs.push(run_mismatch(
            &world,
            &sedan,
            &RunSetup::reproducible(Formulation::default(), 1.0),
            backend,
            &mut |_, _| {},
        )?);
        if speed != 10.0 {
            worlds.push(world);
        }
    }
    Ok(Comparison {
        runs,
        worlds,
        path_worlds: scenarios,
    })
}

/// Writes the comparison into `dir`: `vehicles.md`, one speed figure per world
/// (`fig_vehicles_<scenario>.png/.svg`) and one path figure with the body outlines per
/// scenario every vehicle drove (`fig_vehicles_<scenario>_paths.png/.svg`). Returns the files written, relative to `dir`.
///
/// # Errors
/// [`ReproduceError::Io`] or [`ReproduceError::Plot`].
pub fn write_comparison(
    comparison: &Comparison,
    dir: &Path,
) -> Result<Vec<String>, ReproduceError> {
    let mut files = Vec::new();
    corridor_sim::output::write_atomic(&dir.join("vehicles.md"), comparison.markdown().as_bytes())?;
    files.push("vehicles.md".to_string());
    for world in &comparison.worlds {
        let base = format!("fig_vehicles_{}", world.scenario.name);
        write_speed_chart(&comparison.runs, world, dir, &base)?;
        files.push(format!("{base}.png"));
        files.push(format!("{base}.svg"));
    }
    for world in &comparison.path_worlds {
        let base = format!("fig_vehicles_{}_paths", world.scenario.name);
        corridor_sim::plot::write_chart(&path_chart(&comparison.runs, world), &dir.join(&base))?;
        files.push(format!("{base}.png"));
        files.push(format!("{base}.svg"));
    }
    Ok(files)
}

#[cfg(test)]
mod tests {
    use super::*;
    use corridor_api::{Control, State};
    use corridor_models::Body;
    use corridor_sim::metrics::{Metrics, StepRecord};

    /// A run along the centre line of `world` at 10 m/s, `n` periods of 0.075 s.
    fn run_on(world: &World, n: usize, body: Option<Body>) -> VehicleRun {
        let dt = 0.075;
        let steps: Vec<StepRecord> = (0..n)
            .map(|i| {
                let p = world.road.at(10.0 * i as f64 * dt);
                StepRecord {
                    t: i as f64 * dt,
                    state: State::new(p.x, p.y, p.heading, 10.0),
                    control: Control::default(),
                    desired_speed: 10.0,
                    lateral_error_m: 0.0,
                    solve_time_ms: 1.0,
                    iterations: 2,
                    status: "solved".into(),
                    fallback: false,
                    deadline_missed: false,
                }
            })
            .collect();
        let record = RunRecord {
            scenario: world.scenario.name.clone(),
            formulation: "default".into(),
            comfort_weight: 1.0,
            backend: "test".into(),
            dt,
            deadline_ms: None,
            footprint: "body".into(),
            lookahead_s: 2.25,
            final_state: steps[n - 1].state,
            steps,
            metrics: Metrics::default(),
        };
        VehicleRun {
            vehicle: "test car".into(),
            planner_model: "kinematic_bicycle",
            plant_model: "kinematic_bicycle",
            lateral_accel_mps2: Vec::new(),
            record,
            prediction_error_m: Vec::new(),
            measured: LoopMeasurements::default(),
            lateral_accel_limit_mps2: None,
            body,
        }
    }

    #[test]
    fn the_path_figure_draws_the_body_outline_every_period_it_promises() {
        let world = corridor_sim::Scenario::tight_bend().world().unwrap();
        let body = Body::PAPER_CAR;
        // 41 periods of 0.075 s: outlines at 0, 1.5 and 3 s.
        let runs = [run_on(&world, 41, Some(body)), run_on(&world, 41, None)];
        let chart = path_chart(&runs, &world);
        let outlines: Vec<&Series> = chart
            .series
            .iter()
            .filter(|s| s.label.is_empty() && s.points.len() == 5)
            .collect();
        assert_eq!(outlines.len(), 3, "one run with a body, three instants");
        for (o, k) in outlines.iter().zip([0, 20, 40]) {
            let z = runs[0].record.steps[k].state;
            assert_eq!(o.points[0], o.points[4], "closed");
            let corners = body.corners_at(z.x, z.y, z.psi);
            assert_eq!(o.points[0], corners[0]);
            let side = |a: (f64, f64), b: (f64, f64)| (a.0 - b.0).hypot(a.1 - b.1);
            assert!((side(o.points[0], o.points[1]) - body.width_m).abs() < 1e-9);
            assert!((side(o.points[1], o.points[2]) - body.length_m()).abs() < 1e-9);
        }
        // Both runs' paths are labelled lines; the road's edges are drawn too.
        assert_eq!(
            chart
                .series
                .iter()
                .filter(|s| s.label == "test car")
                .count(),
            2
        );
        assert!(chart.series.iter().any(|s| s.label == "road boundary"));
    }

    #[test]
    fn a_path_past_the_end_of_the_road_is_drawn_with_the_road_extended() {
        let world = corridor_sim::Scenario::tight_bend().world().unwrap();
        // 250 periods at 10 m/s: 187 m, past the road's 175 m.
        let run = run_on(&world, 250, None);
        let end = run.record.steps.last().unwrap().state;
        let chart = path_chart(&[run], &world);
        let centre = chart
            .series
            .iter()
            .find(|s| s.label == "centre line")
            .expect("the centre line");
        let &(x, y) = centre.points.last().unwrap();
        let s_end = world.road.project(end.x, end.y).s;
        assert!(
            world.road.project(x, y).s >= s_end,
            "the drawn road ends before the path"
        );
    }
}
