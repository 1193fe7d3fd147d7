//! Per-call time of each evaluation of the transcribed double-lane-change problem (N = 30,
//! directional speed term, previous control given) for the kinematic and the dynamic
//! bicycle: the fastest of 41 batches of 50 calls, µs (the fastest, because the machine is
//! shared and noisy).
//!
//! `cargo run --release -p corridor-nlp --example eval_timing [kinematic|dynamic|both]
//! [hessian|jacobian|gradient]`: with a second argument, only that evaluation, 2000 times
//! (for `perf record`).

use corridor_api::{CorridorSample, State};
use corridor_models::{DynamicBicycle, DynamicParams, Geometry, KinematicBicycle, VehicleModel};
use corridor_mpc::{MpcTranscription, Nlp, ProblemData, PAPER_DT};
use std::hint::black_box;
use std::time::Instant;

fn dlc_corridor(x: f64, _y: f64, s: f64) -> CorridorSample {
    let xc = x + s;
    let c = corridor_test_problems::dlc::double_lane_change(xc);
    CorridorSample::new(xc, c.y, c.slope.atan(), 2.5, 2.5)
}

fn fastest_us(mut f: impl FnMut()) -> f64 {
    let mut t = Vec::new();
    for _ in 0..41 {
        let start = Instant::now();
        for _ in 0..50 {
            f();
        }
        t.push(start.elapsed().as_secs_f64() * 1e6 / 50.0);
    }
    t.sort_by(f64::total_cmp);
    t[0]
}

fn run<M: VehicleModel, const NS: usize>(name: &str, model: M) {
    let mut data = ProblemData::on_road(
        State::new(20.0, 0.0, 0.0, 10.0),
        &dlc_corridor,
        10.0,
        30,
        PAPER_DT,
        1.0,
    );
    data.speed_term = corridor_mpc::SpeedTerm::Directional;
    data.previous_control = Some(corridor_api::Control::new(0.1, 0.01));
    let mut nlp = MpcTranscription::<M, NS>::new(model, &data).expect("valid");
    let (n, m) = (nlp.num_variables(), nlp.num_constraints());
    let mut w = vec![0.0; n];
    nlp.initial_point(&mut w);
    let mut grad = vec![0.0; n];
    let mut g = vec![0.0; m];
    let mut jac = vec![0.0; nlp.jacobian_pattern().nnz()];
    let mut hess = vec![0.0; nlp.hessian_pattern().nnz()];
    let lambda: Vec<f64> = (0..m).map(|i| 0.1 + (i % 7) as f64 * 0.05).collect();
    if let Some(kind) = std::env::args().nth(2) {
        // Only one evaluation kind, 2000 times (for a profiler).
        for _ in 0..2000 {
            match kind.as_str() {
                "hessian" => nlp
                    .hessian_values(black_box(&w), 1.0, &lambda, &mut hess)
                    .unwrap(),
                "jacobian" => nlp.jacobian_values(black_box(&w), &mut jac).unwrap(),
                _ => nlp.objective_gradient(black_box(&w), &mut grad).unwrap(),
            }
        }
        return;
    }
    let f = fastest_us(|| {
        black_box(nlp.objective(black_box(&w)).unwrap());
    });
    let gr = fastest_us(|| nlp.objective_gradient(black_box(&w), &mut grad).unwrap());
    let c = fastest_us(|| nlp.constraints(black_box(&w), &mut g).unwrap());
    let j = fastest_us(|| nlp.jacobian_values(black_box(&w), &mut jac).unwrap());
    let h = fastest_us(|| {
        nlp.hessian_values(black_box(&w), 1.0, &lambda, &mut hess)
            .unwrap()
    });
    let sum: f64 = hess.iter().sum();
    println!(
        "{name}: f {f:.2} µs, grad {gr:.2}, g {c:.2}, jac {j:.2}, hess {h:.2} µs ({} nnz, sum {sum:.12e})",
        hess.len()
    );
}

fn main() {
    let which = std::env::args().nth(1).unwrap_or_default();
    if which != "dynamic" {
        run::<_, 6>("kinematic", KinematicBicycle::paper());
    }
    if which == "kinematic" {
        return;
    }
    let dynamic = DynamicBicycle::new(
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
        corridor_models::Limits::PAPER,
    )
    .expect("valid");
    run::<_, 8>("dynamic", dynamic);
}
