//! `corridor campaign --jobs`: SIGTERM to the parent alone (what a scheduler's `kill PID`
//! does) leaves no shard process running, and the directory is usable by the next campaign
//! (its stale lock is taken over with a warning). A campaign refuses a directory another
//! live campaign holds.
#![cfg(target_os = "linux")]

mod common;
use common::*;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// The children of process `parent` (from /proc).
fn children_of(parent: u32) -> Vec<u32> {
    let mut found = Vec::new();
    for entry in std::fs::read_dir("/proc").unwrap().flatten() {
        let Some(pid) = entry
            .file_name()
            .to_str()
            .and_then(|n| n.parse::<u32>().ok())
        else {
            continue;
        };
        let Ok(stat) = std::fs::read_to_string(format!("/proc/{pid}/stat")) else {
            continue;
        };
        let fields: Vec<&str> = stat
            .rsplit_once(')')
            .map_or(vec![], |(_, rest)| rest.split_whitespace().collect());
        if fields.get(1) == Some(&parent.to_string().as_str()) {
            found.push(pid);
        }
    }
    found
}

/// Running and not a zombie.
fn alive(pid: u32) -> bool {
    std::fs::read_to_string(format!("/proc/{pid}/stat")).is_ok_and(|stat| {
        stat.rsplit_once(')')
            .and_then(|(_, rest)| rest.split_whitespace().next())
            .is_some_and(|s| s != "Z" && s != "X")
    })
}

#[test]
fn sigterm_to_the_parent_leaves_no_shard_running() {
    let dir = scratch("jobs-sigterm");
    let out = dir.join("campaign");
    let out_s = out.to_string_lossy().into_owned();
    let mut parent = Command::new(env!("CARGO_BIN_EXE_corridor"))
        .args([
            "campaign", "--runs", "40", "--seed", "3", "--jobs", "2", "--out", &out_s,
        ])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let pid = parent.id();
    let start = Instant::now();
    let mut shards = children_of(pid);
    while shards.len() < 2 && start.elapsed() < Duration::from_secs(30) {
        std::thread::sleep(Duration::from_millis(50));
        shards = children_of(pid);
    }
    assert_eq!(shards.len(), 2, "both shards started: {shards:?}");

    let killed = Command::new("kill")
        .args(["-TERM", &pid.to_string()])
        .status()
        .unwrap();
    assert!(killed.success());
    let status = parent.wait().unwrap();
    assert!(!status.success(), "{status:?}");
    let start = Instant::now();
    while shards.iter().any(|&p| alive(p)) && start.elapsed() < Duration::from_secs(10) {
        std::thread::sleep(Duration::from_millis(50));
    }
    let survivors: Vec<u32> = shards.iter().copied().filter(|&p| alive(p)).collect();
    assert!(
        survivors.is_empty(),
        "shards outlived the parent: {survivors:?}"
    );

    // The directory is usable: the next campaign takes over the dead one's lock.
    let output = corridor(&[
        "campaign",
        "--runs",
        "2",
        "--seed",
        "3",
        "--jobs",
        "2",
        "--max-duration",
        "0.3",
        "--out",
        &out_s,
    ]);
    let (stdout, stderr) = text(&output);
    assert_eq!(output.status.code(), Some(0), "{stdout}\n{stderr}");
    assert!(stderr.contains("stale lock"), "{stderr}");
    assert!(out.join("campaign.json").is_file());
    assert!(!out.join(".corridor-campaign.lock").exists(), "released");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_directory_held_by_a_live_campaign_is_refused() {
    let dir = scratch("jobs-locked");
    let out = dir.join("campaign");
    std::fs::create_dir_all(&out).unwrap();
    // This test process stands in for a campaign that is still running.
    std::fs::write(
        out.join(".corridor-campaign.lock"),
        format!("{}\n", std::process::id()),
    )
    .unwrap();
    let output = one_run_campaign(&out);
    let (stdout, stderr) = text(&output);
    assert_eq!(output.status.code(), Some(2), "{stdout}\n{stderr}");
    assert!(stderr.contains("another campaign"), "{stderr}");
    assert!(!out.join("campaign.json").exists());
    std::fs::remove_dir_all(&dir).unwrap();
}
