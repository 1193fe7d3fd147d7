//! Why a `reproduce` run, a single run or a vehicle comparison could not complete.

use corridor_backends::BackendError;
use corridor_planner::SettingsError;
use corridor_sim::plot::PlotError;
use corridor_sim::{ScenarioError, SimError};
use thiserror::Error;

/// `reproduce` (or a single run) could not complete. Nothing was written.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum ReproduceError {
    /// The plan makes no sense (no runs, a bad comfort weight, clashing file names).
    #[error("invalid plan: {0}")]
    InvalidPlan(String),
    /// A scenario is invalid.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// The backend refused its settings.
    #[error(transparent)]
    Backend(#[from] BackendError),
    /// The planner refused its settings for a run.
    #[error("run `{run}`: invalid planner settings: {source}")]
    Settings {
        /// The run's label.
        run: String,
        /// The setting refused.
        #[source]
        source: SettingsError,
    },
    /// A closed-loop run failed.
    #[error("run `{run}` failed: {source}")]
    Run {
        /// The run's label.
        run: String,
        /// What went wrong.
        #[source]
        source: SimError,
    },
    /// The output directory cannot be used (exists and is not a `reproduce` output, or has
    /// no usable name).
    #[error("output directory {path}: {message}")]
    OutputDirectory {
        /// The directory.
        path: String,
        /// Why it cannot be used.
        message: String,
    },
    /// Writing a file failed (the message names it).
    #[error("cannot write output: {0}")]
    Io(#[from] std::io::Error),
    /// A figure could not be drawn.
    #[error(transparent)]
    Plot(#[from] PlotError),
    /// The progress callback asked to stop.
    #[error("cancelled; the previous output was left as it was")]
    Cancelled,
}

impl ReproduceError {
    /// Whether the error is about the input (plan, scenario, backend name, output
    /// directory) rather than a failure while running or writing.
    pub fn is_input_error(&self) -> bool {
        matches!(
            self,
            ReproduceError::InvalidPlan(_)
                | ReproduceError::Scenario(_)
                | ReproduceError::Backend(_)
                | ReproduceError::Settings { .. }
                | ReproduceError::OutputDirectory { .. }
        )
    }
}

impl From<crate::output_dir::OutputDirError> for ReproduceError {
    fn from(e: crate::output_dir::OutputDirError) -> Self {
        match e.into_parts() {
            Ok((path, message)) => ReproduceError::OutputDirectory { path, message },
            Err(e) => ReproduceError::Io(e),
        }
    }
}
