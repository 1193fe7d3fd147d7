//! `examples/c/double_lane_change.c` compiles against the checked-in header, links the
//! library, and drives the double lane change exactly as the same closed loop written in Rust
//! does (same callables, same plant, no deadline).
#![cfg(feature = "ipopt")]

use corridor_api::{CorridorSample, NoConstraints, State};
use corridor_backends::Backend;
use corridor_models::{KinematicBicycle, Plant, VehicleModel};
use corridor_planner::{Deadline, KinematicPlanner, PlannerSettings};
use std::path::{Path, PathBuf};
use std::process::Command;

/// `target/<profile>/deps`: where cargo put the library built with this test
/// (`libcorridor_capi.so`; `cargo test` does not copy it up to `target/<profile>`, where a
/// `cargo build` of another revision may have left an older one).
fn library_dir() -> PathBuf {
    let exe = std::env::current_exe().expect("test executable");
    exe.parent().expect("target/<profile>/deps").to_path_buf()
}

fn compile(source: &Path, out: &Path) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let target = env!("CORRIDOR_CAPI_TARGET");
    let compiler = cc::Build::new()
        .target(target)
        .host(target)
        .opt_level(2)
        .cargo_metadata(false)
        .cargo_warnings(false)
        .warnings(false)
        .get_compiler();
    let status = compiler
        .to_command()
        .args(["-std=c99", "-Wall", "-Werror"])
        .arg(source)
        .arg("-I")
        .arg(root.join("include"))
        .arg("-L")
        .arg(library_dir())
        .args(["-lcorridor_capi", "-lm", "-o"])
        .arg(out)
        .status()
        .expect("the C compiler runs");
    assert!(status.success(), "{source:?} does not compile");
}

/// `name value` pairs of the C program's output line.
fn values(line: &str) -> Vec<(String, f64)> {
    let words: Vec<&str> = line.split_whitespace().collect();
    words
        .chunks(2)
        .map(|p| (p[0].to_string(), p[1].parse().expect("a number")))
        .collect()
}

/// The same closed loop through the Rust API.
fn rust_run() -> Vec<(String, f64)> {
    let car = KinematicBicycle::paper();
    let settings = PlannerSettings::default().with_deadline(Deadline::Off);
    let backend = Backend::default().build().expect("the default backend");
    let mut planner = KinematicPlanner::new(car, settings, backend).expect("planner");
    let plant = Plant::new(car, 10).expect("plant");
    let speed = |_: f64, _: f64, _: usize| 10.0;
    let corridor = |x: f64, _: f64, s: f64| {
        let c = corridor_test_problems::dlc::double_lane_change(x + s);
        CorridorSample::new(x + s, c.y, c.slope.atan(), 2.5, 2.5)
    };
    let mut z = State::new(0.0, 0.0, 0.0, 10.0);
    let (mut worst, mut fallbacks) = (0.0f64, 0);
    for _ in 0..160 {
        let plan = planner
            .step(&z, &speed, &corridor, &NoConstraints)
            .expect("a plan");
        fallbacks += usize::from(plan.diagnostics.status.is_fallback());
        z = car.api_state(&plant.step(&car.model_state(&z), &plan.control, 0.075));
        let centre = corridor_test_problems::dlc::double_lane_change(z.x).y;
        worst = worst.max((z.y - centre).abs());
    }
    [
        ("x", z.x),
        ("y", z.y),
        ("psi", z.psi),
        ("v", z.v),
        ("max_offset", worst),
        ("fallbacks", fallbacks as f64),
    ]
    .map(|(k, v)| (k.to_string(), v))
    .to_vec()
}

#[test]
fn the_c_example_drives_the_double_lane_change_as_the_rust_api_does() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let dir = std::env::temp_dir().join(format!("corridor-capi-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temporary directory");
    let exe = dir.join("double_lane_change");
    compile(&root.join("examples/c/double_lane_change.c"), &exe);
    let output = Command::new(&exe)
        .env("LD_LIBRARY_PATH", library_dir())
        .output()
        .expect("the C program runs");
    let stdout = String::from_utf8_lossy(&output.stdout);
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(
        output.status.success(),
        "stdout: {stdout}\nstderr: {stderr}"
    );
    let c = values(stdout.trim());
    let rust = rust_run();
    assert_eq!(
        c.iter().map(|(k, _)| k).collect::<Vec<_>>(),
        rust.iter().map(|(k, _)| k).collect::<Vec<_>>()
    );
    for ((name, from_c), (_, from_rust)) in c.iter().zip(&rust) {
        assert!(
            (from_c - from_rust).abs() <= 1e-9 * (1.0 + from_rust.abs()),
            "{name}: C {from_c}, Rust {from_rust}"
        );
    }
    let get = |name: &str| rust.iter().find(|(k, _)| k == name).map(|(_, v)| *v);
    assert_eq!(get("fallbacks"), Some(0.0));
    assert!(get("max_offset").is_some_and(|m| m < 0.1), "{rust:?}");
    assert!(get("x").is_some_and(|x| x > 100.0), "{rust:?}");
    std::fs::remove_dir_all(&dir).ok();
}
