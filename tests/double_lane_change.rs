//! The paper's double lane change (section VI-A, Figs. 9–10) in closed loop: inside the 5 m
//! corridor for every comfort weight, and the accuracy/comfort trade-off.

mod common;
use corridor::planner::Formulation;

const WEIGHTS: [f64; 5] = [0.01, 0.1, 1.0, 10.0, 100.0];

fn sweep(formulation: Formulation) -> Vec<corridor::sim::Metrics> {
    let world = common::world("double-lane-change");
    WEIGHTS
        .iter()
        .map(|&a| common::run(&world, formulation, a).metrics)
        .collect()
}

/// Bound on the longitudinal jerk of a lateral manoeuvre at constant speed, m/s³ (the stop
/// sign's is 4.6 m/s³; the comfort a lateral manoeuvre buys is in the steering rate).
const LATERAL_MANOEUVRE_JERK_MPS3: f64 = 0.25;

/// Every weight: inside the corridor, no fallback, speed held, longitudinal jerk below
/// [`LATERAL_MANOEUVRE_JERK_MPS3`]. Across weights: lateral error grows, steering rate falls.
/// `slack_up_to_1` (m) is allowed on the lateral-error ordering between weights up to a = 1.
///
/// The longitudinal jerk is not ordered by the weight in either formulation. (The paper
/// formulation's was, 9.5e-3 falling to 6.7e-4 m/s³, while the warm start repeated the last
/// state: the planner evaluates the callables at the guessed states, so the last stage's
/// centre point sat `v dt` = 0.75 m behind the car, and its pull along the road grew with the
/// accuracy weight. With the rolled-out warm start it is gone, and what is left is
/// 1.7e-4–8.6e-4 m/s³ in no order, the same with Ipopt and SQP.)
fn check_sweep(name: &str, m: &[corridor::sim::Metrics], slack_up_to_1: f64) {
    for (a, m) in WEIGHTS.iter().zip(m) {
        assert!(
            m.max_corridor_violation_m <= 0.01,
            "{name} a={a}: corridor violation {}",
            m.max_corridor_violation_m
        );
        assert_eq!(
            m.fallbacks, 0,
            "{name} a={a}: fallbacks {:?}",
            m.status_counts
        );
        assert!(
            (m.final_speed_mps - 10.0).abs() < 0.1,
            "{name} a={a}: final speed {}",
            m.final_speed_mps
        );
        assert!(
            m.max_abs_jerk_mps3 < LATERAL_MANOEUVRE_JERK_MPS3,
            "{name} a={a}: jerk {}",
            m.max_abs_jerk_mps3
        );
    }
    for (w, pair) in WEIGHTS.windows(2).zip(m.windows(2)) {
        let slack = if w[1] <= 1.0 { slack_up_to_1 } else { 0.0 };
        assert!(
            pair[1].rms_lateral_error_m + slack > pair[0].rms_lateral_error_m,
            "{name}: rms lateral error must grow from a={} to a={}: {} -> {}",
            w[0],
            w[1],
            pair[0].rms_lateral_error_m,
            pair[1].rms_lateral_error_m
        );
        assert!(
            pair[1].max_steering_rate_deg_s < pair[0].max_steering_rate_deg_s,
            "{name}: steering rate must fall from a={} to a={}: {} -> {}",
            w[0],
            w[1],
            pair[0].max_steering_rate_deg_s,
            pair[1].max_steering_rate_deg_s
        );
    }
}

#[test]
fn paper_formulation_trades_accuracy_for_comfort() {
    check_sweep("paper", &sweep(Formulation::Paper), 0.0);
}

#[test]
fn default_formulation_trades_accuracy_for_comfort() {
    let m = sweep(Formulation::default());
    // Below a = 1 the default tracks the centre line to within a centimetre and the lateral
    // error no longer orders by a (sub-millimetre differences); from there on it grows
    // strictly.
    // Its speed term measures progress along the centre line, so in the bends of the lane
    // change the speed follows the lateral offset by about `kappa n v` (centimetres per
    // second); the longitudinal jerk that leaves (0.02-0.11 m/s³ over the weights) does not
    // order by a. It is bounded instead.
    check_sweep("default", &m, 0.005);
    assert!(
        m[0].max_lateral_error_m < 0.05,
        "default a=0.01 tracks within 5 cm: {}",
        m[0].max_lateral_error_m
    );
}
