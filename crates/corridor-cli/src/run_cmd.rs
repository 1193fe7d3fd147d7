//! `corridor run`.

use crate::{emit, progress_bar, CliError};
use corridor_backends::Backend;
use corridor_experiments::output_dir::OutputDir;
use corridor_experiments::reproduce::run_scenario;
use corridor_experiments::RunSetup;
use corridor_sim::output::{run_stem, RunRecord};
use corridor_sim::{Metrics, RunSummary, Scenario};
use std::fmt::Write as _;
use std::path::Path;
use std::process::ExitCode;

/// Runs the scenario in `file` and writes `<stem>.csv` and `<stem>.summary.json` into `out`.
pub(crate) fn run(
    file: &Path,
    setup: &RunSetup,
    backend: Backend,
    out: &Path,
    vehicle: Option<&str>,
) -> Result<ExitCode, CliError> {
    let vehicle = vehicle.map(crate::load_vehicle).transpose()?;
    let scenario = Scenario::from_file(file).map_err(|e| CliError::Input(e.to_string()))?;
    crate::sanity::check_run(&scenario, vehicle.as_ref())?;
    let world = scenario
        .world()
        .map_err(|e| CliError::Input(e.to_string()))?;
    // Fail before the run, not after it, when the output directory cannot be made or
    // written, or a file name is too long or not ours to overwrite.
    let stem = run_stem(
        &scenario.name,
        setup.formulation.name(),
        setup.comfort_weight,
    );
    let names = [format!("{stem}.csv"), format!("{stem}.summary.json")];
    let mut dir = OutputDir::open(out, MARKER, "corridor run").map_err(crate::dir_error)?;
    for name in &names {
        dir.claim(name).map_err(crate::dir_error)?;
    }
    let bar = progress_bar(0);
    bar.set_message(format!(
        "{}, {}, a = {}",
        scenario.name,
        setup.formulation.name(),
        setup.comfort_weight
    ));
    let mut on_period = |done: usize, total: usize| {
        bar.set_length(total as u64);
        bar.set_position(done as u64);
    };
    let result = match &vehicle {
        None => run_scenario(&world, setup, backend, &mut on_period),
        Some(v) => {
            corridor_experiments::vehicles::run_vehicle(&world, v, setup, backend, &mut on_period)
                .map(|r| r.record)
        }
    };
    bar.finish_and_clear();
    let record = result?;
    let summary = RunSummary::from(&record);
    let json = serde_json::to_string_pretty(&summary)
        .map_err(|e| CliError::Failed(format!("cannot encode the summary: {e}")))?;

    let [csv_name, json_name] = &names;
    let csv_path = dir
        .write(csv_name, record.to_csv().as_bytes())
        .map_err(crate::dir_error)?;
    let json_path = dir
        .write(json_name, json.as_bytes())
        .map_err(crate::dir_error)?;

    let mut text = String::new();
    if let Some(v) = &vehicle {
        let _ = writeln!(text, "vehicle {} ({})", v.label(), v.model.key());
    }
    let _ = writeln!(
        text,
        "scenario {}, formulation {}, a = {}, backend {}, {} periods of {} s",
        record.scenario,
        record.formulation,
        record.comfort_weight,
        record.backend,
        record.steps.len(),
        record.dt
    );
    let _ = writeln!(
        text,
        "{}",
        match record.deadline_ms {
            Some(ms) => format!("planner deadline {ms} ms per step"),
            None => "no planner deadline (the run does not depend on the machine's speed)".into(),
        }
    );
    text.push_str(&metrics_text(&record.metrics));
    let _ = writeln!(
        text,
        "wrote {} and {}",
        csv_path.display(),
        json_path.display()
    );
    emit(&text)?;
    fallback_verdict(&record)
}

/// Marker file of a `run` output directory: lists the files `corridor run` wrote there.
const MARKER: &str = ".corridor-run";

/// Says on stderr when the run fell back, and why the first time; a run in which every
/// step fell back is [`CliError::Degraded`] (the planner never drove the car).
fn fallback_verdict(record: &RunRecord) -> Result<ExitCode, CliError> {
    let Some(first) = record.first_fallback() else {
        return Ok(ExitCode::SUCCESS);
    };
    let cause = format!(
        "the first at t = {:.3} s: {} ({})",
        first.t,
        first.status,
        crate::explain_status(&first.status)
    );
    if record.all_fell_back() {
        return Err(CliError::Degraded(format!(
            "every one of the {} steps applied a fallback plan; {cause}",
            record.steps.len()
        )));
    }
    eprintln!(
        "note: {} of {} steps applied a fallback plan; {cause}",
        record.metrics.fallbacks,
        record.steps.len()
    );
    Ok(ExitCode::SUCCESS)
}

/// The metrics as `name  value` lines (units are in the names).
fn metrics_text(m: &Metrics) -> String {
    let opt = |v: Option<f64>| v.map_or_else(|| "–".to_string(), |v| format!("{v:.4}"));
    let statuses: Vec<String> = m
        .status_counts
        .iter()
        .map(|(k, v)| format!("{k} {v}"))
        .collect();
    let rows = [
        (
            "max_lateral_error_m",
            format!("{:.4}", m.max_lateral_error_m),
        ),
        (
            "rms_lateral_error_m",
            format!("{:.4}", m.rms_lateral_error_m),
        ),
        ("max_abs_accel_mps2", format!("{:.3}", m.max_abs_accel_mps2)),
        ("max_abs_jerk_mps3", format!("{:.2}", m.max_abs_jerk_mps3)),
        (
            "max_steering_rate_deg_s",
            format!("{:.2}", m.max_steering_rate_deg_s),
        ),
        (
            "max_corridor_violation_m",
            format!("{:.4}", m.max_corridor_violation_m),
        ),
        ("min_gap_m", opt(m.min_gap_m)),
        ("stop_overshoot_m", opt(m.stop_overshoot_m)),
        ("final_speed_mps", format!("{:.4}", m.final_speed_mps)),
        ("min_obstacle_clearance_m", opt(m.min_obstacle_clearance_m)),
        (
            "solve_time_ms",
            format!(
                "median {:.2}, p99 {:.2}, max {:.2}",
                m.solve_time_ms.median, m.solve_time_ms.p99, m.solve_time_ms.max
            ),
        ),
        ("iterations_median", format!("{}", m.iterations_median)),
        ("status_counts", statuses.join(", ")),
        ("fallbacks", m.fallbacks.to_string()),
        ("deadline_misses", m.deadline_misses.to_string()),
    ];
    rows.iter()
        .map(|(name, value)| format!("  {name:<26} {value}\n"))
        .collect()
}
