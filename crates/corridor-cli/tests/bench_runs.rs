//! `corridor bench --quick` runs the real closed loops and prints warm and cold rows whose
//! numbers parse and make sense; bad options are refused with exit status 2 before running.

mod common;
use common::*;

/// The cells of the Markdown table row whose first cell is `first`, parsed as numbers
/// (after the first cell).
fn row(stdout: &str, first: &str) -> Vec<f64> {
    let line = stdout
        .lines()
        .find(|l| l.starts_with(&format!("| {first} |")))
        .unwrap_or_else(|| panic!("no `{first}` row in:\n{stdout}"));
    line.trim_matches('|')
        .split('|')
        .skip(1)
        .map(|cell| {
            cell.trim()
                .parse::<f64>()
                .unwrap_or_else(|_| panic!("`{cell}` in `{line}` is not a number"))
        })
        .collect()
}

#[test]
fn quick_bench_prints_warm_and_cold_rows_and_the_json_report() {
    let dir = scratch("bench-quick");
    let json_path = dir.join("bench.json");
    let output = corridor(&[
        "bench",
        "--repeats",
        "1",
        "--quick",
        "--out",
        &json_path.to_string_lossy(),
    ]);
    let (stdout, stderr) = text(&output);
    assert_eq!(
        output.status.code(),
        Some(0),
        "stdout: {stdout}\nstderr: {stderr}"
    );

    // steps, fallbacks, solve median/p99/max, step median, steps over dt, iterations
    // median/mean, eval ms per solve, eval share.
    let warm = row(&stdout, "warm");
    let cold = row(&stdout, "cold");
    for r in [&warm, &cold] {
        assert_eq!(r.len(), 11, "{r:?}");
        assert_eq!(r[0], 13.0, "1 s of 0.075 s periods: {r:?}");
        assert_eq!(
            r[1], 0.0,
            "every solve of the double lane change succeeds: {r:?}"
        );
        for (i, v) in r.iter().enumerate().filter(|(i, _)| *i != 1 && *i != 6) {
            assert!(v.is_finite() && *v > 0.0, "column {i} of {r:?}");
        }
        assert!(r[2] <= r[3] && r[3] <= r[4], "median <= p99 <= max: {r:?}");
        assert!(r[2] <= r[5], "the solve is part of the step: {r:?}");
        assert!(r[6] <= r[0], "steps over dt are steps: {r:?}");
        assert!(r[10] > 0.0 && r[10] < 1.0, "eval share in (0, 1): {r:?}");
    }
    // Iteration counts do not depend on the machine: warm starts must save some.
    assert!(cold[8] > warm[8], "warm {warm:?}\ncold {cold:?}");

    for kind in [
        "objective",
        "gradient",
        "constraints",
        "jacobian",
        "hessian",
    ] {
        let r = row(&stdout, kind);
        assert_eq!(r.len(), 6, "{kind}: {r:?}");
        // Calls per solve and µs per call are positive; the % of the solve may round to 0.000
        // for the cheap evaluations (the objective is ~0.04 %), so it is only checked to be a
        // percentage.
        for i in [0, 1, 3, 4] {
            assert!(r[i] > 0.0, "{kind}: column {i} of {r:?}");
        }
        for i in [2, 5] {
            assert!((0.0..=100.0).contains(&r[i]), "{kind}: column {i} of {r:?}");
        }
    }
    for n in ["10", "30"] {
        let r = row(&stdout, n);
        assert_eq!(r.len(), 9, "N = {n}: {r:?}");
        assert!(r[3] > 0.0 && r[7] > 0.0 && r[7] < 1.0, "N = {n}: {r:?}");
    }
    assert!(
        !stdout.contains("| 100 |"),
        "--quick runs N = 10 and 30 only"
    );
    assert!(
        row(&stdout, "30")[8] > row(&stdout, "10")[8],
        "an evaluation set grows with N"
    );

    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json_path).unwrap()).unwrap();
    assert_eq!(report["backend"], "ipopt");
    assert_eq!(report["repeats"], 1);
    assert_eq!(report["warm_cold"]["warm"]["steps"], 13);
    assert_eq!(report["warm_cold"]["cold"]["mode"], "cold");
    assert_eq!(report["horizons"].as_array().unwrap().len(), 2);
    let share = report["warm_cold"]["warm"]["eval_share"].as_f64().unwrap();
    assert!(
        (share - warm[10]).abs() < 6e-4,
        "JSON {share} vs table {}",
        warm[10]
    );
    // The scenarios whose desired speed is out of reach: steps, fallbacks, step ms
    // median/p99/max, steps over dt, iterations median; the planner brakes behind the lead
    // without a fallback.
    let scenarios = [
        "lead-brakes-to-crawl",
        "lead-stop-and-go",
        "slow-lead",
        "slow-lead-curve",
        "lead-brakes-curve",
    ];
    for name in scenarios {
        let r = row(&stdout, name);
        assert_eq!(r.len(), 7, "{name}: {r:?}");
        assert_eq!((r[0], r[1]), (13.0, 0.0), "{name}: {r:?}");
        assert!(r[2] > 0.0 && r[2] <= r[3] && r[3] <= r[4], "{name}: {r:?}");
        assert!(r[5] <= r[0], "{name}: {r:?}");
    }
    assert_eq!(
        report["out_of_reach"].as_array().unwrap().len(),
        scenarios.len()
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn bad_options_are_refused_before_running() {
    for (args, needle) in [
        (&["bench", "--repeats", "0"][..], "repeats"),
        (&["bench", "--backend", "nonesuch"][..], "nonesuch"),
        (
            &["bench", "--quick", "--out", "/nonexistent/dir/bench.json"][..],
            "/nonexistent/dir",
        ),
    ] {
        let output = corridor(args);
        let (stdout, stderr) = text(&output);
        assert_eq!(output.status.code(), Some(2), "{args:?}: {stderr}");
        assert!(stderr.contains(needle), "{args:?}: {stderr}");
        assert!(
            stdout.is_empty(),
            "{args:?}: nothing measured, nothing printed"
        );
    }
}
