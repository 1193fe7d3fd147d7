//! `corridor campaign`: a tiny campaign (4 runs cut to 1.5 s) run at once, as two shards
//! merged, and as `--jobs 2`, gives the same `campaign.json` (wall-clock `timing` aside) with
//! sensible counts and no panics; `merge` refuses shards of other campaigns; `--replay`
//! reproduces one run's result and writes its files.

mod common;
use common::*;
use serde_json::Value;
use std::path::Path;

const RUNS: &str = "4";
const SEED: &str = "11";
const CAP: &str = "1.5";

fn campaign(extra: &[&str], out: &Path) -> Value {
    let mut args = vec![
        "campaign",
        "--runs",
        RUNS,
        "--seed",
        SEED,
        "--max-duration",
        CAP,
    ];
    args.extend_from_slice(extra);
    let out_s = out.to_string_lossy();
    args.extend_from_slice(&["--out", &out_s]);
    let output = corridor(&args);
    let (stdout, stderr) = text(&output);
    assert_eq!(
        output.status.code(),
        Some(0),
        "{args:?}\nstdout: {stdout}\nstderr: {stderr}"
    );
    assert!(out.join("campaign.md").is_file());
    campaign_report(out)
}

#[test]
fn shards_jobs_and_merge_equal_the_single_run() {
    let dir = scratch("campaign");
    let whole = campaign(&[], &dir.join("whole"));

    // Sensible counts: 4 runs of 1.5 s / 0.075 s = 20 steps each, every step has a status.
    let t = &whole["totals"];
    assert_eq!(t["runs"], 4, "{t}");
    assert_eq!(t["completed"], 4, "{t}");
    assert_eq!(t["panics"], 0, "{t}");
    assert_eq!(t["errors"], 0, "{t}");
    assert_eq!(t["steps"], 80, "{t}");
    let statuses: u64 = t["status_counts"]
        .as_object()
        .unwrap()
        .values()
        .map(|v| v.as_u64().unwrap())
        .sum();
    assert_eq!(statuses, 80, "{t}");
    let results = whole["results"].as_array().unwrap();
    let indices: Vec<u64> = results
        .iter()
        .map(|r| r["index"].as_u64().unwrap())
        .collect();
    assert_eq!(indices, [0, 1, 2, 3]);
    assert!(whole["shard"].is_null());
    // The planner car is part of the campaign: the paper car with a dry road's limits.
    let car = &whole["config"]["planner_car"];
    assert_eq!(car["l_f_m"], 2.67, "{car}");
    assert_eq!(car["limits"]["lateral_accel_max_mps2"], 4.0, "{car}");
    assert_eq!(car["limits"]["steer_rate_max_radps"], 0.5, "{car}");
    assert!(whole["config"]["deadline_ms"].is_null());
    assert_eq!(t["timing"]["deadline_misses"], 0, "{t}");

    // Two shards in two processes, merged.
    let s0 = campaign(&["--shard", "0/2"], &dir.join("s0"));
    let s1 = campaign(&["--shard", "1/2"], &dir.join("s1"));
    assert_eq!(s0["results"].as_array().unwrap().len(), 2);
    assert_eq!(s1["shard"]["index"], 1);
    let merged_dir = dir.join("merged");
    let output = corridor(&[
        "campaign",
        "merge",
        &dir.join("s1").to_string_lossy(),
        &dir.join("s0").to_string_lossy(),
        "--out",
        &merged_dir.to_string_lossy(),
    ]);
    assert_eq!(output.status.code(), Some(0), "{:?}", text(&output));
    let merged = campaign_report(&merged_dir);
    assert_eq!(without_timing(&merged), without_timing(&whole));

    // --jobs 2: two child processes and a merge.
    let jobs = campaign(&["--jobs", "2"], &dir.join("jobs"));
    assert_eq!(without_timing(&jobs), without_timing(&whole));
    assert!(dir.join("jobs/shards/shard-1-of-2/campaign.json").is_file());

    // Shards of another campaign are refused, naming what differs.
    for (key, value, what) in [("seed", 12, "seed"), ("runs", 5, "runs")] {
        let mut other = s1.clone();
        other["config"][key] = Value::from(value);
        let other_dir = dir.join(format!("other-{key}"));
        std::fs::create_dir_all(&other_dir).unwrap();
        std::fs::write(other_dir.join("campaign.json"), other.to_string()).unwrap();
        let output = corridor(&[
            "campaign",
            "merge",
            &dir.join("s0").to_string_lossy(),
            &other_dir.to_string_lossy(),
            "--out",
            &dir.join("bad").to_string_lossy(),
        ]);
        let (_, stderr) = text(&output);
        assert_eq!(output.status.code(), Some(2), "{stderr}");
        assert!(
            stderr.contains(what) && stderr.contains("differs"),
            "{stderr}"
        );
    }
    // A missing shard is refused too.
    let output = corridor(&[
        "campaign",
        "merge",
        &dir.join("s0").to_string_lossy(),
        "--out",
        &dir.join("bad").to_string_lossy(),
    ]);
    let (_, stderr) = text(&output);
    assert_eq!(output.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("missing"), "{stderr}");

    // Replay of run 2 gives the campaign's result for it and writes its files.
    let replay_dir = dir.join("replay");
    let output = corridor(&[
        "campaign",
        "--replay",
        &format!("{SEED}:2"),
        "--max-duration",
        CAP,
        "--out",
        &replay_dir.to_string_lossy(),
    ]);
    let (stdout, stderr) = text(&output);
    assert_eq!(output.status.code(), Some(0), "{stdout}\n{stderr}");
    let stem = format!("replay_{SEED}_2");
    for ext in ["csv", "summary.json", "result.json", "case.json", "toml"] {
        let f = replay_dir.join(format!("{stem}.{ext}"));
        assert!(f.is_file(), "{} missing; {stdout}", f.display());
    }
    let csv = std::fs::read_to_string(replay_dir.join(format!("{stem}.csv"))).unwrap();
    assert_eq!(
        csv.lines().count(),
        1 + 20 + 1,
        "header, 20 periods, final state"
    );
    let replayed: Value = serde_json::from_str(
        &std::fs::read_to_string(replay_dir.join(format!("{stem}.result.json"))).unwrap(),
    )
    .unwrap();
    assert_eq!(without_timing(&replayed), without_timing(&results[2]));
    // The scenario file loads as a scenario (`corridor run` can drive it).
    let toml_path = replay_dir.join(format!("{stem}.toml"));
    assert!(
        runs_as_a_scenario(&toml_path),
        "{} is not a valid scenario",
        toml_path.display()
    );

    std::fs::remove_dir_all(&dir).unwrap();
}

/// Whether `corridor run` accepts the scenario file and drives it (cut to one period).
fn runs_as_a_scenario(path: &Path) -> bool {
    let text = std::fs::read_to_string(path).unwrap();
    // Cut the run to one period so the check costs nothing.
    let short: String = text
        .lines()
        .map(|l| {
            if l.starts_with("duration_s") {
                "duration_s = 0.075".to_string()
            } else {
                l.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join("\n");
    let dir = path.parent().unwrap().join("run");
    let file = write(path.parent().unwrap(), "short.toml", &short);
    let output = corridor(&["run", &file, "--out", &dir.to_string_lossy()]);
    output.status.code() == Some(0)
}

/// With `--deadline-ms` the planner has that budget per step, and the misses are counted
/// under `timing` (a budget of 1 µs: every step misses it, whatever the machine), the
/// deadline is part of the campaign and of the replay command, and the paper car can be
/// chosen instead of the default one.
#[test]
fn a_deadline_is_counted_under_timing() {
    let dir = scratch("campaign-deadline");
    let out = dir.join("tiny");
    let args = [
        "campaign",
        "--runs",
        "1",
        "--seed",
        SEED,
        "--max-duration",
        "0.3",
        "--deadline-ms",
        "0.001",
        "--planner-car",
        "paper",
        "--out",
        &out.to_string_lossy(),
    ];
    let output = corridor(&args);
    let (stdout, stderr) = text(&output);
    assert_eq!(output.status.code(), Some(0), "{stdout}\n{stderr}");
    let report = campaign_report(&out);
    let t = &report["totals"];
    assert_eq!(t["steps"], 4, "{t}");
    assert_eq!(t["timing"]["deadline_misses"], 4, "{t}");
    assert_eq!(t["timing"]["runs_with_deadline_misses"], 1, "{t}");
    let r = &report["results"][0];
    assert_eq!(
        r["timing"]["deadline_miss_steps"],
        serde_json::json!([0, 1, 2, 3])
    );
    // Every step ran out before a solve converged: the fallback plan, labelled so.
    let statuses = t["status_counts"].as_object().unwrap();
    assert!(
        statuses.keys().all(|k| k.contains("timelimit")),
        "{statuses:?}"
    );
    assert_eq!(report["config"]["deadline_ms"], 0.001);
    assert!(report["config"]["planner_car"]["limits"]["lateral_accel_max_mps2"].is_null());
    let md = std::fs::read_to_string(out.join("campaign.md")).unwrap();
    assert!(md.contains("not reproducible"), "{md}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn bad_campaign_arguments_are_input_errors() {
    for args in [
        &["campaign", "--shard", "2/2"][..],
        &["campaign", "--shard", "x"][..],
        &["campaign", "--replay", "7-3"][..],
        &["campaign", "--runs", "0"][..],
        &["campaign", "--jobs", "0"][..],
        &["campaign", "--backend", "nonesuch"][..],
        &["campaign", "--deadline-ms", "0"][..],
        &["campaign", "--deadline-ms", "-3"][..],
        &["campaign", "--planner-car", "nonesuch"][..],
    ] {
        let output = corridor(args);
        let (_, stderr) = text(&output);
        assert_eq!(output.status.code(), Some(2), "{args:?}: {stderr}");
        assert!(!stderr.is_empty());
    }
}

/// Run counts that used to abort (capacity overflow, a 3.2 GB allocation) are refused with
/// the limit's name, on the command line and in a shard file's header.
#[test]
fn huge_run_counts_are_refused_naming_the_limit() {
    for runs in ["18446744073709551615", "400000000"] {
        let output = corridor(&["campaign", "--runs", runs]);
        let (_, stderr) = text(&output);
        assert_eq!(output.status.code(), Some(2), "{runs}: {stderr}");
        assert!(
            stderr.contains("MAX_RUNS") && stderr.contains(runs),
            "{stderr}"
        );
    }
    let dir = scratch("campaign-huge-header");
    let shard = dir.join("shard");
    let output = one_run_campaign(&shard);
    assert_eq!(output.status.code(), Some(0), "{:?}", text(&output));
    let path = shard.join("campaign.json");
    let mut report: Value = serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    report["config"]["runs"] = Value::from(400_000_000u64);
    std::fs::write(&path, report.to_string()).unwrap();
    let merged = dir.join("merged");
    let output = corridor(&[
        "campaign",
        "merge",
        &shard.to_string_lossy(),
        "--out",
        &merged.to_string_lossy(),
    ]);
    let (_, stderr) = text(&output);
    assert_eq!(output.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("MAX_RUNS") && stderr.contains("400000000"),
        "{stderr}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}
