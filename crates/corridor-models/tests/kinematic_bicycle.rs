//! The kinematic bicycle and its integrators: known motions, RK4's order, the plant.

use corridor_api::Control;
use corridor_models::{rk4_step, KinematicBicycle, Plant, VehicleModel};

#[test]
fn dynamics_match_the_paper_equations() {
    let car = KinematicBicycle::paper();
    let (psi, v, a, delta): (f64, f64, f64, f64) = (0.3, 7.0, -1.2, 0.2);
    let zdot = car.dynamics(&[1.0, 2.0, psi, v], &[a, delta]);
    let beta = (2.10f64 / (2.67 + 2.10) * delta.tan()).atan();
    let expect = [
        v * (psi + beta).cos(),
        v * (psi + beta).sin(),
        v / 2.10 * beta.sin(),
        a,
    ];
    for i in 0..4 {
        assert!((zdot[i] - expect[i]).abs() < 1e-14, "{i}");
    }
}

#[test]
fn constant_steering_drives_the_exact_circle() {
    // With constant v and delta, the centre of mass moves on a circle of radius
    // R = l_r / sin(beta) at yaw rate v / R.
    let car = KinematicBicycle::paper();
    let (v, delta, t): (f64, f64, f64) = (8.0, 0.1, 2.0);
    let beta = (2.10f64 / 4.77 * delta.tan()).atan();
    let r = 2.10 / beta.sin();
    let omega = v / r;
    let plant = Plant::new(car, 200).unwrap();
    let z = plant.step(&[0.0, 0.0, 0.0, v], &Control::new(0.0, delta), t);
    // Start at the origin with velocity direction beta; the centre of the circle is at
    // distance R to the left of the velocity direction.
    let (cx, cy) = (-r * beta.sin(), r * beta.cos());
    let ang = beta - std::f64::consts::FRAC_PI_2 + omega * t;
    let (ex, ey) = (cx + r * ang.cos(), cy + r * ang.sin());
    assert!(
        (z[0] - ex).abs() < 1e-9 && (z[1] - ey).abs() < 1e-9,
        "{z:?}"
    );
    assert!((z[2] - omega * t).abs() < 1e-12);
    assert!((z[3] - v).abs() < 1e-12);
}

#[test]
fn rk4_is_fourth_order() {
    let car = KinematicBicycle::paper();
    let z0 = [0.0, 0.0, 0.2, 5.0];
    let u = [1.5, 0.3];
    let exact = Plant::new(car, 4000)
        .unwrap()
        .step(&z0, &Control::new(u[0], u[1]), 0.6);
    let err = |steps: usize| {
        let mut z = z0;
        for _ in 0..steps {
            z = rk4_step(&car, &z, &u, 0.6 / steps as f64);
        }
        (0..4).map(|i| (z[i] - exact[i]).abs()).fold(0.0, f64::max)
    };
    let (e1, e2) = (err(4), err(8));
    let order = (e1 / e2).log2();
    assert!(
        (3.7..4.3).contains(&order),
        "observed order {order} ({e1}, {e2})"
    );
}

#[test]
fn the_plant_saturates_controls_and_refuses_zero_substeps() {
    let car = KinematicBicycle::paper();
    assert!(Plant::new(car, 0).is_err());
    let plant = Plant::new(car, 4).unwrap();
    let z0 = [0.0, 0.0, 0.0, 10.0];
    let wild = plant.step(&z0, &Control::new(100.0, 3.0), 0.1);
    let limit = plant.step(&z0, &Control::new(2.5, std::f64::consts::FRAC_PI_4), 0.1);
    assert_eq!(wild, limit);
    assert_eq!(plant.step(&z0, &Control::new(1.0, 0.0), f64::NAN), z0);
}

#[test]
fn the_plant_brakes_to_a_stop_and_does_not_reverse() {
    let car = corridor_models::KinematicBicycle::paper();
    let plant = corridor_models::Plant::new(car, 10).unwrap();
    // 1 m/s, full braking (-5 m/s²) for 0.5 s: stops after 0.2 s and stays stopped.
    let mut z = [0.0, 0.0, 0.0, 1.0];
    for _ in 0..10 {
        z = plant.step(&z, &corridor_api::Control::new(-5.0, 0.0), 0.05);
    }
    assert_eq!(z[3], 0.0, "speed {}", z[3]);
    assert!(
        z[0] > 0.09 && z[0] < 0.11,
        "stopping distance {} (v²/2|a| = 0.1 m)",
        z[0]
    );
    // From rest, accelerating still works.
    let z = plant.step(&z, &corridor_api::Control::new(1.0, 0.0), 0.5);
    assert!((z[3] - 0.5).abs() < 1e-12);
}

/// `rk4_step` (written in place, without `M::vector` closures) is the textbook formula
/// `z + dt/6 (k1 + 2 k2 + 2 k3 + k4)` with `k2 = f(z + dt/2 k1)`, … to the last bit, for both
/// models at states, controls and steps spread over their ranges.
#[test]
fn rk4_step_is_the_textbook_formula_bit_for_bit() {
    fn textbook<M: VehicleModel>(m: &M, z: &M::Vector<f64>, u: &[f64; 2], dt: f64) -> Vec<f64> {
        let z = z.as_ref();
        let f = |x: &[f64]| m.dynamics(&M::vector(|i| x[i]), u).as_ref().to_vec();
        let shift =
            |k: &[f64], h: f64| -> Vec<f64> { (0..z.len()).map(|i| z[i] + k[i] * h).collect() };
        let k1 = f(z);
        let k2 = f(&shift(&k1, 0.5 * dt));
        let k3 = f(&shift(&k2, 0.5 * dt));
        let k4 = f(&shift(&k3, dt));
        (0..z.len())
            .map(|i| z[i] + (k1[i] + (k2[i] + k3[i]) * 2.0 + k4[i]) * (dt / 6.0))
            .collect()
    }
    let kin = KinematicBicycle::paper();
    let dynamic = corridor_models::DynamicBicycle::from_config(
        &corridor_models::VehicleConfig::preset("sedan").expect("preset"),
    )
    .expect("valid");
    let mut checked = 0;
    for i in 0..40 {
        let t = f64::from(i);
        let u = [-4.0 + 0.15 * t, -0.7 + 0.035 * t];
        let dt = 0.01 + 0.005 * t;
        let z = [3.0 * t, -t, 0.3 * t - 6.0, 0.5 + 0.8 * t];
        assert_eq!(
            rk4_step(&kin, &z, &u, dt).to_vec(),
            textbook(&kin, &z, &u, dt)
        );
        let z6 = [z[0], z[1], z[2], z[3], 0.1 * t - 2.0, 0.05 * t - 1.0];
        assert_eq!(
            rk4_step(&dynamic, &z6, &u, dt).to_vec(),
            textbook(&dynamic, &z6, &u, dt)
        );
        checked += 2;
    }
    assert_eq!(checked, 80);
}
