//! `corridor reproduce`.

use crate::{emit, progress_bar, CliError};
use corridor_backends::Backend;
use corridor_experiments::reproduce::{
    reproduce_with_vehicles, ReproducePlan, ReproduceProgress, VehicleOptions,
};
use std::io::IsTerminal as _;
use std::ops::ControlFlow;
use std::path::Path;
use std::process::ExitCode;
use std::time::Instant;

/// Runs the paper's set (each run capped at `max_duration` s if given) into `out`.
pub(crate) fn run(
    out: &Path,
    backend: Backend,
    max_duration: Option<f64>,
    vehicle: Option<&str>,
) -> Result<ExitCode, CliError> {
    let mut plan = ReproducePlan::paper_and_beyond(backend);
    let vehicles = VehicleOptions {
        vehicle: vehicle.map(crate::load_vehicle).transpose()?,
        comparison: true,
        comparison_max_duration_s: max_duration,
    };
    if let Some(seconds) = max_duration {
        plan = plan.with_max_duration(seconds);
    }
    let started = Instant::now();
    let bar = progress_bar(plan.total_periods());
    let log_runs = !std::io::stderr().is_terminal();
    let result = reproduce_with_vehicles(&plan, &vehicles, out, &mut |p| {
        match p {
            ReproduceProgress::RunStarted { index, runs, label } => {
                if log_runs {
                    eprintln!("[{}/{runs}] {label}", index + 1);
                }
                bar.set_message(format!("run {}/{runs}: {label}", index + 1));
            }
            ReproduceProgress::Period { done, .. } => bar.set_position(done as u64),
            ReproduceProgress::Writing => {
                if log_runs {
                    eprintln!("writing CSVs, summaries and figures");
                }
                bar.set_message("writing CSVs, summaries and figures");
            }
        }
        ControlFlow::Continue(())
    });
    bar.finish_and_clear();
    let output = result?;
    eprintln!(
        "{} runs in {:.1} s; wrote {} files to {}",
        output.records.len(),
        started.elapsed().as_secs_f64(),
        output.files.len(),
        output.dir.display()
    );
    emit(&output.table)?;
    Ok(ExitCode::SUCCESS)
}
