//! A shortened paper plan through `reproduce` writes every expected file: a CSV per run,
//! `summary.json` with one entry per run, `summary.md`, every figure as PNG and SVG, and the
//! marker listing them — and reports its progress.

use corridor_backends::Backend;
use corridor_experiments::figures::FIGURES;
use corridor_experiments::reproduce::{reproduce, ReproducePlan, ReproduceProgress, MARKER_FILE};
use std::collections::BTreeSet;
use std::ops::ControlFlow;

#[test]
fn a_shortened_paper_plan_writes_everything() {
    let base = std::env::temp_dir().join(format!("corridor-reproduce-all-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&base);
    std::fs::create_dir_all(&base).unwrap();
    let out = base.join("out");

    // 0.45 s per run: 6 control periods each.
    let plan = ReproducePlan::paper(Backend::Ipopt).with_max_duration(0.45);
    assert_eq!(plan.runs.len(), 16);
    let mut started = Vec::new();
    let mut last_period = (0, 0);
    let mut writing = 0;
    let output = reproduce(&plan, &out, &mut |p| {
        match p {
            ReproduceProgress::RunStarted { index, runs, label } => {
                assert_eq!(runs, 16);
                started.push((index, label.to_string()));
            }
            ReproduceProgress::Period { done, total } => {
                assert!(done > last_period.0, "progress must advance");
                last_period = (done, total);
            }
            ReproduceProgress::Writing => writing += 1,
        }
        ControlFlow::Continue(())
    })
    .unwrap();
    assert_eq!(started.len(), 16);
    assert_eq!(
        started[0],
        (0, "double-lane-change, paper, a = 0.01".to_string())
    );
    assert_eq!(last_period, (16 * 6, 16 * 6));
    assert_eq!(writing, 1);

    // A CSV per run, with 6 periods plus the header and the final state.
    let mut expected = BTreeSet::new();
    for run in &plan.runs {
        let name = format!("{}.csv", run.stem());
        let csv = std::fs::read_to_string(out.join(&name)).unwrap();
        assert_eq!(csv.lines().count(), 8, "{name}");
        expected.insert(name);
    }
    assert_eq!(expected.len(), 16);

    // summary.json: one entry per run, in plan order, with labels and metrics.
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let entries = json.as_array().unwrap();
    assert_eq!(entries.len(), 16);
    for (entry, run) in entries.iter().zip(&plan.runs) {
        assert_eq!(entry["scenario"], run.scenario.name.as_str());
        assert_eq!(entry["formulation"], run.formulation.name());
        assert_eq!(entry["comfort_weight"], run.comfort_weight);
        assert_eq!(entry["backend"], "ipopt");
        for metric in [
            "max_lateral_error_m",
            "rms_lateral_error_m",
            "max_abs_accel_mps2",
            "max_abs_jerk_mps3",
            "max_steering_rate_deg_s",
            "max_corridor_violation_m",
            "final_speed_mps",
            "iterations_median",
            "status_counts",
        ] {
            assert!(entry.get(metric).is_some(), "{metric} missing in {entry}");
        }
        assert!(entry["solve_time_ms"]["p99"].is_number());
    }
    assert!(entries[10]["stop_overshoot_m"].is_number()); // stop sign
    assert!(entries[12]["min_gap_m"].is_number()); // following
    assert!(entries[14]["min_obstacle_clearance_m"].is_number()); // obstacle
    assert!(entries[0]["min_gap_m"].is_null());

    // summary.md: the explanation and a table row per run.
    let md = std::fs::read_to_string(out.join("summary.md")).unwrap();
    assert!(md.contains("## Reading `paper` vs `default`"));
    for name in ["double-lane-change", "stop-sign", "following", "obstacle"] {
        assert!(
            md.contains(&format!("- **{name}**")),
            "{name} not described"
        );
    }
    let rows = md.lines().filter(|l| l.starts_with("| ")).count();
    assert_eq!(rows, 17);
    assert!(md.contains(&output.table));

    // Every figure, PNG and SVG.
    for (stem, _) in FIGURES {
        let png = std::fs::read(out.join(format!("{stem}.png"))).unwrap();
        assert_eq!(&png[1..4], b"PNG", "{stem}.png");
        let svg = std::fs::read_to_string(out.join(format!("{stem}.svg"))).unwrap();
        assert!(svg.contains("<svg"), "{stem}.svg");
        expected.insert(format!("{stem}.png"));
        expected.insert(format!("{stem}.svg"));
    }
    expected.insert("summary.json".into());
    expected.insert("summary.md".into());

    // Exactly these files, as listed in the marker and the output value.
    let on_disk: BTreeSet<String> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n != MARKER_FILE)
        .collect();
    assert_eq!(on_disk, expected);
    let marker: BTreeSet<String> = std::fs::read_to_string(out.join(MARKER_FILE))
        .unwrap()
        .lines()
        .map(String::from)
        .collect();
    assert_eq!(marker, expected);
    assert_eq!(
        output.files.iter().cloned().collect::<BTreeSet<_>>(),
        expected
    );
    assert_eq!(output.records.len(), 16);

    // Nothing left beside the output directory.
    let siblings: Vec<_> = std::fs::read_dir(&base).unwrap().collect();
    assert_eq!(siblings.len(), 1);
    std::fs::remove_dir_all(&base).unwrap();
}
