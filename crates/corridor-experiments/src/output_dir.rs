//! Output directories, and the one rule every command follows: a tool replaces only what it
//! wrote.
//!
//! Each output directory carries a marker file (`.corridor-reproduce`, `.corridor-run`, …)
//! listing, one per line, the paths (relative to the directory) the tool wrote there.
//!
//! - [`OutputTarget`] (`reproduce`, `compare`): the new output goes into a hidden sibling
//!   directory, which replaces the target only once complete — and only if the target is
//!   absent, empty, or holds nothing but its marker (which must parse) and the files it lists.
//!   Otherwise [`OutputDirError::Foreign`] names the first other file. The old output is renamed
//!   aside and removed only after the new one is in place.
//! - [`OutputDir`] (`run`, `campaign`): files are added to a directory that may hold other
//!   things; a file may be (over)written only if it is absent or listed in the marker.

use std::collections::BTreeSet;
use std::path::{Component, Path, PathBuf};

/// The longest file name (one path component) a file system takes, in bytes: `NAME_MAX` of
/// Linux, macOS and the BSDs. A longer output name fails only when the file is written, so
/// names are checked against it before running.
pub const NAME_MAX_BYTES: usize = 255;

/// Why an output directory cannot be used or replaced.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum OutputDirError {
    /// The directory is unusable (names the path and why).
    #[error("output directory {path}: {message}")]
    OutputDirectory {
        /// The directory.
        path: String,
        /// Why.
        message: String,
    },
    /// The directory holds a file the command did not write (not in its marker).
    #[error(
        "output directory {path}: holds {file}, which is not listed in {marker} (not written by \
         `{command}`); refusing to replace or overwrite it: choose another directory or move it"
    )]
    Foreign {
        /// The directory.
        path: String,
        /// The first such file, relative to the directory.
        file: String,
        /// The marker file.
        marker: &'static str,
        /// The command.
        command: &'static str,
    },
    /// The marker file exists but is not a list of relative paths.
    #[error("output directory {path}: its marker {marker} is unreadable ({message}); refusing to touch the directory")]
    BadMarker {
        /// The directory.
        path: String,
        /// The marker file.
        marker: &'static str,
        /// What is wrong with it.
        message: String,
    },
    /// An output file name is longer than the file system allows.
    #[error("output file name {name:?} is {bytes} bytes long; file systems allow at most {limit} (NAME_MAX)")]
    NameTooLong {
        /// The name (cut to 64 characters).
        name: String,
        /// Its length in bytes.
        bytes: usize,
        /// [`NAME_MAX_BYTES`].
        limit: usize,
    },
    /// A file-system operation failed.
    #[error("cannot write output: {0}")]
    Io(std::io::Error),
}

impl OutputDirError {
    /// The error as (directory, message), for the commands' own error types.
    pub fn into_parts(self) -> Result<(String, String), std::io::Error> {
        match self {
            OutputDirError::OutputDirectory { path, message } => Ok((path, message)),
            OutputDirError::Io(e) => Err(e),
            other => {
                let text = other.to_string();
                let path = match &other {
                    OutputDirError::Foreign { path, .. }
                    | OutputDirError::BadMarker { path, .. } => path.clone(),
                    _ => String::new(),
                };
                let prefix = format!("output directory {path}: ");
                let message = text.strip_prefix(&prefix).unwrap_or(&text).to_string();
                Ok((path, message))
            }
        }
    }
}

/// Checks that `name` (one file name) fits in [`NAME_MAX_BYTES`].
///
/// # Errors
/// [`OutputDirError::NameTooLong`].
pub fn check_file_name(name: &str) -> Result<(), OutputDirError> {
    if name.len() > NAME_MAX_BYTES {
        return Err(OutputDirError::NameTooLong {
            name: name.chars().take(64).collect::<String>() + "…",
            bytes: name.len(),
            limit: NAME_MAX_BYTES,
        });
    }
    Ok(())
}

/// The paths a marker lists. `Ok(None)`: there is no marker.
fn read_marker(
    dir: &Path,
    marker: &'static str,
) -> Result<Option<BTreeSet<String>>, OutputDirError> {
    let bad = |message: String| OutputDirError::BadMarker {
        path: dir.display().to_string(),
        marker,
        message,
    };
    let path = dir.join(marker);
    match std::fs::symlink_metadata(&path) {
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(e) => return Err(bad(e.to_string())),
        Ok(meta) if !meta.is_file() => return Err(bad("not a regular file".into())),
        Ok(_) => {}
    }
    let text = std::fs::read_to_string(&path).map_err(|e| bad(e.to_string()))?;
    let mut files = BTreeSet::new();
    for (i, line) in text.lines().enumerate() {
        if line.is_empty() {
            continue;
        }
        let relative = Path::new(line)
            .components()
            .all(|c| matches!(c, Component::Normal(_)));
        if !relative || line == marker {
            return Err(bad(format!(
                "line {}: {:?} is not a relative path inside the directory",
                i + 1,
                line.chars().take(80).collect::<String>()
            )));
        }
        files.insert(line.to_string());
    }
    Ok(Some(files))
}

/// The first entry of `dir` (recursively, in name order, without following symlinks) that is
/// neither the marker nor listed in `listed` nor a directory holding only listed files.
fn first_foreign(
    root: &Path,
    dir: &Path,
    marker: &str,
    listed: &BTreeSet<String>,
) -> std::io::Result<Option<String>> {
    let mut entries = std::fs::read_dir(dir)?
        .map(|e| e.map(|e| e.path()))
        .collect::<std::io::Result<Vec<_>>>()?;
    entries.sort();
    for path in entries {
        let relative = path
            .strip_prefix(root)
            .unwrap_or(&path)
            .to_string_lossy()
            .into_owned();
        if relative == marker || listed.contains(&relative) {
            continue;
        }
        let is_dir = std::fs::symlink_metadata(&path)?.is_dir();
        let prefix = format!("{relative}/");
        if is_dir && listed.iter().any(|f| f.starts_with(&prefix)) {
            if let Some(found) = first_foreign(root, &path, marker, listed)? {
                return Ok(Some(found));
            }
            continue;
        }
        return Ok(Some(relative));
    }
    Ok(None)
}

/// The manifest text of `files` (one per line, sorted).
pub fn manifest(files: &[String]) -> String {
    let sorted: BTreeSet<&String> = files.iter().collect();
    sorted.into_iter().map(|f| format!("{f}\n")).collect()
}

/// Where the output goes: the directory, its parent and its name, and the marker file that
/// says "a previous output of `command`, ours to replace".
#[derive(Debug)]
pub struct OutputTarget {
    dir: PathBuf,
    parent: PathBuf,
    name: String,
    marker: &'static str,
    command: &'static str,
}

impl OutputTarget {
    /// Checks `out`: it must name a directory that is absent, empty or a previous output.
    ///
    /// # Errors
    /// As [`OutputTarget::check_replaceable`], and for a path without a directory name.
    pub fn new(
        out: &Path,
        marker: &'static str,
        command: &'static str,
    ) -> Result<Self, OutputDirError> {
        let bad = |message: &str| OutputDirError::OutputDirectory {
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

    /// The directory is absent, empty, or holds nothing but its marker (which parses) and
    /// the files the marker lists.
    ///
    /// # Errors
    /// [`OutputDirError::Foreign`] naming the first other file, [`OutputDirError::BadMarker`],
    /// [`OutputDirError::OutputDirectory`] for a path that is not a directory.
    pub fn check_replaceable(&self) -> Result<(), OutputDirError> {
        let bad = |message: String| OutputDirError::OutputDirectory {
            path: self.dir.display().to_string(),
            message,
        };
        match std::fs::symlink_metadata(&self.dir) {
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(()),
            Err(e) => Err(bad(e.to_string())),
            Ok(meta) if !meta.is_dir() => Err(bad("exists and is not a directory".into())),
            Ok(_) => {
                let listed = read_marker(&self.dir, self.marker)?.unwrap_or_default();
                let foreign = first_foreign(&self.dir, &self.dir, self.marker, &listed)
                    .map_err(|e| bad(e.to_string()))?;
                match foreign {
                    None => Ok(()),
                    Some(file) => Err(OutputDirError::Foreign {
                        path: self.dir.display().to_string(),
                        file,
                        marker: self.marker,
                        command: self.command,
                    }),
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

    /// Creates the staging directory (and the target's parent if needed); done before the
    /// runs so an unwritable place is found before any work.
    ///
    /// # Errors
    /// [`OutputDirError::OutputDirectory`] when the parent cannot be created or written.
    pub fn stage(&self) -> Result<Staging, OutputDirError> {
        std::fs::create_dir_all(&self.parent).map_err(|e| OutputDirError::OutputDirectory {
            path: self.dir.display().to_string(),
            message: format!("cannot create its parent {}: {e}", self.parent.display()),
        })?;
        let path = self.sibling("partial");
        std::fs::create_dir(&path).map_err(|e| OutputDirError::OutputDirectory {
            path: self.dir.display().to_string(),
            message: format!("cannot write in {}: {e}", self.parent.display()),
        })?;
        Ok(Staging { path: Some(path) })
    }
}

/// A temporary sibling directory holding the new output; removed on drop unless committed.
#[derive(Debug)]
pub struct Staging {
    path: Option<PathBuf>,
}

impl Staging {
    /// The staging directory.
    pub fn path(&self) -> &Path {
        self.path.as_deref().unwrap_or(Path::new("."))
    }

    /// Moves the staged directory into place: the old output (if any) is renamed aside, the
    /// new one renamed in, the old one deleted. If the second rename fails the old output is
    /// put back.
    ///
    /// # Errors
    /// As [`OutputTarget::check_replaceable`] (checked again: the directory may have changed
    /// while the runs ran), or the failed rename.
    pub fn commit(mut self, target: &OutputTarget) -> Result<(), OutputDirError> {
        target.check_replaceable()?;
        let Some(staged) = self.path.clone() else {
            return Ok(());
        };
        let io = |e: std::io::Error, what: &Path| {
            OutputDirError::Io(std::io::Error::new(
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
            remove_listed(&backup, target.marker);
        }
        Ok(())
    }
}

/// Removes what the marker of `dir` lists, the marker, then the directories left empty;
/// anything else (which appeared after the check) stays where it is.
fn remove_listed(dir: &Path, marker: &'static str) {
    let Ok(Some(listed)) = read_marker(dir, marker) else {
        return;
    };
    let mut parents = BTreeSet::new();
    for file in &listed {
        let _ = std::fs::remove_file(dir.join(file));
        let mut p = Path::new(file.as_str()).parent();
        while let Some(q) = p.filter(|q| !q.as_os_str().is_empty()) {
            parents.insert(q.to_path_buf());
            p = q.parent();
        }
    }
    let _ = std::fs::remove_file(dir.join(marker));
    // Deepest first: a longer path sorts after its parent.
    for p in parents.iter().rev() {
        let _ = std::fs::remove_dir(dir.join(p));
    }
    let _ = std::fs::remove_dir(dir);
}

impl Drop for Staging {
    fn drop(&mut self) {
        if let Some(path) = self.path.take() {
            let _ = std::fs::remove_dir_all(path);
        }
    }
}

/// A directory files are added to (`corridor run`, `corridor campaign`): it may hold other
/// things, but a file may be written only if it is absent or listed in the marker, which
/// lists every file written through [`OutputDir::write`].
#[derive(Debug)]
pub struct OutputDir {
    dir: PathBuf,
    marker: &'static str,
    command: &'static str,
    listed: BTreeSet<String>,
}

impl OutputDir {
    /// Creates `dir` if needed and checks that it can be written (a probe file is created and
    /// removed) and that its marker, if any, parses — before any work is done.
    ///
    /// # Errors
    /// [`OutputDirError::OutputDirectory`] for a path that is not a writable directory,
    /// [`OutputDirError::BadMarker`].
    pub fn open(
        dir: &Path,
        marker: &'static str,
        command: &'static str,
    ) -> Result<Self, OutputDirError> {
        let bad = |message: String| OutputDirError::OutputDirectory {
            path: dir.display().to_string(),
            message,
        };
        match std::fs::metadata(dir) {
            Ok(meta) if !meta.is_dir() => return Err(bad("exists and is not a directory".into())),
            Ok(_) => {}
            Err(_) => {
                std::fs::create_dir_all(dir).map_err(|e| bad(format!("cannot create it: {e}")))?
            }
        }
        let listed = read_marker(dir, marker)?.unwrap_or_default();
        let probe = dir.join(format!(
            ".{marker}.probe-{:016x}",
            corridor_sim::output::random_u64()
        ));
        std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&probe)
            .map_err(|e| bad(format!("cannot write in it: {e}")))?;
        let _ = std::fs::remove_file(&probe);
        Ok(Self {
            dir: dir.to_path_buf(),
            marker,
            command,
            listed,
        })
    }

    /// The directory.
    pub fn path(&self) -> &Path {
        &self.dir
    }

    /// Checks that `name` (relative to the directory) may be written: its file name fits in
    /// [`NAME_MAX_BYTES`] and it is absent or was written by this command.
    ///
    /// # Errors
    /// [`OutputDirError::NameTooLong`], [`OutputDirError::Foreign`].
    pub fn claim(&self, name: &str) -> Result<(), OutputDirError> {
        for part in Path::new(name).components() {
            check_file_name(&part.as_os_str().to_string_lossy())?;
        }
        let exists = std::fs::symlink_metadata(self.dir.join(name)).is_ok();
        if exists && !self.listed.contains(name) {
            return Err(OutputDirError::Foreign {
                path: self.dir.display().to_string(),
                file: name.to_string(),
                marker: self.marker,
                command: self.command,
            });
        }
        Ok(())
    }

    /// Writes `contents` to `name` atomically after [`OutputDir::claim`]; the marker lists
    /// the name before the file is written.
    ///
    /// # Errors
    /// As [`OutputDir::claim`], or the I/O error (naming the file).
    pub fn write(&mut self, name: &str, contents: &[u8]) -> Result<PathBuf, OutputDirError> {
        self.claim(name)?;
        self.record(name)?;
        let path = self.dir.join(name);
        if let Some(parent) = path.parent() {
            std::fs::create_dir_all(parent).map_err(OutputDirError::Io)?;
        }
        corridor_sim::output::write_atomic(&path, contents).map_err(OutputDirError::Io)?;
        Ok(path)
    }

    /// Adds `name` to the marker (a file or directory this command writes into by other means).
    ///
    /// # Errors
    /// The I/O error of writing the marker.
    pub fn record(&mut self, name: &str) -> Result<(), OutputDirError> {
        if self.listed.insert(name.to_string()) {
            let files: Vec<String> = self.listed.iter().cloned().collect();
            corridor_sim::output::write_atomic(
                &self.dir.join(self.marker),
                manifest(&files).as_bytes(),
            )
            .map_err(OutputDirError::Io)?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn base(name: &str) -> PathBuf {
        let base =
            std::env::temp_dir().join(format!("corridor-outdir-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&base);
        std::fs::create_dir_all(&base).unwrap();
        base
    }

    const M: &str = ".corridor-test";

    #[test]
    fn a_file_added_after_the_marker_is_named_and_kept() {
        let dir = base("added");
        std::fs::write(dir.join("a.csv"), "ours").unwrap();
        std::fs::write(dir.join(M), "a.csv\n").unwrap();
        assert!(OutputTarget::new(&dir, M, "corridor test").is_ok());
        std::fs::write(dir.join("notes.txt"), "mine").unwrap();
        let err = OutputTarget::new(&dir, M, "corridor test").unwrap_err();
        assert!(
            matches!(&err, OutputDirError::Foreign { file, .. } if file == "notes.txt"),
            "{err}"
        );
        assert!(err.to_string().contains("notes.txt"), "{err}");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn an_empty_marker_protects_every_other_file() {
        let dir = base("empty-marker");
        std::fs::write(dir.join(M), "").unwrap();
        assert!(
            OutputTarget::new(&dir, M, "corridor test").is_ok(),
            "only the marker"
        );
        std::fs::create_dir(dir.join("data")).unwrap();
        std::fs::write(dir.join("data/x.bin"), "mine").unwrap();
        let err = OutputTarget::new(&dir, M, "corridor test").unwrap_err();
        assert!(
            matches!(&err, OutputDirError::Foreign { file, .. } if file == "data"),
            "{err}"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_marker_that_does_not_parse_is_refused() {
        let dir = base("bad-marker");
        std::fs::write(dir.join(M), "../../home/user/thesis.tex\n").unwrap();
        let err = OutputTarget::new(&dir, M, "corridor test").unwrap_err();
        assert!(matches!(err, OutputDirError::BadMarker { .. }), "{err}");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn listed_subdirectories_are_checked_inside() {
        let dir = base("subdir");
        std::fs::create_dir_all(dir.join("shards/0")).unwrap();
        std::fs::write(dir.join("shards/0/r.json"), "ours").unwrap();
        std::fs::write(dir.join(M), "shards/0/r.json\n").unwrap();
        assert!(OutputTarget::new(&dir, M, "corridor test").is_ok());
        std::fs::write(dir.join("shards/0/extra"), "mine").unwrap();
        let err = OutputTarget::new(&dir, M, "corridor test").unwrap_err();
        assert!(
            matches!(&err, OutputDirError::Foreign { file, .. } if file == "shards/0/extra"),
            "{err}"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn replacing_removes_only_what_the_marker_lists() {
        let dir = base("remove-listed");
        std::fs::create_dir_all(dir.join("sub")).unwrap();
        std::fs::write(dir.join("sub/a"), "ours").unwrap();
        std::fs::write(dir.join("late"), "appeared after the check").unwrap();
        std::fs::write(dir.join(M), "sub/a\n").unwrap();
        remove_listed(&dir, M);
        assert!(!dir.join("sub").exists());
        assert!(dir.join("late").is_file());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn files_are_added_only_over_files_of_ours() {
        let dir = base("add");
        std::fs::write(dir.join("user.csv"), "mine").unwrap();
        let mut out = OutputDir::open(&dir.join("runs"), M, "corridor test").unwrap();
        out.write("a.csv", b"1").unwrap();
        out.write("a.csv", b"2").unwrap();
        std::fs::write(dir.join("runs/b.csv"), "mine").unwrap();
        let err = out.claim("b.csv").unwrap_err();
        assert!(matches!(err, OutputDirError::Foreign { .. }), "{err}");
        let again = OutputDir::open(&dir.join("runs"), M, "corridor test").unwrap();
        assert!(again.claim("a.csv").is_ok(), "the marker remembers a.csv");
        let long = "x".repeat(NAME_MAX_BYTES + 1);
        let err = again.claim(&long).unwrap_err();
        assert!(err.to_string().contains("255"), "{err}");
        assert!(OutputDir::open(&dir.join("user.csv"), M, "corridor test").is_err());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
