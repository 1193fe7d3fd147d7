//! Small NLPs with known answers, shared by the backends' tests, examples and benchmarks:
//! HS071 (`f* = 17.0140173`), the Rosenbrock function, and an infeasible problem; and
//! [`alloc_count`], the per-thread counting allocator of the no-allocation tests. The problems
//! implement `corridor_nlp::Nlp` and need the default feature `problems`; `alloc_count` needs
//! nothing, so corridor-nlp's own tests use it with the feature off.
#![deny(missing_docs)]
#![deny(unsafe_code)]

#[allow(unsafe_code)] // a `GlobalAlloc` impl; every unsafe block has its SAFETY line
pub mod alloc_count;

#[cfg(feature = "problems")]
mod problems;
#[cfg(feature = "problems")]
pub use problems::{Hs071, Infeasible, Rosenbrock, HS071_F, HS071_X};
