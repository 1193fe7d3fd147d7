//! What a planner step returns.

use crate::settings_error::SettingsError;
use corridor_api::{ApiError, Control, State};
use corridor_mpc::{CostTerms, DataError};
use corridor_nlp::{EvalError, SolveStatus, SolverError};
use std::time::Duration;
use thiserror::Error;

/// Why a step applied a fallback plan instead of a fresh optimal one.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum FallbackReason {
    /// The solver stopped without converging (iteration or time limit, infeasible, …).
    Solver(SolveStatus),
    /// The solver could not run or a callback failed (labelled `solver-error`).
    SolverError(SolverError),
    /// The planner could not use or check what a solve returned (labelled `solver-error`).
    Unusable(UnusableSolve),
    /// No solve was attempted (labelled `solver-error`).
    NoSolve,
    /// A solution was refused for violating a constraint by this much (in the constraint's
    /// units): the solver reported success but the point violates a constraint beyond the
    /// feasibility tolerance, a soft-corridor plan leaves the corridor further than the car
    /// already is, or a real-time iteration's rollout misses its checks. Labelled
    /// `constraint-violation` (the solver's own local-infeasibility status is
    /// `Solver(SolveStatus::Infeasible)`, labelled `infeasible`).
    Infeasible(f64),
}

/// Why the planner could not use what a solve returned.
#[derive(Clone, Debug, Error, PartialEq)]
#[non_exhaustive]
pub enum UnusableSolve {
    /// The start guess could not be handed to the transcription.
    #[error("the start guess was refused: {0}")]
    Guess(DataError),
    /// The returned point has a NaN or infinite entry.
    #[error("the solver returned a non-finite point")]
    NonFinitePoint,
    /// A real-time iteration's point has the wrong length.
    #[error("the real-time iteration's point has {len} entries, the problem {expected}")]
    PointLength {
        /// Its length.
        len: usize,
        /// The problem's number of variables.
        expected: usize,
    },
    /// Evaluating the problem at the returned point failed (checking it, or rolling out a
    /// real-time iteration's plan).
    #[error("checking the returned point failed: {0}")]
    Evaluation(EvalError),
}

/// Which safe plan a fallback applied.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FallbackKind {
    /// The last optimal plan's remaining controls, re-simulated from the current state.
    PreviousPlan,
    /// Braking as hard as the limits allow while steering towards the corridor's centre.
    Braking,
}

/// A solved plan whose soft corridor was left by more than this, m, is reported as
/// [`PlanStatus::CorridorSoftened`] (1 cm).
pub const CORRIDOR_SOFTENED_FLAG_M: f64 = 0.01;

/// Whether a plan is a fresh optimum or a fallback.
#[derive(Clone, Debug, PartialEq)]
pub enum PlanStatus {
    /// The solver converged (to the requested or acceptable tolerance) and the plan is
    /// feasible; or, with [`SolveStatus::StepTaken`], a real-time iteration's step whose
    /// rollout passed the planner's checks.
    Optimal(SolveStatus),
    /// The solver converged on the problem with a soft corridor (see
    /// [`corridor_mpc::CorridorConstraint::Soft`]) and the plan satisfies every constraint of
    /// it, but its positions leave the corridor by more than [`CORRIDOR_SOFTENED_FLAG_M`]:
    /// the hard problem was infeasible (or the penalty too small) and this is the plan that
    /// leaves it least, e.g. the way back from a start outside the corridor. Not a fallback.
    CorridorSoftened {
        /// The solver's status.
        status: SolveStatus,
        /// Largest distance of a planned position outside the corridor, m.
        excess_m: f64,
        /// The step `k` where it occurs.
        k: usize,
    },
    /// The solver did not deliver a usable plan; a safe one was applied instead.
    Fallback {
        /// What went wrong.
        reason: FallbackReason,
        /// What was applied.
        kind: FallbackKind,
    },
    /// No step has written this plan yet ([`Plan::default`], before
    /// [`TrajectoryPlanner::step_into`](crate::TrajectoryPlanner::step_into)). Not a plan to
    /// apply.
    NotRun,
}

impl PlanStatus {
    /// Whether this is a fallback.
    pub fn is_fallback(&self) -> bool {
        matches!(self, PlanStatus::Fallback { .. })
    }

    /// Whether the plan left its (soft) corridor by more than [`CORRIDOR_SOFTENED_FLAG_M`].
    pub fn is_corridor_softened(&self) -> bool {
        matches!(self, PlanStatus::CorridorSoftened { .. })
    }

    /// A short label (`not-run`, `solved`, `acceptable`, `step_taken`,
    /// `solved:corridor-softened`, `fallback-previous:maxiterations`,
    /// `fallback-braking:infeasible` — the solver found the problem locally infeasible —,
    /// `fallback-braking:constraint-violation` — a solution was refused for violating a
    /// constraint, see [`FallbackReason::Infeasible`] —, `fallback-braking:solver-error` — the
    /// solver could not run, or its point could not be used —, …).
    pub fn label(&self) -> String {
        let solved = |s: &SolveStatus| s.label();
        match self {
            PlanStatus::NotRun => "not-run".into(),
            PlanStatus::Optimal(s) => solved(s),
            PlanStatus::CorridorSoftened { status, .. } => {
                format!("{}:corridor-softened", solved(status))
            }
            PlanStatus::Fallback { reason, kind } => {
                let kind = match kind {
                    FallbackKind::PreviousPlan => "previous",
                    FallbackKind::Braking => "braking",
                };
                let reason = match reason {
                    FallbackReason::Solver(s) => s.label(),
                    FallbackReason::SolverError(_)
                    | FallbackReason::Unusable(_)
                    | FallbackReason::NoSolve => "solver-error".into(),
                    // Not "infeasible": that is the solver's own status (`Solver(Infeasible)`).
                    FallbackReason::Infeasible(_) => "constraint-violation".into(),
                };
                format!("fallback-{kind}:{reason}")
            }
        }
    }
}

/// Which start guess produced the applied plan.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StartKind {
    /// The previous solution shifted by one step (or the cold-start guess).
    WarmStart,
    /// A guess pushed to the left of the keep-out regions.
    Left,
    /// A guess pushed to the right of the keep-out regions.
    Right,
    /// No solve produced the plan (fallback).
    None,
}

/// What happened during one planner step.
#[derive(Clone, Debug, PartialEq)]
pub struct Diagnostics {
    /// Optimal or fallback.
    pub status: PlanStatus,
    /// Solver iterations, summed over every start.
    pub iterations: usize,
    /// Wall time of the whole step (problem building, every solve, fallback).
    pub step_time: Duration,
    /// Wall time inside the solver, summed over every start.
    pub solve_time: Duration,
    /// Number of solves this step (more than one with multi-start).
    pub starts: usize,
    /// The start whose solution was applied.
    pub chosen_start: StartKind,
    /// Unweighted cost terms of the applied plan (zero for a fallback).
    pub cost: CostTerms,
    /// Objective value of the applied plan (NaN for a fallback).
    pub objective: f64,
    /// Largest constraint violation of the applied plan's optimisation point (a softened
    /// corridor is not a violation of the NLP; see `corridor_excess_m`).
    pub max_violation: f64,
    /// Largest distance of a planned position `(x_k, y_k)`, `k = 1..=N`, outside the
    /// step's corridor half-planes, m (0 when inside; for a fallback, its rollout against the
    /// step's corridor samples; NaN when there were none).
    pub corridor_excess_m: f64,
    /// Largest |multiplier| of a corridor row in the applied solution, cost per metre (NaN for
    /// a fallback). With a soft corridor the softened plan equals the hard one whenever the
    /// penalty exceeds this (exact penalty); it measures how close the penalty is to binding.
    pub corridor_multiplier_max: f64,
    /// With a [`deadline`](crate::PlannerSettings::deadline): the step's budget ran out — a
    /// solve was stopped by its time limit, a start was skipped, or the step took longer than
    /// the budget. Always `false` without a deadline.
    pub deadline_missed: bool,
    /// Multi-start (or first) solves not attempted because the deadline was spent.
    pub skipped_starts: usize,
    /// Desired speeds outside the vehicle's speed limits were clamped into them (the first
    /// such step and its value; `None` when every desired speed was within the limits).
    pub desired_speed_clamped: Option<SpeedClamp>,
}

impl Default for Diagnostics {
    /// Nothing planned yet: status [`PlanStatus::NotRun`], zero counts and times, NaN
    /// objective and violations.
    fn default() -> Self {
        Self {
            status: PlanStatus::NotRun,
            iterations: 0,
            step_time: Duration::ZERO,
            solve_time: Duration::ZERO,
            starts: 0,
            chosen_start: StartKind::None,
            cost: CostTerms::default(),
            objective: f64::NAN,
            max_violation: f64::NAN,
            corridor_excess_m: f64::NAN,
            corridor_multiplier_max: f64::NAN,
            deadline_missed: false,
            skipped_starts: 0,
            desired_speed_clamped: None,
        }
    }
}

/// A desired speed from higher-level software that the vehicle cannot drive, clamped into
/// its [`Limits`](corridor_models::Limits) (`speed_min_mps..=speed_max_mps`). Only finite
/// desired speeds are clamped, and negative ones only for a vehicle that reverses
/// (`speed_min_mps < 0`); NaN, infinite, and negative desired speeds for a vehicle that does
/// not reverse are errors ([`PlanError::InvalidInput`], naming the step and the value).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpeedClamp {
    /// The first horizon step whose desired speed was clamped.
    pub k: usize,
    /// What `desired_speed` returned there, m/s.
    pub requested: f64,
    /// What the planner used instead (the limit), m/s.
    pub used: f64,
    /// How many horizon steps of this plan were clamped.
    pub steps: usize,
}

/// A trajectory: the states `z_1..z_N`, the controls `u_0..u_{N-1}`, and the control to apply now.
///
/// [`Plan::default`] is an empty plan (no states or controls, a zero control, default
/// [`Diagnostics`]), not one to apply: the buffer to hand to
/// [`TrajectoryPlanner::step_into`](crate::TrajectoryPlanner::step_into), which overwrites
/// every field and reuses the vectors' capacity from step to step.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Plan {
    /// Planned states at `k = 1..=N` (`states[k - 1]` is `z_k`, `times[k - 1]` s from now).
    pub states: Vec<State>,
    /// The time of each planned state, `t_1..t_N`, s from now (`k dt` on a uniform grid; on
    /// a non-uniform one the sums of the stage intervals, [`crate::Horizon`]).
    pub times: Vec<f64>,
    /// Planned controls `u_0..u_{N-1}` (`controls[k]` acts from `t_k` to `t_{k+1}`, `t_0 = 0`).
    pub controls: Vec<Control>,
    /// The control to apply now (`controls[0]`).
    pub control: Control,
    /// The model's lateral acceleration `a_lat(z_k, u_k)` along the plan, `k = 0..N-1`
    /// (`lateral_accel[k]` at the start of control `k`), m/s², positive to the left — the
    /// quantity the vehicle's lateral-acceleration limit bounds (see
    /// [`corridor_models::VehicleModel::lateral_accel`]).
    pub lateral_accel: Vec<f64>,
    /// What happened.
    pub diagnostics: Diagnostics,
}

/// A planner step could not produce a plan: the input was unusable. The planner stays usable
/// for the next step.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum PlanError {
    /// A value from higher-level software (state, corridor, desired speed, constraint) is bad.
    #[error("invalid input: {0}")]
    InvalidInput(#[from] ApiError),
    /// The problem data could not be transcribed (names the step and value).
    #[error("invalid problem data: {0}")]
    InvalidData(#[from] DataError),
    /// A callable from higher-level software panicked.
    #[error("`{callable}` panicked at horizon step {k}: {message}")]
    CallablePanicked {
        /// `desired_speed`, `driveable_corridor` or `constraint_generator`.
        callable: &'static str,
        /// Horizon step.
        k: usize,
        /// The panic message.
        message: String,
    },
    /// The settings are invalid.
    #[error("invalid planner settings: {0}")]
    InvalidSettings(#[from] SettingsError),
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_refused_solution_and_an_infeasible_problem_have_different_labels() {
        let status = |reason| PlanStatus::Fallback {
            reason,
            kind: FallbackKind::Braking,
        };
        assert_eq!(
            status(FallbackReason::Solver(SolveStatus::Infeasible)).label(),
            "fallback-braking:infeasible"
        );
        assert_eq!(
            status(FallbackReason::Infeasible(0.3)).label(),
            "fallback-braking:constraint-violation"
        );
        assert_eq!(
            status(FallbackReason::Solver(SolveStatus::MaxIterations)).label(),
            "fallback-braking:maxiterations"
        );
    }
}
