//! The paper's set of closed-loop runs and everything written about them — what
//! `corridor reproduce` does.
//!
//! A [`ReproducePlan`] lists the runs (scenario, formulation, comfort weight) and the backend;
//! [`ReproducePlan::paper`] is the paper's set: the double lane change with the comfort weight
//! `a` in [`COMFORT_SWEEP`] and the stop sign, following and obstacle scenarios at `a = 1`,
//! each with both formulations. [`reproduce`] runs a plan and writes into one output
//! directory:
//!
//! - `<stem>.csv` per run ([`RunRecord::to_csv`], stem from [`RunRecord::stem`]);
//! - `summary.json`: an array of [`RunSummary`], one per run, in plan order;
//! - `summary.md`: what each scenario shows, how to read `paper` vs `default`, and the
//!   metrics table ([`summary_markdown`]);
//! - the figures, PNG and SVG ([`crate::figures`]);
//! - with [`VehicleOptions::comparison`] ([`reproduce_with_vehicles`]): `vehicles.md` and `fig_vehicles_*.png/.svg`,
//!   the same scenarios on different vehicles and the model-mismatch runs
//!   ([`crate::vehicles::compare_vehicles`]);
//! - [`MARKER_FILE`], listing the files above (it marks the directory as ours to replace).
//!
//! The output is never half-written: everything goes into a temporary sibling directory,
//! which replaces the output directory only once every file is written. Any error (or a
//! cancellation from the progress callback) removes the temporary directory and leaves the
//! previous output as it was. An existing directory is only replaced when it is empty or
//! carries [`MARKER_FILE`], so a mistyped `--out` cannot delete unrelated files.
//!
//! ```no_run
//! use corridor_backends::Backend;
//! use corridor_experiments::reproduce::{reproduce, ReproducePlan};
//! use std::ops::ControlFlow;
//!
//! // The paper's set, every run cut to 2 s (a quick look); drop `with_max_duration` for the
//! // real thing.
//! let plan = ReproducePlan::paper(Backend::Ipopt).with_max_duration(2.0);
//! let output = reproduce(&plan, "out".as_ref(), &mut |_| ControlFlow::Continue(()))?;
//! println!("{}", output.table);
//! # Ok::<(), corridor_experiments::ReproduceError>(())
//! ```

use crate::error::ReproduceError;
use crate::figures::{self, FigureRun};
use crate::output_dir::OutputTarget;
use crate::scenario_kind::ScenarioKind;
use crate::RunSetup;
use corridor_backends::Backend;
use corridor_models::{KinematicBicycle, Plant};
use corridor_planner::{Formulation, PlannerSettings, TrajectoryPlanner};
use corridor_sim::closed_loop::PLANT_SUBSTEPS;
use corridor_sim::output::{summary_markdown, write_atomic, RunRecord, RunSummary};
use corridor_sim::run::{simulate, SimError};
use corridor_sim::scenario::{RoadSpec, Scenario, World};
use std::collections::BTreeSet;
use std::fmt::Write as _;
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};

/// The comfort weights `a` of the paper's double-lane-change sweep (Figs. 9–10).
pub const COMFORT_SWEEP: [f64; 5] = [0.01, 0.1, 1.0, 10.0, 100.0];

/// Both formulations, in the order they are run and tabulated.
pub fn formulations() -> [Formulation; 2] {
    [Formulation::Paper, Formulation::default()]
}

/// The file that marks a directory as a `reproduce` output (and lists what was written).
pub const MARKER_FILE: &str = ".corridor-reproduce";

/// One closed-loop run of a plan.
#[derive(Clone, Debug, PartialEq)]
pub struct RunSpec {
    /// The scenario (its `duration_s` is the simulated time).
    pub scenario: Scenario,
    /// The planner formulation.
    pub formulation: Formulation,
    /// Comfort weight `a` of the paper's cost (finite, ≥ 0).
    pub comfort_weight: f64,
}

impl RunSpec {
    /// A readable label: `double-lane-change, paper, a = 0.01`.
    pub fn label(&self) -> String {
        format!(
            "{}, {}, a = {}",
            self.scenario.name,
            self.formulation.name(),
            self.comfort_weight
        )
    }

    /// The file-name stem of this run's outputs (the same as [`RunRecord::stem`]).
    pub fn stem(&self) -> String {
        format!(
            "{}_{}_a{}",
            self.scenario.name,
            self.formulation.name(),
            self.comfort_weight
        )
        .replace(['/', ' '], "-")
    }

    /// Number of control periods the run simulates.
    pub fn periods(&self) -> usize {
        (self.scenario.duration_s / PlannerSettings::default().dt()).round() as usize
    }
}

/// The set of runs `reproduce` performs, and the backend they use. A plain value: build the
/// paper's with [`ReproducePlan::paper`], shorten it with [`ReproducePlan::with_max_duration`]
/// or assemble any other list of [`RunSpec`]s.
#[derive(Clone, Debug, PartialEq)]
pub struct ReproducePlan {
    /// The runs, in the order they are run and tabulated.
    pub runs: Vec<RunSpec>,
    /// The backend of every run.
    pub backend: Backend,
}

/// The vehicle side of [`reproduce_with_vehicles`]. The default is what [`reproduce`] does:
/// the paper's car, no comparison.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct VehicleOptions {
    /// The vehicle of every run; `None` is the paper's car (kinematic bicycle, the paper's
    /// parameters).
    pub vehicle: Option<corridor_models::VehicleConfig>,
    /// Also run and write the vehicle comparison ([`crate::vehicles::compare_vehicles`]).
    pub comparison: bool,
    /// Cap on the simulated time of the comparison's runs, s.
    pub comparison_max_duration_s: Option<f64>,
}

impl ReproducePlan {
    /// The paper's set on `backend`: the double lane change for every `a` in
    /// [`COMFORT_SWEEP`] with the `paper` formulation, then the same with `default`; then
    /// stop sign, following and obstacle at `a = 1`, each `paper` then `default`. The
    /// scenarios are the ones shipped in `examples/scenarios/` ([`Scenario::paper`]).
    pub fn paper(backend: Backend) -> Self {
        let scenarios = Scenario::paper();
        let mut runs = Vec::new();
        let lane_change = |s: &&Scenario| matches!(s.road, RoadSpec::DoubleLaneChange { .. });
        for scenario in scenarios.iter().filter(lane_change) {
            for formulation in formulations() {
                for a in COMFORT_SWEEP {
                    runs.push(RunSpec {
                        scenario: scenario.clone(),
                        formulation,
                        comfort_weight: a,
                    });
                }
            }
        }
        for scenario in scenarios.iter().filter(|s| !lane_change(s)) {
            for formulation in formulations() {
                runs.push(RunSpec {
                    scenario: scenario.clone(),
                    formulation,
                    comfort_weight: 1.0,
                });
            }
        }
        Self { runs, backend }
    }

    /// The paper's set followed by the scenarios where the desired speed is out of reach
    /// ([`Scenario::unreachable_speed`]), each with both formulations at `a = 1`: what
    /// `corridor reproduce` runs. `summary.md` tabulates the two groups separately.
    pub fn paper_and_beyond(backend: Backend) -> Self {
        let mut plan = Self::paper(backend);
        for scenario in Scenario::unreachable_speed() {
            for formulation in formulations() {
                plan.runs.push(RunSpec {
                    scenario: scenario.clone(),
                    formulation,
                    comfort_weight: 1.0,
                });
            }
        }
        plan
    }

    /// The same plan with every run's simulated time capped at `seconds` (for quick looks
    /// and tests; the paper's claims need the full durations).
    pub fn with_max_duration(mut self, seconds: f64) -> Self {
        for run in &mut self.runs {
            run.scenario.duration_s = run.scenario.duration_s.min(seconds);
        }
        self
    }

    /// Total control periods over all runs (what the progress reports count).
    pub fn total_periods(&self) -> usize {
        self.runs.iter().map(RunSpec::periods).sum()
    }

    /// Checks the plan before anything runs: at least one run, valid scenarios, finite
    /// non-negative comfort weights, distinct file stems.
    ///
    /// # Errors
    /// [`ReproduceError::InvalidPlan`] or [`ReproduceError::Scenario`].
    pub fn validate(&self) -> Result<(), ReproduceError> {
        if self.runs.is_empty() {
            return Err(ReproduceError::InvalidPlan("the plan has no runs".into()));
        }
        let mut stems = BTreeSet::new();
        for run in &self.runs {
            run.scenario.validate()?;
            if !(run.comfort_weight.is_finite() && run.comfort_weight >= 0.0) {
                return Err(ReproduceError::InvalidPlan(format!(
                    "{}: the comfort weight must be a finite number ≥ 0, got {}",
                    run.label(),
                    run.comfort_weight
                )));
            }
            crate::output_dir::check_file_name(&format!("{}.csv", run.stem()))
                .map_err(|e| ReproduceError::InvalidPlan(format!("{}: {e}", run.label())))?;
            if !stems.insert(run.stem()) {
                return Err(ReproduceError::InvalidPlan(format!(
                    "two runs would write the same file `{}.csv`",
                    run.stem()
                )));
            }
        }
        Ok(())
    }
}

/// What [`reproduce`] reports while it works. Returning [`ControlFlow::Break`] from the
/// callback cancels: the current run finishes, nothing is written, the previous output stays.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ReproduceProgress<'a> {
    /// Run `index` (0-based) of `runs` starts.
    RunStarted {
        /// Index of the run in the plan.
        index: usize,
        /// Number of runs in the plan.
        runs: usize,
        /// Its label ([`RunSpec::label`]).
        label: &'a str,
    },
    /// A control period finished; `done` of `total` periods over the whole plan.
    Period {
        /// Periods done so far, all runs together.
        done: usize,
        /// [`ReproducePlan::total_periods`].
        total: usize,
    },
    /// Every run is done; the files are being written.
    Writing,
}

/// Runs `world` once in closed loop: the kinematic bicycle with the paper's parameters as
/// both the planner's model and the plant ([`PLANT_SUBSTEPS`] RK4 substeps per period),
/// the paper's cost weighting, formulation and deadline of `setup`, on `backend`. `progress` gets `(periods done, periods total)`.
///
/// # Errors
/// [`ReproduceError::Backend`] for a backend that refuses its settings,
/// [`ReproduceError::Settings`] for a bad comfort weight, [`ReproduceError::Run`] when the
/// closed loop fails.
pub fn run_scenario(
    world: &World,
    setup: &RunSetup,
    backend: Backend,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<RunRecord, ReproduceError> {
    let (formulation, comfort_weight) = (setup.formulation, setup.comfort_weight);
    let label = format!(
        "{}, {}, a = {comfort_weight}",
        world.scenario.name,
        formulation.name()
    );
    let settings = setup.settings();
    let solver = backend.build()?;
    let mut planner =
        TrajectoryPlanner::<KinematicBicycle>::new(KinematicBicycle::paper(), settings, solver)
            .map_err(|source| ReproduceError::Settings {
                run: label.clone(),
                source,
            })?;
    let plant =
        Plant::new(KinematicBicycle::paper(), PLANT_SUBSTEPS).map_err(|e| ReproduceError::Run {
            run: label.clone(),
            source: SimError::Plant(e.to_string()),
        })?;
    simulate(
        world,
        &mut planner,
        &plant,
        formulation.name(),
        comfort_weight,
        progress,
    )
    .map_err(|source| ReproduceError::Run { run: label, source })
}

/// What [`reproduce`] produced.
#[derive(Clone, Debug)]
pub struct ReproduceOutput {
    /// The output directory (as given).
    pub dir: PathBuf,
    /// Every run's record, in plan order.
    pub records: Vec<RunRecord>,
    /// The contents of `summary.json`.
    pub summaries: Vec<RunSummary>,
    /// The metrics table (Markdown), as in `summary.md`.
    pub table: String,
    /// The files written, relative to `dir`, sorted.
    pub files: Vec<String>,
}

/// Runs every run of `plan` and writes the outputs (see the [module docs](self)) into `out`,
/// replacing its previous contents only once everything is written.
///
/// # Errors
/// [`ReproduceError`]; on any error the previous contents of `out` are untouched and no
/// temporary directory is left behind.
pub fn reproduce(
    plan: &ReproducePlan,
    out: &Path,
    progress: &mut dyn FnMut(ReproduceProgress<'_>) -> ControlFlow<()>,
) -> Result<ReproduceOutput, ReproduceError> {
    reproduce_with_vehicles(plan, &VehicleOptions::default(), out, progress)
}

/// As [`reproduce`], with every run on `vehicles.vehicle` (default: the paper's car) and, if
/// `vehicles.comparison`, also the vehicle comparison (`vehicles.md`, `fig_vehicles_*`).
///
/// # Errors
/// As [`reproduce`].
pub fn reproduce_with_vehicles(
    plan: &ReproducePlan,
    vehicles: &VehicleOptions,
    out: &Path,
    progress: &mut dyn FnMut(ReproduceProgress<'_>) -> ControlFlow<()>,
) -> Result<ReproduceOutput, ReproduceError> {
    plan.validate()?;
    let target = OutputTarget::new(out, MARKER_FILE, "corridor reproduce")?;
    // Created before the runs, so an unwritable place fails before any work.
    let staging = target.stage()?;
    let worlds = plan
        .runs
        .iter()
        .map(|r| r.scenario.world())
        .collect::<Result<Vec<_>, _>>()?;

    let total = plan.total_periods();
    let mut done = 0;
    let mut records = Vec::with_capacity(plan.runs.len());
    for (index, (run, world)) in plan.runs.iter().zip(&worlds).enumerate() {
        let label = run.label();
        let runs = plan.runs.len();
        if progress(ReproduceProgress::RunStarted {
            index,
            runs,
            label: &label,
        })
        .is_break()
        {
            return Err(ReproduceError::Cancelled);
        }
        let mut cancelled = false;
        let offset = done;
        let mut on_period = |d: usize, _: usize| {
            done = offset + d;
            cancelled |= progress(ReproduceProgress::Period { done, total }).is_break();
        };
        let record = match &vehicles.vehicle {
            None => run_scenario(
                world,
                &RunSetup::reproducible(run.formulation, run.comfort_weight),
                plan.backend,
                &mut on_period,
            )?,
            Some(vehicle) => {
                crate::vehicles::run_vehicle(
                    world,
                    vehicle,
                    &RunSetup::reproducible(run.formulation, run.comfort_weight),
                    plan.backend,
                    &mut on_period,
                )?
                .record
            }
        };
        if cancelled {
            return Err(ReproduceError::Cancelled);
        }
        records.push(record);
    }
    let comparison = if vehicles.comparison {
        let c = crate::vehicles::compare_vehicles(
            plan.backend,
            vehicles.comparison_max_duration_s,
            &mut |_| {},
        )?;
        Some(c)
    } else {
        None
    };
    if progress(ReproduceProgress::Writing).is_break() {
        return Err(ReproduceError::Cancelled);
    }

    let summaries: Vec<RunSummary> = records.iter().map(RunSummary::from).collect();
    let table = grouped_table(&summaries);
    // On an error `staging` is dropped, which removes it.
    let mut files = write_outputs(
        staging.path(),
        plan,
        vehicles,
        &worlds,
        &records,
        &summaries,
        &table,
    )?;
    if let Some(c) = &comparison {
        files.extend(crate::vehicles::write_comparison(c, staging.path())?);
        files.sort();
        let manifest: String = files.iter().map(|f| format!("{f}\n")).collect();
        write_atomic(&staging.path().join(MARKER_FILE), manifest.as_bytes())?;
    }
    staging.commit(&target)?;
    Ok(ReproduceOutput {
        dir: out.to_path_buf(),
        records,
        summaries,
        table,
        files,
    })
}

fn write_outputs(
    dir: &Path,
    plan: &ReproducePlan,
    vehicles: &VehicleOptions,
    worlds: &[World],
    records: &[RunRecord],
    summaries: &[RunSummary],
    table: &str,
) -> Result<Vec<String>, ReproduceError> {
    let mut files = Vec::new();
    for record in records {
        let name = format!("{}.csv", record.stem());
        write_atomic(&dir.join(&name), record.to_csv().as_bytes())?;
        files.push(name);
    }
    let json = serde_json::to_string_pretty(summaries)
        .map_err(|e| std::io::Error::other(format!("summary.json: {e}")))?;
    write_atomic(&dir.join("summary.json"), json.as_bytes())?;
    files.push("summary.json".into());

    let runs: Vec<FigureRun<'_>> = worlds
        .iter()
        .zip(records)
        .map(|(world, record)| FigureRun { world, record })
        .collect();
    let figures = figures::write_figures(&runs, dir)?;
    for base in &figures {
        files.push(format!("{base}.png"));
        files.push(format!("{base}.svg"));
    }
    let md = summary_document(plan, vehicles, worlds, table, &figures);
    write_atomic(&dir.join("summary.md"), md.as_bytes())?;
    files.push("summary.md".into());
    files.sort();
    let manifest: String = files.iter().map(|f| format!("{f}\n")).collect();
    write_atomic(&dir.join(MARKER_FILE), manifest.as_bytes())?;
    Ok(files)
}

/// The metrics table (Markdown): the paper's scenarios, then, under a heading of their own,
/// any others.
fn grouped_table(summaries: &[RunSummary]) -> String {
    let paper: BTreeSet<String> = Scenario::paper().into_iter().map(|s| s.name).collect();
    let (ours, others): (Vec<RunSummary>, Vec<RunSummary>) = summaries
        .iter()
        .cloned()
        .partition(|s| paper.contains(&s.scenario));
    let mut table = String::new();
    for (group, title) in [
        (ours, "The paper's scenarios"),
        (others, "Beyond the paper: the desired speed out of reach"),
    ] {
        if group.is_empty() {
            continue;
        }
        let _ = writeln!(table, "### {title}\n");
        table.push_str(&summary_markdown(&group));
        table.push('\n');
    }
    table
}

/// The text of `summary.md`: what each scenario shows, how to read the two formulations,
/// the table, and the figures.
fn summary_document(
    plan: &ReproducePlan,
    vehicles: &VehicleOptions,
    worlds: &[World],
    table: &str,
    figures: &[String],
) -> String {
    let mut s = String::from("# corridor reproduce: the paper's scenarios in closed loop\n\n");
    let _ = writeln!(
        s,
        "Backend `{}`. Planner: {}, N = 30, \
         dt = 0.075 s, the paper's cost `J = J_accuracy + 1e3 J_speed + a (10 J_jerk + \
         10 J_accel + J_steering)` with comfort weight `a`. Plant: the same model, RK4 with {} \
         substeps per period.\n",
        plan.backend,
        vehicles.vehicle.as_ref().map_or_else(
            || "kinematic bicycle (l_r = 2.10 m, l_f = 2.67 m)".to_string(),
            |v| format!("vehicle `{}` ({})", v.label(), v.model.key())
        ),
        PLANT_SUBSTEPS
    );
    if vehicles.comparison {
        s.push_str("The same scenarios on other vehicles, and model mismatch: `vehicles.md`.\n\n");
    }
    s.push_str("## Scenarios\n\n");
    let mut seen = BTreeSet::new();
    for world in worlds {
        let sc = &world.scenario;
        if !seen.insert(sc.name.clone()) {
            continue;
        }
        let _ = writeln!(
            s,
            "- **{}** ({} s{}): {}.",
            sc.name,
            sc.duration_s,
            if sc.description.is_empty() {
                String::new()
            } else {
                format!("; {}", sc.description)
            },
            ScenarioKind::of(world).what_it_shows()
        );
    }
    s.push_str(
        "\n## Reading `paper` vs `default`\n\n\
         Every scenario is run with both formulations; compare rows with the same scenario \
         and `a`.\n\n\
         - `paper` is section V literally: the speed term `(v_k - v_des,k)²` on |v|, the \
         first control free of the one applied in the previous period, one (warm) start.\n\
         - `default` keeps the paper's problem but (1) charges the jerk and steering-change \
         terms for the step from the previously applied control to `u_0`, so the applied \
         controls do not jump when the plan changes (compare max jerk and steering rate); \
         (2) tracks the longitudinal stage's reference speed instead of the raw desired speed: \
         the fastest speed a careful driver can drive along the corridor within the \
         constraints and the vehicle's limits (`docs/formulation.md`), so lateral motion has \
         no speed deficit to buy back (compare the lateral error behind a lead and at the stop \
         sign: on a straight road it should stay near 0); (3) also solves from guesses to the \
         left and right of a keep-out circle and keeps the best, so the car does not get stuck \
         in front of an obstacle (compare final speed and clearance in the obstacle rows).\n\n\
         Footprint: the `paper` runs keep the paper's convention, `reference-point`: the \
         corridor and the constraints hold the car's reference point, with the scenario's \
         obstacles and gaps grown for it (`point_mass_radius_m`, `point_mass_min_gap_m`). \
         The `default` runs keep the car's `body` (the paper car's outline is ours: 6.67 × \
         1.85 m) inside the corridor and clear of each obstacle's own circle, with gaps from \
         its front bumper. The metrics measure that footprint: corridor violation of the \
         worst corner, gap and stop overshoot from the front bumper, obstacle clearance from \
         the outline to the circle's edge (`reference-point`: from the point to the grown \
         circle's edge).\n\n\
         No planner deadline: every run is a function of its scenario alone, whatever the \
         machine's speed (a planner's default deadline is its control period; the solve \
         times below show how much of it a step used).\n\n\
         ## Metrics\n\n\
         Units are in the column names; `–` means not applicable to the scenario. Jerk and \
         steering rate are those of the applied controls (the first period is measured \
         against a cruising car, `a = 0`, `delta = 0`). Solve times are the wall time of the \
         whole planner step (all starts), in ms; the real-time budget is dt = 75 ms.\n\n",
    );
    s.push_str(table);
    if !figures.is_empty() {
        s.push_str("\n## Figures\n\n");
        for f in figures {
            let _ = writeln!(s, "- `{f}.png` / `{f}.svg`: {}", figures::describe(f));
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A backend of this build (the plans below never run).
    fn backend() -> Backend {
        Backend::all()[0]
    }

    #[test]
    fn the_paper_plan_has_the_sweep_and_both_formulations() {
        let plan = ReproducePlan::paper(backend());
        assert_eq!(plan.runs.len(), 2 * 5 + 3 * 2);
        plan.validate().unwrap();
        let dlc: Vec<_> = plan
            .runs
            .iter()
            .filter(|r| r.scenario.name == "double-lane-change")
            .map(|r| (r.formulation, r.comfort_weight))
            .collect();
        assert_eq!(dlc.len(), 10);
        for f in formulations() {
            for a in COMFORT_SWEEP {
                assert!(dlc.contains(&(f, a)), "{f:?} a = {a}");
            }
        }
        for name in ["stop-sign", "following", "obstacle"] {
            let runs: Vec<_> = plan
                .runs
                .iter()
                .filter(|r| r.scenario.name == name)
                .collect();
            assert_eq!(runs.len(), 2, "{name}");
            assert!(runs.iter().all(|r| r.comfort_weight == 1.0));
            assert_ne!(runs[0].formulation, runs[1].formulation);
        }
    }

    #[test]
    fn shortened_plans_keep_their_runs_and_count_periods() {
        let plan = ReproducePlan::paper(backend()).with_max_duration(1.5);
        assert!(plan.runs.iter().all(|r| r.scenario.duration_s == 1.5));
        assert_eq!(plan.total_periods(), 16 * 20);
    }

    #[test]
    fn bad_plans_are_refused_before_running() {
        // An unknown backend name never becomes a plan; its error lists the known ones.
        let err = ReproduceError::from("nope".parse::<Backend>().unwrap_err());
        assert!(err.to_string().contains(backend().name()), "{err}");
        assert!(err.is_input_error());

        let mut plan = ReproducePlan::paper(backend());
        plan.runs[0].comfort_weight = f64::NAN;
        assert!(matches!(
            plan.validate(),
            Err(ReproduceError::InvalidPlan(_))
        ));

        let mut plan = ReproducePlan::paper(backend());
        plan.runs[1] = plan.runs[0].clone();
        let err = plan.validate().unwrap_err();
        assert!(err.to_string().contains("same file"), "{err}");

        let mut plan = ReproducePlan::paper(backend());
        plan.runs.clear();
        assert!(plan.validate().is_err());
    }

    #[test]
    fn output_targets_refuse_foreign_directories() {
        let base = std::env::temp_dir().join(format!("corridor-target-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&base);
        std::fs::create_dir_all(base.join("foreign")).unwrap();
        std::fs::write(base.join("foreign/notes.txt"), "mine").unwrap();
        std::fs::create_dir_all(base.join("empty")).unwrap();
        std::fs::create_dir_all(base.join("ours")).unwrap();
        std::fs::write(base.join("ours").join(MARKER_FILE), "").unwrap();
        std::fs::write(base.join("file"), "x").unwrap();

        assert!(
            OutputTarget::new(&base.join("absent"), MARKER_FILE, "corridor reproduce")
                .map_err(ReproduceError::from)
                .is_ok()
        );
        assert!(
            OutputTarget::new(&base.join("empty"), MARKER_FILE, "corridor reproduce")
                .map_err(ReproduceError::from)
                .is_ok()
        );
        assert!(
            OutputTarget::new(&base.join("ours"), MARKER_FILE, "corridor reproduce")
                .map_err(ReproduceError::from)
                .is_ok()
        );
        let err = OutputTarget::new(&base.join("foreign"), MARKER_FILE, "corridor reproduce")
            .map_err(ReproduceError::from)
            .err()
            .unwrap();
        assert!(err.to_string().contains("refusing"), "{err}");
        assert!(err.to_string().contains("notes.txt"), "{err}");
        assert!(
            OutputTarget::new(&base.join("file"), MARKER_FILE, "corridor reproduce")
                .map_err(ReproduceError::from)
                .is_err()
        );
        assert!(
            OutputTarget::new(Path::new("/"), MARKER_FILE, "corridor reproduce")
                .map_err(ReproduceError::from)
                .is_err()
        );
        std::fs::remove_dir_all(&base).unwrap();
    }
}
