//! The safe plan when no solution is usable: the previous plan's remaining controls replayed
//! when that still fits this step, else braking towards the centre line; both rolled out
//! through the model within the actuator, steering-rate and lateral-acceleration limits.

use super::solve::{SolveSummary, StepClock};
use super::TrajectoryPlanner;
use crate::plan::{Diagnostics, FallbackKind, FallbackReason, Plan, PlanStatus, StartKind};
use corridor_api::{wrap_angle, Control, DriveableCorridor, State};
use corridor_models::{rk4_step, VehicleModel};
use std::panic::{catch_unwind, AssertUnwindSafe};

/// Fallback: the largest violation of this step's constraints (corridor, user, bounds; in the
/// constraint's units: m for the corridor, a gap or a stop line) that the previous plan's
/// remaining controls, re-simulated from the measured state over the horizon, may have and
/// still be applied instead of braking (1 m). Why 1 m: a stale replay misses the new problem
/// towards the horizon's end by decimetres, one that ignores new information (a lead braking
/// hard, an obstacle that came into view) by metres (`docs/decisions/0014-fallback-plans.md`).
/// A replay violating less than braking would is applied anyway — unless it leaves the
/// corridor further than braking does ([`REPLAY_CORRIDOR_MARGIN_M`]).
pub(super) const PREVIOUS_PLAN_TOLERANCE: f64 = 1.0;

/// Fallback: a replay of the previous plan is refused, whatever [`PREVIOUS_PLAN_TOLERANCE`]
/// allows, when its rollout leaves this step's corridor by more than the braking rollout
/// does plus this margin (m, the campaign's 1 cm violation threshold; 0.01). Why: the
/// corridor is the road's edge, and a failed solve near it usually means the car can no
/// longer stay inside, where a stale plan may still accelerate towards it
/// (`docs/decisions/0014-fallback-plans.md`).
pub(super) const REPLAY_CORRIDOR_MARGIN_M: f64 = 0.01;

/// A fallback plan simulated through the model (see `TrajectoryPlanner::rollout`).
pub(super) struct Rollout<Z> {
    /// API states `z_1..z_N`.
    pub(super) states: Vec<State>,
    /// The same as model states (a dynamic model's extra states included).
    pub(super) model_states: Vec<Z>,
    /// Controls `u_0..u_{N-1}` as applied (clamped).
    pub(super) controls: Vec<Control>,
    /// Model lateral acceleration at each control's start, m/s².
    pub(super) lateral_accel: Vec<f64>,
}

impl<M: VehicleModel, const NS: usize> TrajectoryPlanner<M, NS> {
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
    pub(super) fn fallback(
        &mut self,
        z0: &M::Vector<f64>,
        corridor: &dyn DriveableCorridor,
        reason: FallbackReason,
        summary: &SolveSummary,
        clock: &StepClock,
    ) -> Plan {
        let (kind, rollout) = self.fallback_rollout(z0, corridor);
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
            times: self.times[1..].to_vec(),
            controls: applied,
            lateral_accel,
            diagnostics: Diagnostics {
                status: PlanStatus::Fallback { reason, kind },
                iterations: summary.iterations,
                step_time: clock.started.elapsed(),
                solve_time: summary.solve_time,
                starts: summary.starts,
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

    /// Which fallback applies, and its rollout (see [`fallback`](Self::fallback)); takes the
    /// replayed control off the previous plan's remaining ones.
    fn fallback_rollout(
        &mut self,
        z0: &M::Vector<f64>,
        corridor: &dyn DriveableCorridor,
    ) -> (FallbackKind, Rollout<M::Vector<f64>>) {
        let horizon = self.settings.horizon.steps();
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
        // `remaining` holds one control per control period; on a non-uniform grid stage k
        // replays the one held at its time t_k.
        let from_previous = from_previous.map(|c| self.per_stage(c));
        let braking = self.rollout(z0, corridor, None);
        let braking_violation = self.rollout_violation(z0, &braking);
        let Some(c) = from_previous else {
            return (FallbackKind::Braking, braking);
        };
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

    /// A fallback rollout from the model state `z0` over the horizon: `planned` controls, or
    /// braking towards the centre line when `None`; clamped to the actuator limits, to the
    /// steering-rate limit (from the last applied steering angle on) and, by moving the
    /// steering towards straight within what the rate allows, to the lateral-acceleration
    /// limit at the start of each interval (where the rate limit leaves no such angle, the
    /// one closest to straight).
    pub(super) fn rollout(
        &self,
        z0: &M::Vector<f64>,
        corridor: &dyn DriveableCorridor,
        planned: Option<&[Control]>,
    ) -> Rollout<M::Vector<f64>> {
        let limits = *self.model.limits();
        let horizon = self.settings.horizon.steps();
        let mut z = *z0;
        let mut out = Rollout {
            states: Vec::with_capacity(horizon),
            model_states: Vec::with_capacity(horizon),
            controls: Vec::with_capacity(horizon),
            lateral_accel: Vec::with_capacity(horizon),
        };
        let mut previous_steer = self.last_applied.map(|u| u.steer);
        for k in 0..horizon {
            let dt = self.data.grid.interval(k);
            let u = match planned {
                Some(c) => limits.clamp_control(&c[k.min(c.len().saturating_sub(1))]),
                None => self.braking_control(&self.model.api_state(&z), corridor, dt),
            };
            let steer = limits.rate_limited_steer(previous_steer, u.steer, dt);
            let u = limits.clamp_control(&Control::new(u.accel, steer));
            let u = self.lateral_limited(&z, u, previous_steer, dt);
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

    /// The braking fallback's control at `api` for a stage of `dt` s: decelerating at the
    /// limit (down to standstill within the stage) while steering at the centre line one
    /// second (at least 3 m) ahead; straight when the corridor callable panics or gives an
    /// unusable sample.
    fn braking_control(&self, api: &State, corridor: &dyn DriveableCorridor, dt: f64) -> Control {
        let limits = self.model.limits();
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

    /// `u` with its steering moved towards straight, within the steering-rate window around
    /// `previous_steer` over a stage of `dt` s, until the model's lateral acceleration at
    /// `(z, u)` is within the vehicle's limit (bisection; unchanged without a limit or when
    /// already within it).
    fn lateral_limited(
        &self,
        z: &M::Vector<f64>,
        u: Control,
        previous_steer: Option<f64>,
        dt: f64,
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
        let straightest = limits.rate_limited_steer(previous_steer, 0.0, dt);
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

    /// Controls one per control period (`periods[j]` held from `j dt_0`) as one per stage of
    /// the horizon: stage `k` the one held at `t_k`. The same list on a uniform grid.
    fn per_stage(&self, periods: Vec<Control>) -> Vec<Control> {
        if self.data.grid.is_uniform() || periods.is_empty() {
            return periods;
        }
        let dt0 = self.settings.dt();
        let last = periods.len() - 1;
        (0..self.settings.horizon.steps())
            .map(|k| periods[(((self.times[k] / dt0) + 1e-9).floor() as usize).min(last)])
            .collect()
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
}
