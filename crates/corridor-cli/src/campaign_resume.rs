//! Resuming a campaign spread over shards (`--jobs`, `submit`): the campaign directory's
//! manifest is checked (the same campaign resumes; another one is refused over existing
//! results) and written, corrupt shard reports are cleared, and `corridor campaign status`
//! prints the shards' states.

use crate::campaign_cmd::{MARKER, REPORT_JSON};
use crate::{dir_error, emit, CliError};
use corridor_experiments::campaign::{CampaignConfig, CampaignReport};
use corridor_experiments::campaign_dir::{
    CampaignDirError, CampaignManifest, CampaignStatus, ShardState, MANIFEST_FILE,
};
use corridor_experiments::output_dir::OutputDir;
use std::fmt::Write as _;
use std::path::Path;
use std::process::ExitCode;

/// How many shards a message lists by index before it says "…".
const LISTED: usize = 10;

/// A campaign directory's error: all of them are about the input (the directory or the
/// parameters).
pub(crate) fn dir_input(e: CampaignDirError) -> CliError {
    CliError::Input(e.to_string())
}

/// Checks `manifest` against what `dir` records, writes it, and clears the reports of corrupt
/// shards (only reports a campaign wrote); returns the shards' states.
///
/// # Errors
/// [`CliError::Input`] when `dir` holds another campaign's results (naming the differing
/// parameter), a bad manifest, or a corrupt report the campaign did not write.
pub(crate) fn prepare(
    dir: &mut OutputDir,
    manifest: &CampaignManifest,
) -> Result<CampaignStatus, CliError> {
    dir.claim(MANIFEST_FILE).map_err(dir_error)?;
    let recorded = CampaignManifest::read(dir.path()).map_err(dir_input)?;
    if let Some(note) = manifest
        .check_against(dir.path(), recorded.as_ref())
        .map_err(dir_input)?
    {
        eprintln!("warning: {note}");
    }
    let json = manifest.to_json().map_err(CliError::Failed)?;
    dir.write(MANIFEST_FILE, json.as_bytes())
        .map_err(dir_error)?;
    let status = manifest.status(dir.path());
    for shard in status.corrupt() {
        let shard_dir = dir.path().join(manifest.shard_dir(shard.index));
        OutputDir::open(&shard_dir, MARKER, "corridor campaign")
            .and_then(|d| d.claim(REPORT_JSON))
            .map_err(dir_error)?;
        if let ShardState::Corrupt { reason } = &shard.state {
            eprintln!(
                "note: shard {}/{} runs again: {} {reason}",
                shard.index,
                manifest.shards,
                shard.path.display()
            );
        }
        match std::fs::remove_file(&shard.path) {
            Err(e) if e.kind() != std::io::ErrorKind::NotFound => {
                return Err(CliError::Failed(format!(
                    "cannot clear {}: {e}",
                    shard.path.display()
                )))
            }
            _ => {}
        }
    }
    Ok(status)
}

/// The options of `corridor campaign` that define `config`'s runs (without `--shard` and
/// `--out`): what a shard's command line repeats.
///
/// # Errors
/// [`CliError::Failed`] for a planner car without a name.
pub(crate) fn campaign_args(config: &CampaignConfig) -> Result<Vec<String>, CliError> {
    let mut args: Vec<String> = [
        "--runs",
        &config.runs.to_string(),
        "--seed",
        &config.seed.to_string(),
        "--backend",
        &config.backend,
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    if let Some(cap) = config.max_duration_s {
        args.extend(["--max-duration".to_string(), cap.to_string()]);
    }
    if let Some(ms) = config.deadline_ms {
        args.extend(["--deadline-ms".to_string(), ms.to_string()]);
    }
    let car = config.planner_car.name().ok_or_else(|| {
        CliError::Failed("the campaign's planner car has no name to pass to a shard".into())
    })?;
    args.extend(["--planner-car".to_string(), car.to_string()]);
    Ok(args)
}

/// The shards still to run, as a short list: `missing shards 1, 3; corrupt shard 2 (why)`.
fn describe_pending(manifest: &CampaignManifest, status: &CampaignStatus) -> String {
    let list = |indices: Vec<u64>| {
        let mut text: Vec<String> = indices.iter().take(LISTED).map(u64::to_string).collect();
        if indices.len() > LISTED {
            text.push(format!("… ({} in all)", indices.len()));
        }
        text.join(", ")
    };
    let mut parts = Vec::new();
    let missing: Vec<u64> = status.missing().map(|s| s.index).collect();
    if !missing.is_empty() {
        parts.push(format!(
            "missing shard(s) {} of {}",
            list(missing),
            manifest.shards
        ));
    }
    let corrupt: Vec<u64> = status.corrupt().map(|s| s.index).collect();
    if let Some(first) = status.corrupt().next() {
        let reason = match &first.state {
            ShardState::Corrupt { reason } => reason.as_str(),
            _ => "",
        };
        parts.push(format!(
            "corrupt shard(s) {} (first: {} {reason})",
            list(corrupt),
            first.path.display()
        ));
    }
    parts.join("; ")
}

/// The shard reports of campaign directory `dir`, all of them.
///
/// # Errors
/// [`CliError::Input`] naming the missing and corrupt shards while any is.
pub(crate) fn complete_reports(
    dir: &Path,
    manifest: &CampaignManifest,
) -> Result<Vec<CampaignReport>, CliError> {
    let status = manifest.status(dir);
    if !status.is_complete() {
        return Err(CliError::Input(format!(
            "campaign {} is incomplete: {}; resume it by rerunning the campaign into it (see \
             `corridor campaign status {}`)",
            dir.display(),
            describe_pending(manifest, &status),
            dir.display()
        )));
    }
    status
        .shards
        .iter()
        .map(|s| {
            let text = std::fs::read_to_string(&s.path)
                .map_err(|e| CliError::Input(format!("cannot read {}: {e}", s.path.display())))?;
            CampaignReport::from_json(&text)
                .map_err(|e| CliError::Input(format!("{}: {e}", s.path.display())))
        })
        .collect()
}

/// `corridor campaign status DIR`: the campaign, its shards' states, and whether the merged
/// report is there. [`crate::EXIT_INCOMPLETE`] unless every shard is done.
pub(crate) fn status(dir: &Path) -> Result<ExitCode, CliError> {
    let manifest = CampaignManifest::read_required(dir).map_err(dir_input)?;
    let status = manifest.status(dir);
    let c = &manifest.config;
    let mut text = String::new();
    let _ = writeln!(
        text,
        "campaign {}: seed {}, {} runs, backend {}, {} shards",
        dir.display(),
        c.seed,
        c.runs,
        c.backend,
        manifest.shards
    );
    let _ = writeln!(
        text,
        "done {}, missing {}, corrupt {} (of {})",
        status.done().count(),
        status.missing().count(),
        status.corrupt().count(),
        manifest.shards
    );
    for shard in status.corrupt() {
        if let ShardState::Corrupt { reason } = &shard.state {
            let _ = writeln!(
                text,
                "  corrupt shard {}: {} {reason}",
                shard.index,
                shard.path.display()
            );
        }
    }
    let merged = dir.join(REPORT_JSON);
    let merged_ok = std::fs::read_to_string(&merged)
        .ok()
        .and_then(|t| CampaignReport::from_json(&t).ok())
        .is_some_and(|r| r.shard.is_none() && r.config == manifest.config);
    let _ = writeln!(
        text,
        "merged report {}: {}",
        merged.display(),
        if merged_ok { "written" } else { "not yet" }
    );
    emit(&text)?;
    if status.is_complete() {
        Ok(ExitCode::SUCCESS)
    } else {
        Err(CliError::Incomplete(format!(
            "{}: rerun the same campaign into {} to resume",
            describe_pending(&manifest, &status),
            dir.display()
        )))
    }
}
