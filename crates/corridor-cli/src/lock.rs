//! The lock of a campaign directory: one campaign writes into a `--out` at a time.
//!
//! The lock is a file created exclusively in the directory, holding the writer's process id.
//! A lock whose process is gone (killed, crashed) is stale and is taken over with a warning;
//! a live one makes the new campaign refuse.

use crate::child::is_alive;
use crate::CliError;
use std::io::Write as _;
use std::path::{Path, PathBuf};

/// File name of the lock in a campaign directory.
pub(crate) const LOCK_FILE: &str = ".corridor-campaign.lock";

/// A lock without a readable process id younger than this is taken to be still being
/// written (its creator is between `open` and `write`), in seconds.
const UNREADABLE_GRACE_S: u64 = 10;

/// A held lock; removed on drop.
#[derive(Debug)]
pub(crate) struct DirLock {
    path: PathBuf,
}

impl DirLock {
    /// Takes the lock of `dir` (which exists).
    ///
    /// # Errors
    /// [`CliError::Input`] when another live process holds it, or the lock cannot be made.
    pub(crate) fn acquire(dir: &Path) -> Result<Self, CliError> {
        let path = dir.join(LOCK_FILE);
        for _ in 0..3 {
            match std::fs::OpenOptions::new()
                .write(true)
                .create_new(true)
                .open(&path)
            {
                Ok(mut file) => {
                    writeln!(file, "{}", std::process::id()).map_err(|e| {
                        CliError::Failed(format!("cannot write the lock {}: {e}", path.display()))
                    })?;
                    return Ok(Self { path });
                }
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                    Self::take_over_if_stale(dir, &path)?;
                }
                Err(e) => {
                    return Err(CliError::Input(format!(
                        "cannot lock {}: {e}",
                        dir.display()
                    )))
                }
            }
        }
        Err(CliError::Input(format!(
            "cannot lock {}: {} keeps reappearing (another campaign is starting there)",
            dir.display(),
            path.display()
        )))
    }

    /// Removes the lock at `path` if its process is gone; errors if it is alive.
    fn take_over_if_stale(dir: &Path, path: &Path) -> Result<(), CliError> {
        let text = std::fs::read_to_string(path).unwrap_or_default();
        let busy = |who: String| {
            CliError::Input(format!(
                "{} is being written by another campaign ({who}; lock {}): wait for it to \
                 finish or choose another --out",
                dir.display(),
                path.display()
            ))
        };
        match text.trim().parse::<u32>() {
            Ok(pid) if pid == std::process::id() || is_alive(pid) => {
                Err(busy(format!("pid {pid}")))
            }
            Ok(pid) => {
                eprintln!(
                    "warning: taking over the stale lock {} (its campaign, pid {pid}, is gone)",
                    path.display()
                );
                remove(path)
            }
            Err(_) => {
                let age = std::fs::metadata(path)
                    .and_then(|m| m.modified())
                    .ok()
                    .and_then(|t| t.elapsed().ok())
                    .map_or(0, |d| d.as_secs());
                if age < UNREADABLE_GRACE_S {
                    return Err(busy("just started".into()));
                }
                eprintln!(
                    "warning: taking over the lock {}, which names no process",
                    path.display()
                );
                remove(path)
            }
        }
    }
}

fn remove(path: &Path) -> Result<(), CliError> {
    match std::fs::remove_file(path) {
        Err(e) if e.kind() != std::io::ErrorKind::NotFound => Err(CliError::Input(format!(
            "cannot remove the stale lock {}: {e}",
            path.display()
        ))),
        _ => Ok(()),
    }
}

impl Drop for DirLock {
    fn drop(&mut self) {
        let ours = std::fs::read_to_string(&self.path)
            .is_ok_and(|t| t.trim() == std::process::id().to_string());
        if ours {
            let _ = std::fs::remove_file(&self.path);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_live_lock_is_refused_and_a_dead_one_taken_over() {
        let dir = std::env::temp_dir().join(format!("corridor-lock-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let lock = DirLock::acquire(&dir).unwrap();
        let err = DirLock::acquire(&dir).unwrap_err();
        assert!(err.message().contains("another campaign"), "{err:?}");
        drop(lock);
        assert!(!dir.join(LOCK_FILE).exists());
        // A process id that cannot be running (above Linux's pid_max).
        std::fs::write(dir.join(LOCK_FILE), "4294967\n").unwrap();
        let lock = DirLock::acquire(&dir).unwrap();
        drop(lock);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
