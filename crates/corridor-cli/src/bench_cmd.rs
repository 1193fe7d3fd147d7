//! `corridor bench`.

use crate::{emit, progress_bar, CliError};
use corridor_backends::Backend;
use corridor_experiments::bench::{run_bench, BenchConfig, BenchError};
use corridor_planner::Formulation;
use corridor_sim::output::write_atomic;
use std::path::Path;
use std::process::ExitCode;
use std::time::Instant;

impl From<BenchError> for CliError {
    fn from(e: BenchError) -> Self {
        if e.is_input_error() {
            CliError::Input(e.to_string())
        } else {
            CliError::Failed(e.to_string())
        }
    }
}

/// Runs the benchmark, prints its Markdown table and writes the JSON report to `out` if given.
pub(crate) fn run(
    backend: Backend,
    formulation: Formulation,
    repeats: usize,
    quick: bool,
    out: Option<&Path>,
) -> Result<ExitCode, CliError> {
    let config = if quick {
        BenchConfig::quick(backend)
    } else {
        BenchConfig::full(backend)
    }
    .with_repeats(repeats)
    .with_formulation(formulation);
    config.validate()?;
    // Fail before measuring, not after, when the report cannot be written there.
    if let Some(path) = out {
        let dir = path
            .parent()
            .filter(|p| !p.as_os_str().is_empty())
            .unwrap_or(Path::new("."));
        if !dir.is_dir() {
            return Err(CliError::Input(format!(
                "cannot write --out {}: directory {} does not exist",
                path.display(),
                dir.display()
            )));
        }
        if path.is_dir() {
            return Err(CliError::Input(format!(
                "cannot write --out {}: it is a directory",
                path.display()
            )));
        }
    }
    let started = Instant::now();
    let bar = progress_bar(config.total_steps());
    bar.set_message(format!("bench on {backend}"));
    let result = run_bench(&config, &mut |done, _| bar.set_position(done as u64));
    bar.finish_and_clear();
    let report = result?;
    eprintln!(
        "{} planner steps in {:.1} s",
        config.total_steps(),
        started.elapsed().as_secs_f64()
    );
    if let Some(path) = out {
        let json = serde_json::to_string_pretty(&report)
            .map_err(|e| CliError::Failed(format!("cannot encode the report: {e}")))?;
        write_atomic(path, json.as_bytes()).map_err(|e| CliError::Failed(e.to_string()))?;
        eprintln!("wrote {}", path.display());
    }
    emit(&report.markdown())?;
    Ok(ExitCode::SUCCESS)
}
