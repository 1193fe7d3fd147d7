//! Which solutions of a step are usable, and the best of them: the feasibility tolerance on
//! a converged solve, the soft corridor's return rule, and the real-time iteration's rollout
//! check.

use super::solve::Attempt;
use super::TrajectoryPlanner;
use crate::plan::{FallbackReason, StartKind, UnusableSolve, CORRIDOR_SOFTENED_FLAG_M};
use corridor_api::{Control, State};
use corridor_models::{rk4_step, VehicleModel};
use corridor_nlp::{EvalError, Nlp, Solution, SolveStatus, SolverKind};

/// The fallback reason of an evaluation failing while a returned point is checked.
fn unusable(e: EvalError) -> FallbackReason {
    FallbackReason::Unusable(UnusableSolve::Evaluation(e))
}

/// Real-time iteration: the largest nonlinear residual of the initial-state and dynamics rows
/// (m, rad, m/s) after the one QP step for the step to be used at all.
///
/// A real-time iteration (a backend of kind [`SolverKind::RealTimeIteration`], reporting
/// [`SolveStatus::StepTaken`] for "one QP step was taken") is not a converged solution, so the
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

/// The usable solution a step applies.
#[derive(Debug)]
pub(super) struct Chosen {
    /// The start it came from.
    pub(super) start: StartKind,
    /// The solution (for a real-time iteration, its controls rolled out through the model).
    pub(super) solution: Solution,
    /// Its largest constraint violation, in the constraint's units.
    pub(super) violation: f64,
}

/// What the attempts of a step gave: the best usable solution, if any, and the first
/// reason a solution was not usable.
#[derive(Debug)]
pub(super) struct Choice {
    /// The usable solution with the lowest objective.
    pub(super) solution: Option<Chosen>,
    /// Why the first unusable attempt was refused.
    pub(super) failure: Option<FallbackReason>,
}

/// Whether an attempt is usable.
enum Verdict {
    /// Usable: a candidate for the step's plan.
    Usable(Chosen),
    /// Not usable.
    Refused(Refusal),
}

/// An attempt that is not usable: why, and its solution's vectors to reuse, if any.
struct Refusal {
    reason: FallbackReason,
    spare: Option<Solution>,
}

impl Verdict {
    fn refused(reason: FallbackReason, spare: Option<Solution>) -> Self {
        Verdict::Refused(Refusal { reason, spare })
    }
}

impl<M: VehicleModel, const NS: usize> TrajectoryPlanner<M, NS> {
    /// Checks every attempt (in order) and keeps the usable one with the lowest objective;
    /// the attempts' buffer goes back to the planner's scratch. A solve the deadline stopped
    /// from the warm start leaves its iterate as the next step's seed.
    pub(super) fn choose(
        &mut self,
        z0: &M::Vector<f64>,
        state: &State,
        mut attempts: Vec<Attempt>,
    ) -> Choice {
        let start_excess = self.start_excess(state);
        let mut best: Option<Chosen> = None;
        let mut failure: Option<FallbackReason> = None;
        for attempt in attempts.drain(..) {
            match self.judge(z0, attempt, start_excess) {
                Verdict::Usable(candidate) => {
                    let better = best
                        .as_ref()
                        .is_none_or(|b| candidate.solution.objective < b.solution.objective);
                    let loser = if better {
                        best.replace(candidate).map(|old| old.solution)
                    } else {
                        Some(candidate.solution)
                    };
                    self.spare_solutions.extend(loser);
                }
                Verdict::Refused(refusal) => {
                    failure.get_or_insert(refusal.reason);
                    self.spare_solutions.extend(refusal.spare);
                }
            }
        }
        self.scratch.attempts = attempts;
        Choice {
            solution: best,
            failure,
        }
    }

    /// How far the measured position is outside the corridor (step 1's half-planes), m.
    fn start_excess(&self, state: &State) -> f64 {
        self.data.steps.first().map_or(0.0, |c| {
            c.corridor
                .boundaries()
                .iter()
                .map(|h| h.ax * state.x + h.ay * state.y - h.b)
                .fold(0.0f64, f64::max)
        })
    }

    /// Whether one attempt is usable, by the rule for its backend and status.
    fn judge(&mut self, z0: &M::Vector<f64>, attempt: Attempt, start_excess: f64) -> Verdict {
        let start = attempt.start;
        let sol = match attempt.result {
            Ok(sol) => sol,
            Err(reason) => return Verdict::refused(reason, None),
        };
        let rti = self.solver.kind() == SolverKind::RealTimeIteration;
        if rti && sol.status == SolveStatus::StepTaken {
            let checked = self
                .accept_rti_step(z0, sol)
                .and_then(|(solution, violation)| {
                    self.check_corridor_return(&solution.x, start_excess)?;
                    Ok(Chosen {
                        start,
                        solution,
                        violation,
                    })
                });
            return match checked {
                Ok(chosen) => Verdict::Usable(chosen),
                Err(reason) => Verdict::refused(reason, None),
            };
        }
        if !sol.status.is_success() {
            if sol.status == SolveStatus::TimeLimit && start == StartKind::WarmStart {
                let seed = self.seed.get_or_insert_with(Vec::new);
                seed.clone_from(&sol.x);
            }
            return Verdict::refused(FallbackReason::Solver(sol.status), Some(sol));
        }
        let t = self.transcription.as_mut().expect("transcribed above");
        let violation = t
            .max_violation(&sol.x)
            .map(|v| v.max)
            .unwrap_or(f64::INFINITY);
        if violation > self.settings.feasibility_tolerance {
            return Verdict::refused(FallbackReason::Infeasible(violation), Some(sol));
        }
        if let Err(reason) = self.check_corridor_return(&sol.x, start_excess) {
            return Verdict::refused(reason, Some(sol));
        }
        Verdict::Usable(Chosen {
            start,
            solution: sol,
            violation,
        })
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
            Err(e) => Err(unusable(e)),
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
            return Err(FallbackReason::Unusable(UnusableSolve::PointLength {
                len: sol.x.len(),
                expected: t.layout().num_variables(),
            }));
        }
        // (The planner's buffers: no allocation once they have the problem's size.)
        let sc = &mut self.scratch;
        for v in [&mut sc.lower, &mut sc.upper, &mut sc.g] {
            v.clear();
            v.resize(m, 0.0);
        }
        let (lower, upper, g) = (&mut sc.lower, &mut sc.upper, &mut sc.g);
        t.constraint_bounds(lower, upper);
        t.constraints(&sol.x, g).map_err(unusable)?;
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
            z = rk4_step(
                &self.model,
                &z,
                &[u.accel, u.steer],
                self.data.grid.interval(k),
            );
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
        sol.objective = t.objective(&sol.x).map_err(unusable)?;
        sol.g.resize(m, 0.0);
        t.constraints(&sol.x, &mut sol.g).map_err(unusable)?;
        Ok((sol, violation))
    }
}
