//! The scenario files this crate ships (`scenarios/`, compiled in by `Scenario::paper` and
//! `Scenario::unreachable_speed`, `Scenario::tight_bend`) are byte for byte the repository's `examples/scenarios/`
//! copies, the ones the README and `corridor run` point users at. Built from its published
//! package (no repository around it) the crate has no top-level copy to compare with.

use std::path::Path;

#[test]
fn every_shipped_scenario_is_identical_to_its_examples_copy() {
    let crate_dir = Path::new(env!("CARGO_MANIFEST_DIR"));
    if crate_dir.join("Cargo.toml.orig").exists() {
        eprintln!("built from its package: no repository examples/ to compare with");
        return;
    }
    let examples = crate_dir.join("../../examples/scenarios");
    let mut compared = 0;
    for entry in std::fs::read_dir(crate_dir.join("scenarios")).expect("the crate's scenarios/") {
        let path = entry.expect("a directory entry").path();
        let name = path.file_name().expect("a file name");
        let ours = std::fs::read(&path).expect("the crate's scenario file");
        let top = examples.join(name);
        let theirs = std::fs::read(&top)
            .unwrap_or_else(|e| panic!("{}: {e} (copy the crate's file there)", top.display()));
        assert!(
            ours == theirs,
            "{} differs from {}: edit the crate's file and copy it",
            top.display(),
            path.display()
        );
        compared += 1;
    }
    assert_eq!(compared, 10, "the ten scenario files the crate compiles in");
}
