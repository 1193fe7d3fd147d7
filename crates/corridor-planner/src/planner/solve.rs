//! The solves of one step: from the warm start and from the multi-start's pushed guesses,
//! each with what is left of the step's wall-clock budget.

use super::warm_start::GuessSource;
use super::TrajectoryPlanner;
use crate::plan::{FallbackReason, StartKind, UnusableSolve};
use corridor_api::State;
use corridor_models::VehicleModel;
use corridor_nlp::{Multipliers, Nlp, Solution, SolveStatus};
use std::time::{Duration, Instant};

/// One solve of a step.
#[derive(Debug)]
pub(super) struct Attempt {
    /// The guess it started from.
    pub(super) start: StartKind,
    /// The backend's solution, or why there is none (the backend's error, a non-finite point).
    pub(super) result: Result<Solution, FallbackReason>,
    /// Wall time of the solve, including handing it the guess.
    pub(super) solve_time: Duration,
}

/// The solves of one step, and the starts skipped because the budget was spent.
#[derive(Debug)]
pub(super) struct Round {
    /// The solves in the order they ran (the warm start first).
    pub(super) attempts: Vec<Attempt>,
    /// Starts not solved because the deadline had passed.
    pub(super) skipped_starts: usize,
}

/// What the solves of a step add up to, for the diagnostics.
#[derive(Clone, Copy, Debug)]
pub(super) struct SolveSummary {
    /// Solver iterations over every solve.
    pub(super) iterations: usize,
    /// Wall time of every solve.
    pub(super) solve_time: Duration,
    /// Number of solves.
    pub(super) starts: usize,
    /// Whether a solve stopped at its time limit.
    pub(super) timed_out: bool,
    /// Starts skipped because the deadline had passed.
    pub(super) skipped_starts: usize,
}

impl SolveSummary {
    /// The summary of `round`.
    pub(super) fn of(round: &Round) -> Self {
        let attempts = &round.attempts;
        Self {
            iterations: attempts
                .iter()
                .map(|a| a.result.as_ref().map_or(0, |s| s.iterations))
                .sum(),
            solve_time: attempts.iter().map(|a| a.solve_time).sum(),
            starts: attempts.len(),
            timed_out: attempts
                .iter()
                .any(|a| matches!(&a.result, Ok(s) if s.status == SolveStatus::TimeLimit)),
            skipped_starts: round.skipped_starts,
        }
    }
}

/// The wall clock of one step and its budget.
#[derive(Clone, Copy, Debug)]
pub(super) struct StepClock {
    /// When the step was called.
    pub(super) started: Instant,
    /// The step's budget ([`PlannerSettings::deadline`](crate::PlannerSettings::deadline)).
    deadline: Option<Duration>,
}

impl StepClock {
    /// A clock started now, with budget `deadline`.
    pub(super) fn start(deadline: Option<Duration>) -> Self {
        Self {
            started: Instant::now(),
            deadline,
        }
    }

    /// What is left of the step's budget (`None`: no deadline).
    pub(super) fn time_left(&self) -> Option<Duration> {
        self.deadline
            .map(|d| d.saturating_sub(self.started.elapsed()))
    }

    /// Whether a step with a deadline missed it: a solve hit its time limit, a start was
    /// skipped, or the step took longer than the budget (`step_time`).
    pub(super) fn missed(&self, summary: &SolveSummary, step_time: Duration) -> bool {
        self.deadline.is_some_and(|budget| {
            summary.timed_out || summary.skipped_starts > 0 || step_time > budget
        })
    }
}

impl<M: VehicleModel, const NS: usize> TrajectoryPlanner<M, NS> {
    /// Every solve of this step: from the guess (with the shifted multipliers when they line
    /// up with `user_counts`), then, in the default formulation, from guesses pushed around
    /// keep-out circles. `self.guess` is as before afterwards.
    pub(super) fn solve_round(
        &mut self,
        state: &State,
        guess: GuessSource,
        user_counts: &[usize],
        clock: &StepClock,
    ) -> Round {
        let mut warm_multipliers = std::mem::take(&mut self.scratch.warm_multipliers);
        let have_warm_multipliers =
            self.shift_warm_multipliers(guess, user_counts, &mut warm_multipliers);
        let mut round = Round {
            attempts: std::mem::take(&mut self.scratch.attempts),
            skipped_starts: 0,
        };
        round.attempts.clear();
        // (Moved out for the solves and put back below: the guess is not needed meanwhile.)
        let primary = std::mem::take(&mut self.guess);
        let multipliers = have_warm_multipliers.then_some(&warm_multipliers);
        self.attempt(
            &mut round,
            &primary,
            multipliers,
            StartKind::WarmStart,
            clock,
        );
        self.scratch.warm_multipliers = warm_multipliers;
        if let Some(options) = self.settings.formulation.careful() {
            let margin = options.multi_start_margin_m;
            self.solve_pushed_starts(&mut round, state, &primary, margin, clock);
        }
        self.guess = primary;
        round
    }

    /// One solve from `guess` into `round`, or a skipped start once the budget is spent.
    pub(super) fn attempt(
        &mut self,
        round: &mut Round,
        guess: &[f64],
        multipliers: Option<&Multipliers>,
        start: StartKind,
        clock: &StepClock,
    ) {
        match clock.time_left() {
            Some(left) if left.is_zero() => round.skipped_starts += 1,
            left => {
                let attempt = self.solve_from(guess, multipliers, start, left);
                round.attempts.push(attempt);
            }
        }
    }

    /// One solve from `guess` (and optional multipliers) with wall-clock `limit`.
    fn solve_from(
        &mut self,
        guess: &[f64],
        multipliers: Option<&Multipliers>,
        start: StartKind,
        limit: Option<Duration>,
    ) -> Attempt {
        let t = self
            .transcription
            .as_mut()
            .expect("transcribed before solving");
        let started = Instant::now();
        if let Err(e) = t.set_initial_guess(guess) {
            return Attempt {
                start,
                result: Err(FallbackReason::Unusable(UnusableSolve::Guess(e))),
                solve_time: started.elapsed(),
            };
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
                Err(FallbackReason::SolverError(e))
            }
        };
        let result = result.and_then(|s| {
            if s.x.iter().all(|v| v.is_finite()) {
                Ok(s)
            } else {
                Err(FallbackReason::Unusable(UnusableSolve::NonFinitePoint))
            }
        });
        Attempt {
            start,
            result,
            solve_time: started.elapsed(),
        }
    }
}
