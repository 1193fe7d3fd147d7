//! Driving when the desired speed cannot be reached: behind a slower or braking lead, in
//! stop-and-go traffic, on straight roads and in bends. Higher-level software keeps asking for
//! the road's speed (the paper's API: only the planner knows the constraints and the vehicle);
//! a careful driver brakes in its lane. The default formulation's longitudinal stage makes the
//! NLP track the fastest speed the vehicle can actually drive, so lateral motion has nothing to
//! buy (before it, Ipopt wove across the lane behind a lead braking to a crawl, 5.25 m at
//! 1186 deg/s, and full SQP fell back on 170 of 267 steps).
//!
//! Each scenario runs in closed loop with Ipopt and with full SQP and must: stay within 5 cm
//! of the centre line, steer at most 10 deg/s, keep the minimum gap (8 m) to within 1 cm, stay
//! inside the corridor, never fall back, and (except where the lead itself brakes harder than
//! the comfort deceleration into a stop) keep the applied jerk within the comfort band of the
//! paper's stop-sign run.

mod common;
use corridor::backends::Backend;
use corridor::sim::{RunRecord, Scenario};

/// The scenarios' `min_gap_m`: from the car's front bumper to the lead (the default planner
/// keeps its body; the paper's 8 m between reference points less the 3.57 m front overhang).
const MIN_GAP_M: f64 = 4.43;

/// The comfort band, m/s³: the largest jerk of the paper's stop-sign run under the default
/// formulation before its reference speed was jerk-limited (4.46 m/s³; 2.15 m/s³ since).
const COMFORT_JERK_MPS3: f64 = 4.5;

fn run(toml: &str, backend: Backend) -> RunRecord {
    let world = Scenario::from_toml_str(toml)
        .expect("scenario parses")
        .world()
        .expect("valid scenario");
    common::run_backend(&world, backend)
}

/// The largest jerk of the applied controls after the first period, m/s³ (the first is
/// measured against an acceleration the planner was never told).
fn jerk_after_the_first_period(r: &RunRecord) -> f64 {
    r.steps
        .windows(2)
        .map(|w| (w[1].control.accel - w[0].control.accel).abs() / r.dt)
        .fold(0.0, f64::max)
}

fn check(name: &str, toml: &str) {
    check_with(
        name,
        toml,
        &[Backend::Ipopt, Backend::Sqp],
        Some(COMFORT_JERK_MPS3),
    );
}

fn check_with(name: &str, toml: &str, backends: &[Backend], jerk: Option<f64>) {
    for &backend in backends {
        let r = run(toml, backend);
        let m = &r.metrics;
        let what = format!("{name} with {backend}: {m:?}");
        assert!(m.max_lateral_error_m <= 0.05, "weaves: {what}");
        assert!(m.max_steering_rate_deg_s <= 10.0, "steers: {what}");
        let gap = m.min_gap_m.expect("a lead");
        assert!(gap >= MIN_GAP_M - 0.01, "gap {gap}: {what}");
        assert!(
            m.max_corridor_violation_m <= 0.01,
            "leaves the corridor: {what}"
        );
        assert_eq!(m.fallbacks, 0, "falls back: {what}");
        if let Some(band) = jerk {
            let j = jerk_after_the_first_period(&r);
            assert!(j <= band, "jerk {j} m/s³: {what}");
        }
    }
}

#[test]
fn behind_a_lead_that_brakes_hard_to_a_crawl_it_brakes_in_its_lane() {
    check(
        "lead brakes to a crawl",
        include_str!("../examples/scenarios/lead_brakes_to_crawl.toml"),
    );
}

#[test]
fn in_stop_and_go_traffic_it_stops_and_goes_in_its_lane() {
    // The lead stops braking at 3 m/s², more than the comfort deceleration: the car has to
    // brake harder than comfort too, and comes to rest without easing off the brake (10 m/s³
    // in the last 0.3 s; docs/formulation.md).
    check_with(
        "stop and go",
        include_str!("../examples/scenarios/lead_stop_and_go.toml"),
        &[Backend::Ipopt, Backend::Sqp],
        None,
    );
}

#[test]
fn behind_a_much_slower_lead_it_brakes_to_its_speed_and_follows() {
    check(
        "slow lead",
        include_str!("../examples/scenarios/slow_lead.toml"),
    );
}

#[test]
fn behind_a_slower_lead_in_a_bend_it_follows_on_the_centre_line() {
    check(
        "slow lead in a bend",
        include_str!("../examples/scenarios/slow_lead_curve.toml"),
    );
}

#[test]
fn behind_a_lead_braking_in_a_bend_it_brakes_without_drifting() {
    check(
        "lead brakes in a bend",
        include_str!("../examples/scenarios/lead_brakes_curve.toml"),
    );
}

/// The property on the transcribed cost itself, at the first step behind the slow lead
/// (desired 15 m/s, lead at 5 m/s): the planner's problem has a straight, in-lane trajectory
/// (the centre line at the reference speed) that is feasible with the gap row inactive and
/// costs (almost) nothing in speed; a weave at the same progress along the road costs more
/// speed, not less. With the raw desired speed instead (the stage off), that straight
/// trajectory pays the whole speed deficit.
#[test]
fn on_the_cost_lateral_motion_cannot_buy_speed() {
    use corridor::models::KinematicBicycle;
    use corridor::mpc::{MpcTranscription, ProblemData};
    use corridor::nlp::Nlp;
    use corridor::planner::{CarefulOptions, Formulation, PlannerSettings, TrajectoryPlanner};

    let world = Scenario::from_toml_str(include_str!("../examples/scenarios/slow_lead.toml"))
        .unwrap()
        .world()
        .unwrap();
    let problem = |settings: PlannerSettings| -> ProblemData {
        let solver = Backend::Sqp.build().unwrap();
        let mut planner =
            TrajectoryPlanner::<KinematicBicycle>::new(KinematicBicycle::paper(), settings, solver)
                .unwrap();
        let dt = planner.settings().dt();
        planner
            .step(
                &world.initial_state(),
                &world.desired_speed(),
                &world.road,
                &world.constraint_generator(0.0, dt),
            )
            .unwrap();
        planner.last_problem().clone()
    };
    let with_stage = problem(PlannerSettings::default());
    let raw = problem(
        PlannerSettings::default().with_formulation(Formulation::Careful(CarefulOptions {
            reference_speed: None,
            ..CarefulOptions::default()
        })),
    );
    // The reference brakes: it is below the desired 15 m/s by the horizon's end.
    let v_ref: Vec<f64> = with_stage.steps.iter().map(|s| s.desired_speed).collect();
    assert!(*v_ref.last().unwrap() < 14.0, "{v_ref:?}");

    // A trajectory along +x at the reference's speeds, with an optional weave of amplitude
    // `amp` (m) at the same progress x_k: the heading turns the speed sideways, the speed
    // grows so that the progress rate stays v_ref.
    let trajectory =
        |data: &ProblemData, amp: f64| -> (MpcTranscription<KinematicBicycle>, Vec<f64>) {
            let mut t = MpcTranscription::new(KinematicBicycle::paper(), data).unwrap();
            let layout = t.layout().clone();
            let n = layout.horizon();
            let dt = data.grid.control_period();
            let mut w = t.initial_guess().to_vec();
            let z0 = data.initial_state;
            let (mut x, mut v_prev) = (z0.x, z0.v);
            for k in 0..=n {
                let v_along = if k == 0 { z0.v } else { v_ref[k - 1] };
                if k > 0 {
                    x += 0.5 * (v_prev + v_along) * dt;
                }
                let phase = std::f64::consts::TAU * k as f64 / n as f64;
                let slope = if k == 0 {
                    0.0
                } else {
                    amp * phase.cos() * std::f64::consts::TAU / (v_along * n as f64 * dt).max(1e-9)
                };
                let psi = slope.atan();
                let s = layout.state_index(k);
                w[s] = x;
                w[s + 1] = if k == 0 { z0.y } else { amp * phase.sin() };
                w[s + 2] = psi;
                w[s + 3] = v_along / psi.cos();
                if k < n {
                    let a = (v_ref[k] - v_along) / dt;
                    w[s + 4] = a;
                    w[s + 5] = 0.0;
                }
                v_prev = v_along;
            }
            t.set_initial_guess(&w).unwrap();
            (t, w)
        };
    let speed_cost = |data: &ProblemData, amp: f64| {
        let (t, w) = trajectory(data, amp);
        t.cost_terms(&w).unwrap().speed
    };

    // The straight trajectory at the reference is feasible and its speed cost is ~0.
    let (mut t, w) = trajectory(&with_stage, 0.0);
    let violation = t.max_violation(&w).unwrap();
    assert!(
        violation.max < 1e-6,
        "straight at the reference violates: {violation:?}"
    );
    let mut g = vec![0.0; t.num_constraints()];
    t.constraints(&w, &mut g).unwrap();
    let gap_rows = t.layout().all_user_rows();
    assert!(
        g[gap_rows].iter().all(|&r| r < -0.4),
        "the gap row is active on the straight reference trajectory"
    );
    let straight = speed_cost(&with_stage, 0.0);
    assert!(straight < 1e-6, "speed cost {straight}");
    for amp in [0.1, 0.5, 1.0, 1.5] {
        let weave = speed_cost(&with_stage, amp);
        assert!(
            weave > straight + 1e-4 * amp * amp,
            "amplitude {amp}: {weave} <= {straight}"
        );
    }
    // Against the raw desired speed the same straight, feasible trajectory pays the whole
    // deficit (weighted 1e3 in the objective): that is what any lateral coupling of the speed
    // term, or of the binding gap's multiplier, could trade against.
    let deficit = speed_cost(&raw, 0.0);
    assert!(deficit > 10.0, "raw deficit cost {deficit}");
}
