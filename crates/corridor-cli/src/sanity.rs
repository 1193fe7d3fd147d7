//! What a scenario and a vehicle cannot mean together, or only oddly: refused (an input
//! error) or warned about on stderr before a run.

use crate::CliError;
use corridor_models::VehicleConfig;
use corridor_sim::output::human_number;
use corridor_sim::Scenario;

/// The shortest wheelbase (`l_f + l_r`) a vehicle may have, m: a ride-on toy's. The
/// kinematic bicycle divides by it; 1e-300 m made every step fall back.
pub const MIN_WHEELBASE_M: f64 = 0.1;

/// The longest wheelbase a vehicle may have, m: longer than any articulated lorry. 1e308 m
/// overflows the model's products.
pub const MAX_WHEELBASE_M: f64 = 100.0;

/// An initial speed over the vehicle's maximum by more than this factor is refused (it
/// cannot be meant); above the maximum at all, it is warned about.
pub const MAX_INITIAL_SPEED_FACTOR: f64 = 2.0;

/// Checks the vehicle on its own: its wheelbase.
///
/// # Errors
/// [`CliError::Input`] naming the keys, the value and the limit.
pub(crate) fn check_vehicle(vehicle: &VehicleConfig) -> Result<(), CliError> {
    let g = &vehicle.geometry;
    let wheelbase = g.l_f_m + g.l_r_m;
    if !(MIN_WHEELBASE_M..=MAX_WHEELBASE_M).contains(&wheelbase) {
        return Err(CliError::Input(format!(
            "--vehicle: the wheelbase geometry.l_f_m + geometry.l_r_m is {} m, outside \
             {MIN_WHEELBASE_M}..={MAX_WHEELBASE_M} m (MIN_WHEELBASE_M, MAX_WHEELBASE_M)",
            human_number(wheelbase)
        )));
    }
    Ok(())
}

/// Checks the scenario against the vehicle (default: the paper's car), and prints the
/// scenario's own warnings.
///
/// # Errors
/// [`CliError::Input`] for an initial speed over [`MAX_INITIAL_SPEED_FACTOR`] times the
/// vehicle's maximum.
pub(crate) fn check_run(
    scenario: &Scenario,
    vehicle: Option<&VehicleConfig>,
) -> Result<(), CliError> {
    let paper;
    let vehicle = match vehicle {
        Some(v) => v,
        None => {
            paper = VehicleConfig::paper_car().map_err(|e| CliError::Failed(e.to_string()))?;
            &paper
        }
    };
    let v0 = scenario.initial_state.speed_mps;
    let v_max = vehicle.limits.speed_max_mps;
    if v0 > MAX_INITIAL_SPEED_FACTOR * v_max {
        return Err(CliError::Input(format!(
            "initial_state.speed_mps = {} m/s is more than {MAX_INITIAL_SPEED_FACTOR} times the \
             vehicle's maximum speed ({} m/s, limits.speed_max_mps; MAX_INITIAL_SPEED_FACTOR)",
            human_number(v0),
            human_number(v_max)
        )));
    }
    if v0 > v_max {
        eprintln!(
            "warning: initial_state.speed_mps = {} m/s is above the vehicle's maximum speed \
             ({} m/s): the planner starts outside its speed bound",
            human_number(v0),
            human_number(v_max)
        );
    }
    for w in scenario.warnings() {
        eprintln!("warning: {w}");
    }
    Ok(())
}
