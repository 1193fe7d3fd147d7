//! The RK4 step of the kinematic bicycle, differentiated by AD, against central finite
//! differences: directly, and as the dynamics rows of the transcription.

#![allow(clippy::needless_range_loop)] // matrix code reads better with indices

mod common;

use common::*;
use corridor_api::State;
use corridor_models::{rk4_step, KinematicBicycle};
use corridor_mpc::ad::{Dual, Dual2};
use corridor_mpc::Nlp;

fn step_f64(s: &[f64]) -> [f64; 4] {
    rk4_step(
        &KinematicBicycle::paper(),
        &[s[0], s[1], s[2], s[3]],
        &[s[4], s[5]],
        0.075,
    )
}

fn step_gradient(s: &[f64], out: usize) -> [f64; 6] {
    let d: [Dual<6>; 6] = std::array::from_fn(|i| Dual::variable(s[i], i));
    let f = rk4_step(
        &KinematicBicycle::paper(),
        &[d[0], d[1], d[2], d[3]],
        &[d[4], d[5]],
        0.075,
    );
    f[out].eps
}

#[test]
fn rk4_step_jacobian_and_hessians_match_finite_differences() {
    let mut rng = Rng::new(7);
    for _ in 0..20 {
        let s = [
            rng.uniform(-50.0, 50.0),
            rng.uniform(-5.0, 5.0),
            rng.uniform(-3.0, 3.0),
            rng.uniform(0.0, 30.0),
            rng.uniform(-5.0, 2.5),
            rng.uniform(-0.78, 0.78),
        ];
        let d2: [Dual2<6>; 6] = std::array::from_fn(|i| Dual2::variable(s[i], i));
        let f2 = rk4_step(
            &KinematicBicycle::paper(),
            &[d2[0], d2[1], d2[2], d2[3]],
            &[d2[4], d2[5]],
            0.075,
        );
        let f = step_f64(&s);
        let mut col = [0.0; 4];
        for j in 0..6 {
            fd_column(
                &s,
                j,
                4,
                |x, out| out.copy_from_slice(&step_f64(x)),
                &mut col,
            );
            for i in 0..4 {
                assert_eq!(f2[i].re, f[i], "value of output {i}");
                let g1 = step_gradient(&s, i)[j];
                assert!(
                    mixed_error(g1, col[i]) <= TOL,
                    "dF{i}/ds{j}: {g1} vs {}",
                    col[i]
                );
                assert!(mixed_error(f2[i].grad[j], g1) <= 1e-14, "Dual2 gradient");
            }
        }
        for i in 0..4 {
            let mut hcol = [0.0; 6];
            for j in 0..6 {
                fd_column(
                    &s,
                    j,
                    6,
                    |x, out| out.copy_from_slice(&step_gradient(x, i)),
                    &mut hcol,
                );
                for r in 0..6 {
                    let ad = f2[i].hessian(r, j);
                    assert!(
                        mixed_error(ad, hcol[r]) <= TOL,
                        "d2F{i}/ds{r}ds{j}: {ad} vs {}",
                        hcol[r]
                    );
                }
            }
        }
    }
}

#[test]
fn dynamics_rows_and_their_curvature_in_the_transcription() {
    let data = dlc_problem(State::new(30.0, 1.0, 0.1, 10.0), 10, 1.0);
    let mut nlp = transcribe(&data);
    let layout = nlp.layout().clone();
    for seed in 1..=3 {
        let w = random_point(&layout, &data, &mut Rng::new(seed));
        let e = jacobian_error(&mut nlp, &w, Some(0..layout.all_dynamics_rows().end));
        assert!(e <= TOL, "dynamics Jacobian error {e:e}");
        // Multipliers on the dynamics rows only, no objective: the Hessian is the
        // dynamics' curvature.
        let mut rng = Rng::new(seed + 100);
        let mut lambda = vec![0.0; nlp.num_constraints()];
        for r in layout.all_dynamics_rows() {
            lambda[r] = rng.uniform(-2.0, 2.0);
        }
        let (h, asym) = hessian_error(&mut nlp, &w, 0.0, &lambda);
        assert!(h <= TOL, "dynamics Hessian error {h:e}");
        assert!(asym <= TOL, "asymmetry {asym:e}");
    }
}
