//! Ipopt's options as Ipopt 3.11.9 registers them, and the checks a raw option passes before it
//! reaches C: Ipopt prints to stdout (and returns FALSE) for an unknown name, a value of the
//! wrong type, out of range or not among the allowed strings, so none of those may reach it.

use corridor_nlp::{InvalidSetting, SolverError};
use std::fmt;

mod table;

/// The value of a raw Ipopt option.
#[derive(Clone, Debug, PartialEq)]
pub enum OptionValue {
    /// A string option (`mu_oracle = "probing"`). Matched case-insensitively, as Ipopt does.
    Str(String),
    /// An integer option (`max_soc = 2`); also accepted for a number option.
    Int(i32),
    /// A number option (`bound_push = 1e-4`).
    Num(f64),
}

impl fmt::Display for OptionValue {
    /// A string quoted (with its control characters escaped), a number as Rust prints it.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            OptionValue::Str(s) => write!(f, "\"{}\"", s.escape_debug()),
            OptionValue::Int(v) => write!(f, "{v}"),
            OptionValue::Num(v) => write!(f, "{v}"),
        }
    }
}

impl From<&str> for OptionValue {
    fn from(s: &str) -> Self {
        OptionValue::Str(s.to_string())
    }
}
impl From<String> for OptionValue {
    fn from(s: String) -> Self {
        OptionValue::Str(s)
    }
}
impl From<i32> for OptionValue {
    fn from(v: i32) -> Self {
        OptionValue::Int(v)
    }
}
impl From<f64> for OptionValue {
    fn from(v: f64) -> Self {
        OptionValue::Num(v)
    }
}

/// A bound of a numeric option: its value and whether it is strict (`<` rather than `<=`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Bound {
    pub value: f64,
    pub strict: bool,
}

/// The type and the admissible values of a registered option.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Kind {
    /// A string option; `"*"` among the values admits any string.
    Str(&'static [&'static str]),
    /// An integer option with inclusive bounds.
    Int(Option<i32>, Option<i32>),
    /// A number option.
    Num(Option<Bound>, Option<Bound>),
}

/// One registered option.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Spec {
    pub name: &'static str,
    pub kind: Kind,
}

/// The option table, sorted by name (see `table.rs` for how it is made and checked).
pub(crate) fn all() -> &'static [Spec] {
    table::OPTIONS
}

fn lookup(name: &str) -> Option<&'static Spec> {
    let t = all();
    t.binary_search_by(|s| s.name.cmp(name)).ok().map(|i| &t[i])
}

/// Raw option `name` = `value` refused for `reason`.
fn invalid(name: &str, value: &OptionValue, reason: impl Into<String>) -> SolverError {
    SolverError::InvalidSettings(InvalidSetting::new(
        name.escape_debug().to_string(),
        value,
        reason,
    ))
}

/// Options [`crate::IpoptSettings`] sets from its typed fields: refused as raw options so a
/// setting has one place only.
const MANAGED: &[(&str, &str)] = &[
    (
        "option_file_name",
        "always \"\": a stray ipopt.opt must change nothing",
    ),
    ("sb", "always \"yes\" (no banner)"),
    ("print_level", "use IpoptSettings::print_level"),
    (
        "output_file",
        "use IpoptSettings::output_file (Ipopt's option lowercases the file name)",
    ),
    ("file_print_level", "use IpoptSettings::file_print_level"),
    ("tol", "use IpoptSettings::tolerance"),
    ("acceptable_tol", "use IpoptSettings::acceptable_tolerance"),
    (
        "acceptable_iter",
        "use IpoptSettings::acceptable_iterations",
    ),
    ("max_iter", "use IpoptSettings::max_iterations"),
    ("linear_solver", "use IpoptSettings::linear_solver"),
    ("mu_strategy", "use IpoptSettings::mu_strategy"),
    (
        "mu_init",
        "use IpoptSettings::mu_init or IpoptSettings::warm_start",
    ),
    ("hessian_approximation", "use IpoptSettings::hessian"),
    ("derivative_test", "use IpoptSettings::derivative_test"),
    ("mumps_mem_percent", "use IpoptSettings::mumps_mem_percent"),
    (
        "min_refinement_steps",
        "use IpoptSettings::min_refinement_steps",
    ),
    (
        "warm_start_init_point",
        "set by IpoptSolver when multipliers are given",
    ),
    ("warm_start_bound_push", "use IpoptSettings::warm_start"),
    ("warm_start_bound_frac", "use IpoptSettings::warm_start"),
    (
        "warm_start_slack_bound_push",
        "use IpoptSettings::warm_start",
    ),
    (
        "warm_start_slack_bound_frac",
        "use IpoptSettings::warm_start",
    ),
    (
        "warm_start_mult_bound_push",
        "use IpoptSettings::warm_start",
    ),
];

/// Values that cannot work through this wrapper or with this build of Ipopt.
fn refused_value(name: &str, value: &str) -> Option<&'static str> {
    let v = value.to_ascii_lowercase();
    let hsl = cfg!(feature = "hsl");
    match (name, v.as_str()) {
        ("warm_start_entire_iterate", "yes") => {
            Some("needs GetWarmStartIterate, which Ipopt's C interface does not provide")
        }
        ("warm_start_same_structure", "yes") => {
            Some("IpoptSolver creates a new problem per solve; there is no previous structure")
        }
        // Without `hsl`, `ma27` can only be corridor-ldl (LinearSolver::Ldl).
        ("ma27_ignore_singularity", "yes") if !hsl => Some(
            "corridor-ldl (LinearSolver::Ldl) has no factors to solve with after a singular \
             pivot; it reports singular as MA27's INFO(1) = -5, which Ipopt never ignores, so \
             the option would only mislead",
        ),
        ("skip_finalize_solution_call", "yes") => {
            Some("IpoptSolver reads the solution that the finalize call writes")
        }
        ("dependency_detector", "wsmp") => Some("WSMP is not in this build of Ipopt"),
        ("dependency_detector", "ma28") if !hsl => {
            Some("MA28 (HSL) is not in this build of Ipopt (feature `hsl`)")
        }
        ("linear_system_scaling", "mc19") if !hsl => {
            Some("MC19 (HSL) is not in this build of Ipopt (feature `hsl`)")
        }
        ("nlp_scaling_method", "equilibration-based") if !hsl => {
            Some("equilibration scaling uses MC19 (HSL), not in this build (feature `hsl`)")
        }
        _ => None,
    }
}

/// Checks a raw option from [`crate::IpoptSettings::raw_options`]; returns the registered
/// name and the value in the type Ipopt expects.
pub(crate) fn check_raw(
    name: &str,
    value: &OptionValue,
) -> Result<(&'static str, OptionValue), SolverError> {
    if let Some((_, why)) = MANAGED.iter().find(|(n, _)| *n == name) {
        let extra = match (name, value) {
            ("linear_solver", OptionValue::Str(s)) if !s.eq_ignore_ascii_case("mumps") => {
                format!(
                    "; \"{s}\" is not available in this build of Ipopt (MUMPS only, and \
                     corridor-ldl as MA27 through LinearSolver::Ldl{})",
                    if s.eq_ignore_ascii_case("ma97") {
                        ", and ma97 would make Ipopt's HSL loader exit the process"
                    } else {
                        ""
                    }
                )
            }
            _ => String::new(),
        };
        return Err(invalid(
            name,
            value,
            format!("the raw option is managed by the typed settings: {why}{extra}"),
        ));
    }
    if let OptionValue::Str(s) = value {
        if let Some(why) = refused_value(name, s) {
            return Err(invalid(name, value, format!("refused: {why}")));
        }
    }
    check_known(name, value)
}

/// Checks a name and value against the table; converts an integer given for a number option.
pub(crate) fn check_known(
    name: &str,
    value: &OptionValue,
) -> Result<(&'static str, OptionValue), SolverError> {
    if name.contains('\0') {
        return Err(invalid(name, value, "the option name contains a NUL byte"));
    }
    let spec = lookup(name).ok_or_else(|| {
        invalid(
            name,
            value,
            "unknown Ipopt option (not registered by Ipopt 3.11.9)",
        )
    })?;
    let value = match (spec.kind, value) {
        (Kind::Str(allowed), OptionValue::Str(s)) => {
            if s.contains('\0') {
                return Err(invalid(name, value, "the value contains a NUL byte"));
            }
            if !allowed
                .iter()
                .any(|a| *a == "*" || a.eq_ignore_ascii_case(s))
            {
                return Err(invalid(
                    name,
                    value,
                    format!("not a valid value (one of: {})", allowed.join(", ")),
                ));
            }
            OptionValue::Str(s.clone())
        }
        (Kind::Int(lo, hi), OptionValue::Int(v)) => {
            if lo.is_some_and(|lo| *v < lo) || hi.is_some_and(|hi| *v > hi) {
                return Err(invalid(
                    name,
                    value,
                    format!("out of range ({})", int_range(lo, hi)),
                ));
            }
            OptionValue::Int(*v)
        }
        (Kind::Num(lo, hi), OptionValue::Num(_) | OptionValue::Int(_)) => {
            let v = match value {
                OptionValue::Num(v) => *v,
                OptionValue::Int(i) => f64::from(*i),
                OptionValue::Str(_) => unreachable!("matched Num or Int"),
            };
            let below = |b: Bound| if b.strict { v <= b.value } else { v < b.value };
            let above = |b: Bound| if b.strict { v >= b.value } else { v > b.value };
            if v.is_nan() || lo.is_some_and(below) || hi.is_some_and(above) {
                return Err(invalid(
                    name,
                    value,
                    format!("out of range ({})", num_range(lo, hi)),
                ));
            }
            OptionValue::Num(v)
        }
        (kind, value) => {
            let want = match kind {
                Kind::Str(_) => "a string",
                Kind::Int(..) => "an integer",
                Kind::Num(..) => "a number",
            };
            return Err(invalid(name, value, format!("the option takes {want}")));
        }
    };
    Ok((spec.name, value))
}

fn int_range(lo: Option<i32>, hi: Option<i32>) -> String {
    let lo = lo.map_or("-inf".to_string(), |v| v.to_string());
    let hi = hi.map_or("+inf".to_string(), |v| v.to_string());
    format!("{lo} <= value <= {hi}")
}

fn num_range(lo: Option<Bound>, hi: Option<Bound>) -> String {
    let op = |b: Option<Bound>| match b {
        Some(b) if !b.strict => "<=",
        _ => "<",
    };
    let lo_s = lo.map_or("-inf".to_string(), |b| b.value.to_string());
    let hi_s = hi.map_or("+inf".to_string(), |b| b.value.to_string());
    format!("{lo_s} {} value {} {hi_s}", op(lo), op(hi))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_is_sorted_and_unique() {
        let t = all();
        assert!(t.len() > 200, "{} options", t.len());
        assert!(t.windows(2).all(|w| w[0].name < w[1].name));
    }

    #[test]
    fn checks() {
        assert!(check_raw("mu_oracle", &"probing".into()).is_ok());
        assert!(check_raw("mu_oracle", &"PROBING".into()).is_ok());
        assert!(check_raw("mu_oracle", &"bogus".into()).is_err());
        assert!(check_raw("no_such_option", &1.0.into()).is_err());
        assert!(check_raw("max_soc", &2.into()).is_ok());
        assert!(check_raw("max_soc", &(-1).into()).is_err());
        assert!(check_raw("max_soc", &2.0.into()).is_err());
        // An integer for a number option is converted.
        assert_eq!(
            check_raw("bound_push", &1.into()).unwrap().1,
            OptionValue::Num(1.0)
        );
        // bound_push > 0 strictly; bound_frac <= 0.5.
        assert!(check_raw("bound_push", &0.0.into()).is_err());
        assert!(check_raw("bound_frac", &0.5.into()).is_ok());
        assert!(check_raw("bound_frac", &0.51.into()).is_err());
        assert!(check_raw("bound_push", &f64::NAN.into()).is_err());
        assert!(check_raw("linear_solver", &"ma97".into()).is_err());
        assert!(check_raw("linear_solver", &"mumps".into()).is_err());
        assert!(check_raw("option_file_name", &"ipopt.opt".into()).is_err());
        assert!(check_raw("warm_start_entire_iterate", &"yes".into()).is_err());
        assert!(check_raw("warm_start_entire_iterate", &"no".into()).is_ok());
        assert!(check_raw("mu_oracle", &"pro\0bing".into()).is_err());
        assert!(check_raw("max_cpu_time", &10.0.into()).is_ok());
    }
}
