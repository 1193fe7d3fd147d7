//! Measuring the planner: where the time of an MPC solve goes, warm versus cold starts, and
//! how the per-step time grows with the horizon.
//!
//! [`TimedSolver`] wraps any backend and, around each solve, wraps the problem in a
//! [`TimedNlp`] that forwards every call and adds up the wall time spent in our evaluations
//! (objective, gradient, constraints, Jacobian, Hessian, separately). The counters live in a
//! shared [`EvalTimer`] that is read after a run, so the planner itself is measured unchanged.
//!
//! [`run_bench`] drives the double lane change (comfort weight `a = 1`) in closed loop with
//! warm starts (the planner as it is) and cold starts (the planner's previous solution
//! forgotten before every step), and the first seconds of it for several horizons, and
//! returns a [`BenchReport`] (Markdown via [`BenchReport::markdown`], JSON via serde).
//!
//! ```no_run
//! use corridor_backends::Backend;
//! use corridor_experiments::bench::{run_bench, BenchConfig};
//! let report = run_bench(&BenchConfig::full(Backend::Ipopt), &mut |_, _| {})?;
//! println!("{}", report.markdown());
//! # Ok::<(), corridor_experiments::bench::BenchError>(())
//! ```

use corridor_api::Control;
use corridor_backends::{Backend, BackendError};
use corridor_models::{KinematicBicycle, Plant};
use corridor_mpc::PAPER_DT;
use corridor_nlp::{
    EvalHook, Evaluation, Hooked, Multipliers, Nlp, NlpSolver, Solution, SolverError, SolverKind,
};
use corridor_planner::{
    Deadline, Formulation, GradedHorizon, Horizon, PlannerSettings, SettingsError,
    TrajectoryPlanner,
};
use corridor_sim::closed_loop::{ClosedLoop, Observer, Period, PLANT_SUBSTEPS};
use corridor_sim::metrics::TimeStats;
use corridor_sim::run::SimError;
use corridor_sim::scenario::{Scenario, World};
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;
use std::sync::{Arc, Mutex, PoisonError};
use std::time::{Duration, Instant};
use thiserror::Error;

/// Calls to one kind of evaluation and the wall time they took.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct EvalCount {
    /// Number of calls.
    pub calls: u64,
    /// Total wall time of those calls.
    pub time: Duration,
}

impl EvalCount {
    fn add(&mut self, other: &EvalCount) {
        self.calls += other.calls;
        self.time += other.time;
    }
}

/// Wall time spent in each kind of evaluation of an [`Nlp`].
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct EvalTimes {
    /// [`Nlp::objective`].
    pub objective: EvalCount,
    /// [`Nlp::objective_gradient`].
    pub gradient: EvalCount,
    /// [`Nlp::constraints`].
    pub constraints: EvalCount,
    /// [`Nlp::jacobian_values`].
    pub jacobian: EvalCount,
    /// [`Nlp::hessian_values`].
    pub hessian: EvalCount,
}

impl EvalTimes {
    /// Time in all five evaluations together.
    pub fn total(&self) -> Duration {
        self.kinds().iter().map(|(_, c)| c.time).sum()
    }

    /// The five counts with their names (`objective`, `gradient`, `constraints`, `jacobian`,
    /// `hessian`), in that order.
    pub fn kinds(&self) -> [(&'static str, EvalCount); 5] {
        [
            ("objective", self.objective),
            ("gradient", self.gradient),
            ("constraints", self.constraints),
            ("jacobian", self.jacobian),
            ("hessian", self.hessian),
        ]
    }

    fn add(&mut self, other: &EvalTimes) {
        self.objective.add(&other.objective);
        self.gradient.add(&other.gradient);
        self.constraints.add(&other.constraints);
        self.jacobian.add(&other.jacobian);
        self.hessian.add(&other.hessian);
    }
}

/// What a [`TimedSolver`] has measured so far.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct SolveTimes {
    /// Number of solves (including those that returned an error).
    pub solves: u64,
    /// Wall time inside the wrapped backend's `solve`, summed.
    pub solve_time: Duration,
    /// Wall time inside the problem's evaluations during those solves.
    pub evals: EvalTimes,
}

impl SolveTimes {
    /// The share of the solve time spent in our evaluations (`0` when nothing was solved).
    pub fn eval_share(&self) -> f64 {
        let solve = self.solve_time.as_secs_f64();
        if solve > 0.0 {
            self.evals.total().as_secs_f64() / solve
        } else {
            0.0
        }
    }
}

/// The shared counters of a [`TimedSolver`]: clone it before handing the solver away (e.g. to a
/// planner) and read it after the run.
#[derive(Clone, Debug, Default)]
pub struct EvalTimer {
    inner: Arc<Mutex<SolveTimes>>,
}

impl EvalTimer {
    /// What was measured so far.
    pub fn snapshot(&self) -> SolveTimes {
        *self.inner.lock().unwrap_or_else(PoisonError::into_inner)
    }

    /// What was measured so far, and zeroes the counters.
    pub fn take(&self) -> SolveTimes {
        std::mem::take(&mut *self.inner.lock().unwrap_or_else(PoisonError::into_inner))
    }

    fn record(&self, solve_time: Duration, evals: &EvalTimes) {
        let mut t = self.inner.lock().unwrap_or_else(PoisonError::into_inner);
        t.solves += 1;
        t.solve_time += solve_time;
        t.evals.add(evals);
    }
}

/// An [`Nlp`] that forwards every call to the wrapped problem and adds the wall time of each
/// evaluation to its [`EvalTimes`] (the hook; read it as `timed.hook`). Sizes, bounds, start
/// point and patterns are forwarded untimed.
pub type TimedNlp<'a> = Hooked<&'a mut dyn Nlp, EvalTimes>;

impl EvalHook for EvalTimes {
    fn after(&mut self, what: Evaluation, elapsed: Duration) {
        let count = match what {
            Evaluation::Objective => &mut self.objective,
            Evaluation::Gradient => &mut self.gradient,
            Evaluation::Constraints => &mut self.constraints,
            Evaluation::Jacobian => &mut self.jacobian,
            Evaluation::Hessian => &mut self.hessian,
        };
        count.time += elapsed;
        count.calls += 1;
    }
}

/// A backend wrapper that measures every solve of the wrapped backend: its wall time, and
/// through [`TimedNlp`] the time spent in the problem's evaluations. Results go to the
/// [`EvalTimer`] returned by [`TimedSolver::new`].
pub struct TimedSolver {
    inner: Box<dyn NlpSolver + Send>,
    timer: EvalTimer,
}

impl std::fmt::Debug for TimedSolver {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("TimedSolver")
            .field("backend", &self.inner.name())
            .field("timer", &self.timer)
            .finish()
    }
}

impl TimedSolver {
    /// Wraps `inner`; the returned timer reads the measurements.
    pub fn new(inner: Box<dyn NlpSolver + Send>) -> (Self, EvalTimer) {
        let timer = EvalTimer::default();
        (
            Self {
                inner,
                timer: timer.clone(),
            },
            timer,
        )
    }

    /// Runs `solve` on the inner backend with `nlp`'s evaluations timed, and records the
    /// solve's wall time and evaluation times.
    fn timed<R>(
        &mut self,
        nlp: &mut dyn Nlp,
        solve: impl FnOnce(&mut (dyn NlpSolver + Send), &mut TimedNlp<'_>) -> R,
    ) -> R {
        let mut timed: TimedNlp<'_> = Hooked::new(nlp, EvalTimes::default());
        let started = Instant::now();
        let result = solve(&mut *self.inner, &mut timed);
        let elapsed = started.elapsed();
        self.timer.record(elapsed, &timed.hook);
        result
    }
}

impl NlpSolver for TimedSolver {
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
        self.timed(nlp, |inner, timed| inner.solve(timed, warm))
    }

    fn solve_into(
        &mut self,
        nlp: &mut dyn Nlp,
        warm: Option<&Multipliers>,
        out: &mut Solution,
    ) -> Result<(), SolverError> {
        self.timed(nlp, |inner, timed| inner.solve_into(timed, warm, out))
    }
}

/// The scenario every benchmark drives.
pub const BENCH_SCENARIO: &str = "double-lane-change";

/// Comfort weight `a` of the benchmark's cost (the paper's weighting).
pub const BENCH_COMFORT_WEIGHT: f64 = 1.0;

/// The horizons of the full horizon-scaling run.
pub const BENCH_HORIZONS: [usize; 5] = [10, 20, 30, 50, 100];

/// How each MPC problem of a closed loop starts.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum StartMode {
    /// The planner as it is: the previous solution shifted by one step, primal and multipliers.
    Warm,
    /// Before every step the planner forgets its previous solution ([`TrajectoryPlanner::reset`]),
    /// so every problem starts from the cold guess (the corridor's centre line) without
    /// multipliers. The applied control is handed back
    /// ([`TrajectoryPlanner::set_applied_control`]), so the problem solved is the same as warm.
    Cold,
}

impl StartMode {
    /// `"warm"` or `"cold"`.
    pub fn name(self) -> &'static str {
        match self {
            StartMode::Warm => "warm",
            StartMode::Cold => "cold",
        }
    }
}

/// What [`run_bench`] measures.
#[derive(Clone, Debug, PartialEq)]
pub struct BenchConfig {
    /// The backend.
    pub backend: Backend,
    /// Planner formulation.
    pub formulation: Formulation,
    /// Closed loops per mode (and per horizon); statistics pool every step of every loop.
    pub repeats: usize,
    /// Simulated time of each warm/cold closed loop, s (at most the scenario's 12 s).
    pub dlc_duration_s: f64,
    /// Horizons `N` of the scaling run (each at `dt` = 0.075 s, warm).
    pub horizons: Vec<usize>,
    /// Simulated time of each horizon-scaling closed loop, s.
    pub horizon_duration_s: f64,
    /// Planner steps run and discarded before measuring (loads and warms the backend).
    pub warmup_steps: usize,
    /// Simulated time of each closed loop through the scenarios whose desired speed is out
    /// of reach ([`Scenario::unreachable_speed`]), s; `None` (the full benchmark): each
    /// scenario's own duration.
    pub out_of_reach_duration_s: Option<f64>,
}

impl BenchConfig {
    /// The full benchmark: 3 repeats, the whole 12 s double lane change, N = 10, 20, 30, 50,
    /// 100 over its first 4 s.
    pub fn full(backend: Backend) -> Self {
        Self {
            backend,
            formulation: Formulation::default(),
            repeats: 3,
            dlc_duration_s: 12.0,
            horizons: BENCH_HORIZONS.to_vec(),
            horizon_duration_s: 4.0,
            warmup_steps: 10,
            out_of_reach_duration_s: None,
        }
    }

    /// A quick look (seconds, not a measurement): 1 s runs, N = 10 and 30.
    pub fn quick(backend: Backend) -> Self {
        Self {
            dlc_duration_s: 1.0,
            horizons: vec![10, 30],
            horizon_duration_s: 1.0,
            warmup_steps: 2,
            out_of_reach_duration_s: Some(1.0),
            ..Self::full(backend)
        }
    }

    /// With `repeats` closed loops per mode and horizon.
    pub fn with_repeats(mut self, repeats: usize) -> Self {
        self.repeats = repeats;
        self
    }

    /// With a formulation.
    pub fn with_formulation(mut self, formulation: Formulation) -> Self {
        self.formulation = formulation;
        self
    }

    /// Checks the configuration.
    ///
    /// # Errors
    /// [`BenchError::Invalid`] naming the bad field.
    pub fn validate(&self) -> Result<(), BenchError> {
        if self.repeats == 0 {
            return Err(BenchError::Invalid("repeats must be at least 1".into()));
        }
        for (name, v) in [
            ("dlc_duration_s", self.dlc_duration_s),
            ("horizon_duration_s", self.horizon_duration_s),
            (
                "out_of_reach_duration_s",
                self.out_of_reach_duration_s.unwrap_or(PAPER_DT),
            ),
        ] {
            if !(v.is_finite() && v >= PAPER_DT) {
                return Err(BenchError::Invalid(format!(
                    "{name} must be at least one control period ({PAPER_DT} s), got {v}"
                )));
            }
        }
        if let Some(n) = self.horizons.iter().find(|&&n| n == 0 || n > 10_000) {
            return Err(BenchError::Invalid(format!(
                "horizons must be in 1..=10000, got {n}"
            )));
        }
        Ok(())
    }
}

/// A benchmark could not run.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum BenchError {
    /// The backend refused its settings.
    #[error(transparent)]
    Backend(#[from] BackendError),
    /// A bad configuration value.
    #[error("invalid benchmark settings: {0}")]
    Invalid(String),
    /// The planner refused its settings for a loop.
    #[error("{run}: invalid planner settings: {source}")]
    Settings {
        /// Which loop (mode and horizon).
        run: String,
        /// The setting refused.
        #[source]
        source: SettingsError,
    },
    /// A closed loop failed (the planner refused its input; a fallback plan is not a failure).
    #[error("{run}: {source}")]
    Run {
        /// Which loop (mode and horizon).
        run: String,
        /// What failed.
        #[source]
        source: SimError,
    },
}

impl BenchError {
    /// Whether the error is the caller's (bad backend or configuration) rather than a failed run.
    pub fn is_input_error(&self) -> bool {
        matches!(
            self,
            BenchError::Backend(_) | BenchError::Invalid(_) | BenchError::Settings { .. }
        )
    }
}

/// One evaluation kind's share of a mode's solves.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EvalKindStats {
    /// `objective`, `gradient`, `constraints`, `jacobian` or `hessian`.
    pub name: String,
    /// Calls per solve (mean).
    pub calls_per_solve: f64,
    /// Wall time per call (mean), µs.
    pub us_per_call: f64,
    /// This kind's time over the total solve time.
    pub share_of_solve: f64,
}

/// Statistics of one mode (warm or cold) at one horizon, pooled over every step of every
/// closed loop.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ModeStats {
    /// Warm or cold.
    pub mode: StartMode,
    /// Horizon `N`.
    pub horizon: usize,
    /// Closed loops pooled.
    pub runs: usize,
    /// Planner steps pooled.
    pub steps: usize,
    /// Backend solves (one per step here: the double lane change has no keep-out circle).
    pub solves: u64,
    /// Steps that applied a fallback plan.
    pub fallbacks: usize,
    /// Per-step solver time (the planner's `Diagnostics::solve_time`), ms.
    pub solve_time_ms: TimeStats,
    /// Per-step wall time of the whole planner step (problem building + solve), ms.
    pub step_time_ms: TimeStats,
    /// Steps whose whole planner step took longer than the control period (`dt`): each would
    /// have missed a real-time deadline.
    pub steps_over_period: usize,
    /// Median per-step solver time of each closed loop, ms (the run-to-run spread).
    pub solve_time_median_per_run_ms: Vec<f64>,
    /// Median solver iterations per step.
    pub iterations_median: f64,
    /// Mean solver iterations per step.
    pub iterations_mean: f64,
    /// Wall time in our evaluations per solve (mean), ms.
    pub eval_ms_per_solve: f64,
    /// Time in our evaluations over time inside the backend's `solve` (all solves together).
    pub eval_share: f64,
    /// Sum over the five kinds of the mean time per call: one full evaluation set
    /// (f, ∇f, g, Jacobian, Hessian), µs.
    pub eval_set_us: f64,
    /// Per evaluation kind.
    pub evals: Vec<EvalKindStats>,
}

/// Warm against cold starts on the same closed loop, measured in the same process.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct WarmColdComparison {
    /// Warm starts.
    pub warm: ModeStats,
    /// Cold starts.
    pub cold: ModeStats,
    /// Cold median per-step solve time over warm.
    pub cold_over_warm_solve_median: f64,
    /// Cold mean iterations over warm.
    pub cold_over_warm_iterations_mean: f64,
}

/// Everything [`run_bench`] measured.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BenchReport {
    /// Scenario name.
    pub scenario: String,
    /// Backend name.
    pub backend: String,
    /// Planner formulation.
    pub formulation: String,
    /// Comfort weight `a`.
    pub comfort_weight: f64,
    /// Control period and horizon step, s.
    pub dt: f64,
    /// Closed loops per mode and horizon.
    pub repeats: usize,
    /// Simulated time of each warm/cold loop, s.
    pub dlc_duration_s: f64,
    /// Simulated time of each horizon-scaling loop, s.
    pub horizon_duration_s: f64,
    /// Planner steps discarded before measuring.
    pub warmup_steps: usize,
    /// Warm against cold at N = 30.
    pub warm_cold: WarmColdComparison,
    /// Warm, per horizon.
    pub horizons: Vec<ModeStats>,
    /// Warm, N = 30, per scenario whose desired speed is out of reach.
    pub out_of_reach: Vec<ScenarioStats>,
    /// N = 30 uniform against the 5 s graded grid, per scenario ([`bench_grids`]).
    #[serde(default)]
    pub grids: Vec<GridStats>,
}

/// The per-step statistics of one scenario's closed loops.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ScenarioStats {
    /// Scenario name.
    pub scenario: String,
    /// Its steps, pooled over the loops.
    pub stats: ModeStats,
}

/// One planner step's measurements.
#[derive(Clone, Copy, Debug)]
struct StepSample {
    solve_ms: f64,
    step_ms: f64,
    iterations: usize,
    fallback: bool,
}

/// The samples of every closed loop of one mode and horizon.
#[derive(Debug)]
struct Samples {
    mode: StartMode,
    horizon: usize,
    runs: Vec<Vec<StepSample>>,
    times: SolveTimes,
}

impl Samples {
    fn new(mode: StartMode, horizon: usize) -> Self {
        Self {
            mode,
            horizon,
            runs: Vec::new(),
            times: SolveTimes::default(),
        }
    }

    fn stats(&self) -> ModeStats {
        let all: Vec<&StepSample> = self.runs.iter().flatten().collect();
        let solve: Vec<f64> = all.iter().map(|s| s.solve_ms).collect();
        let step: Vec<f64> = all.iter().map(|s| s.step_ms).collect();
        let iterations: Vec<f64> = all.iter().map(|s| s.iterations as f64).collect();
        let t = &self.times;
        let solves = t.solves.max(1) as f64;
        let solve_s = t.solve_time.as_secs_f64();
        let evals = t
            .evals
            .kinds()
            .iter()
            .map(|(name, c)| EvalKindStats {
                name: name.to_string(),
                calls_per_solve: c.calls as f64 / solves,
                us_per_call: if c.calls > 0 {
                    c.time.as_secs_f64() * 1e6 / c.calls as f64
                } else {
                    0.0
                },
                share_of_solve: if solve_s > 0.0 {
                    c.time.as_secs_f64() / solve_s
                } else {
                    0.0
                },
            })
            .collect::<Vec<_>>();
        ModeStats {
            mode: self.mode,
            horizon: self.horizon,
            runs: self.runs.len(),
            steps: all.len(),
            solves: t.solves,
            fallbacks: all.iter().filter(|s| s.fallback).count(),
            solve_time_ms: TimeStats::of(&solve),
            step_time_ms: TimeStats::of(&step),
            steps_over_period: step.iter().filter(|&&ms| ms > PAPER_DT * 1e3).count(),
            solve_time_median_per_run_ms: self
                .runs
                .iter()
                .map(|r| TimeStats::of(&r.iter().map(|s| s.solve_ms).collect::<Vec<_>>()).median)
                .collect(),
            iterations_median: TimeStats::of(&iterations).median,
            iterations_mean: iterations.iter().sum::<f64>() / iterations.len().max(1) as f64,
            eval_ms_per_solve: t.evals.total().as_secs_f64() * 1e3 / solves,
            eval_share: t.eval_share(),
            eval_set_us: evals.iter().map(|e| e.us_per_call).sum(),
            evals,
        }
    }
}

fn bench_world() -> Result<World, BenchError> {
    let scenario = Scenario::paper_named(BENCH_SCENARIO).ok_or_else(|| BenchError::Run {
        run: BENCH_SCENARIO.into(),
        source: SimError::Plant("the shipped scenario is missing".into()),
    })?;
    scenario.world().map_err(|e| BenchError::Run {
        run: BENCH_SCENARIO.into(),
        source: SimError::Scenario(e),
    })
}

/// Watches a benchmark loop: each step's times, iterations and fallback, and in
/// [`StartMode::Cold`] makes the planner forget its previous solution before every step
/// (but not the control it applied).
struct StepSampler {
    mode: StartMode,
    /// The control applied in the last period.
    applied: Option<Control>,
    steps: Vec<StepSample>,
}

impl Observer<KinematicBicycle, 6, KinematicBicycle> for StepSampler {
    fn before_step(&mut self, _: usize, planner: &mut TrajectoryPlanner<KinematicBicycle>) {
        if let (StartMode::Cold, Some(control)) = (self.mode, self.applied) {
            planner.reset();
            planner.set_applied_control(control);
        }
    }

    fn period(&mut self, period: &Period<'_>, _: &TrajectoryPlanner<KinematicBicycle>) {
        let d = &period.plan.diagnostics;
        self.steps.push(StepSample {
            solve_ms: d.solve_time.as_secs_f64() * 1e3,
            step_ms: d.step_time.as_secs_f64() * 1e3,
            iterations: d.iterations,
            fallback: d.status.is_fallback(),
        });
        self.applied = Some(period.plan.control);
    }
}

/// Runs one closed loop of `periods` control periods on `world` and adds its steps to
/// `samples` (the measurements of a warm-up loop are thrown away by passing `None`).
fn closed_loop(
    world: &World,
    config: &BenchConfig,
    horizon: Horizon,
    mode: StartMode,
    periods: usize,
    samples: Option<&mut Samples>,
    progress: &mut dyn FnMut(),
) -> Result<(), BenchError> {
    let label = format!("{} closed loop, {}", mode.name(), grid_name(&horizon));
    let settings = PlannerSettings::default()
        .with_comfort_weight(BENCH_COMFORT_WEIGHT)
        .with_formulation(config.formulation)
        .with_time_horizon(horizon)
        // A benchmark measures how long steps take: none is cut short.
        .with_deadline(Deadline::Off);
    let (solver, timer) = TimedSolver::new(config.backend.build()?);
    let mut planner = TrajectoryPlanner::<KinematicBicycle>::new(
        KinematicBicycle::paper(),
        settings,
        Box::new(solver),
    )
    .map_err(|source| BenchError::Settings {
        run: label.clone(),
        source,
    })?;
    let plant =
        Plant::new(KinematicBicycle::paper(), PLANT_SUBSTEPS).map_err(|e| BenchError::Run {
            run: label.clone(),
            source: SimError::Plant(e.to_string()),
        })?;
    let mut sampler = StepSampler {
        mode,
        applied: None,
        steps: Vec::with_capacity(periods),
    };
    ClosedLoop::new(world, &mut planner, &plant)
        .with_periods(periods)
        .run(&mut sampler, &mut |_, _| progress())
        .map_err(|source| BenchError::Run {
            run: label.clone(),
            source,
        })?;
    let steps = sampler.steps;
    if let Some(samples) = samples {
        let times = timer.take();
        samples.times.solves += times.solves;
        samples.times.solve_time += times.solve_time;
        samples.times.evals.add(&times.evals);
        samples.runs.push(steps);
    }
    Ok(())
}

fn periods(duration_s: f64) -> usize {
    ((duration_s / PAPER_DT).round() as usize).max(1)
}

impl BenchConfig {
    /// Planner steps [`bench_grids`] takes.
    fn grid_steps(&self) -> usize {
        let out_of_reach = Scenario::unreachable_speed().first().map_or(0, |s| {
            periods(self.out_of_reach_duration_s.unwrap_or(s.duration_s))
        });
        bench_grid_horizons().len() * (periods(self.horizon_duration_s) + out_of_reach)
    }

    /// Planner steps [`run_bench`] takes, warm-up included (for a progress bar).
    pub fn total_steps(&self) -> usize {
        let out_of_reach: usize = Scenario::unreachable_speed()
            .iter()
            .map(|s| periods(self.out_of_reach_duration_s.unwrap_or(s.duration_s)))
            .sum();
        self.warmup_steps
            + self.repeats
                * (2 * periods(self.dlc_duration_s)
                    + self.horizons.len() * periods(self.horizon_duration_s)
                    + out_of_reach
                    + self.grid_steps())
    }
}

/// Warm against cold starts on the double lane change (`a = 1`, N = 30): `config.repeats`
/// closed loops of `config.dlc_duration_s` per mode, the modes interleaved (warm, cold, warm,
/// cold, …) so that a drifting machine affects both alike. `progress` is called after every
/// planner step.
///
/// # Errors
/// [`BenchError`] for a bad configuration or a failed closed loop.
pub fn bench_double_lane_change(
    config: &BenchConfig,
    progress: &mut dyn FnMut(),
) -> Result<WarmColdComparison, BenchError> {
    config.validate()?;
    let world = bench_world()?;
    let horizon = corridor_mpc::PAPER_HORIZON;
    let n = periods(config.dlc_duration_s);
    let mut warm = Samples::new(StartMode::Warm, horizon);
    let mut cold = Samples::new(StartMode::Cold, horizon);
    for _ in 0..config.repeats {
        closed_loop(
            &world,
            config,
            uniform(horizon),
            StartMode::Warm,
            n,
            Some(&mut warm),
            progress,
        )?;
        closed_loop(
            &world,
            config,
            uniform(horizon),
            StartMode::Cold,
            n,
            Some(&mut cold),
            progress,
        )?;
    }
    let (warm, cold) = (warm.stats(), cold.stats());
    let ratio = |a: f64, b: f64| if b > 0.0 { a / b } else { f64::NAN };
    Ok(WarmColdComparison {
        cold_over_warm_solve_median: ratio(cold.solve_time_ms.median, warm.solve_time_ms.median),
        cold_over_warm_iterations_mean: ratio(cold.iterations_mean, warm.iterations_mean),
        warm,
        cold,
    })
}

/// The pooled statistics of `config.repeats` warm closed loops of `periods` periods on `world`
/// with horizon `horizon`.
fn warm_stats(
    world: &World,
    config: &BenchConfig,
    horizon: Horizon,
    periods: usize,
    progress: &mut dyn FnMut(),
) -> Result<ModeStats, BenchError> {
    let mut samples = Samples::new(StartMode::Warm, horizon.steps());
    for _ in 0..config.repeats {
        let mode = StartMode::Warm;
        closed_loop(
            world,
            config,
            horizon,
            mode,
            periods,
            Some(&mut samples),
            progress,
        )?;
    }
    Ok(samples.stats())
}

/// Per-step time against the horizon: for each `N` in `config.horizons` (dt = 0.075 s), warm,
/// `config.repeats` closed loops over the first `config.horizon_duration_s` of the double lane
/// change.
///
/// # Errors
/// [`BenchError`] for a bad configuration or a failed closed loop.
pub fn bench_horizons(
    config: &BenchConfig,
    progress: &mut dyn FnMut(),
) -> Result<Vec<ModeStats>, BenchError> {
    config.validate()?;
    let world = bench_world()?;
    let n = periods(config.horizon_duration_s);
    let mut out = Vec::with_capacity(config.horizons.len());
    for &horizon in &config.horizons {
        out.push(warm_stats(&world, config, uniform(horizon), n, progress)?);
    }
    Ok(out)
}

/// Per-step times where the desired speed is out of reach (a braking or much slower lead,
/// stop-and-go, on a straight and in a bend: [`Scenario::unreachable_speed`]): for each,
/// `config.repeats` warm closed loops (N = 30) of `config.out_of_reach_duration_s` or the
/// scenario's duration. These are the steps where the longitudinal stage and the lead
/// constraints are active.
///
/// # Errors
/// [`BenchError`] for a bad configuration or a failed closed loop.
pub fn bench_out_of_reach(
    config: &BenchConfig,
    progress: &mut dyn FnMut(),
) -> Result<Vec<ScenarioStats>, BenchError> {
    config.validate()?;
    let horizon = corridor_mpc::PAPER_HORIZON;
    let mut out = Vec::new();
    for scenario in Scenario::unreachable_speed() {
        let world = scenario.world().map_err(|e| BenchError::Run {
            run: scenario.name.clone(),
            source: SimError::Scenario(e),
        })?;
        let n = periods(
            config
                .out_of_reach_duration_s
                .unwrap_or(scenario.duration_s),
        );
        out.push(ScenarioStats {
            scenario: scenario.name,
            stats: warm_stats(&world, config, uniform(horizon), n, progress)?,
        });
    }
    Ok(out)
}

/// The whole benchmark: `config.warmup_steps` discarded steps, then
/// [`bench_double_lane_change`], [`bench_horizons`] and [`bench_out_of_reach`]. `progress`
/// gets `(steps done, total)`.
///
/// # Errors
/// [`BenchError`] for a bad configuration or a failed closed loop.
pub fn run_bench(
    config: &BenchConfig,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<BenchReport, BenchError> {
    config.validate()?;
    let world = bench_world()?;
    let total = config.total_steps();
    let mut done = 0;
    let mut tick = || {
        done += 1;
        progress(done, total);
    };
    if config.warmup_steps > 0 {
        let horizon = corridor_mpc::PAPER_HORIZON;
        closed_loop(
            &world,
            config,
            uniform(horizon),
            StartMode::Warm,
            config.warmup_steps,
            None,
            &mut tick,
        )?;
    }
    let warm_cold = bench_double_lane_change(config, &mut tick)?;
    let horizons = bench_horizons(config, &mut tick)?;
    let out_of_reach = bench_out_of_reach(config, &mut tick)?;
    let grids = bench_grids(config, &mut tick)?;
    Ok(BenchReport {
        scenario: BENCH_SCENARIO.into(),
        backend: config.backend.to_string(),
        formulation: config.formulation.name().into(),
        comfort_weight: BENCH_COMFORT_WEIGHT,
        dt: PAPER_DT,
        repeats: config.repeats,
        dlc_duration_s: config.dlc_duration_s,
        horizon_duration_s: config.horizon_duration_s,
        warmup_steps: config.warmup_steps,
        warm_cold,
        horizons,
        out_of_reach,
        grids,
    })
}

/// The paper's uniform horizon of `steps` stages of 0.075 s.
fn uniform(steps: usize) -> Horizon {
    Horizon::Uniform {
        steps,
        dt_s: PAPER_DT,
    }
}

/// The grids [`bench_grids`] compares: N = 30 uniform (2.25 s) and the 5 s graded grid.
fn bench_grid_horizons() -> [Horizon; 2] {
    [
        uniform(corridor_mpc::PAPER_HORIZON),
        Horizon::Graded(GradedHorizon::FIVE_SECONDS),
    ]
}

/// A grid's short name in reports.
fn grid_name(h: &Horizon) -> String {
    match h {
        Horizon::Uniform { steps, dt_s } => format!("N = {steps} uniform ({dt_s} s)"),
        Horizon::Graded(g) => format!(
            "{} s graded (N = {}, {} x {} s first)",
            g.lookahead_s, g.steps, g.fine_steps, g.fine_dt_s
        ),
    }
}

/// The scenarios of [`bench_grids`]: the double lane change (its first
/// `config.horizon_duration_s`) and the first out-of-reach scenario.
fn grid_worlds(config: &BenchConfig) -> Result<Vec<(World, usize)>, BenchError> {
    let mut out = vec![(bench_world()?, periods(config.horizon_duration_s))];
    if let Some(scenario) = Scenario::unreachable_speed().into_iter().next() {
        let n = periods(
            config
                .out_of_reach_duration_s
                .unwrap_or(scenario.duration_s),
        );
        let world = scenario.world().map_err(|e| BenchError::Run {
            run: scenario.name.clone(),
            source: SimError::Scenario(e),
        })?;
        out.push((world, n));
    }
    Ok(out)
}

/// Per-step cost of N = 30 uniform against the 5 s graded grid: `config.repeats` warm closed
/// loops of each on the double lane change and on one out-of-reach scenario.
///
/// # Errors
/// [`BenchError`] for a bad configuration or a failed closed loop.
pub fn bench_grids(
    config: &BenchConfig,
    progress: &mut dyn FnMut(),
) -> Result<Vec<GridStats>, BenchError> {
    config.validate()?;
    let mut out = Vec::new();
    for (world, n) in grid_worlds(config)? {
        for horizon in bench_grid_horizons() {
            out.push(GridStats {
                scenario: world.scenario.name.clone(),
                grid: grid_name(&horizon),
                lookahead_s: horizon.lookahead_s(),
                stats: warm_stats(&world, config, horizon, n, progress)?,
            });
        }
    }
    Ok(out)
}

/// The per-step statistics of one scenario on one time grid.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GridStats {
    /// Scenario name.
    pub scenario: String,
    /// The grid, in words.
    pub grid: String,
    /// The time the horizon spans, s.
    pub lookahead_s: f64,
    /// Its steps, pooled over the loops.
    pub stats: ModeStats,
}

impl GridStats {
    /// The row's cells of the time-grid table, Markdown, without the outer bars: scenario,
    /// grid, lookahead (s), steps, fallbacks, step ms median / p99 / max, iterations median
    /// and mean.
    pub fn markdown_cells(&self) -> String {
        let m = &self.stats;
        format!(
            "{} | {} | {:.2} | {} | {} | {:.3} | {:.3} | {:.3} | {:.1} | {:.2}",
            self.scenario,
            self.grid,
            self.lookahead_s,
            m.steps,
            m.fallbacks,
            m.step_time_ms.median,
            m.step_time_ms.p99,
            m.step_time_ms.max,
            m.iterations_median,
            m.iterations_mean
        )
    }
}

impl BenchReport {
    /// The report as Markdown: warm/cold table, evaluation breakdown, horizon scaling.
    pub fn markdown(&self) -> String {
        let mut md = String::new();
        let wc = &self.warm_cold;
        let _ = writeln!(
            md,
            "## {} — warm vs cold starts (a = {}, {} formulation, {}, N = {}, dt = {} s)\n",
            self.scenario,
            self.comfort_weight,
            self.formulation,
            self.backend,
            wc.warm.horizon,
            self.dt
        );
        let _ = writeln!(
            md,
            "{} closed loop(s) of {} s per mode in one process, modes interleaved, after {} \
             discarded warm-up step(s). Solve = time in the backend per step; eval share = time \
             in our evaluations / time in the backend.\n",
            self.repeats, self.dlc_duration_s, self.warmup_steps
        );
        md.push_str(
            "| mode | steps | fallbacks | solve ms median | solve ms p99 | solve ms max | \
             step ms median | steps over dt | iterations median | iterations mean | \
             eval ms / solve | eval share |\n|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n",
        );
        for m in [&wc.warm, &wc.cold] {
            let _ = writeln!(
                md,
                "| {} | {} | {} | {:.3} | {:.3} | {:.3} | {:.3} | {} | {:.1} | {:.2} | {:.3} | {:.3} |",
                m.mode.name(),
                m.steps,
                m.fallbacks,
                m.solve_time_ms.median,
                m.solve_time_ms.p99,
                m.solve_time_ms.max,
                m.step_time_ms.median,
                m.steps_over_period,
                m.iterations_median,
                m.iterations_mean,
                m.eval_ms_per_solve,
                m.eval_share
            );
        }
        let per_run = |m: &ModeStats| {
            m.solve_time_median_per_run_ms
                .iter()
                .map(|v| format!("{v:.3}"))
                .collect::<Vec<_>>()
                .join(", ")
        };
        let _ = writeln!(
            md,
            "\ncold / warm: median solve time × {:.2}, mean iterations × {:.2}. Median solve ms \
             per loop: warm [{}], cold [{}].\n",
            wc.cold_over_warm_solve_median,
            wc.cold_over_warm_iterations_mean,
            per_run(&wc.warm),
            per_run(&wc.cold)
        );
        md.push_str(
            "| evaluation | warm calls / solve | warm µs / call | warm % of solve | cold calls / solve \
             | cold µs / call | cold % of solve |\n|---|---:|---:|---:|---:|---:|---:|\n",
        );
        for (w, c) in wc.warm.evals.iter().zip(&wc.cold.evals) {
            let _ = writeln!(
                md,
                "| {} | {:.1} | {:.2} | {:.3} | {:.1} | {:.2} | {:.3} |",
                w.name,
                w.calls_per_solve,
                w.us_per_call,
                100.0 * w.share_of_solve,
                c.calls_per_solve,
                c.us_per_call,
                100.0 * c.share_of_solve
            );
        }
        let _ = writeln!(
            md,
            "\n## Horizon scaling (warm, first {} s, {} loop(s) per N)\n",
            self.horizon_duration_s, self.repeats
        );
        md.push_str(
            "| N | steps | fallbacks | solve ms median | step ms median | iterations median | \
             iterations mean | eval ms / solve | eval share | µs / evaluation set |\n\
             |---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n",
        );
        for m in &self.horizons {
            let _ = writeln!(
                md,
                "| {} | {} | {} | {:.3} | {:.3} | {:.1} | {:.2} | {:.3} | {:.3} | {:.1} |",
                m.horizon,
                m.steps,
                m.fallbacks,
                m.solve_time_ms.median,
                m.step_time_ms.median,
                m.iterations_median,
                m.iterations_mean,
                m.eval_ms_per_solve,
                m.eval_share,
                m.eval_set_us
            );
        }
        self.out_of_reach_markdown(&mut md);
        self.grids_markdown(&mut md);
        md
    }

    fn grids_markdown(&self, md: &mut String) {
        if self.grids.is_empty() {
            return;
        }
        let _ = writeln!(
            md,
            "\n## Time grids: N = 30 uniform against the 5 s graded grid (warm, {} loop(s) each)\n",
            self.repeats
        );
        md.push_str(
            "| scenario | grid | lookahead s | steps | fallbacks | step ms median | step ms p99 | \
             step ms max | iterations median | iterations mean |\n\
             |---|---|---:|---:|---:|---:|---:|---:|---:|---:|\n",
        );
        for run in &self.grids {
            let _ = writeln!(md, "| {} |", run.markdown_cells());
        }
    }

    fn out_of_reach_markdown(&self, md: &mut String) {
        let _ = writeln!(
            md,
            "\n## The desired speed out of reach (warm, N = 30, {} loop(s) per scenario)\n",
            self.repeats
        );
        md.push_str(
            "| scenario | steps | fallbacks | step ms median | step ms p99 | step ms max | \
             steps over dt | iterations median |\n|---|---:|---:|---:|---:|---:|---:|---:|\n",
        );
        for run in &self.out_of_reach {
            let m = &run.stats;
            let _ = writeln!(
                md,
                "| {} | {} | {} | {:.3} | {:.3} | {:.3} | {} | {:.1} |",
                run.scenario,
                m.steps,
                m.fallbacks,
                m.step_time_ms.median,
                m.step_time_ms.p99,
                m.step_time_ms.max,
                m.steps_over_period,
                m.iterations_median
            );
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use corridor_nlp::{EvalError, SolveStatus, SparsityPattern};

    /// `min sum (x_i - 1)²` with no constraints; every evaluation sleeps so time is visible.
    struct Slow {
        pattern: SparsityPattern,
        hess: SparsityPattern,
    }

    impl Slow {
        fn new() -> Self {
            Self {
                pattern: SparsityPattern::empty(0, 2),
                hess: SparsityPattern::try_new_lower(2, vec![0, 1], vec![0, 1]).unwrap(),
            }
        }
    }

    fn nap() {
        std::thread::sleep(Duration::from_millis(2));
    }

    impl Nlp for Slow {
        fn num_variables(&self) -> usize {
            2
        }
        fn num_constraints(&self) -> usize {
            0
        }
        fn variable_bounds(&self, lower: &mut [f64], upper: &mut [f64]) {
            lower.fill(f64::NEG_INFINITY);
            upper.fill(f64::INFINITY);
        }
        fn constraint_bounds(&self, _: &mut [f64], _: &mut [f64]) {}
        fn initial_point(&self, x: &mut [f64]) {
            x.fill(0.0);
        }
        fn objective(&mut self, x: &[f64]) -> Result<f64, EvalError> {
            nap();
            Ok(x.iter().map(|v| (v - 1.0).powi(2)).sum())
        }
        fn objective_gradient(&mut self, x: &[f64], grad: &mut [f64]) -> Result<(), EvalError> {
            nap();
            for (g, v) in grad.iter_mut().zip(x) {
                *g = 2.0 * (v - 1.0);
            }
            Ok(())
        }
        fn constraints(&mut self, _: &[f64], _: &mut [f64]) -> Result<(), EvalError> {
            nap();
            Ok(())
        }
        fn jacobian_pattern(&self) -> &SparsityPattern {
            &self.pattern
        }
        fn jacobian_values(&mut self, _: &[f64], _: &mut [f64]) -> Result<(), EvalError> {
            Err(EvalError::new("jacobian", "not needed"))
        }
        fn hessian_pattern(&self) -> &SparsityPattern {
            &self.hess
        }
        fn hessian_values(
            &mut self,
            _: &[f64],
            sigma: f64,
            _: &[f64],
            values: &mut [f64],
        ) -> Result<(), EvalError> {
            nap();
            values.fill(2.0 * sigma);
            Ok(())
        }
    }

    /// One Newton step plus an objective check: 2 objectives, 1 gradient, 1 constraints,
    /// 1 Hessian; it also sleeps outside the evaluations.
    struct Newton;

    impl NlpSolver for Newton {
        fn name(&self) -> &str {
            "newton"
        }
        fn kind(&self) -> corridor_nlp::SolverKind {
            corridor_nlp::SolverKind::Converging
        }
        fn set_time_limit(&mut self, _: Option<Duration>) {
            // One fixed sequence of evaluations: nothing to cut short.
        }
        fn solve(
            &mut self,
            nlp: &mut dyn Nlp,
            _: Option<&Multipliers>,
        ) -> Result<Solution, SolverError> {
            let mut x = vec![0.0; 2];
            nlp.initial_point(&mut x);
            nlp.objective(&x)?;
            let mut g = vec![0.0; 2];
            nlp.objective_gradient(&x, &mut g)?;
            nlp.constraints(&x, &mut [])?;
            let mut h = vec![0.0; 2];
            nlp.hessian_values(&x, 1.0, &[], &mut h)?;
            for i in 0..2 {
                x[i] -= g[i] / h[i];
            }
            let objective = nlp.objective(&x)?;
            std::thread::sleep(Duration::from_millis(20));
            Ok(Solution {
                status: SolveStatus::Solved,
                x,
                objective,
                g: Vec::new(),
                multipliers: Multipliers::zeros(2, 0),
                iterations: 1,
                solve_time: Duration::ZERO,
            })
        }
    }

    #[test]
    fn evaluations_are_counted_and_timed_separately_from_the_solver() {
        let (mut solver, timer) = TimedSolver::new(Box::new(Newton));
        assert_eq!(solver.name(), "newton");
        let mut nlp = Slow::new();
        let sol = solver.solve(&mut nlp, None).unwrap();
        assert_eq!(sol.x, vec![1.0, 1.0], "calls are forwarded unchanged");
        let t = timer.snapshot();
        assert_eq!(t.solves, 1);
        assert_eq!(t.evals.objective.calls, 2);
        assert_eq!(t.evals.gradient.calls, 1);
        assert_eq!(t.evals.constraints.calls, 1);
        assert_eq!(t.evals.hessian.calls, 1);
        assert_eq!(t.evals.jacobian.calls, 0);
        assert!(t.evals.objective.time >= Duration::from_millis(4));
        assert!(t.evals.hessian.time >= Duration::from_millis(2));
        assert!(t.evals.total() >= Duration::from_millis(10));
        // The solver's own 20 ms nap is solve time, not evaluation time.
        assert!(t.solve_time >= t.evals.total() + Duration::from_millis(20));
        let share = t.eval_share();
        assert!(share > 0.0 && share < 1.0, "{share}");
    }

    /// Asks for the Jacobian, which [`Slow`] refuses.
    struct NeedsJacobian;

    impl NlpSolver for NeedsJacobian {
        fn name(&self) -> &str {
            "needs-jacobian"
        }
        fn kind(&self) -> corridor_nlp::SolverKind {
            corridor_nlp::SolverKind::Converging
        }
        fn set_time_limit(&mut self, _: Option<Duration>) {
            // One fixed sequence of evaluations: nothing to cut short.
        }
        fn solve(
            &mut self,
            nlp: &mut dyn Nlp,
            _: Option<&Multipliers>,
        ) -> Result<Solution, SolverError> {
            nlp.objective(&[0.0, 0.0])?;
            nlp.jacobian_values(&[0.0, 0.0], &mut [])?;
            unreachable!("Slow refuses the Jacobian")
        }
    }

    #[test]
    fn failed_solves_are_recorded_and_take_resets() {
        let (mut solver, timer) = TimedSolver::new(Box::new(Newton));
        let mut nlp = Slow::new();
        solver.solve(&mut nlp, None).unwrap();
        let (mut failing, failing_timer) = TimedSolver::new(Box::new(NeedsJacobian));
        let err = failing.solve(&mut nlp, None).unwrap_err();
        assert!(matches!(err, SolverError::Evaluation(_)), "{err}");
        let f = failing_timer.snapshot();
        assert_eq!((f.solves, f.evals.objective.calls), (1, 1));
        assert_eq!(f.evals.jacobian.calls, 1);
        solver.solve(&mut nlp, None).unwrap();
        let t = timer.take();
        assert_eq!(t.solves, 2);
        assert_eq!(t.evals.objective.calls, 4);
        assert_eq!(timer.snapshot(), SolveTimes::default());
        assert_eq!(SolveTimes::default().eval_share(), 0.0);
    }

    fn sample(solve_ms: f64, iterations: usize) -> StepSample {
        StepSample {
            solve_ms,
            step_ms: solve_ms + 0.5,
            iterations,
            fallback: iterations == 0,
        }
    }

    #[test]
    fn statistics_pool_every_step_of_every_loop() {
        let mut s = Samples::new(StartMode::Cold, 30);
        s.runs
            .push(vec![sample(1.0, 4), sample(3.0, 6), sample(2.0, 5)]);
        s.runs.push(vec![sample(10.0, 0), sample(4.0, 7)]);
        s.times = SolveTimes {
            solves: 4,
            solve_time: Duration::from_millis(20),
            evals: EvalTimes {
                hessian: EvalCount {
                    calls: 8,
                    time: Duration::from_millis(4),
                },
                objective: EvalCount {
                    calls: 4,
                    time: Duration::from_millis(1),
                },
                ..EvalTimes::default()
            },
        };
        let m = s.stats();
        assert_eq!((m.runs, m.steps, m.solves, m.fallbacks), (2, 5, 4, 1));
        assert_eq!(m.solve_time_ms.median, 3.0);
        assert_eq!(m.solve_time_ms.max, 10.0);
        assert_eq!(m.step_time_ms.median, 3.5);
        assert_eq!(m.solve_time_median_per_run_ms, vec![2.0, 7.0]);
        assert_eq!(m.iterations_median, 5.0);
        assert!((m.iterations_mean - 22.0 / 5.0).abs() < 1e-12);
        assert!((m.eval_ms_per_solve - 5.0 / 4.0).abs() < 1e-12);
        assert!((m.eval_share - 0.25).abs() < 1e-12);
        let hess = m.evals.iter().find(|e| e.name == "hessian").unwrap();
        assert_eq!(hess.calls_per_solve, 2.0);
        assert!((hess.us_per_call - 500.0).abs() < 1e-9);
        assert!((hess.share_of_solve - 0.2).abs() < 1e-12);
        assert!((m.eval_set_us - 750.0).abs() < 1e-9);
    }

    #[test]
    fn bad_configurations_are_refused_before_running() {
        // An unknown backend name never becomes a configuration; its error names it.
        let err = BenchError::from("nope".parse::<Backend>().unwrap_err());
        assert!(
            err.is_input_error() && err.to_string().contains("nope"),
            "{err}"
        );
        if let Ok(ipopt) = "ipopt".parse::<Backend>() {
            let err = BenchConfig::quick(ipopt).with_repeats(0).validate();
            assert!(err.unwrap_err().to_string().contains("repeats"));
            let mut c = BenchConfig::quick(ipopt);
            c.horizons.push(0);
            assert!(c.validate().unwrap_err().to_string().contains("horizons"));
            c = BenchConfig::quick(ipopt);
            c.dlc_duration_s = 0.01;
            assert!(c
                .validate()
                .unwrap_err()
                .to_string()
                .contains("dlc_duration_s"));
            assert!(BenchConfig::full(ipopt).validate().is_ok());
        }
    }
}
