//! The trajectory planner of the paper's Listing 1: its state, and one step put together.
//!
//! One step, in the order it runs, one module each: `warm_start` (the initial guess and
//! the warm start's multipliers), `sample` (the three callables along the guess, giving the
//! step's `ProblemData`), `solve` (one solve per start, within the step's budget),
//! `multi_start` (the starts pushed around keep-out circles), `accept` (which solutions are
//! usable, and the best of them), `plan_out` (the chosen solution into the `Plan` and the
//! next step's warm start), `fallback` (the safe plan when no solution is usable).

mod accept;
mod fallback;
mod multi_start;
mod plan_out;
mod reference;
mod sample;
mod solve;
#[cfg(test)]
mod tests;
mod warm_start;

use crate::footprint::{BodyOutline, Footprint};
use crate::longitudinal::SpeedProfile;
use crate::plan::{FallbackReason, Plan, PlanError};
use crate::settings::PlannerSettings;
use crate::settings_error::SettingsError;
use corridor_api::{ConstraintGenerator, Control, DesiredSpeed, DriveableCorridor, State};
use corridor_models::{KinematicBicycle, VehicleModel};
use corridor_mpc::{DataError, MpcTranscription, ProblemData};
use corridor_nlp::{Multipliers, NlpSolver, Solution, SolveStatus};
use sample::Callables;
use solve::{Attempt, SolveSummary, StepClock};

/// The last optimal solution, kept for the next step's warm start and for fallbacks.
#[derive(Clone, Debug)]
struct Previous {
    w: Vec<f64>,
    multipliers: Multipliers,
    user_counts: Vec<usize>,
    /// Controls of the last optimal plan not yet applied (front = next).
    remaining: Vec<Control>,
}

/// A nonlinear MPC trajectory planner behind the paper's API (Listing 1).
///
/// It alone knows the vehicle (`M`, with its limits). Every control period, [`step`](Self::step)
/// builds the MPC problem from the three callables of higher-level software, solves it with
/// the backend chosen at construction, and returns the plan and the control to apply.
///
/// `NS` is the model's state plus control dimension (6 for the kinematic bicycle, the default).
///
/// # Problem building
///
/// - The initial guess is the previous optimal solution shifted by one control period (on a
///   non-uniform grid ([`Horizon::Graded`](crate::Horizon::Graded)) the previous plan at each
///   step's time plus the control period, [`MpcTranscription::resample_guess`]; on a uniform
///   one by one step: the last control
///   repeated and the last state rolled out through the model,
///   [`MpcTranscription::shift_guess`]; with [`PlannerSettings::rolled_out_warm_start`] off
///   the last state repeated), with `z_0` set to
///   the measured state. Without one (first step, or after a fallback that used it up) it is
///   the last iterate of a solve the deadline stopped, shifted likewise, if there is one, else
///   the corridor's centre line at the current speed (at least the desired speed at step 1).
/// - Step `k` asks `driveable_corridor(x_0, y_0, s_k)` with `s_k` the arc length of the guess
///   from `z_0` to `z_k` — where the car is expected to be, so the accuracy term measures the
///   offset from the road rather than a longitudinal lag; `desired_speed(x_k, y_k, k)` and
///   `constraint_generator(z_k, k)` get the guessed state at step `k`.
/// - The default formulation takes the heading change between the samples of steps `k` and
///   `k + 1` over their arc-length spacing as the centre line's curvature at step `k` (step
///   `N` repeats step `N - 1`'s; samples closer than 5 cm keep the previous estimate):
///   [`StepData::curvature`](corridor_mpc::StepData::curvature), with which its speed term
///   measures progress along the centre line.
/// - Multipliers of the previous solve are shifted with the primal guess (same number of user
///   constraints per step required; otherwise the warm start is primal only).
pub struct TrajectoryPlanner<M: VehicleModel = KinematicBicycle, const NS: usize = 6> {
    model: M,
    settings: PlannerSettings,
    /// The body outline the problems use ([`PlannerSettings::footprint`]), `None`: the
    /// reference point.
    outline: Option<BodyOutline>,
    /// The horizon's step times `t_0 = 0, …, t_N`, s.
    times: Vec<f64>,
    solver: Box<dyn NlpSolver + Send>,
    transcription: Option<MpcTranscription<M, NS>>,
    previous: Option<Previous>,
    /// The last iterate of a first solve the deadline stopped: the next step's (primal) warm
    /// start when there is no optimal solution to shift, so a deadline shorter than a cold
    /// solve still converges over several steps instead of braking for good.
    seed: Option<Vec<f64>>,
    last_applied: Option<Control>,
    data: ProblemData,
    guess: Vec<f64>,
    steps_taken: usize,
    /// Solutions of earlier steps whose vectors the next solves write into
    /// ([`NlpSolver::solve_into`]), so a backend that supports it does not allocate them anew.
    spare_solutions: Vec<Solution>,
    /// Buffers reused from step to step so that a warm step does not allocate (see
    /// [`TrajectoryPlanner::step_into`]).
    scratch: Scratch,
}

/// Per-step buffers of the planner, sized by the first steps and then only refilled.
#[derive(Debug, Default)]
struct Scratch {
    /// User constraints per step of this step's problem.
    user_counts: Vec<usize>,
    /// The previous multipliers shifted by one step (the warm start's duals).
    warm_multipliers: Multipliers,
    /// The solves of this step.
    attempts: Vec<Attempt>,
    /// A pushed multi-start guess.
    pushed: Vec<f64>,
    /// Real-time iteration acceptance: constraint bounds and values.
    lower: Vec<f64>,
    upper: Vec<f64>,
    g: Vec<f64>,
    /// Arc length of each step's corridor sample (index `k - 1`), m.
    arc_lengths: Vec<f64>,
    /// With a body outline: each step's constraints as they constrain the reference point
    /// ([`BodyOutline::point_equivalent`]; index `k - 1`), for the longitudinal stage and the
    /// multi-start. Empty without one (they read the problem's constraints).
    point_constraints: Vec<Vec<corridor_api::Constraint>>,
    /// With a body outline: each step's corridor narrowed by half the body's width.
    point_corridors: Vec<corridor_api::CorridorSample>,
    /// The default formulation's longitudinal stage.
    profile: SpeedProfile,
}

impl<M: VehicleModel, const NS: usize> std::fmt::Debug for TrajectoryPlanner<M, NS> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("TrajectoryPlanner")
            .field("model", &self.model)
            .field("settings", &self.settings)
            .field("backend", &self.solver.name())
            .field("steps_taken", &self.steps_taken)
            .finish_non_exhaustive()
    }
}

/// Problem data the transcription refused: values from higher-level software are
/// [`PlanError::InvalidInput`] (naming the step, constraint index and value), the rest
/// [`PlanError::InvalidData`].
fn data_error(e: DataError) -> PlanError {
    match e {
        DataError::Api(a) => PlanError::InvalidInput(a),
        other => PlanError::InvalidData(other),
    }
}

impl<M: VehicleModel, const NS: usize> TrajectoryPlanner<M, NS> {
    /// A planner for vehicle `model` with `settings`, solving with `solver`.
    ///
    /// # Errors
    /// [`SettingsError`] naming the first invalid setting (it converts into
    /// [`PlanError::InvalidSettings`]).
    pub fn new(
        model: M,
        settings: PlannerSettings,
        solver: Box<dyn NlpSolver + Send>,
    ) -> Result<Self, SettingsError> {
        settings.validate()?;
        let data = ProblemData {
            grid: settings.horizon.grid(),
            initial_state: State::default(),
            initial_model_state: None,
            previous_control: None,
            steps: Vec::with_capacity(settings.horizon.steps()),
            weights: settings.weights,
            speed_term: settings.formulation.speed_term(),
            initial_guess: None,
            corridor: settings.formulation.corridor(),
            footprint: corridor_mpc::CorridorFootprint::ReferencePoint,
            directional_margin_mps: 0.0,
            directional_deficit_weight: 0.0,
        };
        let outline = match settings.footprint {
            Footprint::Body => model.body().copied().map(BodyOutline::new),
            Footprint::ReferencePoint => None,
        };
        let mut times = Vec::new();
        data.grid.fill_times(settings.horizon.steps(), &mut times);
        Ok(Self {
            times,
            model,
            settings,
            outline,
            solver,
            transcription: None,
            previous: None,
            seed: None,
            last_applied: None,
            data,
            guess: Vec::new(),
            steps_taken: 0,
            spare_solutions: Vec::new(),
            scratch: Scratch::default(),
        })
    }

    /// The settings.
    pub fn settings(&self) -> &PlannerSettings {
        &self.settings
    }

    /// The vehicle model.
    pub fn model(&self) -> &M {
        &self.model
    }

    /// The body outline the problems keep in the corridor and clear of obstacles, `None` when
    /// they constrain the reference point ([`PlannerSettings::footprint`], or a vehicle
    /// without a body).
    pub fn outline(&self) -> Option<&BodyOutline> {
        self.outline.as_ref()
    }

    /// The backend's name.
    pub fn backend_name(&self) -> &str {
        self.solver.name()
    }

    /// Forgets the previous solution and the applied control (the next step starts cold).
    pub fn reset(&mut self) {
        self.previous = None;
        self.seed = None;
        self.last_applied = None;
    }

    /// Tells the planner which control was actually applied in the last period, if it was
    /// not the one its last plan returned (e.g. a driver override).
    pub fn set_applied_control(&mut self, control: Control) {
        self.last_applied = Some(control);
    }

    /// The problem data of the last step (what was handed to the transcription; can be saved
    /// as JSON and solved again without the callables).
    pub fn last_problem(&self) -> &ProblemData {
        &self.data
    }

    /// One control period: builds the MPC problem from the three callables at the measured
    /// `state`, solves it, and returns the plan (or a flagged fallback plan that is safe to apply).
    /// The returned plan's four vectors are allocated anew each call;
    /// [`step_into`](Self::step_into) reuses a plan's and allocates nothing in a warm step.
    /// With a [`deadline`](PlannerSettings::deadline), every solve gets what is left of the
    /// step's budget (see the crate docs, "Deadline").
    ///
    /// The plan starts from the model state of `state`
    /// ([`VehicleModel::model_state`]: states the API does not carry, such as a dynamic
    /// model's lateral velocity and yaw rate, at their straight-driving values). When the
    /// full model state is measured or estimated, use [`step_model`](Self::step_model).
    ///
    /// # Errors
    /// [`PlanError`] when the input is unusable, naming the horizon step `k` and the value (see
    /// the crate docs, "Failure policy"); the planner stays usable for the next step.
    pub fn step(
        &mut self,
        state: &State,
        desired_speed: &dyn DesiredSpeed,
        corridor: &dyn DriveableCorridor,
        constraints: &dyn ConstraintGenerator,
    ) -> Result<Plan, PlanError> {
        let mut plan = Plan::default();
        self.step_into(state, desired_speed, corridor, constraints, &mut plan)?;
        Ok(plan)
    }

    /// [`step`](Self::step) writing the plan into `plan`, whose vectors are reused (start
    /// with [`Plan::default`] and pass the same plan every period).
    ///
    /// **No heap allocation in a warm step**: once the planner has solved a few steps of the
    /// same shape (horizon, corridor kind, user constraints per step), a step whose solve is
    /// applied allocates nothing in the planner, and nothing at all with the SQP backends
    /// (`sqp`, `sqp-rti`) and callables that do not allocate (a `constraint_generator`
    /// returning empty `Vec`s; checked by the root test `tests/planner_step_alloc.rs` on the
    /// double lane change). What may still allocate: the callables themselves (a non-empty
    /// `Vec<Constraint>` each step, and compiling those constraints in the transcription),
    /// the backend (Ipopt allocates inside every solve), a dynamic model's full initial
    /// state when it differs from the API state's, the multi-start around keep-out circles
    /// (its circle lists), a solution refused or a time-limited solve (its message or
    /// kept iterate), and every fallback plan (its rollouts and the plan's vectors).
    ///
    /// # Errors
    /// As [`step`](Self::step); `plan` is then left as it was.
    pub fn step_into(
        &mut self,
        state: &State,
        desired_speed: &dyn DesiredSpeed,
        corridor: &dyn DriveableCorridor,
        constraints: &dyn ConstraintGenerator,
        plan: &mut Plan,
    ) -> Result<(), PlanError> {
        state.validate()?;
        let z0 = self.model.model_state(state);
        self.step_model_into(&z0, desired_speed, corridor, constraints, plan)
    }

    /// One control period from the full model state `z0` (e.g. `[x, y, psi, v_x, v_y, r]` of
    /// the dynamic bicycle, from a state estimator), which is the plan's `z_0`. The three
    /// callables see its API state ([`VehicleModel::api_state`]), as in [`step`](Self::step).
    ///
    /// # Errors
    /// [`PlanError`] when the input is unusable (a non-finite entry of `z0` is
    /// [`DataError::NonFiniteInitialModelState`](corridor_mpc::DataError)).
    pub fn step_model(
        &mut self,
        z0: &M::Vector<f64>,
        desired_speed: &dyn DesiredSpeed,
        corridor: &dyn DriveableCorridor,
        constraints: &dyn ConstraintGenerator,
    ) -> Result<Plan, PlanError> {
        let mut plan = Plan::default();
        self.step_model_into(z0, desired_speed, corridor, constraints, &mut plan)?;
        Ok(plan)
    }

    /// [`step_model`](Self::step_model) writing the plan into `plan`, whose vectors are
    /// reused; allocation-free when warm, as [`step_into`](Self::step_into) (a dynamic
    /// model's `z0` whose extra states differ from their straight-driving values is copied
    /// into the problem data, which allocates).
    ///
    /// # Errors
    /// As [`step_model`](Self::step_model); `plan` is then left as it was.
    pub fn step_model_into(
        &mut self,
        z0: &M::Vector<f64>,
        desired_speed: &dyn DesiredSpeed,
        corridor: &dyn DriveableCorridor,
        constraints: &dyn ConstraintGenerator,
        plan: &mut Plan,
    ) -> Result<(), PlanError> {
        let clock = StepClock::start(self.settings.step_budget());
        let (z0, state) = self.checked_start(z0)?;
        let callables = Callables {
            desired_speed,
            corridor,
            constraints,
        };
        let guess = self.prepare_guess(&z0, &state, &callables)?;
        let clamp = self.fill_problem(&z0, &state, &callables)?;
        self.transcribe()?;
        let user_counts = self.take_user_counts();
        let round = self.solve_round(&state, guess, &user_counts, &clock);
        let summary = SolveSummary::of(&round);
        let chosen = self.choose(&z0, &state, round.attempts);
        self.steps_taken += 1;
        match chosen.solution {
            Some(c) => self.write_plan(c, user_counts, &summary, &clock, plan),
            None => {
                self.scratch.user_counts = user_counts;
                let reason = match chosen.failure {
                    Some(reason) => reason,
                    None if summary.skipped_starts > 0 => {
                        FallbackReason::Solver(SolveStatus::TimeLimit)
                    }
                    None => FallbackReason::NoSolve,
                };
                *plan = self.fallback(&z0, corridor, reason, &summary, &clock);
            }
        }
        let d = &mut plan.diagnostics;
        d.skipped_starts = summary.skipped_starts;
        d.desired_speed_clamped = clamp;
        d.deadline_missed = clock.missed(&summary, d.step_time);
        self.last_applied = Some(plan.control);
        Ok(())
    }

    /// The measured model state `z0` (every entry finite) and its API state (valid).
    fn checked_start(&self, z0: &M::Vector<f64>) -> Result<(M::Vector<f64>, State), PlanError> {
        if let Some((index, &value)) = z0.as_ref().iter().enumerate().find(|(_, v)| !v.is_finite())
        {
            return Err(DataError::NonFiniteInitialModelState { index, value }.into());
        }
        let state = self.model.api_state(z0);
        state.validate()?;
        Ok((*z0, state))
    }

    /// Transcribes this step's problem data, refilling the numbers of the existing
    /// transcription when the problem's shape is unchanged.
    fn transcribe(&mut self) -> Result<(), PlanError> {
        match self.transcription.as_mut() {
            Some(t) => {
                t.update(&self.data).map_err(data_error)?;
                Ok(())
            }
            None => {
                let t =
                    MpcTranscription::new(self.model.clone(), &self.data).map_err(data_error)?;
                self.transcription = Some(t);
                Ok(())
            }
        }
    }

    /// The user constraints per step of this step's problem, in the planner's reused buffer.
    fn take_user_counts(&mut self) -> Vec<usize> {
        let mut user_counts = std::mem::take(&mut self.scratch.user_counts);
        user_counts.clear();
        user_counts.extend(self.data.steps.iter().map(|s| s.constraints.len()));
        user_counts
    }

    /// The paper's Listing 1: from `initial_state`, plan, apply `u_0` to the plant (`apply`
    /// returns the next measured state), and repeat for `periods` control periods. Returns
    /// every plan. Time-dependent callables are better driven with [`step`](Self::step).
    ///
    /// # Errors
    /// The first [`PlanError`].
    pub fn run(
        &mut self,
        initial_state: State,
        desired_speed: &dyn DesiredSpeed,
        corridor: &dyn DriveableCorridor,
        constraints: &dyn ConstraintGenerator,
        periods: usize,
        mut apply: impl FnMut(&State, &Control) -> State,
    ) -> Result<Vec<Plan>, PlanError> {
        let mut z = initial_state;
        let mut plans = Vec::with_capacity(periods);
        for _ in 0..periods {
            let plan = self.step(&z, desired_speed, corridor, constraints)?;
            z = apply(&z, &plan.control);
            plans.push(plan);
        }
        Ok(plans)
    }
}
