//! Fuzzing what a campaign reads from outside: `--shard` and `--replay` text, and shard
//! files (`campaign.json`) with any number in their header and their results. Nothing
//! panics or allocates by an unchecked number; an accepted shard is `K/N` with `K < N`;
//! `merge` refuses a header over [`MAX_RUNS`] and results beyond the campaign's runs.
//!
//! Bounded here; a longer run:
//! `PROPTEST_CASES=100000 cargo test --release -p corridor-experiments --test fuzz_campaign`.

use corridor_experiments::campaign::{
    merge, parse_replay, CampaignConfig, CampaignReport, Shard, MAX_RUNS,
};
use proptest::prelude::*;
use serde_json::Value;

fn cases(default: u32) -> ProptestConfig {
    let n = std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default);
    ProptestConfig::with_cases(n)
}

/// A real shard report's JSON (the results are blank runs: nothing is simulated).
fn shard_json(runs: u64, shard: Shard) -> Value {
    let config = CampaignConfig::new(5, runs, "ipopt");
    let text = CampaignReport::new(config, Some(shard), Vec::new())
        .to_json()
        .unwrap();
    serde_json::from_str(&text).unwrap()
}

/// Numbers that break naive code: 0, 1, limits, and the largest integers.
fn awkward_u64() -> impl Strategy<Value = u64> {
    prop_oneof![
        Just(0u64),
        Just(1),
        Just(MAX_RUNS),
        Just(MAX_RUNS + 1),
        Just(400_000_000),
        Just(u64::from(u32::MAX)),
        Just(u64::MAX),
        0u64..64,
        any::<u64>(),
    ]
}

proptest! {
    #![proptest_config(cases(2000))]

    #[test]
    fn shard_and_replay_text_never_panics(text in ".{0,24}", k in awkward_u64(), n in awkward_u64()) {
        for t in [text.clone(), format!("{k}/{n}"), format!("{k}/{n}{text}")] {
            if let Ok(sh) = Shard::parse(&t) {
                prop_assert!(sh.index < sh.count, "{t}: {sh:?}");
                prop_assert!(sh.check().is_ok());
                prop_assert_eq!(sh.len(64), sh.indices(64).count() as u64);
            }
            let _ = parse_replay(&t);
            let _ = parse_replay(&format!("{k}:{n}"));
        }
    }

    #[test]
    fn shard_files_with_any_header_never_panic(
        runs in awkward_u64(),
        index in awkward_u64(),
        count in awkward_u64(),
        result_index in awkward_u64(),
        results in 0usize..4,
    ) {
        let mut json = shard_json(4, Shard { index: 0, count: 1 });
        json["config"]["runs"] = Value::from(runs);
        json["shard"] = serde_json::json!({ "index": index, "count": count });
        let config = CampaignConfig::new(5, 4, "ipopt");
        let template = corridor_experiments::campaign::run_case(
            &config.case(0), "nonesuch", None).1;
        let mut listed = Vec::new();
        for i in 0..results {
            let mut r = serde_json::to_value(&template).unwrap();
            r["index"] = Value::from(if i == 0 { result_index } else { i as u64 });
            listed.push(r);
        }
        json["results"] = Value::Array(listed);
        let Ok(report) = CampaignReport::from_json(&json.to_string()) else {
            return Ok(());
        };
        match merge(vec![report]) {
            Ok(merged) => {
                prop_assert!(merged.config.runs <= MAX_RUNS);
                prop_assert_eq!(merged.results.len() as u64, merged.config.runs);
            }
            Err(e) => {
                let text = e.to_string();
                prop_assert!(!text.is_empty());
                if runs > MAX_RUNS {
                    prop_assert!(text.contains("MAX_RUNS"), "{}", text);
                }
            }
        }
    }
}
