//! Input that cannot be meant is refused before running (status 2, naming the keys), input
//! that is odd is run with a warning: unknown keys holding strings, huge one-line files,
//! starts off the road or on an obstacle, a stop line or the lead car, speeds far over the
//! vehicle's maximum, wheelbases of 1e-300 m and 1e308 m.

mod common;
use common::*;

fn refused(dir: &std::path::Path, name: &str, scenario: &str, extra: &[&str], needles: &[&str]) {
    let file = write(dir, name, scenario);
    let out = dir.join("runs");
    let out_s = out.to_string_lossy();
    let mut args = vec!["run", file.as_str(), "--out", &out_s];
    args.extend_from_slice(extra);
    let output = corridor(&args);
    let (stdout, stderr) = text(&output);
    assert_eq!(output.status.code(), Some(2), "{name}\n{stdout}\n{stderr}");
    for needle in needles {
        assert!(
            stderr.contains(needle),
            "{name}: `{needle}` missing from {stderr}"
        );
    }
    assert!(stdout.is_empty(), "{name}: nothing ran\n{stdout}");
}

fn obstacle() -> String {
    shortened_scenario("obstacle.toml", 0.15)
}

#[test]
fn an_unknown_key_holding_a_string_is_reported_as_unknown() {
    let dir = scratch("odd-unknown-key");
    let base = obstacle();
    for (section, anchor) in [
        ("road", "kind = \"straight\"\n"),
        ("desired_speed", "kind = \"constant\"\n"),
        ("constraints", "kind = \"keep_out_circle\"\n"),
    ] {
        let text = base.replacen(anchor, &format!("{anchor}colour = \"red\"\n"), 1);
        assert_ne!(text, base, "{section}");
        refused(
            &dir,
            &format!("{section}.toml"),
            &text,
            &[],
            &["unknown field", "colour"],
        );
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_parse_error_quotes_a_short_excerpt_of_a_huge_line() {
    let dir = scratch("odd-huge-line");
    let line = format!("name = \"x\" {}\n", "y".repeat(4 << 20));
    let file = write(&dir, "huge.toml", &line);
    let output = corridor(&["run", &file, "--out", &dir.join("runs").to_string_lossy()]);
    let (_, stderr) = text(&output);
    assert_eq!(
        output.status.code(),
        Some(2),
        "{}",
        &stderr[..stderr.len().min(2000)]
    );
    assert!(stderr.len() < 4000, "{} bytes of stderr", stderr.len());
    assert!(stderr.contains("line cut at 200 characters"), "{stderr}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn starts_that_cannot_be_meant_are_refused_naming_both_keys() {
    let dir = scratch("odd-starts");
    let base = obstacle();
    let beyond = base
        .replacen("length_m = 150.0", "length_m = 80.0", 1)
        .replacen("s_m = 0.0", "s_m = 980.0", 1);
    refused(
        &dir,
        "beyond.toml",
        &beyond,
        &[],
        &["initial_state.s_m", "road.length_m", "80"],
    );
    let on_obstacle = base.replacen("s_m = 35.0", "s_m = 0.5", 1);
    refused(
        &dir,
        "on-obstacle.toml",
        &on_obstacle,
        &[],
        &["constraints[0]", "keep-out", "initial_state.s_m"],
    );
    let stop = shortened_scenario("stop_sign.toml", 0.15)
        + "\n[[constraints]]\nkind = \"stop_line\"\ns_m = 0.0\n";
    refused(
        &dir,
        "on-stop-line.toml",
        &stop,
        &[],
        &["constraints[", "stop line", "initial_state.s_m"],
    );
    let lead = shortened_scenario("following.toml", 0.15);
    let start = lead
        .lines()
        .find(|l| l.trim_start().starts_with("start_s_m"))
        .expect("following.toml has a lead car")
        .to_string();
    let lead = lead.replacen(&start, "start_s_m = 0.0", 1);
    refused(
        &dir,
        "on-lead.toml",
        &lead,
        &[],
        &["start_s_m", "lead car", "initial_state.s_m"],
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn speeds_far_over_the_maximum_are_refused_and_over_it_warned() {
    let dir = scratch("odd-speed");
    let base = obstacle();
    let far = base.replacen("speed_mps = 8.0", "speed_mps = 900.0", 1);
    refused(
        &dir,
        "far.toml",
        &far,
        &[],
        &["initial_state.speed_mps", "900", "maximum speed"],
    );
    let over = base.replacen("speed_mps = 8.0", "speed_mps = 55.0", 1);
    let file = write(&dir, "over.toml", &over);
    let output = corridor(&["run", &file, "--out", &dir.join("runs").to_string_lossy()]);
    let (stdout, stderr) = text(&output);
    assert_ne!(output.status.code(), Some(2), "{stdout}\n{stderr}");
    assert!(
        stderr.contains("warning: initial_state.speed_mps = 55"),
        "{stderr}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn wheelbases_that_cannot_be_meant_are_refused() {
    let dir = scratch("odd-wheelbase");
    let preset = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../corridor-models/presets/paper_car.toml"),
    )
    .unwrap();
    // The wheelbase alone is wrong: the body, which would be refused first for not reaching
    // the axles, is left out.
    let start = preset.find("[body]").expect("the preset has a body");
    let end = start + preset[start..].find("\n\n").expect("a blank line after it");
    let preset = format!("{}{}", &preset[..start], &preset[end + 2..]);
    for l in ["1e-300", "1e308"] {
        let text = preset
            .replacen("l_f_m = 2.67", &format!("l_f_m = {l}"), 1)
            .replacen("l_r_m = 2.10", &format!("l_r_m = {l}"), 1);
        let vehicle = write(&dir, "vehicle.toml", &text);
        refused(
            &dir,
            "obstacle.toml",
            &obstacle(),
            &["--vehicle", &vehicle],
            &["wheelbase", "MIN_WHEELBASE_M"],
        );
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
