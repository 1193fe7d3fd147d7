use super::*;

const DT: f64 = 0.075;
const N: usize = 30;

fn limits(lateral: Option<f64>) -> ProfileLimits {
    ProfileLimits {
        speed_max_mps: 50.0,
        accel_max_mps2: 2.5,
        accel_min_mps2: -5.0,
        lateral_accel_max_mps2: lateral,
    }
}

/// A straight road along +x sampled where a guess at `v_guess` would be.
fn samples(v_guess: f64) -> Vec<(f64, CorridorSample)> {
    (1..=N)
        .map(|k| {
            let s = v_guess * DT * k as f64;
            (s, CorridorSample::new(s, 0.0, 0.0, 1.75, 1.75))
        })
        .collect()
}

fn profile(
    v0: f64,
    samples: &[(f64, CorridorSample)],
    desired: f64,
    curvature: impl Fn(f64) -> f64,
    constraints: impl Fn(usize) -> Vec<Constraint>,
    lateral: Option<f64>,
) -> SpeedProfile {
    let cons: Vec<Vec<Constraint>> = (1..=N).map(constraints).collect();
    let steps: Vec<ProfileStep<'_>> = samples
        .iter()
        .zip(&cons)
        .map(|((s, c), cons)| ProfileStep {
            s_m: *s,
            corridor: c,
            curvature: curvature(*s),
            desired_speed_mps: desired,
            constraints: cons,
            dt_s: DT,
        })
        .collect();
    let mut p = SpeedProfile::default();
    p.compute(
        v0,
        0.0,
        &steps[..],
        &limits(lateral),
        &ReferenceSpeedSettings::default(),
    );
    p
}

/// The comfort jerk of the default settings, m/s³.
const JERK: f64 = 2.5;

fn assert_jerk_at_most(p: &SpeedProfile, jerk: f64) {
    let mut a = 0.0;
    for &b in p.accels() {
        assert!(
            (b - a).abs() <= jerk * DT + 1e-9,
            "jerk {} in {:?}",
            (b - a) / DT,
            p.accels()
        );
        a = b;
    }
}

fn assert_drivable(p: &SpeedProfile, v0: f64) {
    let mut v = v0;
    for &w in p.speeds() {
        let a = (w - v) / DT;
        assert!((-5.0 - 1e-6..=2.5 + 1e-6).contains(&a), "acceleration {a}");
        v = w;
    }
}

#[test]
fn on_a_free_road_the_profile_is_the_desired_speed() {
    let p = profile(10.0, &samples(10.0), 10.0, |_| 0.0, |_| vec![], None);
    assert!(p.speeds().iter().all(|&v| (v - 10.0).abs() < 1e-9));
    let p = profile(4.0, &samples(4.0), 10.0, |_| 0.0, |_| vec![], None);
    // From 4 m/s at rest acceleration it builds up to the vehicle's limit at the comfort
    // jerk, towards 10 m/s.
    assert!((p.accels()[0] - JERK * DT).abs() < 1e-9, "{:?}", p.accels());
    assert!(p.accels().iter().any(|&a| (a - 2.5).abs() < 1e-9));
    assert_drivable(&p, 4.0);
    assert_jerk_at_most(&p, JERK);
}

#[test]
fn it_stops_short_of_a_stop_line_by_the_margin() {
    // 10 m/s, a line 12 m ahead: comfortable braking needs 25 m, so it brakes harder.
    let line = |_| vec![Constraint::stop_line(12.0, 0.0, 0.0)];
    let p = profile(10.0, &samples(10.0), 10.0, |_| 0.0, line, None);
    assert_drivable(&p, 10.0);
    let last = *p.positions().last().unwrap();
    assert!(last <= 11.5 + 1e-6, "ends at {last}");
    assert!(p.positions().iter().all(|&s| s <= 11.5 + 1e-6));
    assert!(*p.speeds().last().unwrap() < 0.5, "{:?}", p.speeds());
    // A line 60 m ahead: comfortable braking suffices and starts only when needed.
    let far = |_| vec![Constraint::stop_line(60.0, 0.0, 0.0)];
    let p = profile(10.0, &samples(10.0), 10.0, |_| 0.0, far, None);
    let decel = (10.0 - p.speeds()[N - 1]) / (N as f64 * DT);
    assert!(decel <= 2.0 + 1e-6, "{decel}");
    assert!(p.speeds()[0] > 9.9);
    assert_jerk_at_most(&p, JERK);
}

#[test]
fn behind_a_slower_lead_it_keeps_the_gap_and_can_follow_beyond_the_horizon() {
    // Lead 20 m ahead at 5 m/s, 8 m gap, car at 15 m/s.
    let lead = |k: usize| {
        let x = 20.0 + 5.0 * DT * k as f64;
        vec![Constraint::min_gap_behind(x, 0.0, 0.0, 8.0)]
    };
    let p = profile(15.0, &samples(15.0), 15.0, |_| 0.0, lead, None);
    assert_drivable(&p, 15.0);
    for (k, (&s, &cap)) in p.positions().iter().zip(p.caps()).enumerate() {
        let lead_x = 20.0 + 5.0 * DT * (k + 1) as f64;
        assert!(
            (cap - (lead_x - 8.0 - 0.5)).abs() < 1e-3,
            "cap {cap} at {k}"
        );
        assert!(
            s <= cap + 1e-6,
            "position {s} past cap {cap} at step {}",
            k + 1
        );
    }
    // At the end it can still match the lead's speed behind the extrapolated cap.
    let (s, v) = (p.positions()[N - 1], p.speeds()[N - 1]);
    let gap_left = p.caps()[N - 1] - s;
    let closing = (v - 5.0).max(0.0);
    assert!(closing * closing / (2.0 * 5.0) <= gap_left + 1e-6);
}

#[test]
fn it_slows_before_a_bend_too_tight_for_its_lateral_limit() {
    // 20 m/s towards a R = 40 m bend starting 35 m ahead, lateral limit 4 m/s²: 12.65 m/s.
    let kappa = |s: f64| if s > 35.0 { 1.0 / 40.0 } else { 0.0 };
    let v_bend = (4.0f64 * 40.0).sqrt();
    let p = profile(20.0, &samples(20.0), 20.0, kappa, |_| vec![], Some(4.0));
    assert_drivable(&p, 20.0);
    for (&s, &v) in p.positions().iter().zip(p.speeds()) {
        if s > 35.0 + 1.0 {
            assert!(v <= v_bend + 0.05, "{v} at {s}");
        }
    }
    // Without a lateral limit nothing slows it.
    let p = profile(20.0, &samples(20.0), 20.0, kappa, |_| vec![], None);
    assert!(p.speeds().iter().all(|&v| (v - 20.0).abs() < 1e-9));
}

#[test]
fn an_obstacle_that_leaves_room_does_not_cap_progress_but_one_across_the_road_does() {
    let beside = |_| vec![Constraint::keep_out_circle(15.0, 1.0, 1.0)];
    let p = profile(10.0, &samples(10.0), 10.0, |_| 0.0, beside, None);
    assert!(p.caps().iter().all(|c| c.is_infinite()));
    let across = |_| vec![Constraint::keep_out_circle(15.0, 0.0, 3.0)];
    let p = profile(10.0, &samples(10.0), 10.0, |_| 0.0, across, None);
    // It covers the 3.5 m wide corridor from x = 15 - sqrt(9 - 1.75²) = 12.56 m on, and
    // is stopped for where it first reaches into it, at x = 12 m.
    let first = 12.0;
    assert!(
        (p.caps()[0] - (first - 0.5)).abs() < 0.01,
        "{}",
        p.caps()[0]
    );
    assert!(p.positions().iter().all(|&s| s <= first - 0.5 + 1e-6));
}

#[test]
fn a_custom_expression_blocks_where_it_is_violated_across_the_corridor() {
    // x <= 20 written as an expression the planner cannot read as geometry.
    let custom = |_| vec![Constraint::custom(corridor_api::Expr::x() - 20.0)];
    let p = profile(10.0, &samples(10.0), 10.0, |_| 0.0, custom, None);
    assert!((p.caps()[0] - 19.5).abs() < 0.01, "{}", p.caps()[0]);
}

/// A lead at 15 m/s `ahead` metres in front, predicted braking at 3 m/s² to rest (a tracker's
/// constant-deceleration prediction), 8 m gap.
fn braking_lead(ahead: f64) -> impl Fn(usize) -> Vec<Constraint> {
    move |k: usize| {
        let t = (DT * k as f64).min(5.0);
        let x = ahead + 15.0 * t - 1.5 * t * t;
        vec![Constraint::min_gap_behind(x, 0.0, 0.0, 8.0)]
    }
}

#[test]
fn behind_a_lead_that_brakes_it_builds_up_its_braking_at_the_comfort_jerk() {
    // 50 m ahead: the lead stops 37.5 m further on; stopping 8.5 m behind it from 15 m/s
    // needs 1.3 m/s² now, so comfortable braking can wait, and stays comfortable.
    let p = profile(
        15.0,
        &samples(15.0),
        15.0,
        |_| 0.0,
        braking_lead(50.0),
        None,
    );
    assert_drivable(&p, 15.0);
    assert_jerk_at_most(&p, JERK);
    assert!(
        p.accels().iter().all(|&a| a >= -2.0 - 1e-9),
        "{:?}",
        p.accels()
    );
    // 40 m ahead: 1.65 m/s² now, more once the braking has built up: braking starts at once,
    // builds up at the comfort jerk and holds a little over the comfort deceleration.
    let p = profile(
        15.0,
        &samples(15.0),
        15.0,
        |_| 0.0,
        braking_lead(40.0),
        None,
    );
    assert_drivable(&p, 15.0);
    assert_jerk_at_most(&p, JERK);
    assert!(p.accels()[0] < 0.0, "{:?}", p.accels());
    assert!(p.accels().iter().all(|&a| a >= -2.5), "{:?}", p.accels());
}

#[test]
fn a_bend_revealed_late_is_met_by_braking_harder_than_comfort() {
    // 20 m/s, a R = 40 m bend 30 m ahead, lateral limit 4 m/s² (12.65 m/s): 2 m/s² would need
    // 60 m, full braking 24 m. The lateral limit is the vehicle's, so it is kept.
    let kappa = |s: f64| if s > 30.0 { 1.0 / 40.0 } else { 0.0 };
    let v_bend = (4.0f64 * 40.0).sqrt();
    let p = profile(20.0, &samples(20.0), 20.0, kappa, |_| vec![], Some(4.0));
    assert_drivable(&p, 20.0);
    for (&s, &v) in p.positions().iter().zip(p.speeds()) {
        if s > 30.0 + 1.0 {
            assert!(v <= v_bend + 0.05, "{v} at {s}");
        }
    }
    assert!(
        p.accels().iter().any(|&a| a < -2.0 - 1e-6),
        "{:?}",
        p.accels()
    );
}

#[test]
fn a_desired_speed_far_below_the_current_one_is_approached_comfortably() {
    // The caller asks for 5 m/s at 15: a wish, not a vehicle limit, so comfort braking.
    let p = profile(15.0, &samples(15.0), 5.0, |_| 0.0, |_| vec![], None);
    assert_jerk_at_most(&p, JERK);
    assert!(
        p.accels().iter().all(|&a| a >= -2.0 - 1e-9),
        "{:?}",
        p.accels()
    );
    assert!((p.accels()[N - 1] + 2.0).abs() < 1e-9, "{:?}", p.accels());
}
