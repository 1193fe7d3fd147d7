//! Build script of `corridor-ipopt`: sets `cfg(ipopt_hsl_loader)` when `ipopt-sys` found the
//! HSL loader's `LSL_setMA27` in the linked Ipopt (link metadata `DEP_IPOPT_HSL_LOADER=1`), so
//! that `LinearSolver::Ldl` can hand corridor-ldl to Ipopt as MA27.

fn main() {
    println!("cargo:rustc-check-cfg=cfg(ipopt_hsl_loader)");
    println!("cargo:rerun-if-env-changed=DEP_IPOPT_HSL_LOADER");
    if std::env::var("DEP_IPOPT_HSL_LOADER").as_deref() == Ok("1") {
        println!("cargo:rustc-cfg=ipopt_hsl_loader");
    }
}
