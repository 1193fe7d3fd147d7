//! `corridor campaign submit`: a campaign directory whose shards run on a batch system —
//! Slurm (scripts written and submitted), Kubernetes (manifests written) or GNU parallel
//! (the command printed). Rerunning the same submission resumes: only the shards still
//! missing or corrupt are run.

use crate::campaign_cmd::{open_out, CampaignSettings};
use crate::campaign_resume::{self, dir_input};
use crate::kubernetes::KubernetesJobs;
use crate::slurm::{self, shell_quote, SlurmJobs};
use crate::{dir_error, emit, CliError};
use clap::ValueEnum;
use corridor_experiments::campaign_dir::{CampaignManifest, SHARDS_DIR};
use corridor_experiments::output_dir::OutputDir;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Where a campaign's shards run.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub(crate) enum Engine {
    /// A Slurm job array (task K = shard K) and a merge job after it, submitted with sbatch.
    Slurm,
    /// A Kubernetes Indexed Job and a merge Job (manifests written, not applied).
    Kubernetes,
    /// GNU parallel (the command is printed, not run).
    Parallel,
}

/// The options of `corridor campaign submit`.
pub(crate) struct SubmitOptions<'a> {
    pub settings: CampaignSettings<'a>,
    pub engine: Engine,
    pub shards: u64,
    pub out: &'a Path,
    pub partition: Option<&'a str>,
    pub time_limit: Option<&'a str>,
    pub image: &'a str,
    pub volume_claim: &'a str,
    pub dry_run: bool,
}

/// A Slurm partition name: letters, digits, `_`, `-`, `.` (a comma-separated list allowed).
pub(crate) fn parse_partition(text: &str) -> Result<String, String> {
    let ok = !text.is_empty()
        && text
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || "_-.,".contains(c));
    if ok {
        Ok(text.to_string())
    } else {
        Err(format!(
            "`{text}` is not a Slurm partition name (letters, digits, _ - . and commas)"
        ))
    }
}

/// A Slurm time limit: `MINUTES`, `MINUTES:SECONDS`, `HOURS:MINUTES:SECONDS`,
/// `DAYS-HOURS[:MINUTES[:SECONDS]]`, or `UNLIMITED`.
pub(crate) fn parse_time_limit(text: &str) -> Result<String, String> {
    let text = text.trim();
    let numbers = |s: &str, max_parts: usize| {
        let parts: Vec<&str> = s.split(':').collect();
        parts.len() <= max_parts
            && parts
                .iter()
                .all(|p| !p.is_empty() && p.len() <= 9 && p.bytes().all(|b| b.is_ascii_digit()))
    };
    let ok = text.eq_ignore_ascii_case("unlimited")
        || match text.split_once('-') {
            Some((days, rest)) => numbers(days, 1) && numbers(rest, 3),
            None => numbers(text, 3),
        };
    if ok {
        Ok(text.to_string())
    } else {
        Err(format!(
            "`{text}` is not a Slurm time limit: MINUTES, MINUTES:SECONDS, \
             HOURS:MINUTES:SECONDS or DAYS-HOURS[:MINUTES[:SECONDS]]"
        ))
    }
}

/// The files an engine writes into the campaign directory.
fn scripts(engine: Engine) -> &'static [&'static str] {
    match engine {
        Engine::Slurm => &[slurm::ARRAY_SCRIPT, slurm::MERGE_SCRIPT],
        Engine::Kubernetes => &[crate::kubernetes::SHARDS_JOB, crate::kubernetes::MERGE_JOB],
        Engine::Parallel => &[],
    }
}

pub(crate) fn run(o: &SubmitOptions<'_>) -> Result<ExitCode, CliError> {
    let config = o.settings.config()?;
    let manifest = CampaignManifest::new(config, o.shards).map_err(dir_input)?;
    let exe = std::env::current_exe()
        .map_err(|e| CliError::Failed(format!("cannot find this executable: {e}")))?;
    let out = std::path::absolute(o.out)
        .map_err(|e| CliError::Input(format!("--out {}: {e}", o.out.display())))?;
    if o.engine == Engine::Slurm {
        slurm::check_script_path("--out", &out).map_err(CliError::Input)?;
        slurm::check_script_path("the corridor executable", &exe).map_err(CliError::Input)?;
    }
    let (mut dir, _lock) = open_out(&out, scripts(o.engine))?;
    let status = campaign_resume::prepare(&mut dir, &manifest)?;
    let pending = status.pending();
    let args = campaign_resume::campaign_args(&manifest.config)?;
    let mut text = String::new();
    let _ = writeln!(
        text,
        "campaign {}: {} of {} shards to run{}",
        out.display(),
        pending.len(),
        manifest.shards,
        if pending.is_empty() {
            " (every shard is done: only the merge remains)"
        } else {
            ""
        }
    );
    let submission = Submission {
        exe: &exe,
        out: &out,
        manifest: &manifest,
        args: &args,
        pending: &pending,
    };
    match o.engine {
        Engine::Slurm => submission.slurm(o, &mut dir, &mut text)?,
        Engine::Kubernetes => submission.kubernetes(o, &mut dir, &mut text)?,
        Engine::Parallel => submission.parallel(&mut text),
    }
    let _ = writeln!(
        text,
        "progress: corridor campaign status {}",
        shell_quote(&out.to_string_lossy())
    );
    emit(&text)?;
    Ok(ExitCode::SUCCESS)
}

/// What one submission runs.
struct Submission<'a> {
    exe: &'a PathBuf,
    out: &'a Path,
    manifest: &'a CampaignManifest,
    args: &'a [String],
    pending: &'a [u64],
}

impl Submission<'_> {
    /// Writes the two Slurm scripts and submits them (or prints the commands).
    fn slurm(
        &self,
        o: &SubmitOptions<'_>,
        dir: &mut OutputDir,
        text: &mut String,
    ) -> Result<(), CliError> {
        let jobs = SlurmJobs {
            exe: self.exe,
            dir: self.out,
            manifest: self.manifest,
            args: self.args,
            pending: self.pending,
            partition: o.partition,
            time_limit: o.time_limit,
        };
        dir.claim(slurm::LOGS_DIR).map_err(dir_error)?;
        dir.record(slurm::LOGS_DIR).map_err(dir_error)?;
        std::fs::create_dir_all(self.out.join(slurm::LOGS_DIR))
            .map_err(|e| CliError::Failed(format!("cannot create {}: {e}", slurm::LOGS_DIR)))?;
        let array = dir
            .write(slurm::ARRAY_SCRIPT, jobs.array_script().as_bytes())
            .map_err(dir_error)?;
        let merge = dir
            .write(slurm::MERGE_SCRIPT, jobs.merge_script().as_bytes())
            .map_err(dir_error)?;
        let _ = writeln!(text, "wrote {} and {}", array.display(), merge.display());
        if o.dry_run {
            let _ = writeln!(text, "dry run; to submit:");
            if self.pending.is_empty() {
                let _ = writeln!(text, "{}", slurm::sbatch_line(&merge, None));
            } else {
                let _ = writeln!(text, "{}", slurm::sbatch_line(&array, None));
                let after = "afterok:<array job id>";
                let _ = writeln!(text, "{}", slurm::sbatch_line(&merge, Some(after)));
            }
            return Ok(());
        }
        let failed = |e: slurm::SchedulerError| CliError::Failed(e.to_string());
        let dependency = if self.pending.is_empty() {
            None
        } else {
            let id = slurm::sbatch(&array, None).map_err(failed)?;
            let _ = writeln!(text, "array job: {id}");
            Some(format!("afterok:{id}"))
        };
        let id = slurm::sbatch(&merge, dependency.as_deref()).map_err(failed)?;
        let _ = writeln!(text, "merge job: {id}");
        Ok(())
    }

    /// Writes the two Kubernetes manifests and prints how to apply them.
    fn kubernetes(
        &self,
        o: &SubmitOptions<'_>,
        dir: &mut OutputDir,
        text: &mut String,
    ) -> Result<(), CliError> {
        let jobs = KubernetesJobs {
            manifest: self.manifest,
            args: self.args,
            pending: self.pending,
            image: o.image,
            volume_claim: o.volume_claim,
        };
        let merge = dir
            .write(crate::kubernetes::MERGE_JOB, jobs.merge_job().as_bytes())
            .map_err(dir_error)?;
        let merge = shell_quote(&merge.to_string_lossy());
        let _ = writeln!(
            text,
            "the jobs expect this directory on the volume claim {} at {} (see the manifests); \
             to run them:",
            o.volume_claim,
            crate::kubernetes::MOUNT
        );
        if !self.pending.is_empty() {
            let shards = dir
                .write(crate::kubernetes::SHARDS_JOB, jobs.shards_job().as_bytes())
                .map_err(dir_error)?;
            let name = jobs.shards_name();
            let _ = writeln!(
                text,
                "kubectl delete job {name} --ignore-not-found\nkubectl apply -f {}\nkubectl wait \
                 --for=condition=complete --timeout=-1s job/{name}",
                shell_quote(&shards.to_string_lossy())
            );
        }
        let _ = writeln!(
            text,
            "kubectl delete job {} --ignore-not-found\nkubectl apply -f {merge}",
            jobs.merge_name()
        );
        Ok(())
    }

    /// Prints the GNU parallel command that runs the pending shards, and the merge.
    fn parallel(&self, text: &mut String) {
        let n = self.manifest.shards;
        let exe = shell_quote(&self.exe.to_string_lossy());
        let out = shell_quote(&self.out.to_string_lossy());
        let shards = shell_quote(&self.out.join(SHARDS_DIR).to_string_lossy());
        let args: Vec<String> = self.args.iter().map(|a| shell_quote(a)).collect();
        let all = self.pending.len() as u64 == n;
        let list = if all {
            format!("seq 0 {}", n - 1)
        } else {
            let indices: Vec<String> = self.pending.iter().map(u64::to_string).collect();
            format!("printf '%s\\n' {}", indices.join(" "))
        };
        let _ = writeln!(
            text,
            "to run (add -j J for J at a time, --sshlogin for hosts that see the directory at \
             the same path):"
        );
        if !self.pending.is_empty() {
            let _ = writeln!(
                text,
                "{list} | parallel {exe} campaign {} --shard {{}}/{n} --out {shards}/shard-{{}}-of-{n}",
                args.join(" ")
            );
        }
        let _ = writeln!(text, "{exe} campaign merge {out} --out {out}");
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn slurm_values_are_checked() {
        for ok in [
            "30",
            "30:00",
            "1:00:00",
            "2-12",
            "2-12:30",
            "2-12:30:00",
            "UNLIMITED",
        ] {
            assert_eq!(parse_time_limit(ok).as_deref(), Ok(ok), "{ok}");
        }
        for bad in ["", "1h", "1:2:3:4", "-1", "2-", "1;rm", "1:00:00\n#SBATCH"] {
            assert!(parse_time_limit(bad).is_err(), "{bad:?}");
        }
        assert!(parse_partition("short,long").is_ok());
        assert!(parse_partition("a b").is_err());
        assert!(parse_partition("").is_err());
    }
}
