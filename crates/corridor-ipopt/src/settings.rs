//! [`IpoptSettings`]: what the backend tells Ipopt, validated before any of it reaches C.

use crate::options::{self, OptionValue};
use corridor_nlp::{InvalidSetting, SolverError};
use std::path::PathBuf;
use std::time::Duration;

/// The sparse symmetric indefinite linear solver Ipopt factorises its KKT systems with.
///
/// Only the solvers the linked Ipopt really has are offered. Debian's Ipopt 3.11.9 has
/// MUMPS (sequential) alone: `ma27`, `ma57`, `ma77`, `ma86`, `pardiso`, `wsmp` fail there
/// with `Invalid_Option`, and `ma97` makes the HSL loader call `exit(1)`, killing the
/// process — except `ma27` once [`LinearSolver::Ldl`] has handed Ipopt our own MA27-compatible
/// functions through the HSL loader. With the cargo feature `hsl` (for an Ipopt built with the
/// HSL solvers, see `build.md`) the HSL variants appear.
///
/// The default is [`LinearSolver::Ldl`] where the linked Ipopt has the HSL loader (Debian's
/// 3.11.9 does) and the feature `hsl` is off, otherwise [`LinearSolver::Mumps`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum LinearSolver {
    /// MUMPS, sequential (the only solver in Debian's build; the default where
    /// [`LinearSolver::Ldl`] is not available).
    Mumps,
    /// corridor-ldl's sparse LDLᵀ through Ipopt's MA27 hooks: the solver registers
    /// corridor-ldl's MA27-compatible functions with Ipopt's HSL loader (`LSL_setMA27`, once
    /// per process) and sets `linear_solver ma27`; the `ma27_*` raw options apply
    /// (`ma27_pivtol` is its pivot threshold). Needs a linked Ipopt with the HSL loader
    /// (Debian's 3.11.9 has it); refused with the feature `hsl`, where `ma27` is HSL's own.
    /// Static 1×1/2×2 pivots, see the `corridor-ldl` crate docs. The default where available:
    /// ~40 % fewer instructions per double-lane-change solve than MUMPS with the same
    /// iteration counts (`docs/measurements/linear-solvers.md`).
    Ldl,
    /// HSL MA27 (needs an Ipopt built with HSL). Available with feature `hsl`.
    #[cfg(feature = "hsl")]
    #[cfg_attr(docsrs, doc(cfg(feature = "hsl")))]
    Ma27,
    /// HSL MA57 (needs an Ipopt built with HSL). Available with feature `hsl`.
    #[cfg(feature = "hsl")]
    #[cfg_attr(docsrs, doc(cfg(feature = "hsl")))]
    Ma57,
    /// HSL MA86 (needs an Ipopt built with HSL). Available with feature `hsl`.
    #[cfg(feature = "hsl")]
    #[cfg_attr(docsrs, doc(cfg(feature = "hsl")))]
    Ma86,
    /// HSL MA97 (needs an Ipopt built with HSL). Available with feature `hsl`.
    #[cfg(feature = "hsl")]
    #[cfg_attr(docsrs, doc(cfg(feature = "hsl")))]
    Ma97,
}

impl Default for LinearSolver {
    fn default() -> Self {
        if cfg!(all(ipopt_hsl_loader, not(feature = "hsl"))) {
            LinearSolver::Ldl
        } else {
            LinearSolver::Mumps
        }
    }
}

impl LinearSolver {
    /// The value of Ipopt's `linear_solver` option.
    pub fn ipopt_name(self) -> &'static str {
        match self {
            LinearSolver::Mumps => "mumps",
            LinearSolver::Ldl => "ma27",
            #[cfg(feature = "hsl")]
            LinearSolver::Ma27 => "ma27",
            #[cfg(feature = "hsl")]
            LinearSolver::Ma57 => "ma57",
            #[cfg(feature = "hsl")]
            LinearSolver::Ma86 => "ma86",
            #[cfg(feature = "hsl")]
            LinearSolver::Ma97 => "ma97",
        }
    }
}

/// How Ipopt updates the barrier parameter `mu` (option `mu_strategy`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum MuStrategy {
    /// Fiacco–McCormick: decrease `mu` monotonically (Ipopt's default; robust, and the one
    /// a warm start with a small `mu_init` benefits from).
    #[default]
    Monotone,
    /// Adaptive `mu` (often fewer iterations from a cold start on hard problems).
    Adaptive,
}

/// Which Hessian of the Lagrangian Ipopt uses (option `hessian_approximation`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Hessian {
    /// The exact Hessian from [`corridor_nlp::Nlp::hessian_values`].
    #[default]
    Exact,
    /// Limited-memory quasi-Newton (L-BFGS); the problem's Hessian is never evaluated.
    LimitedMemory,
}

/// Ipopt's finite-difference check of the problem's derivatives (option `derivative_test`),
/// run at the starting point before the first iteration. Its findings are written to the
/// Ipopt journal, so combine it with [`IpoptSettings::output_file`] to read them.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum DerivativeTest {
    /// No check (default).
    #[default]
    None,
    /// Check the gradient and the Jacobian.
    FirstOrder,
    /// Check the gradient, the Jacobian and the Hessian.
    SecondOrder,
    /// Check the Hessian only.
    OnlySecondOrder,
}

impl DerivativeTest {
    fn ipopt_name(self) -> &'static str {
        match self {
            DerivativeTest::None => "none",
            DerivativeTest::FirstOrder => "first-order",
            DerivativeTest::SecondOrder => "second-order",
            DerivativeTest::OnlySecondOrder => "only-second-order",
        }
    }
}

/// How a solve given multipliers ([`corridor_nlp::NlpSolver::solve`] with `Some(warm)`)
/// starts. With multipliers Ipopt runs with `warm_start_init_point yes` and these pushes;
/// the defaults keep a point that is already (nearly) optimal where it is, instead of
/// pushing it `0.001` into the interior (Ipopt's warm-start default) or `0.01` (cold).
///
/// Measured on HS071 (cold: 8 iterations): from the exact solution, pushes `1e-6` with
/// `mu_init = 1e-9` take 1 iteration (Ipopt's defaults 3); from the solution perturbed by
/// 10 %, 4 iterations, where `mu_init = 1e-6` takes 5 and `1e-5` takes 8. Pushes of `1e-9`
/// need the small `mu_init` even more (11 iterations with `mu_init = 1e-6`). Raise `mu_init`
/// if warm starts are often far from the new solution.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WarmStart {
    /// `warm_start_bound_push`: absolute distance the start is moved inside a bound (units of `x`).
    pub bound_push: f64,
    /// `warm_start_bound_frac`: the same as a fraction of the bound interval (dimensionless, `(0, 0.5]`).
    pub bound_frac: f64,
    /// `warm_start_slack_bound_push`: the same for constraint slacks (units of `g`).
    pub slack_bound_push: f64,
    /// `warm_start_slack_bound_frac`: the same for constraint slacks, relative (dimensionless, `(0, 0.5]`).
    pub slack_bound_frac: f64,
    /// `warm_start_mult_bound_push`: smallest bound multiplier kept (units of `z`).
    pub mult_bound_push: f64,
    /// `mu_init` for a warm start: initial barrier parameter (dimensionless, `> 0`).
    pub mu_init: f64,
}

impl Default for WarmStart {
    fn default() -> Self {
        Self {
            bound_push: 1e-6,
            bound_frac: 1e-6,
            slack_bound_push: 1e-6,
            slack_bound_frac: 1e-6,
            mult_bound_push: 1e-6,
            mu_init: 1e-9,
        }
    }
}

/// Settings of [`crate::IpoptSolver`]: a plain struct with defaults that suit corridor's MPC
/// (silent, MUMPS, exact Hessian, a cheap MUMPS memory estimate). Every field maps to Ipopt
/// options; anything else goes through [`IpoptSettings::raw_options`], checked against the
/// options Ipopt 3.11.9 registers.
#[derive(Clone, Debug, PartialEq)]
pub struct IpoptSettings {
    /// `tol`: relative convergence tolerance of the scaled NLP error (dimensionless, `> 0`).
    pub tolerance: f64,
    /// `acceptable_tol`: the looser tolerance behind [`corridor_nlp::SolveStatus::Acceptable`] (dimensionless, `> 0`).
    pub acceptable_tolerance: f64,
    /// `acceptable_iter`: consecutive "acceptable" iterations before stopping there (count; 0 disables).
    pub acceptable_iterations: u32,
    /// `max_iter`: iteration limit (count).
    pub max_iterations: u32,
    /// Wall-clock limit of one solve (`None`: none), checked at every iteration; Ipopt 3.11 only has a CPU-time limit.
    pub time_limit: Option<Duration>,
    /// `print_level` of Ipopt's console (stdout) output, 0 (silent, default) to 12; 0 also suppresses the banner.
    pub print_level: u8,
    /// A file that receives Ipopt's journal at [`IpoptSettings::file_print_level`] (`None`: no file).
    pub output_file: Option<PathBuf>,
    /// Verbosity of [`IpoptSettings::output_file`], 0 to 12 (5 is Ipopt's usual iteration log).
    pub file_print_level: u8,
    /// `linear_solver`: the sparse linear solver.
    pub linear_solver: LinearSolver,
    /// `mu_strategy`: barrier-parameter update.
    pub mu_strategy: MuStrategy,
    /// `mu_init`: initial barrier parameter of a cold start (dimensionless, `> 0`).
    pub mu_init: f64,
    /// `hessian_approximation`: exact or limited-memory Hessian.
    pub hessian: Hessian,
    /// `derivative_test`: finite-difference check of the derivatives at the start point.
    pub derivative_test: DerivativeTest,
    /// `min_refinement_steps`: iterative-refinement steps forced per linear solve (count; Ipopt's default 1; with 0 Ipopt still refines whenever the residual is too large).
    pub min_refinement_steps: u32,
    /// `mumps_mem_percent`: extra MUMPS workspace over its estimate (percent; Ipopt's default 1000 costs time on small problems, MUMPS grows it on demand).
    pub mumps_mem_percent: u32,
    /// How a solve with multipliers starts (the `warm_start_*` options and its `mu_init`).
    pub warm_start: WarmStart,
    /// Further Ipopt options, applied after the typed ones; each is checked against Ipopt's option table (name, type, range, allowed strings) before it reaches C.
    pub raw_options: Vec<(String, OptionValue)>,
}

impl Default for IpoptSettings {
    fn default() -> Self {
        Self {
            tolerance: 1e-8,
            acceptable_tolerance: 1e-6,
            acceptable_iterations: 15,
            max_iterations: 3000,
            time_limit: None,
            print_level: 0,
            output_file: None,
            file_print_level: 5,
            linear_solver: LinearSolver::default(),
            mu_strategy: MuStrategy::Monotone,
            mu_init: 0.1,
            hessian: Hessian::Exact,
            derivative_test: DerivativeTest::None,
            min_refinement_steps: 0,
            mumps_mem_percent: 5,
            warm_start: WarmStart::default(),
            raw_options: Vec::new(),
        }
    }
}

/// One option as it is handed to Ipopt, after validation.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct ResolvedOption {
    pub name: &'static str,
    pub value: OptionValue,
}

/// The options a solve sets, split into those of every solve and those of a warm start.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct ResolvedSettings {
    pub common: Vec<ResolvedOption>,
    pub cold: Vec<ResolvedOption>,
    pub warm: Vec<ResolvedOption>,
    pub output_file: Option<(std::ffi::CString, i32)>,
    pub time_limit: Option<Duration>,
}

/// Field `name` = `value` refused for `reason`.
fn invalid(name: &str, value: impl std::fmt::Display, reason: impl Into<String>) -> SolverError {
    SolverError::InvalidSettings(InvalidSetting::new(name, value, reason))
}

fn positive(name: &str, v: f64) -> Result<f64, SolverError> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(invalid(name, v, "must be finite and > 0"))
    }
}

fn count(name: &str, v: u32) -> Result<i32, SolverError> {
    i32::try_from(v).map_err(|_| invalid(name, v, format!("exceeds {}", i32::MAX)))
}

impl IpoptSettings {
    /// Sets [`IpoptSettings::tolerance`].
    pub fn with_tolerance(mut self, tol: f64) -> Self {
        self.tolerance = tol;
        self
    }
    /// Sets [`IpoptSettings::max_iterations`].
    pub fn with_max_iterations(mut self, n: u32) -> Self {
        self.max_iterations = n;
        self
    }
    /// Sets [`IpoptSettings::time_limit`].
    pub fn with_time_limit(mut self, limit: Duration) -> Self {
        self.time_limit = Some(limit);
        self
    }
    /// Sets [`IpoptSettings::print_level`].
    pub fn with_print_level(mut self, level: u8) -> Self {
        self.print_level = level;
        self
    }
    /// Sets [`IpoptSettings::output_file`] and [`IpoptSettings::file_print_level`].
    pub fn with_output_file(mut self, path: impl Into<PathBuf>, level: u8) -> Self {
        self.output_file = Some(path.into());
        self.file_print_level = level;
        self
    }
    /// Sets [`IpoptSettings::linear_solver`].
    pub fn with_linear_solver(mut self, solver: LinearSolver) -> Self {
        self.linear_solver = solver;
        self
    }
    /// Sets [`IpoptSettings::mu_strategy`].
    pub fn with_mu_strategy(mut self, strategy: MuStrategy) -> Self {
        self.mu_strategy = strategy;
        self
    }
    /// Sets [`IpoptSettings::hessian`].
    pub fn with_hessian(mut self, hessian: Hessian) -> Self {
        self.hessian = hessian;
        self
    }
    /// Sets [`IpoptSettings::derivative_test`].
    pub fn with_derivative_test(mut self, test: DerivativeTest) -> Self {
        self.derivative_test = test;
        self
    }
    /// Sets [`IpoptSettings::warm_start`].
    pub fn with_warm_start(mut self, warm: WarmStart) -> Self {
        self.warm_start = warm;
        self
    }
    /// Appends a raw Ipopt option (checked when the solver is built).
    pub fn with_option(mut self, name: impl Into<String>, value: impl Into<OptionValue>) -> Self {
        self.raw_options.push((name.into(), value.into()));
        self
    }

    /// Checks every field and raw option, without calling Ipopt.
    ///
    /// # Errors
    /// [`SolverError::InvalidSettings`] naming the first offending field or option.
    pub fn validate(&self) -> Result<(), SolverError> {
        self.resolve().map(|_| ())
    }

    pub(crate) fn resolve(&self) -> Result<ResolvedSettings, SolverError> {
        use OptionValue::{Int, Num, Str};
        let opt = |name: &'static str, value: OptionValue| ResolvedOption { name, value };
        let level = |name: &str, v: u8| -> Result<i32, SolverError> {
            if v <= 12 {
                Ok(i32::from(v))
            } else {
                Err(invalid(name, v, "must be 0..=12"))
            }
        };
        if self.linear_solver == LinearSolver::Ldl && cfg!(feature = "hsl") {
            return Err(invalid(
                "linear_solver",
                "LinearSolver::Ldl",
                "hands Ipopt corridor-ldl as MA27 through the HSL loader; with the feature `hsl` \
                 the linked Ipopt has HSL's own MA27 (use LinearSolver::Ma27)",
            ));
        }
        let mut common = vec![
            // Never read an `ipopt.opt` from the working directory.
            opt("option_file_name", Str(String::new())),
            opt("sb", Str("yes".into())),
            opt("print_level", Int(level("print_level", self.print_level)?)),
            opt("tol", Num(positive("tolerance", self.tolerance)?)),
            opt(
                "acceptable_tol",
                Num(positive("acceptable_tolerance", self.acceptable_tolerance)?),
            ),
            opt(
                "acceptable_iter",
                Int(count("acceptable_iterations", self.acceptable_iterations)?),
            ),
            opt(
                "max_iter",
                Int(count("max_iterations", self.max_iterations)?),
            ),
            opt("linear_solver", Str(self.linear_solver.ipopt_name().into())),
            opt(
                "mu_strategy",
                Str(match self.mu_strategy {
                    MuStrategy::Monotone => "monotone",
                    MuStrategy::Adaptive => "adaptive",
                }
                .into()),
            ),
            opt(
                "hessian_approximation",
                Str(match self.hessian {
                    Hessian::Exact => "exact",
                    Hessian::LimitedMemory => "limited-memory",
                }
                .into()),
            ),
            opt(
                "derivative_test",
                Str(self.derivative_test.ipopt_name().into()),
            ),
            opt(
                "min_refinement_steps",
                Int(count("min_refinement_steps", self.min_refinement_steps)?),
            ),
            opt(
                "mumps_mem_percent",
                Int(count("mumps_mem_percent", self.mumps_mem_percent)?),
            ),
        ];
        if let Some(limit) = self.time_limit {
            if limit.is_zero() {
                return Err(invalid("time_limit", "0 s", "must be > 0"));
            }
        }
        let w = &self.warm_start;
        let frac = |name: &str, v: f64| -> Result<f64, SolverError> {
            let v = positive(name, v)?;
            if v <= 0.5 {
                Ok(v)
            } else {
                Err(invalid(name, v, "must be in (0, 0.5]"))
            }
        };
        let cold = vec![opt("mu_init", Num(positive("mu_init", self.mu_init)?))];
        let warm = vec![
            opt("warm_start_init_point", Str("yes".into())),
            opt(
                "warm_start_bound_push",
                Num(positive("warm_start.bound_push", w.bound_push)?),
            ),
            opt(
                "warm_start_bound_frac",
                Num(frac("warm_start.bound_frac", w.bound_frac)?),
            ),
            opt(
                "warm_start_slack_bound_push",
                Num(positive("warm_start.slack_bound_push", w.slack_bound_push)?),
            ),
            opt(
                "warm_start_slack_bound_frac",
                Num(frac("warm_start.slack_bound_frac", w.slack_bound_frac)?),
            ),
            opt(
                "warm_start_mult_bound_push",
                Num(positive("warm_start.mult_bound_push", w.mult_bound_push)?),
            ),
            opt("mu_init", Num(positive("warm_start.mu_init", w.mu_init)?)),
        ];
        for (name, value) in &self.raw_options {
            let (name, value) = options::check_raw(name, value)?;
            common.push(opt(name, value));
        }
        let output_file = match &self.output_file {
            None => None,
            Some(path) => {
                let s = path
                    .to_str()
                    .ok_or_else(|| invalid("output_file", path.display(), "is not valid UTF-8"))?;
                let c = std::ffi::CString::new(s)
                    .map_err(|_| invalid("output_file", s.escape_debug(), "contains a NUL byte"))?;
                Some((c, level("file_print_level", self.file_print_level)?))
            }
        };
        // Every value, typed or raw, must also pass Ipopt's own checks (ranges, strings):
        // a value Ipopt rejects would be printed to stdout by Ipopt.
        for o in common.iter().chain(&cold).chain(&warm) {
            options::check_known(o.name, &o.value)?;
        }
        Ok(ResolvedSettings {
            common,
            cold,
            warm,
            output_file,
            time_limit: self.time_limit,
        })
    }
}
