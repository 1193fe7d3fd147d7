//! Resuming a campaign directory without a batch system: `corridor campaign --jobs` records
//! the campaign in a manifest; a shard whose report was cut short (a shard killed while its
//! file was copied, a full disk) is reported corrupt by `campaign status` (exit 4), refused by
//! `campaign merge`, and run again — alone — by rerunning the campaign, which gives the same
//! merged report. Another campaign into the directory is refused naming what differs; `submit`
//! without `sbatch` is a named error, and its other engines write or print their commands.

mod common;
use common::*;
use std::path::Path;

const BASE: [&str; 9] = [
    "campaign",
    "--runs",
    "4",
    "--seed",
    "11",
    "--max-duration",
    "0.3",
    "--backend",
    "sqp-rti",
];

fn campaign(extra: &[&str], out: &Path) -> std::process::Output {
    let out = out.to_string_lossy();
    let mut args = BASE.to_vec();
    args.extend_from_slice(extra);
    args.extend_from_slice(&["--out", &out]);
    corridor(&args)
}

fn ok(output: &std::process::Output) -> bool {
    matches!(output.status.code(), Some(0 | 3))
}

#[test]
fn a_truncated_shard_is_reported_and_run_again_alone() {
    let dir = scratch("resume");
    let out = dir.join("c");
    let out_s = out.to_string_lossy().into_owned();
    let first = campaign(&["--jobs", "2"], &out);
    assert!(ok(&first), "{:?}", text(&first));
    assert!(out.join("campaign.manifest.json").is_file());
    let merged = campaign_report(&out);
    let shard0 = out.join("shards/shard-0-of-2/campaign.json");
    let shard1 = out.join("shards/shard-1-of-2/campaign.json");
    let kept = std::fs::read(&shard0).unwrap();
    let whole = std::fs::read(&shard1).unwrap();
    std::fs::write(&shard1, &whole[..whole.len() / 2]).unwrap();

    let status = corridor(&["campaign", "status", &out_s]);
    let (stdout, stderr) = text(&status);
    assert_eq!(status.status.code(), Some(4), "{stdout}\n{stderr}");
    assert!(stdout.contains("done 1, missing 0, corrupt 1"), "{stdout}");
    assert!(stderr.contains("corrupt shard(s) 1"), "{stderr}");

    let merge = corridor(&["campaign", "merge", &out_s, "--out", &out_s]);
    let (_, stderr) = text(&merge);
    assert_eq!(merge.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("incomplete") && stderr.contains("corrupt shard(s) 1"),
        "{stderr}"
    );

    let again = campaign(&["--jobs", "2"], &out);
    let (_, stderr) = text(&again);
    assert!(ok(&again), "{stderr}");
    assert!(stderr.contains("shard 1/2 runs again"), "{stderr}");
    assert_eq!(
        std::fs::read(&shard0).unwrap(),
        kept,
        "the complete shard is kept as it was (its timing too), not run again"
    );
    assert_eq!(
        without_timing(&campaign_report(&out)),
        without_timing(&merged)
    );
    let status = corridor(&["campaign", "status", &out_s]);
    assert_eq!(status.status.code(), Some(0), "{:?}", text(&status));

    // Another campaign over these results is refused, naming the parameter.
    for (extra, what) in [
        (
            &["--jobs", "2", "--planner-car", "paper"][..],
            "planner_car",
        ),
        (&["--jobs", "3"][..], "shards"),
    ] {
        let other = campaign(extra, &out);
        let (_, stderr) = text(&other);
        assert_eq!(other.status.code(), Some(2), "{extra:?}: {stderr}");
        assert!(
            stderr.contains("another campaign") && stderr.contains(&format!("its {what} is")),
            "{extra:?}: {stderr}"
        );
    }
    assert_eq!(
        without_timing(&campaign_report(&out)),
        without_timing(&merged)
    );

    // Submitting the same campaign again: nothing left but the merge.
    let submit = corridor(&[
        "campaign",
        "submit",
        "--engine",
        "parallel",
        "--shards",
        "2",
        "--runs",
        "4",
        "--seed",
        "11",
        "--max-duration",
        "0.3",
        "--backend",
        "sqp-rti",
        "--out",
        &out_s,
    ]);
    let (stdout, stderr) = text(&submit);
    assert_eq!(submit.status.code(), Some(0), "{stdout}\n{stderr}");
    assert!(stdout.contains("0 of 2 shards to run"), "{stdout}");
    assert!(stdout.contains("campaign merge"), "{stdout}");
    assert!(!stdout.contains("parallel "), "{stdout}");

    let not_a_campaign = corridor(&["campaign", "status", &dir.to_string_lossy()]);
    assert_eq!(not_a_campaign.status.code(), Some(2));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn submit_writes_its_scripts_and_names_a_missing_sbatch() {
    let dir = scratch("submit");
    let args = |engine: &'static str, out: &Path| -> Vec<String> {
        [
            "campaign", "submit", "--engine", engine, "--shards", "3", "--runs", "6", "--seed",
            "4", "--out",
        ]
        .iter()
        .map(|s| s.to_string())
        .chain([out.to_string_lossy().into_owned()])
        .collect()
    };
    let run = |args: &[String], path: Option<&str>| {
        let mut cmd = std::process::Command::new(env!("CARGO_BIN_EXE_corridor"));
        cmd.args(args);
        if let Some(p) = path {
            cmd.env("PATH", p);
        }
        cmd.output().unwrap()
    };

    // No sbatch on the PATH: a failure naming it, after the scripts are written.
    let slurm = dir.join("slurm");
    let output = run(&args("slurm", &slurm), Some(""));
    let (stdout, stderr) = text(&output);
    assert_eq!(output.status.code(), Some(1), "{stdout}\n{stderr}");
    assert!(stderr.contains("`sbatch`"), "{stderr}");
    let array = std::fs::read_to_string(slurm.join("campaign.sbatch")).unwrap();
    assert!(array.contains("#SBATCH --array=0-2"), "{array}");
    assert!(slurm.join("merge.sbatch").is_file());

    // --dry-run prints the two sbatch commands.
    let mut dry = args("slurm", &slurm);
    dry.extend(["--dry-run".into(), "--time-limit".into(), "10".into()]);
    let output = run(&dry, Some(""));
    let (stdout, stderr) = text(&output);
    assert_eq!(output.status.code(), Some(0), "{stdout}\n{stderr}");
    assert!(
        stdout.contains("sbatch --parsable --dependency=afterok:"),
        "{stdout}"
    );
    let array = std::fs::read_to_string(slurm.join("campaign.sbatch")).unwrap();
    assert!(array.contains("#SBATCH --time=10"), "{array}");

    let kube = dir.join("kube");
    let output = run(&args("kubernetes", &kube), None);
    let (stdout, stderr) = text(&output);
    assert_eq!(output.status.code(), Some(0), "{stdout}\n{stderr}");
    let yaml = std::fs::read_to_string(kube.join("campaign-job.yaml")).unwrap();
    assert!(
        yaml.contains("completionMode: Indexed") && yaml.contains("completions: 3"),
        "{yaml}"
    );
    assert!(stdout.contains("kubectl apply -f"), "{stdout}");

    let output = run(&args("parallel", &dir.join("par")), None);
    let (stdout, _) = text(&output);
    assert!(
        stdout.contains("seq 0 2 | parallel ") && stdout.contains("--shard {}/3"),
        "{stdout}"
    );

    // More shards than runs is a usage error.
    let mut many = args("parallel", &dir.join("many"));
    many[5] = "7".into();
    let output = run(&many, None);
    assert_eq!(output.status.code(), Some(2), "{:?}", text(&output));
    std::fs::remove_dir_all(&dir).unwrap();
}
