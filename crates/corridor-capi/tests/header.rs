//! `include/corridor.h` is what cbindgen generates from the sources: a C user never compiles
//! against a header that disagrees with the library. `CORRIDOR_BLESS=1 cargo test -p
//! corridor-capi --test header` rewrites it.

use std::path::Path;

#[test]
fn the_checked_in_header_is_current() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"));
    let config = cbindgen::Config::from_file(dir.join("cbindgen.toml")).expect("cbindgen.toml");
    let mut builder = cbindgen::Builder::new().with_config(config);
    for file in [
        "lib.rs",
        "error.rs",
        "types.rs",
        "expr.rs",
        "callables.rs",
        "planner.rs",
    ] {
        builder = builder.with_src(dir.join("src").join(file));
    }
    let bindings = builder.generate().expect("the sources parse");
    let mut generated = Vec::new();
    bindings.write(&mut generated);
    let generated = String::from_utf8(generated).expect("UTF-8 header");
    let path = dir.join("include/corridor.h");
    if std::env::var_os("CORRIDOR_BLESS").is_some() {
        std::fs::write(&path, &generated).expect("header written");
    }
    let checked_in = std::fs::read_to_string(&path).unwrap_or_default();
    assert!(
        checked_in == generated,
        "include/corridor.h is not current: run `CORRIDOR_BLESS=1 cargo test -p corridor-capi \
         --test header` and commit the header"
    );
}
