//! `corridor solve` on a stored MPC problem prints the status, the cost terms and the KKT
//! residuals; bad problem files are refused with exit status 2.

mod common;
use common::*;
use corridor_api::{CorridorSample, State};
use corridor_mpc::{ProblemData, PAPER_DT, PAPER_HORIZON};

fn problem() -> ProblemData {
    // A straight 5 m road along x, starting 0.4 m off the centre line and below the
    // desired speed: the solver has work to do.
    let road = |x: f64, _y: f64, s: f64| CorridorSample::new(x + s, 0.0, 0.0, 2.5, 2.5);
    ProblemData::on_road(
        State::new(0.0, 0.4, 0.0, 9.0),
        &road,
        10.0,
        PAPER_HORIZON,
        PAPER_DT,
        1.0,
    )
}

#[test]
fn a_stored_problem_is_solved_and_checked() {
    let dir = scratch("solve");
    let file = write(
        &dir,
        "problem.json",
        &serde_json::to_string_pretty(&problem()).unwrap(),
    );
    let output = corridor(&["solve", &file]);
    let (stdout, stderr) = text(&output);
    assert_eq!(
        output.status.code(),
        Some(0),
        "stdout: {stdout}\nstderr: {stderr}"
    );
    assert!(stdout.contains("status: solved"), "{stdout}");
    assert!(stdout.contains("backend: ipopt"), "{stdout}");
    assert!(stdout.contains("N = 30"), "{stdout}");
    for term in ["J_accuracy", "J_speed", "J_jerk", "J_steering", "J_accel"] {
        assert!(stdout.contains(term), "{term} missing:\n{stdout}");
    }
    let value = |name: &str| -> f64 {
        let line = stdout
            .lines()
            .find(|l| l.trim_start().starts_with(name))
            .unwrap_or_else(|| panic!("no `{name}` line in:\n{stdout}"));
        line.trim_start()[name.len()..]
            .split_whitespace()
            .next()
            .and_then(|v| v.trim_start_matches(':').trim().parse().ok())
            .or_else(|| line.split_whitespace().last().and_then(|v| v.parse().ok()))
            .unwrap_or_else(|| panic!("no number in `{line}`"))
    };
    // The start is off-centre and slow: the accuracy and speed terms are positive, and a
    // converged point has small KKT residuals.
    assert!(value("J_accuracy") > 0.0);
    assert!(value("iterations:") >= 1.0);
    assert!(value("stationarity") < 1e-4, "{stdout}");
    assert!(value("primal infeasibility") < 1e-6, "{stdout}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn malformed_json_is_refused_with_its_line() {
    let dir = scratch("solve-bad-json");
    let file = write(
        &dir,
        "problem.json",
        "{\n  \"dt\": 0.075,\n  \"steps\": [1, 2\n",
    );
    let output = corridor(&["solve", &file]);
    let (_, stderr) = text(&output);
    assert_eq!(output.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("line"), "{stderr}");
    assert!(stderr.contains("problem.json"), "{stderr}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn invalid_problem_data_is_refused() {
    let dir = scratch("solve-bad-data");
    let mut data = problem();
    data.grid = corridor_mpc::TimeGrid::Uniform { dt: -1.0 };
    let file = write(&dir, "problem.json", &serde_json::to_string(&data).unwrap());
    let output = corridor(&["solve", &file]);
    let (_, stderr) = text(&output);
    assert_eq!(output.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("dt"), "{stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
    std::fs::remove_dir_all(&dir).unwrap();
}
