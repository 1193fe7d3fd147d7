//! `corridor compare` (every run cut to 1 s) writes compare.json, compare.md and the overlay
//! plots, prints the table, and refuses to replace a directory that is not its own.

mod common;
use common::*;

#[test]
fn compare_writes_the_report_and_the_plots() {
    let dir = scratch("compare");
    let out = dir.join("cmp");
    let output = corridor(&[
        "compare",
        "--out",
        &out.to_string_lossy(),
        "--max-duration",
        "1",
    ]);
    let (stdout, stderr) = text(&output);
    assert_eq!(
        output.status.code(),
        Some(0),
        "stdout: {stdout}\nstderr: {stderr}"
    );
    // The table: header, separator, 4 scenarios x 3 backends.
    let rows: Vec<&str> = stdout.lines().filter(|l| l.starts_with("| ")).collect();
    assert_eq!(rows.len(), 1 + 12, "{stdout}");
    for name in ["double-lane-change", "stop-sign", "following", "obstacle"] {
        for backend in ["ipopt", "sqp", "sqp-rti"] {
            assert!(
                rows.iter()
                    .any(|r| r.starts_with(&format!("| {name} | {backend} |"))),
                "{name} {backend}: {stdout}"
            );
        }
    }
    for name in ["double-lane-change", "stop-sign", "following", "obstacle"] {
        for kind in ["path", "speed"] {
            for ext in ["png", "svg"] {
                let f = out.join(format!("{name}_{kind}.{ext}"));
                assert!(f.is_file(), "{} missing", f.display());
            }
        }
    }
    let md = std::fs::read_to_string(out.join("compare.md")).unwrap();
    assert!(md.contains("objective rel. diff."), "{md}");
    assert!(md.contains("verified 2nd-order points"), "{md}");
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("compare.json")).unwrap()).unwrap();
    let scenarios = json["scenarios"].as_array().unwrap();
    assert_eq!(scenarios.len(), 4);
    for sc in scenarios {
        let runs = sc["runs"].as_array().unwrap();
        assert_eq!(runs.len(), 3);
        for r in runs {
            assert!(r["metrics"]["solve_time_ms"]["p99"].as_f64().unwrap() > 0.0);
            let it = &r["iterations"];
            let (median, max) = (it["median"].as_f64().unwrap(), it["max"].as_f64().unwrap());
            assert!(median >= 0.0 && median <= max, "{it}");
            // On the straight first second of the other scenarios the rolled-out warm start
            // is already optimal (full SQP: 0 iterations); the lane change needs work.
            if sc["scenario"] == "double-lane-change" {
                assert!(median >= 1.0, "{it}");
            }
        }
        // 1 s = 13 periods: every step is sampled, each solved by the three backends.
        let samples = sc["samples"].as_array().unwrap();
        assert_eq!(samples.len(), 13, "{}", sc["scenario"]);
        for s in samples {
            assert_eq!(s["solves"].as_array().unwrap().len(), 3);
        }
        // Full SQP agrees with Ipopt on the sampled steps.
        let sqp = &runs[1]["objective_difference"];
        assert_eq!(sqp["compared"].as_u64(), Some(13), "{sc}");
        assert!(sqp["max"].as_f64().unwrap() <= 1e-6, "{sc}");
        // Every successful Ipopt and full-SQP solve of a sampled step was tested for
        // second-order optimality, and full SQP reports `solved` only at verified points.
        for r in &runs[..2] {
            let so = &r["second_order"];
            assert_eq!(so["tested"].as_u64(), Some(13), "{sc}");
        }
        for s in samples {
            let solve = &s["solves"][1];
            if solve["status"] == "solved" {
                assert_eq!(solve["second_order"], true, "{s}");
            }
        }
    }
    // No staging directory left next to the output.
    let leftovers: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n != "cmp")
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");

    // A second run replaces its own output.
    let again = corridor(&[
        "compare",
        "--out",
        &out.to_string_lossy(),
        "--max-duration",
        "0.3",
    ]);
    assert_eq!(again.status.code(), Some(0), "{:?}", text(&again));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn compare_refuses_a_foreign_directory() {
    let dir = scratch("compare-foreign");
    let notes = write(&dir, "notes.txt", "keep me");
    let output = corridor(&[
        "compare",
        "--out",
        &dir.to_string_lossy(),
        "--max-duration",
        "0.3",
    ]);
    let (_, stderr) = text(&output);
    assert_eq!(output.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("refusing"), "{stderr}");
    assert_eq!(std::fs::read_to_string(notes).unwrap(), "keep me");
    std::fs::remove_dir_all(&dir).unwrap();
}
