//! Fuzzing `corridor campaign`'s arguments through the real parser: any text or awkward
//! number for `--runs`, `--shard`, `--jobs`, `--seed`, `--replay`, `--max-duration` and
//! `--deadline-ms` is either accepted within its documented range or refused as a usage
//! error (status 2) — never a panic. `--runs` over the limit is refused at parse time.
//!
//! A longer run: `PROPTEST_CASES=100000 cargo test --release -p corridor-cli --test fuzz_campaign_args`.

use clap::Parser as _;
use corridor_cli::Cli;
use proptest::prelude::*;

fn cases(default: u32) -> ProptestConfig {
    let n = std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default);
    ProptestConfig::with_cases(n)
}

fn value() -> impl Strategy<Value = String> {
    prop_oneof![
        Just("18446744073709551615".to_string()),
        Just("18446744073709551616".to_string()),
        Just("400000000".to_string()),
        Just("1000001".to_string()),
        Just("-1".to_string()),
        Just("nan".to_string()),
        Just("1e308".to_string()),
        Just("0/0".to_string()),
        Just("1:18446744073709551615".to_string()),
        any::<u64>().prop_map(|n| n.to_string()),
        any::<f64>().prop_map(|x| x.to_string()),
        (any::<u64>(), any::<u64>()).prop_map(|(k, n)| format!("{k}/{n}")),
        ".{0,12}",
    ]
}

const FLAGS: [&str; 7] = [
    "--runs",
    "--shard",
    "--jobs",
    "--seed",
    "--replay",
    "--max-duration",
    "--deadline-ms",
];

proptest! {
    #![proptest_config(cases(3000))]

    #[test]
    fn campaign_arguments_parse_or_are_usage_errors(
        flag in 0..FLAGS.len(),
        v in value(),
        other in 0..FLAGS.len(),
        w in value(),
    ) {
        let args = ["corridor", "campaign", FLAGS[flag], v.as_str(), FLAGS[other], w.as_str()];
        if let Err(e) = Cli::try_parse_from(args) {
            prop_assert_eq!(e.exit_code(), 2, "{:?}: {}", args, e);
        }
        if FLAGS[flag] == "--runs" {
            if let Ok(n) = v.trim().parse::<u64>() {
                let one = Cli::try_parse_from(["corridor", "campaign", "--runs", v.as_str()]);
                prop_assert_eq!(one.is_ok(), (1..=1_000_000).contains(&n), "--runs {}", v);
            }
        }
    }
}
