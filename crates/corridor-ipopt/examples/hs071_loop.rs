//! Solves HS071 many times in a loop: the workload for `valgrind --leak-check=full`, for
//! `valgrind --tool=callgrind` instruction counts (repeatable where wall time is noisy), and
//! for profiling the per-solve overhead.
//!
//! `cargo run --release -p corridor-ipopt --example hs071_loop -- [N] [MODE] [SETTINGS]`
//!
//! - `N`: number of solves (default 1000).
//! - `MODE`: `alternate` (default: cold and warm in turn), `cold` or `warm`.
//! - `SETTINGS`: `corridor` (default), `ipopt-defaults` (Ipopt's own `mumps_mem_percent`
//!   and `min_refinement_steps`), `mem-only` (corridor's `mumps_mem_percent`, Ipopt's
//!   `min_refinement_steps`) or `fast-step` (corridor's plus `fast_step_computation`).

#[path = "../tests/common/mod.rs"]
mod common;

use corridor_ipopt::{IpoptSettings, IpoptSolver};
use corridor_nlp::{NlpSolver, SolverError};

fn main() -> Result<(), SolverError> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let n: usize = args.first().and_then(|a| a.parse().ok()).unwrap_or(1000);
    let mode = args.get(1).map_or("alternate", String::as_str);
    let settings = match args.get(2).map_or("corridor", String::as_str) {
        "corridor" => IpoptSettings::default(),
        "ipopt-defaults" => IpoptSettings {
            mumps_mem_percent: 1000,
            min_refinement_steps: 1,
            ..IpoptSettings::default()
        },
        "mem-only" => IpoptSettings {
            min_refinement_steps: 1,
            ..IpoptSettings::default()
        },
        "fast-step" => IpoptSettings::default().with_option("fast_step_computation", "yes"),
        other => {
            return Err(SolverError::InvalidSettings(
                corridor_nlp::InvalidSetting::new(
                    "preset",
                    format!("{other:?}"),
                    "unknown settings preset",
                ),
            ))
        }
    };
    let mut solver = IpoptSolver::new(settings)?;
    let mut nlp = common::Hs071::default();
    let cold = solver.solve(&mut nlp, None)?;
    let mut warm_nlp = common::Hs071::starting_at(&cold.x);
    let started = std::time::Instant::now();
    let (mut iterations, mut solved) = (0, 0);
    for k in 0..n {
        let warm = match mode {
            "cold" => false,
            "warm" => true,
            _ => k % 2 == 1,
        };
        let s = if warm {
            solver.solve(&mut warm_nlp, Some(&cold.multipliers))?
        } else {
            solver.solve(&mut nlp, None)?
        };
        iterations += s.iterations;
        solved += usize::from(s.status.is_success());
    }
    let dt = started.elapsed();
    println!(
        "{n} solves ({mode}), {solved} successful, {iterations} iterations, {:.3} ms per solve",
        dt.as_secs_f64() * 1e3 / n.max(1) as f64
    );
    Ok(())
}
