//! The backends side by side on the paper's scenarios — what `corridor compare` does.
//! Available with features `ipopt` and `sqp` (both default).
//!
//! A [`ComparePlan`] lists the scenarios (the four paper scenarios, [`Scenario::paper`]), the
//! backends ([`BACKENDS`]: `ipopt`, `sqp`, `sqp-rti`), the formulation (default) and the
//! comfort weight (`a = 1`). [`compare`] runs every scenario in closed loop with every backend
//! (the same planner settings, the same plant as `corridor reproduce`) and then, at
//! [`SAMPLED_STEPS`] steps spread evenly over the reference backend's run, solves the stored MPC
//! problem of that step ([`TrajectoryPlanner::last_problem`]: the measured state, the
//! callables' answers and the planner's warm-start guess) once with every backend, from the
//! same guess and without multipliers, and compares the objectives against the reference
//! ([`REFERENCE_BACKEND`], Ipopt). It writes into one output directory:
//!
//! - `compare.json`: the [`CompareReport`];
//! - `compare.md`: the table ([`CompareReport::markdown`]) and what the columns mean;
//! - per scenario `<scenario>_path` and `<scenario>_speed` (PNG and SVG): the closed-loop
//!   paths (with the road boundaries and any keep-out circle) and speeds of the backends;
//! - [`MARKER_FILE`], listing the files (marks the directory as ours to replace).
//!
//! Like `reproduce`, the output is never half-written: everything goes into a temporary sibling
//! directory that replaces the output directory only once every file is written, and only a
//! directory that is absent, empty or a previous `compare` output is replaced.

use crate::output_dir::OutputTarget;
use corridor_backends::{Backend, BackendError};
use corridor_models::{KinematicBicycle, Plant};
use corridor_mpc::{KinematicTranscription, ProblemData};
use corridor_nlp::NlpSolver;
use corridor_planner::{Formulation, PlannerSettings, SettingsError, TrajectoryPlanner};
use corridor_sim::closed_loop::{ClosedLoop, Observer, Period, PLANT_SUBSTEPS};
use corridor_sim::metrics::{Metrics, StepRecord, TimeStats};
use corridor_sim::output::{write_atomic, RunRecord};
use corridor_sim::plot::{write_chart, Chart, PlotError, Series};
use corridor_sim::run::SimError;
use corridor_sim::scenario::{Scenario, ScenarioError, World};
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use thiserror::Error;

/// The backends compared, in table order.
pub const BACKENDS: [Backend; 3] = [Backend::Ipopt, Backend::Sqp, Backend::SqpRti];

/// The backend whose optimal objective the others are measured against.
pub const REFERENCE_BACKEND: Backend = Backend::Ipopt;

/// How many MPC steps per scenario are re-solved by every backend for the objective
/// comparison (fewer when the run has fewer steps).
pub const SAMPLED_STEPS: usize = 20;

/// The file that marks a directory as a `compare` output (and lists what was written).
pub const MARKER_FILE: &str = ".corridor-compare";

/// What [`compare`] runs.
#[derive(Clone, Debug, PartialEq)]
pub struct ComparePlan {
    /// The scenarios (each run for its `duration_s`).
    pub scenarios: Vec<Scenario>,
    /// The backends, in table order; must contain [`REFERENCE_BACKEND`].
    pub backends: Vec<Backend>,
    /// The planner formulation of every run.
    pub formulation: Formulation,
    /// Comfort weight `a` of every run.
    pub comfort_weight: f64,
    /// Steps per scenario re-solved for the objective comparison.
    pub samples: usize,
}

impl ComparePlan {
    /// The four paper scenarios, [`BACKENDS`], the default formulation, `a = 1`,
    /// [`SAMPLED_STEPS`] samples.
    pub fn paper() -> Self {
        Self {
            scenarios: Scenario::paper(),
            backends: BACKENDS.to_vec(),
            formulation: Formulation::default(),
            comfort_weight: 1.0,
            samples: SAMPLED_STEPS,
        }
    }

    /// The same plan with every scenario cut to at most `seconds` of simulated time.
    pub fn with_max_duration(mut self, seconds: f64) -> Self {
        for s in &mut self.scenarios {
            s.duration_s = s.duration_s.min(seconds);
        }
        self
    }

    /// Control periods of one scenario's run.
    fn periods(scenario: &Scenario) -> usize {
        (scenario.duration_s / PlannerSettings::default().dt()).round() as usize
    }

    /// Total control periods over all closed loops (what the progress reports count).
    pub fn total_periods(&self) -> usize {
        self.scenarios.iter().map(Self::periods).sum::<usize>() * self.backends.len()
    }

    /// Checks the plan before anything runs.
    ///
    /// # Errors
    /// [`CompareError::InvalidPlan`] or [`CompareError::Scenario`].
    pub fn validate(&self) -> Result<(), CompareError> {
        if self.scenarios.is_empty() {
            return Err(CompareError::InvalidPlan("no scenarios".into()));
        }
        if self.samples == 0 {
            return Err(CompareError::InvalidPlan(
                "at least one sampled step is needed".into(),
            ));
        }
        if !(self.comfort_weight.is_finite() && self.comfort_weight >= 0.0) {
            return Err(CompareError::InvalidPlan(format!(
                "the comfort weight must be a finite number ≥ 0, got {}",
                self.comfort_weight
            )));
        }
        if !self.backends.contains(&REFERENCE_BACKEND) {
            return Err(CompareError::InvalidPlan(format!(
                "the backends must include the reference `{REFERENCE_BACKEND}`"
            )));
        }
        let mut names = std::collections::BTreeSet::new();
        for s in &self.scenarios {
            s.validate()?;
            if !names.insert(s.name.clone()) {
                return Err(CompareError::InvalidPlan(format!(
                    "scenario `{}` is listed twice",
                    s.name
                )));
            }
        }
        Ok(())
    }
}

/// [`compare`] could not complete. Nothing was written.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum CompareError {
    /// The plan makes no sense.
    #[error("invalid plan: {0}")]
    InvalidPlan(String),
    /// A scenario is invalid.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// A backend refused its settings.
    #[error(transparent)]
    Backend(#[from] BackendError),
    /// The planner refused its settings.
    #[error("invalid planner settings: {0}")]
    Settings(#[from] SettingsError),
    /// A closed-loop run failed.
    #[error("{scenario} on {backend}: {source}")]
    Run {
        /// Scenario name.
        scenario: String,
        /// The backend.
        backend: Backend,
        /// What went wrong.
        #[source]
        source: Box<SimError>,
    },
    /// A sampled problem could not be transcribed or solved (not: solved without converging,
    /// which is recorded).
    #[error("{scenario}, sampled step {step}, {backend}: {message}")]
    Sample {
        /// Scenario name.
        scenario: String,
        /// Step index in the closed loop.
        step: usize,
        /// The backend.
        backend: Backend,
        /// What went wrong.
        message: String,
    },
    /// The output directory cannot be used.
    #[error("output directory {path}: {message}")]
    OutputDirectory {
        /// The directory.
        path: String,
        /// Why it cannot be used.
        message: String,
    },
    /// Writing a file failed.
    #[error("cannot write output: {0}")]
    Io(#[from] std::io::Error),
    /// A figure could not be drawn.
    #[error(transparent)]
    Plot(#[from] PlotError),
}

impl CompareError {
    /// Whether the error is about the input (plan, scenario, backend, output directory).
    pub fn is_input_error(&self) -> bool {
        matches!(
            self,
            CompareError::InvalidPlan(_)
                | CompareError::Scenario(_)
                | CompareError::Backend(_)
                | CompareError::Settings(_)
                | CompareError::OutputDirectory { .. }
        )
    }
}

/// Median, mean and maximum of the solver iterations per closed-loop step.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct IterationStats {
    /// Median.
    pub median: f64,
    /// Mean.
    pub mean: f64,
    /// Maximum.
    pub max: usize,
}

/// Median and maximum of the objective's relative difference against the reference over the
/// sampled steps where both solves succeeded.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct DifferenceStats {
    /// Median relative difference.
    pub median: f64,
    /// Largest relative difference.
    pub max: f64,
    /// Sampled steps compared (both solves reported success).
    pub compared: usize,
    /// Sampled steps on which this backend did not report success.
    pub failed: usize,
    /// The largest signed gap [`SampleSolve::objective_gap`] (positive: worse than the
    /// reference; 0 when none was compared).
    #[serde(default)]
    pub worst_gap: f64,
}

/// One backend's closed loop on one scenario.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BackendRun {
    /// Backend name.
    pub backend: String,
    /// The closed-loop metrics (as `corridor reproduce`; `solve_time_ms` there is the whole
    /// planner step, every start included).
    pub metrics: Metrics,
    /// Time inside the backend per step (every start), ms.
    pub solver_time_ms: TimeStats,
    /// Solver iterations per step (every start; RTI: QPs).
    pub iterations: IterationStats,
    /// Objective against the reference on the sampled steps (`None` for the reference).
    pub objective_difference: Option<DifferenceStats>,
    /// How many of the sampled solutions passed the second-order test.
    #[serde(default)]
    pub second_order: SecondOrderStats,
}

/// How often a backend's sampled solutions are verified second-order points
/// ([`verify_point`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct SecondOrderStats {
    /// Solutions that passed the test.
    pub verified: usize,
    /// Solutions tested (successful solves; none without the `sqp` feature).
    pub tested: usize,
}

/// One backend's solve of a sampled problem.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SampleSolve {
    /// Backend name.
    pub backend: String,
    /// The solver status ([`SolveStatus::label`](corridor_nlp::SolveStatus::label): `solved`,
    /// `acceptable`, `step_taken`, `maxiterations`, …).
    pub status: String,
    /// Whether the backend delivered its point: `Solved` or `Acceptable`, or a real-time
    /// iteration's `StepTaken`.
    pub success: bool,
    /// Objective at the returned point.
    pub objective: f64,
    /// Iterations.
    pub iterations: usize,
    /// Wall time of the solve, ms.
    pub solve_time_ms: f64,
    /// `|f - f_ref| / max(1, |f|, |f_ref|)` against the reference's objective, when both
    /// succeeded.
    pub relative_difference: Option<f64>,
    /// `(f - f_ref) / max(1, |f|, |f_ref|)`: the signed objective gap to the reference
    /// (positive: this backend's point is worse), when both succeeded.
    #[serde(default)]
    pub objective_gap: Option<f64>,
    /// Whether the returned point passed the second-order test ([`verify_point`]; `None`:
    /// not tested, the solve was not successful or the build has no `sqp` feature).
    #[serde(default)]
    pub second_order: Option<bool>,
}

/// One sampled MPC step and every backend's solve of it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SampleResult {
    /// Step index in the reference backend's closed loop.
    pub step: usize,
    /// Its time, s.
    pub t: f64,
    /// The solves, in the plan's backend order.
    pub solves: Vec<SampleSolve>,
}

/// Every backend on one scenario.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ScenarioComparison {
    /// Scenario name.
    pub scenario: String,
    /// Simulated time, s.
    pub duration_s: f64,
    /// The closed loops, in the plan's backend order.
    pub runs: Vec<BackendRun>,
    /// The sampled steps.
    pub samples: Vec<SampleResult>,
}

/// What `compare.json` holds.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CompareReport {
    /// Formulation name.
    pub formulation: String,
    /// Comfort weight `a`.
    pub comfort_weight: f64,
    /// The reference backend of the objective comparison.
    pub reference: String,
    /// One entry per scenario.
    pub scenarios: Vec<ScenarioComparison>,
}

/// What [`compare`] reports while it works.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum CompareProgress<'a> {
    /// A closed loop starts.
    RunStarted {
        /// Scenario name.
        scenario: &'a str,
        /// The backend.
        backend: Backend,
    },
    /// A control period finished; `done` of `total` over every closed loop.
    Period {
        /// Periods done.
        done: usize,
        /// [`ComparePlan::total_periods`].
        total: usize,
    },
    /// The sampled problems of a scenario are being solved.
    Sampling {
        /// Scenario name.
        scenario: &'a str,
    },
    /// The files are being written.
    Writing,
}

/// One closed loop of [`closed_loop`]: the record, the backend's own time per step, and the
/// stored problems of the requested steps.
#[derive(Clone, Debug)]
pub struct SampledRun {
    /// What the run recorded (as [`corridor_sim::simulate`]).
    pub record: RunRecord,
    /// Time inside the backend per step (every start), ms.
    pub solver_time_ms: Vec<f64>,
    /// `(step, problem)` for every requested step that was reached.
    pub problems: Vec<(usize, ProblemData)>,
}

/// The planner for a comparison run: the kinematic bicycle with the paper's parameters, the
/// paper's weighting with `comfort_weight`, `formulation`, on `backend`.
///
/// # Errors
/// [`CompareError::Backend`] or [`CompareError::Settings`].
pub fn planner(
    backend: Backend,
    formulation: Formulation,
    comfort_weight: f64,
) -> Result<TrajectoryPlanner<KinematicBicycle>, CompareError> {
    // Solvers are compared on the same problems: no deadline cuts a slow one short.
    let settings = crate::RunSetup::reproducible(formulation, comfort_weight).settings();
    let solver = backend.build()?;
    Ok(TrajectoryPlanner::new(
        KinematicBicycle::paper(),
        settings,
        solver,
    )?)
}

/// Watches a comparison run: the backend's own time per step and the stored problems of
/// the requested steps.
struct Sampler<'a> {
    sample_steps: &'a [usize],
    solver_time_ms: Vec<f64>,
    problems: Vec<(usize, ProblemData)>,
}

impl<const NS: usize> Observer<KinematicBicycle, NS, KinematicBicycle> for Sampler<'_> {
    fn period(&mut self, period: &Period<'_>, planner: &TrajectoryPlanner<KinematicBicycle, NS>) {
        if self.sample_steps.contains(&period.index) {
            self.problems
                .push((period.index, planner.last_problem().clone()));
        }
        let d = &period.plan.diagnostics;
        self.solver_time_ms.push(d.solve_time.as_secs_f64() * 1e3);
    }
}

/// Runs `world` in closed loop with `planner` (plant: the paper's car, [`PLANT_SUBSTEPS`] RK4
/// substeps per period), like [`corridor_sim::simulate`], and keeps the stored MPC problem of every
/// step in `sample_steps`. `comfort_weight` is only recorded.
///
/// # Errors
/// [`SimError`] when the planner refuses its input.
pub fn closed_loop(
    world: &World,
    planner: &mut TrajectoryPlanner<KinematicBicycle>,
    comfort_weight: f64,
    sample_steps: &[usize],
    progress: &mut dyn FnMut(usize, usize),
) -> Result<SampledRun, SimError> {
    let plant = Plant::new(KinematicBicycle::paper(), PLANT_SUBSTEPS)
        .map_err(|e| SimError::Plant(e.to_string()))?;
    let formulation = planner.settings().formulation.name();
    let mut sampler = Sampler {
        sample_steps,
        solver_time_ms: Vec::new(),
        problems: Vec::new(),
    };
    let record = ClosedLoop::new(world, planner, &plant)
        .recorded_as(formulation, comfort_weight)
        .run(&mut sampler, progress)?;
    Ok(SampledRun {
        record,
        solver_time_ms: sampler.solver_time_ms,
        problems: sampler.problems,
    })
}

/// `samples` step indices spread evenly over `periods` steps (fewer if there are fewer steps).
pub fn sample_steps(periods: usize, samples: usize) -> Vec<usize> {
    let mut v: Vec<usize> = (0..samples.min(periods))
        .map(|i| i * periods / samples.min(periods))
        .collect();
    v.dedup();
    v
}

/// `|a - b| / max(1, |a|, |b|)`.
pub fn relative_difference(a: f64, b: f64) -> f64 {
    (a - b).abs() / 1f64.max(a.abs()).max(b.abs())
}

/// Solves a stored MPC problem (the paper's car) with a freshly built `backend`, from the
/// problem's own initial guess and without multipliers.
///
/// # Errors
/// A message when the problem cannot be transcribed or the solve cannot run.
pub fn solve_problem(data: &ProblemData, backend: Backend) -> Result<SampleSolve, String> {
    let mut nlp =
        KinematicTranscription::new(KinematicBicycle::paper(), data).map_err(|e| e.to_string())?;
    let mut solver = backend.build().map_err(|e| e.to_string())?;
    let started = std::time::Instant::now();
    let sol = solver.solve(&mut nlp, None).map_err(|e| e.to_string())?;
    let solve_time_ms = started.elapsed().as_secs_f64() * 1e3;
    let second_order = if sol.status.delivered() {
        verify_point(&mut nlp, &sol)?
    } else {
        None
    };
    Ok(SampleSolve {
        backend: backend.to_string(),
        status: sol.status.label(),
        success: sol.status.delivered(),
        objective: sol.objective,
        iterations: sol.iterations,
        solve_time_ms,
        relative_difference: None,
        objective_gap: None,
        second_order,
    })
}

/// Whether `sol` is a verified second-order point of `nlp`: the Lagrangian's Hessian has no
/// eigenvalue below `-1e-8 max(1, max_i |H_ii|)` on the null space of the active constraints
/// (`corridor_sqp::second_order`, the same test full SQP runs). `None` without the `sqp`
/// feature.
///
/// # Errors
/// A message when an evaluation fails.
#[cfg(feature = "sqp")]
pub fn verify_point(
    nlp: &mut dyn corridor_nlp::Nlp,
    sol: &corridor_nlp::Solution,
) -> Result<Option<bool>, String> {
    corridor_sqp::verify_second_order(nlp, sol)
        .map(|v| Some(v.is_verified()))
        .map_err(|e| e.to_string())
}

/// Whether `sol` is a verified second-order point of `nlp`: `None`, the test needs the `sqp`
/// feature.
///
/// # Errors
/// Never.
#[cfg(not(feature = "sqp"))]
pub fn verify_point(
    _nlp: &mut dyn corridor_nlp::Nlp,
    _sol: &corridor_nlp::Solution,
) -> Result<Option<bool>, String> {
    Ok(None)
}

/// Every backend's solve of the stored problem of `step`, with the relative differences
/// against the reference filled in.
///
/// # Errors
/// [`CompareError::Sample`].
pub fn compare_problem(
    scenario: &str,
    step: usize,
    t: f64,
    data: &ProblemData,
    backends: &[Backend],
) -> Result<SampleResult, CompareError> {
    let mut solves = Vec::with_capacity(backends.len());
    for &b in backends {
        let solve = solve_problem(data, b).map_err(|message| CompareError::Sample {
            scenario: scenario.to_string(),
            step,
            backend: b,
            message,
        })?;
        solves.push(solve);
    }
    let reference = solves
        .iter()
        .find(|s| s.backend == REFERENCE_BACKEND.name() && s.success)
        .map(|s| s.objective);
    for s in &mut solves {
        if s.backend != REFERENCE_BACKEND.name() && s.success {
            s.relative_difference = reference.map(|f| relative_difference(s.objective, f));
            s.objective_gap =
                reference.map(|f| (s.objective - f) / 1f64.max(s.objective.abs()).max(f.abs()));
        }
    }
    Ok(SampleResult { step, t, solves })
}

fn iteration_stats(steps: &[StepRecord]) -> IterationStats {
    if steps.is_empty() {
        return IterationStats::default();
    }
    let mut v: Vec<usize> = steps.iter().map(|s| s.iterations).collect();
    v.sort_unstable();
    let n = v.len();
    let median = if n % 2 == 1 {
        v[n / 2] as f64
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2]) as f64
    };
    IterationStats {
        median,
        mean: v.iter().sum::<usize>() as f64 / n as f64,
        max: v[n - 1],
    }
}

fn second_order_stats(samples: &[SampleResult], backend: &str) -> SecondOrderStats {
    let tested: Vec<bool> = samples
        .iter()
        .filter_map(|s| s.solves.iter().find(|x| x.backend == backend))
        .filter_map(|s| s.second_order)
        .collect();
    SecondOrderStats {
        verified: tested.iter().filter(|&&v| v).count(),
        tested: tested.len(),
    }
}

fn difference_stats(samples: &[SampleResult], backend: &str) -> Option<DifferenceStats> {
    if backend == REFERENCE_BACKEND.name() {
        return None;
    }
    let mine: Vec<&SampleSolve> = samples
        .iter()
        .filter_map(|s| s.solves.iter().find(|x| x.backend == backend))
        .collect();
    let mut d: Vec<f64> = mine.iter().filter_map(|s| s.relative_difference).collect();
    d.sort_by(f64::total_cmp);
    let failed = mine.iter().filter(|s| !s.success).count();
    let worst_gap = mine
        .iter()
        .filter_map(|s| s.objective_gap)
        .fold(None, |acc: Option<f64>, g| {
            Some(acc.map_or(g, |a| a.max(g)))
        })
        .unwrap_or(0.0);
    let stats = TimeStats::of(&d);
    Some(DifferenceStats {
        median: stats.median,
        max: stats.max,
        compared: d.len(),
        failed,
        worst_gap,
    })
}

/// What [`compare`] produced.
#[derive(Clone, Debug)]
pub struct CompareOutput {
    /// The output directory (as given).
    pub dir: PathBuf,
    /// The report (`compare.json`).
    pub report: CompareReport,
    /// The closed-loop records, per scenario in the plan's backend order.
    pub records: Vec<Vec<RunRecord>>,
    /// The files written, relative to `dir`, sorted.
    pub files: Vec<String>,
}

/// Runs the plan and writes the outputs (see the [module docs](self)) into `out`.
///
/// # Errors
/// [`CompareError`]; on any error the previous contents of `out` are untouched and no temporary
/// directory is left behind.
pub fn compare(
    plan: &ComparePlan,
    out: &Path,
    progress: &mut dyn FnMut(CompareProgress<'_>),
) -> Result<CompareOutput, CompareError> {
    plan.validate()?;
    let target = OutputTarget::new(out, MARKER_FILE, "corridor compare")?;
    // Created before the runs, so an unwritable place fails before any work.
    let staging = target.stage()?;
    let worlds = plan
        .scenarios
        .iter()
        .map(Scenario::world)
        .collect::<Result<Vec<_>, _>>()?;
    let total = plan.total_periods();
    let mut done = 0;
    let mut scenarios = Vec::new();
    let mut records = Vec::new();
    for world in &worlds {
        let name = world.scenario.name.clone();
        let periods = ComparePlan::periods(&world.scenario);
        let wanted = sample_steps(periods, plan.samples);
        let mut loops = Vec::new();
        for &backend in &plan.backends {
            progress(CompareProgress::RunStarted {
                scenario: &name,
                backend,
            });
            let mut p = planner(backend, plan.formulation, plan.comfort_weight)?;
            let offset = done;
            let sampled: &[usize] = if backend == REFERENCE_BACKEND {
                &wanted
            } else {
                &[]
            };
            let cl = closed_loop(world, &mut p, plan.comfort_weight, sampled, &mut |d, _| {
                done = offset + d;
                progress(CompareProgress::Period { done, total });
            })
            .map_err(|source| CompareError::Run {
                scenario: name.clone(),
                backend,
                source: Box::new(source),
            })?;
            loops.push(cl);
        }
        progress(CompareProgress::Sampling { scenario: &name });
        let reference = loops
            .iter()
            .find(|l| l.record.backend == REFERENCE_BACKEND.name())
            .expect("validated: the reference is among the backends");
        let dt = reference.record.dt;
        let samples = reference
            .problems
            .iter()
            .map(|(step, data)| {
                compare_problem(&name, *step, *step as f64 * dt, data, &plan.backends)
            })
            .collect::<Result<Vec<_>, _>>()?;
        let runs = loops
            .iter()
            .map(|l| BackendRun {
                backend: l.record.backend.clone(),
                metrics: l.record.metrics.clone(),
                solver_time_ms: TimeStats::of(&l.solver_time_ms),
                iterations: iteration_stats(&l.record.steps),
                objective_difference: difference_stats(&samples, &l.record.backend),
                second_order: second_order_stats(&samples, &l.record.backend),
            })
            .collect();
        scenarios.push(ScenarioComparison {
            scenario: name,
            duration_s: world.scenario.duration_s,
            runs,
            samples,
        });
        records.push(loops.into_iter().map(|l| l.record).collect::<Vec<_>>());
    }
    progress(CompareProgress::Writing);
    let report = CompareReport {
        formulation: plan.formulation.name().to_string(),
        comfort_weight: plan.comfort_weight,
        reference: REFERENCE_BACKEND.to_string(),
        scenarios,
    };
    let files = write_outputs(staging.path(), &report, &worlds, &records)?;
    staging.commit(&target)?;
    Ok(CompareOutput {
        dir: out.to_path_buf(),
        report,
        records,
        files,
    })
}

fn fmt_opt(v: Option<f64>, digits: usize) -> String {
    v.map_or("–".into(), |v| format!("{v:.digits$}"))
}

impl CompareReport {
    /// The comparison table (Markdown): one row per scenario and backend.
    pub fn markdown(&self) -> String {
        let mut s = String::from(
            "| scenario | backend | max lat. err (m) | corridor viol. (m) | stop overshoot (m) \
             | min gap (m) | min clearance (m) | final speed (m/s) | fallbacks \
             | step ms (median / p99 / max) | solver ms (median) | iterations (median / mean / max) \
             | objective rel. diff. vs ipopt (median / max, n) | verified 2nd-order points (sampled) |\n\
             |---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n",
        );
        for sc in &self.scenarios {
            for r in &sc.runs {
                let m = &r.metrics;
                let diff = match &r.objective_difference {
                    None => "reference".to_string(),
                    Some(d) => format!(
                        "{:.1e} / {:.1e}, {}; worst gap {:+.1e}{}",
                        d.median,
                        d.max,
                        d.compared,
                        d.worst_gap,
                        if d.failed > 0 {
                            format!(" ({} not successful)", d.failed)
                        } else {
                            String::new()
                        }
                    ),
                };
                let second = if r.second_order.tested > 0 {
                    format!("{} / {}", r.second_order.verified, r.second_order.tested)
                } else {
                    "–".to_string()
                };
                let _ = writeln!(
                    s,
                    "| {} | {} | {:.4} | {:.4} | {} | {} | {} | {:.3} | {} | {:.2} / {:.2} / {:.2} | {:.2} | {} / {:.2} / {} | {} | {} |",
                    sc.scenario,
                    r.backend,
                    m.max_lateral_error_m,
                    m.max_corridor_violation_m,
                    fmt_opt(m.stop_overshoot_m, 4),
                    fmt_opt(m.min_gap_m, 4),
                    fmt_opt(m.min_obstacle_clearance_m, 4),
                    m.final_speed_mps,
                    m.fallbacks,
                    m.solve_time_ms.median,
                    m.solve_time_ms.p99,
                    m.solve_time_ms.max,
                    r.solver_time_ms.median,
                    r.iterations.median,
                    r.iterations.mean,
                    r.iterations.max,
                    diff,
                    second
                );
            }
        }
        s
    }

    /// The text of `compare.md`.
    pub fn document(&self, figures: &[String]) -> String {
        let mut s = String::from("# corridor compare: Ipopt, full SQP and RTI side by side\n\n");
        let _ = writeln!(
            s,
            "Formulation `{}`, comfort weight a = {}, N = 30, dt = 0.075 s; plant: the same \
             kinematic bicycle, RK4 with {PLANT_SUBSTEPS} substeps per period. Every scenario is \
             driven in closed loop by each backend.\n",
            self.formulation, self.comfort_weight
        );
        s.push_str(
            "- *step ms*: wall time of the whole planner step (problem building, every start of \
             the multi-start, fallback); *solver ms*: time inside the backend.\n\
             - *iterations*: per step, every start together (Ipopt and SQP iterations; RTI: one \
             QP per start).\n\
             - *objective rel. diff.*: at up to 20 steps spread over Ipopt's closed loop, the \
             stored MPC problem of that step (measured state, callables' answers, warm-start \
             guess) is solved once by every backend from the same guess without multipliers; \
             `|f - f_ipopt| / max(1, |f|, |f_ipopt|)` over the steps where both reported \
             success, and the worst signed gap `(f - f_ipopt) / max(1, |f|, |f_ipopt|)` \
             (positive: a worse point than Ipopt's). For RTI this is the objective after its \
             single QP step from that guess (not a converged value).\n\
             - *verified 2nd-order points*: of the successful solves of those sampled problems, \
             how many returned a point where the Lagrangian's Hessian has no eigenvalue below \
             `-1e-8 max(1, max |H_ii|)` on the null space of the active constraints (the test \
             of `corridor_sqp::second_order`, run on every backend's point).\n\
             - RTI's plans are the QP's controls rolled out through the model from the measured \
             state, accepted only if that rollout keeps every constraint (see \
             `docs/architecture.md`, SQP backend).\n\n",
        );
        s.push_str(&self.markdown());
        if !figures.is_empty() {
            s.push_str("\n## Figures\n\n");
            for f in figures {
                let what = if f.ends_with("_path") {
                    "closed-loop paths of the backends, road boundaries, keep-out circles"
                } else {
                    "closed-loop speed of the backends vs time"
                };
                let _ = writeln!(s, "- `{f}.png` / `{f}.svg`: {what}");
            }
        }
        s
    }
}

fn path_chart(world: &World, records: &[RunRecord]) -> Chart {
    let paths: Vec<Vec<(f64, f64)>> = records
        .iter()
        .map(|r| {
            r.steps
                .iter()
                .map(|s| (s.state.x, s.state.y))
                .chain(std::iter::once((r.final_state.x, r.final_state.y)))
                .collect()
        })
        .collect();
    let (lo, hi) =
        paths
            .iter()
            .flatten()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &(x, y)| {
                let s = world.road.project(x, y).s;
                (lo.min(s), hi.max(s))
            });
    let (mut left, mut right) = (Vec::new(), Vec::new());
    for p in world
        .road
        .points()
        .iter()
        .filter(|p| p.s >= lo - 5.0 && p.s <= hi + 5.0)
    {
        let (sn, cs) = p.heading.sin_cos();
        left.push((p.x - sn * p.left, p.y + cs * p.left));
        right.push((p.x + sn * p.right, p.y - cs * p.right));
    }
    let mut series = vec![
        Series::new("road boundary", left, 7),
        Series::new("", right, 7),
    ];
    for (i, (r, p)) in records.iter().zip(paths).enumerate() {
        let s = Series::new(r.backend.clone(), p, i);
        series.push(if i > 0 { s.dashed() } else { s });
    }
    Chart {
        title: format!(
            "{}: closed-loop paths (axes not to scale)",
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
        ..Chart::default()
    }
}

fn speed_chart(world: &World, records: &[RunRecord]) -> Chart {
    let series = records
        .iter()
        .enumerate()
        .map(|(i, r)| {
            let points: Vec<(f64, f64)> = r
                .steps
                .iter()
                .map(|s| (s.t, s.state.v))
                .chain(r.steps.last().map(|l| (l.t + r.dt, r.final_state.v)))
                .collect();
            let s = Series::new(r.backend.clone(), points, i);
            if i > 0 {
                s.dashed()
            } else {
                s
            }
        })
        .collect();
    Chart {
        title: format!("{}: speed", world.scenario.name),
        x_label: "t (s)".into(),
        y_label: "v (m/s)".into(),
        series,
        ..Chart::default()
    }
}

fn write_outputs(
    dir: &Path,
    report: &CompareReport,
    worlds: &[World],
    records: &[Vec<RunRecord>],
) -> Result<Vec<String>, CompareError> {
    let mut files = Vec::new();
    let mut figures = Vec::new();
    for (world, recs) in worlds.iter().zip(records) {
        let stem = world.scenario.name.replace(['/', ' '], "-");
        for (suffix, chart) in [
            ("path", path_chart(world, recs)),
            ("speed", speed_chart(world, recs)),
        ] {
            let base = format!("{stem}_{suffix}");
            write_chart(&chart, &dir.join(&base))?;
            files.push(format!("{base}.png"));
            files.push(format!("{base}.svg"));
            figures.push(base);
        }
    }
    let json = serde_json::to_string_pretty(report)
        .map_err(|e| std::io::Error::other(format!("compare.json: {e}")))?;
    write_atomic(&dir.join("compare.json"), json.as_bytes())?;
    files.push("compare.json".into());
    write_atomic(
        &dir.join("compare.md"),
        report.document(&figures).as_bytes(),
    )?;
    files.push("compare.md".into());
    files.sort();
    let manifest: String = files.iter().map(|f| format!("{f}\n")).collect();
    write_atomic(&dir.join(MARKER_FILE), manifest.as_bytes())?;
    Ok(files)
}

impl From<crate::output_dir::OutputDirError> for CompareError {
    fn from(e: crate::output_dir::OutputDirError) -> Self {
        match e.into_parts() {
            Ok((path, message)) => CompareError::OutputDirectory { path, message },
            Err(e) => CompareError::Io(e),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sampled_steps_are_spread_and_distinct() {
        let s = sample_steps(160, 20);
        assert_eq!(s.len(), 20);
        assert_eq!((s[0], s[19]), (0, 152));
        assert!(s.windows(2).all(|w| w[0] < w[1]));
        assert_eq!(sample_steps(13, 20), (0..13).collect::<Vec<_>>());
        assert!(sample_steps(0, 20).is_empty());
    }

    #[test]
    fn plans_are_checked() {
        let plan = ComparePlan::paper();
        assert_eq!(plan.scenarios.len(), 4);
        let mut p = plan.clone();
        p.backends = vec![Backend::Sqp];
        assert!(matches!(p.validate(), Err(CompareError::InvalidPlan(_))));
        // An unknown backend name never becomes a plan; its error names it.
        let err = CompareError::from("nonesuch".parse::<Backend>().unwrap_err());
        assert!(err.is_input_error() && err.to_string().contains("nonesuch"));
        let mut p = plan.clone();
        p.samples = 0;
        assert!(p.validate().is_err());
        let mut p = plan;
        p.backends = vec![Backend::Ipopt];
        p.scenarios.push(p.scenarios[0].clone());
        assert!(p.validate().unwrap_err().to_string().contains("twice"));
    }

    #[test]
    fn relative_differences() {
        assert_eq!(relative_difference(2.0, 2.0), 0.0);
        assert!((relative_difference(101.0, 100.0) - 1.0 / 101.0).abs() < 1e-15);
        assert!((relative_difference(0.5, 0.25) - 0.25).abs() < 1e-15);
    }
}
