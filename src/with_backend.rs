//! A planner built from a backend choice in one call.

use corridor_backends::{Backend, BackendError};
use corridor_models::VehicleModel;
use corridor_planner::{PlannerSettings, SettingsError, TrajectoryPlanner};
use thiserror::Error;

/// A planner could not be built from a backend choice.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum SetupError {
    /// The backend refused its settings.
    #[error(transparent)]
    Backend(#[from] BackendError),
    /// The planner refused its settings.
    #[error("invalid planner settings: {0}")]
    Settings(#[from] SettingsError),
}

/// Builds a planner from a [`Backend`] choice, so that choosing a backend by value (or by
/// name, through [`Backend`]'s `FromStr`) and building the planner is one call:
///
/// ```no_run
/// use corridor::backends::Backend;
/// use corridor::planner::PlannerSettings;
/// use corridor::{KinematicPlanner, WithBackend};
///
/// let car = corridor::models::KinematicBicycle::paper();
/// let planner = KinematicPlanner::with_backend(car, PlannerSettings::default(), Backend::Sqp)?;
/// # Ok::<(), corridor::SetupError>(())
/// ```
pub trait WithBackend: Sized {
    /// The vehicle model the planner is built for.
    type Model;

    /// A planner for vehicle `model` with `settings`, solving with `backend` as
    /// [`Backend::build`] makes it (its default settings, the iteration cap
    /// [`PLANNER_MAX_ITERATIONS`](corridor_backends::PLANNER_MAX_ITERATIONS)).
    ///
    /// # Errors
    /// [`SetupError::Backend`] when the backend refuses its settings,
    /// [`SetupError::Settings`] when the planner refuses `settings`.
    fn with_backend(
        model: Self::Model,
        settings: PlannerSettings,
        backend: Backend,
    ) -> Result<Self, SetupError>;
}

impl<M: VehicleModel, const NS: usize> WithBackend for TrajectoryPlanner<M, NS> {
    type Model = M;

    fn with_backend(
        model: M,
        settings: PlannerSettings,
        backend: Backend,
    ) -> Result<Self, SetupError> {
        Ok(TrajectoryPlanner::new(model, settings, backend.build()?)?)
    }
}
