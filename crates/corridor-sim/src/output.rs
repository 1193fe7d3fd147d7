//! Run records and what is written about them: a CSV trajectory per run, `summary.json`
//! and `summary.md`.

use crate::metrics::{Metrics, StepRecord};
use corridor_api::State;
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;
use std::io::Write as _;
use std::path::{Path, PathBuf};

/// A number as people read it in a message: as written when that is short (`0.075`, `12`,
/// `-3.5`), in scientific notation when not (`1e300`, not 301 digits; `1.5e-12`).
pub fn human_number(v: f64) -> String {
    let plain = format!("{v}");
    if plain.len() <= 12 {
        plain
    } else {
        format!("{v:e}")
    }
}

/// The file-name stem of a run, known before it runs: `<scenario>_<formulation>_a<weight>`
/// (`/` and spaces replaced by `-`); [`RunRecord::stem`].
pub fn run_stem(scenario: &str, formulation: &str, comfort_weight: f64) -> String {
    format!("{scenario}_{formulation}_a{comfort_weight}").replace(['/', ' '], "-")
}

/// Everything one closed-loop run produced.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunRecord {
    /// Scenario name.
    pub scenario: String,
    /// Planner formulation (`paper` or `default`).
    pub formulation: String,
    /// Comfort weight `a` of the paper's cost.
    pub comfort_weight: f64,
    /// Backend name (`ipopt`, …).
    pub backend: String,
    /// Control period, s.
    pub dt: f64,
    /// The planner's per-step wall-clock budget, ms; `None` when it had none (the run then
    /// depends on its inputs alone, not on the machine's speed).
    #[serde(default)]
    pub deadline_ms: Option<f64>,
    /// What the planner kept in the corridor and clear of obstacles, and what the metrics
    /// measure: `body` (the vehicle's outline) or `reference-point` (the paper's convention:
    /// obstacles grown for the reference point by the scenario).
    #[serde(default = "reference_point")]
    pub footprint: String,
    /// How far ahead the planner looked, s (`t_N` of its horizon; the paper's: 2.25).
    #[serde(default = "paper_lookahead")]
    pub lookahead_s: f64,
    /// One record per control period.
    pub steps: Vec<StepRecord>,
    /// Plant state after the last period.
    pub final_state: State,
    /// Metrics of the run.
    pub metrics: Metrics,
}

fn paper_lookahead() -> f64 {
    corridor_planner::Horizon::default().lookahead_s()
}

fn reference_point() -> String {
    corridor_planner::Footprint::ReferencePoint
        .name()
        .to_string()
}

impl RunRecord {
    /// A file-name stem for this run: `<scenario>_<formulation>_a<weight>`.
    pub fn stem(&self) -> String {
        run_stem(&self.scenario, &self.formulation, self.comfort_weight)
    }

    /// The first step that applied a fallback plan, if any.
    pub fn first_fallback(&self) -> Option<&StepRecord> {
        self.steps.iter().find(|s| s.fallback)
    }

    /// Whether every step applied a fallback plan (and there was at least one step): the
    /// planner never delivered a plan of its own.
    pub fn all_fell_back(&self) -> bool {
        !self.steps.is_empty() && self.steps.iter().all(|s| s.fallback)
    }

    /// The trajectory as CSV: one row per control period and a last row with the final state.
    pub fn to_csv(&self) -> String {
        let mut s = String::from(
            "t_s,x_m,y_m,psi_rad,v_mps,accel_mps2,steer_rad,desired_speed_mps,lateral_error_m,solve_time_ms,iterations,status,fallback\n",
        );
        for r in &self.steps {
            let z = r.state;
            let _ = writeln!(
                s,
                "{:.4},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{:.4},{},{},{}",
                r.t,
                z.x,
                z.y,
                z.psi,
                z.v,
                r.control.accel,
                r.control.steer,
                r.desired_speed,
                r.lateral_error_m,
                r.solve_time_ms,
                r.iterations,
                r.status,
                r.fallback
            );
        }
        if let Some(last) = self.steps.last() {
            let z = self.final_state;
            let _ = writeln!(
                s,
                "{:.4},{:.6},{:.6},{:.6},{:.6},,,,,,,,",
                last.t + self.dt,
                z.x,
                z.y,
                z.psi,
                z.v
            );
        }
        s
    }
}

/// One line of `summary.json`: the run's labels and its metrics.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunSummary {
    /// Scenario name.
    pub scenario: String,
    /// Planner formulation.
    pub formulation: String,
    /// Comfort weight `a`.
    pub comfort_weight: f64,
    /// Backend name.
    pub backend: String,
    /// The planner's per-step budget, ms (`None`: no deadline).
    #[serde(default)]
    pub deadline_ms: Option<f64>,
    /// What the planner kept in place and the metrics measure (see [`RunRecord::footprint`]).
    #[serde(default = "reference_point")]
    pub footprint: String,
    /// How far ahead the planner looked, s (see [`RunRecord::lookahead_s`]).
    #[serde(default = "paper_lookahead")]
    pub lookahead_s: f64,
    /// The metrics.
    #[serde(flatten)]
    pub metrics: Metrics,
}

impl From<&RunRecord> for RunSummary {
    fn from(r: &RunRecord) -> Self {
        Self {
            scenario: r.scenario.clone(),
            formulation: r.formulation.clone(),
            comfort_weight: r.comfort_weight,
            backend: r.backend.clone(),
            deadline_ms: r.deadline_ms,
            footprint: r.footprint.clone(),
            lookahead_s: r.lookahead_s,
            metrics: r.metrics.clone(),
        }
    }
}

fn opt(v: Option<f64>, digits: usize) -> String {
    v.map_or_else(|| "–".to_string(), |v| format!("{v:.digits$}"))
}

/// The metrics table (Markdown) of a set of runs.
pub fn summary_markdown(runs: &[RunSummary]) -> String {
    let mut s = String::from(
        "| scenario | formulation | a | backend | footprint | lookahead (s) | max lat. err (m) | rms lat. err (m) | max abs a (m/s²) | max jerk (m/s³) | max steer rate (deg/s) | corridor viol. (m) | min gap (m) | stop overshoot (m) | final v (m/s) | min obstacle clearance (m) | solve ms median / p99 / max | iters (median) | statuses | fallbacks |\n",
    );
    s.push_str(
        "|---|---|---:|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|---:|---|---:|\n",
    );
    for r in runs {
        let m = &r.metrics;
        let statuses: Vec<String> = m
            .status_counts
            .iter()
            .map(|(k, v)| format!("{k} {v}"))
            .collect();
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {:.2} | {:.3} | {:.3} | {:.2} | {:.1} | {:.1} | {:.3} | {} | {} | {:.3} | {} | {:.2} / {:.2} / {:.2} | {} | {} | {} |",
            r.scenario,
            r.formulation,
            r.comfort_weight,
            r.backend,
            r.footprint,
            r.lookahead_s,
            m.max_lateral_error_m,
            m.rms_lateral_error_m,
            m.max_abs_accel_mps2,
            m.max_abs_jerk_mps3,
            m.max_steering_rate_deg_s,
            m.max_corridor_violation_m,
            opt(m.min_gap_m, 3),
            opt(m.stop_overshoot_m, 3),
            m.final_speed_mps,
            opt(m.min_obstacle_clearance_m, 3),
            m.solve_time_ms.median,
            m.solve_time_ms.p99,
            m.solve_time_ms.max,
            m.iterations_median,
            statuses.join(", "),
            m.fallbacks
        );
    }
    s
}

/// Writes `contents` to `path` atomically: a temporary file in the same directory, renamed
/// into place, so a failure never leaves a half-written file.
///
/// The temporary gets a random name and is created exclusively (`O_CREAT | O_EXCL`, and
/// `O_NOFOLLOW` on unix), so a file or symlink planted under any name in the directory is
/// never written through; the rename replaces a symlink at `path` itself, never its target.
///
/// # Errors
/// The I/O error, with the path in its message.
pub fn write_atomic(path: &Path, contents: &[u8]) -> std::io::Result<()> {
    let dir = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let with_path =
        |e: std::io::Error| std::io::Error::new(e.kind(), format!("{}: {e}", path.display()));
    let (tmp, mut file) = create_temporary(dir, &name).map_err(with_path)?;
    let result = (|| {
        file.write_all(contents)?;
        file.sync_all()?;
        drop(file);
        std::fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result.map_err(with_path)
}

/// How many random names [`create_temporary`] tries before giving up (a clash is a planted
/// file or a 1-in-2⁶⁴ coincidence; several in a row mean something is wrong).
const TEMPORARY_ATTEMPTS: usize = 16;

/// Creates a fresh temporary file `.<name>.tmp-<random>` in `dir`, exclusively.
fn create_temporary(dir: &Path, name: &str) -> std::io::Result<(PathBuf, std::fs::File)> {
    let mut last = None;
    for _ in 0..TEMPORARY_ATTEMPTS {
        let tmp = dir.join(format!(".{name}.tmp-{:016x}", random_u64()));
        let mut options = std::fs::OpenOptions::new();
        options.write(true).create_new(true);
        #[cfg(unix)]
        {
            use std::os::unix::fs::OpenOptionsExt as _;
            options.custom_flags(libc::O_NOFOLLOW).mode(0o644);
        }
        match options.open(&tmp) {
            Ok(file) => return Ok((tmp, file)),
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => last = Some(e),
            Err(e) => return Err(e),
        }
    }
    Err(last.unwrap_or_else(|| std::io::Error::other("no temporary name is free")))
}

/// A random number for temporary names: std's per-process random hash keys over the
/// process id, the time and a counter (unpredictable from outside the process).
pub fn random_u64() -> u64 {
    use std::hash::{BuildHasher as _, Hasher as _};
    use std::sync::atomic::{AtomicU64, Ordering};
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let mut h = std::collections::hash_map::RandomState::new().build_hasher();
    h.write_u64(COUNTER.fetch_add(1, Ordering::Relaxed));
    h.write_u32(std::process::id());
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos());
    h.write_u128(nanos);
    h.finish()
}

#[cfg(test)]
mod tests {
    use super::*;
    use corridor_api::Control;

    fn record() -> RunRecord {
        let step = StepRecord {
            t: 0.0,
            state: State::new(0.0, 0.1, 0.0, 4.0),
            control: Control::new(-0.5, 0.01),
            desired_speed: 4.0,
            lateral_error_m: 0.1,
            solve_time_ms: 1.5,
            iterations: 4,
            status: "solved".into(),
            fallback: false,
            deadline_missed: false,
        };
        let mut metrics = Metrics::default();
        metrics.status_counts.insert("solved".into(), 1);
        metrics.min_gap_m = Some(8.25);
        RunRecord {
            scenario: "following".into(),
            formulation: "default".into(),
            comfort_weight: 1.0,
            backend: "ipopt".into(),
            dt: 0.075,
            deadline_ms: None,
            footprint: "reference-point".into(),
            lookahead_s: 2.25,
            steps: vec![step],
            final_state: State::new(0.3, 0.1, 0.0, 3.96),
            metrics,
        }
    }

    #[test]
    fn csv_has_one_row_per_period_plus_the_final_state() {
        let csv = record().to_csv();
        let lines: Vec<_> = csv.lines().collect();
        assert_eq!(lines.len(), 3);
        assert_eq!(lines[0].split(',').count(), lines[1].split(',').count());
        assert_eq!(lines[0].split(',').count(), lines[2].split(',').count());
        assert!(lines[2].starts_with("0.0750,0.300000"));
    }

    #[test]
    fn summary_json_flattens_metrics_and_markdown_has_a_row_per_run() {
        let r = record();
        let json = serde_json::to_value(vec![RunSummary::from(&r)]).unwrap();
        assert_eq!(json[0]["scenario"], "following");
        assert_eq!(json[0]["min_gap_m"], 8.25);
        assert!(json[0]["solve_time_ms"]["median"].is_number());
        let md = summary_markdown(&[RunSummary::from(&r)]);
        assert_eq!(md.lines().count(), 3);
        assert!(md.contains("| following | default | 1 | ipopt |"));
        assert!(md.contains("8.250"));
    }

    #[test]
    fn atomic_write_replaces_the_file() {
        let path = std::env::temp_dir().join(format!("corridor-atomic-{}.txt", std::process::id()));
        write_atomic(&path, b"one").unwrap();
        write_atomic(&path, b"two").unwrap();
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "two");
        std::fs::remove_file(&path).unwrap();
        assert!(write_atomic(Path::new("/nonexistent-dir/x.txt"), b"x").is_err());
    }

    #[cfg(unix)]
    #[test]
    fn atomic_write_never_follows_a_planted_symlink() {
        let dir = std::env::temp_dir().join(format!("corridor-atomic-link-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let victim = dir.join("victim.txt");
        std::fs::write(&victim, "precious").unwrap();
        // At the old predictable temporary name and at the final name.
        let pid = std::process::id();
        std::os::unix::fs::symlink(&victim, dir.join(format!(".out.txt.tmp-{pid}"))).unwrap();
        std::os::unix::fs::symlink(&victim, dir.join("out.txt")).unwrap();
        write_atomic(&dir.join("out.txt"), b"new").unwrap();
        assert_eq!(std::fs::read_to_string(&victim).unwrap(), "precious");
        let meta = std::fs::symlink_metadata(dir.join("out.txt")).unwrap();
        assert!(meta.is_file(), "the symlink itself was replaced");
        assert_eq!(std::fs::read_to_string(dir.join("out.txt")).unwrap(), "new");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn numbers_in_messages_are_short() {
        assert_eq!(human_number(0.075), "0.075");
        assert_eq!(human_number(-12.0), "-12");
        assert_eq!(human_number(1e300), "1e300");
        assert_eq!(human_number(1e-300), "1e-300");
        assert_eq!(human_number(f64::NAN), "NaN");
        assert_eq!(human_number(f64::INFINITY), "inf");
        assert!(human_number(f64::MAX).len() < 30);
    }

    #[test]
    fn temporary_names_are_random_and_exclusive() {
        let dir = std::env::temp_dir().join(format!("corridor-atomic-tmp-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let (a, _fa) = create_temporary(&dir, "x").unwrap();
        let (b, _fb) = create_temporary(&dir, "x").unwrap();
        assert_ne!(a, b);
        assert_ne!(random_u64(), random_u64());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
