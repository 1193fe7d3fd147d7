//! Writes one MPC problem of the double lane change (paper section VI, 10 m/s, 5 m road,
//! N = 30, paper weights with comfort weight `a`) as JSON, and prints its size and its
//! cost terms at the default starting point.
//!
//! ```text
//! cargo run -p corridor-nlp --example dlc_problem -- [x_m] [a] > problem.json
//! ```

use corridor_api::{CorridorSample, State};
use corridor_models::KinematicBicycle;
use corridor_mpc::{KinematicTranscription, Nlp, ProblemData, PAPER_DT, PAPER_HORIZON};

/// The smooth double-lane-change centre line (Falcone et al. 2007): `Y(X)` and `dY/dX`.
fn center(x: f64) -> (f64, f64) {
    let c = corridor_test_problems::dlc::double_lane_change(x);
    (c.y, c.slope)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let x0: f64 = args.next().map(|s| s.parse()).transpose()?.unwrap_or(20.0);
    let comfort: f64 = args.next().map(|s| s.parse()).transpose()?.unwrap_or(1.0);
    // s is measured along X (the road is nearly aligned with it).
    let road = |x: f64, _y: f64, s: f64| {
        let (y, dy) = center(x + s);
        CorridorSample::new(x + s, y, dy.atan(), 2.5, 2.5)
    };
    let (y0, dy0) = center(x0);
    let start = State::new(x0, y0, dy0.atan(), 10.0);
    let data = ProblemData::on_road(start, &road, 10.0, PAPER_HORIZON, PAPER_DT, comfort);
    let nlp = KinematicTranscription::new(KinematicBicycle::paper(), &data)?;
    let terms = nlp.cost_terms(nlp.initial_guess())?;
    eprintln!(
        "n = {}, m = {}, Jacobian nnz = {}, Hessian nnz = {}; at the start: {terms:?}",
        nlp.num_variables(),
        nlp.num_constraints(),
        nlp.jacobian_pattern().nnz(),
        nlp.hessian_pattern().nnz()
    );
    println!("{}", serde_json::to_string_pretty(&data)?);
    Ok(())
}
