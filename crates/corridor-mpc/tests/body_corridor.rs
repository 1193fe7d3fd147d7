//! The corridor rows on the body's outline: their values are the corners' residuals, their
//! exact first and second derivatives (nonlinear in the heading) match central finite
//! differences for both bicycles and for hard and soft corridors, and a problem with the
//! reference point keeps its rows exactly.

mod common;

use common::*;
use corridor_api::{Constraint, CorridorSample, State};
use corridor_models::{DynamicBicycle, KinematicBicycle, VehicleConfig};
use corridor_mpc::{
    BodyStations, CorridorConstraint, CorridorFootprint, DataError, MpcTranscription, Nlp,
    ProblemData,
};

const BODY: CorridorFootprint = CorridorFootprint::Rectangle {
    front_m: 3.6,
    rear_m: 3.1,
    half_width_m: 0.925,
};

fn body_problem(horizon: usize) -> ProblemData {
    let mut data = dlc_problem(State::new(25.0, 0.5, 0.1, 10.0), horizon, 1.0);
    data.footprint = BODY;
    let c = data.steps[1].corridor;
    data.steps[1].constraints.push(Constraint::keep_out_circle(
        c.center_x + 2.0,
        c.center_y,
        1.0,
    ));
    data
}

/// `c` moved `ds` m along its heading, turned by `turn` rad and `widen` m wider on the left:
/// a corridor sampled somewhere else along a bend.
fn moved(c: &CorridorSample, ds: f64, turn: f64, widen: f64) -> CorridorSample {
    let (s, co) = c.heading.sin_cos();
    CorridorSample {
        center_x: c.center_x + co * ds,
        center_y: c.center_y + s * ds,
        heading: c.heading + turn,
        left: c.left + widen,
        right: c.right,
    }
}

/// [`body_problem`] with the corridor at the body's front and rear stations on every step, as
/// on a left bend: turned and shifted against the step's own.
fn stations_problem(horizon: usize) -> ProblemData {
    let mut data = body_problem(horizon);
    for st in &mut data.steps {
        st.body_corridor = Some(BodyStations {
            front: moved(&st.corridor, 3.6, 0.06, 0.1),
            rear: moved(&st.corridor, -3.1, -0.05, -0.2),
        });
    }
    data
}

/// The body corner `(forward, left)` of state `z` in the world frame.
fn corner(z: &State, forward: f64, left: f64) -> (f64, f64) {
    let (s, c) = z.psi.sin_cos();
    (z.x + c * forward - s * left, z.y + s * forward + c * left)
}

#[test]
fn the_rows_are_the_body_corners_residuals() {
    let data = body_problem(5);
    let mut nlp = transcribe(&data);
    let layout = nlp.layout().clone();
    assert_eq!(layout.corridor_points_per_side(), 2);
    let w = random_point(&layout, &data, &mut Rng::new(11));
    let mut g = vec![0.0; nlp.num_constraints()];
    nlp.constraints(&w, &mut g).unwrap();
    for k in 1..=layout.horizon() {
        let s = layout.state_index(k);
        let z = State::new(w[s], w[s + 1], w[s + 2], w[s + 3]);
        let [left, right] = data.steps[k - 1].corridor.boundaries();
        let rows: Vec<usize> = layout.corridor_rows(k).collect();
        let expected = [
            (left, corner(&z, 3.6, 0.925)),
            (left, corner(&z, -3.1, 0.925)),
            (right, corner(&z, 3.6, -0.925)),
            (right, corner(&z, -3.1, -0.925)),
        ];
        for (&row, (plane, (x, y))) in rows.iter().zip(expected) {
            let want = plane.residual(x, y);
            assert!(
                (g[row] - want).abs() <= 1e-12,
                "row {row}: {} vs {want}",
                g[row]
            );
        }
    }
    // The excess is the worst corner's.
    let (excess, _) = nlp.corridor_excess(&w).unwrap();
    let worst = layout.all_corridor_rows().map(|r| g[r]).fold(0.0, f64::max);
    assert_eq!(excess, worst);
}

#[test]
fn corner_rows_use_the_corridor_at_their_own_station() {
    let data = stations_problem(5);
    let mut nlp = transcribe(&data);
    let layout = nlp.layout().clone();
    let w = random_point(&layout, &data, &mut Rng::new(12));
    let mut g = vec![0.0; nlp.num_constraints()];
    nlp.constraints(&w, &mut g).unwrap();
    for k in 1..=layout.horizon() {
        let s = layout.state_index(k);
        let z = State::new(w[s], w[s + 1], w[s + 2], w[s + 3]);
        let b = data.steps[k - 1].body_corridor.expect("stations");
        let [front_left, front_right] = b.front.boundaries();
        let [rear_left, rear_right] = b.rear.boundaries();
        let expected = [
            (front_left, corner(&z, 3.6, 0.925)),
            (rear_left, corner(&z, -3.1, 0.925)),
            (front_right, corner(&z, 3.6, -0.925)),
            (rear_right, corner(&z, -3.1, -0.925)),
        ];
        for (row, (plane, (x, y))) in layout.corridor_rows(k).zip(expected) {
            let want = plane.residual(x, y);
            assert!(
                (g[row] - want).abs() <= 1e-12,
                "step {k} row {row}: {} vs {want}",
                g[row]
            );
        }
    }
}

#[test]
fn body_stations_need_a_body_and_valid_samples() {
    let mut data = stations_problem(4);
    data.footprint = CorridorFootprint::ReferencePoint;
    let err =
        corridor_mpc::KinematicTranscription::new(KinematicBicycle::paper(), &data).unwrap_err();
    assert!(
        matches!(err, DataError::BodyCorridorWithoutBody { k: 1 }),
        "{err}"
    );
    let mut data = stations_problem(4);
    if let Some(b) = data.steps[2].body_corridor.as_mut() {
        b.rear.left = f64::NAN;
    }
    let err =
        corridor_mpc::KinematicTranscription::new(KinematicBicycle::paper(), &data).unwrap_err();
    assert!(err.to_string().contains('3'), "names the step: {err}");
}

fn check_derivatives(nlp: &mut dyn Nlp, data: &ProblemData, layout: &corridor_mpc::Layout) {
    for seed in 1..=3 {
        let w = random_point(layout, data, &mut Rng::new(seed));
        let rows = layout.all_corridor_rows();
        let e = jacobian_error(nlp, &w, Some(rows.clone()));
        assert!(e <= TOL, "corridor Jacobian error {e:e}");
        let mut rng = Rng::new(seed + 70);
        let mut lambda = vec![0.0; nlp.num_constraints()];
        for r in rows {
            lambda[r] = rng.uniform(0.0, 3.0);
        }
        // With the cost too: the speed part goes by the lateral offset, the rows with it.
        let (h, asym) = hessian_error(nlp, &w, 0.8, &lambda);
        assert!(h <= TOL, "Hessian error {h:e}");
        assert!(asym <= TOL, "asymmetry {asym:e}");
        let e = gradient_error(nlp, &w);
        assert!(e <= TOL, "gradient error {e:e}");
    }
}

#[test]
fn kinematic_body_rows_have_exact_derivatives_hard_and_soft() {
    for corridor in [
        CorridorConstraint::Hard,
        CorridorConstraint::Soft { penalty: 1e4 },
    ] {
        let mut data = body_problem(8);
        data.corridor = corridor;
        let mut nlp = transcribe(&data);
        let layout = nlp.layout().clone();
        check_derivatives(&mut nlp, &data, &layout);
        let mut data = stations_problem(8);
        data.corridor = corridor;
        let mut nlp = transcribe(&data);
        let layout = nlp.layout().clone();
        check_derivatives(&mut nlp, &data, &layout);
    }
}

#[test]
fn dynamic_body_rows_have_exact_derivatives() {
    let config = VehicleConfig::preset("sedan").expect("preset");
    let model = DynamicBicycle::from_config(&config).unwrap();
    let data = body_problem(6);
    let mut nlp = MpcTranscription::<DynamicBicycle, 8>::new(model, &data).unwrap();
    let layout = nlp.layout().clone();
    for seed in 1..=2 {
        let mut w = vec![0.0; layout.num_variables()];
        let mut rng = Rng::new(seed);
        for k in 0..=layout.horizon() {
            let s = layout.state_index(k);
            let c = match k {
                0 => (25.0, 0.5),
                _ => {
                    let c = &data.steps[k - 1].corridor;
                    (c.center_x, c.center_y)
                }
            };
            w[s] = c.0 + rng.uniform(-1.0, 1.0);
            w[s + 1] = c.1 + rng.uniform(-1.0, 1.0);
            w[s + 2] = rng.uniform(-0.3, 0.3);
            w[s + 3] = rng.uniform(5.0, 12.0);
            w[s + 4] = rng.uniform(-0.3, 0.3);
            w[s + 5] = rng.uniform(-0.2, 0.2);
            if k < layout.horizon() {
                w[s + 6] = rng.uniform(-1.0, 1.0);
                w[s + 7] = rng.uniform(-0.1, 0.1);
            }
        }
        let rows = layout.all_corridor_rows();
        let e = jacobian_error(&mut nlp, &w, Some(rows.clone()));
        assert!(e <= TOL, "corridor Jacobian error {e:e}");
        let mut lambda = vec![0.0; nlp.num_constraints()];
        for r in rows {
            lambda[r] = rng.uniform(0.0, 3.0);
        }
        let (h, asym) = hessian_error(&mut nlp, &w, 0.6, &lambda);
        assert!(h <= TOL, "Hessian error {h:e}");
        assert!(asym <= TOL, "asymmetry {asym:e}");
    }
}

#[test]
fn switching_the_footprint_rebuilds_and_a_bad_dimension_is_named() {
    let point = dlc_problem(State::new(25.0, 0.5, 0.1, 10.0), 5, 1.0);
    let mut nlp = transcribe(&point);
    let m_point = nlp.num_constraints();
    let body = body_problem(5);
    assert_eq!(
        nlp.update(&body).unwrap(),
        corridor_mpc::Rebuilt::Everything
    );
    assert_eq!(nlp.num_constraints(), m_point + 2 * 5 + 1);
    let mut bad = body.clone();
    bad.footprint = CorridorFootprint::Rectangle {
        front_m: 3.6,
        rear_m: f64::NAN,
        half_width_m: 0.9,
    };
    let err =
        corridor_mpc::KinematicTranscription::new(KinematicBicycle::paper(), &bad).unwrap_err();
    assert!(
        matches!(err, DataError::InvalidFootprint { name: "rear_m", .. }),
        "{err}"
    );
    assert!(err.to_string().contains("rear_m"), "{err}");
}

#[test]
fn the_footprint_round_trips_through_json_and_defaults_to_the_reference_point() {
    let data = body_problem(3);
    let json = serde_json::to_string(&data).unwrap();
    assert!(json.contains("\"kind\":\"rectangle\""), "{json}");
    let back: ProblemData = serde_json::from_str(&json).unwrap();
    assert_eq!(back.footprint, BODY);
    let mut value: serde_json::Value = serde_json::from_str(&json).unwrap();
    value.as_object_mut().unwrap().remove("footprint");
    let old: ProblemData = serde_json::from_value(value).unwrap();
    assert_eq!(old.footprint, CorridorFootprint::ReferencePoint);
}
