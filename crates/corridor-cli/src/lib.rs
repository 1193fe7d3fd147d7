//! `corridor`: the command-line tool of the corridor trajectory planner (a nonlinear MPC
//! planner behind Soroka & Lall's autonomous-vehicle API).
//!
//! # Commands
//!
//! ```text
//! corridor reproduce [--out DIR] [--backend ipopt] [--max-duration SECONDS] [--vehicle NAME|FILE]
//! corridor run FILE.toml [--comfort-weight A] [--formulation paper|default] [--backend sqp] [--out DIR] [--vehicle NAME|FILE] [--deadline period|off|MS]
//! corridor solve PROBLEM.json [--backend B]
//! corridor bench [--backend B] [--formulation paper|default] [--repeats R] [--quick] [--out FILE.json]
//! corridor compare [--out DIR] [--max-duration SECONDS]
//! corridor campaign [--runs N] [--seed S] [--backend sqp] [--out DIR] [--shard K/N] [--jobs J] [--max-duration SECONDS] [--planner-car dry|paper] [--deadline-ms MS]
//! corridor campaign --replay SEED:INDEX [--backend sqp] [--out DIR] [--max-duration SECONDS] [--planner-car dry|paper] [--deadline-ms MS]
//! corridor campaign merge DIR... [--out DIR]
//! corridor campaign submit --engine slurm|kubernetes|parallel --shards N [--runs N] [--seed S] [--backend sqp] [--out DIR] [--partition P] [--time-limit T] [--dry-run] [--max-duration SECONDS] [--planner-car dry|paper] [--deadline-ms MS]
//! corridor campaign status DIR
//! ```
//!
//! - `reproduce` runs the paper's set in closed loop — the double lane change for comfort
//!   weights a ∈ {0.01, 0.1, 1, 10, 100}, stop sign, following and obstacle at a = 1, each with
//!   the `paper` and the `default` formulation — with a progress bar on stderr, writes a CSV
//!   per run, `summary.json`, `summary.md` and the figures (PNG and SVG) into DIR (default
//!   `out/`), and prints the metrics table (Markdown) on stdout. DIR is replaced only once
//!   everything is written, and only if it is empty or a previous `reproduce` output.
//! - `--vehicle NAME|FILE` (for `reproduce` and `run`) chooses the vehicle the planner and the
//!   simulated plant are built for: a preset (`paper-car`, the default; `sedan`, `sedan-wet`,
//!   `truck`) or a vehicle TOML file (see `corridor_models::VehicleConfig`). The scenarios do
//!   not change. `reproduce` also writes `vehicles.md` and `fig_vehicles_*`: the paper's
//!   double lane change and obstacle scenario and the tight bend on every preset (speeds, and
//!   paths with the body outline), and model mismatch.
//! - `run` runs one scenario file (the format of `examples/scenarios/*.toml`), writes
//!   `<stem>.csv` and `<stem>.summary.json` into DIR (default `runs/`) and prints the metrics.
//!   Its planner has the control period as its per-step deadline, as in a vehicle;
//!   `--deadline off` makes the run independent of the machine's speed.
//! - `solve` solves one stored MPC problem (a `corridor_mpc::ProblemData` as JSON, e.g. from
//!   `cargo run -p corridor-mpc --example dlc_problem > problem.json`) and prints the status,
//!   iterations, objective, the five cost terms and the KKT residuals.
//! - `bench` measures the planner on the double lane change (a = 1, N = 30): per-step solve
//!   time (median, p99, max), iterations and the share of the solve spent in our evaluations,
//!   warm against cold starts in one process, and the per-step time for N = 10, 20, 30, 50,
//!   100; prints Markdown tables on stdout and writes the JSON report to FILE.json if given.
//! - `compare` runs every paper scenario (default formulation, a = 1) with `ipopt`, `sqp` and
//!   `sqp-rti`, re-solves 20 sampled MPC steps per scenario with every backend against Ipopt's
//!   objective, writes `compare.json`, `compare.md` and path/speed overlay plots (PNG and SVG)
//!   into DIR (default `compare/`, replaced as a whole like `reproduce`'s) and prints the table.
//! - `campaign` runs a robustness campaign (see `corridor_experiments::campaign`): N random scenarios
//!   generated feasible by construction from `(seed, run index)` (roads, corridor widths
//!   3–8 m, speeds 2–20 m/s, obstacles, lead cars, stop signs, ±30 % plant `l_f`/`l_r`
//!   mismatch, measurement noise; lead cars that brake, stop, go again or accelerate), driven
//!   by the planner car `--planner-car` (default `dry`: the paper car with a lateral-
//!   acceleration limit of 4 m/s² and a steering-rate limit of 0.5 rad/s; `paper`: section V's
//!   limits only), each run in closed loop under `catch_unwind`; writes
//!   `campaign.json` and `campaign.md` into DIR (default `campaign/`) and prints the Markdown.
//!   `--shard K/N` runs only the runs `i` with `i % N == K` (K counts from 0);
//!   `corridor campaign merge DIR...` combines shard directories into the whole campaign's
//!   report, equal to a single-process run (wall-clock times aside), and refuses shards of
//!   different campaigns (seed, runs, backend, duration cap, planner car, deadline, generator
//!   version), duplicates
//!   and gaps. `--jobs J` runs J shards as child processes of this executable (Ipopt solves
//!   are serialized within a process) into `DIR/shards/` and merges them into DIR.
//!   `--replay SEED:INDEX` re-runs one case and writes `replay_SEED_INDEX.csv`,
//!   `.summary.json`, `.result.json`, `.case.json`, `.toml` and a path figure
//!   (`_path.png`/`.svg`). Exits with 3 if any run panicked, collided or violated a
//!   constraint. There is no planner deadline by
//!   default, so the counts are reproducible by seed; `--deadline-ms MS` sets one (a step
//!   that runs out applies a fallback plan, so the counts then depend on the machine), and
//!   the deadline misses are reported under `timing`.
//!
//!   `--jobs J` and `submit` make DIR a campaign directory: `DIR/campaign.manifest.json`
//!   records the campaign (seed, runs, shards, settings), shard K writes
//!   `DIR/shards/shard-K-of-N/campaign.json`, and rerunning the same command into DIR resumes
//!   it — shards whose report is complete and this campaign's are kept, missing or corrupt
//!   ones run again; another campaign over DIR's results is refused, naming the differing
//!   parameter. `corridor campaign merge DIR` merges a campaign directory (and refuses an
//!   incomplete one, naming the shards).
//! - `campaign submit` spreads a campaign over a batch system: `--engine slurm` writes
//!   `DIR/campaign.sbatch` (a job array, task K = shard K, running this executable by its
//!   absolute path) and `DIR/merge.sbatch`, submits them with `sbatch --parsable` (the merge
//!   with `--dependency=afterok:<array>`) and prints both job ids (`--dry-run`: prints the
//!   commands instead); `--engine kubernetes` writes an Indexed Job and a merge Job
//!   (`DIR/campaign-job.yaml`, `DIR/merge-job.yaml`; not applied); `--engine parallel` prints
//!   the GNU parallel command. `campaign status DIR` prints the done, missing and corrupt
//!   shards and exits with 4 ([`EXIT_INCOMPLETE`]) until all are done. The commands, the
//!   assumptions of each engine and what the Slurm test checks: `docs/running-at-scale.md`.
//!
//! # Exit status
//!
//! `0` on success; `2` for bad usage or input, found before any work (unknown option or
//! backend, a scenario or problem file that cannot be read or parsed — the message names the
//! key and line —, a bad value or one over a limit, an output directory that cannot be
//! written or holds files the command did not write); `1` when a run, a solve or writing the
//! output fails (for `solve`: also when the solver stops without converging); `3`
//! ([`EXIT_DEGRADED`]) when the command completed and wrote its output but the result is not
//! one to trust: a `run` in which every step applied a fallback plan (the first fallback's
//! cause is printed), a `campaign` (merge, replay) with a panic, a collision or a violation;
//! `4` ([`EXIT_INCOMPLETE`]) from `campaign status` while some shards are missing or corrupt.
//! Nothing is half-written: files are written atomically, and `reproduce` swaps its whole
//! directory in at the end.
//!
//! # Output directories
//!
//! Every command writes a marker file into its output directory (`.corridor-reproduce`,
//! `.corridor-compare`, `.corridor-run`, `.corridor-campaign`) listing the files it wrote.
//! `reproduce` and `compare` replace their directory only when it holds nothing else;
//! `run` and `campaign` add files to theirs but overwrite only files listed in the marker.
//! Otherwise they refuse before running and name the first other file. A campaign directory
//! is locked (`.corridor-campaign.lock`, holding the pid) while a campaign writes it; the
//! shard processes of `--jobs` die with their parent.
#![deny(missing_docs)]
// Only `child` (which makes shard processes die with their parent) needs `unsafe`.
#![deny(unsafe_code)]

mod bench_cmd;
mod campaign_cmd;
mod campaign_resume;
mod child;
mod compare_cmd;
mod kubernetes;
mod lock;
pub mod problem_file;
mod reproduce_cmd;
mod run_cmd;
pub mod sanity;
mod slurm;
mod solve_cmd;
mod submit_cmd;

use clap::{Parser, Subcommand, ValueEnum};
use corridor_backends::Backend;
use corridor_experiments::{ReproduceError, RunSetup};
use corridor_planner::{Deadline, Formulation};
use std::io::Write as _;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;

const ABOUT: &str = "Trajectory planning behind the Soroka & Lall API: nonlinear MPC on Ipopt.";
const LONG_ABOUT: &str = "Trajectory planning behind the Soroka & Lall API: nonlinear MPC on Ipopt.

Units throughout: metres, seconds, m/s, m/s², radians inside the planner (steering rates are \
reported in deg/s).

Exit status (docs/cli-exit-status.md):
  0  success.
  1  a run, a solve or writing the output failed (solve: the solver did not converge).
  2  bad usage or input, found before any work: an unknown option, backend or key, a file \
that cannot be read or parsed, a value out of range or over a limit, an output directory \
that cannot be written or holds files the command did not write.
  3  completed and written, but not a result to trust: a run in which every step applied a \
fallback plan (the first one's cause is printed); a campaign, merge or replay with a panic, \
a collision or a violation.
  4  campaign status: some shards of the campaign directory are missing or corrupt.";

/// The parsed command line of the `corridor` binary; run it with [`run`].
#[derive(Debug, Parser)]
#[command(name = "corridor", version, propagate_version = true, about = ABOUT, long_about = LONG_ABOUT)]
pub struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Run the paper's scenarios, write CSVs, summaries and figures, print the table.
    ///
    /// Writes a CSV trajectory per run, summary.json, summary.md and the figures (PNG + SVG)
    /// into DIR and prints the metrics table (Markdown) on stdout. The set: double lane change (10 m/s, 5 m corridor) for comfort weights
    /// a = 0.01, 0.1, 1, 10, 100; stop sign (4 m/s, detected 10 m ahead), following (4 m/s
    /// behind a car at 3.75 m/s) and obstacle (keep-out circle in the lane) at a = 1. Each with
    /// the `paper` and the `default` formulation.
    Reproduce {
        /// Output directory; replaced as a whole once everything is written (only if it is
        /// absent, empty, or a previous `reproduce` output).
        #[arg(long, value_name = "DIR", default_value = "out")]
        out: PathBuf,
        /// Solver backend.
        #[arg(long, value_name = "NAME", default_value = "ipopt")]
        backend: Backend,
        /// Cap every run's simulated time, in seconds (a quick look; the paper's results need
        /// the full durations: 12 s, 25 s, 40 s, 10 s).
        #[arg(long, value_name = "SECONDS", value_parser = parse_duration,
              allow_negative_numbers = true)]
        max_duration: Option<f64>,
        /// Vehicle: a preset (paper-car, sedan, sedan-wet, truck) or a vehicle TOML file
        /// (lengths in m, masses in kg, limits in m/s, m/s², rad). Default: the paper's car.
        #[arg(long, value_name = "NAME|FILE")]
        vehicle: Option<String>,
    },
    /// Run one scenario file in closed loop, write its CSV and summary, print its metrics.
    Run {
        /// Scenario file (TOML, the format of examples/scenarios/*.toml; lengths in m, speeds
        /// in m/s, times in s, angles in degrees).
        #[arg(value_name = "FILE.toml")]
        file: PathBuf,
        /// Comfort weight `a` of the paper's cost `J_accuracy + 1e3 J_speed + a (10 J_jerk +
        /// 10 J_accel + J_steering)` (dimensionless, ≥ 0; larger is smoother, less accurate).
        #[arg(long, value_name = "A", default_value_t = 1.0, value_parser = parse_comfort_weight,
              allow_negative_numbers = true)]
        comfort_weight: f64,
        /// Planner formulation: `paper` (section V literally) or `default` (fixes its
        /// closed-loop weaknesses).
        #[arg(long, value_enum, default_value_t = FormulationArg::Default)]
        formulation: FormulationArg,
        /// Solver backend (default `sqp`, full SQP: on the 1000-run campaign it falls back no
        /// more often than Ipopt at a tenth of the time per step; `ipopt` is the paper's toolchain).
        #[arg(long, value_name = "NAME", default_value = "sqp")]
        backend: Backend,
        /// Output directory for `<stem>.csv` and `<stem>.summary.json` (created if needed).
        #[arg(long, value_name = "DIR", default_value = "runs")]
        out: PathBuf,
        /// Vehicle: a preset (paper-car, sedan, sedan-wet, truck) or a vehicle TOML file
        /// (lengths in m, masses in kg, limits in m/s, m/s², rad). Default: the paper's car.
        #[arg(long, value_name = "NAME|FILE")]
        vehicle: Option<String>,
        /// The planner's per-step wall-clock deadline: `period` (the control period, 75 ms,
        /// as a planner in a vehicle has), `off` (no deadline: the run depends on the scenario
        /// alone, not on the machine's speed or load), or a budget in milliseconds. A step that
        /// runs out applies the fallback plan and is counted in `deadline_misses`.
        #[arg(long, value_name = "period|off|MS", default_value = "period",
              value_parser = parse_deadline, allow_negative_numbers = true)]
        deadline: Deadline,
        /// What the planner keeps in the corridor and clear of obstacles: `body` (the
        /// vehicle's outline; the scenario's obstacles at their own size, gaps bumper to
        /// bumper) or `reference-point` (the paper's convention: obstacles grown for the
        /// reference point by the scenario's `point_mass_radius_m`). Default: `reference-point`
        /// with `--formulation paper`, else `body`.
        #[arg(long, value_enum)]
        footprint: Option<FootprintArg>,
        /// How far ahead the planner looks, s, in 30 stages from the 0.075 s control period:
        /// 2.25 is the paper's uniform horizon (the default); longer gives a graded one, fine
        /// stages first (10 of 0.075 s), then growing to the lookahead.
        #[arg(long, value_name = "SECONDS", value_parser = parse_lookahead)]
        lookahead: Option<corridor_planner::Horizon>,
    },
    /// Solve one stored MPC problem (JSON) and print status, cost terms and KKT residuals.
    ///
    /// The file holds a corridor_mpc::ProblemData; the model is the kinematic bicycle with
    /// the paper's parameters. Prints status, iterations, solve time, objective, the five
    /// unweighted cost terms and the KKT residuals; exits with 1 if the solver stopped
    /// without converging.
    Solve {
        /// Problem file (JSON), e.g. from `cargo run -p corridor-nlp --example dlc_problem`.
        #[arg(value_name = "PROBLEM.json")]
        problem: PathBuf,
        /// Solver backend.
        #[arg(long, value_name = "NAME", default_value = "ipopt")]
        backend: Backend,
    },
    /// Measure per-step solve times, iterations and evaluation share, warm vs cold, and vs N.
    ///
    /// Runs the double lane change (a = 1, dt = 0.075 s) in closed loop in one process: warm
    /// starts (the planner as it is) and cold starts (previous solution forgotten before every
    /// step), R loops each, interleaved; then the first 4 s for N = 10, 20, 30, 50, 100, warm;
    /// then R warm loops through each scenario whose desired speed is out of reach (braking,
    /// stop-and-go and slow leads, straight and curved). Prints per-step solve time (median,
    /// p99, max; ms), the steps over the control period, iterations (median, mean), our
    /// evaluations' time per solve and share of the solve time, per evaluation kind, as
    /// Markdown. No deadline cuts a step short. Compare ratios within one run: machines are
    /// noisy.
    Bench {
        /// Solver backend.
        #[arg(long, value_name = "NAME", default_value = "ipopt")]
        backend: Backend,
        /// Planner formulation.
        #[arg(long, value_enum, default_value_t = FormulationArg::Default)]
        formulation: FormulationArg,
        /// Closed loops per mode and per horizon (statistics pool all their steps).
        #[arg(long, value_name = "R", default_value_t = 3, value_parser = parse_repeats)]
        repeats: usize,
        /// A quick look instead of a measurement: 1 s loops, N = 10 and 30 only.
        #[arg(long)]
        quick: bool,
        /// Also write the full report as JSON to this file (written atomically).
        #[arg(long, value_name = "FILE.json")]
        out: Option<PathBuf>,
    },
    /// Robustness campaign: random feasible scenarios, counted outcomes; shards, jobs, merge, replay.
    ///
    /// Runs N random scenarios, each generated feasible by construction from (seed, run index)
    /// alone: straight or curved roads (curvature bounded so the lateral acceleration at the
    /// desired speed is at most 2 m/s²), corridor widths 3–8 m, desired speeds 2–20 m/s,
    /// keep-out circles with a free band and swerve room, lead cars (constant speed, braking,
    /// stopping, stop-and-go, accelerating), stop signs; the plant's l_f, l_r off by up to
    /// ±30 %; measurement noise on the planner's state. Writes campaign.json and campaign.md
    /// into DIR: statuses, fallbacks, corridor violations > 1 cm, collisions, overshoots,
    /// deadline misses (with --deadline-ms), steps over dt, panics, worst cases with their
    /// replay commands.
    /// Exits with 3 if a run panicked, collided or violated a constraint (see --help).
    Campaign(CampaignArgs),
    /// Compare ipopt, sqp and sqp-rti on every paper scenario; write compare.json, compare.md, plots.
    ///
    /// Each paper scenario (default formulation, a = 1) is driven in closed loop by each backend:
    /// closed-loop metrics, per-step time (median, p99, max; ms) and iterations per step. At 20
    /// steps spread over Ipopt's run, the stored MPC problem is solved by every backend from the
    /// same guess and the objectives are compared with Ipopt's (relative difference). Overlay
    /// plots of path and speed per scenario (PNG + SVG). Prints the table (Markdown).
    Compare {
        /// Output directory; replaced as a whole once everything is written (only if it is
        /// absent, empty, or a previous `compare` output).
        #[arg(long, value_name = "DIR", default_value = "compare")]
        out: PathBuf,
        /// Cap every run's simulated time, in seconds (a quick look).
        #[arg(long, value_name = "SECONDS", value_parser = parse_duration,
              allow_negative_numbers = true)]
        max_duration: Option<f64>,
    },
}

/// The options of `corridor campaign`.
#[derive(Debug, clap::Args)]
#[command(args_conflicts_with_subcommands = true)]
struct CampaignArgs {
    #[command(subcommand)]
    merge: Option<CampaignCommand>,
    #[command(flatten)]
    spec: CampaignSpec,
    /// Output directory for campaign.json and campaign.md (created if needed).
    #[arg(long, value_name = "DIR", default_value = "campaign")]
    out: PathBuf,
    /// Run only shard K of N: the runs i with i % N == K (K counts from 0).
    #[arg(long, value_name = "K/N", conflicts_with = "jobs")]
    shard: Option<String>,
    /// Run J shards as separate processes (Ipopt solves are serialized within a process)
    /// into DIR/shards/, then merge them into DIR. Rerun into the same DIR to resume: shards
    /// whose report is complete are kept, missing or corrupt ones run again.
    #[arg(long, value_name = "J", value_parser = parse_jobs)]
    jobs: Option<usize>,
    /// Re-run one case (SEED:INDEX, as listed under the worst cases) and write its CSV,
    /// summary, case, scenario file and path figure into DIR.
    #[arg(long, value_name = "SEED:INDEX", conflicts_with_all = ["shard", "jobs"])]
    replay: Option<String>,
}

/// What defines a campaign's runs: the options `corridor campaign` and `corridor campaign
/// submit` share.
#[derive(Debug, clap::Args)]
struct CampaignSpec {
    /// Number of runs (indices 0..N), 1 to 1000000.
    #[arg(long, value_name = "N", default_value_t = 100, value_parser = parse_runs)]
    runs: u64,
    /// Campaign seed: run i is generated from (seed, i) alone.
    #[arg(long, value_name = "S", default_value_t = 1)]
    seed: u64,
    /// Solver backend (default `sqp`, full SQP: on the 1000-run campaign it falls back no
    /// more often than Ipopt at a tenth of the time per step; `ipopt` is the paper's toolchain).
    #[arg(long, value_name = "NAME", default_value = "sqp")]
    backend: Backend,
    /// Cap every run's simulated time, in seconds (generated: 8–15 s).
    #[arg(long, value_name = "SECONDS", value_parser = parse_duration,
          allow_negative_numbers = true)]
    max_duration: Option<f64>,
    /// The planner's car: `dry` (the paper car with a dry road's limits: lateral
    /// acceleration 4 m/s², steering rate 0.5 rad/s) or `paper` (section V's limits only).
    #[arg(long, value_name = "NAME", default_value = "dry", value_parser = parse_planner_car)]
    planner_car: String,
    /// Give the planner a per-step wall-clock deadline, in milliseconds (default: none). A
    /// step that runs out applies a fallback plan, so the counts then depend on the machine
    /// and its load and are no longer reproducible by seed; deadline misses are reported
    /// under `timing`.
    #[arg(long, value_name = "MS", value_parser = parse_deadline_ms,
          allow_negative_numbers = true)]
    deadline_ms: Option<f64>,
}

impl CampaignSpec {
    fn settings(&self) -> campaign_cmd::CampaignSettings<'_> {
        campaign_cmd::CampaignSettings {
            runs: self.runs,
            seed: self.seed,
            backend: self.backend,
            max_duration: self.max_duration,
            planner_car: &self.planner_car,
            deadline_ms: self.deadline_ms,
        }
    }
}

/// The options of `corridor campaign submit`.
#[derive(Debug, clap::Args)]
struct SubmitArgs {
    #[command(flatten)]
    spec: CampaignSpec,
    /// Where the shards run: `slurm` (a job array and a dependent merge job, submitted with
    /// sbatch), `kubernetes` (an Indexed Job manifest, written, not applied) or `parallel`
    /// (prints the GNU parallel command).
    #[arg(long, value_enum)]
    engine: submit_cmd::Engine,
    /// Number of shards (one array task, pod or parallel job each), 1 to the number of runs.
    #[arg(long, value_name = "N", value_parser = parse_shards)]
    shards: u64,
    /// The campaign directory (created if needed; on a file system every node sees): the
    /// manifest, the job scripts, DIR/shards/ and the merged campaign.json. Rerun the same
    /// command into the same DIR to resume: only missing or corrupt shards are submitted.
    #[arg(long, value_name = "DIR", default_value = "campaign")]
    out: PathBuf,
    /// Slurm partition of the jobs (default: the cluster's default partition).
    #[arg(long, value_name = "NAME", value_parser = submit_cmd::parse_partition)]
    partition: Option<String>,
    /// Slurm time limit of each shard task and of the merge job, in Slurm's format:
    /// MINUTES, MINUTES:SECONDS, HOURS:MINUTES:SECONDS, DAYS-HOURS[:MINUTES[:SECONDS]]
    /// (default: the partition's).
    #[arg(long, value_name = "TIME", value_parser = submit_cmd::parse_time_limit)]
    time_limit: Option<String>,
    /// Container image of the Kubernetes jobs: has `corridor` on its PATH and /bin/sh.
    #[arg(long, value_name = "IMAGE", default_value = "corridor:latest")]
    image: String,
    /// PersistentVolumeClaim holding the campaign directory in the Kubernetes jobs (mounted
    /// at /campaign; ReadWriteMany when the pods may land on several nodes).
    #[arg(long, value_name = "CLAIM", default_value = "corridor-campaign")]
    volume_claim: String,
    /// Write the job scripts and print the commands that would submit them, without running
    /// them.
    #[arg(long)]
    dry_run: bool,
}

fn parse_shards(text: &str) -> Result<u64, String> {
    use corridor_experiments::campaign::MAX_RUNS;
    match text.trim().parse::<u64>() {
        Ok(n) if (1..=MAX_RUNS).contains(&n) => Ok(n),
        Ok(n) => Err(format!("must be in 1..={MAX_RUNS} (MAX_RUNS), got {n}")),
        Err(_) => Err(format!("`{text}` is not a whole number")),
    }
}

fn parse_planner_car(text: &str) -> Result<String, String> {
    match corridor_experiments::campaign::PlannerCar::named(text.trim()) {
        Some(_) => Ok(text.trim().to_string()),
        None => Err(format!(
            "unknown planner car `{text}`; known: {}",
            corridor_experiments::campaign::PlannerCar::NAMES.join(", ")
        )),
    }
}

fn parse_deadline(text: &str) -> Result<Deadline, String> {
    match text.trim() {
        "period" => Ok(Deadline::ControlPeriod),
        "off" => Ok(Deadline::Off),
        ms => parse_deadline_ms(ms)
            .map(|ms| Deadline::Budget(Duration::from_secs_f64(ms / 1e3)))
            .map_err(|e| format!("`period`, `off` or a budget in milliseconds: {e}")),
    }
}

fn parse_lookahead(text: &str) -> Result<corridor_planner::Horizon, String> {
    let seconds = text
        .trim()
        .parse::<f64>()
        .map_err(|_| format!("`{text}` is not a number of seconds"))?;
    corridor_planner::Horizon::for_lookahead(seconds).map_err(|e| e.to_string())
}

fn parse_deadline_ms(text: &str) -> Result<f64, String> {
    match text.trim().parse::<f64>() {
        Ok(ms) if ms.is_finite() && ms > 0.0 && ms <= 1e6 => Ok(ms),
        Ok(ms) => Err(format!(
            "must be a positive number of milliseconds (at most 1e6), got {}",
            corridor_sim::output::human_number(ms)
        )),
        Err(_) => Err(format!("`{text}` is not a number")),
    }
}

#[derive(Debug, Subcommand)]
enum CampaignCommand {
    /// Combine shard directories (each with a campaign.json) into the whole campaign.
    ///
    /// Refuses shards of different campaigns (seed, runs, backend, duration cap, planner car,
    /// deadline, generator version), a run in two shards, and missing runs. One campaign
    /// directory (of `--jobs` or `submit`) merges its shards, and is refused, naming them,
    /// while any is missing or corrupt.
    Merge {
        /// Shard directories.
        #[arg(value_name = "DIR", required = true, num_args = 1..)]
        dirs: Vec<PathBuf>,
        /// Output directory for the merged campaign.json and campaign.md.
        #[arg(long, value_name = "DIR", default_value = "campaign")]
        out: PathBuf,
    },
    /// Spread a campaign over a batch system: Slurm (submitted), Kubernetes or GNU parallel.
    ///
    /// Records the campaign in DIR/campaign.manifest.json and runs shard K of N into
    /// DIR/shards/shard-K-of-N; the merge writes DIR/campaign.json. `--engine slurm` writes
    /// DIR/campaign.sbatch (a job array, task K = shard K) and DIR/merge.sbatch, submits both
    /// with `sbatch --parsable` (the merge with --dependency=afterok on the array) and prints
    /// the two job ids. Rerun into the same DIR to resume: shards whose report is complete
    /// are skipped. See docs/running-at-scale.md.
    Submit(Box<SubmitArgs>),
    /// Print which shards of a campaign directory are done, missing or corrupt.
    ///
    /// Exits with 0 when every shard is done, with 4 when some are missing or corrupt, and
    /// with 2 when DIR is not a campaign directory.
    Status {
        /// The campaign directory (of `campaign --jobs` or `campaign submit`).
        #[arg(value_name = "DIR")]
        dir: PathBuf,
    },
}

fn parse_runs(text: &str) -> Result<u64, String> {
    use corridor_experiments::campaign::MAX_RUNS;
    match text.trim().parse::<u64>() {
        Ok(n) if (1..=MAX_RUNS).contains(&n) => Ok(n),
        Ok(n) => Err(format!("must be in 1..={MAX_RUNS} (MAX_RUNS), got {n}")),
        Err(_) => Err(format!(
            "`{text}` is not a whole number in 1..={MAX_RUNS} (MAX_RUNS)"
        )),
    }
}

fn parse_jobs(text: &str) -> Result<usize, String> {
    match text.trim().parse::<usize>() {
        Ok(j) if (1..=256).contains(&j) => Ok(j),
        Ok(j) => Err(format!("must be in 1..=256, got {j}")),
        Err(_) => Err(format!("`{text}` is not a whole number")),
    }
}

/// The planner's footprint, as a command-line value.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
enum FootprintArg {
    /// The vehicle's body outline.
    Body,
    /// The reference point alone (the paper's convention).
    ReferencePoint,
}

impl From<FootprintArg> for corridor_planner::Footprint {
    fn from(f: FootprintArg) -> Self {
        match f {
            FootprintArg::Body => corridor_planner::Footprint::Body,
            FootprintArg::ReferencePoint => corridor_planner::Footprint::ReferencePoint,
        }
    }
}

/// The planner formulation, as a command-line value.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
enum FormulationArg {
    /// The paper's section V literally (for reproduction).
    Paper,
    /// The paper's problem with its closed-loop weaknesses fixed.
    Default,
}

impl From<FormulationArg> for Formulation {
    fn from(f: FormulationArg) -> Self {
        match f {
            FormulationArg::Paper => Formulation::Paper,
            FormulationArg::Default => Formulation::default(),
        }
    }
}

fn parse_comfort_weight(text: &str) -> Result<f64, String> {
    match text.trim().parse::<f64>() {
        Ok(a) if a.is_finite() && a >= 0.0 => Ok(a),
        Ok(a) => Err(format!(
            "must be a finite number ≥ 0, got {}",
            corridor_sim::output::human_number(a)
        )),
        Err(_) => Err(format!("`{text}` is not a number")),
    }
}

fn parse_repeats(text: &str) -> Result<usize, String> {
    match text.trim().parse::<usize>() {
        Ok(r) if (1..=1000).contains(&r) => Ok(r),
        Ok(r) => Err(format!("must be in 1..=1000, got {r}")),
        Err(_) => Err(format!("`{text}` is not a whole number")),
    }
}

fn parse_duration(text: &str) -> Result<f64, String> {
    match text.trim().parse::<f64>() {
        Ok(s) if s.is_finite() && s > 0.0 => Ok(s),
        Ok(s) => Err(format!(
            "must be a positive number of seconds, got {}",
            corridor_sim::output::human_number(s)
        )),
        Err(_) => Err(format!("`{text}` is not a number")),
    }
}

/// The vehicle `--vehicle` names (a preset or a file); a bad one is an input error.
fn load_vehicle(arg: &str) -> Result<corridor_models::VehicleConfig, CliError> {
    let vehicle = corridor_experiments::vehicles::load_vehicle(arg)
        .map_err(|e| CliError::Input(format!("--vehicle {arg}: {e}")))?;
    sanity::check_vehicle(&vehicle)?;
    Ok(vehicle)
}

/// Exit status of bad usage or input.
pub const EXIT_INPUT: u8 = 2;
/// Exit status of a run, solve or write that failed.
pub const EXIT_FAILED: u8 = 1;
/// Exit status of a command that completed and wrote its output, but whose result is not
/// one to trust: a `run` in which every step applied a fallback plan; a `campaign` (or
/// merge, or replay) with a panic, a collision or a violation.
pub const EXIT_DEGRADED: u8 = 3;
/// Exit status of `corridor campaign status` when some shards of the campaign directory are
/// missing or corrupt (the campaign is to be resumed, then merged).
pub const EXIT_INCOMPLETE: u8 = 4;

/// Why a command failed, and so its exit status.
#[derive(Debug)]
enum CliError {
    /// Bad usage or input: [`EXIT_INPUT`].
    Input(String),
    /// A run, a solve or writing failed: [`EXIT_FAILED`].
    Failed(String),
    /// Completed and written, but degraded: [`EXIT_DEGRADED`].
    Degraded(String),
    /// A campaign directory's shards are not all done: [`EXIT_INCOMPLETE`].
    Incomplete(String),
}

impl CliError {
    fn exit_code(&self) -> ExitCode {
        match self {
            CliError::Input(_) => ExitCode::from(EXIT_INPUT),
            CliError::Failed(_) => ExitCode::from(EXIT_FAILED),
            CliError::Degraded(_) => ExitCode::from(EXIT_DEGRADED),
            CliError::Incomplete(_) => ExitCode::from(EXIT_INCOMPLETE),
        }
    }

    fn message(&self) -> &str {
        match self {
            CliError::Input(m)
            | CliError::Failed(m)
            | CliError::Degraded(m)
            | CliError::Incomplete(m) => m,
        }
    }
}

/// An `--out` directory's error: a failed write is a failure, anything else bad input.
fn dir_error(e: corridor_experiments::output_dir::OutputDirError) -> CliError {
    match e {
        corridor_experiments::output_dir::OutputDirError::Io(e) => {
            CliError::Failed(format!("cannot write output: {e}"))
        }
        other => CliError::Input(format!("--out: {other}")),
    }
}

/// What a planner status label (`fallback-braking:infeasible`, …) means, for people.
fn explain_status(label: &str) -> &'static str {
    let reason = label.rsplit(':').next().unwrap_or(label);
    match reason {
        "infeasible" => {
            "the solver found the problem locally infeasible: is the start position inside an \
             obstacle, past a stop line or on the lead car, or the vehicle unable to move?"
        }
        "constraint-violation" => {
            "the solver's point violated a constraint beyond the tolerance and was refused"
        }
        "solver-error" => "the solver could not run, or its point could not be used",
        "maxiterations" => "the solver reached its iteration limit",
        "timelimit" => "the solver or the planner's deadline ran out of time",
        _ => "the solver stopped without a usable plan",
    }
}

impl From<ReproduceError> for CliError {
    fn from(e: ReproduceError) -> Self {
        if e.is_input_error() {
            CliError::Input(e.to_string())
        } else {
            CliError::Failed(e.to_string())
        }
    }
}

/// Writes `text` to stdout; a closed pipe (`corridor reproduce | head`) is not an error.
fn emit(text: &str) -> Result<(), CliError> {
    let mut out = std::io::stdout().lock();
    match out.write_all(text.as_bytes()).and_then(|()| out.flush()) {
        Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => {
            Err(CliError::Failed(format!("cannot write to stdout: {e}")))
        }
        _ => Ok(()),
    }
}

/// A progress bar on stderr counting control periods (hidden when stderr is not a terminal).
fn progress_bar(total_periods: usize) -> indicatif::ProgressBar {
    let bar = indicatif::ProgressBar::new(total_periods as u64);
    if let Ok(style) = indicatif::ProgressStyle::with_template(
        "{elapsed_precise} [{bar:30}] {pos}/{len} periods, eta {eta}  {msg}",
    ) {
        bar.set_style(style.progress_chars("=> "));
    }
    bar
}

/// Parses the process's command line and runs it: what the `corridor` binary does.
/// Usage errors print clap's message and exit with status 2 (`--help` and `--version` with 0).
pub fn main() -> ExitCode {
    run(Cli::parse())
}

/// Runs a parsed command line; errors are printed on stderr as `error: …`, and the exit
/// status says what kind they were (see the [crate docs](crate)).
pub fn run(cli: Cli) -> ExitCode {
    let result = match cli.command {
        Command::Reproduce {
            out,
            backend,
            max_duration,
            vehicle,
        } => reproduce_cmd::run(&out, backend, max_duration, vehicle.as_deref()),
        Command::Run {
            file,
            comfort_weight,
            formulation,
            backend,
            out,
            vehicle,
            deadline,
            footprint,
            lookahead,
        } => {
            let mut setup =
                RunSetup::reproducible(formulation.into(), comfort_weight).with_deadline(deadline);
            if let Some(f) = footprint {
                setup = setup.with_footprint(f.into());
            }
            if let Some(h) = lookahead {
                setup = setup.with_horizon(h);
            }
            run_cmd::run(&file, &setup, backend, &out, vehicle.as_deref())
        }
        Command::Solve { problem, backend } => solve_cmd::run(&problem, backend),
        Command::Bench {
            backend,
            formulation,
            repeats,
            quick,
            out,
        } => bench_cmd::run(backend, formulation.into(), repeats, quick, out.as_deref()),
        Command::Compare { out, max_duration } => compare_cmd::run(&out, max_duration),
        Command::Campaign(args) => match &args.merge {
            Some(CampaignCommand::Merge { dirs, out }) => campaign_cmd::merge_dirs(dirs, out),
            Some(CampaignCommand::Status { dir }) => campaign_resume::status(dir),
            Some(CampaignCommand::Submit(submit)) => submit_cmd::run(&submit_cmd::SubmitOptions {
                settings: submit.spec.settings(),
                engine: submit.engine,
                shards: submit.shards,
                out: &submit.out,
                partition: submit.partition.as_deref(),
                time_limit: submit.time_limit.as_deref(),
                image: &submit.image,
                volume_claim: &submit.volume_claim,
                dry_run: submit.dry_run,
            }),
            None => campaign_cmd::run(&campaign_cmd::CampaignOptions {
                settings: args.spec.settings(),
                out: &args.out,
                shard: args.shard.as_deref(),
                jobs: args.jobs,
                replay: args.replay.as_deref(),
            }),
        },
    };
    match result {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {}", e.message());
            e.exit_code()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::CommandFactory;

    #[test]
    fn the_command_line_is_consistent() {
        Cli::command().debug_assert();
    }

    #[test]
    fn values_are_checked() {
        assert_eq!(parse_comfort_weight("10"), Ok(10.0));
        assert!(parse_comfort_weight("-1").is_err());
        assert!(parse_comfort_weight("nan").is_err());
        assert!(parse_comfort_weight("x").is_err());
        assert!(parse_duration("0").is_err());
        assert_eq!(parse_duration("1.5"), Ok(1.5));
        assert_eq!(parse_repeats("3"), Ok(3));
        assert!(parse_repeats("0").is_err());
        assert!(parse_repeats("-1").is_err());
        assert!(parse_repeats("2.5").is_err());
        let err = Cli::try_parse_from(["corridor", "solve", "p.json", "--backend", "nonesuch"])
            .unwrap_err()
            .to_string();
        assert!(err.contains("nonesuch") && err.contains("ipopt"), "{err}");
        let cli = Cli::try_parse_from(["corridor", "solve", "p.json", "--backend", "sqp"]).unwrap();
        assert!(
            matches!(
                cli.command,
                Command::Solve {
                    backend: Backend::Sqp,
                    ..
                }
            ),
            "{cli:?}"
        );
    }
}

/// The README's examples, compiled and run as doctests.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeDoctests;
