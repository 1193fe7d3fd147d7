//! Records the target triple for the tests, which compile a C program with the `cc` crate
//! (it needs the triple, which only build scripts are told).

fn main() {
    let target = std::env::var("TARGET").unwrap_or_default();
    println!("cargo:rustc-env=CORRIDOR_CAPI_TARGET={target}");
    println!("cargo:rerun-if-changed=build.rs");
}
