//! The chosen solution written out: the plan's trajectory, status and diagnostics, and the
//! solution kept as the next step's warm start.

use super::accept::Chosen;
use super::solve::{SolveSummary, StepClock};
use super::{Previous, TrajectoryPlanner};
use crate::plan::{Diagnostics, Plan, PlanStatus, CORRIDOR_SOFTENED_FLAG_M};
use corridor_models::VehicleModel;
use corridor_mpc::MpcTranscription;
use corridor_nlp::{Multipliers, Solution};

impl<M: VehicleModel, const NS: usize> TrajectoryPlanner<M, NS> {
    /// Writes `chosen` into `plan` and keeps it (with this step's `user_counts`) as the
    /// previous solution; its vectors go back to the spare solutions.
    pub(super) fn write_plan(
        &mut self,
        chosen: Chosen,
        user_counts: Vec<usize>,
        summary: &SolveSummary,
        clock: &StepClock,
        plan: &mut Plan,
    ) {
        let Chosen {
            start,
            solution: sol,
            violation,
        } = chosen;
        let t = self.transcription.as_ref().expect("transcribed above");
        let cost = t.cost_terms(&sol.x).unwrap_or_default();
        write_trajectory(&self.model, t, &sol, plan);
        plan.times.clear();
        plan.times.extend_from_slice(&self.times[1..]);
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
        let remaining = per_period(&self.times, self.settings.dt(), &plan.controls);
        self.remember(
            &sol,
            user_counts,
            remaining.as_deref().unwrap_or(&plan.controls[1..]),
        );
        plan.diagnostics = Diagnostics {
            status,
            iterations: summary.iterations,
            step_time: clock.started.elapsed(),
            solve_time: summary.solve_time,
            starts: summary.starts,
            chosen_start: start,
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

    /// Keeps `sol` as the previous solution, with this step's `user_counts` and the plan's
    /// controls not yet applied (`remaining`), copied into the old previous solution's
    /// vectors (their capacity reused; its user counts become the next step's buffer).
    fn remember(
        &mut self,
        sol: &Solution,
        user_counts: Vec<usize>,
        remaining_controls: &[corridor_api::Control],
    ) {
        let (mut w, mut multipliers, mut remaining) = match self.previous.take() {
            Some(p) => {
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
        remaining.extend_from_slice(remaining_controls);
        self.previous = Some(Previous {
            w,
            multipliers,
            user_counts,
            remaining,
        });
    }
}

/// The plan's states `z_1..z_N`, controls `u_0..u_{N-1}` (and `u_0` as the control to
/// apply) and the model's lateral acceleration at each control, from the solution `sol`.
fn write_trajectory<M: VehicleModel, const NS: usize>(
    model: &M,
    t: &MpcTranscription<M, NS>,
    sol: &Solution,
    plan: &mut Plan,
) {
    let n_steps = t.layout().horizon();
    // (Reserved first: `filter_map` gives no size hint, so a fresh plan would grow its
    // vectors several times.)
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
        model.lateral_accel(&z, &u)
    }));
}

/// The controls of a plan on a non-uniform grid (`times` its step times) not yet applied, one
/// per control period `dt0` (the one held at `j dt0`, `j = 1, 2, …` while that is inside the
/// horizon): what a replay of the plan applies period by period. `None` on a uniform grid,
/// where that is the plan's controls from `u_1` on.
fn per_period(
    times: &[f64],
    dt0: f64,
    controls: &[corridor_api::Control],
) -> Option<Vec<corridor_api::Control>> {
    let horizon = controls.len();
    let uniform = times
        .windows(2)
        .all(|w| ((w[1] - w[0]) - dt0).abs() <= 1e-12 * dt0);
    if uniform || horizon == 0 || times.len() != horizon + 1 {
        return None;
    }
    let end = times[horizon];
    Some(
        (1..)
            .map(|j| j as f64 * dt0)
            .take_while(|&t| t < end - 1e-9 * dt0)
            .map(|t| controls[corridor_mpc::locate(times, t).i.min(horizon - 1)])
            .collect(),
    )
}
