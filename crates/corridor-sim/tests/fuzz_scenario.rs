//! Fuzzing the scenario TOML parser with proptest: the shipped scenarios with one key
//! removed, retyped, set to any number (NaN, ±inf, huge, tiny, negative, …) or an unknown
//! key added, and arbitrary text. Nothing panics; every refusal names the key that was
//! changed; every accepted scenario builds a world whose callables answer valid API values,
//! and round-trips through TOML.
//!
//! Bounded here (a few thousand cases, a few seconds in release); a longer run:
//! `PROPTEST_CASES=200000 cargo test --release -p corridor-sim --test fuzz_scenario`.

use corridor_api::{ConstraintGenerator, DesiredSpeed, DriveableCorridor, State};
use corridor_sim::{Scenario, ScenarioError};
use proptest::prelude::*;

fn cases(default: u32) -> ProptestConfig {
    let n = std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default);
    ProptestConfig::with_cases(n)
}

const BASES: [&str; 4] = [
    include_str!("../scenarios/double_lane_change.toml"),
    include_str!("../scenarios/stop_sign.toml"),
    include_str!("../scenarios/following.toml"),
    include_str!("../scenarios/obstacle.toml"),
];

/// Where a key sits: a top-level key, a key of a section, or a key of the i-th constraint.
#[derive(Clone, Debug, PartialEq)]
enum Path {
    Top(String),
    Section(String, String),
    Constraint(usize, String),
}

impl Path {
    /// The dotted name the error should use (`constraints[0].radius_m`).
    fn dotted(&self) -> String {
        match self {
            Path::Top(k) => k.clone(),
            Path::Section(s, k) => format!("{s}.{k}"),
            Path::Constraint(i, k) => format!("constraints[{i}].{k}"),
        }
    }

    fn leaf(&self) -> &str {
        match self {
            Path::Top(k) | Path::Section(_, k) | Path::Constraint(_, k) => k,
        }
    }
}

#[derive(Clone, Debug)]
enum Mutation {
    Remove(Path),
    Retype(Path, toml::Value),
    Number(Path, f64),
    Unknown(Path),
}

fn paths(table: &toml::Table) -> Vec<Path> {
    let mut out = Vec::new();
    for (k, v) in table {
        out.push(Path::Top(k.clone()));
        match v {
            toml::Value::Table(t) => {
                out.extend(t.keys().map(|leaf| Path::Section(k.clone(), leaf.clone())))
            }
            toml::Value::Array(list) if k == "constraints" => {
                for (i, c) in list.iter().enumerate() {
                    if let toml::Value::Table(t) = c {
                        out.extend(t.keys().map(|leaf| Path::Constraint(i, leaf.clone())));
                    }
                }
            }
            _ => {}
        }
    }
    out
}

fn non_number() -> impl Strategy<Value = toml::Value> {
    prop_oneof![
        "[a-z_ ]{0,8}".prop_map(toml::Value::String),
        any::<bool>().prop_map(toml::Value::Boolean),
        Just(toml::Value::Array(vec![toml::Value::Float(1.0)])),
        Just(toml::Value::Table(toml::Table::new())),
    ]
}

fn number() -> impl Strategy<Value = f64> {
    prop_oneof![
        4 => -200.0f64..200.0,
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
        let pick = proptest::sample::select(paths(&table));
        let m = prop_oneof![
            pick.clone().prop_map(Mutation::Remove),
            (pick.clone(), non_number()).prop_map(|(p, v)| Mutation::Retype(p, v)),
            (pick.clone(), number()).prop_map(|(p, v)| Mutation::Number(p, v)),
            pick.prop_map(Mutation::Unknown),
        ];
        (Just(b), m)
    })
}

fn set(table: &mut toml::Table, path: &Path, value: Option<toml::Value>) {
    let (t, leaf) = match path {
        Path::Top(k) => (table, k),
        Path::Section(s, k) => (table.get_mut(s).unwrap().as_table_mut().unwrap(), k),
        Path::Constraint(i, k) => {
            let list = table
                .get_mut("constraints")
                .unwrap()
                .as_array_mut()
                .unwrap();
            (list[*i].as_table_mut().unwrap(), k)
        }
    };
    match value {
        Some(v) => {
            t.insert(leaf.clone(), v);
        }
        None => {
            t.remove(leaf);
        }
    }
}

fn apply(base: &str, m: &Mutation) -> String {
    let mut table: toml::Table = toml::from_str(base).unwrap();
    match m {
        Mutation::Remove(p) => set(&mut table, p, None),
        Mutation::Retype(p, v) => set(&mut table, p, Some(v.clone())),
        Mutation::Number(p, v) => set(&mut table, p, Some(toml::Value::Float(*v))),
        Mutation::Unknown(p) => {
            let target = match p {
                Path::Top(_) => Path::Top("speling_mistake".into()),
                Path::Section(s, _) => Path::Section(s.clone(), "speling_mistake".into()),
                Path::Constraint(i, _) => Path::Constraint(*i, "speling_mistake".into()),
            };
            set(&mut table, &target, Some(toml::Value::Float(1.0)));
        }
    }
    toml::to_string(&table).unwrap()
}

/// Every callable of the scenario's world answers values the planner accepts, at the start
/// and along the first 50 m.
fn world_answers_are_valid(s: &Scenario) -> Result<(), String> {
    let world = match s.world() {
        Ok(w) => w,
        // A road that cannot be built is a refusal naming `road`.
        Err(ScenarioError::Invalid { key, .. }) if key.starts_with("road") => return Ok(()),
        Err(e) => return Err(format!("world: {e}")),
    };
    let z0 = world.initial_state();
    z0.validate()
        .map_err(|e| format!("initial state {z0:?}: {e}"))?;
    let speed = world.desired_speed();
    for (k, ds) in [0.0, 0.5, 5.0, 20.0, 50.0].into_iter().enumerate() {
        let c = world.road.driveable_corridor(z0.x, z0.y, ds);
        c.validate(k + 1)
            .map_err(|e| format!("corridor at +{ds} m: {e}"))?;
        let v = speed.desired_speed(c.center_x, c.center_y, k + 1);
        if !(v.is_finite() && v >= 0.0) {
            return Err(format!("desired speed {v} at +{ds} m"));
        }
        let z = State::new(c.center_x, c.center_y, c.heading, z0.v);
        for t in [0.0, 1.0] {
            let gen = world.constraint_generator(t, 0.075);
            for (i, con) in gen.constraint_generator(&z, k + 1).iter().enumerate() {
                con.compile_at(&z, k + 1, i)
                    .map_err(|e| format!("constraint at +{ds} m, t = {t}: {e}"))?;
            }
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(cases(2000))]

    #[test]
    fn one_changed_key_is_named_or_the_scenario_works((b, m) in mutated()) {
        let text = apply(BASES[b], &m);
        match Scenario::from_toml_str(&text) {
            Ok(s) => {
                let acceptable = match &m {
                    Mutation::Remove(p) => matches!(p, Path::Top(k) if k == "description" || k == "constraints")
                        || matches!(p, Path::Section(s, k) if s == "initial_state" && (k == "lateral_m" || k == "heading_deg"))
                        // The paper convention's sizes are optional (default: the own sizes).
                        || matches!(p, Path::Constraint(_, k) if k.starts_with("point_mass_")),
                    Mutation::Number(_, v) => v.is_finite(),
                    Mutation::Retype(p, toml::Value::String(_)) => matches!(p, Path::Top(k) if k == "name" || k == "description"),
                    _ => false,
                };
                prop_assert!(acceptable, "{m:?} accepted:\n{text}");
                if let Err(e) = world_answers_are_valid(&s) {
                    prop_assert!(false, "{m:?}: {e}\n{text}");
                }
                let again = Scenario::from_toml_str(&toml::to_string(&s).unwrap()).unwrap();
                prop_assert_eq!(again, s);
            }
            Err(e) => {
                let path = match &m {
                    Mutation::Remove(p) | Mutation::Retype(p, _) | Mutation::Number(p, _) => p.clone(),
                    Mutation::Unknown(p) => match p {
                        Path::Top(_) => Path::Top("speling_mistake".into()),
                        Path::Section(s, _) => Path::Section(s.clone(), "speling_mistake".into()),
                        Path::Constraint(i, _) => Path::Constraint(*i, "speling_mistake".into()),
                    },
                };
                let msg = e.to_string();
                let named = match &e {
                    ScenarioError::Invalid { key, .. } | ScenarioError::WrongType { key, .. } => {
                        // The key itself, or (a value breaking a relation between keys, e.g.
                        // the two widths) a key of the same section.
                        let section = match &path {
                            Path::Top(k) => k.clone(),
                            Path::Section(s, _) => s.clone(),
                            Path::Constraint(i, _) => format!("constraints[{i}]"),
                        };
                        // A relation between sections (the start against the road's
                        // length, an obstacle, a stop line or the lead car) names the
                        // other side's key in its message.
                        *key == path.dotted() || key.starts_with(&section)
                            || msg.contains(&path.dotted())
                    }
                    // The parser's message quotes the key (`missing field `s_m``, the line
                    // `s_m = …`, `unknown field `speling_mistake``).
                    ScenarioError::Parse(m) => m.contains(path.leaf()),
                    _ => false,
                };
                prop_assert!(named, "{m:?} refused without naming `{}`: {msg}", path.dotted());
            }
        }
    }

    #[test]
    fn arbitrary_text_never_panics(text in "\\PC{0,200}") {
        let _ = Scenario::from_toml_str(&text);
    }
}

/// What the fuzzer found, kept as plain tests.
#[test]
fn found_by_fuzzing() {
    let obstacle = BASES[3];
    // 1. A keep-out circle 3.7e191 m to the side was accepted, and its constraint evaluated
    //    to -inf at the car: every planner step was refused. Now out of range, named.
    let far = obstacle.replacen("lateral_m = 0.0", "lateral_m = -3.7e191", 1);
    match Scenario::from_toml_str(&far) {
        Err(ScenarioError::Invalid { key, .. }) => assert_eq!(key, "constraints[0].lateral_m"),
        other => panic!("{other:?}"),
    }
    // 2. A value of the wrong type inside a `kind`-selected section was reported against the
    //    section header (`[[constraints]]`), not the key. Now the key is named.
    let retyped = obstacle.replacen("radius_m = 1.0", "radius_m = \"big\"", 1);
    match Scenario::from_toml_str(&retyped) {
        Err(e @ ScenarioError::WrongType { .. }) => {
            assert!(e.to_string().contains("constraints[0].radius_m"), "{e}")
        }
        other => panic!("{other:?}"),
    }
    let retyped = obstacle.replacen("left_m = 5.25", "left_m = true", 1);
    let e = Scenario::from_toml_str(&retyped).unwrap_err();
    assert!(
        e.to_string()
            .contains("`road.left_m` must be a number, found boolean"),
        "{e}"
    );
}
