//! Settings that cannot work are refused with a typed error before Ipopt sees them — and
//! nothing is printed (Ipopt would print its complaint to stdout; `ma97` would even exit).
#![cfg(feature = "ffi")]

mod common;

use corridor_ipopt::{IpoptSettings, IpoptSolver, OptionValue, WarmStart};
use corridor_nlp::{InvalidSetting, NlpSolver, SolverError};

/// The refusal of `settings`, which must name `setting`.
fn refused_as(setting: &str, settings: IpoptSettings) -> InvalidSetting {
    match IpoptSolver::new(settings.clone()) {
        Err(SolverError::InvalidSettings(e)) => {
            assert!(settings.validate().is_err());
            assert_eq!(e.setting, setting, "{e}");
            e
        }
        other => panic!("{settings:?}: expected InvalidSettings, got {other:?}"),
    }
}

/// The refusal of a raw option, which must name it.
fn refused(settings: IpoptSettings) -> InvalidSetting {
    let name = settings
        .raw_options
        .last()
        .map(|(n, _)| n.clone())
        .unwrap_or_default();
    refused_as(&name, settings)
}

/// Every refused case, run in this process or in a child whose stdout is inspected.
fn all_refusals() {
    let d = IpoptSettings::default;
    let e = refused(d().with_option("linear_solver", "ma97"));
    // The reason warns of what Ipopt would do.
    assert!(e.value.contains("ma97") && e.reason.contains("exit"), "{e}");
    for solver in ["ma27", "ma57", "ma77", "ma86", "pardiso", "wsmp", "custom"] {
        refused(d().with_option("linear_solver", solver));
    }
    let e = refused(d().with_option("no_such_option", 1.0));
    assert!(e.reason.contains("unknown"), "{e}");
    refused(d().with_option("tol", 1e-3)); // managed by a typed field
    refused(d().with_option("option_file_name", "ipopt.opt"));
    refused(d().with_option("output_file", "x.txt"));
    refused(d().with_option("mu_oracle", "bogus"));
    refused(d().with_option("max_soc", -1));
    refused(d().with_option("max_soc", 1.5));
    refused(d().with_option("bound_push", 0.0));
    refused(d().with_option("bound_push", "big"));
    refused(d().with_option("warm_start_entire_iterate", "yes"));
    refused(d().with_option("linear_system_scaling", "mc19"));
    refused(d().with_option("mu_oracle", OptionValue::Str("pro\0bing".into())));
    refused_as("tolerance", d().with_tolerance(f64::NAN));
    refused_as("tolerance", d().with_tolerance(-1.0));
    refused_as("print_level", d().with_print_level(13));
    refused_as("time_limit", d().with_time_limit(std::time::Duration::ZERO));
    refused_as("output_file", d().with_output_file("/tmp/a\0b", 5));
    refused_as(
        "warm_start.bound_frac",
        d().with_warm_start(WarmStart {
            bound_frac: 0.7,
            ..WarmStart::default()
        }),
    );
    refused_as(
        "mu_init",
        IpoptSettings {
            mu_init: 0.0,
            ..d()
        },
    );

    // Accepted raw options do reach Ipopt and work.
    let mut ok = IpoptSolver::new(
        d().with_option("mu_oracle", "probing")
            .with_option("bound_push", 1) // an integer for a number option is fine
            .with_option("max_soc", 2),
    )
    .unwrap();
    common::assert_hs071_optimal(&ok.solve(&mut common::Hs071::default(), None).unwrap());
}

#[test]
fn invalid_settings_are_refused_with_a_typed_error() {
    all_refusals();
}

#[test]
fn refusing_settings_prints_nothing() {
    if common::is_child() {
        all_refusals();
        return;
    }
    let printed = common::stdout_of_child_test("refusing_settings_prints_nothing");
    assert!(printed.is_empty(), "printed to stdout: {printed:#?}");
}
