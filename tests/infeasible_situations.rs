//! Infeasible and hard situations in closed loop: an obstacle blocking the whole
//! corridor, a stop line closer than the braking distance, a lead car braking harder than the
//! ego can, and a start outside the corridor. In each the planner must say what happened
//! (plan status), apply its best safe plan, and the closed loop must show it: finite controls
//! inside the limits, speeds never negative, stopping before the obstacle or collision point as
//! far as physics allows.

use corridor::api::{Constraint, ConstraintGenerator, State};
use corridor::backends::Backend;
use corridor::models::{KinematicBicycle, Limits, Plant, VehicleModel};
use corridor::planner::{
    CarefulOptions, CorridorConstraint, Formulation, Plan, PlannerSettings, TrajectoryPlanner,
    DEFAULT_CORRIDOR_PENALTY,
};
use corridor::sim::{simulate, RunRecord, Scenario, World};
use std::collections::BTreeMap;

const LIMITS: Limits = Limits::PAPER;

/// The soft corridor with the default penalty.
const SOFT: CorridorConstraint = CorridorConstraint::Soft {
    penalty: DEFAULT_CORRIDOR_PENALTY,
};

fn world(toml: &str) -> World {
    Scenario::from_toml_str(toml)
        .expect("valid scenario")
        .world()
        .expect("valid world")
}

fn planner(corridor: CorridorConstraint) -> TrajectoryPlanner<KinematicBicycle> {
    let careful = CarefulOptions::default().with_corridor(corridor);
    // The situations below are laid out for the car's reference point (obstacles and lines
    // at distances from it): the planner keeps that point, as the paper's convention does.
    let settings = PlannerSettings::default()
        .with_formulation(Formulation::Careful(careful))
        .with_deadline(corridor::planner::Deadline::Off)
        .with_footprint(corridor::planner::Footprint::ReferencePoint);
    TrajectoryPlanner::new(
        KinematicBicycle::paper(),
        settings,
        Backend::Ipopt.build().expect("ipopt backend"),
    )
    .expect("valid settings")
}

fn run(world: &World, corridor: CorridorConstraint) -> RunRecord {
    let mut p = planner(corridor);
    let plant = Plant::new(KinematicBicycle::paper(), 10).expect("valid plant");
    simulate(world, &mut p, &plant, "default", 1.0, &mut |_, _| {}).expect("closed loop runs")
}

/// What every closed loop must show: finite states, speeds never negative, applied controls
/// finite and inside the limits.
fn check_sane(states: &[State], controls: &[(f64, f64)]) {
    for z in states {
        assert!(
            z.x.is_finite() && z.y.is_finite() && z.psi.is_finite() && z.v.is_finite(),
            "{z:?}"
        );
        assert!(z.v >= 0.0, "negative speed {z:?}");
    }
    for &(a, d) in controls {
        assert!(a.is_finite() && d.is_finite(), "control ({a}, {d})");
        assert!(
            (LIMITS.accel_min_mps2 - 1e-9..=LIMITS.accel_max_mps2 + 1e-9).contains(&a),
            "accel {a}"
        );
        assert!(d.abs() <= LIMITS.steer_max_rad + 1e-9, "steer {d}");
    }
}

fn check_record(r: &RunRecord) {
    let states: Vec<State> = r
        .steps
        .iter()
        .map(|s| s.state)
        .chain([r.final_state])
        .collect();
    let controls: Vec<(f64, f64)> = r
        .steps
        .iter()
        .map(|s| (s.control.accel, s.control.steer))
        .collect();
    check_sane(&states, &controls);
}

fn report(name: &str, r: &RunRecord) {
    let late = r
        .steps
        .iter()
        .filter(|s| s.t >= r.steps.last().map_or(0.0, |l| l.t) - 3.0)
        .map(|s| s.state.v)
        .fold(0.0, f64::max);
    eprintln!("{name}: max speed over the last 3 s {late:.3} m/s");
    let m = &r.metrics;
    eprintln!(
        "{name}: final speed {:.3} m/s, final s {:.2} m, clearance {:?}, overshoot {:?}, max corridor excess {:.3} m, statuses {:?}",
        m.final_speed_mps,
        r.final_state.x,
        m.min_obstacle_clearance_m,
        m.stop_overshoot_m,
        m.max_corridor_violation_m,
        m.status_counts
    );
}

/// A 5 m wide straight road; `extra` appends constraints and sets the start.
fn straight(duration: f64, speed: f64, start_lateral: f64, extra: &str) -> String {
    format!(
        r#"
name = "infeasible"
duration_s = {duration}

[initial_state]
s_m = 0.0
lateral_m = {start_lateral}
speed_mps = {speed}

[road]
kind = "straight"
length_m = 200.0
left_m = 2.5
right_m = 2.5

[desired_speed]
kind = "constant"
speed_mps = {speed}
{extra}
"#
    )
}

/// (a) A 4 m keep-out circle on the centre line of a 5 m wide road blocks every way past.
/// The car must stop before it: the reference point never enters the circle, the speed ends
/// at zero, and it never leaves the corridor to go round. 16 s: with the hard corridor the
/// speed term keeps pulling the car up to the circle's edge, and how fast that creep dies
/// depends on rounding (MUMPS: 0.022 m/s after 8 s; corridor-ldl: 0.187 m/s after 8 s,
/// 0.125 after 12, stopped 0.04 m from the edge by 16).
#[test]
fn obstacle_blocking_the_corridor_is_stopped_for() {
    let w = world(&straight(
        16.0,
        10.0,
        0.0,
        r#"
[[constraints]]
kind = "keep_out_circle"
s_m = 40.0
lateral_m = 0.0
radius_m = 4.0
"#,
    ));
    for corridor in [SOFT, CorridorConstraint::Hard] {
        let r = run(&w, corridor);
        report(&format!("blocked obstacle ({corridor:?})"), &r);
        check_record(&r);
        let m = &r.metrics;
        let circle = w.obstacles()[0];
        // From the reference point to the circle's edge.
        let clearance = m.min_obstacle_clearance_m.unwrap();
        assert!(clearance >= -0.01, "clearance {clearance}");
        if corridor == CorridorConstraint::Hard {
            // Stopped before the circle's near edge on the centre line (36 m).
            let end = r.steps.last().expect("steps");
            let s_end = w.road.project(end.state.x, end.state.y).s;
            assert!(
                s_end <= 40.0 - circle.radius,
                "went past the circle's edge: s = {s_end} m"
            );
        } else {
            // With the soft corridor the longitudinal stage stops the car in front of the
            // circle (going round outside the corridor would cost 1e4 per metre; the stage's
            // progress cap makes standing still the plan, where the car used to stop 10 m
            // short and stutter): it never gets past where the circle blocks the road.
            let end = r.steps.last().expect("steps");
            let s_end = w.road.project(end.state.x, end.state.y).s;
            let blocked_from = 40.0 - (circle.radius.powi(2) - 2.5f64.powi(2)).sqrt();
            assert!(
                s_end <= blocked_from,
                "went past where the circle blocks the road ({blocked_from} m): s = {s_end} m"
            );
        }
        assert!(
            m.max_corridor_violation_m <= 0.01,
            "went round outside the corridor: {}",
            m.max_corridor_violation_m
        );
    }
}

/// (b) The stop line is 5 m ahead at 10 m/s, where braking at the limit (5 m/s²) needs 10 m:
/// the hard stop-line constraint is infeasible. The planner says so, brakes at the limit, and
/// the car stops no further past the line than physics forces (5 m, plus at most one control
/// period of reaction), then stays stopped.
#[test]
fn stop_line_closer_than_the_braking_distance() {
    let w = world(&straight(
        5.0,
        10.0,
        0.0,
        r#"
[[constraints]]
kind = "stop_line"
s_m = 5.0
"#,
    ));
    let r = run(&w, SOFT);
    report("stop line too close", &r);
    check_record(&r);
    let m = &r.metrics;
    let physics = 10.0f64.powi(2) / (2.0 * -LIMITS.accel_min_mps2) - 5.0;
    let overshoot = m.stop_overshoot_m.unwrap();
    assert!(
        overshoot > 0.0,
        "cannot stop in time, yet overshoot {overshoot}"
    );
    assert!(
        overshoot <= physics + 10.0 * 0.075 + 0.05,
        "overshoot {overshoot} m, physics allows {physics} m"
    );
    assert!(
        m.final_speed_mps < 0.01,
        "final speed {}",
        m.final_speed_mps
    );
    // Reported: the first step is not a plain solved one.
    let first = &r.steps[0];
    assert!(first.fallback, "first step {}", first.status);
    assert!(
        first.control.accel <= LIMITS.accel_min_mps2 + 1e-6,
        "{:?}",
        first.control
    );
    assert!(m.max_corridor_violation_m <= 0.01);
}

/// The lead car: `gap0` m ahead at `v0` m/s, braking at `decel` (m/s², positive) from
/// `t_brake` s on until it stops. Higher-level software predicts it with that deceleration.
struct BrakingLead {
    gap0: f64,
    v0: f64,
    decel: f64,
    t_brake: f64,
    min_gap: f64,
    /// Time of the control period being planned, s.
    t: f64,
    dt: f64,
}

impl BrakingLead {
    /// The lead's position along `x` at time `t`, m.
    fn s(&self, t: f64) -> f64 {
        if t <= self.t_brake {
            return self.gap0 + self.v0 * t;
        }
        let tb = (t - self.t_brake).min(self.v0 / self.decel);
        self.gap0 + self.v0 * self.t_brake + self.v0 * tb - 0.5 * self.decel * tb * tb
    }
}

impl ConstraintGenerator for BrakingLead {
    fn constraint_generator(&self, _z: &State, k: usize) -> Vec<Constraint> {
        // The lead's braking is seen once it has started.
        let t_k = self.t + k as f64 * self.dt;
        let s = if self.t >= self.t_brake {
            self.s(t_k)
        } else {
            self.gap0 + self.v0 * t_k
        };
        vec![Constraint::min_gap_behind(s, 0.0, 0.0, self.min_gap)]
    }
}

/// (c) 15 m/s, 12 m behind a lead at 15 m/s that brakes at 9 m/s² (the ego manages 5) from
/// t = 1 s: keeping 8 m is impossible (braking at the limit from the moment the lead brakes
/// ends 2 m behind it). The planner reports it, brakes at the limit, and the cars do not touch.
#[test]
fn lead_car_braking_harder_than_the_ego_can() {
    let model = KinematicBicycle::paper();
    let plant = Plant::new(model, 10).unwrap();
    let road = corridor::sim::Road::straight(0.0, 0.0, 0.0, 200.0, 2.5, 2.5).unwrap();
    let mut p = planner(SOFT);
    let dt = p.settings().dt();
    let speed = |_x: f64, _y: f64, _k: usize| 15.0;
    let mut lead = BrakingLead {
        gap0: 12.0,
        v0: 15.0,
        decel: 9.0,
        t_brake: 1.0,
        min_gap: 8.0,
        t: 0.0,
        dt,
    };
    let mut z = model.model_state(&State::new(0.0, 0.0, 0.0, 15.0));
    let (mut states, mut controls, mut statuses) = (Vec::new(), Vec::new(), BTreeMap::new());
    let mut min_gap = f64::INFINITY;
    let mut max_out: f64 = 0.0;
    let mut first_reported: Option<f64> = None;
    let mut braked_at_limit_after = None;
    for i in 0..80 {
        let t = i as f64 * dt;
        lead.t = t;
        let state = model.api_state(&z);
        let plan: Plan = p.step(&state, &speed, &road, &lead).expect("valid input");
        let label = plan.diagnostics.status.label();
        if t >= lead.t_brake && plan.diagnostics.status.is_fallback() && first_reported.is_none() {
            first_reported = Some(t);
        }
        if t >= lead.t_brake + dt
            && braked_at_limit_after.is_none()
            && plan.control.accel <= LIMITS.accel_min_mps2 + 1e-3
        {
            braked_at_limit_after = Some(t);
        }
        *statuses.entry(label).or_insert(0usize) += 1;
        min_gap = min_gap.min(lead.s(t) - state.x);
        max_out = max_out.max(state.y.abs() - 2.5);
        states.push(state);
        controls.push((plan.control.accel, plan.control.steer));
        z = plant.step(&z, &plan.control, dt);
    }
    let last = model.api_state(&z);
    states.push(last);
    min_gap = min_gap.min(lead.s(80.0 * dt) - last.x);
    eprintln!(
        "braking lead: min gap {min_gap:.3} m, final speed {:.3} m/s, max corridor excess {max_out:.3} m, infeasibility reported at t = {first_reported:?}, statuses {statuses:?}",
        last.v
    );
    check_sane(&states, &controls);
    assert!(first_reported.is_some(), "never reported: {statuses:?}");
    assert!(braked_at_limit_after.is_some(), "never braked at the limit");
    // Physics: braking at 5 m/s² from t = 1 s ends 2 m behind the stopped lead; allow one
    // period of reaction (15 m/s * 0.075 s).
    assert!(min_gap >= 2.0 - 15.0 * dt - 0.05, "min gap {min_gap}");
    assert!(min_gap > 0.0, "collision: {min_gap}");
    assert!(last.v < 0.01, "still moving {}", last.v);
    // It brakes in its lane: swerving off the road to keep the gap is refused.
    assert!(max_out <= 0.01, "left the corridor by {max_out} m");
}

/// (d) Starting 0.5 m and 2 m outside the 2.5 m half-width corridor at 10 m/s. With the soft
/// corridor the planner returns a plan that drives back in, flagged as
/// `…:corridor-softened` while it is outside, and ends inside the corridor at speed; with the
/// hard corridor the problem is infeasible and the braking fallback steers towards the centre.
#[test]
fn start_outside_the_corridor() {
    for outside in [0.5, 2.0] {
        let w = world(&straight(6.0, 10.0, 2.5 + outside, ""));
        let r = run(&w, SOFT);
        report(&format!("start {outside} m outside, soft"), &r);
        check_record(&r);
        let m = &r.metrics;
        let softened = m
            .status_counts
            .iter()
            .filter(|(k, _)| k.ends_with(":corridor-softened"))
            .map(|(_, v)| *v)
            .sum::<usize>();
        assert!(softened >= 1, "not flagged: {:?}", m.status_counts);
        assert_eq!(m.fallbacks, 0, "{:?}", m.status_counts);
        assert!(
            m.max_corridor_violation_m <= outside + 0.05,
            "went further out: {}",
            m.max_corridor_violation_m
        );
        let last = r.steps.last().unwrap();
        assert!(
            last.lateral_error_m.abs() <= 2.5,
            "not back in the corridor: {}",
            last.lateral_error_m
        );
        // Back inside after a few seconds at most, and driving on.
        let back = r
            .steps
            .iter()
            .position(|s| s.lateral_error_m.abs() <= 2.5)
            .expect("returns");
        assert!(r.steps[back..]
            .iter()
            .all(|s| s.lateral_error_m.abs() <= 2.5 + 0.01));
        assert!(m.final_speed_mps > 8.0, "final speed {}", m.final_speed_mps);

        let r = run(&w, CorridorConstraint::Hard);
        report(&format!("start {outside} m outside, hard"), &r);
        check_record(&r);
        assert!(r.steps[0].fallback, "{}", r.steps[0].status);
        assert!(
            r.steps[0].status.starts_with("fallback-braking"),
            "{}",
            r.steps[0].status
        );
        // Braking steers towards the centre (right, negative steering from the left side).
        assert!(r.steps[0].control.steer < 0.0, "{:?}", r.steps[0].control);
        assert!(
            r.final_state.y < 2.5 + outside,
            "did not move towards the centre"
        );
    }
}

/// The blocked obstacle with the hard corridor: the car comes to rest in front of the circle
/// (it stops short of the circle's edge, asserted above), it does not creep on.
#[test]
fn obstacle_blocking_the_corridor_brings_the_car_to_rest() {
    let w = world(&straight(
        16.0,
        10.0,
        0.0,
        r#"
[[constraints]]
kind = "keep_out_circle"
s_m = 40.0
lateral_m = 0.0
radius_m = 4.0
"#,
    ));
    let m = run(&w, CorridorConstraint::Hard).metrics;
    assert!(
        m.final_speed_mps < 0.05,
        "still moving: {}",
        m.final_speed_mps
    );
}
