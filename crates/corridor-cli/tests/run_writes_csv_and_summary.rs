//! `corridor run` on a shortened scenario writes its CSV and summary and prints the metrics.

mod common;
use common::*;

#[test]
fn run_writes_the_trajectory_and_the_summary() {
    let dir = scratch("run");
    let file = write(
        &dir,
        "stop.toml",
        &shortened_scenario("stop_sign.toml", 1.5),
    );
    let out = dir.join("results");
    let output = corridor(&[
        "run",
        &file,
        "--formulation",
        "paper",
        "--comfort-weight",
        "10",
        // The solver's outcome is asserted: no wall-clock deadline may depend on the load.
        "--deadline",
        "off",
        "--out",
        &out.to_string_lossy(),
    ]);
    let (stdout, stderr) = text(&output);
    assert_eq!(
        output.status.code(),
        Some(0),
        "stdout: {stdout}\nstderr: {stderr}"
    );

    // 1.5 s at dt = 0.075 s: 20 periods, plus the header and the final state.
    let csv = std::fs::read_to_string(out.join("stop-sign_paper_a10.csv")).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines.len(), 22, "{csv}");
    assert!(lines[0].starts_with("t_s,x_m,y_m,psi_rad,v_mps,"));
    assert!(lines[1..21]
        .iter()
        .all(|l| l.contains(",solved,") || l.contains(",acceptable,")));

    let summary: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(out.join("stop-sign_paper_a10.summary.json")).unwrap(),
    )
    .unwrap();
    assert_eq!(summary["scenario"], "stop-sign");
    assert_eq!(summary["formulation"], "paper");
    assert_eq!(summary["comfort_weight"], 10.0);
    assert_eq!(summary["backend"], "sqp", "full SQP is the default backend");
    assert_eq!(summary["stop_overshoot_m"], 0.0);
    assert!(summary["final_speed_mps"].as_f64().unwrap() > 3.0);
    assert_eq!(summary["fallbacks"], 0);
    assert_eq!(summary["deadline_ms"], serde_json::Value::Null);
    assert_eq!(summary["deadline_misses"], 0);
    assert_eq!(
        summary["lookahead_s"], 2.25,
        "the paper's horizon by default"
    );
    assert!(stdout.contains("no planner deadline"), "{stdout}");

    // Exactly the two files and the marker listing them: nothing temporary left beside them.
    let mut names: Vec<String> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(
        names,
        [
            ".corridor-run",
            "stop-sign_paper_a10.csv",
            "stop-sign_paper_a10.summary.json"
        ]
    );
    assert_eq!(
        std::fs::read_to_string(out.join(".corridor-run")).unwrap(),
        "stop-sign_paper_a10.csv\nstop-sign_paper_a10.summary.json\n"
    );

    for metric in [
        "max_lateral_error_m",
        "max_abs_jerk_mps3",
        "stop_overshoot_m",
        "solve_time_ms",
        "status_counts",
    ] {
        assert!(stdout.contains(metric), "{metric} missing from:\n{stdout}");
    }
    assert!(
        stdout.contains("stop-sign") && stdout.contains("20 periods"),
        "{stdout}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn an_unusable_out_directory_is_refused_before_running() {
    let dir = scratch("run-bad-out");
    let file = write(
        &dir,
        "stop.toml",
        &shortened_scenario("stop_sign.toml", 1.5),
    );
    let blocker = write(&dir, "not-a-directory", "x");
    let started = std::time::Instant::now();
    let output = corridor(&["run", &file, "--out", &blocker]);
    let (stdout, stderr) = text(&output);
    assert_eq!(output.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("--out") && stderr.contains("not-a-directory"),
        "{stderr}"
    );
    assert!(stdout.is_empty(), "no metrics: nothing ran\n{stdout}");
    assert_eq!(std::fs::read_to_string(&blocker).unwrap(), "x");
    assert!(started.elapsed().as_secs() < 60);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Without `--deadline` the planner has the control period as its budget, as in a vehicle; a
/// budget no step can meet (1 µs) makes every step a flagged fallback (exit status 3); a bad value is refused
/// before running, naming the flag.
#[test]
fn the_planner_deadline_is_the_control_period_unless_told_otherwise() {
    let dir = scratch("run-deadline");
    let file = write(
        &dir,
        "stop.toml",
        &shortened_scenario("stop_sign.toml", 0.75),
    );
    let summary = |args: &[&str], out: &str, status: i32| -> serde_json::Value {
        let out = dir.join(out);
        let mut all = vec!["run", file.as_str(), "--out"];
        let out_text = out.to_string_lossy().into_owned();
        all.push(&out_text);
        all.extend_from_slice(args);
        let output = corridor(&all);
        let (stdout, stderr) = text(&output);
        assert_eq!(output.status.code(), Some(status), "{stdout}\n{stderr}");
        let json = std::fs::read_to_string(out.join("stop-sign_default_a1.summary.json")).unwrap();
        serde_json::from_str(&json).unwrap()
    };
    let period = summary(&[], "period", 0);
    assert_eq!(period["deadline_ms"], 75.0);
    // Every step fell back: the run completes, writes its output and exits with 3.
    let starved = summary(&["--deadline", "0.001"], "starved", 3);
    assert_eq!(starved["deadline_ms"], 0.001);
    assert_eq!(starved["deadline_misses"], 10, "{starved}");
    assert_eq!(starved["fallbacks"], 10, "{starved}");
    for bad in ["0", "-5", "soon", "inf"] {
        let output = corridor(&["run", &file, "--deadline", bad]);
        let (stdout, stderr) = text(&output);
        assert_eq!(output.status.code(), Some(2), "{bad}: {stderr}");
        assert!(stderr.contains("--deadline"), "{bad}: {stderr}");
        assert!(stdout.is_empty(), "{bad}: {stdout}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn the_lookahead_flag_sets_the_horizon_and_refuses_a_short_one() {
    let dir = scratch("run-lookahead");
    let file = write(
        &dir,
        "dlc.toml",
        &shortened_scenario("double_lane_change.toml", 0.75),
    );
    let out = dir.join("results");
    let output = corridor(&[
        "run",
        &file,
        "--deadline",
        "off",
        "--lookahead",
        "5",
        "--out",
        &out.to_string_lossy(),
    ]);
    let (stdout, stderr) = text(&output);
    assert_eq!(output.status.code(), Some(0), "{stdout}\n{stderr}");
    let summary: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(out.join("double-lane-change_default_a1.summary.json")).unwrap(),
    )
    .unwrap();
    let lookahead = summary["lookahead_s"].as_f64().unwrap();
    assert!((lookahead - 5.0).abs() < 1e-9, "{lookahead}");
    assert_eq!(summary["fallbacks"], 0);

    let output = corridor(&["run", &file, "--lookahead", "1.5"]);
    let (_, stderr) = text(&output);
    assert_eq!(output.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("--lookahead") && stderr.contains("horizon.lookahead_s"),
        "{stderr}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}
