//! Vehicle parameters from TOML: the preset loads, bad files are refused naming the key.

use corridor_models::{ConfigError, KinematicBicycle, Limits, VehicleConfig, PAPER_CAR_TOML};

fn with(replace: &str, by: &str) -> String {
    assert!(
        PAPER_CAR_TOML.contains(replace),
        "test setup: `{replace}` not in preset"
    );
    PAPER_CAR_TOML.replacen(replace, by, 1)
}

#[test]
fn the_paper_preset_loads_and_equals_the_paper_car() {
    let cfg = VehicleConfig::paper_car().unwrap();
    assert_eq!(cfg.geometry.l_r_m, 2.10);
    assert_eq!(cfg.geometry.l_f_m, 2.67);
    assert_eq!(cfg.limits, Limits::PAPER);
    assert_eq!(
        KinematicBicycle::from_config(&cfg).unwrap(),
        KinematicBicycle::paper()
    );
}

#[test]
fn a_file_on_disk_loads_and_a_missing_file_is_an_io_error() {
    let dir = std::env::temp_dir().join(format!("corridor-models-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("car.toml");
    std::fs::write(&path, with("l_f_m = 2.67", "l_f_m = 1.5")).unwrap();
    let cfg = VehicleConfig::from_file(&path).unwrap();
    assert_eq!(cfg.geometry.l_f_m, 1.5);
    std::fs::remove_file(&path).unwrap();
    assert!(matches!(
        VehicleConfig::from_file(&path),
        Err(ConfigError::Io { .. })
    ));
}

#[test]
fn integers_are_accepted_as_numbers() {
    let cfg =
        VehicleConfig::from_toml_str(&with("speed_max_mps = 50.0", "speed_max_mps = 30")).unwrap();
    assert_eq!(cfg.limits.speed_max_mps, 30.0);
}

#[test]
fn a_missing_key_is_named() {
    for (line, key) in [
        (
            "l_r_m = 2.10 # centre of mass to rear axle, m",
            "geometry.l_r_m",
        ),
        (
            "steer_max_rad = 0.7853981633974483 # pi/4",
            "limits.steer_max_rad",
        ),
        ("model = \"kinematic_bicycle\"", "model"),
    ] {
        let err = VehicleConfig::from_toml_str(&with(line, "")).unwrap_err();
        assert_eq!(err, ConfigError::MissingKey { key: key.into() }, "{line}");
        assert!(err.to_string().contains(key));
    }
    let err = VehicleConfig::from_toml_str("model = \"kinematic_bicycle\"\n").unwrap_err();
    assert_eq!(
        err,
        ConfigError::MissingKey {
            key: "geometry".into()
        }
    );
}

#[test]
fn a_wrong_type_is_named() {
    let err =
        VehicleConfig::from_toml_str(&with("accel_min_mps2 = -5.0", "accel_min_mps2 = \"-5\""))
            .unwrap_err();
    assert_eq!(
        err,
        ConfigError::WrongType {
            key: "limits.accel_min_mps2".into(),
            expected: "a number",
            found: "string"
        }
    );
    let err = VehicleConfig::from_toml_str(&with("model = \"kinematic_bicycle\"", "model = 3"))
        .unwrap_err();
    assert!(matches!(err, ConfigError::WrongType { ref key, .. } if key == "model"));
}

#[test]
fn out_of_range_values_are_named() {
    let cases = [
        ("l_f_m = 2.67", "l_f_m = -1.0", "geometry.l_f_m"),
        ("l_r_m = 2.10", "l_r_m = 0", "geometry.l_r_m"),
        ("l_r_m = 2.10", "l_r_m = nan", "geometry.l_r_m"),
        (
            "speed_max_mps = 50.0",
            "speed_max_mps = -1.0",
            "limits.speed_max_mps",
        ),
        (
            "accel_max_mps2 = 2.5",
            "accel_max_mps2 = -6.0",
            "limits.accel_max_mps2",
        ),
        (
            "accel_min_mps2 = -5.0",
            "accel_min_mps2 = 1.0",
            "limits.accel_min_mps2",
        ),
        (
            "accel_min_mps2 = -5.0",
            "accel_min_mps2 = -inf",
            "limits.accel_min_mps2",
        ),
        (
            "steer_max_rad = 0.7853981633974483",
            "steer_max_rad = 1.6",
            "limits.steer_max_rad",
        ),
        (
            "steer_max_rad = 0.7853981633974483",
            "steer_max_rad = 0.0",
            "limits.steer_max_rad",
        ),
    ];
    for (from, to, key) in cases {
        let err = VehicleConfig::from_toml_str(&with(from, to)).unwrap_err();
        match &err {
            ConfigError::OutOfRange { key: k, .. } => assert_eq!(k, key, "{to}"),
            other => panic!("{to}: expected OutOfRange, got {other:?}"),
        }
        assert!(err.to_string().contains(key), "{err}");
    }
}

#[test]
fn unknown_keys_models_and_bad_syntax_are_refused() {
    let err = VehicleConfig::from_toml_str(&with("l_f_m = 2.67", "l_f_m = 2.67\nlf_m = 1.0"))
        .unwrap_err();
    assert_eq!(
        err,
        ConfigError::UnknownKey {
            key: "geometry.lf_m".into()
        }
    );
    let err = VehicleConfig::from_toml_str(&with(
        "model = \"kinematic_bicycle\"",
        "model = \"unicycle\"",
    ))
    .unwrap_err();
    assert!(matches!(err, ConfigError::UnknownModel { ref found, .. } if found == "unicycle"));
    assert!(matches!(
        VehicleConfig::from_toml_str("model = = 1"),
        Err(ConfigError::Parse { .. })
    ));
}

#[test]
fn a_configuration_round_trips_through_toml_and_json() {
    let cfg = VehicleConfig::paper_car().unwrap();
    let text = cfg.to_toml_string().unwrap();
    assert_eq!(VehicleConfig::from_toml_str(&text).unwrap(), cfg);
    let json = serde_json::to_string(&cfg).unwrap();
    assert_eq!(serde_json::from_str::<VehicleConfig>(&json).unwrap(), cfg);
    assert_eq!(KinematicBicycle::paper().config().limits, cfg.limits);
}

#[test]
fn the_constructor_validates_like_the_file() {
    assert!(matches!(
        KinematicBicycle::new(2.0, -1.0, Limits::PAPER),
        Err(ConfigError::OutOfRange { ref key, .. }) if key == "geometry.l_r_m"
    ));
    let mut limits = Limits::PAPER;
    limits.speed_min_mps = 60.0;
    assert!(matches!(
        KinematicBicycle::new(2.0, 2.0, limits),
        Err(ConfigError::OutOfRange { ref key, .. }) if key == "limits.speed_max_mps"
    ));
}

#[test]
fn every_preset_has_a_body_around_its_axles() {
    for name in VehicleConfig::preset_names() {
        let cfg = VehicleConfig::preset(name).expect("preset");
        let body = cfg.body.unwrap_or_else(|| panic!("{name} has no [body]"));
        assert!(body.front_m >= cfg.geometry.l_f_m && body.rear_m >= cfg.geometry.l_r_m);
        assert!((1.5..=2.6).contains(&body.width_m), "{name}: {body:?}");
        let again = VehicleConfig::from_toml_str(&cfg.to_toml_string().unwrap()).unwrap();
        assert_eq!(again.body, cfg.body, "{name} round-trips its body");
    }
    // A file without [body] describes only the reference point.
    let bare = VehicleConfig::from_toml_str(&with("[body]\nwidth_m = 1.85 # mirrors folded, m\nfront_m = 3.57 # centre of mass to the front bumper, m\nrear_m = 3.10 # centre of mass to the rear bumper, m\n", ""))
        .expect("the body is optional");
    assert_eq!(bare.body, None);
}

#[test]
fn a_bad_body_is_named_by_its_key() {
    for (from, to, key) in [
        ("width_m = 1.85", "width_m = -1.0", "body.width_m"),
        ("width_m = 1.85", "width_m = 600.0", "body.width_m"),
        ("front_m = 3.57", "front_m = 2.0", "body.front_m"),
        ("rear_m = 3.10", "rear_m = nan", "body.rear_m"),
        ("rear_m = 3.10", "rear_m = 3.10\nmirror_m = 0.2", "mirror_m"),
        ("width_m = 1.85 # mirrors folded, m\n", "", "body.width_m"),
    ] {
        let err = VehicleConfig::from_toml_str(&with(from, to)).unwrap_err();
        assert!(err.to_string().contains(key), "{from} -> {to}: {err}");
    }
    let err = VehicleConfig::from_toml_str(&with("front_m = 3.57", "front_m = 2.0")).unwrap_err();
    assert!(
        err.to_string().contains("geometry.l_f_m"),
        "names the axle: {err}"
    );
}

#[test]
fn the_covering_circles_cover_the_body_and_tighten_with_their_number() {
    let body = corridor_models::Body {
        width_m: 1.85,
        front_m: 3.57,
        rear_m: 3.10,
    };
    let mut previous = f64::INFINITY;
    for n in 1..=6 {
        let circles = body.covering_circles(n);
        assert_eq!(circles.len(), n);
        let r = circles[0].radius_m;
        assert!(r < previous, "{n} circles: radius {r}");
        previous = r;
        // Every point of the rectangle (a 201 x 41 grid, edges and corners included) lies in
        // some circle, and the circles stay within half a circle of the body.
        for i in 0..=200 {
            let along = -body.rear_m + body.length_m() * i as f64 / 200.0;
            for j in 0..=40 {
                let across = body.width_m * (j as f64 / 40.0 - 0.5);
                let covered = circles.iter().any(|c| {
                    (along - c.offset_m).powi(2) + across.powi(2) <= c.radius_m.powi(2) + 1e-12
                });
                assert!(covered, "{n} circles miss ({along}, {across})");
            }
        }
        assert!((circles[0].offset_m - circles[0].radius_m) >= -body.rear_m - r);
    }
    assert_eq!(body.covering_circles(0).len(), 1, "at least one circle");
}
