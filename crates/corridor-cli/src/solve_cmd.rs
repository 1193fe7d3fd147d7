//! `corridor solve`.

use crate::{emit, CliError};
use corridor_backends::Backend;
use corridor_models::KinematicBicycle;
use corridor_mpc::KinematicTranscription;
use corridor_nlp::{kkt, Nlp, SolveStatus};
use std::fmt::Write as _;
use std::path::Path;
use std::process::ExitCode;

/// Solves the problem stored in `path` with `backend` (the kinematic bicycle with the
/// paper's parameters). Exit status 0 when the solver converged, 1 when it stopped without.
pub(crate) fn run(path: &Path, backend: Backend) -> Result<ExitCode, CliError> {
    let data = crate::problem_file::read(path)?;
    let mut nlp = KinematicTranscription::new(KinematicBicycle::paper(), &data)
        .map_err(|e| CliError::Input(format!("{}: {e}", path.display())))?;
    let mut solver = backend
        .build()
        .map_err(|e| CliError::Input(e.to_string()))?;
    let solution = solver
        .solve(&mut nlp, None)
        .map_err(|e| CliError::Failed(format!("the solve could not run: {e}")))?;
    let terms = nlp
        .cost_terms(&solution.x)
        .map_err(|e| CliError::Failed(format!("cannot evaluate the cost terms: {e}")))?;
    let residuals = kkt::residuals(&mut nlp, &solution)
        .map_err(|e| CliError::Failed(format!("cannot evaluate the KKT residuals: {e}")))?;
    let violation = nlp
        .max_violation(&solution.x)
        .map_err(|e| CliError::Failed(format!("cannot evaluate the constraints: {e}")))?;

    let mut s = String::new();
    let _ = writeln!(
        s,
        "problem: N = {}, {}, {} variables, {} constraints",
        data.horizon(),
        grid_text(&data.grid),
        nlp.num_variables(),
        nlp.num_constraints()
    );
    let _ = writeln!(s, "backend: {}", solver.name());
    let _ = writeln!(s, "status: {}", SolveStatus::label(solution.status));
    let _ = writeln!(s, "iterations: {}", solution.iterations);
    let _ = writeln!(
        s,
        "solve time: {:.3} ms",
        solution.solve_time.as_secs_f64() * 1e3
    );
    let _ = writeln!(s, "objective: {:.9e}", solution.objective);
    let _ = writeln!(s, "cost terms (unweighted):");
    for (name, value, unit) in [
        ("J_accuracy", terms.accuracy, "m²"),
        ("J_speed", terms.speed, "(m/s)²"),
        ("J_jerk", terms.jerk, "(m/s²)²"),
        ("J_steering", terms.steering, "deg²"),
        ("J_accel", terms.accel, "(m/s²)²"),
    ] {
        let _ = writeln!(s, "  {name:<12} {value:.6e} {unit}");
    }
    let _ = writeln!(s, "KKT residuals (infinity norm, unscaled):");
    for (name, value) in [
        ("stationarity", residuals.stationarity),
        ("primal infeasibility", residuals.primal_infeasibility),
        ("complementarity", residuals.complementarity),
        ("dual sign", residuals.dual_sign),
    ] {
        let _ = writeln!(s, "  {name:<21} {value:.3e}");
    }
    let _ = writeln!(s, "max constraint violation: {:.3e}", violation.max);
    emit(&s)?;
    Ok(if solution.status.delivered() {
        ExitCode::SUCCESS
    } else {
        eprintln!(
            "error: the solver stopped without converging ({})",
            SolveStatus::label(solution.status)
        );
        ExitCode::from(1)
    })
}

/// The time grid in one phrase: `dt = 0.075 s`, or the first and last intervals and the
/// lookahead of an explicit grid.
fn grid_text(grid: &corridor_mpc::TimeGrid) -> String {
    match grid {
        corridor_mpc::TimeGrid::Uniform { dt } => format!("dt = {dt} s"),
        corridor_mpc::TimeGrid::Intervals(v) => format!(
            "dt = {} .. {} s over {:.3} s",
            v.first().copied().unwrap_or(f64::NAN),
            v.last().copied().unwrap_or(f64::NAN),
            v.iter().sum::<f64>()
        ),
    }
}
