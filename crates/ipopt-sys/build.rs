//! Build script of `ipopt-sys`: finds the system Ipopt, links `libipopt` and generates the
//! declarations of its C interface with bindgen. It never downloads or builds Ipopt.
//!
//! Where Ipopt is looked for, first match wins:
//! 1. `IPOPT_DIR`: an install prefix with `include/coin-or/IpStdCInterface.h` (Ipopt 3.14) or
//!    `include/coin/IpStdCInterface.h` (3.11–3.13) and `lib/libipopt.*` (or `lib64/`).
//! 2. pkg-config's `ipopt` (at least 3.11.9), which honours `PKG_CONFIG_PATH`.

fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    println!("cargo:rerun-if-changed=wrapper.h");
    println!("cargo:rerun-if-env-changed=IPOPT_DIR");
    println!("cargo:rerun-if-env-changed=PKG_CONFIG_PATH");
    println!("cargo:rerun-if-env-changed=LIBCLANG_PATH");
    println!("cargo:rustc-check-cfg=cfg(ipopt_hsl_loader)");
    #[cfg(feature = "link")]
    imp::run();
}

#[cfg(feature = "link")]
mod imp {
    use std::env;
    use std::path::{Path, PathBuf};

    /// The oldest Ipopt whose C interface matches these declarations.
    const MIN_VERSION: &str = "3.11.9";
    /// What to install on Debian/Ubuntu.
    const INSTALL: &str = "apt-get install coinor-libipopt-dev libclang-dev pkg-config";

    /// Where the header and the library were found.
    struct Found {
        /// The directory holding `IpStdCInterface.h` (`.../include/coin` or `.../coin-or`).
        header_dir: PathBuf,
        /// Directories to search for `libipopt` (empty: the linker's default ones).
        lib_dirs: Vec<PathBuf>,
        /// Version, when known.
        version: Option<String>,
    }

    /// Stops the build with one message that says what to do.
    fn fail(why: &str) -> ! {
        eprintln!(
            "\nipopt-sys: {why}\n\
             \n\
             Install the system Ipopt (C interface, MUMPS) and the tools this build needs:\n\
             \n    {INSTALL}\n\
             \n\
             or point IPOPT_DIR at an Ipopt install prefix (or PKG_CONFIG_PATH at its \
             lib/pkgconfig). To build without Ipopt, use `--no-default-features`. See build.md.\n"
        );
        std::process::exit(1);
    }

    pub fn run() {
        let found = match env::var_os("IPOPT_DIR") {
            Some(dir) if !dir.is_empty() => from_ipopt_dir(Path::new(&dir)),
            _ => from_pkg_config(),
        };
        let found = found.unwrap_or_else(|why| fail(&why));

        for dir in &found.lib_dirs {
            println!("cargo:rustc-link-search=native={}", dir.display());
        }
        // `libipopt` alone: the shared library records its own dependencies (MUMPS, LAPACK,
        // BLAS, gfortran), while the `.so` development links of LAPACK/BLAS that pkg-config's
        // full link line names may not be installed.
        println!("cargo:rustc-link-lib=dylib=ipopt");
        // Metadata for dependents (`DEP_IPOPT_INCLUDE`, `DEP_IPOPT_VERSION`).
        println!("cargo:include={}", found.header_dir.display());
        if let Some(v) = &found.version {
            println!("cargo:version={v}");
        }

        generate(&found.header_dir);
    }

    fn header_dir_in(include: &Path) -> Option<PathBuf> {
        ["coin-or", "coin"]
            .iter()
            .map(|sub| include.join(sub))
            .chain(std::iter::once(include.to_path_buf()))
            .find(|d| d.join("IpStdCInterface.h").is_file())
    }

    fn from_ipopt_dir(dir: &Path) -> Result<Found, String> {
        let include = dir.join("include");
        let header_dir = header_dir_in(&include).ok_or_else(|| {
            format!(
                "IPOPT_DIR={} has no include/coin-or/IpStdCInterface.h or \
                 include/coin/IpStdCInterface.h",
                dir.display()
            )
        })?;
        let lib_dirs: Vec<PathBuf> = ["lib", "lib64"]
            .iter()
            .map(|l| dir.join(l))
            .filter(|d| {
                ["libipopt.so", "libipopt.a", "libipopt.dylib"]
                    .iter()
                    .any(|f| d.join(f).exists())
            })
            .collect();
        if lib_dirs.is_empty() {
            return Err(format!(
                "IPOPT_DIR={} has no lib/libipopt.so (or .a, .dylib, or under lib64/)",
                dir.display()
            ));
        }
        // The version, when the prefix ships a pkg-config file.
        let version = lib_dirs
            .iter()
            .map(|d| d.join("pkgconfig").join("ipopt.pc"))
            .find_map(|pc| std::fs::read_to_string(pc).ok())
            .and_then(|text| {
                text.lines()
                    .find_map(|l| l.strip_prefix("Version:").map(|v| v.trim().to_string()))
            });
        if let Some(v) = &version {
            if !version_at_least(v, MIN_VERSION) {
                return Err(format!(
                    "IPOPT_DIR={} holds Ipopt {v}, older than {MIN_VERSION}",
                    dir.display()
                ));
            }
        }
        Ok(Found {
            header_dir,
            lib_dirs,
            version,
        })
    }

    fn from_pkg_config() -> Result<Found, String> {
        let lib = pkg_config::Config::new()
            .atleast_version(MIN_VERSION)
            .cargo_metadata(false)
            .probe("ipopt")
            .map_err(|e| match e {
                pkg_config::Error::Command { cause, .. }
                    if cause.kind() == std::io::ErrorKind::NotFound =>
                {
                    "the `pkg-config` program is not installed".to_string()
                }
                pkg_config::Error::Failure { .. } | pkg_config::Error::ProbeFailure { .. } => {
                    format!(
                        "pkg-config found no `ipopt` >= {MIN_VERSION} (is coinor-libipopt-dev \
                         installed? PKG_CONFIG_PATH={})",
                        env::var("PKG_CONFIG_PATH").unwrap_or_default()
                    )
                }
                other => format!("pkg-config failed: {other}"),
            })?;
        let header_dir = lib
            .include_paths
            .iter()
            .find_map(|p| header_dir_in(p))
            .or_else(|| header_dir_in(Path::new("/usr/include")))
            .ok_or_else(|| {
                format!(
                    "pkg-config's ipopt {} names no include directory with IpStdCInterface.h \
                     (searched {:?})",
                    lib.version, lib.include_paths
                )
            })?;
        Ok(Found {
            header_dir,
            lib_dirs: lib.link_paths.clone(),
            version: Some(lib.version),
        })
    }

    /// Compares dotted versions numerically (`3.14.10 >= 3.11.9`).
    fn version_at_least(have: &str, want: &str) -> bool {
        let parse = |s: &str| -> Vec<u64> {
            s.split('.')
                .map(|p| {
                    p.chars()
                        .take_while(char::is_ascii_digit)
                        .collect::<String>()
                        .parse()
                        .unwrap_or(0)
                })
                .collect()
        };
        parse(have) >= parse(want)
    }

    fn generate(header_dir: &Path) {
        // `wrapper.h` includes <coin/IpStdCInterface.h> or <coin-or/...>: the parent directory
        // resolves that, the directory itself the header's own includes.
        let parent = header_dir.parent().unwrap_or(header_dir);
        // Generate code for the workspace's minimum Rust version (no `unsafe extern` blocks).
        let target = bindgen::RustTarget::stable(80, 0)
            .unwrap_or_else(|e| fail(&format!("bindgen rejects Rust 1.80 as target: {e}")));
        let mut builder = bindgen::Builder::default()
            .header("wrapper.h")
            .rust_target(target)
            .use_core()
            .ctypes_prefix("::core::ffi")
            .clang_arg(format!("-I{}", parent.display()))
            .clang_arg(format!("-I{}", header_dir.display()))
            .allowlist_function(
                "CreateIpoptProblem|FreeIpoptProblem|AddIpoptStrOption|AddIpoptNumOption|\
                 AddIpoptIntOption|OpenIpoptOutputFile|SetIpoptProblemScaling|\
                 SetIntermediateCallback|IpoptSolve",
            )
            .allowlist_type(
                "Eval_F_CB|Eval_Grad_F_CB|Eval_G_CB|Eval_Jac_G_CB|Eval_H_CB|Intermediate_CB|\
                 ApplicationReturnStatus|AlgorithmMode|Bool|Number|Index|Int|UserDataPtr|\
                 IpoptProblem",
            )
            // Newtypes, not Rust enums: C may hand back a value no variant names.
            .newtype_enum("ApplicationReturnStatus|AlgorithmMode")
            .generate_comments(false)
            .layout_tests(false)
            .parse_callbacks(Box::new(bindgen::CargoCallbacks::new()));
        if header_dir.ends_with("coin-or") {
            builder = builder.clang_arg("-DIPOPT_SYS_COIN_OR");
        }
        // The HSL loader (`HSLLoader.h`, next to `IpStdCInterface.h` in 3.11–3.13): bind
        // `LSL_setMA27` and the MA27 function-pointer types, and tell dependents
        // (`DEP_IPOPT_HSL_LOADER=1`) and this crate (`cfg(ipopt_hsl_loader)`).
        if header_dir.join("HSLLoader.h").is_file() {
            builder = builder
                .clang_arg("-DIPOPT_SYS_HSL_LOADER")
                .allowlist_function("LSL_setMA27|LSL_isMA27available")
                .allowlist_type("ma27ad_t|ma27bd_t|ma27cd_t|ma27id_t|ipfint");
            println!("cargo:rustc-cfg=ipopt_hsl_loader");
            println!("cargo:hsl_loader=1");
        } else {
            println!("cargo:hsl_loader=0");
        }

        // bindgen panics when it cannot load libclang; turn that into the one clear message.
        let prev_hook = std::panic::take_hook();
        std::panic::set_hook(Box::new(|_| {}));
        let generated =
            std::panic::catch_unwind(std::panic::AssertUnwindSafe(move || builder.generate()));
        std::panic::set_hook(prev_hook);
        let bindings = match generated {
            Ok(Ok(b)) => b,
            Ok(Err(e)) => fail(&format!(
                "bindgen could not parse {}/IpStdCInterface.h: {e}",
                header_dir.display()
            )),
            Err(panic) => {
                let msg = panic
                    .downcast_ref::<String>()
                    .cloned()
                    .or_else(|| panic.downcast_ref::<&str>().map(|s| s.to_string()))
                    .unwrap_or_default();
                fail(&format!(
                    "bindgen needs libclang and could not load it ({msg}); install \
                     libclang-dev or set LIBCLANG_PATH"
                ))
            }
        };
        let out = PathBuf::from(env::var_os("OUT_DIR").expect("cargo sets OUT_DIR"));
        if let Err(e) = bindings.write_to_file(out.join("bindings.rs")) {
            fail(&format!("cannot write the generated bindings: {e}"));
        }
    }
}
