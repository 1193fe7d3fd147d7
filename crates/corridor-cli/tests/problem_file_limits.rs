//! `corridor solve` reads problem files within named limits: a horizon over `MAX_HORIZON` is
//! refused at once (N = 30,000 ran for minutes at 500 MB), and JSON nesting follows the API's
//! expression depth (256) instead of serde_json's 128 levels (about 61 expression levels).

mod common;
use common::*;
use corridor_api::{Constraint, CorridorSample, Expr, State, StateVar};
use corridor_mpc::{ProblemData, PAPER_DT};

fn problem(horizon: usize) -> ProblemData {
    let road = |x: f64, _y: f64, s: f64| CorridorSample::new(x + s, 0.0, 0.0, 2.5, 2.5);
    ProblemData::on_road(
        State::new(0.0, 0.4, 0.0, 9.0),
        &road,
        10.0,
        horizon,
        PAPER_DT,
        1.0,
    )
}

/// `x - 1e6 <= 0` under `2 * pairs` negations: `depth = 2 * pairs + 2` expression levels.
fn nested(pairs: usize) -> Expr {
    let mut e = Expr::from(StateVar::X) - 1e6;
    for _ in 0..pairs {
        e = -(-e);
    }
    e
}

fn solve(dir: &std::path::Path, data: &ProblemData) -> (Option<i32>, String, String) {
    let file = write(dir, "p.json", &serde_json::to_string(data).unwrap());
    let output = corridor(&["solve", &file]);
    let (stdout, stderr) = text(&output);
    (output.status.code(), stdout, stderr)
}

#[test]
fn a_horizon_over_the_limit_is_refused_at_once() {
    let dir = scratch("problem-horizon");
    let started = std::time::Instant::now();
    let (code, stdout, stderr) = solve(&dir, &problem(30_000));
    assert_eq!(code, Some(2), "{stdout}\n{stderr}");
    assert!(
        stderr.contains("MAX_HORIZON") && stderr.contains("30000"),
        "{stderr}"
    );
    assert!(started.elapsed().as_secs() < 60);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn json_nesting_follows_the_api_expression_depth() {
    let dir = scratch("problem-nesting");
    // 102 levels: beyond serde_json's default limit, within the API's.
    let mut data = problem(5);
    data.steps[0]
        .constraints
        .push(Constraint::custom(nested(50)));
    let (code, stdout, stderr) = solve(&dir, &data);
    assert_eq!(code, Some(0), "{stdout}\n{stderr}");
    assert!(stdout.contains("status: solved"), "{stdout}");

    // 402 levels: over the API's limit, refused with the limit named.
    let mut data = problem(5);
    data.steps[0]
        .constraints
        .push(Constraint::custom(nested(200)));
    let (code, stdout, stderr) = solve(&dir, &data);
    assert_eq!(code, Some(2), "{stdout}\n{stderr}");
    assert!(stderr.contains("MAX_EXPR_DEPTH = 256"), "{stderr}");
    std::fs::remove_dir_all(&dir).unwrap();
}
