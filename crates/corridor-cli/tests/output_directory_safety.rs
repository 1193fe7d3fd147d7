//! `reproduce` and `compare` replace their `--out` only when it holds nothing but what their
//! marker lists: a file added by the user, or any file next to an empty marker, makes them
//! refuse before running, name the file, and leave everything in place.

mod common;
use common::*;
use std::path::Path;

fn refused(args: &[&str], dir: &Path, file: &str) {
    let output = corridor(args);
    let (stdout, stderr) = text(&output);
    assert_eq!(
        output.status.code(),
        Some(2),
        "{args:?}\n{stdout}\n{stderr}"
    );
    assert!(
        stderr.contains(file) && stderr.contains("refusing"),
        "{stderr}"
    );
    assert_eq!(std::fs::read_to_string(dir.join(file)).unwrap(), "mine");
}

#[test]
fn reproduce_keeps_a_file_added_to_its_output() {
    let dir = scratch("safety-added");
    let out = dir.join("out");
    std::fs::create_dir(&out).unwrap();
    std::fs::write(out.join("summary.md"), "ours").unwrap();
    std::fs::write(out.join(".corridor-reproduce"), "summary.md\n").unwrap();
    std::fs::write(out.join("notes.txt"), "mine").unwrap();
    let out_s = out.to_string_lossy();
    refused(
        &["reproduce", "--out", &out_s, "--max-duration", "0.1"],
        &out,
        "notes.txt",
    );
    assert_eq!(
        std::fs::read_to_string(out.join("summary.md")).unwrap(),
        "ours"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn reproduce_keeps_the_files_next_to_an_empty_marker() {
    let dir = scratch("safety-empty-marker");
    let out = dir.join("out");
    std::fs::create_dir(&out).unwrap();
    std::fs::write(out.join(".corridor-reproduce"), "").unwrap();
    std::fs::write(out.join("thesis.tex"), "mine").unwrap();
    let out_s = out.to_string_lossy();
    refused(
        &["reproduce", "--out", &out_s, "--max-duration", "0.1"],
        &out,
        "thesis.tex",
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn compare_keeps_a_file_added_to_its_output() {
    let dir = scratch("safety-compare");
    let out = dir.join("cmp");
    std::fs::create_dir(&out).unwrap();
    std::fs::write(out.join(".corridor-compare"), "compare.md\n").unwrap();
    std::fs::write(out.join("compare.md"), "ours").unwrap();
    std::fs::write(out.join("data.csv"), "mine").unwrap();
    let out_s = out.to_string_lossy();
    refused(
        &["compare", "--out", &out_s, "--max-duration", "0.1"],
        &out,
        "data.csv",
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn campaign_never_overwrites_a_report_it_did_not_write() {
    let dir = scratch("safety-campaign");
    std::fs::write(dir.join("campaign.json"), "mine").unwrap();
    let out_s = dir.to_string_lossy();
    refused(
        &[
            "campaign",
            "--runs",
            "1",
            "--max-duration",
            "0.3",
            "--out",
            &out_s,
        ],
        &dir,
        "campaign.json",
    );
    std::fs::remove_dir_all(&dir).unwrap();
}
