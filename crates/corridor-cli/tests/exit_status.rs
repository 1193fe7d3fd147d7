//! The exit statuses (see `docs/cli-exit-status.md`): 3 for a run in which every step fell
//! back (with the first fallback's cause on stderr) and for a campaign with a collision or
//! a violation; 2, before running, for output names that are too long or not ours to
//! overwrite, and for an output directory that cannot be written.

mod common;
use common::*;

/// An obstacle filling the corridor 2.5 m ahead of a car at 8 m/s: no plan avoids it.
const BLOCKED: &str = r#"
name = "blocked"
duration_s = 0.3
[initial_state]
s_m = 0.0
speed_mps = 8.0
[road]
kind = "straight"
length_m = 150.0
left_m = 1.75
right_m = 1.75
[desired_speed]
kind = "constant"
speed_mps = 8.0
[[constraints]]
kind = "keep_out_circle"
s_m = 4.5
lateral_m = 0.0
radius_m = 2.0
"#;

#[test]
fn a_run_in_which_every_step_fell_back_exits_with_3_and_says_why() {
    let dir = scratch("exit-all-fallback");
    let file = write(&dir, "blocked.toml", BLOCKED);
    let out = dir.join("runs");
    // The solver's verdict is asserted: no wall-clock deadline may cut it short under load.
    let output = corridor(&[
        "run",
        &file,
        "--deadline",
        "off",
        "--footprint",
        "reference-point",
        "--out",
        &out.to_string_lossy(),
    ]);
    let (stdout, stderr) = text(&output);
    assert_eq!(output.status.code(), Some(3), "{stdout}\n{stderr}");
    assert!(
        stderr.contains("every one of the 4 steps") && stderr.contains("infeasible"),
        "{stderr}"
    );
    assert!(
        out.join("blocked_default_a1.csv").is_file(),
        "the output is written"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_file_name_over_the_limit_is_refused_before_running() {
    let dir = scratch("exit-long-name");
    let file = write(&dir, "s.toml", &shortened_scenario("stop_sign.toml", 0.15));
    let out = dir.join("runs");
    let output = corridor(&[
        "run",
        &file,
        "--comfort-weight",
        "1e300",
        "--out",
        &out.to_string_lossy(),
    ]);
    let (stdout, stderr) = text(&output);
    assert_eq!(output.status.code(), Some(2), "{stdout}\n{stderr}");
    assert!(
        stderr.contains("255") && stderr.contains("NAME_MAX"),
        "{stderr}"
    );
    assert!(stdout.is_empty(), "nothing ran: {stdout}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn run_never_overwrites_a_file_it_did_not_write() {
    let dir = scratch("exit-run-foreign");
    let file = write(&dir, "s.toml", &shortened_scenario("stop_sign.toml", 0.15));
    let out = dir.join("runs");
    std::fs::create_dir(&out).unwrap();
    std::fs::write(out.join("stop-sign_default_a1.csv"), "mine").unwrap();
    let output = corridor(&["run", &file, "--out", &out.to_string_lossy()]);
    let (stdout, stderr) = text(&output);
    assert_eq!(output.status.code(), Some(2), "{stdout}\n{stderr}");
    assert!(stderr.contains("stop-sign_default_a1.csv"), "{stderr}");
    assert_eq!(
        std::fs::read_to_string(out.join("stop-sign_default_a1.csv")).unwrap(),
        "mine"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn an_output_that_is_not_a_writable_directory_is_refused_before_running() {
    let dir = scratch("exit-unwritable");
    let file = write(&dir, "s.toml", &shortened_scenario("stop_sign.toml", 0.15));
    let not_a_dir = write(&dir, "plain-file", "x");
    for args in [
        vec!["run", file.as_str(), "--out", not_a_dir.as_str()],
        vec!["campaign", "--runs", "1", "--out", not_a_dir.as_str()],
    ] {
        let output = corridor(&args);
        let (stdout, stderr) = text(&output);
        assert_eq!(
            output.status.code(),
            Some(2),
            "{args:?}\n{stdout}\n{stderr}"
        );
        assert!(stderr.contains("not a directory"), "{stderr}");
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt as _;
        let locked = dir.join("read-only");
        std::fs::create_dir(&locked).unwrap();
        std::fs::set_permissions(&locked, std::fs::Permissions::from_mode(0o555)).unwrap();
        // Root writes anyway: then there is nothing to check.
        if std::fs::write(locked.join("probe"), "x").is_err() {
            let output = corridor(&["run", &file, "--out", &locked.to_string_lossy()]);
            let (stdout, stderr) = text(&output);
            assert_eq!(output.status.code(), Some(2), "{stdout}\n{stderr}");
            assert!(stderr.contains("cannot write"), "{stderr}");
            assert!(stdout.is_empty(), "nothing ran: {stdout}");
        }
        std::fs::set_permissions(&locked, std::fs::Permissions::from_mode(0o755)).unwrap();
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_campaign_with_a_collision_exits_with_3() {
    let dir = scratch("exit-campaign-collision");
    let shard = dir.join("shard");
    let output = one_run_campaign(&shard);
    assert_eq!(output.status.code(), Some(0), "{:?}", text(&output));
    let path = shard.join("campaign.json");
    let mut report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    report["results"][0]["obstacle_collision"] = serde_json::Value::Bool(true);
    std::fs::write(&path, report.to_string()).unwrap();
    let merged = dir.join("merged");
    let output = corridor(&[
        "campaign",
        "merge",
        &shard.to_string_lossy(),
        "--out",
        &merged.to_string_lossy(),
    ]);
    let (stdout, stderr) = text(&output);
    assert_eq!(output.status.code(), Some(3), "{stdout}\n{stderr}");
    assert!(stderr.contains("1 run(s) touched an obstacle"), "{stderr}");
    assert!(
        merged.join("campaign.json").is_file(),
        "the report is written"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn help_documents_every_exit_status() {
    let output = corridor(&["--help"]);
    let (stdout, _) = text(&output);
    for status in ["0  success", "1  a run", "2  bad usage", "3  completed"] {
        assert!(stdout.contains(status), "{status} missing from:\n{stdout}");
    }
}
