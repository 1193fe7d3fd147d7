//! Small NLPs with known answers, shared by the backends' tests, examples and benchmarks:
//! HS071 (`f* = 17.0140173`), the Rosenbrock function, and an infeasible problem;
//! [`alloc_count`], the per-thread counting allocator of the no-allocation tests; and [`dlc`],
//! the double-lane-change centre line. The problems implement `corridor_nlp::Nlp` and need the
//! default feature `problems`; `alloc_count` and `dlc` need nothing, so corridor-mpc's and
//! corridor-capi's tests use them with the feature off. Not published (`publish = false`):
//! the crates' tests, examples and benchmarks use it by path.
#![deny(missing_docs)]
#![deny(unsafe_code)]

#[allow(unsafe_code)] // a `GlobalAlloc` impl; every unsafe block has its SAFETY line
pub mod alloc_count;
pub mod dlc;

#[cfg(feature = "problems")]
mod problems;
#[cfg(feature = "problems")]
pub use problems::{Hs071, Infeasible, Rosenbrock, HS071_F, HS071_X};
