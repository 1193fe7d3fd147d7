//! `--vehicle NAME|FILE` chooses the vehicle without touching the scenario; a bad vehicle is
//! an input error (exit status 2) naming the key, and nothing is written.

mod common;
use common::*;

#[test]
fn run_takes_a_preset_or_a_file() {
    let dir = scratch("vehicle-flag");
    let scenario = write(
        &dir,
        "dlc.toml",
        &shortened_scenario("double_lane_change.toml", 0.6),
    );
    let file = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../examples/vehicles/sedan_snow.toml"
    );
    for (vehicle, label) in [("truck", "heavy truck"), (file, "sedan, snow")] {
        let out = dir.join("runs");
        let output = corridor(&[
            "run",
            &scenario,
            "--vehicle",
            vehicle,
            "--out",
            &out.to_string_lossy(),
        ]);
        let (stdout, stderr) = text(&output);
        assert_eq!(
            output.status.code(),
            Some(0),
            "stdout: {stdout}\nstderr: {stderr}"
        );
        assert!(
            stdout.contains(label) && stdout.contains("dynamic_bicycle"),
            "{stdout}"
        );
        assert!(stdout.contains("max_corridor_violation_m"), "{stdout}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_bad_vehicle_is_refused_naming_it() {
    let dir = scratch("vehicle-bad");
    let scenario = write(
        &dir,
        "dlc.toml",
        &shortened_scenario("double_lane_change.toml", 0.6),
    );
    let bad = write(
        &dir,
        "car.toml",
        &std::fs::read_to_string(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../examples/vehicles/sedan_snow.toml"
        ))
        .unwrap()
        .replace("mass_kg", "mass_kgs"),
    );
    for (vehicle, expect) in [
        ("nonesuch", "paper-car, sedan, sedan-wet, truck"),
        (bad.as_str(), "dynamics.mass_kg"),
    ] {
        let out = dir.join("runs");
        let output = corridor(&[
            "run",
            &scenario,
            "--vehicle",
            vehicle,
            "--out",
            &out.to_string_lossy(),
        ]);
        let (_, stderr) = text(&output);
        assert_eq!(output.status.code(), Some(2), "{stderr}");
        assert!(
            stderr.starts_with("error: --vehicle") && stderr.contains(expect),
            "{stderr}"
        );
        assert!(!out.exists(), "nothing may be written");
    }
    let output = corridor(&[
        "reproduce",
        "--vehicle",
        "nonesuch",
        "--out",
        &dir.join("o").to_string_lossy(),
    ]);
    assert_eq!(output.status.code(), Some(2));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn reproduce_runs_the_set_on_the_vehicle_and_writes_the_comparison() {
    let dir = scratch("vehicle-reproduce");
    let out = dir.join("out");
    let output = corridor(&[
        "reproduce",
        "--vehicle",
        "truck",
        "--max-duration",
        "0.3",
        "--out",
        &out.to_string_lossy(),
    ]);
    let (stdout, stderr) = text(&output);
    assert_eq!(
        output.status.code(),
        Some(0),
        "stdout: {stdout}\nstderr: {stderr}"
    );
    let summary = std::fs::read_to_string(out.join("summary.md")).unwrap();
    assert!(
        summary.contains("heavy truck") && summary.contains("vehicles.md"),
        "{summary}"
    );
    let table = std::fs::read_to_string(out.join("vehicles.md")).unwrap();
    // 3 scenarios x 4 vehicles + 2 speeds x (matched, mismatched).
    assert_eq!(
        table
            .lines()
            .filter(|l| ["| double", "| obstacle", "| tight-bend"]
                .iter()
                .any(|p| l.starts_with(p)))
            .count(),
        16,
        "{table}"
    );
    for f in [
        "fig_vehicles_double-lane-change.png",
        "fig_vehicles_obstacle.svg",
        "fig_vehicles_double-lane-change-15mps.png",
        "fig_vehicles_tight-bend_paths.png",
        "fig_vehicles_obstacle_paths.svg",
    ] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    let marker = std::fs::read_to_string(out.join(".corridor-reproduce")).unwrap();
    assert!(marker.contains("vehicles.md"));
    std::fs::remove_dir_all(&dir).unwrap();
}
