//! Output directories that are never half-written: everything goes into a hidden sibling
//! directory, which replaces the target only once complete. A target that holds anything but
//! a previous output of the same command (recognised by its marker file) is refused.

use std::path::{Path, PathBuf};

/// Why an output directory cannot be used or replaced.
#[derive(Debug)]
pub(crate) enum StagedError {
    /// The directory is unusable (names the path and why).
    OutputDirectory {
        /// The directory.
        path: String,
        /// Why.
        message: String,
    },
    /// A file-system operation failed.
    Io(std::io::Error),
}

/// Where the output goes: the directory, its parent and its name, and the marker file that
/// says "a previous output of `command`, ours to replace".
pub(crate) struct OutputTarget {
    dir: PathBuf,
    parent: PathBuf,
    name: String,
    marker: &'static str,
    command: &'static str,
}

impl OutputTarget {
    /// Checks `out`: it must name a directory that is absent, empty or a previous output.
    pub(crate) fn new(
        out: &Path,
        marker: &'static str,
        command: &'static str,
    ) -> Result<Self, StagedError> {
        let bad = |message: &str| StagedError::OutputDirectory {
            path: out.display().to_string(),
            message: message.to_string(),
        };
        let absolute = std::path::absolute(out).map_err(|e| bad(&e.to_string()))?;
        let name = absolute
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .ok_or_else(|| bad("must name a directory (not `.`, `..` or `/`)"))?;
        let parent = absolute
            .parent()
            .ok_or_else(|| bad("has no parent directory"))?
            .to_path_buf();
        let target = Self {
            dir: absolute,
            parent,
            name,
            marker,
            command,
        };
        target.check_replaceable()?;
        Ok(target)
    }

    /// The directory is absent, empty, or a previous output of the same command.
    pub(crate) fn check_replaceable(&self) -> Result<(), StagedError> {
        let bad = |message: String| StagedError::OutputDirectory {
            path: self.dir.display().to_string(),
            message,
        };
        match std::fs::symlink_metadata(&self.dir) {
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(()),
            Err(e) => Err(bad(e.to_string())),
            Ok(meta) if !meta.is_dir() => Err(bad("exists and is not a directory".into())),
            Ok(_) => {
                if self.dir.join(self.marker).is_file() {
                    return Ok(());
                }
                let mut entries = std::fs::read_dir(&self.dir).map_err(|e| bad(e.to_string()))?;
                if entries.next().is_none() {
                    Ok(())
                } else {
                    Err(bad(format!(
                        "exists, is not empty and is not a previous `{}` output (no {}); refusing \
                         to replace it: choose another directory or remove it",
                        self.command, self.marker
                    )))
                }
            }
        }
    }

    fn sibling(&self, what: &str) -> PathBuf {
        let nanos = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.subsec_nanos());
        self.parent.join(format!(
            ".{}.{what}-{}-{nanos}",
            self.name,
            std::process::id()
        ))
    }

    /// Creates the staging directory (and the target's parent if needed).
    pub(crate) fn stage(&self) -> Result<Staging, StagedError> {
        std::fs::create_dir_all(&self.parent).map_err(|e| StagedError::OutputDirectory {
            path: self.dir.display().to_string(),
            message: format!("cannot create its parent {}: {e}", self.parent.display()),
        })?;
        let path = self.sibling("partial");
        std::fs::create_dir(&path).map_err(|e| {
            StagedError::Io(std::io::Error::new(
                e.kind(),
                format!("{}: {e}", path.display()),
            ))
        })?;
        Ok(Staging { path: Some(path) })
    }
}

/// A temporary sibling directory holding the new output; removed on drop unless committed.
pub(crate) struct Staging {
    path: Option<PathBuf>,
}

impl Staging {
    /// The staging directory.
    pub(crate) fn path(&self) -> &Path {
        self.path.as_deref().unwrap_or(Path::new("."))
    }

    /// Moves the staged directory into place: the old output (if any) is renamed aside, the
    /// new one renamed in, the old one deleted. If the second rename fails the old output is
    /// put back.
    pub(crate) fn commit(mut self, target: &OutputTarget) -> Result<(), StagedError> {
        target.check_replaceable()?;
        let Some(staged) = self.path.clone() else {
            return Ok(());
        };
        let io = |e: std::io::Error, what: &Path| {
            StagedError::Io(std::io::Error::new(
                e.kind(),
                format!("{}: {e}", what.display()),
            ))
        };
        let backup = if target.dir.exists() {
            let backup = target.sibling("old");
            std::fs::rename(&target.dir, &backup).map_err(|e| io(e, &target.dir))?;
            Some(backup)
        } else {
            None
        };
        if let Err(e) = std::fs::rename(&staged, &target.dir) {
            if let Some(backup) = &backup {
                let _ = std::fs::rename(backup, &target.dir);
            }
            return Err(io(e, &target.dir));
        }
        self.path = None;
        if let Some(backup) = backup {
            let _ = std::fs::remove_dir_all(backup);
        }
        Ok(())
    }
}

impl Drop for Staging {
    fn drop(&mut self) {
        if let Some(path) = self.path.take() {
            let _ = std::fs::remove_dir_all(path);
        }
    }
}
