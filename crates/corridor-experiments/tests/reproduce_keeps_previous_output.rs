//! `reproduce` replaces its output directory only when everything is written: a cancelled or
//! failed run leaves the previous output as it was and no temporary directory behind, and a
//! directory that is not a `reproduce` output is never replaced.

use corridor_backends::Backend;
use corridor_experiments::reproduce::{reproduce, ReproducePlan, ReproduceProgress};
use corridor_experiments::ReproduceError;
use corridor_planner::Formulation;
use corridor_sim::Scenario;
use std::collections::BTreeMap;
use std::ops::ControlFlow;
use std::path::Path;

fn small_plan(formulation: Formulation) -> ReproducePlan {
    let mut plan = ReproducePlan::paper(Backend::Ipopt).with_max_duration(0.3);
    plan.runs.retain(|r| {
        r.formulation == formulation && (r.comfort_weight == 1.0 || r.scenario.name == "obstacle")
    });
    plan
}

fn contents(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| {
            let e = e.unwrap();
            (
                e.file_name().to_string_lossy().into_owned(),
                std::fs::read(e.path()).unwrap(),
            )
        })
        .collect()
}

fn entries(dir: &Path) -> usize {
    std::fs::read_dir(dir).unwrap().count()
}

fn go(_: ReproduceProgress<'_>) -> ControlFlow<()> {
    ControlFlow::Continue(())
}

#[test]
fn failures_leave_the_previous_output_intact() {
    let base = std::env::temp_dir().join(format!("corridor-reproduce-keep-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&base);
    std::fs::create_dir_all(&base).unwrap();
    let out = base.join("out");

    let first = small_plan(Formulation::Paper);
    assert_eq!(first.runs.len(), 4);
    reproduce(&first, &out, &mut go).unwrap();
    let before = contents(&out);
    assert!(before.contains_key("double-lane-change_paper_a1.csv"));

    // Cancelled during the second run: nothing changes, nothing is left over.
    let mut started = 0;
    let err = reproduce(&small_plan(Formulation::default()), &out, &mut |p| {
        if let ReproduceProgress::RunStarted { .. } = p {
            started += 1;
        }
        if started == 2 {
            ControlFlow::Break(())
        } else {
            ControlFlow::Continue(())
        }
    })
    .unwrap_err();
    assert!(matches!(err, ReproduceError::Cancelled), "{err}");
    assert_eq!(contents(&out), before);
    assert_eq!(entries(&base), 1);

    // Cancelled while writing: the files were not staged yet; same result.
    let err = reproduce(&small_plan(Formulation::default()), &out, &mut |p| {
        if p == ReproduceProgress::Writing {
            ControlFlow::Break(())
        } else {
            ControlFlow::Continue(())
        }
    })
    .unwrap_err();
    assert!(matches!(err, ReproduceError::Cancelled));
    assert_eq!(contents(&out), before);
    assert_eq!(entries(&base), 1);

    // An invalid run in the plan: refused before anything runs.
    let mut bad = small_plan(Formulation::default());
    bad.runs[1].scenario.duration_s = -1.0;
    let err = reproduce(&bad, &out, &mut go).unwrap_err();
    assert!(err.is_input_error(), "{err}");
    assert!(err.to_string().contains("duration_s"), "{err}");
    assert_eq!(contents(&out), before);

    // A successful run replaces the whole directory: the old runs' files are gone.
    let second = small_plan(Formulation::default());
    reproduce(&second, &out, &mut go).unwrap();
    let after = contents(&out);
    assert!(after.contains_key("double-lane-change_default_a1.csv"));
    assert!(!after.contains_key("double-lane-change_paper_a1.csv"));
    assert_eq!(entries(&base), 1);
    std::fs::remove_dir_all(&base).unwrap();
}

#[test]
fn a_foreign_directory_is_never_replaced() {
    let base =
        std::env::temp_dir().join(format!("corridor-reproduce-foreign-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&base);
    std::fs::create_dir_all(&base).unwrap();
    std::fs::write(base.join("thesis.tex"), "precious").unwrap();

    let mut plan = small_plan(Formulation::Paper);
    plan.runs.truncate(1);
    let mut ran = false;
    let err = reproduce(&plan, &base, &mut |_| {
        ran = true;
        ControlFlow::Continue(())
    })
    .unwrap_err();
    assert!(
        matches!(err, ReproduceError::OutputDirectory { .. }),
        "{err}"
    );
    assert!(!ran, "refused before running anything");
    assert_eq!(
        std::fs::read_to_string(base.join("thesis.tex")).unwrap(),
        "precious"
    );
    assert_eq!(entries(&base), 1);

    // An empty directory is fine, and so is one that does not exist yet (parents included).
    let empty = base.join("empty");
    std::fs::create_dir(&empty).unwrap();
    reproduce(&plan, &empty, &mut go).unwrap();
    reproduce(&plan, &base.join("a/b/c"), &mut go).unwrap();
    assert!(base.join("a/b/c/summary.md").is_file());
    std::fs::remove_dir_all(&base).unwrap();
}

#[test]
fn a_user_scenario_gets_its_csv_and_summary_without_paper_figures() {
    let base =
        std::env::temp_dir().join(format!("corridor-reproduce-custom-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&base);
    let text = r#"
name = "curve"
duration_s = 0.3
[initial_state]
s_m = 0.0
speed_mps = 8.0
[road]
kind = "curve"
straight_m = 20.0
radius_m = 40.0
angle_deg = 90.0
left_m = 2.0
right_m = 2.0
[desired_speed]
kind = "constant"
speed_mps = 8.0
"#;
    let plan = ReproducePlan {
        runs: vec![corridor_experiments::RunSpec {
            scenario: Scenario::from_toml_str(text).unwrap(),
            formulation: Formulation::default(),
            comfort_weight: 1.0,
        }],
        backend: Backend::Ipopt,
    };
    let output = reproduce(&plan, &base, &mut go).unwrap();
    assert_eq!(
        output.files,
        ["curve_default_a1.csv", "summary.json", "summary.md"]
    );
    let md = std::fs::read_to_string(base.join("summary.md")).unwrap();
    assert!(
        md.contains("- **curve**") && md.contains("user-defined"),
        "{md}"
    );
    std::fs::remove_dir_all(&base).unwrap();
}
