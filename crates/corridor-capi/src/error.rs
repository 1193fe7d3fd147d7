//! Status codes, the per-thread last error, and the guard that keeps panics on this side.

use std::cell::RefCell;
use std::ffi::{c_char, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};

/// The outcome of every call.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CorridorStatus {
    /// Done. A step that applied a fallback plan is also `OK` (see `CorridorPlanInfo::fallback`).
    Ok = 0,
    /// A required pointer was NULL.
    NullArgument = 1,
    /// An argument is out of range: an unknown name, a non-finite number, an unknown
    /// operator code, a string that is not UTF-8.
    InvalidArgument = 2,
    /// What the callables returned cannot be planned with (a NaN corridor, a constraint that
    /// is not finite, a callable that returned non-zero); the message names the callable and
    /// the horizon step `k`.
    InvalidInput = 3,
    /// A plan buffer is shorter than the horizon needs; the message says how long it must be.
    BufferTooSmall = 4,
    /// The planner could not produce any plan.
    Failed = 5,
    /// A bug in the library, caught before it could cross the boundary.
    Panic = 6,
}

/// A failed call: its status and what to tell the caller.
#[derive(Debug)]
pub(crate) struct Failure {
    pub(crate) status: CorridorStatus,
    pub(crate) message: String,
}

impl Failure {
    pub(crate) fn new(status: CorridorStatus, message: impl Into<String>) -> Self {
        Self {
            status,
            message: message.into(),
        }
    }

    pub(crate) fn null(argument: &str) -> Self {
        Self::new(
            CorridorStatus::NullArgument,
            format!("`{argument}` is NULL"),
        )
    }

    pub(crate) fn invalid(message: impl Into<String>) -> Self {
        Self::new(CorridorStatus::InvalidArgument, message)
    }
}

thread_local! {
    static LAST_ERROR: RefCell<CString> = RefCell::new(CString::default());
}

fn set_last_error(message: &str) {
    // An interior NUL would end the C string early: show it instead.
    let text = CString::new(message.replace('\0', "\\0")).unwrap_or_default();
    LAST_ERROR.with(|e| *e.borrow_mut() = text);
}

/// Runs `body` with panics caught, records the error message of a failure, and returns the
/// status to hand to C.
pub(crate) fn guard(body: impl FnOnce() -> Result<(), Failure>) -> CorridorStatus {
    let outcome = catch_unwind(AssertUnwindSafe(body)).unwrap_or_else(|payload| {
        Err(Failure::new(
            CorridorStatus::Panic,
            format!(
                "internal error (please report): {}",
                corridor_api::panic_message(&*payload)
            ),
        ))
    });
    match outcome {
        Ok(()) => {
            set_last_error("");
            CorridorStatus::Ok
        }
        Err(f) => {
            set_last_error(&f.message);
            f.status
        }
    }
}

/// Like [`guard`] for functions that return a value: `fallback` on failure (also when a
/// panic was caught), the error recorded for [`corridor_last_error`].
pub(crate) fn guard_value<T>(fallback: T, body: impl FnOnce() -> Result<T, Failure>) -> T {
    let mut out = None;
    guard(|| {
        out = Some(body()?);
        Ok(())
    });
    out.unwrap_or(fallback)
}

/// What went wrong in this thread's last call that did not return `CORRIDOR_STATUS_OK`
/// (an empty string after a successful call). The string belongs to the library and stays
/// valid until this thread's next call into it.
#[no_mangle]
pub extern "C" fn corridor_last_error() -> *const c_char {
    LAST_ERROR.with(|e| e.borrow().as_ptr())
}
