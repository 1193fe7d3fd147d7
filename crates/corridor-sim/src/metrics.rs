//! What a closed-loop run recorded, and the metrics computed from it.

use crate::scenario::World;
use corridor_api::{Control, DesiredSpeed, State};
use corridor_planner::Plan;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// One control period of a closed-loop run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StepRecord {
    /// Time at the start of the period, s.
    pub t: f64,
    /// True plant state at `t` (what the planner measured, unless the loop added a
    /// measurement model: see [`crate::simulate_measured`]).
    pub state: State,
    /// Control applied during the period.
    pub control: Control,
    /// Desired speed at the vehicle's position, m/s.
    pub desired_speed: f64,
    /// Signed lateral offset from the road's centre line, m (positive left).
    pub lateral_error_m: f64,
    /// Planner time for this period, ms (all solves, including multi-start).
    pub solve_time_ms: f64,
    /// Solver iterations this period.
    pub iterations: usize,
    /// Solver status of the plan that was applied (e.g. `solved`).
    pub status: String,
    /// Whether the applied plan was a fallback (the solver did not deliver a usable plan).
    pub fallback: bool,
    /// Whether the step missed the planner's deadline
    /// ([`corridor_planner::Diagnostics::deadline_missed`]; `false` without a deadline).
    #[serde(default)]
    pub deadline_missed: bool,
}

impl StepRecord {
    /// The record of the period starting at `t` in `world`, with the true plant `state` and
    /// the `plan` whose control was applied.
    pub fn of_plan(world: &World, t: f64, state: State, plan: &Plan) -> Self {
        let d = &plan.diagnostics;
        Self {
            t,
            state,
            control: plan.control,
            desired_speed: world.desired_speed().desired_speed(state.x, state.y, 0),
            lateral_error_m: world.road.project(state.x, state.y).lateral,
            solve_time_ms: d.step_time.as_secs_f64() * 1e3,
            iterations: d.iterations,
            status: d.status.label(),
            fallback: d.status.is_fallback(),
            deadline_missed: d.deadline_missed,
        }
    }
}

/// Median, 99th percentile and maximum of a set of times, ms.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct TimeStats {
    /// Median, ms.
    pub median: f64,
    /// 99th percentile (nearest rank), ms.
    pub p99: f64,
    /// Maximum, ms.
    pub max: f64,
}

impl TimeStats {
    /// Statistics of `values` (ms); all zero when empty.
    pub fn of(values: &[f64]) -> Self {
        if values.is_empty() {
            return Self::default();
        }
        let mut v = values.to_vec();
        v.sort_by(f64::total_cmp);
        let rank = |q: f64| v[((q * v.len() as f64).ceil() as usize).clamp(1, v.len()) - 1];
        Self {
            median: median_sorted(&v),
            p99: rank(0.99),
            max: v[v.len() - 1],
        }
    }
}

fn median_sorted(v: &[f64]) -> f64 {
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// The metrics of one run (names fixed; units in the names).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Metrics {
    /// Largest |lateral offset| from the centre line, m.
    pub max_lateral_error_m: f64,
    /// Root mean square of the lateral offset, m.
    pub rms_lateral_error_m: f64,
    /// Largest |applied acceleration|, m/s².
    pub max_abs_accel_mps2: f64,
    /// Largest |change of applied acceleration| / dt, m/s³ (the first period is measured
    /// against a vehicle that was cruising, `a = 0`).
    pub max_abs_jerk_mps3: f64,
    /// Largest |change of applied steering angle| / dt, deg/s (first period against `delta = 0`).
    pub max_steering_rate_deg_s: f64,
    /// Largest distance outside the corridor, m (0 when always inside).
    pub max_corridor_violation_m: f64,
    /// Smallest distance along the road to the lead vehicle, m (following scenarios).
    pub min_gap_m: Option<f64>,
    /// Largest distance past the stop line, m, 0 if never past (stop-sign scenarios).
    pub stop_overshoot_m: Option<f64>,
    /// Speed at the end of the run, m/s.
    pub final_speed_mps: f64,
    /// Smallest distance from the vehicle's reference point to an obstacle's centre, m
    /// (compare with the keep-out radius; obstacle scenarios).
    pub min_obstacle_clearance_m: Option<f64>,
    /// Planner time per period, ms.
    pub solve_time_ms: TimeStats,
    /// Median solver iterations per period.
    pub iterations_median: f64,
    /// How often each solver status occurred.
    pub status_counts: BTreeMap<String, usize>,
    /// Number of periods that applied a fallback plan.
    pub fallbacks: usize,
    /// Number of periods whose planner step missed its deadline (0 without one; each also
    /// counts as a fallback).
    #[serde(default)]
    pub deadline_misses: usize,
}

impl Metrics {
    /// Computes the metrics of a run in `world` whose control period is `dt` (s).
    /// `steps` are the recorded periods; `final_state` is the plant state after the last one.
    pub fn compute(world: &World, dt: f64, steps: &[StepRecord], final_state: &State) -> Self {
        let mut m = Metrics::default();
        if steps.is_empty() {
            m.final_speed_mps = final_state.v;
            return m;
        }
        let states: Vec<(f64, State)> = steps
            .iter()
            .map(|r| (r.t, r.state))
            .chain(std::iter::once((
                steps[steps.len() - 1].t + dt,
                *final_state,
            )))
            .collect();
        let mut sum_sq = 0.0;
        let obstacles = world.obstacles();
        let stop_line = world.stop_line_s();
        for (t, z) in &states {
            let p = world.road.project(z.x, z.y);
            let c = world.road.at(p.s);
            m.max_lateral_error_m = m.max_lateral_error_m.max(p.lateral.abs());
            sum_sq += p.lateral * p.lateral;
            let outside = (p.lateral - c.left).max(-p.lateral - c.right).max(0.0);
            m.max_corridor_violation_m = m.max_corridor_violation_m.max(outside);
            if let Some((lead, _)) = world.lead_s(*t) {
                let gap = lead - p.s;
                m.min_gap_m = Some(m.min_gap_m.map_or(gap, |g: f64| g.min(gap)));
            }
            if let Some(line) = stop_line {
                let over = (p.s - line).max(0.0);
                m.stop_overshoot_m = Some(m.stop_overshoot_m.map_or(over, |o: f64| o.max(over)));
            }
            for o in &obstacles {
                let d = ((z.x - o.x).powi(2) + (z.y - o.y).powi(2)).sqrt();
                m.min_obstacle_clearance_m =
                    Some(m.min_obstacle_clearance_m.map_or(d, |c: f64| c.min(d)));
            }
        }
        m.rms_lateral_error_m = (sum_sq / states.len() as f64).sqrt();
        let mut previous = Control::default();
        for r in steps {
            m.max_abs_accel_mps2 = m.max_abs_accel_mps2.max(r.control.accel.abs());
            m.max_abs_jerk_mps3 = m
                .max_abs_jerk_mps3
                .max((r.control.accel - previous.accel).abs() / dt);
            m.max_steering_rate_deg_s = m
                .max_steering_rate_deg_s
                .max((r.control.steer - previous.steer).abs().to_degrees() / dt);
            previous = r.control;
            *m.status_counts.entry(r.status.clone()).or_default() += 1;
            m.fallbacks += usize::from(r.fallback);
            m.deadline_misses += usize::from(r.deadline_missed);
        }
        m.final_speed_mps = final_state.v;
        let times: Vec<f64> = steps.iter().map(|r| r.solve_time_ms).collect();
        m.solve_time_ms = TimeStats::of(&times);
        let mut iterations: Vec<f64> = steps.iter().map(|r| r.iterations as f64).collect();
        iterations.sort_by(f64::total_cmp);
        m.iterations_median = median_sorted(&iterations);
        m
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Scenario;

    #[test]
    fn time_stats() {
        let s = TimeStats::of(&[3.0, 1.0, 2.0, 10.0]);
        assert_eq!((s.median, s.p99, s.max), (2.5, 10.0, 10.0));
        let many: Vec<f64> = (1..=200).map(f64::from).collect();
        assert_eq!(TimeStats::of(&many).p99, 198.0);
    }

    #[test]
    fn metrics_of_a_hand_made_run() {
        let world = Scenario::paper_named("stop-sign").unwrap().world().unwrap();
        let dt = 0.1;
        let rec = |t: f64, x: f64, y: f64, a: f64, steer: f64| StepRecord {
            t,
            state: State::new(x, y, 0.0, 1.0),
            control: Control::new(a, steer),
            desired_speed: 1.0,
            lateral_error_m: y,
            solve_time_ms: 1.0,
            iterations: 3,
            status: "solved".into(),
            fallback: false,
            deadline_missed: false,
        };
        let steps = [
            rec(0.0, 28.0, 0.5, 1.0, 0.0),
            rec(0.1, 29.0, -3.0, -1.0, 0.01),
        ];
        let m = Metrics::compute(&world, dt, &steps, &State::new(30.5, 0.0, 0.0, 0.2));
        assert!((m.max_lateral_error_m - 3.0).abs() < 1e-9);
        assert!((m.max_corridor_violation_m - 0.5).abs() < 1e-9);
        assert!((m.stop_overshoot_m.unwrap() - 0.5).abs() < 1e-9);
        assert!((m.max_abs_jerk_mps3 - 20.0).abs() < 1e-9);
        assert!((m.max_steering_rate_deg_s - 0.01f64.to_degrees() / dt).abs() < 1e-9);
        assert_eq!(m.final_speed_mps, 0.2);
        assert_eq!(m.status_counts["solved"], 2);
        assert_eq!(m.min_gap_m, None);
    }
}
