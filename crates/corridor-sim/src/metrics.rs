//! What a closed-loop run recorded, and the metrics computed from it.

use crate::scenario::{Circle, ObstacleSizes, World};
use corridor_api::{Control, DesiredSpeed, State};
use corridor_models::Body;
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
    /// Largest distance of the footprint outside the corridor, m (0 when always inside):
    /// the reference point's, or with a body outline its worst corner's (see
    /// [`Metrics::compute_for`]).
    pub max_corridor_violation_m: f64,
    /// Smallest distance along the road from the footprint's front (the reference point, or
    /// the front bumper) to the lead vehicle's position, m (following scenarios).
    pub min_gap_m: Option<f64>,
    /// Largest distance of the footprint's front past the stop line, m, 0 if never past
    /// (stop-sign scenarios).
    pub stop_overshoot_m: Option<f64>,
    /// Speed at the end of the run, m/s.
    pub final_speed_mps: f64,
    /// Smallest distance from the footprint to an obstacle's edge, m: from the reference
    /// point to the keep-out circle the planner was given, or from the body rectangle to the
    /// obstacle's own circle (negative when it reaches into the circle; obstacle scenarios).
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
    /// Computes the metrics of a run in `world` whose control period is `dt` (s), on the
    /// reference point ([`Metrics::compute_for`] without a body).
    pub fn compute(world: &World, dt: f64, steps: &[StepRecord], final_state: &State) -> Self {
        Self::compute_for(world, dt, steps, final_state, None)
    }

    /// Computes the metrics of a run in `world` whose control period is `dt` (s), measured
    /// on the footprint the planner kept in place: with `body`, the body rectangle (its
    /// corners against the corridor, its front bumper against the stop line and the lead,
    /// its outline against each obstacle's own circle); without, the reference point
    /// against the keep-out circles grown for it ([`ObstacleSizes::PointMass`]).
    /// `steps` are the recorded periods; `final_state` is the plant state after the last one.
    pub fn compute_for(
        world: &World,
        dt: f64,
        steps: &[StepRecord],
        final_state: &State,
        body: Option<&Body>,
    ) -> Self {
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
        let obstacles = world.obstacles_sized(ObstacleSizes::for_outline(body.is_some()));
        let stop_line = world.stop_line_s();
        for (t, z) in &states {
            let p = world.road.project(z.x, z.y);
            m.max_lateral_error_m = m.max_lateral_error_m.max(p.lateral.abs());
            sum_sq += p.lateral * p.lateral;
            let outside = corridor_excess(world, z, body);
            m.max_corridor_violation_m = m.max_corridor_violation_m.max(outside);
            let front_s = front_arc_length(world, z, body);
            if let Some((lead, _)) = world.lead_s(*t) {
                let gap = lead - front_s;
                m.min_gap_m = Some(m.min_gap_m.map_or(gap, |g: f64| g.min(gap)));
            }
            if let Some(line) = stop_line {
                let over = (front_s - line).max(0.0);
                m.stop_overshoot_m = Some(m.stop_overshoot_m.map_or(over, |o: f64| o.max(over)));
            }
            for o in &obstacles {
                let d = clearance(z, body, o);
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

/// The body's corners `(x, y)` at state `z` ([`Body::corners_at`]).
fn corners(z: &State, body: &Body) -> [(f64, f64); 4] {
    body.corners_at(z.x, z.y, z.psi)
}

/// How far a point lies outside the road's corridor where it projects, m (0 inside).
fn point_excess(world: &World, x: f64, y: f64) -> f64 {
    let p = world.road.project(x, y);
    let c = world.road.at(p.s);
    (p.lateral - c.left).max(-p.lateral - c.right).max(0.0)
}

/// The footprint's distance outside the corridor, m: the worst corner's with a body.
fn corridor_excess(world: &World, z: &State, body: Option<&Body>) -> f64 {
    match body {
        None => point_excess(world, z.x, z.y),
        Some(b) => corners(z, b)
            .iter()
            .map(|&(x, y)| point_excess(world, x, y))
            .fold(0.0, f64::max),
    }
}

/// The arc length of the footprint's front: the reference point's, or the further front
/// corner's, m.
fn front_arc_length(world: &World, z: &State, body: Option<&Body>) -> f64 {
    match body {
        None => world.road.project(z.x, z.y).s,
        Some(b) => corners(z, b)[..2]
            .iter()
            .map(|&(x, y)| world.road.project(x, y).s)
            .fold(f64::NEG_INFINITY, f64::max),
    }
}

/// The footprint's distance to the circle's edge, m: negative when it reaches into the
/// circle (down to `-radius` when the circle's centre is inside the body).
fn clearance(z: &State, body: Option<&Body>, o: &Circle) -> f64 {
    let (dx, dy) = (o.x - z.x, o.y - z.y);
    let d = match body {
        None => dx.hypot(dy),
        Some(b) => {
            // The circle's centre in the body frame, against the rectangle.
            let (s, c) = z.psi.sin_cos();
            let (u, v) = (c * dx + s * dy, -s * dx + c * dy);
            let du = (u - b.front_m).max(-b.rear_m - u).max(0.0);
            let dv = (v.abs() - 0.5 * b.width_m).max(0.0);
            du.hypot(dv)
        }
    };
    d - o.radius
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Scenario;

    #[test]
    fn the_body_is_measured_by_its_corners_front_and_outline() {
        let world = Scenario::paper_named("obstacle").unwrap().world().unwrap();
        let body = Body {
            width_m: 2.0,
            front_m: 3.0,
            rear_m: 1.0,
        };
        // Along the straight road (x = s, left 5.25 m, right 1.75 m) at the centre line.
        let z = State::new(10.0, 0.0, 0.0, 5.0);
        assert_eq!(corridor_excess(&world, &z, None), 0.0);
        assert!(corridor_excess(&world, &z, Some(&body)).abs() < 1e-9);
        let low = State::new(10.0, -1.2, 0.0, 5.0);
        assert!((corridor_excess(&world, &low, Some(&body)) - 0.45).abs() < 1e-9);
        assert!((front_arc_length(&world, &z, Some(&body)) - 13.0).abs() < 1e-9);
        let o = Circle {
            x: 15.0,
            y: 0.5,
            radius: 1.0,
        };
        assert!((clearance(&z, Some(&body), &o) - 1.0).abs() < 1e-9);
        assert!((clearance(&z, None, &o) - (5.0f64.hypot(0.5) - 1.0)).abs() < 1e-9);
        // The circle's centre inside the body: as deep as it can be.
        let over = State::new(12.5, 0.0, 0.0, 5.0);
        assert_eq!(clearance(&over, Some(&body), &o), -1.0);
    }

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
