//! Fuzzing the vehicle TOML parser with proptest: the shipped presets with one key removed,
//! retyped, set to any number (NaN, ±inf, huge, tiny, negative, …) or an unknown key added,
//! and arbitrary text. Nothing panics; every refusal names the key that was changed; every
//! accepted file builds its model and survives a round trip.
//!
//! Bounded here (a few thousand cases, about a second in release); a longer run:
//! `PROPTEST_CASES=200000 cargo test --release -p corridor-models --test fuzz_vehicle_config`.

use corridor_models::{
    validate_limits, ConfigError, DynamicBicycle, KinematicBicycle, ModelKind, VehicleConfig,
    PAPER_CAR_TOML, SEDAN_TOML, TRUCK_TOML,
};
use proptest::prelude::*;

fn cases(default: u32) -> ProptestConfig {
    let n = std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default);
    ProptestConfig::with_cases(n)
}

const BASES: [&str; 3] = [PAPER_CAR_TOML, SEDAN_TOML, TRUCK_TOML];

/// One change to a valid file.
#[derive(Clone, Debug)]
enum Mutation {
    /// Remove the key (`section.key`, or a top-level key or section).
    Remove(String),
    /// Give the key a value of another type.
    Retype(String, toml::Value),
    /// Give the key a number.
    Number(String, f64),
    /// Add an unknown key to a section (or at the top level when the section is empty).
    Unknown(String),
}

/// Every key of the file as a dotted path: sections, and the leaves within them.
fn paths(table: &toml::Table) -> Vec<String> {
    let mut out = Vec::new();
    for (k, v) in table {
        out.push(k.clone());
        if let toml::Value::Table(t) = v {
            out.extend(t.keys().map(|leaf| format!("{k}.{leaf}")));
        }
    }
    out
}

fn non_number() -> impl Strategy<Value = toml::Value> {
    prop_oneof![
        "[a-z ]{0,8}".prop_map(toml::Value::String),
        any::<bool>().prop_map(toml::Value::Boolean),
        Just(toml::Value::Array(vec![toml::Value::Float(1.0)])),
        Just(toml::Value::Table(toml::Table::new())),
    ]
}

fn number() -> impl Strategy<Value = f64> {
    prop_oneof![
        4 => -100.0f64..100.0,
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(f64::NEG_INFINITY),
        1 => Just(0.0),
        1 => Just(1e300),
        1 => Just(-1e300),
        1 => Just(1e-300),
        1 => any::<f64>(),
    ]
}

fn mutated() -> impl Strategy<Value = (usize, Mutation)> {
    (0..BASES.len()).prop_flat_map(|b| {
        let table: toml::Table = toml::from_str(BASES[b]).unwrap();
        let keys = paths(&table);
        let pick = proptest::sample::select(keys);
        let m = prop_oneof![
            pick.clone().prop_map(Mutation::Remove),
            (pick.clone(), non_number()).prop_map(|(k, v)| Mutation::Retype(k, v)),
            (pick.clone(), number()).prop_map(|(k, v)| Mutation::Number(k, v)),
            pick.prop_map(Mutation::Unknown),
        ];
        (Just(b), m)
    })
}

fn apply(base: &str, m: &Mutation) -> String {
    let mut table: toml::Table = toml::from_str(base).unwrap();
    let set = |table: &mut toml::Table, path: &str, value: Option<toml::Value>| {
        let (section, leaf) = match path.split_once('.') {
            Some((s, l)) => (Some(s), l),
            None => (None, path),
        };
        let t = match section {
            Some(s) => table.get_mut(s).and_then(|v| v.as_table_mut()).unwrap(),
            None => table,
        };
        match value {
            Some(v) => {
                t.insert(leaf.to_string(), v);
            }
            None => {
                t.remove(leaf);
            }
        }
    };
    match m {
        Mutation::Remove(p) => set(&mut table, p, None),
        Mutation::Retype(p, v) => set(&mut table, p, Some(v.clone())),
        Mutation::Number(p, v) => set(&mut table, p, Some(toml::Value::Float(*v))),
        Mutation::Unknown(p) => {
            let section = p.split_once('.').map_or(p.as_str(), |(s, _)| s);
            let target = match table.get(section) {
                Some(toml::Value::Table(_)) => format!("{section}.speling_mistake"),
                _ => "speling_mistake".into(),
            };
            set(&mut table, &target, Some(toml::Value::Float(1.0)));
        }
    }
    toml::to_string(&table).unwrap()
}

/// The key an error is about.
fn key_of(e: &ConfigError) -> Option<&str> {
    match e {
        ConfigError::MissingKey { key }
        | ConfigError::WrongType { key, .. }
        | ConfigError::UnknownKey { key }
        | ConfigError::OutOfRange { key, .. } => Some(key),
        ConfigError::UnknownModel { .. } | ConfigError::WrongModel { .. } => Some("model"),
        _ => None,
    }
}

fn builds(cfg: &VehicleConfig) -> Result<(), String> {
    validate_limits(&cfg.effective_limits()).map_err(|e| e.to_string())?;
    match cfg.model {
        ModelKind::KinematicBicycle => KinematicBicycle::from_config(cfg).map(drop),
        ModelKind::DynamicBicycle => DynamicBicycle::from_config(cfg).map(drop),
        _ => Ok(()),
    }
    .map_err(|e| e.to_string())
}

proptest! {
    #![proptest_config(cases(2000))]

    #[test]
    fn one_changed_key_is_named_or_the_file_works((b, m) in mutated()) {
        let text = apply(BASES[b], &m);
        match VehicleConfig::from_toml_str(&text) {
            Ok(cfg) => {
                // Accepted: only changes that may be (optional keys and sections — the name, the
                // road, the body — removed,
                // numbers in range) — and then the model builds and the file round-trips.
                // The model-owned limits are optional, and `inf` means "no limit".
                let optional_limit = |p: &str| {
                    ["limits.lateral_accel_max_mps2", "limits.steer_rate_max_radps"].contains(&p)
                };
                let acceptable = match &m {
                    Mutation::Remove(p) => ["name", "road", "body"]
                        .contains(&p.as_str()) || optional_limit(p) || p == "dynamics" && cfg.model == ModelKind::KinematicBicycle,
                    Mutation::Number(p, v) => v.is_finite() || optional_limit(p) && *v == f64::INFINITY,
                    Mutation::Retype(p, toml::Value::String(_)) => p == "name" || p == "road.condition",
                    _ => false,
                };
                prop_assert!(acceptable, "{m:?} accepted:\n{text}");
                prop_assert!(builds(&cfg).is_ok(), "{m:?}: {:?}", builds(&cfg));
                let again = VehicleConfig::from_toml_str(&cfg.to_toml_string().unwrap()).unwrap();
                prop_assert_eq!(again, cfg);
            }
            Err(e) => {
                let changed = match &m {
                    Mutation::Remove(p) | Mutation::Retype(p, _) | Mutation::Number(p, _) => p.clone(),
                    Mutation::Unknown(p) => p.split_once('.').map_or("speling_mistake".into(), |(s, _)| format!("{s}.speling_mistake")),
                };
                let key = key_of(&e).unwrap_or("");
                // The error names the changed key, or (a number that breaks a relation between
                // two keys, a removed section) a key of the same section, or the relation's
                // other key and the changed one in its message (a body shorter than an axle).
                let section = changed.split('.').next().unwrap();
                let named = key == changed
                    || key.starts_with(&format!("{section}."))
                    || key.starts_with(section)
                    || (matches!(m, Mutation::Unknown(_)) && key.contains("speling_mistake"))
                    || e.to_string().contains(&format!("{changed} ="));
                prop_assert!(named, "{m:?} refused with `{e}` (key `{key}`)");
                prop_assert!(e.to_string().contains(key), "{e}");
            }
        }
    }

    #[test]
    fn arbitrary_text_never_panics(text in "\\PC{0,200}") {
        let _ = VehicleConfig::from_toml_str(&text);
    }

    #[test]
    fn toml_shaped_text_never_panics(
        lines in proptest::collection::vec(
            prop_oneof![
                Just("[geometry]".to_string()),
                Just("[limits]".to_string()),
                Just("[dynamics]".to_string()),
                Just("[road]".to_string()),
                Just("model = \"kinematic_bicycle\"".to_string()),
                Just("model = \"dynamic_bicycle\"".to_string()),
                ("[a-z_]{1,30}", number()).prop_map(|(k, v)| format!("{k} = {v:?}")),
                ("[a-z_]{1,30}", any::<i64>()).prop_map(|(k, v)| format!("{k} = {v}")),
            ],
            0..20,
        )
    ) {
        // `{:?}` writes NaN as `NaN`; TOML spells it `nan` (`inf` is the same in both).
        let text = lines.join("\n").replace("NaN", "nan");
        let _ = VehicleConfig::from_toml_str(&text);
    }
}
