//! The dynamic bicycle: the linear model's steady state at speed, the kinematic limit at low
//! speed, the smooth blend, stability of the planner's RK4 step, and the presets.

use corridor_api::{Control, State};
use corridor_models::{
    rk4_step, ConfigError, DynamicBicycle, KinematicBicycle, ModelKind, Plant, VehicleConfig,
    VehicleModel, FRICTION_UTILISATION, GRAVITY_MPS2, SEDAN_TOML,
};

fn sedan() -> DynamicBicycle {
    DynamicBicycle::from_config(&VehicleConfig::preset("sedan").unwrap()).unwrap()
}

fn truck() -> DynamicBicycle {
    DynamicBicycle::from_config(&VehicleConfig::preset("truck").unwrap()).unwrap()
}

#[test]
fn at_speed_the_yaw_rate_settles_to_the_linear_bicycle_steady_state() {
    // Linear single-track theory: r_ss = v delta / (L + K v²), K the understeer gradient.
    for car in [sedan(), truck()] {
        let (v, delta) = (15.0, 0.01);
        let plant = Plant::new(car, 50).unwrap();
        let mut z = car.model_state(&State::new(0.0, 0.0, 0.0, v));
        for _ in 0..100 {
            z = plant.step(&z, &Control::new(0.0, delta), 0.1);
        }
        let l = car.l_f() + car.l_r();
        let expect = z[3] * delta / (l + car.understeer_gradient() * z[3] * z[3]);
        let kinematic = z[3] * delta / l;
        assert!(
            (z[5] - expect).abs() < 0.01 * expect,
            "r = {} vs linear theory {expect}",
            z[5]
        );
        // Understeer makes it clearly different from the kinematic bicycle's yaw rate.
        assert!((z[5] - kinematic).abs() > 0.1 * kinematic);
    }
}

#[test]
fn at_low_speed_it_drives_like_the_kinematic_bicycle() {
    let car = sedan();
    let kin = car.kinematic_equivalent();
    let (v, delta): (f64, f64) = (2.0, 0.3);
    let dyn_plant = Plant::new(car, 20).unwrap();
    let kin_plant = Plant::new(kin, 20).unwrap();
    let beta = (car.l_r() / (car.l_f() + car.l_r()) * delta.tan()).atan();
    // Start in the kinematic steady turn (otherwise the 0.1 s relaxation lag of the yaw rate
    // rotates the whole circle by r tau ≈ 0.02 rad).
    let l = car.l_f() + car.l_r();
    let mut zd = [0.0, 0.0, 0.0, v, v * beta.tan(), v * delta.tan() / l];
    // The API speed of the dynamic bicycle is v_x; the kinematic bicycle's is the speed
    // v_x / cos(beta).
    let mut zk = [0.0, 0.0, 0.0, v / beta.cos()];
    for _ in 0..50 {
        zd = dyn_plant.step(&zd, &Control::new(0.0, delta), 0.1);
        zk = kin_plant.step(&zk, &Control::new(0.0, delta), 0.1);
    }
    // 5 s on a circle of radius ≈ 8.8 m (≈ 10 m travelled); the dynamic part's weight at
    // 2 m/s is 3e-4.
    let d = ((zd[0] - zk[0]).powi(2) + (zd[1] - zk[1]).powi(2)).sqrt();
    assert!(d < 0.01, "position differs by {d} m");
    assert!((zd[2] - zk[2]).abs() < 1e-3, "yaw {} vs {}", zd[2], zk[2]);
    assert!((zd[5] - v * delta.tan() / (car.l_f() + car.l_r())).abs() < 1e-3);
    assert!((zd[4] - zd[3] * beta.tan()).abs() < 1e-3);
}

#[test]
fn the_blend_weight_is_smooth_and_switches_between_4_and_8_mps() {
    let w = DynamicBicycle::dynamic_weight;
    assert!(w(0.0) < 1e-5 && w(4.0) < 0.02 && w(8.0) > 0.98 && w(10.0) > 0.999);
    assert!((w(6.0) - 0.5).abs() < 1e-12);
    // Monotone, and its numerical second derivative is bounded (no kink).
    let h = 1e-3;
    let mut prev = w(0.0);
    for i in 1..20_000 {
        let v = i as f64 * 1e-3;
        assert!(w(v) >= prev);
        prev = w(v);
        let d2 = (w(v + h) - 2.0 * w(v) + w(v - h)) / (h * h);
        assert!(d2.abs() < 0.4, "w'' = {d2} at {v}");
    }
}

#[test]
fn the_planners_rk4_step_is_stable_at_every_speed() {
    // Spectral radius of the one-step RK4 map (dt = 0.075 s) on the lateral states
    // (v_y, r), from a central-difference Jacobian, for speeds 0..30 m/s.
    for car in [sedan(), truck()] {
        let mut v = 0.0;
        while v <= 30.0 {
            let z0 = [0.0, 0.0, 0.0, v, 0.0, 0.0];
            let f = |z: [f64; 6]| rk4_step(&car, &z, &[0.0, 0.0], 0.075);
            let h = 1e-6;
            let mut j = [[0.0; 2]; 2];
            for (c, idx) in [4usize, 5].into_iter().enumerate() {
                let (mut zp, mut zm) = (z0, z0);
                zp[idx] += h;
                zm[idx] -= h;
                let (fp, fm) = (f(zp), f(zm));
                for (r, o) in [4usize, 5].into_iter().enumerate() {
                    j[r][c] = (fp[o] - fm[o]) / (2.0 * h);
                }
            }
            let tr = j[0][0] + j[1][1];
            let det = j[0][0] * j[1][1] - j[0][1] * j[1][0];
            let disc = tr * tr / 4.0 - det;
            let rho = if disc >= 0.0 {
                (tr / 2.0).abs() + disc.sqrt()
            } else {
                det.sqrt()
            };
            assert!(rho < 0.9, "{car:?}: spectral radius {rho} at {v} m/s");
            v += 0.25;
        }
    }
}

#[test]
fn dynamics_are_finite_at_standstill_and_map_to_the_api_state() {
    let car = sedan();
    let zdot = car.dynamics(&[1.0, 2.0, 0.3, 0.0, 0.0, 0.0], &[1.0, 0.5]);
    assert!(zdot.iter().all(|v| v.is_finite()), "{zdot:?}");
    // At standstill the dynamic part's weight is 6e-6: what is left of it is < 2e-4 m/s².
    assert!((zdot[3] - 1.0).abs() < 2e-4, "{}", zdot[3]);
    let s = State::new(1.0, 2.0, 0.3, 7.0);
    let z = car.model_state(&s);
    assert_eq!(z, [1.0, 2.0, 0.3, 7.0, 0.0, 0.0]);
    assert_eq!(car.api_state(&z), s);
    // Straight driving is an equilibrium of the lateral states.
    let zdot = car.dynamics(&z, &[0.0, 0.0]);
    assert_eq!((zdot[4], zdot[5]), (0.0, 0.0));
    assert!((car.lateral_accel(&z, &[0.0, 0.0])).abs() < 1e-15);
}

#[test]
fn presets_load_and_road_conditions_lower_the_limits() {
    for name in VehicleConfig::preset_names() {
        let cfg = VehicleConfig::preset(name).unwrap();
        let text = cfg.to_toml_string().unwrap();
        assert_eq!(VehicleConfig::from_toml_str(&text).unwrap(), cfg, "{name}");
    }
    assert!(VehicleConfig::preset("nonesuch").is_none());
    let paper = VehicleConfig::preset("paper-car").unwrap();
    assert_eq!(paper.model, ModelKind::KinematicBicycle);
    assert_eq!(paper.lateral_accel_limit_mps2(), None);
    assert_eq!(
        KinematicBicycle::from_config(&paper).unwrap(),
        KinematicBicycle::paper()
    );

    let dry = VehicleConfig::preset("sedan").unwrap();
    let wet = VehicleConfig::preset("sedan-wet").unwrap();
    assert_eq!(dry.dynamics, wet.dynamics);
    assert_eq!(dry.lateral_accel_limit_mps2(), Some(4.0));
    let wet_lat = FRICTION_UTILISATION * 0.5 * GRAVITY_MPS2;
    assert!((wet.lateral_accel_limit_mps2().unwrap() - wet_lat).abs() < 1e-12);
    assert_eq!(dry.effective_limits().accel_min_mps2, -6.0);
    assert!((wet.effective_limits().accel_min_mps2 + 0.5 * GRAVITY_MPS2).abs() < 1e-12);
    let wet_car = DynamicBicycle::from_config(&wet).unwrap();
    assert_eq!(wet_car.limits(), &wet.effective_limits());
    assert_eq!(
        wet_car.limits().lateral_accel_max_mps2,
        wet.lateral_accel_limit_mps2()
    );
    assert_eq!(dry.limits.steer_rate_limit(), Some(0.5));
    assert_eq!(paper.limits.steer_rate_limit(), None);
    let truck = VehicleConfig::preset("truck").unwrap();
    assert_eq!(truck.lateral_accel_limit_mps2(), Some(2.0));
    assert!(truck.limits.steer_rate_limit() < dry.limits.steer_rate_limit());
    assert!(truck.limits.accel_max_mps2 < dry.limits.accel_max_mps2);
}

#[test]
fn dynamic_files_are_validated_naming_the_key() {
    let with = |from: &str, to: &str| {
        assert!(SEDAN_TOML.contains(from), "test setup: {from}");
        VehicleConfig::from_toml_str(&SEDAN_TOML.replacen(from, to, 1))
    };
    assert_eq!(
        with("mass_kg = 1573.0", "").unwrap_err(),
        ConfigError::MissingKey {
            key: "dynamics.mass_kg".into()
        }
    );
    assert!(matches!(
        with("mass_kg = 1573.0", "mass_kg = -1.0"),
        Err(ConfigError::OutOfRange { ref key, .. }) if key == "dynamics.mass_kg"
    ));
    assert!(matches!(
        with("yaw_inertia_kgm2 = 2873.0", "yaw_inertia_kg_m2 = 2873.0"),
        Err(ConfigError::MissingKey { ref key }) if key == "dynamics.yaw_inertia_kgm2"
    ));
    assert!(matches!(
        with("mass_kg = 1573.0", "mass_kg = 1573.0\nmas_kg = 1.0"),
        Err(ConfigError::UnknownKey { ref key }) if key == "dynamics.mas_kg"
    ));
    assert!(matches!(
        with("friction_coefficient = 0.9", "friction_coefficient = 0.0"),
        Err(ConfigError::OutOfRange { ref key, .. }) if key == "road.friction_coefficient"
    ));
    assert!(matches!(
        with("lateral_accel_max_mps2 = 4.0", "lateral_accel_max_mps2 = -4.0"),
        Err(ConfigError::OutOfRange { ref key, .. }) if key == "limits.lateral_accel_max_mps2"
    ));
    assert!(matches!(
        with("steer_rate_max_radps = 0.5", "steer_rate_max_radps = 0.0"),
        Err(ConfigError::OutOfRange { ref key, .. }) if key == "limits.steer_rate_max_radps"
    ));
    assert!(matches!(
        with("steer_rate_max_radps = 0.5", "steer_rate_max_radps = nan"),
        Err(ConfigError::OutOfRange { ref key, .. }) if key == "limits.steer_rate_max_radps"
    ));
    assert!(matches!(
        with("steer_rate_max_radps = 0.5", "steer_rate_max_radps = \"fast\""),
        Err(ConfigError::WrongType { ref key, .. }) if key == "limits.steer_rate_max_radps"
    ));
    assert!(matches!(
        with("steer_rate_max_radps = 0.5", "steer_rate_max_rad_s = 0.5"),
        Err(ConfigError::UnknownKey { ref key }) if key == "limits.steer_rate_max_rad_s"
    ));
    // The old [handling] section is refused, naming where its key lives now.
    assert!(matches!(
        with("[road]", "[handling]\nlateral_accel_max_mps2 = 4.0\n\n[road]"),
        Err(ConfigError::UnknownKey { ref key }) if key.contains("limits.lateral_accel_max_mps2")
    ));
    // `inf` (or no key) means no limit.
    let free = with("steer_rate_max_radps = 0.5", "steer_rate_max_radps = inf").unwrap();
    assert_eq!(free.limits.steer_rate_limit(), None);
    let free = with("lateral_accel_max_mps2 = 4.0", "").unwrap();
    let mu_g = FRICTION_UTILISATION * 0.9 * GRAVITY_MPS2;
    assert!((free.lateral_accel_limit_mps2().unwrap() - mu_g).abs() < 1e-12);
    assert!(matches!(
        with("condition = \"dry\"", "condition = 1"),
        Err(ConfigError::WrongType { ref key, .. }) if key == "road.condition"
    ));
    assert!(matches!(
        with("speed_min_mps = 0.0", "speed_min_mps = -1.0"),
        Err(ConfigError::OutOfRange { ref key, .. }) if key == "limits.speed_min_mps"
    ));
    // A dynamic bicycle needs [dynamics]; a kinematic one refuses it.
    let start = SEDAN_TOML.find("[dynamics]").unwrap();
    let end = SEDAN_TOML.find("[limits]").unwrap();
    let no_dynamics = format!("{}{}", &SEDAN_TOML[..start], &SEDAN_TOML[end..]);
    assert_eq!(
        VehicleConfig::from_toml_str(&no_dynamics).unwrap_err(),
        ConfigError::MissingKey {
            key: "dynamics".into()
        }
    );
    let kinematic = SEDAN_TOML.replace("\"dynamic_bicycle\"", "\"kinematic_bicycle\"");
    assert!(matches!(
        VehicleConfig::from_toml_str(&kinematic),
        Err(ConfigError::UnknownKey { ref key }) if key.starts_with("dynamics")
    ));
    assert!(matches!(
        DynamicBicycle::from_config(&VehicleConfig::paper_car().unwrap()),
        Err(ConfigError::WrongModel { .. })
    ));
}

#[test]
fn lateral_acceleration_is_the_models_own() {
    // Kinematic bicycle: v² / l_r sin(beta) = v times the yaw rate of its dynamics.
    let paper = KinematicBicycle::paper();
    let (z, u) = ([3.0, -1.0, 0.4, 12.0], [0.5, 0.1]);
    let beta = (2.10 / 4.77 * 0.1f64.tan()).atan();
    let expected = 144.0 / 2.10 * beta.sin();
    assert!((paper.lateral_accel(&z, &u) - expected).abs() < 1e-12);
    assert!((paper.lateral_accel(&z, &u) - 12.0 * paper.dynamics(&z, &u)[2]).abs() < 1e-12);
    // Dynamic bicycle: vydot + v_x r; in a steady turn of the linear model it is v_x r.
    let car = sedan();
    let z = [0.0, 0.0, 0.0, 15.0, 0.2, 0.1];
    let u = [0.0, 0.05];
    let zdot = car.dynamics(&z, &u);
    assert!((car.lateral_accel(&z, &u) - (zdot[4] + 15.0 * 0.1)).abs() < 1e-12);
    // Drive the turn until it is steady, with the drive force that holds v_x.
    let mut z = [0.0, 0.0, 0.0, 15.0, 0.0, 0.0];
    let mut u = [0.0, 0.02];
    for _ in 0..4000 {
        u[0] = -car.dynamics(&z, &[0.0, 0.02])[3];
        z = rk4_step(&car, &z, &u, 0.005);
    }
    assert!((z[3] - 15.0).abs() < 1e-3, "{}", z[3]);
    let a = car.lateral_accel(&z, &u);
    let z_dot = car.dynamics(&z, &u);
    assert!(z_dot[4].abs() < 1e-9, "not steady: vydot = {}", z_dot[4]);
    assert!(
        (a - z[3] * z[5]).abs() < 1e-9 && a > 1.0,
        "{a} vs {}",
        z[3] * z[5]
    );
}
