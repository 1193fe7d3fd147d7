//! Child processes that die with their parent: `corridor campaign --jobs` must not leave
//! shards running (and later overwriting a new campaign's shards) when the parent is killed.
//!
//! The children stay in the parent's process group (a signal to the group reaches them all);
//! on Linux each child also asks the kernel for `SIGKILL` when its parent dies
//! (`PR_SET_PDEATHSIG`), which covers a signal to the parent alone (`kill PID`, systemd).
#![allow(unsafe_code)]

use std::process::Command;

/// Makes the child started by `cmd` die when this process dies (Linux; elsewhere the
/// children only share the process group).
pub(crate) fn die_with_parent(cmd: &mut Command) {
    #[cfg(target_os = "linux")]
    {
        use std::os::unix::process::CommandExt as _;
        let parent = std::process::id();
        // SAFETY: the closure runs in the forked child before `exec`, where only
        // async-signal-safe functions may be called: it calls `prctl` and `getppid` (both
        // async-signal-safe system calls), allocates nothing and takes no lock. It captures
        // only a `u32` by value, so it reads no memory shared with other threads.
        unsafe {
            cmd.pre_exec(move || {
                if libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGKILL, 0, 0, 0) != 0 {
                    return Err(std::io::Error::last_os_error());
                }
                // The parent may have died between `fork` and `prctl`: then nothing would
                // ever send the signal.
                if u32::try_from(libc::getppid()).ok() != Some(parent) {
                    return Err(std::io::Error::other(
                        "the parent exited before the child started",
                    ));
                }
                Ok(())
            });
        }
    }
    #[cfg(not(target_os = "linux"))]
    let _ = cmd;
}

/// Whether process `pid` is running (a zombie counts as gone). Unknown platforms: assume
/// it is (a lock is then never taken over silently).
pub(crate) fn is_alive(pid: u32) -> bool {
    #[cfg(target_os = "linux")]
    {
        match std::fs::read_to_string(format!("/proc/{pid}/stat")) {
            // The state follows the parenthesised command name, which may contain spaces.
            Ok(stat) => !matches!(
                stat.rsplit_once(')')
                    .and_then(|(_, rest)| rest.split_whitespace().next()),
                Some("Z" | "X")
            ),
            Err(_) => false,
        }
    }
    #[cfg(not(target_os = "linux"))]
    {
        let _ = pid;
        true
    }
}
