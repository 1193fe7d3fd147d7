//! The option table in `src/options/table.rs` against the Ipopt we link: every option Ipopt
//! documents is in the table with the same type, bounds and allowed strings, and Ipopt accepts
//! each table entry's default through the `AddIpopt*Option` function of the table's type.
//!
//! With `CORRIDOR_IPOPT_REGENERATE=1` the test instead rewrites `src/options/table.rs` from
//! the linked Ipopt (types are probed with `AddIpopt*Option`, which prints Ipopt's complaints
//! about the wrong guesses to stdout: expected in that mode only).
//!
//! One test in this binary: it calls Ipopt directly, without `IpoptSolver`'s lock.
#![cfg(feature = "ffi")]

use ipopt_sys::*;
use std::collections::BTreeMap;
use std::ffi::CString;
use std::fmt::Write as _;

#[derive(Clone, Debug, PartialEq)]
enum Parsed {
    Str(Vec<String>, String),
    /// lower, lower strict, default, upper, upper strict (as printed), integer-looking.
    Numeric {
        lo: Option<(f64, bool)>,
        default: String,
        hi: Option<(f64, bool)>,
    },
}

unsafe extern "C" fn f(_: Index, x: *mut Number, _: Bool, o: *mut Number, _: UserDataPtr) -> Bool {
    // SAFETY: n = 1: x and o point to one number each.
    unsafe { *o = (*x) * (*x) };
    Bool::from(true)
}
unsafe extern "C" fn gf(_: Index, x: *mut Number, _: Bool, g: *mut Number, _: UserDataPtr) -> Bool {
    // SAFETY: n = 1.
    unsafe { *g = 2.0 * (*x) };
    Bool::from(true)
}
unsafe extern "C" fn g(
    _: Index,
    _: *mut Number,
    _: Bool,
    _: Index,
    _: *mut Number,
    _: UserDataPtr,
) -> Bool {
    Bool::from(true)
}
unsafe extern "C" fn jg(
    _: Index,
    _: *mut Number,
    _: Bool,
    _: Index,
    _: Index,
    _: *mut Index,
    _: *mut Index,
    _: *mut Number,
    _: UserDataPtr,
) -> Bool {
    Bool::from(true)
}
unsafe extern "C" fn h(
    _: Index,
    _: *mut Number,
    _: Bool,
    s: Number,
    _: Index,
    _: *mut Number,
    _: Bool,
    _: Index,
    r: *mut Index,
    c: *mut Index,
    v: *mut Number,
    _: UserDataPtr,
) -> Bool {
    // SAFETY: one Hessian entry: structure mode writes r[0], c[0]; value mode v[0].
    unsafe {
        if v.is_null() {
            *r = 0;
            *c = 0;
        } else {
            *v = 2.0 * s;
        }
    }
    Bool::from(true)
}

/// A live trivial problem (min x^2, -1 <= x <= 1), freed on drop.
struct Trivial(IpoptProblem);
impl Trivial {
    fn new() -> Self {
        let (mut l, mut u) = (-1.0, 1.0);
        // SAFETY: n = 1, m = 0; the callbacks match the typedefs.
        let p = unsafe {
            CreateIpoptProblem(
                1,
                &mut l,
                &mut u,
                0,
                std::ptr::null_mut(),
                std::ptr::null_mut(),
                0,
                1,
                0,
                Some(f),
                Some(g),
                Some(gf),
                Some(jg),
                Some(h),
            )
        };
        assert!(!p.is_null());
        Trivial(p)
    }
    fn str(&self, k: &str, v: &str) -> bool {
        let (k, v) = (CString::new(k).unwrap(), CString::new(v).unwrap());
        // SAFETY: live problem, NUL-terminated strings.
        unsafe { AddIpoptStrOption(self.0, k.as_ptr() as _, v.as_ptr() as _) != Bool::from(false) }
    }
    fn int(&self, k: &str, v: i32) -> bool {
        let k = CString::new(k).unwrap();
        // SAFETY: live problem, NUL-terminated string.
        unsafe { AddIpoptIntOption(self.0, k.as_ptr() as _, v) != Bool::from(false) }
    }
    fn num(&self, k: &str, v: f64) -> bool {
        let k = CString::new(k).unwrap();
        // SAFETY: live problem, NUL-terminated string.
        unsafe { AddIpoptNumOption(self.0, k.as_ptr() as _, v) != Bool::from(false) }
    }
}
impl Drop for Trivial {
    fn drop(&mut self) {
        // SAFETY: created by CreateIpoptProblem, freed once.
        unsafe { FreeIpoptProblem(self.0) }
    }
}

/// Ipopt's own documentation of its options, written to a file and read back.
fn documentation() -> String {
    let path =
        std::env::temp_dir().join(format!("corridor-ipopt-options-{}.txt", std::process::id()));
    let p = Trivial::new();
    assert!(p.str("option_file_name", ""));
    assert!(p.str("sb", "yes"));
    assert!(p.int("print_level", 0));
    assert!(p.int("max_iter", 0));
    assert!(p.str("print_options_documentation", "yes"));
    let name = CString::new(path.to_str().unwrap()).unwrap();
    // SAFETY: live problem, NUL-terminated file name.
    let opened = unsafe { OpenIpoptOutputFile(p.0, name.as_ptr() as _, 3) };
    assert_ne!(opened, Bool::from(false));
    let mut x = 0.5;
    // SAFETY: n = 1, the other outputs are optional (NULL).
    let _ = unsafe {
        IpoptSolve(
            p.0,
            &mut x,
            std::ptr::null_mut(),
            std::ptr::null_mut(),
            std::ptr::null_mut(),
            std::ptr::null_mut(),
            std::ptr::null_mut(),
            std::ptr::null_mut(),
        )
    };
    drop(p); // closes the journal file
    let text = std::fs::read_to_string(&path).unwrap();
    let _ = std::fs::remove_file(&path);
    text
}

fn parse_bound(s: &str) -> Option<f64> {
    match s.trim() {
        "-inf" | "+inf" => None,
        v => Some(v.parse().unwrap_or_else(|_| panic!("bound {v:?}"))),
    }
}

/// Parses the `print_options_documentation` format of Ipopt 3.11.
fn parse(doc: &str) -> BTreeMap<String, Parsed> {
    let mut out = BTreeMap::new();
    let mut current: Option<String> = None;
    for line in doc.lines() {
        let starts_name = line.starts_with(|c: char| c.is_ascii_lowercase());
        if starts_name {
            let name: String = line
                .chars()
                .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
                .collect();
            let rest = line[name.len()..].trim();
            let parsed = if let Some(def) = rest.strip_prefix("(\"") {
                Parsed::Str(Vec::new(), def.trim_end_matches("\")").to_string())
            } else {
                // lower op (default) op upper
                let (lo_part, rest) = rest.split_once('(').expect("numeric line");
                let (def, hi_part) = rest.split_once(')').expect("numeric line");
                let lo_part = lo_part.trim();
                let (lo_s, lo_op) = lo_part.rsplit_once(' ').expect("lower op");
                let hi_part = hi_part.trim();
                let (hi_op, hi_s) = hi_part.split_once(' ').expect("upper op");
                let lo = parse_bound(lo_s).map(|v| (v, lo_op.trim() == "<"));
                let hi = parse_bound(hi_s).map(|v| (v, hi_op.trim() == "<"));
                Parsed::Numeric {
                    lo,
                    default: def.trim().to_string(),
                    hi,
                }
            };
            out.insert(name.clone(), parsed);
            current = Some(name);
        } else if let Some(value) = line.strip_prefix("    - ") {
            let v = value.split_whitespace().next().unwrap_or("").to_string();
            if let Some(Parsed::Str(values, _)) = current.as_ref().and_then(|c| out.get_mut(c)) {
                values.push(v);
            }
        } else if line.starts_with("###") {
            current = None;
        }
    }
    // Undocumented in 3.11 but registered, and set by IpoptSolver.
    out.entry("sb".into())
        .or_insert_with(|| Parsed::Str(vec!["no".into(), "yes".into()], "no".into()));
    out
}

fn fmt_f64(v: f64) -> String {
    let s = format!("{v:?}");
    if s.contains('e') || s.contains('.') {
        s
    } else {
        format!("{s}.0")
    }
}

fn regenerate(parsed: &BTreeMap<String, Parsed>) {
    let mut src = String::from(
        "//! Ipopt 3.11.9's registered options: GENERATED by\n\
         //! `CORRIDOR_IPOPT_REGENERATE=1 cargo test -p corridor-ipopt --test option_table`\n\
         //! from the linked Ipopt's `print_options_documentation`; checked against it by that\n\
         //! test on every run. Do not edit by hand.\n\n\
         use super::{Bound, Kind, Spec};\n\n\
         /// Every option, sorted by name.\n\
         pub(crate) static OPTIONS: &[Spec] = &[\n",
    );
    let bound = |b: Option<(f64, bool)>| match b {
        None => "None".to_string(),
        Some((v, strict)) => format!("Some(Bound {{ value: {}, strict: {strict} }})", fmt_f64(v)),
    };
    for (name, p) in parsed {
        let kind = match p {
            Parsed::Str(values, _) => {
                let vals: Vec<String> = values.iter().map(|v| format!("{v:?}")).collect();
                format!("Kind::Str(&[{}])", vals.join(", "))
            }
            Parsed::Numeric { lo, default, hi } => {
                let def: f64 = default.parse().unwrap();
                // An integer option accepts AddIpoptIntOption with an integral default.
                let is_int = def.fract() == 0.0 && def.abs() < 2e9 && {
                    let t = Trivial::new();
                    t.int(name, def as i32)
                };
                if is_int {
                    let b = |b: Option<(f64, bool)>| {
                        b.map_or("None".to_string(), |(v, _)| format!("Some({})", v as i64))
                    };
                    format!("Kind::Int({}, {})", b(*lo), b(*hi))
                } else {
                    format!("Kind::Num({}, {})", bound(*lo), bound(*hi))
                }
            }
        };
        writeln!(src, "    Spec {{ name: {name:?}, kind: {kind} }},").unwrap();
    }
    src.push_str("];\n");
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/src/options/table.rs");
    std::fs::write(path, src).unwrap();
}

/// The default if it lies inside the bounds (for `neg_curv_test_tol` it does not:
/// `0 < (0)`), else a value that does.
fn inside(lo: Option<(f64, bool)>, hi: Option<(f64, bool)>, default: f64) -> f64 {
    let ok_lo = lo.is_none_or(|(l, strict)| if strict { default > l } else { default >= l });
    let ok_hi = hi.is_none_or(|(h, strict)| if strict { default < h } else { default <= h });
    match (ok_lo && ok_hi, lo, hi) {
        (true, _, _) => default,
        (false, Some((l, _)), Some((h, _))) => 0.5 * (l + h),
        (false, Some((l, _)), None) => l + 1.0,
        (false, None, Some((h, _))) => h - 1.0,
        (false, None, None) => default,
    }
}

#[test]
fn option_table_matches_the_linked_ipopt() {
    let doc = documentation();
    let parsed = parse(&doc);
    assert!(parsed.len() > 200, "parsed only {} options", parsed.len());
    if std::env::var_os("CORRIDOR_IPOPT_REGENERATE").is_some() {
        regenerate(&parsed);
        return;
    }
    let table = corridor_ipopt::__option_table();
    let names: Vec<&str> = table.iter().map(|(n, _)| *n).collect();
    let parsed_names: Vec<&str> = parsed.keys().map(String::as_str).collect();
    assert_eq!(
        names, parsed_names,
        "table and Ipopt disagree on the option names"
    );

    let t = Trivial::new();
    for (name, kind) in &table {
        let p = &parsed[*name];
        match (kind, p) {
            (corridor_ipopt::__OptionKind::Str(values), Parsed::Str(doc_values, default)) => {
                assert_eq!(values, doc_values, "allowed values of {name}");
                assert!(t.str(name, default), "{name} = {default:?} refused");
            }
            (
                corridor_ipopt::__OptionKind::Int(lo, hi),
                Parsed::Numeric {
                    lo: dlo,
                    default,
                    hi: dhi,
                },
            ) => {
                assert_eq!(*lo, dlo.map(|b| b.0 as i32), "lower bound of {name}");
                assert_eq!(*hi, dhi.map(|b| b.0 as i32), "upper bound of {name}");
                assert!(
                    t.int(name, default.parse().unwrap()),
                    "{name} as integer refused"
                );
            }
            (
                corridor_ipopt::__OptionKind::Num(lo, hi),
                Parsed::Numeric {
                    lo: dlo,
                    default,
                    hi: dhi,
                },
            ) => {
                assert_eq!(lo, dlo, "lower bound of {name}");
                assert_eq!(hi, dhi, "upper bound of {name}");
                let v = inside(*lo, *hi, default.parse().unwrap());
                assert!(t.num(name, v), "{name} = {v} as number refused");
            }
            (k, p) => panic!("{name}: table says {k:?}, Ipopt documents {p:?}"),
        }
    }
}
