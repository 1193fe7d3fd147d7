//! A long closed loop on the double lane change (the road continues straight past its end):
//! the planner with the paper's car drives a 10-substep RK4 plant for many control periods.
//! It is what `scripts/valgrind-closed-loop` runs under memcheck, and it measures how far a
//! per-step deadline is overrun.
//!
//! ```text
//! cargo run --release --example long_run -- [--steps N] [--backend ipopt|sqp|sqp-rti] [--deadline-ms D]
//! ```
//!
//! Prints the number of steps, fallbacks by label, the largest distance outside the
//! corridor, and with a deadline the distribution of `step_time - deadline` (ms).

use corridor::backends::Backend;
use corridor::models::{KinematicBicycle, Plant, VehicleModel};
use corridor::planner::{Deadline, PlannerSettings, TrajectoryPlanner};
use corridor::sim::Scenario;
use corridor::WithBackend;
use std::collections::BTreeMap;
use std::process::ExitCode;
use std::time::Duration;

struct Args {
    steps: usize,
    backend: Backend,
    deadline: Deadline,
}

fn parse() -> Result<Args, String> {
    let mut args = Args {
        steps: 1000,
        backend: Backend::Ipopt,
        deadline: Deadline::Off,
    };
    let mut it = std::env::args().skip(1);
    while let Some(flag) = it.next() {
        let mut value = || it.next().ok_or(format!("{flag} needs a value"));
        match flag.as_str() {
            "--steps" => args.steps = value()?.parse().map_err(|e| format!("--steps: {e}"))?,
            "--backend" => {
                args.backend = value()?.parse().map_err(|e| format!("--backend: {e}"))?
            }
            "--deadline-ms" => {
                let ms: f64 = value()?
                    .parse()
                    .map_err(|e| format!("--deadline-ms: {e}"))?;
                if !(ms.is_finite() && ms > 0.0) {
                    return Err(format!("--deadline-ms must be positive, got {ms}"));
                }
                args.deadline = Deadline::Budget(Duration::from_secs_f64(ms / 1e3));
            }
            other => return Err(format!("unknown argument `{other}`")),
        }
    }
    Ok(args)
}

fn percentile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let i = ((sorted.len() - 1) as f64 * q).round() as usize;
    sorted[i]
}

fn run(args: &Args) -> Result<(), Box<dyn std::error::Error>> {
    let world = Scenario::paper_named("double-lane-change")
        .ok_or("the double-lane-change scenario is missing")?
        .world()?;
    let settings = PlannerSettings {
        deadline: args.deadline,
        ..Default::default()
    };
    let settings_budget = settings.step_budget();
    let model = KinematicBicycle::paper();
    let mut planner =
        TrajectoryPlanner::<KinematicBicycle>::with_backend(model, settings, args.backend)?;
    let plant = Plant::new(model, 10)?;
    let dt = planner.settings().dt();
    let speed = world.desired_speed();
    let mut z = model.model_state(&world.initial_state());
    let mut labels: BTreeMap<String, usize> = BTreeMap::new();
    let mut overrun_ms = Vec::new();
    let mut outside_solves_ms = Vec::new();
    let mut step_ms = Vec::new();
    let mut missed = 0usize;
    let mut outside_max = f64::NEG_INFINITY;
    for i in 0..args.steps {
        let t = i as f64 * dt;
        let state = model.api_state(&z);
        let constraints = world.constraint_generator(t, dt);
        let plan = planner.step(&state, &speed, &world.road, &constraints)?;
        let d = &plan.diagnostics;
        *labels.entry(d.status.label()).or_default() += 1;
        step_ms.push(d.step_time.as_secs_f64() * 1e3);
        if let Some(deadline) = settings_budget {
            overrun_ms.push((d.step_time.as_secs_f64() - deadline.as_secs_f64()) * 1e3);
            outside_solves_ms.push((d.step_time.as_secs_f64() - d.solve_time.as_secs_f64()) * 1e3);
            missed += usize::from(d.deadline_missed);
        }
        z = plant.step(&z, &plan.control, dt);
        let now = model.api_state(&z);
        if !now.to_array().iter().all(|v| v.is_finite()) {
            return Err(format!("non-finite state after step {i}: {now:?}").into());
        }
        let p = world.road.project(now.x, now.y);
        let c = world.road.at(p.s);
        outside_max = outside_max.max((p.lateral - c.left).max(-p.lateral - c.right));
    }
    println!("backend {}, {} steps", args.backend, args.steps);
    for (label, n) in &labels {
        println!("  {label}: {n}");
    }
    println!("  largest distance outside the corridor: {outside_max:.4} m (negative: inside)");
    step_ms.sort_by(f64::total_cmp);
    println!(
        "  step time (ms): median {:.3}, p99 {:.3}, max {:.3}",
        percentile(&step_ms, 0.5),
        percentile(&step_ms, 0.99),
        percentile(&step_ms, 1.0),
    );
    if let Some(deadline) = settings_budget {
        overrun_ms.sort_by(f64::total_cmp);
        outside_solves_ms.sort_by(f64::total_cmp);
        println!(
            "  deadline {:.3} ms: missed on {missed} steps; step_time - deadline (ms): median {:.3}, p90 {:.3}, p99 {:.3}, max {:.3}",
            deadline.as_secs_f64() * 1e3,
            percentile(&overrun_ms, 0.5),
            percentile(&overrun_ms, 0.9),
            percentile(&overrun_ms, 0.99),
            percentile(&overrun_ms, 1.0),
        );
        println!(
            "  time outside the solves (ms): median {:.3}, max {:.3}",
            percentile(&outside_solves_ms, 0.5),
            percentile(&outside_solves_ms, 1.0),
        );
    }
    Ok(())
}

fn main() -> ExitCode {
    let args = match parse() {
        Ok(a) => a,
        Err(e) => {
            eprintln!("long_run: {e}");
            return ExitCode::from(2);
        }
    };
    match run(&args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("long_run: {e}");
            ExitCode::FAILURE
        }
    }
}
