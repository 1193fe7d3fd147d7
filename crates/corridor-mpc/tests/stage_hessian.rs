//! The Hessian of the Lagrangian, assembled per stage from parts differentiated over only
//! their curvature inputs, against central differences of the Lagrangian gradient for both
//! bicycle models, every speed term, hard and soft corridor, with the model-owned rows
//! (lateral acceleration, steering rate) and nonlinear user constraints; the multipliers
//! random, also with only one kind of row weighted so that a wrong entry of that kind is
//! not hidden by the others.

mod common;

use common::*;
use corridor_api::{Constraint, Control, Expr, State};
use corridor_models::{
    DynamicBicycle, DynamicParams, Geometry, KinematicBicycle, Limits, VehicleModel,
};
use corridor_mpc::{CorridorConstraint, MpcTranscription, Nlp, ProblemData, RowKind, SpeedTerm};

const TOL: f64 = 1e-6;

fn limits() -> Limits {
    Limits {
        lateral_accel_max_mps2: Some(3.0),
        steer_rate_max_radps: Some(0.5),
        ..Limits::PAPER
    }
}

fn dynamic() -> DynamicBicycle {
    DynamicBicycle::new(
        Geometry {
            l_f_m: 1.2,
            l_r_m: 1.6,
        },
        DynamicParams {
            mass_kg: 1500.0,
            yaw_inertia_kgm2: 2500.0,
            cornering_stiffness_front_n_per_rad: 80_000.0,
            cornering_stiffness_rear_n_per_rad: 90_000.0,
        },
        limits(),
    )
    .unwrap()
}

fn problem(speed_term: SpeedTerm, soft: bool) -> ProblemData {
    let mut data = dlc_problem(State::new(25.0, 0.5, 0.1, 10.0), 5, 1.0);
    data.speed_term = speed_term;
    data.previous_control = Some(Control::new(0.2, 0.03));
    if soft {
        data.corridor = CorridorConstraint::Soft { penalty: 80.0 };
    }
    // The directional term's margin and centre-line factor: a bend (alternating, one straight
    // step) so that its x, y curvature is exercised.
    data.directional_margin_mps = 0.5;
    data.directional_deficit_weight = 0.7;
    for (i, step) in data.steps.iter_mut().enumerate() {
        step.curvature = [0.03, -0.05, 0.0, 0.08, -0.02][i % 5];
        let c = &step.corridor;
        if i % 2 == 1 {
            step.constraints.push(Constraint::keep_out_circle(
                c.center_x + 3.0,
                c.center_y - 1.0,
                1.5,
            ));
        }
        step.constraints.push(Constraint::custom(
            Expr::y().atan2(Expr::x() + 10.0) * Expr::v() - Expr::psi().sin() * 2.0,
        ));
    }
    data
}

/// A random point near the guess (positions, headings, speeds, controls; the dynamic
/// bicycle's lateral velocity and yaw rate too), slacks positive.
fn point<M: VehicleModel, const NS: usize>(
    nlp: &MpcTranscription<M, NS>,
    rng: &mut Rng,
) -> Vec<f64> {
    let layout = nlp.layout();
    let mut w = nlp.initial_guess().to_vec();
    for k in 0..=layout.horizon() {
        for (j, x) in w[layout.state_range(k)].iter_mut().enumerate() {
            *x += match j {
                0 | 1 => rng.uniform(-1.0, 1.0),
                2 => rng.uniform(-0.3, 0.3),
                3 => rng.uniform(-3.0, 3.0),
                _ => rng.uniform(-0.5, 0.5),
            };
        }
        if k < layout.horizon() {
            let c = layout.control_index(k);
            w[c] = rng.uniform(-2.0, 2.0);
            w[c + 1] = rng.uniform(-0.3, 0.3);
        }
    }
    for i in layout.slack_range() {
        w[i] = rng.uniform(0.1, 1.0);
    }
    w
}

fn check<M: VehicleModel, const NS: usize>(model: M) {
    let mut seed = 1;
    for speed_term in [
        SpeedTerm::Paper,
        SpeedTerm::VelocityVector,
        SpeedTerm::Directional,
    ] {
        for soft in [false, true] {
            let data = problem(speed_term, soft);
            let mut nlp = MpcTranscription::<M, NS>::new(model.clone(), &data).unwrap();
            let layout = nlp.layout().clone();
            assert_eq!(layout.all_model_rows().len(), 3 * layout.horizon());
            assert_eq!(layout.has_corridor_slacks(), soft);
            let m = nlp.num_constraints();
            let w = point(&nlp, &mut Rng::new(seed));
            let mut rng = Rng::new(seed + 100);
            seed += 1;
            // All rows weighted; then each kind of nonlinear row alone (sigma = 0), so that
            // an error in one part is not masked by the curvature of the others.
            let all: Vec<f64> = (0..m).map(|_| rng.uniform(-2.0, 2.0)).collect();
            let kinds: [fn(RowKind) -> bool; 3] = [
                |r| matches!(r, RowKind::Dynamics { .. }),
                |r| matches!(r, RowKind::LateralAccel { .. }),
                |r| matches!(r, RowKind::User { .. }),
            ];
            let mut cases = vec![(1.3, all.clone())];
            for kind in kinds {
                let only: Vec<f64> = (0..m)
                    .map(|r| match layout.row_kind(r) {
                        Some(k) if kind(k) => all[r],
                        _ => 0.0,
                    })
                    .collect();
                assert!(only.iter().any(|&l| l != 0.0), "no row of a kind");
                cases.push((0.0, only));
            }
            // The cost alone.
            cases.push((1.0, vec![0.0; m]));
            for (sigma, lambda) in cases {
                let (h, asym) = hessian_error(&mut nlp, &w, sigma, &lambda);
                assert!(
                    h <= TOL && asym <= TOL,
                    "{speed_term:?}, soft {soft}, sigma {sigma}: Hessian error {h:e}, \
                     asymmetry {asym:e}"
                );
            }
        }
    }
}

#[test]
fn kinematic_bicycle_hessian_matches_finite_differences() {
    check::<_, 6>(KinematicBicycle::new(2.67, 2.10, limits()).unwrap());
}

#[test]
fn dynamic_bicycle_hessian_matches_finite_differences() {
    check::<_, 8>(dynamic());
}
