//! `corridor compare`.

use crate::{emit, progress_bar, CliError};
use corridor_experiments::compare::{compare, CompareError, ComparePlan, CompareProgress};
use std::io::IsTerminal as _;
use std::path::Path;
use std::process::ExitCode;
use std::time::Instant;

impl From<CompareError> for CliError {
    fn from(e: CompareError) -> Self {
        if e.is_input_error() {
            CliError::Input(e.to_string())
        } else {
            CliError::Failed(e.to_string())
        }
    }
}

/// Runs every paper scenario with every backend (each run capped at `max_duration` s if
/// given), writes the comparison into `out` and prints its table.
pub(crate) fn run(out: &Path, max_duration: Option<f64>) -> Result<ExitCode, CliError> {
    let mut plan = ComparePlan::paper();
    if let Some(seconds) = max_duration {
        plan = plan.with_max_duration(seconds);
    }
    plan.validate()?;
    let started = Instant::now();
    let bar = progress_bar(plan.total_periods());
    let log = !std::io::stderr().is_terminal();
    let result = compare(&plan, out, &mut |p| match p {
        CompareProgress::RunStarted { scenario, backend } => {
            if log {
                eprintln!("{scenario} on {backend}");
            }
            bar.set_message(format!("{scenario} on {backend}"));
        }
        CompareProgress::Period { done, .. } => bar.set_position(done as u64),
        CompareProgress::Sampling { scenario } => {
            if log {
                eprintln!("{scenario}: solving the sampled steps with every backend");
            }
            bar.set_message(format!("{scenario}: sampled steps"));
        }
        CompareProgress::Writing => bar.set_message("writing"),
    });
    bar.finish_and_clear();
    let output = result?;
    eprintln!(
        "{} scenarios x {} backends in {:.1} s; wrote {} files to {}",
        plan.scenarios.len(),
        plan.backends.len(),
        started.elapsed().as_secs_f64(),
        output.files.len(),
        output.dir.display()
    );
    emit(&output.report.markdown())?;
    Ok(ExitCode::SUCCESS)
}
