//! Slurm: the job scripts of `corridor campaign submit --engine slurm` (a job array whose
//! task K runs shard K, and a merge job) and their submission with `sbatch --parsable`.

use corridor_experiments::campaign_dir::CampaignManifest;
use std::fmt::Write as _;
use std::path::Path;
use std::process::Command;

/// File name of the job array's script in the campaign directory.
pub(crate) const ARRAY_SCRIPT: &str = "campaign.sbatch";
/// File name of the merge job's script in the campaign directory.
pub(crate) const MERGE_SCRIPT: &str = "merge.sbatch";
/// The directory (in the campaign directory) of the jobs' output files.
pub(crate) const LOGS_DIR: &str = "slurm-logs";
/// The program that submits a batch script.
pub(crate) const SBATCH: &str = "sbatch";

/// Why a scheduler's command failed.
#[derive(Debug, thiserror::Error)]
pub(crate) enum SchedulerError {
    /// The program is not on the PATH (or cannot be executed).
    #[error(
        "cannot run `{program}` ({message}): is this a Slurm login node with {program} on the \
         PATH? (`--dry-run` writes the scripts without submitting them)"
    )]
    NotFound {
        /// The program (`sbatch`).
        program: &'static str,
        /// The operating system's message.
        message: String,
    },
    /// The program ran and refused (its exit status and stderr).
    #[error("`{program}` exited with {status}: {}", stderr.trim())]
    Refused {
        /// The program.
        program: &'static str,
        /// Its exit status.
        status: std::process::ExitStatus,
        /// What it printed on stderr.
        stderr: String,
    },
    /// The program printed something that is not a job id.
    #[error("`{program} --parsable` printed {:?}, not a job id", stdout.trim())]
    BadOutput {
        /// The program.
        program: &'static str,
        /// What it printed on stdout.
        stdout: String,
    },
}

/// Submits `script` with `sbatch --parsable` (after `dependency`, e.g. `afterok:12`) and
/// returns the job id.
///
/// # Errors
/// [`SchedulerError`]: no `sbatch`, a refusal, or output that is not a job id.
pub(crate) fn sbatch(script: &Path, dependency: Option<&str>) -> Result<String, SchedulerError> {
    let mut cmd = Command::new(SBATCH);
    cmd.arg("--parsable");
    if let Some(d) = dependency {
        cmd.arg(format!("--dependency={d}"));
    }
    let output = cmd
        .arg(script)
        .output()
        .map_err(|e| SchedulerError::NotFound {
            program: SBATCH,
            message: e.to_string(),
        })?;
    if !output.status.success() {
        return Err(SchedulerError::Refused {
            program: SBATCH,
            status: output.status,
            stderr: String::from_utf8_lossy(&output.stderr).into_owned(),
        });
    }
    let stdout = String::from_utf8_lossy(&output.stdout).into_owned();
    // `--parsable` prints `ID` or `ID;CLUSTER`.
    let id = stdout.trim().split(';').next().unwrap_or_default();
    if id.is_empty() || !id.bytes().all(|b| b.is_ascii_digit()) {
        return Err(SchedulerError::BadOutput {
            program: SBATCH,
            stdout,
        });
    }
    Ok(id.to_string())
}

/// The shell command line that [`sbatch`] runs, for `--dry-run`.
pub(crate) fn sbatch_line(script: &Path, dependency: Option<&str>) -> String {
    let mut line = format!("{SBATCH} --parsable");
    if let Some(d) = dependency {
        let _ = write!(line, " --dependency={d}");
    }
    let _ = write!(line, " {}", shell_quote(&script.to_string_lossy()));
    line
}

/// `indices` (sorted, distinct) as a Slurm array specification: `0-3`, `1,3,5-7`.
pub(crate) fn array_spec(indices: &[u64]) -> String {
    let mut parts = Vec::new();
    let mut i = 0;
    while i < indices.len() {
        let start = indices[i];
        let mut end = start;
        while i + 1 < indices.len() && indices[i + 1] == end + 1 {
            end += 1;
            i += 1;
        }
        parts.push(if start == end {
            start.to_string()
        } else {
            format!("{start}-{end}")
        });
        i += 1;
    }
    parts.join(",")
}

/// `text` as one shell word: unchanged when it holds only safe characters, else in single
/// quotes.
pub(crate) fn shell_quote(text: &str) -> String {
    let safe = |c: char| c.is_ascii_alphanumeric() || "_./:=+-,@".contains(c);
    if !text.is_empty() && text.chars().all(safe) {
        text.to_string()
    } else {
        format!("'{}'", text.replace('\'', r"'\''"))
    }
}

/// The job scripts of one submission.
pub(crate) struct SlurmJobs<'a> {
    /// The `corridor` executable the jobs run (absolute).
    pub exe: &'a Path,
    /// The campaign directory (absolute).
    pub dir: &'a Path,
    /// The campaign.
    pub manifest: &'a CampaignManifest,
    /// The options that define the campaign's runs (see `campaign_resume::campaign_args`).
    pub args: &'a [String],
    /// The shards to run (the array's task ids).
    pub pending: &'a [u64],
    /// `--partition`, if given.
    pub partition: Option<&'a str>,
    /// `--time`, if given.
    pub time_limit: Option<&'a str>,
}

impl SlurmJobs<'_> {
    /// The `#SBATCH` lines both scripts share, after the job's name and output file.
    fn header(&self, name: &str, output: &str) -> String {
        let dir = self.dir.display();
        let mut s = String::from("#!/bin/bash\n");
        let _ = writeln!(
            s,
            "# Written by `corridor campaign submit --engine slurm`: campaign {dir} (seed {}, {} \
             runs, backend {}, {} shards).\n# Rerunning that command resumes the campaign: it \
             submits only the shards still missing or corrupt.",
            self.manifest.config.seed,
            self.manifest.config.runs,
            self.manifest.config.backend,
            self.manifest.shards
        );
        let _ = writeln!(s, "#SBATCH --job-name={name}");
        let _ = writeln!(s, "#SBATCH --ntasks=1");
        let _ = writeln!(s, "#SBATCH --cpus-per-task=1");
        let _ = writeln!(s, "#SBATCH --chdir={dir}");
        let _ = writeln!(s, "#SBATCH --output={dir}/{LOGS_DIR}/{output}");
        if let Some(p) = self.partition {
            let _ = writeln!(s, "#SBATCH --partition={p}");
        }
        if let Some(t) = self.time_limit {
            let _ = writeln!(s, "#SBATCH --time={t}");
        }
        s
    }

    /// `campaign.sbatch`: array task K runs shard K of the campaign into
    /// `DIR/shards/shard-K-of-N`.
    pub(crate) fn array_script(&self) -> String {
        let n = self.manifest.shards;
        let mut s = self.header("corridor-shards", "shard-%a.out");
        let _ = writeln!(s, "#SBATCH --array={}", array_spec(self.pending));
        let args: Vec<String> = self.args.iter().map(|a| shell_quote(a)).collect();
        let shards = self
            .dir
            .join(corridor_experiments::campaign_dir::SHARDS_DIR);
        let _ = write!(
            s,
            "set -u\nk=\"$SLURM_ARRAY_TASK_ID\"\nstatus=0\n{} campaign {} --shard \"$k/{n}\" \
             --out {}/shard-\"$k\"-of-{n} || status=$?\n\
             # 3: the shard wrote its report, and some of its runs panicked, collided or violated\n\
             # a constraint; the merge counts them, so the task has done its work.\n\
             if [ \"$status\" -eq 3 ]; then status=0; fi\nexit \"$status\"\n",
            shell_quote(&self.exe.to_string_lossy()),
            args.join(" "),
            shell_quote(&shards.to_string_lossy()),
        );
        s
    }

    /// `merge.sbatch`: merges the shards into `DIR/campaign.json` (submitted after the array).
    pub(crate) fn merge_script(&self) -> String {
        let dir = shell_quote(&self.dir.to_string_lossy());
        let mut s = self.header("corridor-merge", "merge-%j.out");
        let _ = writeln!(
            s,
            "exec {} campaign merge {dir} --out {dir}",
            shell_quote(&self.exe.to_string_lossy())
        );
        s
    }
}

/// Checks that `path` can stand in an `#SBATCH` line: no whitespace, quotes, backslashes or
/// `%` (Slurm's file-name patterns).
///
/// # Errors
/// The message naming the path and the character.
pub(crate) fn check_script_path(what: &str, path: &Path) -> Result<(), String> {
    let text = path
        .to_str()
        .ok_or_else(|| format!("{what} {} is not valid UTF-8", path.display()))?;
    match text
        .chars()
        .find(|c| c.is_whitespace() || c.is_control() || "'\"\\%$`".contains(*c))
    {
        Some(c) => Err(format!(
            "{what} {text} holds {c:?}, which a Slurm script cannot carry in an #SBATCH line; \
             choose a path without it"
        )),
        None => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use corridor_experiments::campaign::CampaignConfig;

    #[test]
    fn arrays_are_ranges() {
        assert_eq!(array_spec(&[0, 1, 2, 3]), "0-3");
        assert_eq!(array_spec(&[1, 3, 5, 6, 7]), "1,3,5-7");
        assert_eq!(array_spec(&[4]), "4");
    }

    #[test]
    fn words_are_quoted_for_the_shell() {
        assert_eq!(shell_quote("/a/b-c_1.json"), "/a/b-c_1.json");
        assert_eq!(shell_quote("it's"), r"'it'\''s'");
        assert_eq!(shell_quote(""), "''");
        assert!(check_script_path("--out", Path::new("/a b")).is_err());
        assert!(check_script_path("--out", Path::new("/a/%j")).is_err());
        assert!(check_script_path("--out", Path::new("/scratch/run-1")).is_ok());
    }

    #[test]
    fn the_array_runs_the_pending_shards_into_the_campaign_directory() {
        let manifest = CampaignManifest::new(CampaignConfig::new(7, 20, "sqp"), 4).unwrap();
        let args = ["--runs".to_string(), "20".to_string()];
        let jobs = SlurmJobs {
            exe: Path::new("/opt/bin/corridor"),
            dir: Path::new("/scratch/c"),
            manifest: &manifest,
            args: &args,
            pending: &[1, 3],
            partition: Some("short"),
            time_limit: Some("1:00:00"),
        };
        let array = jobs.array_script();
        for line in [
            "#SBATCH --array=1,3",
            "#SBATCH --partition=short",
            "#SBATCH --time=1:00:00",
            "#SBATCH --output=/scratch/c/slurm-logs/shard-%a.out",
            "/opt/bin/corridor campaign --runs 20 --shard \"$k/4\" --out /scratch/c/shards/shard-\"$k\"-of-4",
        ] {
            assert!(array.contains(line), "{line} not in\n{array}");
        }
        let merge = jobs.merge_script();
        assert!(
            merge.contains("exec /opt/bin/corridor campaign merge /scratch/c --out /scratch/c"),
            "{merge}"
        );
        assert!(!merge.contains("--array"), "{merge}");
        assert_eq!(
            sbatch_line(Path::new("/scratch/c/merge.sbatch"), Some("afterok:12")),
            "sbatch --parsable --dependency=afterok:12 /scratch/c/merge.sbatch"
        );
    }
}
