//! Backends constructed from their names (the one place the planner names concrete backends).

use crate::plan::PlanError;
use corridor_nlp::NlpSolver;

/// The backend names [`backend_from_name`] knows in this build.
pub fn backend_names() -> Vec<&'static str> {
    let names: &[&'static str] = &[
        #[cfg(feature = "ipopt")]
        "ipopt",
        #[cfg(feature = "ipopt")]
        "ipopt-mumps",
        #[cfg(feature = "ipopt")]
        "ipopt-ldl",
        #[cfg(feature = "sqp")]
        "sqp",
        #[cfg(feature = "sqp")]
        "sqp-rti",
    ];
    names.to_vec()
}

/// Iteration cap the planner gives a backend made by [`backend_from_name`]: an MPC step that
/// needs more is better served by the fallback plan than by a solve many periods long.
pub const PLANNER_MAX_ITERATIONS: u32 = 200;

/// A backend by name (`ipopt`; `ipopt-mumps` / `ipopt-ldl`: Ipopt with that linear solver
/// whatever the default — MUMPS, or corridor-ldl through Ipopt's MA27 hooks, for comparing
/// them; `sqp`: full SQP, `sqp-rti`: one real-time iteration per MPC step), with its default
/// settings except the iteration cap [`PLANNER_MAX_ITERATIONS`].
///
/// # Errors
/// [`PlanError::InvalidSettings`] for an unknown name (listing the known ones) or when the
/// backend refuses its settings.
pub fn backend_from_name(name: &str) -> Result<Box<dyn NlpSolver + Send>, PlanError> {
    match name {
        #[cfg(feature = "ipopt")]
        "ipopt" | "ipopt-mumps" | "ipopt-ldl" => {
            let mut settings = corridor_ipopt::IpoptSettings::default()
                .with_max_iterations(PLANNER_MAX_ITERATIONS);
            match name {
                "ipopt-mumps" => settings.linear_solver = corridor_ipopt::LinearSolver::Mumps,
                "ipopt-ldl" => settings.linear_solver = corridor_ipopt::LinearSolver::Ldl,
                _ => {}
            }
            let solver = corridor_ipopt::IpoptSolver::new(settings)
                .map_err(|e| PlanError::InvalidSettings(e.to_string()))?;
            Ok(Box::new(solver))
        }
        #[cfg(feature = "sqp")]
        "sqp" | "sqp-rti" => {
            let settings = if name == "sqp" {
                corridor_sqp::SqpSettings::default()
            } else {
                corridor_sqp::SqpSettings::rti()
            };
            let solver =
                corridor_sqp::SqpSolver::new(settings.with_max_iterations(PLANNER_MAX_ITERATIONS))
                    .map_err(|e| PlanError::InvalidSettings(e.to_string()))?;
            Ok(Box::new(solver))
        }
        other => Err(PlanError::InvalidSettings(format!(
            "unknown backend `{other}`; this build has: {}",
            backend_names().join(", ")
        ))),
    }
}
