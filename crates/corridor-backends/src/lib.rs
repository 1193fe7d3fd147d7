//! The planner's backends as a typed choice: [`Backend`] names one (`ipopt`, `ipopt-mumps`,
//! `ipopt-ldl`, `sqp`, `sqp-rti`; the variants of this build's features), parses from and
//! prints as that name, and [`builds`](Backend::build) the solver the planner takes.
//!
//! This crate is the one place that names concrete backends: it sits above
//! `corridor-ipopt` and `corridor-sqp` and below the simulation and the CLI, so the planner
//! depends on the [`NlpSolver`] interface only.
//!
//! ```
//! use corridor_backends::Backend;
//!
//! let names: Vec<String> = Backend::all().iter().map(|b| b.to_string()).collect();
//! assert!(names.iter().all(|n| n.parse::<Backend>().is_ok()));
//! assert!("cplex".parse::<Backend>().is_err());
//! ```
//!
//! Features: `ipopt` (the three Ipopt variants; links the system Ipopt) and `sqp` (the two
//! SQP variants, pure Rust), both on by default.
#![cfg_attr(docsrs, feature(doc_cfg))]
#![deny(missing_docs)]
#![forbid(unsafe_code)]

use corridor_nlp::{NlpSolver, SolverError};
use std::fmt;
use std::str::FromStr;
use thiserror::Error;

/// Iteration cap of a backend made by [`Backend::build`]: an MPC step that needs more is
/// better served by the planner's fallback plan than by a solve many periods long.
pub const PLANNER_MAX_ITERATIONS: u32 = 200;

/// A backend the planner can solve with (the variants of this build's features).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum Backend {
    /// Ipopt with its default linear solver (`ipopt`).
    /// Available with feature `ipopt`.
    #[cfg(feature = "ipopt")]
    #[cfg_attr(docsrs, doc(cfg(feature = "ipopt")))]
    Ipopt,
    /// Ipopt with MUMPS whatever the default (`ipopt-mumps`), for comparing linear solvers.
    /// Available with feature `ipopt`.
    #[cfg(feature = "ipopt")]
    #[cfg_attr(docsrs, doc(cfg(feature = "ipopt")))]
    IpoptMumps,
    /// Ipopt with corridor-ldl through Ipopt's MA27 hooks (`ipopt-ldl`).
    /// Available with feature `ipopt`.
    #[cfg(feature = "ipopt")]
    #[cfg_attr(docsrs, doc(cfg(feature = "ipopt")))]
    IpoptLdl,
    /// Full SQP, iterated to convergence (`sqp`).
    /// Available with feature `sqp`.
    #[cfg(feature = "sqp")]
    #[cfg_attr(docsrs, doc(cfg(feature = "sqp")))]
    Sqp,
    /// SQP real-time iteration: one QP step per MPC step (`sqp-rti`).
    /// Available with feature `sqp`.
    #[cfg(feature = "sqp")]
    #[cfg_attr(docsrs, doc(cfg(feature = "sqp")))]
    SqpRti,
}

/// A backend that could not be chosen or built.
#[derive(Clone, Debug, Error, PartialEq)]
#[non_exhaustive]
pub enum BackendError {
    /// No backend of this build has that name; `known` lists the ones it has.
    #[error("unknown backend `{name}`; this build has: {known}")]
    Unknown {
        /// The name asked for.
        name: String,
        /// The known names, comma-separated.
        known: String,
    },
    /// The backend refused its settings.
    #[error("backend `{backend}` refused its settings: {source}")]
    InvalidSettings {
        /// The backend.
        backend: Backend,
        /// What it said.
        #[source]
        source: SolverError,
    },
}

#[cfg(any(feature = "sqp", feature = "ipopt"))]
#[cfg_attr(docsrs, doc(cfg(any(feature = "sqp", feature = "ipopt"))))]
impl Default for Backend {
    /// Full SQP ([`Backend::Sqp`]) when this build has it, else Ipopt: on the 1000-run
    /// robustness campaign it falls back no more often than Ipopt at about a tenth of the
    /// time per step (`docs/decisions/0021-full-sqp-the-default-backend.md`). Ipopt remains
    /// the reference of `corridor reproduce` and `corridor compare`.
    fn default() -> Self {
        #[cfg(feature = "sqp")]
        return Backend::Sqp;
        #[cfg(all(not(feature = "sqp"), feature = "ipopt"))]
        return Backend::Ipopt;
    }
}

impl Backend {
    /// Every backend of this build, in the order of the CLI's help.
    pub fn all() -> &'static [Backend] {
        &[
            #[cfg(feature = "ipopt")]
            Backend::Ipopt,
            #[cfg(feature = "ipopt")]
            Backend::IpoptMumps,
            #[cfg(feature = "ipopt")]
            Backend::IpoptLdl,
            #[cfg(feature = "sqp")]
            Backend::Sqp,
            #[cfg(feature = "sqp")]
            Backend::SqpRti,
        ]
    }

    /// The backend's name (`ipopt`, `ipopt-mumps`, `ipopt-ldl`, `sqp`, `sqp-rti`).
    pub fn name(self) -> &'static str {
        match self {
            #[cfg(feature = "ipopt")]
            Backend::Ipopt => "ipopt",
            #[cfg(feature = "ipopt")]
            Backend::IpoptMumps => "ipopt-mumps",
            #[cfg(feature = "ipopt")]
            Backend::IpoptLdl => "ipopt-ldl",
            #[cfg(feature = "sqp")]
            Backend::Sqp => "sqp",
            #[cfg(feature = "sqp")]
            Backend::SqpRti => "sqp-rti",
        }
    }

    /// The names of [`all`](Self::all), comma-separated (for error messages).
    pub fn known_names() -> String {
        Backend::all()
            .iter()
            .map(|b| b.name())
            .collect::<Vec<_>>()
            .join(", ")
    }

    /// The solver, with its default settings except the iteration cap
    /// [`PLANNER_MAX_ITERATIONS`].
    ///
    /// # Errors
    /// [`BackendError::InvalidSettings`] when the backend refuses its settings.
    pub fn build(self) -> Result<Box<dyn NlpSolver + Send>, BackendError> {
        match self {
            #[cfg(feature = "ipopt")]
            Backend::Ipopt | Backend::IpoptMumps | Backend::IpoptLdl => {
                use corridor_ipopt::{IpoptSettings, IpoptSolver, LinearSolver};
                let mut settings =
                    IpoptSettings::default().with_max_iterations(PLANNER_MAX_ITERATIONS);
                match self {
                    Backend::IpoptMumps => settings.linear_solver = LinearSolver::Mumps,
                    Backend::IpoptLdl => settings.linear_solver = LinearSolver::Ldl,
                    _ => {}
                }
                let solver = IpoptSolver::new(settings).map_err(|e| self.refused(e))?;
                Ok(Box::new(solver))
            }
            #[cfg(feature = "sqp")]
            Backend::Sqp | Backend::SqpRti => {
                use corridor_sqp::{SqpSettings, SqpSolver};
                let settings = if self == Backend::Sqp {
                    SqpSettings::default()
                } else {
                    SqpSettings::rti()
                };
                let solver = SqpSolver::new(settings.with_max_iterations(PLANNER_MAX_ITERATIONS))
                    .map_err(|e| self.refused(e))?;
                Ok(Box::new(solver))
            }
        }
    }
}

impl Backend {
    /// The error of this backend refusing its settings with `source`.
    #[cfg_attr(not(any(feature = "ipopt", feature = "sqp")), allow(dead_code))]
    fn refused(self, source: SolverError) -> BackendError {
        BackendError::InvalidSettings {
            backend: self,
            source,
        }
    }
}

impl fmt::Display for Backend {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Backend {
    type Err = BackendError;

    /// The backend of that name.
    ///
    /// # Errors
    /// [`BackendError::Unknown`], listing this build's names.
    fn from_str(name: &str) -> Result<Self, Self::Err> {
        Backend::all()
            .iter()
            .copied()
            .find(|b| b.name() == name)
            .ok_or_else(|| BackendError::Unknown {
                name: name.to_string(),
                known: Backend::known_names(),
            })
    }
}

#[cfg(test)]
mod tests {
    #[cfg(feature = "sqp")]
    #[test]
    fn full_sqp_is_the_default_backend() {
        assert_eq!(Backend::default(), Backend::Sqp);
        assert_eq!(Backend::default().to_string(), "sqp");
    }

    use super::*;

    #[test]
    fn names_round_trip_and_an_unknown_one_lists_the_known() {
        for b in Backend::all() {
            assert_eq!(b.to_string().parse::<Backend>(), Ok(*b));
        }
        let err = "nope".parse::<Backend>().unwrap_err();
        assert!(err.to_string().contains("unknown backend `nope`"), "{err}");
        for b in Backend::all() {
            assert!(err.to_string().contains(b.name()), "{err}");
        }
    }

    #[cfg(feature = "sqp")]
    #[test]
    fn the_sqp_backends_declare_their_kind() {
        use corridor_nlp::SolverKind;
        assert_eq!(Backend::Sqp.build().unwrap().kind(), SolverKind::Converging);
        let rti = Backend::SqpRti.build().unwrap();
        assert_eq!(rti.kind(), SolverKind::RealTimeIteration);
        assert_eq!(rti.name(), "sqp-rti");
    }
}

/// The README's examples, compiled and run as doctests.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeDoctests;
