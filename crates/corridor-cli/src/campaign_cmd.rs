//! `corridor campaign`: run, shard, spread over local processes, merge, replay.

use crate::campaign_resume;
use crate::lock::DirLock;
use crate::{dir_error, emit, progress_bar, CliError};
use corridor_backends::Backend;
use corridor_experiments::campaign::{
    merge, parse_replay, run_campaign, run_case, write_replay_chart, CampaignConfig, CampaignError,
    CampaignReport, Outcome, PlannerCar, Shard, Totals,
};
use corridor_experiments::campaign_dir::CampaignManifest;
use corridor_experiments::output_dir::OutputDir;
use corridor_sim::RunSummary;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode, Stdio};

/// File name of a campaign's (or a shard's) results in its directory.
pub(crate) const REPORT_JSON: &str = corridor_experiments::campaign_dir::REPORT_FILE;
/// File name of its Markdown summary.
pub(crate) const REPORT_MD: &str = "campaign.md";

fn input(e: CampaignError) -> CliError {
    CliError::Input(e.to_string())
}

/// Marker file of a campaign directory: lists what the campaign wrote there.
pub(crate) const MARKER: &str = ".corridor-campaign";

/// Opens (creating it if needed) and locks `out`, and checks that `names` may be written
/// there — before any run.
pub(crate) fn open_out(out: &Path, names: &[&str]) -> Result<(OutputDir, DirLock), CliError> {
    let dir = OutputDir::open(out, MARKER, "corridor campaign").map_err(dir_error)?;
    let lock = DirLock::acquire(out)?;
    for name in names {
        dir.claim(name).map_err(dir_error)?;
    }
    Ok((dir, lock))
}

fn write_report(report: &CampaignReport, out: &mut OutputDir) -> Result<(), CliError> {
    let json = report.to_json().map_err(CliError::Failed)?;
    out.write(REPORT_JSON, json.as_bytes()).map_err(dir_error)?;
    out.write(REPORT_MD, report.to_markdown().as_bytes())
        .map_err(dir_error)?;
    Ok(())
}

/// Exit status of a finished campaign: [`crate::EXIT_DEGRADED`] if any run panicked,
/// collided or violated a constraint.
fn finish(report: &CampaignReport, out: &Path) -> Result<ExitCode, CliError> {
    let mut text = report.to_markdown();
    let _ = writeln!(
        text,
        "\nwrote {} and {}",
        out.join(REPORT_JSON).display(),
        out.join(REPORT_MD).display()
    );
    emit(&text)?;
    let problems = problems(&report.totals);
    if !problems.is_empty() {
        return Err(CliError::Degraded(format!(
            "{} (see {})",
            problems.join(", "),
            out.join(REPORT_MD).display()
        )));
    }
    Ok(ExitCode::SUCCESS)
}

/// What makes a campaign's result degraded: panics, collisions, violations (counted runs).
fn problems(t: &Totals) -> Vec<String> {
    [
        (t.panics, "panicked"),
        (t.obstacle_collisions, "touched an obstacle"),
        (t.lead_collisions, "touched the lead car"),
        (t.corridor_violations, "left the corridor by more than 1 cm"),
        (
            t.keep_out_intrusions,
            "entered a keep-out region by more than 1 cm",
        ),
        (
            t.gap_violations,
            "came closer to the lead car than the gap by more than 1 cm",
        ),
        (t.stop_overshoots, "overshot a stop line by more than 1 cm"),
    ]
    .iter()
    .filter(|(n, _)| *n > 0)
    .map(|(n, what)| format!("{n} run(s) {what}"))
    .collect()
}

/// What defines a campaign's runs, as given on the command line.
pub(crate) struct CampaignSettings<'a> {
    pub runs: u64,
    pub seed: u64,
    pub backend: Backend,
    pub max_duration: Option<f64>,
    pub planner_car: &'a str,
    pub deadline_ms: Option<f64>,
}

impl CampaignSettings<'_> {
    /// The campaign these settings define.
    ///
    /// # Errors
    /// [`CliError::Input`] for an unknown planner car.
    pub(crate) fn config(&self) -> Result<CampaignConfig, CliError> {
        let mut config = CampaignConfig::new(self.seed, self.runs, self.backend.name());
        if let Some(cap) = self.max_duration {
            config = config.with_max_duration(cap);
        }
        let car = PlannerCar::named(self.planner_car).ok_or_else(|| {
            CliError::Input(format!(
                "unknown planner car `{}`; known: {}",
                self.planner_car,
                PlannerCar::NAMES.join(", ")
            ))
        })?;
        config = config.with_planner_car(car);
        if let Some(ms) = self.deadline_ms {
            config = config.with_deadline_ms(ms);
        }
        Ok(config)
    }
}

/// The options of `corridor campaign` (without its subcommands).
pub(crate) struct CampaignOptions<'a> {
    pub settings: CampaignSettings<'a>,
    pub out: &'a Path,
    pub shard: Option<&'a str>,
    pub jobs: Option<usize>,
    pub replay: Option<&'a str>,
}

pub(crate) fn run(o: &CampaignOptions<'_>) -> Result<ExitCode, CliError> {
    let config = o.settings.config()?;
    if let Some(reference) = o.replay {
        return replay(reference, &config, o.out);
    }
    if config.runs == 0 {
        return Err(CliError::Input("--runs must be at least 1".into()));
    }
    let shard = o.shard.map(Shard::parse).transpose().map_err(input)?;
    let (mut dir, _lock) = open_out(o.out, &[REPORT_JSON, REPORT_MD])?;
    match o.jobs {
        Some(jobs) if jobs > 1 => run_jobs(&config, jobs, &mut dir),
        _ => {
            let total = shard.map_or(config.runs, |sh| sh.len(config.runs));
            let total = usize::try_from(total).unwrap_or(usize::MAX);
            let bar = progress_bar(total);
            bar.set_message(format!("campaign seed {}, {}", config.seed, config.backend));
            let report = run_campaign(&config, shard, &mut |done, _| {
                bar.set_position(done as u64);
            });
            bar.finish_and_clear();
            let report = report.map_err(input)?;
            write_report(&report, &mut dir)?;
            finish(&report, o.out)
        }
    }
}

/// Runs `jobs` shards as child processes of this executable, then merges them into `out`.
///
/// `out` becomes a campaign directory (see [`corridor_experiments::campaign_dir`]): shards
/// whose report is already complete are kept, and only missing or corrupt ones run. The
/// children die with this process (see [`crate::child`]), so a killed campaign leaves no
/// shard running.
fn run_jobs(
    config: &CampaignConfig,
    jobs: usize,
    dir: &mut OutputDir,
) -> Result<ExitCode, CliError> {
    let out = dir.path().to_path_buf();
    let exe = std::env::current_exe()
        .map_err(|e| CliError::Failed(format!("cannot find this executable: {e}")))?;
    let jobs = jobs
        .min(usize::try_from(config.runs).unwrap_or(usize::MAX))
        .max(1);
    let manifest =
        CampaignManifest::new(config.clone(), jobs as u64).map_err(campaign_resume::dir_input)?;
    let status = campaign_resume::prepare(dir, &manifest)?;
    let args = campaign_resume::campaign_args(config)?;
    let mut children = Vec::new();
    for k in status.pending() {
        let mut cmd = Command::new(&exe);
        cmd.arg("campaign")
            .args(&args)
            .arg("--shard")
            .arg(format!("{k}/{jobs}"))
            .arg("--out")
            .arg(out.join(manifest.shard_dir(k)));
        cmd.stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::piped());
        crate::child::die_with_parent(&mut cmd);
        let child = cmd
            .spawn()
            .map_err(|e| CliError::Failed(format!("cannot start shard {k}/{jobs}: {e}")))?;
        children.push((k, child));
    }
    let mut failures = Vec::new();
    for (k, child) in children {
        match child.wait_with_output() {
            Ok(output) if output.status.success() => {}
            // 3: the shard wrote its report, with panics or violations the merge counts.
            Ok(output) if output.status.code() == Some(i32::from(crate::EXIT_DEGRADED)) => {}
            Ok(output) => failures.push(format!(
                "shard {k}/{jobs} exited with {}: {}",
                output.status,
                String::from_utf8_lossy(&output.stderr).trim()
            )),
            Err(e) => failures.push(format!("shard {k}/{jobs}: {e}")),
        }
    }
    // A shard without a complete report is a failure of the whole campaign.
    let reports = match campaign_resume::complete_reports(&out, &manifest) {
        Ok(r) => r,
        Err(_) if !failures.is_empty() => return Err(CliError::Failed(failures.join("\n"))),
        Err(e) => return Err(e),
    };
    let report = merge(reports).map_err(|e| CliError::Failed(e.to_string()))?;
    write_report(&report, dir)?;
    finish(&report, &out)
}

fn read_reports(dirs: &[PathBuf]) -> Result<Vec<CampaignReport>, CliError> {
    dirs.iter()
        .map(|dir| {
            let path = dir.join(REPORT_JSON);
            let text = std::fs::read_to_string(&path)
                .map_err(|e| CliError::Input(format!("cannot read {}: {e}", path.display())))?;
            CampaignReport::from_json(&text)
                .map_err(|e| CliError::Input(format!("{}: {e}", path.display())))
        })
        .collect()
}

/// `corridor campaign merge DIR... [--out DIR]`.
///
/// One campaign directory (with a manifest) merges its shards, and is refused while any is
/// missing or corrupt.
pub(crate) fn merge_dirs(dirs: &[PathBuf], out: &Path) -> Result<ExitCode, CliError> {
    let manifest = match dirs {
        [dir] => CampaignManifest::read(dir).map_err(campaign_resume::dir_input)?,
        _ => None,
    };
    let reports = match (&manifest, dirs) {
        (Some(m), [dir]) => campaign_resume::complete_reports(dir, m)?,
        _ => read_reports(dirs)?,
    };
    let report = merge(reports).map_err(input)?;
    let (mut dir, _lock) = open_out(out, &[REPORT_JSON, REPORT_MD])?;
    write_report(&report, &mut dir)?;
    finish(&report, out)
}

/// `corridor campaign --replay SEED:INDEX`: re-runs one case and writes its CSV, summary,
/// case, scenario and path figure into `out`.
fn replay(reference: &str, config: &CampaignConfig, out: &Path) -> Result<ExitCode, CliError> {
    let (seed, index) = parse_replay(reference).map_err(input)?;
    let config = CampaignConfig {
        seed,
        ..config.clone()
    };
    let case = config.case(index);
    let world = case
        .scenario
        .world()
        .map_err(|e| CliError::Failed(format!("generated scenario {seed}:{index}: {e}")))?;
    let stem = format!("replay_{seed}_{index}");
    let names: Vec<String> = [
        ".case.json",
        ".result.json",
        ".toml",
        ".csv",
        ".summary.json",
        "_path.png",
        "_path.svg",
    ]
    .iter()
    .map(|suffix| format!("{stem}{suffix}"))
    .collect();
    let names: Vec<&str> = names.iter().map(String::as_str).collect();
    let (mut dir, _lock) = open_out(out, &names)?;
    let (record, result) = run_case(&case, &config.backend, config.deadline_ms);
    let mut written = Vec::new();
    let mut put = |name: String, contents: String| -> Result<(), CliError> {
        let path = dir.write(&name, contents.as_bytes()).map_err(dir_error)?;
        written.push(path.display().to_string());
        Ok(())
    };
    let case_json = serde_json::to_string_pretty(&case)
        .map_err(|e| CliError::Failed(format!("cannot encode the case: {e}")))?;
    put(format!("{stem}.case.json"), case_json)?;
    let result_json = serde_json::to_string_pretty(&result)
        .map_err(|e| CliError::Failed(format!("cannot encode the result: {e}")))?;
    put(format!("{stem}.result.json"), result_json)?;
    if let Ok(toml) = toml_of(&case) {
        put(format!("{stem}.toml"), toml)?;
    }
    if let Some(record) = &record {
        put(format!("{stem}.csv"), record.to_csv())?;
        let summary = serde_json::to_string_pretty(&RunSummary::from(record))
            .map_err(|e| CliError::Failed(format!("cannot encode the summary: {e}")))?;
        put(format!("{stem}.summary.json"), summary)?;
        let base = out.join(format!("{stem}_path"));
        for ext in ["png", "svg"] {
            dir.record(&format!("{stem}_path.{ext}"))
                .map_err(dir_error)?;
        }
        match write_replay_chart(&case, &world, record, &base) {
            Ok(()) => written.push(format!("{}.{{png,svg}}", base.display())),
            Err(e) => eprintln!("warning: no figure: {e}"),
        }
    }
    let mut text = String::new();
    let _ = writeln!(
        text,
        "campaign run {seed}:{index} ({:?}), backend {}, {} steps: {}",
        case.event,
        config.backend,
        result.steps,
        result.verdict()
    );
    let _ = writeln!(
        text,
        "  v_des {:.2} m/s, width {:.2} m, radius {}, plant l_f x{:.3}, l_r x{:.3}",
        result.desired_speed_mps,
        result.width_m,
        result
            .radius_m
            .map_or_else(|| "straight".to_string(), |r| format!("{r:.1} m")),
        result.l_f_ratio,
        result.l_r_ratio
    );
    let _ = writeln!(
        text,
        "  max corridor violation {:.4} m, keep-out intrusion {:.4} m, gap shortfall {:.4} m, stop overshoot {:.4} m, fallbacks {}",
        result.max_corridor_violation_m,
        result.max_keep_out_intrusion_m,
        result.max_gap_shortfall_m,
        result.stop_overshoot_m,
        result.fallbacks
    );
    let statuses: Vec<String> = result
        .status_counts
        .iter()
        .map(|(k, v)| format!("{k} {v}"))
        .collect();
    let _ = writeln!(text, "  statuses: {}", statuses.join(", "));
    let _ = writeln!(text, "wrote {}", written.join(", "));
    emit(&text)?;
    match result.outcome {
        Outcome::Panic { message } => {
            Err(CliError::Degraded(format!("the run panicked: {message}")))
        }
        _ => {
            let problems = problems(&Totals::of(std::slice::from_ref(&result)));
            if problems.is_empty() {
                Ok(ExitCode::SUCCESS)
            } else {
                Err(CliError::Degraded(format!(
                    "the replayed run: {}",
                    problems.join(", ")
                )))
            }
        }
    }
}

/// The case's scenario as a scenario file (for `corridor run`; without the plant mismatch
/// and the noise, which only the campaign applies).
fn toml_of(case: &corridor_experiments::campaign::CampaignCase) -> Result<String, String> {
    let body = toml::to_string(&case.scenario).map_err(|e| e.to_string())?;
    Ok(format!(
        "# Campaign run {}:{} as a scenario file. `corridor run` drives it without the\n\
         # campaign's plant mismatch (l_f {:.4} m, l_r {:.4} m) and measurement noise, and\n\
         # with its own vehicle (the campaign's planner car: lateral acceleration {:?} m/s²,\n\
         # steering rate {:?} rad/s).\n{body}",
        case.seed,
        case.index,
        case.plant_l_f_m,
        case.plant_l_r_m,
        case.planner_car.limits.lateral_accel_max_mps2,
        case.planner_car.limits.steer_rate_max_radps
    ))
}
