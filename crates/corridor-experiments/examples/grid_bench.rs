//! Per-step cost of N = 30 uniform against the 5 s graded grid on every backend this build
//! has (`corridor_experiments::bench::bench_grids`): warm closed loops of the double lane
//! change's first 4 s and of the first out-of-reach scenario's first 8 s, printed as the
//! Markdown table of `docs/measurements/horizon-grid.md`.
//! Run with `cargo run --release -p corridor-experiments --example grid_bench [REPEATS]`.

use corridor_backends::Backend;
use corridor_experiments::bench::{bench_grids, BenchConfig};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let repeats = std::env::args()
        .nth(1)
        .map(|r| r.parse::<usize>())
        .transpose()?
        .unwrap_or(1);
    println!("| backend | scenario | grid | lookahead s | steps | fallbacks | step ms median | step ms p99 | step ms max | iterations median | iterations mean |");
    println!("|---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|");
    for backend in Backend::all() {
        let config = BenchConfig {
            horizon_duration_s: 4.0,
            out_of_reach_duration_s: Some(8.0),
            ..BenchConfig::full(*backend)
        }
        .with_repeats(repeats);
        for run in bench_grids(&config, &mut || {})? {
            println!("| {backend} | {} |", run.markdown_cells());
        }
    }
    Ok(())
}
