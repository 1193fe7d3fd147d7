//! `corridor reproduce` (with every run cut short) writes the whole output directory and
//! prints the table; it refuses to replace a directory that is not its own.

mod common;
use common::*;

#[test]
fn reproduce_writes_everything_and_prints_the_table() {
    let dir = scratch("reproduce");
    let out = dir.join("out");
    let output = corridor(&[
        "reproduce",
        "--out",
        &out.to_string_lossy(),
        "--max-duration",
        "0.3",
    ]);
    let (stdout, stderr) = text(&output);
    assert_eq!(
        output.status.code(),
        Some(0),
        "stdout: {stdout}\nstderr: {stderr}"
    );
    // Two tables, each a header (the separator does not start with "| ") and its runs: the
    // paper's 16, then the 5 scenarios beyond the paper with both formulations.
    let rows: Vec<&str> = stdout.lines().filter(|l| l.starts_with("| ")).collect();
    assert_eq!(rows.len(), 1 + 16 + 1 + 10, "{stdout}");
    assert!(rows[0].contains("max lat. err (m)"));
    assert!(stdout.contains("### Beyond the paper"), "{stdout}");
    for name in [
        "double-lane-change",
        "stop-sign",
        "following",
        "obstacle",
        "lead-brakes-to-crawl",
        "lead-stop-and-go",
        "slow-lead",
        "slow-lead-curve",
        "lead-brakes-curve",
    ] {
        assert!(rows
            .iter()
            .any(|r| r.starts_with(&format!("| {name} | paper"))));
        assert!(rows
            .iter()
            .any(|r| r.starts_with(&format!("| {name} | default"))));
    }
    assert!(stderr.contains("26 runs"), "{stderr}");
    for file in [
        "summary.json",
        "summary.md",
        "fig09_dlc_paths.png",
        "fig_obstacle_path.svg",
        "double-lane-change_paper_a0.01.csv",
        "obstacle_default_a1.csv",
    ] {
        assert!(out.join(file).is_file(), "{file} missing");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn reproduce_refuses_a_foreign_directory() {
    let dir = scratch("reproduce-foreign");
    let notes = write(&dir, "notes.txt", "keep me");
    let output = corridor(&[
        "reproduce",
        "--out",
        &dir.to_string_lossy(),
        "--max-duration",
        "0.3",
    ]);
    let (_, stderr) = text(&output);
    assert_eq!(output.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("refusing to replace"), "{stderr}");
    assert_eq!(std::fs::read_to_string(notes).unwrap(), "keep me");
    std::fs::remove_dir_all(&dir).unwrap();
}
