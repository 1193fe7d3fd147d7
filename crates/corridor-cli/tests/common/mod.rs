//! Helpers shared by the integration tests: the real `corridor` binary, scratch
//! directories, and shortened copies of the shipped scenarios.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// Runs the `corridor` binary with `args`.
pub fn corridor(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_corridor"))
        .args(args)
        .output()
        .expect("the corridor binary runs")
}

/// Stdout and stderr as text.
pub fn text(output: &Output) -> (String, String) {
    (
        String::from_utf8_lossy(&output.stdout).into_owned(),
        String::from_utf8_lossy(&output.stderr).into_owned(),
    )
}

/// `corridor campaign` of one run cut to 0.3 s into `out`: the smallest real campaign.
pub fn one_run_campaign(out: &Path) -> Output {
    let out = out.to_string_lossy();
    corridor(&[
        "campaign",
        "--runs",
        "1",
        "--max-duration",
        "0.3",
        "--out",
        &out,
    ])
}

/// A fresh, empty scratch directory for test `name`.
pub fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("corridor-cli-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("scratch directory");
    dir
}

/// The text of a shipped scenario file (`examples/scenarios/<file>`).
pub fn shipped_scenario(file: &str) -> String {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../examples/scenarios")
        .join(file);
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// A shipped scenario with its `duration_s` replaced by `seconds`.
pub fn shortened_scenario(file: &str, seconds: f64) -> String {
    let text = shipped_scenario(file);
    let mut replaced = 0;
    let out: Vec<String> = text
        .lines()
        .map(|l| {
            if l.trim_start().starts_with("duration_s") {
                replaced += 1;
                format!("duration_s = {seconds:?}")
            } else {
                l.to_string()
            }
        })
        .collect();
    assert_eq!(replaced, 1, "{file} has one duration_s line");
    out.join("\n") + "\n"
}

/// Writes `contents` to `dir/name` and returns the path as a string.
pub fn write(dir: &Path, name: &str, contents: &str) -> String {
    let path = dir.join(name);
    std::fs::write(&path, contents).expect("write test file");
    path.to_string_lossy().into_owned()
}

/// The campaign report `campaign.json` in `dir`, parsed.
pub fn campaign_report(dir: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(dir.join("campaign.json")).expect("campaign.json");
    serde_json::from_str(&text).expect("campaign.json is JSON")
}

/// The JSON without its wall-clock fields (every `timing` object).
pub fn without_timing(v: &serde_json::Value) -> serde_json::Value {
    use serde_json::Value;
    match v {
        Value::Object(m) => Value::Object(
            m.iter()
                .filter(|(k, _)| k.as_str() != "timing")
                .map(|(k, v)| (k.clone(), without_timing(v)))
                .collect(),
        ),
        Value::Array(a) => Value::Array(a.iter().map(without_timing).collect()),
        other => other.clone(),
    }
}
