//! The trajectory planner of the paper's Listing 1.

use crate::longitudinal::{ProfileInput, ProfileLimits, ProfileStep, SpeedProfile};
use crate::plan::{
    Diagnostics, FallbackKind, FallbackReason, Plan, PlanError, PlanStatus, SpeedClamp, StartKind,
    CORRIDOR_SOFTENED_FLAG_M,
};
use crate::settings::{Formulation, PlannerSettings};
use corridor_api::{
    wrap_angle, ApiError, ConstraintGenerator, Control, CorridorSample, DesiredSpeed,
    DriveableCorridor, State,
};
use corridor_models::{rk4_step, KinematicBicycle, Limits, VehicleModel, NU};
use corridor_mpc::{DataError, Layout, MpcTranscription, ProblemData, StepData};
use corridor_nlp::{Multipliers, Nlp, NlpSolver, Solution, SolveStatus};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::time::{Duration, Instant};

/// Shortest look-ahead distance of that vector field, m.
const RETURN_LOOKAHEAD_MIN_M: f64 = 5.0;

/// Below this spacing of two corridor samples (m) the planner does not divide their heading
/// change by it to estimate the centre line's curvature, but keeps the previous estimate.
const CURVATURE_MIN_SPACING_M: f64 = 0.05;
/// How far below the desired speed (m/s) a step's reference must be for the longitudinal
/// stage to count as slowing the vehicle there (see `apply_reference_speed`).
const REFERENCE_BELOW_DESIRED_MPS: f64 = 1e-3;

/// Real-time iteration: the largest nonlinear residual of the initial-state and dynamics rows
/// (m, rad, m/s) after the one QP step for the step to be used at all.
///
/// A real-time iteration (a backend whose name ends in `-rti`, reporting
/// [`SolveStatus::Acceptable`] for "one QP step was taken") is not a converged solution, so the
/// planner's [`feasibility_tolerance`](crate::PlannerSettings::feasibility_tolerance) on the
/// optimisation point does not apply to it. Instead:
///
/// 1. the QP must have been feasible as linearised (the backend reports `Infeasible` when it
///    needed its elastic mode; such steps are refused);
/// 2. the step's nonlinear equality residual must be at most this value (1 cm, 0.01 rad,
///    0.01 m/s): the linearisation was still trustworthy;
/// 3. the plan is then *not* the QP's states but the QP's controls rolled out through the
///    model's RK4 step from the measured state (what the car will actually do if it follows
///    the plan), and that rollout must satisfy every corridor, user and bound constraint to
///    [`RTI_SAFETY_TOLERANCE`]; otherwise the step is refused and the fallback applies.
const RTI_MAX_DYNAMICS_RESIDUAL: f64 = 1e-2;

/// Real-time iteration: the largest violation of a corridor, user or bound constraint the
/// rolled-out plan may have (in the constraint's units: m for the corridor, m² for a keep-out
/// circle's `r² - d²`, i.e. ≈ 1e-3 / (2 r) m of distance). See [`RTI_MAX_DYNAMICS_RESIDUAL`].
const RTI_SAFETY_TOLERANCE: f64 = 1e-3;

/// Fallback: the largest violation of this step's constraints (corridor, user, bounds; in the
/// constraint's units: m for the corridor, a gap or a stop line) that the previous plan's
/// remaining controls, re-simulated from the measured state over the horizon, may have and
/// still be applied instead of braking (1 m). Stale replays of a plan that was optimal some
/// periods ago miss the new problem towards the horizon's end: by up to 0.43 m on the paper
/// formulation's following run (Ipopt fails there 32 times in a row; measured), which this
/// keeps unchanged. A replay that ignores new information — a lead car braking hard, an
/// obstacle or a stop line that came into view — misses it by metres and is refused. A replay
/// violating less than braking would is applied anyway — unless it leaves the corridor
/// further than braking does ([`REPLAY_CORRIDOR_MARGIN_M`]).
const PREVIOUS_PLAN_TOLERANCE: f64 = 1.0;

/// Fallback: a replay of the previous plan is refused, whatever [`PREVIOUS_PLAN_TOLERANCE`]
/// allows, when its rollout leaves this step's corridor by more than the braking rollout
/// does plus this margin (m, the campaign's 1 cm violation threshold). The corridor is the
/// road's edge, and a failed solve near it usually means the car can no longer stay inside
/// (campaign run 1:95: the measured state heading out at 0.29 rad, 0.29 m from the edge, was
/// infeasible for the planner's own model); replaying the stale plan there kept accelerating
/// at up to 2.5 m/s² for two periods and took the car 0.123 m outside, where braking from the
/// first failed step peaks at 0.074 m (re-simulated on the campaign's plant).
const REPLAY_CORRIDOR_MARGIN_M: f64 = 0.01;

/// Whether a backend runs one real-time iteration per step (its name ends in `-rti`).
fn is_real_time_iteration(backend: &str) -> bool {
    backend.ends_with("-rti")
}

/// The last optimal solution, kept for the next step's warm start and for fallbacks.
#[derive(Clone, Debug)]
struct Previous {
    w: Vec<f64>,
    multipliers: Multipliers,
    user_counts: Vec<usize>,
    /// Controls of the last optimal plan not yet applied (front = next).
    remaining: Vec<Control>,
}

/// A fallback plan simulated through the model (see `TrajectoryPlanner::rollout`).
struct Rollout<Z> {
    /// API states `z_1..z_N`.
    states: Vec<State>,
    /// The same as model states (a dynamic model's extra states included).
    model_states: Vec<Z>,
    /// Controls `u_0..u_{N-1}` as applied (clamped).
    controls: Vec<Control>,
    /// Model lateral acceleration at each control's start, m/s².
    lateral_accel: Vec<f64>,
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
/// - The initial guess is the previous optimal solution shifted by one step (the last control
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
    /// The solves of this step: start, result, wall time.
    attempts: Vec<(StartKind, Result<Solution, String>, Duration)>,
    /// A pushed multi-start guess.
    pushed: Vec<f64>,
    /// Real-time iteration acceptance: constraint bounds and values.
    lower: Vec<f64>,
    upper: Vec<f64>,
    g: Vec<f64>,
    /// Arc length of each step's corridor sample (index `k - 1`), m.
    arc_lengths: Vec<f64>,
    /// The default formulation's longitudinal stage.
    profile: SpeedProfile,
}

/// The sampled horizon as the longitudinal stage reads it.
struct SampledHorizon<'a> {
    steps: &'a [StepData],
    arc_lengths: &'a [f64],
    dt: f64,
}

impl ProfileInput for SampledHorizon<'_> {
    fn len(&self) -> usize {
        self.steps.len()
    }

    fn step(&self, i: usize) -> ProfileStep<'_> {
        let st = &self.steps[i];
        ProfileStep {
            s_m: self.arc_lengths[i],
            corridor: &st.corridor,
            curvature: st.curvature,
            desired_speed_mps: st.desired_speed,
            constraints: &st.constraints,
            dt_s: self.dt,
        }
    }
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

fn panic_message(payload: Box<dyn std::any::Any + Send>) -> String {
    payload
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "non-string panic payload".into())
}

/// A desired speed from higher-level software for horizon step `k`: NaN or infinite is an
/// error naming `k` and the value, and so is a negative one for a vehicle that does not
/// reverse (`speed_min_mps >= 0`); any other value outside the vehicle's speed limits is
/// clamped into them and recorded in `clamp` (higher-level software does not know the
/// vehicle's limits, so asking for more than it can do is not an error).
fn check_desired_speed(
    k: usize,
    value: f64,
    limits: &Limits,
    clamp: &mut Option<SpeedClamp>,
) -> Result<f64, ApiError> {
    if !value.is_finite() {
        return Err(ApiError::NonFiniteDesiredSpeed { k, value });
    }
    if value < 0.0 && limits.speed_min_mps >= 0.0 {
        return Err(ApiError::DesiredSpeedOutOfRange {
            k,
            value,
            min: 0.0,
            max: limits.speed_max_mps,
        });
    }
    let used = value.clamp(limits.speed_min_mps, limits.speed_max_mps);
    if used != value {
        match clamp {
            Some(c) => c.steps += 1,
            None => {
                *clamp = Some(SpeedClamp {
                    k,
                    requested: value,
                    used,
                    steps: 1,
                })
            }
        }
    }
    Ok(used)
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

fn guarded<T>(callable: &'static str, k: usize, f: impl FnOnce() -> T) -> Result<T, PlanError> {
    catch_unwind(AssertUnwindSafe(f)).map_err(|p| PlanError::CallablePanicked {
        callable,
        k,
        message: panic_message(p),
    })
}

impl<M: VehicleModel, const NS: usize> TrajectoryPlanner<M, NS> {
    /// A planner for vehicle `model` with `settings`, solving with `solver`.
    ///
    /// # Errors
    /// [`PlanError::InvalidSettings`] when the settings are invalid.
    pub fn new(
        model: M,
        settings: PlannerSettings,
        solver: Box<dyn NlpSolver + Send>,
    ) -> Result<Self, PlanError> {
        settings.validate().map_err(PlanError::InvalidSettings)?;
        let data = ProblemData {
            dt: settings.dt,
            initial_state: State::default(),
            initial_model_state: None,
            previous_control: None,
            steps: Vec::with_capacity(settings.horizon),
            weights: settings.weights,
            speed_term: settings.formulation.speed_term(),
            initial_guess: None,
            corridor: settings.effective_corridor(),
            directional_margin_mps: 0.0,
            directional_deficit_weight: 0.0,
        };
        Ok(Self {
            model,
            settings,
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
    /// The returned plan's three vectors are allocated anew each call;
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
        let started = Instant::now();
        if let Some((index, &value)) = z0.as_ref().iter().enumerate().find(|(_, v)| !v.is_finite())
        {
            return Err(
                corridor_mpc::DataError::NonFiniteInitialModelState { index, value }.into(),
            );
        }
        let state = &self.model.api_state(z0);
        let deadline = self.settings.deadline;
        // What is left of the step's budget (`None`: no deadline).
        let time_left = || deadline.map(|d| d.saturating_sub(started.elapsed()));
        state.validate()?;
        let n_steps = self.settings.horizon;
        let layout_nx = M::NX;
        let z0 = *z0;

        // 1. The initial guess (shooting variables, then the corridor slacks if soft).
        let corridor_rows = self.settings.effective_corridor();
        // (The transcription's layout when it has this shape: `Layout::new` allocates.)
        let n = match &self.transcription {
            Some(t)
                if t.layout().horizon() == n_steps
                    && t.layout().has_corridor_slacks() == corridor_rows.is_soft() =>
            {
                t.layout().num_variables()
            }
            _ => Layout::new(n_steps, layout_nx, NU, &[])
                .with_corridor_slacks(corridor_rows.is_soft())
                .num_variables(),
        };
        self.guess.resize(n, 0.0);
        let from = self.previous.as_ref().map(|p| &p.w).or(self.seed.as_ref());
        let warm = match (from, &self.transcription) {
            (Some(w), Some(t)) if w.len() == n => {
                if self.settings.rolled_out_warm_start {
                    t.shift_guess(w, &mut self.guess)
                } else {
                    t.layout().shift_guess(w, &mut self.guess)
                }
            }
            _ => false,
        };
        if !warm {
            self.cold_guess(state, desired_speed, corridor)?;
        }
        self.guess[..layout_nx].copy_from_slice(z0.as_ref());

        // 2. The callables, at the guessed states.
        self.data.steps.clear();
        self.data.initial_state = *state;
        // The full model state only when it says more than the API state does.
        let z_api = self.model.model_state(state);
        if z_api.as_ref() == z0.as_ref() {
            self.data.initial_model_state = None;
        } else {
            let m = self.data.initial_model_state.get_or_insert_with(Vec::new);
            m.clear();
            m.extend_from_slice(z0.as_ref());
        }
        self.data.previous_control = match self.settings.formulation {
            Formulation::Default => self.last_applied,
            Formulation::Paper => None,
        };
        self.data.weights = self.settings.weights;
        self.data.speed_term = self.settings.formulation.speed_term();
        // The directional speed term's margin and deficit weight (the paper's term has none).
        (
            self.data.directional_margin_mps,
            self.data.directional_deficit_weight,
        ) = match self.settings.formulation {
            Formulation::Default => (
                self.settings.directional_margin_mps,
                self.settings.directional_deficit_weight,
            ),
            Formulation::Paper => (0.0, 0.0),
        };
        self.data.corridor = corridor_rows;
        let limits = *self.model.limits();
        let mut clamp: Option<SpeedClamp> = None;
        let mut s = 0.0;
        let mut last = (state.x, state.y);
        let (mut prev_s, mut prev_curvature) = (0.0, 0.0);
        self.scratch.arc_lengths.clear();
        for k in 1..=n_steps {
            let zk = self.guess_state(k);
            s += ((zk.x - last.0).powi(2) + (zk.y - last.1).powi(2)).sqrt();
            last = (zk.x, zk.y);
            let sample = guarded("driveable_corridor", k, || {
                corridor.driveable_corridor(state.x, state.y, s)
            })?;
            sample.validate(k)?;
            let v_des = guarded("desired_speed", k, || {
                desired_speed.desired_speed(zk.x, zk.y, k)
            })?;
            let v_des = check_desired_speed(k, v_des, &limits, &mut clamp)?;
            let cons = guarded("constraint_generator", k, || {
                constraints.constraint_generator(&zk, k)
            })?;
            for (i, c) in cons.iter().enumerate() {
                c.validate(k, i)?;
            }
            // Default formulation: the desired velocity points back towards the centre line
            // (a vector field closing a lateral offset over `lane_return_time_s` of travel).
            let desired_heading =
                match (self.settings.formulation, self.settings.lane_return_time_s) {
                    (Formulation::Default, Some(t)) => {
                        let offset = sample.lateral_offset(zk.x, zk.y);
                        let lookahead = (v_des.max(zk.v) * t).max(RETURN_LOOKAHEAD_MIN_M);
                        Some(sample.heading - (offset / lookahead).atan())
                    }
                    _ => None,
                };
            // Default formulation: the centre line's curvature between the previous sample
            // and this one (set on the previous step; the last step repeats it).
            if self.settings.formulation == Formulation::Default {
                if let Some(prev) = self.data.steps.last_mut() {
                    let ds = s - prev_s;
                    if ds > CURVATURE_MIN_SPACING_M {
                        prev.curvature = wrap_angle(sample.heading - prev.corridor.heading) / ds;
                    } else {
                        prev.curvature = prev_curvature;
                    }
                    prev_curvature = prev.curvature;
                }
            }
            prev_s = s;
            self.scratch.arc_lengths.push(s);
            self.data.steps.push(StepData {
                corridor: sample,
                desired_speed: v_des,
                constraints: cons,
                desired_heading,
                curvature: prev_curvature,
            });
        }
        self.apply_reference_speed(state.v, &limits);
        // (Into the last step's vector: no allocation once the size is set.)
        match self.data.initial_guess.as_mut() {
            Some(g) => g.clone_from(&self.guess),
            None => self.data.initial_guess = Some(self.guess.clone()),
        }

        // 3. Transcribe (refilling numbers when the shape is unchanged).
        match self.transcription.as_mut() {
            Some(t) => {
                t.update(&self.data).map_err(data_error)?;
            }
            None => {
                self.transcription = Some(
                    MpcTranscription::new(self.model.clone(), &self.data).map_err(data_error)?,
                )
            }
        }
        let mut user_counts = std::mem::take(&mut self.scratch.user_counts);
        user_counts.clear();
        user_counts.extend(self.data.steps.iter().map(|s| s.constraints.len()));

        // 4. Solve from the warm start, and around obstacles from pushed guesses.
        let mut warm_multipliers = std::mem::take(&mut self.scratch.warm_multipliers);
        let have_warm_multipliers = match (&self.previous, &self.transcription) {
            (Some(prev), Some(t)) if warm => {
                shift_multipliers(t.layout(), prev, &user_counts, &mut warm_multipliers)
            }
            _ => false,
        };
        // Every solve gets what is left of the step's budget; a start is skipped once it is spent.
        let mut attempts = std::mem::take(&mut self.scratch.attempts);
        attempts.clear();
        let mut skipped_starts = 0;
        // (Moved out for the solves and put back below: the guess is not needed meanwhile.)
        let primary = std::mem::take(&mut self.guess);
        match time_left() {
            Some(left) if left.is_zero() => skipped_starts += 1,
            left => attempts.push(self.solve_from(
                &primary,
                have_warm_multipliers.then_some(&warm_multipliers),
                StartKind::WarmStart,
                left,
            )),
        }
        self.scratch.warm_multipliers = warm_multipliers;
        if self.settings.formulation == Formulation::Default {
            let circles = self.relevant_circles(state);
            if !circles.is_empty() {
                for (side, kind) in [(1.0, StartKind::Left), (-1.0, StartKind::Right)] {
                    let open: Vec<(f64, f64, f64)> = circles
                        .iter()
                        .filter(|c| c.3.contains(&side))
                        .map(|c| (c.0, c.1, c.2))
                        .collect();
                    if open.len() < circles.len() {
                        continue; // some obstacle cannot be passed on this side
                    }
                    let mut pushed = std::mem::take(&mut self.scratch.pushed);
                    pushed.clone_from(&primary);
                    if self.push_guess(&mut pushed, &open, side) {
                        match time_left() {
                            Some(left) if left.is_zero() => skipped_starts += 1,
                            left => attempts.push(self.solve_from(&pushed, None, kind, left)),
                        }
                    }
                    self.scratch.pushed = pushed;
                }
            }
        }
        self.guess = primary;

        // 5. Pick the best usable solution.
        let iterations: usize = attempts
            .iter()
            .map(|a| a.1.as_ref().map_or(0, |s| s.iterations))
            .sum();
        let solve_time: Duration = attempts.iter().map(|a| a.2).sum();
        let starts = attempts.len();
        let timed_out = attempts
            .iter()
            .any(|a| matches!(&a.1, Ok(s) if s.status == SolveStatus::TimeLimit));
        let tolerance = self.settings.feasibility_tolerance;
        // How far the measured position is outside the corridor (step 1's half-planes), m.
        let start_excess = self.data.steps.first().map_or(0.0, |c| {
            c.corridor
                .boundaries()
                .iter()
                .map(|h| h.ax * state.x + h.ay * state.y - h.b)
                .fold(0.0f64, f64::max)
        });
        let rti = is_real_time_iteration(self.solver.name());
        let mut best: Option<(StartKind, Solution, f64)> = None;
        let mut failure: Option<FallbackReason> = None;
        for (kind, result, _) in attempts.drain(..) {
            match result {
                Ok(sol) if rti && sol.status == SolveStatus::Acceptable => {
                    let accepted = self.accept_rti_step(&z0, sol).and_then(|(sol, v)| {
                        self.check_corridor_return(&sol.x, start_excess)
                            .map(|()| (sol, v))
                    });
                    match accepted {
                        Ok((sol, violation)) => {
                            if best
                                .as_ref()
                                .map_or(true, |b| sol.objective < b.1.objective)
                            {
                                best = Some((kind, sol, violation));
                            }
                        }
                        Err(reason) => {
                            failure.get_or_insert(reason);
                        }
                    }
                }
                Ok(sol) if sol.status.is_success() => {
                    let t = self.transcription.as_mut().expect("transcribed above");
                    let violation = t
                        .max_violation(&sol.x)
                        .map(|v| v.max)
                        .unwrap_or(f64::INFINITY);
                    if violation > tolerance {
                        failure.get_or_insert(FallbackReason::Infeasible(violation));
                        self.spare_solutions.push(sol);
                        continue;
                    }
                    if let Err(reason) = self.check_corridor_return(&sol.x, start_excess) {
                        failure.get_or_insert(reason);
                        self.spare_solutions.push(sol);
                        continue;
                    }
                    if best
                        .as_ref()
                        .map_or(true, |b| sol.objective < b.1.objective)
                    {
                        if let Some((_, old, _)) = best.replace((kind, sol, violation)) {
                            self.spare_solutions.push(old);
                        }
                    } else {
                        self.spare_solutions.push(sol);
                    }
                }
                Ok(sol) => {
                    failure.get_or_insert(FallbackReason::Solver(sol.status));
                    if sol.status == SolveStatus::TimeLimit && kind == StartKind::WarmStart {
                        let seed = self.seed.get_or_insert_with(Vec::new);
                        seed.clone_from(&sol.x);
                    }
                    self.spare_solutions.push(sol);
                }
                Err(message) => {
                    failure.get_or_insert(FallbackReason::SolverError(message));
                }
            }
        }
        self.scratch.attempts = attempts;
        self.steps_taken += 1;
        match best {
            Some((kind, sol, violation)) => {
                let t = self.transcription.as_ref().expect("transcribed above");
                let cost = t.cost_terms(&sol.x).unwrap_or_default();
                // (Reserved first: `filter_map` gives no size hint, so a fresh plan would grow
                // its vectors several times.)
                plan.states.clear();
                plan.states.reserve(n_steps);
                plan.states
                    .extend((1..=n_steps).filter_map(|k| t.state_at(&sol.x, k)));
                plan.controls.clear();
                plan.controls.reserve(n_steps);
                plan.controls
                    .extend((0..n_steps).filter_map(|k| t.control_at(&sol.x, k)));
                plan.control = plan.controls[0];
                plan.lateral_accel.clear();
                plan.lateral_accel.extend((0..n_steps).map(|k| {
                    let s = t.layout().state_index(k);
                    let z = M::vector(|i| sol.x[s + i]);
                    let u = [sol.x[s + M::NX], sol.x[s + M::NX + 1]];
                    self.model.lateral_accel(&z, &u)
                }));
                let (excess, excess_k) = t.corridor_excess(&sol.x).unwrap_or((f64::NAN, None));
                let corridor_multiplier_max = sol
                    .multipliers
                    .g
                    .get(t.layout().all_corridor_rows())
                    .map_or(f64::NAN, |l| l.iter().fold(0.0f64, |m, v| m.max(v.abs())));
                let status = match excess_k {
                    Some(k) if excess > CORRIDOR_SOFTENED_FLAG_M => PlanStatus::CorridorSoftened {
                        status: sol.status,
                        excess_m: excess,
                        k,
                    },
                    _ => PlanStatus::Optimal(sol.status),
                };
                self.seed = None;
                // Copied into the old previous solution's vectors (their capacity reused).
                let (mut w, mut multipliers, mut remaining) = match self.previous.take() {
                    Some(p) => {
                        // Its user counts become the next step's buffer.
                        self.scratch.user_counts = p.user_counts;
                        (p.w, p.multipliers, p.remaining)
                    }
                    None => (Vec::new(), Multipliers::default(), Vec::new()),
                };
                w.clone_from(&sol.x);
                multipliers.g.clone_from(&sol.multipliers.g);
                multipliers.x_lower.clone_from(&sol.multipliers.x_lower);
                multipliers.x_upper.clone_from(&sol.multipliers.x_upper);
                remaining.clear();
                remaining.extend_from_slice(&plan.controls[1..]);
                self.previous = Some(Previous {
                    w,
                    multipliers,
                    user_counts,
                    remaining,
                });
                plan.diagnostics = Diagnostics {
                    status,
                    iterations,
                    step_time: started.elapsed(),
                    solve_time,
                    starts,
                    chosen_start: kind,
                    cost,
                    objective: sol.objective,
                    max_violation: violation,
                    corridor_excess_m: excess,
                    corridor_multiplier_max,
                    deadline_missed: false,
                    skipped_starts: 0,
                    desired_speed_clamped: None,
                };
                self.spare_solutions.push(sol);
            }
            None => {
                self.scratch.user_counts = user_counts;
                let reason = match failure {
                    Some(reason) => reason,
                    None if skipped_starts > 0 => FallbackReason::Solver(SolveStatus::TimeLimit),
                    None => FallbackReason::SolverError("no solve attempted".into()),
                };
                *plan = self.fallback(
                    &z0, corridor, reason, iterations, solve_time, starts, started,
                );
            }
        }
        let d = &mut plan.diagnostics;
        d.skipped_starts = skipped_starts;
        d.desired_speed_clamped = clamp;
        d.deadline_missed =
            deadline.is_some_and(|budget| timed_out || skipped_starts > 0 || d.step_time > budget);
        self.last_applied = Some(plan.control);
        Ok(())
    }

    /// Default formulation with [`PlannerSettings::reference_speed`]: replaces each step's
    /// desired speed by the longitudinal stage's reference, the fastest speed the vehicle can
    /// drive along the centre line within the constraints and its limits
    /// ([`crate::longitudinal`]), and drops the curvature from the speed term (below).
    /// `v0`: the measured speed, m/s.
    fn apply_reference_speed(&mut self, v0: f64, limits: &Limits) {
        let Some(settings) = self.settings.reference_speed else {
            return;
        };
        if self.settings.formulation != Formulation::Default {
            return;
        }
        let horizon = SampledHorizon {
            steps: &self.data.steps,
            arc_lengths: &self.scratch.arc_lengths,
            dt: self.settings.dt,
        };
        let profile_limits = ProfileLimits {
            speed_max_mps: limits.speed_max_mps,
            accel_max_mps2: limits.accel_max_mps2,
            accel_min_mps2: limits.accel_min_mps2,
            lateral_accel_max_mps2: limits.lateral_accel_limit(),
        };
        self.scratch
            .profile
            .compute(v0, &horizon, &profile_limits, &settings);
        // Where the reference is below the desired speed anywhere in the horizon (a cap, a
        // bend or the vehicle's limit slows it), the speed term's centre-line factor
        // (`exp(kappa n)`) would only turn the tracking error into a pull to one side of a
        // bend (braking in a bend, the car drifted 0.3 m to the outside, and 0.19 m to the
        // inside when only the slowed steps dropped it): it is dropped for the whole problem.
        // Where the reference is the desired speed throughout, it stays: it stiffens the line
        // through bends.
        let speeds = self.scratch.profile.speeds();
        let slowed = self
            .data
            .steps
            .iter()
            .zip(speeds)
            .any(|(step, &v)| v < step.desired_speed - REFERENCE_BELOW_DESIRED_MPS);
        for (step, &v) in self.data.steps.iter_mut().zip(speeds) {
            step.desired_speed = v;
            if slowed {
                step.curvature = 0.0;
            }
        }
    }

    /// The soft corridor is there so that a car outside the corridor can plan its way back,
    /// never so that a plan leaves it: a solution whose positions are further outside than
    /// the measured state (`start_excess`, m) plus [`CORRIDOR_SOFTENED_FLAG_M`] traded the
    /// corridor for a hard constraint that cannot be met otherwise (a lead car braking harder
    /// than the ego can, an obstacle across the road — it would swerve off the road) and is
    /// refused as [`FallbackReason::Infeasible`] with that excess; the fallback then brakes.
    /// Always `Ok` for a hard corridor.
    fn check_corridor_return(&self, w: &[f64], start_excess: f64) -> Result<(), FallbackReason> {
        let Some(t) = self.transcription.as_ref() else {
            return Ok(());
        };
        if !t.corridor().is_soft() {
            return Ok(());
        }
        match t.corridor_excess(w) {
            Ok((excess, _)) if excess <= start_excess + CORRIDOR_SOFTENED_FLAG_M => Ok(()),
            Ok((excess, _)) => Err(FallbackReason::Infeasible(excess)),
            Err(e) => Err(FallbackReason::SolverError(e.to_string())),
        }
    }

    /// The acceptance rule for one real-time iteration (see [`RTI_MAX_DYNAMICS_RESIDUAL`]):
    /// the QP step's nonlinear equality residual must be small, and the plan actually applied
    /// is the QP's controls rolled out through the model from the measured state `z0`, which
    /// must satisfy every corridor, user and bound constraint to [`RTI_SAFETY_TOLERANCE`].
    /// Returns the rolled-out solution (its `x`, `g` and objective) and its largest violation.
    fn accept_rti_step(
        &mut self,
        z0: &M::Vector<f64>,
        mut sol: Solution,
    ) -> Result<(Solution, f64), FallbackReason> {
        let t = self.transcription.as_mut().expect("transcribed above");
        let m = t.layout().num_constraints();
        if sol.x.len() != t.layout().num_variables() {
            return Err(FallbackReason::SolverError(
                "RTI step of the wrong length".into(),
            ));
        }
        // (The planner's buffers: no allocation once they have the problem's size.)
        let sc = &mut self.scratch;
        for v in [&mut sc.lower, &mut sc.upper, &mut sc.g] {
            v.clear();
            v.resize(m, 0.0);
        }
        let (lower, upper, g) = (&mut sc.lower, &mut sc.upper, &mut sc.g);
        t.constraint_bounds(lower, upper);
        t.constraints(&sol.x, g)
            .map_err(|e| FallbackReason::SolverError(e.to_string()))?;
        let layout = t.layout();
        let residual = layout
            .initial_rows()
            .chain(layout.all_dynamics_rows())
            .map(|r| (g[r] - lower[r]).abs().max((g[r] - upper[r]).abs()))
            .fold(0.0f64, f64::max);
        if residual.is_nan() || residual > RTI_MAX_DYNAMICS_RESIDUAL {
            return Err(FallbackReason::Infeasible(residual));
        }
        // The plan that will be driven: the QP's controls through the model, from z0.
        let limits = *self.model.limits();
        let mut z = *z0;
        sol.x[layout.state_range(0)].copy_from_slice(z.as_ref());
        for k in 0..layout.horizon() {
            let r = layout.control_range(k);
            let u = limits.clamp_control(&Control::new(sol.x[r.start], sol.x[r.start + 1]));
            sol.x[r.start] = u.accel;
            sol.x[r.start + 1] = u.steer;
            z = rk4_step(&self.model, &z, &[u.accel, u.steer], self.settings.dt);
            sol.x[layout.state_range(k + 1)].copy_from_slice(z.as_ref());
        }
        // Soft corridor: the rollout's slacks are its corridor excess.
        t.fit_slacks(&mut sol.x);
        let violation = t
            .max_violation(&sol.x)
            .map(|v| v.max)
            .unwrap_or(f64::INFINITY);
        if violation.is_nan() || violation > RTI_SAFETY_TOLERANCE {
            return Err(FallbackReason::Infeasible(violation));
        }
        sol.objective = t
            .objective(&sol.x)
            .map_err(|e| FallbackReason::SolverError(e.to_string()))?;
        sol.g.resize(m, 0.0);
        t.constraints(&sol.x, &mut sol.g)
            .map_err(|e| FallbackReason::SolverError(e.to_string()))?;
        Ok((sol, violation))
    }

    fn guess_state(&self, k: usize) -> State {
        let start = k * (M::NX + NU);
        let z = M::vector(|i| self.guess[start + i]);
        self.model.api_state(&z)
    }

    /// The cold-start guess: the corridor's centre line travelled at the current speed (at
    /// least the desired speed at step 1), zero controls.
    fn cold_guess(
        &mut self,
        state: &State,
        desired_speed: &dyn DesiredSpeed,
        corridor: &dyn DriveableCorridor,
    ) -> Result<(), PlanError> {
        let v_des = guarded("desired_speed", 1, || {
            desired_speed.desired_speed(state.x, state.y, 1)
        })?;
        let v_des = if v_des.is_finite() {
            v_des.max(0.0)
        } else {
            0.0
        };
        let speed = state
            .v
            .max(v_des)
            .max(self.settings.cold_start_min_speed_mps);
        let stride = M::NX + NU;
        self.guess.fill(0.0);
        for k in 0..=self.settings.horizon {
            let s = speed * k as f64 * self.settings.dt;
            let c = guarded("driveable_corridor", k.max(1), || {
                corridor.driveable_corridor(state.x, state.y, s)
            })?;
            c.validate(k.max(1))?;
            let zk = self
                .model
                .model_state(&State::new(c.center_x, c.center_y, c.heading, speed));
            self.guess[k * stride..k * stride + M::NX].copy_from_slice(zk.as_ref());
        }
        Ok(())
    }

    /// One solve from `guess` (and optional multipliers) with wall-clock `limit`.
    fn solve_from(
        &mut self,
        guess: &[f64],
        multipliers: Option<&Multipliers>,
        kind: StartKind,
        limit: Option<Duration>,
    ) -> (StartKind, Result<Solution, String>, Duration) {
        let t = self
            .transcription
            .as_mut()
            .expect("transcribed before solving");
        let started = Instant::now();
        if let Err(e) = t.set_initial_guess(guess) {
            return (kind, Err(e.to_string()), started.elapsed());
        }
        self.solver.set_time_limit(limit);
        let mut out = self.spare_solutions.pop().unwrap_or_else(Solution::empty);
        let result = match self
            .solver
            .solve_into(t as &mut dyn Nlp, multipliers, &mut out)
        {
            Ok(()) => Ok(out),
            Err(e) => {
                self.spare_solutions.push(out);
                Err(e.to_string())
            }
        };
        let result = result.and_then(|s| {
            if s.x.iter().all(|v| v.is_finite()) {
                Ok(s)
            } else {
                Err("solver returned a non-finite point".into())
            }
        });
        (kind, result, started.elapsed())
    }

    /// The keep-out circles worth a multi-start: ahead of the vehicle (not yet passed) and
    /// within reach of the horizon, each with the sides (`+1` left, `-1` right of the corridor)
    /// that leave the vehicle's reference point room to pass between circle and boundary.
    fn relevant_circles(&self, state: &State) -> Vec<(f64, f64, f64, Vec<f64>)> {
        let steps = &self.data.steps;
        let reach = steps.last().map_or(0.0, |c| {
            ((c.corridor.center_x - state.x).powi(2) + (c.corridor.center_y - state.y).powi(2))
                .sqrt()
        });
        let (sh, ch) = state.psi.sin_cos();
        let mut out = Vec::new();
        for (_, ox, oy, r) in keep_out_circles(steps) {
            let ahead = (ox - state.x) * ch + (oy - state.y) * sh;
            if ahead < -r || ahead > reach + r + self.settings.multi_start_margin_m {
                continue;
            }
            // The corridor sample nearest to the circle decides the room on each side.
            let nearest = steps.iter().map(|s| &s.corridor).min_by(|a, b| {
                let da = (a.center_x - ox).powi(2) + (a.center_y - oy).powi(2);
                let db = (b.center_x - ox).powi(2) + (b.center_y - oy).powi(2);
                da.total_cmp(&db)
            });
            let Some(c) = nearest else { continue };
            let lateral = c.lateral_offset(ox, oy);
            let mut sides = Vec::new();
            if c.left - (lateral + r) > 0.0 {
                sides.push(1.0);
            }
            if c.right - (r - lateral) > 0.0 {
                sides.push(-1.0);
            }
            out.push((ox, oy, r, sides));
        }
        out
    }

    /// Pushes every guessed position that lies within a keep-out circle (plus the margin) to
    /// the circle's `side` (`+1` left, `-1` right of the corridor heading). Returns whether any
    /// point moved.
    fn push_guess(&self, w: &mut [f64], circles: &[(f64, f64, f64)], side: f64) -> bool {
        let stride = M::NX + NU;
        let margin = self.settings.multi_start_margin_m;
        let mut moved = false;
        for k in 1..=self.settings.horizon {
            let start = k * stride;
            let z = M::vector(|i| w[start + i]);
            let api = self.model.api_state(&z);
            let c: &CorridorSample = &self.data.steps[k - 1].corridor;
            let (nx, ny) = c.left_normal();
            let (mut x, mut y) = (api.x, api.y);
            for &(ox, oy, r) in circles {
                let (dx, dy) = (x - ox, y - oy);
                if dx * dx + dy * dy < (r + margin).powi(2) {
                    let lateral = nx * dx + ny * dy;
                    let shift = side * (r + margin) - lateral;
                    x += shift * nx;
                    y += shift * ny;
                    moved = true;
                }
            }
            // Only the components that depend on the position change; a model's other
            // states (beyond the API's four) keep their guessed values.
            let base = self.model.model_state(&api);
            let pushed = self.model.model_state(&State::new(x, y, api.psi, api.v));
            for i in 0..M::NX {
                if pushed.as_ref()[i] != base.as_ref()[i] {
                    w[start + i] = pushed.as_ref()[i];
                }
            }
        }
        moved
    }

    /// The safe plan when no solve was usable: the previous optimal plan's remaining controls
    /// re-simulated from the measured state, if that rollout still satisfies this step's
    /// constraints (corridor, user constraints, bounds) to [`PREVIOUS_PLAN_TOLERANCE`] or at least
    /// violates them less than braking does, and does not leave the corridor further than
    /// braking would ([`REPLAY_CORRIDOR_MARGIN_M`]); otherwise braking as hard as the limits allow
    /// (down to standstill, never reversing) while steering, within the steering limit, towards
    /// the corridor's centre line ahead. The corridor callable is guarded: if it panics or
    /// returns an unusable sample the wheels are held straight. Either way the controls are
    /// clamped to the actuator limits and, when the vehicle has one, to its steering-rate limit
    /// (from the last applied steering angle on).
    #[allow(clippy::too_many_arguments)]
    fn fallback(
        &mut self,
        z0: &M::Vector<f64>,
        corridor: &dyn DriveableCorridor,
        reason: FallbackReason,
        iterations: usize,
        solve_time: Duration,
        starts: usize,
        started: Instant,
    ) -> Plan {
        let horizon = self.settings.horizon;
        let from_previous = self.previous.as_mut().and_then(|p| {
            if p.remaining.is_empty() {
                None
            } else {
                let mut controls = p.remaining.clone();
                p.remaining.remove(0);
                let last = *controls.last().expect("non-empty");
                controls.resize(horizon, last);
                Some(controls)
            }
        });
        let braking = self.rollout(z0, corridor, None);
        let braking_violation = self.rollout_violation(z0, &braking);
        let (kind, rollout) = match from_previous {
            Some(c) => {
                let previous = self.rollout(z0, corridor, Some(&c));
                let v = self.rollout_violation(z0, &previous);
                // (NaN, no corridor samples: not counted as leaving.)
                let leaves_further = self.rollout_corridor_excess(&previous.states)
                    > self.rollout_corridor_excess(&braking.states) + REPLAY_CORRIDOR_MARGIN_M;
                if !leaves_further && (v <= PREVIOUS_PLAN_TOLERANCE || v <= braking_violation) {
                    (FallbackKind::PreviousPlan, previous)
                } else {
                    (FallbackKind::Braking, braking)
                }
            }
            None => (FallbackKind::Braking, braking),
        };
        // Without a previous plan the warm start is gone; the next solve starts cold.
        if kind == FallbackKind::Braking {
            self.previous = None;
        }
        let corridor_excess_m = self.rollout_corridor_excess(&rollout.states);
        let Rollout {
            states,
            controls: applied,
            lateral_accel,
            ..
        } = rollout;
        Plan {
            control: applied[0],
            states,
            controls: applied,
            lateral_accel,
            diagnostics: Diagnostics {
                status: PlanStatus::Fallback { reason, kind },
                iterations,
                step_time: started.elapsed(),
                solve_time,
                starts,
                chosen_start: StartKind::None,
                cost: Default::default(),
                objective: f64::NAN,
                max_violation: f64::NAN,
                corridor_excess_m,
                corridor_multiplier_max: f64::NAN,
                deadline_missed: false,
                skipped_starts: 0,
                desired_speed_clamped: None,
            },
        }
    }

    /// A fallback rollout from the model state `z0` over the horizon: `planned` controls, or
    /// braking towards the centre line when `None`; clamped to the actuator limits, to the
    /// steering-rate limit (from the last applied steering angle on) and, by moving the
    /// steering towards straight within what the rate allows, to the lateral-acceleration
    /// limit at the start of each interval (where the rate limit leaves no such angle, the
    /// one closest to straight).
    fn rollout(
        &self,
        z0: &M::Vector<f64>,
        corridor: &dyn DriveableCorridor,
        planned: Option<&[Control]>,
    ) -> Rollout<M::Vector<f64>> {
        let limits = *self.model.limits();
        let horizon = self.settings.horizon;
        let dt = self.settings.dt;
        let mut z = *z0;
        let mut out = Rollout {
            states: Vec::with_capacity(horizon),
            model_states: Vec::with_capacity(horizon),
            controls: Vec::with_capacity(horizon),
            lateral_accel: Vec::with_capacity(horizon),
        };
        let mut previous_steer = self.last_applied.map(|u| u.steer);
        for k in 0..horizon {
            let api = self.model.api_state(&z);
            let u = match planned {
                Some(c) => limits.clamp_control(&c[k.min(c.len().saturating_sub(1))]),
                None => {
                    let lookahead = (api.v.max(0.0) * 1.0).max(3.0);
                    let c = catch_unwind(AssertUnwindSafe(|| {
                        corridor.driveable_corridor(api.x, api.y, lookahead)
                    }));
                    let steer = match c {
                        Ok(c) if c.validate(1).is_ok() => {
                            let bearing = (c.center_y - api.y).atan2(c.center_x - api.x);
                            wrap_angle(bearing - api.psi)
                        }
                        _ => 0.0,
                    };
                    let steer = if steer.is_finite() { steer } else { 0.0 };
                    let accel = limits.accel_min_mps2.max(-api.v.max(0.0) / dt);
                    limits.clamp_control(&Control::new(accel, steer))
                }
            };
            let steer = limits.rate_limited_steer(previous_steer, u.steer, dt);
            let u = limits.clamp_control(&Control::new(u.accel, steer));
            let u = self.lateral_limited(&z, u, previous_steer);
            previous_steer = Some(u.steer);
            out.lateral_accel
                .push(self.model.lateral_accel(&z, &[u.accel, u.steer]));
            z = rk4_step(&self.model, &z, &[u.accel, u.steer], dt);
            out.states.push(self.model.api_state(&z));
            out.model_states.push(z);
            out.controls.push(u);
        }
        out
    }

    /// `u` with its steering moved towards straight, within the steering-rate window around
    /// `previous_steer`, until the model's lateral acceleration at `(z, u)` is within the
    /// vehicle's limit (bisection; unchanged without a limit or when already within it).
    fn lateral_limited(
        &self,
        z: &M::Vector<f64>,
        u: Control,
        previous_steer: Option<f64>,
    ) -> Control {
        let limits = self.model.limits();
        let Some(limit) = limits.lateral_accel_limit() else {
            return u;
        };
        let a_lat = |steer: f64| self.model.lateral_accel(z, &[u.accel, steer]).abs();
        if a_lat(u.steer) <= limit {
            return u;
        }
        // The steering angle nearest straight that the rate limit allows.
        let straightest = limits.rate_limited_steer(previous_steer, 0.0, self.settings.dt);
        // (A NaN lateral acceleration counts as over the limit.)
        let straightest_within = a_lat(straightest) <= limit;
        if !straightest_within {
            return Control::new(u.accel, straightest);
        }
        let (mut ok, mut bad) = (straightest, u.steer);
        for _ in 0..40 {
            let mid = 0.5 * (ok + bad);
            if a_lat(mid) <= limit {
                ok = mid;
            } else {
                bad = mid;
            }
        }
        Control::new(u.accel, ok)
    }

    /// How badly a fallback rollout violates this step's problem: the largest violation of a
    /// user constraint or bound, or of the corridor (m) — for a soft corridor too. Infinite
    /// when it cannot be evaluated (no transcription, non-finite values).
    fn rollout_violation(&mut self, z0: &M::Vector<f64>, rollout: &Rollout<M::Vector<f64>>) -> f64 {
        let (states, controls) = (&rollout.model_states, &rollout.controls);
        let Some(t) = self.transcription.as_mut() else {
            return f64::INFINITY;
        };
        let layout = t.layout().clone();
        if states.len() != layout.horizon() || controls.len() != layout.horizon() {
            return f64::INFINITY;
        }
        let mut w = vec![0.0; layout.num_variables()];
        w[layout.state_range(0)].copy_from_slice(z0.as_ref());
        for k in 0..layout.horizon() {
            let r = layout.control_range(k);
            w[r.start] = controls[k].accel;
            w[r.start + 1] = controls[k].steer;
            w[layout.state_range(k + 1)].copy_from_slice(states[k].as_ref());
        }
        t.fit_slacks(&mut w);
        let nlp = t.max_violation(&w).map(|v| v.max).unwrap_or(f64::INFINITY);
        let excess = t.corridor_excess(&w).map(|e| e.0).unwrap_or(f64::INFINITY);
        let v = nlp.max(excess);
        if v.is_nan() {
            f64::INFINITY
        } else {
            v
        }
    }

    /// The largest distance of `states[k - 1]` outside this step's corridor sample `k`, m;
    /// NaN when the step has no samples.
    fn rollout_corridor_excess(&self, states: &[State]) -> f64 {
        if self.data.steps.len() != states.len() || states.is_empty() {
            return f64::NAN;
        }
        states
            .iter()
            .zip(&self.data.steps)
            .map(|(z, s)| {
                s.corridor
                    .boundaries()
                    .iter()
                    .map(|h| h.ax * z.x + h.ay * z.y - h.b)
                    .fold(0.0f64, f64::max)
            })
            .fold(0.0f64, f64::max)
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

/// The keep-out circles `(k, x, y, r)` among the steps' constraints, from their kinds' geometry
/// (each circle once, with the first step that has it).
fn keep_out_circles(steps: &[StepData]) -> Vec<(usize, f64, f64, f64)> {
    let mut out: Vec<(usize, f64, f64, f64)> = Vec::new();
    for (i, s) in steps.iter().enumerate() {
        for c in s.constraints.iter().filter_map(|c| c.kind().circle()) {
            let (x, y, r) = (c.center_x, c.center_y, c.radius);
            if !out
                .iter()
                .any(|o| (o.1 - x).abs() < 1e-9 && (o.2 - y).abs() < 1e-9 && (o.3 - r).abs() < 1e-9)
            {
                out.push((i + 1, x, y, r));
            }
        }
    }
    out
}

/// Writes into `out` the previous multipliers shifted by one step, like the primal guess
/// (resizing `out`'s vectors, which allocates only when they grow); `false` (and `out`
/// unspecified) when the number of user constraints per step does not line up.
fn shift_multipliers(
    layout: &Layout,
    prev: &Previous,
    user_counts: &[usize],
    out: &mut Multipliers,
) -> bool {
    let n = layout.num_variables();
    let m = layout.num_constraints();
    let pm = &prev.multipliers;
    if pm.g.len() != m || pm.x_lower.len() != n || pm.x_upper.len() != n {
        return false;
    }
    let horizon = layout.horizon();
    // User counts must match shifted: step k now has what step k + 1 had.
    let shifted_ok = user_counts.len() == horizon
        && prev.user_counts.len() == horizon
        && (1..horizon).all(|k| user_counts[k - 1] == prev.user_counts[k])
        && user_counts[horizon - 1] == prev.user_counts[horizon - 1];
    if !shifted_ok {
        return false;
    }
    for (v, len) in [
        (&mut out.g, m),
        (&mut out.x_lower, n),
        (&mut out.x_upper, n),
    ] {
        v.clear();
        v.resize(len, 0.0);
    }
    layout.shift_guess(&pm.x_lower, &mut out.x_lower);
    layout.shift_guess(&pm.x_upper, &mut out.x_upper);
    out.g[layout.initial_rows()].copy_from_slice(&pm.g[layout.initial_rows()]);
    for k in 0..horizon {
        let from = (k + 1).min(horizon - 1);
        out.g[layout.dynamics_rows(k)].copy_from_slice(&pm.g[layout.dynamics_rows(from)]);
    }
    for k in 1..=horizon {
        let from = (k + 1).min(horizon);
        out.g[layout.corridor_rows(k)].copy_from_slice(&pm.g[layout.corridor_rows(from)]);
        out.g[layout.user_rows(k)].copy_from_slice(&pm.g[layout.user_rows(from)]);
    }
    // Model-owned rows of stage k = 0..N-1 take stage k + 1's, the last repeated.
    for k in 0..horizon {
        let from = (k + 1).min(horizon - 1);
        let (to, src) = (
            layout.lateral_accel_rows(k),
            layout.lateral_accel_rows(from),
        );
        out.g[to].copy_from_slice(&pm.g[src]);
        if let (Some(to), Some(src)) = (layout.steer_rate_row(k), layout.steer_rate_row(from)) {
            out.g[to] = pm.g[src];
        }
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;
    use corridor_api::NoConstraints;
    use corridor_nlp::SolverError;

    /// What the fake real-time iteration does to the start point before returning it.
    #[derive(Clone, Copy)]
    enum Fake {
        /// The start point as it is (a dynamically feasible rollout on the centre line).
        Start,
        /// The start point with a 5 cm jump in `x` at step 3 (a large dynamics residual).
        Residual,
        /// A slight left steering everywhere, states left as guessed: each step's residual is
        /// below 1 cm, but driven for the horizon the controls leave the corridor.
        SteerOff,
    }

    struct FakeRti(Fake);

    impl NlpSolver for FakeRti {
        fn name(&self) -> &str {
            "fake-rti"
        }
        fn set_time_limit(&mut self, _: Option<Duration>) {
            // Returns at once: nothing to cut short.
        }
        fn solve(
            &mut self,
            nlp: &mut dyn Nlp,
            _warm: Option<&Multipliers>,
        ) -> Result<Solution, SolverError> {
            let mut x = vec![0.0; nlp.num_variables()];
            nlp.initial_point(&mut x);
            let layout = Layout::new(PLANNER_TEST_N, 4, NU, &[0; PLANNER_TEST_N]);
            match self.0 {
                Fake::Start => {}
                Fake::Residual => x[layout.state_index(3)] += 0.05,
                Fake::SteerOff => {
                    for k in 0..PLANNER_TEST_N {
                        x[layout.control_index(k) + 1] = 0.025;
                    }
                }
            }
            solution_at(nlp, x, SolveStatus::Acceptable)
        }
    }

    /// A fake backend's one-iteration answer `x` with `status`: its objective and
    /// constraints evaluated, zero multipliers.
    fn solution_at(
        nlp: &mut dyn Nlp,
        x: Vec<f64>,
        status: SolveStatus,
    ) -> Result<Solution, SolverError> {
        let (n, m) = (nlp.num_variables(), nlp.num_constraints());
        let mut g = vec![0.0; m];
        nlp.constraints(&x, &mut g)?;
        Ok(Solution {
            status,
            objective: nlp.objective(&x)?,
            x,
            g,
            multipliers: Multipliers::zeros(n, m),
            iterations: 1,
            solve_time: Duration::ZERO,
        })
    }

    const PLANNER_TEST_N: usize = 20;

    fn plan_with(fake: Fake) -> Plan {
        let settings = PlannerSettings::default().with_horizon(PLANNER_TEST_N, 0.075);
        let mut planner = TrajectoryPlanner::<KinematicBicycle>::new(
            KinematicBicycle::paper(),
            settings,
            Box::new(FakeRti(fake)),
        )
        .unwrap();
        let road = |x: f64, _y: f64, s: f64| CorridorSample::new(x + s, 0.0, 0.0, 0.5, 0.5);
        let speed = |_x: f64, _y: f64, _k: usize| 10.0;
        let state = State::new(0.0, 0.0, 0.0, 10.0);
        planner.step(&state, &speed, &road, &NoConstraints).unwrap()
    }

    #[test]
    fn real_time_iterations_are_rolled_out_and_checked() {
        assert!(is_real_time_iteration("sqp-rti") && !is_real_time_iteration("sqp"));
        // Feasible: applied, and the plan's states are the model's rollout of its controls.
        let plan = plan_with(Fake::Start);
        assert_eq!(
            plan.diagnostics.status,
            PlanStatus::Optimal(SolveStatus::Acceptable)
        );
        let model = KinematicBicycle::paper();
        let mut z = model.model_state(&State::new(0.0, 0.0, 0.0, 10.0));
        for (u, planned) in plan.controls.iter().zip(&plan.states) {
            z = rk4_step(&model, &z, &[u.accel, u.steer], 0.075);
            let s = model.api_state(&z);
            assert!((s.x - planned.x).abs() < 1e-12 && (s.y - planned.y).abs() < 1e-12);
        }
        // A large dynamics residual: refused.
        let plan = plan_with(Fake::Residual);
        match plan.diagnostics.status {
            PlanStatus::Fallback {
                reason: FallbackReason::Infeasible(r),
                ..
            } => assert!((r - 0.05).abs() < 1e-9, "{r}"),
            other => panic!("{other:?}"),
        }
        // Controls that leave the corridor when driven: refused, whatever the QP's states said.
        let plan = plan_with(Fake::SteerOff);
        match plan.diagnostics.status {
            PlanStatus::Fallback {
                reason: FallbackReason::Infeasible(v),
                ..
            } => assert!(v > 0.1, "{v}"), // the rollout's excursion, not the residual

            other => panic!("{other:?}"),
        }
    }

    /// A backend that always fails: every step falls back.
    struct Failing;

    impl NlpSolver for Failing {
        fn name(&self) -> &str {
            "failing"
        }
        fn set_time_limit(&mut self, _: Option<Duration>) {
            // Fails at once: no time limit to honour.
        }
        fn solve(
            &mut self,
            _nlp: &mut dyn Nlp,
            _warm: Option<&Multipliers>,
        ) -> Result<Solution, SolverError> {
            Err(SolverError::InvalidProblem("test: no solve".into()))
        }
    }

    /// The braking fallback of the paper car with `limits`, whose solver always fails, at
    /// `speed` (m/s) on a straight road whose centre is 4 m to the left (braking steers hard
    /// towards it), after `applied` steering (rad) if given. Asserts that it is the braking
    /// fallback.
    fn braking_fallback(limits: corridor_models::Limits, speed: f64, applied: Option<f64>) -> Plan {
        let car = KinematicBicycle::new(2.67, 2.10, limits).unwrap();
        let settings = PlannerSettings::default().with_horizon(PLANNER_TEST_N, 0.075);
        let mut planner =
            TrajectoryPlanner::<KinematicBicycle>::new(car, settings, Box::new(Failing)).unwrap();
        let road = |x: f64, _y: f64, s: f64| CorridorSample::new(x + s, 4.0, 0.0, 6.0, 6.0);
        let desired = move |_x: f64, _y: f64, _k: usize| speed;
        if let Some(steer) = applied {
            planner.set_applied_control(Control::new(0.0, steer));
        }
        let state = State::new(0.0, 0.0, 0.0, speed);
        let plan = planner
            .step(&state, &desired, &road, &NoConstraints)
            .unwrap();
        assert!(matches!(
            plan.diagnostics.status,
            PlanStatus::Fallback {
                kind: FallbackKind::Braking,
                ..
            }
        ));
        plan
    }

    #[test]
    fn the_braking_fallback_respects_the_steering_rate_limit() {
        let rate = 0.3;
        let limits = corridor_models::Limits {
            steer_rate_max_radps: Some(rate),
            ..corridor_models::Limits::PAPER
        };
        let plan = braking_fallback(limits, 10.0, Some(-0.1));
        let step = rate * 0.075;
        let mut before = -0.1;
        for u in &plan.controls {
            assert!(
                (u.steer - before).abs() <= step + 1e-12,
                "{} after {before}",
                u.steer
            );
            before = u.steer;
        }
        // It does steer towards the centre, as fast as allowed at first.
        assert!((plan.controls[0].steer - (-0.1 + step)).abs() < 1e-12);
        assert_eq!(plan.lateral_accel.len(), PLANNER_TEST_N);
    }

    #[test]
    fn the_braking_fallback_respects_the_lateral_acceleration_limit() {
        let limit = 2.0;
        let limits = corridor_models::Limits {
            lateral_accel_max_mps2: Some(limit),
            ..corridor_models::Limits::PAPER
        };
        // At 15 m/s, braking towards the centre would steer far past 2 m/s².
        let plan = braking_fallback(limits, 15.0, None);
        let peak = plan
            .lateral_accel
            .iter()
            .fold(0.0f64, |m, a| m.max(a.abs()));
        assert!(peak <= limit + 1e-9, "peak lateral acceleration {peak}");
        // The limit binds (the car still steers towards the centre as hard as allowed).
        assert!(peak > limit - 1e-3, "peak lateral acceleration {peak}");
        assert!(plan.controls[0].steer > 0.0);
    }

    /// A backend whose first solve "succeeds" with `control` held over the horizon (its point
    /// the model's rollout of it, so every dynamics row holds) and whose later solves fail.
    struct OnceThenFail {
        model: KinematicBicycle,
        control: Control,
        solves: usize,
    }

    impl NlpSolver for OnceThenFail {
        fn name(&self) -> &str {
            "once-then-fail"
        }
        fn set_time_limit(&mut self, _: Option<Duration>) {
            // Returns at once: nothing to cut short.
        }
        fn solve(
            &mut self,
            nlp: &mut dyn Nlp,
            _warm: Option<&Multipliers>,
        ) -> Result<Solution, SolverError> {
            self.solves += 1;
            if self.solves > 1 {
                return Err(SolverError::InvalidProblem("test: no solve".into()));
            }
            let mut x = vec![0.0; nlp.num_variables()];
            nlp.initial_point(&mut x);
            let layout = Layout::new(PLANNER_TEST_N, 4, NU, &[0; PLANNER_TEST_N]);
            let u = [self.control.accel, self.control.steer];
            for k in 0..PLANNER_TEST_N {
                let s = layout.state_index(k);
                let z = [x[s], x[s + 1], x[s + 2], x[s + 3]];
                x[layout.control_range(k)].copy_from_slice(&u);
                let next = rk4_step(&self.model, &z, &u, 0.075);
                x[layout.state_range(k + 1)].copy_from_slice(&next);
            }
            solution_at(nlp, x, SolveStatus::Solved)
        }
    }

    /// Campaign run 1:95's failure, rebuilt: a plan is applied, then the measured state is
    /// 0.29 m from the corridor's left edge heading out at 0.29 rad (the plant's mismatch and
    /// the noise), no solve succeeds, and the previous plan's replay (too little steering
    /// towards the centre) leaves the corridor further than braking does, though by less than
    /// `PREVIOUS_PLAN_TOLERANCE`: the fallback must brake, not replay.
    #[test]
    fn a_replay_that_leaves_the_corridor_further_than_braking_is_refused() {
        let limits = corridor_models::Limits {
            lateral_accel_max_mps2: Some(4.0),
            steer_rate_max_radps: Some(0.5),
            ..corridor_models::Limits::PAPER
        };
        let car = KinematicBicycle::new(2.67, 2.10, limits).unwrap();
        let held = Control::new(2.5, -0.12);
        let settings = PlannerSettings::default().with_horizon(PLANNER_TEST_N, 0.075);
        let solver = OnceThenFail {
            model: car,
            control: held,
            solves: 0,
        };
        let mut planner =
            TrajectoryPlanner::<KinematicBicycle>::new(car, settings, Box::new(solver)).unwrap();
        let speed = |_x: f64, _y: f64, _k: usize| 10.8;
        // 1. A wide road: the held control is a feasible plan, applied.
        let wide = |x: f64, _y: f64, s: f64| CorridorSample::new(x + s, 0.0, 0.0, 10.0, 10.0);
        let first = planner
            .step(
                &State::new(0.0, 0.0, 0.0, 5.3),
                &speed,
                &wide,
                &NoConstraints,
            )
            .unwrap();
        assert_eq!(
            first.diagnostics.status,
            PlanStatus::Optimal(SolveStatus::Solved)
        );
        // 2. The 3.05 m corridor of run 1:95 (1.25 m left, 1.80 m right of the centre line).
        let narrow = |x: f64, _y: f64, s: f64| CorridorSample::new(x + s, 0.0, 0.0, 1.25, 1.80);
        let state = State::new(0.4, 0.96, 0.29, 5.3);
        let z0 = planner.model().model_state(&state);
        let excess = |states: &[State]| states.iter().fold(0.0f64, |m, z| m.max(z.y - 1.25));
        let replay = planner.rollout(&z0, &narrow, Some(&[held; PLANNER_TEST_N]));
        let braking = planner.rollout(&z0, &narrow, None);
        let (replay_excess, braking_excess) = (excess(&replay.states), excess(&braking.states));
        // The situation: both leave, the replay by more, but within the 1 m tolerance.
        assert!(
            replay_excess > braking_excess + REPLAY_CORRIDOR_MARGIN_M
                && replay_excess < PREVIOUS_PLAN_TOLERANCE,
            "replay {replay_excess}, braking {braking_excess}"
        );
        let plan = planner
            .step(&state, &speed, &narrow, &NoConstraints)
            .unwrap();
        match plan.diagnostics.status {
            PlanStatus::Fallback { kind, .. } => assert_eq!(kind, FallbackKind::Braking),
            other => panic!("{other:?}"),
        }
        assert!((plan.diagnostics.corridor_excess_m - braking_excess).abs() < 1e-9);
    }

    #[test]
    fn step_is_step_model_from_the_api_state() {
        let settings = PlannerSettings::default().with_horizon(PLANNER_TEST_N, 0.075);
        let make = || {
            TrajectoryPlanner::<KinematicBicycle>::new(
                KinematicBicycle::paper(),
                settings.clone(),
                Box::new(FakeRti(Fake::Start)),
            )
            .unwrap()
        };
        let road = |x: f64, _y: f64, s: f64| CorridorSample::new(x + s, 0.0, 0.0, 0.5, 0.5);
        let speed = |_x: f64, _y: f64, _k: usize| 10.0;
        let state = State::new(0.0, 0.1, 0.0, 10.0);
        let a = make().step(&state, &speed, &road, &NoConstraints).unwrap();
        let mut p = make();
        let b = p
            .step_model(&state.to_array(), &speed, &road, &NoConstraints)
            .unwrap();
        assert_eq!(a.controls, b.controls);
        assert_eq!(a.states, b.states);
        assert_eq!(p.last_problem().initial_model_state, None);
        // A non-finite model state is refused naming the entry.
        let err = p
            .step_model(&[0.0, f64::NAN, 0.0, 1.0], &speed, &road, &NoConstraints)
            .unwrap_err();
        assert!(err.to_string().contains("entry 1"), "{err}");
    }

    #[test]
    fn braking_rollout_survives_a_failing_corridor_and_stays_in_the_limits() {
        let settings = PlannerSettings::default().with_horizon(PLANNER_TEST_N, 0.075);
        let planner = TrajectoryPlanner::<KinematicBicycle>::new(
            KinematicBicycle::paper(),
            settings,
            Box::new(FakeRti(Fake::Start)),
        )
        .unwrap();
        let limits = *planner.model().limits();
        let state = State::new(0.0, 4.0, 0.3, 10.0);
        let panics = |_x: f64, _y: f64, _s: f64| -> CorridorSample { panic!("map server down") };
        let nan = |_x: f64, _y: f64, _s: f64| CorridorSample::new(f64::NAN, 0.0, 0.0, 2.5, 2.5);
        let fine = |x: f64, _y: f64, s: f64| CorridorSample::new(x + s, 0.0, 0.0, 2.5, 2.5);
        for (name, corridor) in [
            ("panics", &panics as &dyn DriveableCorridor),
            ("nan", &nan),
            ("fine", &fine),
        ] {
            let z0 = planner.model().model_state(&state);
            let r = planner.rollout(&z0, corridor, None);
            let (states, controls) = (r.states, r.controls);
            assert_eq!(states.len(), PLANNER_TEST_N);
            let mut v_prev = state.v;
            for (z, u) in states.iter().zip(&controls) {
                assert!(
                    z.x.is_finite() && z.y.is_finite() && z.psi.is_finite(),
                    "{name}"
                );
                assert!(z.v >= 0.0 && z.v <= v_prev + 1e-12, "{name}: {z:?}");
                v_prev = z.v;
                assert!(u.accel >= limits.accel_min_mps2 && u.accel <= 0.0, "{name}");
                assert!(u.steer.abs() <= limits.steer_max_rad, "{name}: {u:?}");
            }
            assert_eq!(controls[0].accel, limits.accel_min_mps2, "{name}");
            if name == "fine" {
                // 4 m left of the centre line heading away from it: steers right, at the
                // bearing of the centre line 10 m (1 s) ahead.
                let expected = (-4.0f64).atan2(10.0) - 0.3;
                assert!((controls[0].steer - expected).abs() < 1e-12, "{controls:?}");
                assert!(controls.iter().all(|u| u.steer <= 0.0), "{controls:?}");
            } else {
                assert!(controls.iter().all(|u| u.steer == 0.0), "{name}");
            }
        }
    }
}
