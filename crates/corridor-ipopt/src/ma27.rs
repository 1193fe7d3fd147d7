//! corridor-ldl's sparse LDLᵀ behind MA27's Fortran interface, handed to Ipopt through its HSL
//! loader (`LSL_setMA27`), so that `linear_solver ma27` factorises with it
//! ([`crate::LinearSolver::Ldl`]).
//!
//! # Contract with Ipopt 3.11's `Ma27TSolverInterface`
//!
//! * `MA27AD` (once per `IpoptSolve`, pattern only): checks the 1-based pattern and marks the
//!   caller-owned `IKEEP` (`3 n` integers) as not yet ordered: the 2×2 pairing needs values,
//!   so ordering here would be redone by the first factorisation (measured: AMD twice per
//!   solve was ~9 % of the instructions). It reports an estimate of the real (`INFO(5)`) and
//!   integer (`INFO(6)`) storage `MA27BD` needs; Ipopt allocates `ma27_la_init_factor` (5) times
//!   that. The `IW` of this call is freed by Ipopt afterwards, so nothing is kept there.
//! * `MA27BD` (each factorisation): the values are `A[0..NZ]` (Ipopt copies them there, and
//!   copies them over when it grows `A`). The first call pairs by value and orders (AMD) and
//!   keeps order and pairing in `IKEEP`; later calls reuse them, unless the stored pairing no
//!   longer suits the values, when it pairs and orders again and rewrites `IKEEP`. It then factorises and stores the factors and
//!   a copy of the permuted matrix (for iterative refinement) in `IW` and `A[NZ..]`; `A[0..NZ]`
//!   is left as Ipopt wrote it. Too little storage → `INFO(1) = -3` (`IW`) or `-4` (`A`) with the
//!   needed length in `INFO(2)`, and Ipopt grows the array and calls again. Singular (a failed
//!   static pivot) → `INFO(1) = -5`, `INFO(2)` = pivots accepted. Ipopt regularises on 3 or −5,
//!   but with `ma27_ignore_singularity yes` it would take 3 as success and solve with factors
//!   that do not exist; −5 it never ignores. `INFO(15)` = number of negative eigenvalues (Ipopt's inertia check).
//!   `CNTL(1)` (Ipopt's `ma27_pivtol`, raised by `IncreaseQuality`) sets the number of
//!   refinement steps, not a pivot threshold: see [`refinement_steps`] and the crate docs of
//!   corridor-ldl for why the growth bound stays fixed.
//!   `MAXFRT` is set to `4 n`, so that `MA27CD`'s `W` holds the solve's workspace.
//! * `MA27CD` (each solve): reads the factors from `IW`/`A`, solves in place. It cannot report
//!   a failure (no `INFO`), so a corrupt store yields NaNs, which Ipopt's residual checks see.
//!   Its last argument (`INFO` in MA27, `CNTL` in Ipopt's call) is never touched.
//!
//! Ipopt allocates `INFO`, `IKEEP` (before `MA27AD`), `IW`, `W`, `ICNTL`, `CNTL` and `A`
//! beyond `NZ` without filling them. A Rust reference to uninitialised memory is undefined
//! behaviour even if every read follows a write, so the adapter zeroes each of them through
//! its raw pointer (`zeroed`) before it forms a slice over it; only `IRN`, `ICN`, `A[..NZ]`,
//! `RHS` and what an earlier call wrote are viewed as they are.
//!
//! Stateless and re-entrant: no global storage, every piece of state lives in the arrays Ipopt
//! owns. Every entry point catches panics and reports them as an error in `INFO(1)`.

use corridor_ldl::{FactorView, Ldl, LdlError, Settings};
use ipopt_sys as sys;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::Once;

type Int = sys::ipfint;

/// Opens the integer storage written by `MA27BD` ("C27B").
const IW_MAGIC: u32 = 0x4332_3742;
/// Adapter header in `IW`: magic, `NZ` (where the reals start in `A`).
const IW_HEADER: usize = 2;
/// Marks an `IKEEP` written by `MA27AD` ("C27A").
const IKEEP_MAGIC: u32 = 0x4332_3741;

/// `INFO(1)` for an error MA27 has no code for (NaN in the matrix, corrupt storage, a panic):
/// any value other than 0, 3, −3, −4, −5 is a fatal error to Ipopt.
const FAIL: Int = -100;

/// Registers the adapter with Ipopt's HSL loader (once per process).
pub(crate) fn register() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        // SAFETY: `LSL_setMA27` stores the four function pointers in the loader's globals; the
        // functions have exactly the signatures of the header's `ma27*_t` types (bindgen made
        // both from `HSLLoader.h`) and live for the whole program. Called once, under `Once`.
        unsafe {
            sys::LSL_setMA27(Some(ma27ad), Some(ma27bd), Some(ma27cd), Some(ma27id));
        }
    });
}

/// Whether Ipopt now reports MA27 as available (true after [`register`]).
pub(crate) fn available() -> bool {
    // SAFETY: reads a flag of the loader; no arguments.
    unsafe { sys::LSL_isMA27available() != 0 }
}

/// Reads a positive dimension.
///
/// # Safety
/// `p` must be null or point to a readable `Int`.
unsafe fn read_len(p: *const Int) -> Option<usize> {
    if p.is_null() {
        return None;
    }
    // SAFETY: non-null and readable by the caller's contract.
    let v = unsafe { *p };
    usize::try_from(v).ok()
}

/// Numbers for which every bit pattern, all zeros included, is a valid value.
trait Plain: Copy {}
impl Plain for i32 {}
impl Plain for i64 {}
impl Plain for u32 {}
impl Plain for f64 {}

/// Zeroes `len` elements at `p` through the raw pointer, then returns them as a slice: the
/// memory may be uninitialised before (Ipopt allocates `INFO`, `IKEEP`, `IW`, `W` and the
/// tail of `A` with `new[]` and does not fill them), and a reference to uninitialised memory
/// is undefined behaviour even before it is read.
///
/// # Safety
/// `p` must be non-null, aligned for `T`, valid for writes of `len` elements (initialised or
/// not) within one allocation, and not accessed through any other pointer or reference while
/// the returned slice lives (`'a`).
unsafe fn zeroed<'a, T: Plain>(p: *mut T, len: usize) -> &'a mut [T] {
    // SAFETY: valid for `len` writes and aligned by the caller's contract; `write_bytes`
    // writes through the raw pointer, so no reference to uninitialised memory is formed.
    unsafe { std::ptr::write_bytes(p, 0, len) };
    // SAFETY: the same memory, now initialised (all-zero is a valid `T: Plain`), aligned,
    // and exclusively ours for `'a` by the caller's contract.
    unsafe { std::slice::from_raw_parts_mut(p, len) }
}

/// MA27's `INFO` array (20 entries), zeroed, or `None` for a null pointer.
///
/// # Safety
/// `p` must be null or point to 20 writable, aligned `Int`s (initialised or not) not
/// otherwise accessed during `'a` (MA27's interface; Ipopt passes `ipfint INFO[20]`).
unsafe fn zeroed_info<'a>(p: *mut Int) -> Option<&'a mut [Int]> {
    if p.is_null() {
        return None;
    }
    // SAFETY: non-null; 20 writable, aligned entries, exclusively ours, by the caller's
    // contract; `zeroed` initialises them before forming the slice.
    Some(unsafe { zeroed(p, 20) })
}

/// The 1-based pattern as 0-based `u32` (out-of-range entries become an error).
fn pattern(n: usize, irn: &[Int], icn: &[Int]) -> Result<(Vec<u32>, Vec<u32>), LdlError> {
    let conv = |v: Int, entry: usize, other: Int| -> Result<u32, LdlError> {
        if v >= 1 && (v as usize) <= n {
            Ok((v - 1) as u32)
        } else {
            Err(LdlError::IndexOutOfRange {
                entry,
                row: (v as i64 - 1).max(0) as usize,
                col: (other as i64 - 1).max(0) as usize,
                n,
            })
        }
    };
    let mut rows = Vec::with_capacity(irn.len());
    let mut cols = Vec::with_capacity(icn.len());
    for (t, (&r, &c)) in irn.iter().zip(icn).enumerate() {
        rows.push(conv(r, t, c)?);
        cols.push(conv(c, t, r)?);
    }
    Ok((rows, cols))
}

/// `INFO(1)` for an error of corridor-ldl.
fn code(e: &LdlError) -> Int {
    match e {
        // MA27's "index out of range" (a warning there; Ipopt stops on it, with a message).
        LdlError::IndexOutOfRange { .. } => 1,
        _ => FAIL,
    }
}

/// Storage sizes for `MA27BD`: `(LA, LIW)` for an analysis with `nz` triplets.
fn storage(nz: usize, ldl: &Ldl) -> (usize, usize) {
    let (ints, reals) = ldl.flat_len();
    (nz + reals, IW_HEADER + ints)
}

/// `MA27AD`: analysis of the pattern (see the module docs).
///
/// # Safety
/// Ipopt's contract: `IRN`/`ICN` hold `NZ` entries, `IKEEP` `3 N`, `INFO` 20; `N`, `NZ`,
/// `NSTEPS`, `INFO` are valid pointers. Null pointers are refused.
#[allow(clippy::too_many_arguments)]
unsafe extern "C" fn ma27ad(
    n: *mut Int,
    nz: *mut Int,
    irn: *const Int,
    icn: *const Int,
    _iw: *mut Int,
    _liw: *mut Int,
    ikeep: *mut Int,
    _iw1: *mut Int,
    nsteps: *mut Int,
    _iflag: *mut Int,
    _icntl: *mut Int,
    _cntl: *mut f64,
    info: *mut Int,
    ops: *mut f64,
) {
    // SAFETY: Ipopt passes its `INFO` array (or null).
    let Some(info) = (unsafe { zeroed_info(info) }) else {
        return;
    };
    let body = AssertUnwindSafe(|| -> Result<(usize, usize), Int> {
        // SAFETY: `N`, `NZ` are null or readable.
        let (Some(nn), Some(nzz)) = (unsafe { read_len(n) }, unsafe { read_len(nz) }) else {
            return Err(-1);
        };
        if irn.is_null() || icn.is_null() || ikeep.is_null() || nsteps.is_null() {
            return Err(FAIL);
        }
        // SAFETY: validity: Ipopt passes `NZ` row and column indices (`ipfint` arrays, so
        // aligned) and an `IKEEP` of `3 N`, separate allocations (no aliasing; only `IKEEP` is
        // written). Initialisation: `IRN`/`ICN` hold the pattern Ipopt wrote; `IKEEP` is
        // uninitialised on the first call, so it is zeroed through its raw pointer before a
        // slice is formed (`zeroed`).
        let (irn, icn, ikeep) = unsafe {
            (
                std::slice::from_raw_parts(irn, nzz),
                std::slice::from_raw_parts(icn, nzz),
                zeroed(ikeep, 3 * nn),
            )
        };
        // Checks the indices only (the pattern is read again by every MA27BD).
        pattern(nn, irn, icn).map_err(|e| code(&e))?;
        // No ordering yet (IKEEP is all zeros): the pairing needs the values, so the first
        // MA27BD orders.
        if nn > 0 {
            ikeep[2 * nn] = IKEEP_MAGIC as Int;
        }
        // SAFETY: checked non-null above; Ipopt's `nsteps_`.
        unsafe { *nsteps = nn.max(1) as Int };
        if !ops.is_null() {
            // SAFETY: Ipopt's `double OPS`.
            unsafe { *ops = 0.0 };
        }
        // The merged upper triangle has at most `NZ` entries.
        Ok(storage_estimate(nn, nzz, nzz))
    });
    match catch_unwind(body) {
        Ok(Ok((la, liw))) => match (Int::try_from(la), Int::try_from(liw)) {
            (Ok(la), Ok(liw)) => {
                info[4] = la;
                info[5] = liw;
            }
            _ => info[0] = FAIL,
        },
        Ok(Err(c)) => info[0] = c,
        Err(_) => info[0] = FAIL,
    }
}

/// `IKEEP` = `perm (n) | partner (n) | magic, ordered (1) or not (0), 0…` (0-based).
fn write_ikeep(ikeep: &mut [Int], n: usize, perm: &[u32], partner: &[u32]) {
    for (d, &p) in ikeep[..n].iter_mut().zip(perm) {
        *d = p as Int;
    }
    for (d, &p) in ikeep[n..2 * n].iter_mut().zip(partner) {
        *d = p as Int;
    }
    ikeep[2 * n..].fill(0);
    if n > 0 {
        ikeep[2 * n] = IKEEP_MAGIC as Int;
    }
    if n > 1 {
        ikeep[2 * n + 1] = 1;
    }
}

/// Whether `IKEEP` holds an order (`MA27AD` leaves none; the first `MA27BD` writes one).
/// `n == 1` has room for the magic only and is ordered afresh every time (trivially).
fn ordered(ikeep: &[Int], n: usize) -> bool {
    n > 1 && ikeep[2 * n + 1] == 1
}

/// `(LA, LIW)` `MA27AD` reports before any ordering: the exact sizes with `nnz(L)` guessed as
/// `4 (nnz(A) + n)` (at most a full triangle). Ipopt allocates `ma27_la_init_factor` (5)
/// times this; when the real factor needs more, `MA27BD` answers −3/−4 and Ipopt grows.
fn storage_estimate(n: usize, nz: usize, nnz_a: usize) -> (usize, usize) {
    let full = n * n.saturating_sub(1) / 2;
    let nnz_l = (4 * (nnz_a + n)).min(full);
    let (ints, reals) = corridor_ldl::flat_len(n, nnz_a, nnz_l);
    (nz + reals, IW_HEADER + ints)
}

/// Iterative-refinement steps (at most) for MA27's pivot tolerance `CNTL(1)`: 2 at Ipopt's
/// default `ma27_pivtol` (1e-8) or below, two more per decade above it, at most 10 (Ipopt's
/// `ma27_pivtolmax` 1e-4 gives 10). This is how Ipopt's `IncreaseQuality` (raising the pivot
/// tolerance when a solution is not accurate enough) takes effect: static pivots cannot be
/// chosen more stably, but the solution can be refined further.
fn refinement_steps(u: f64) -> usize {
    if !(u.is_finite() && u > 1e-8) {
        return 2;
    }
    let decades = (u / 1e-8).log10().ceil();
    (2.0 + 2.0 * decades).min(10.0) as usize
}

/// `MA27BD`: numeric factorisation (see the module docs).
///
/// # Safety
/// Ipopt's contract: `IRN`/`ICN` hold `NZ` entries, `A` `LA` (values in the first `NZ`), `IW`
/// `LIW`, `IKEEP` `3 N` (as `MA27AD` left it), `CNTL` 5, `INFO` 20. Null pointers are refused.
#[allow(clippy::too_many_arguments)]
unsafe extern "C" fn ma27bd(
    n: *mut Int,
    nz: *mut Int,
    irn: *const Int,
    icn: *const Int,
    a: *mut f64,
    la: *mut Int,
    iw: *mut Int,
    liw: *mut Int,
    ikeep: *mut Int,
    _nsteps: *mut Int,
    maxfrt: *mut Int,
    _iw1: *mut Int,
    _icntl: *mut Int,
    cntl: *mut f64,
    info: *mut Int,
) {
    // SAFETY: Ipopt passes its `INFO` array (or null).
    let Some(info) = (unsafe { zeroed_info(info) }) else {
        return;
    };
    let body = AssertUnwindSafe(|| -> Result<(), (Int, Int)> {
        let fail = (FAIL, 0);
        // SAFETY: null or readable (Ipopt's `N`, `NZ`, `LA`, `LIW`).
        let dims = unsafe { (read_len(n), read_len(nz), read_len(la), read_len(liw)) };
        let (Some(nn), Some(nzz), Some(la), Some(liw)) = dims else {
            return Err(fail);
        };
        if irn.is_null() || icn.is_null() || a.is_null() || iw.is_null() || ikeep.is_null() {
            return Err(fail);
        }
        if maxfrt.is_null() || la < nzz {
            return Err(fail);
        }
        // SAFETY: validity and alignment: lengths as Ipopt allocated them (`NZ` indices, `A`
        // of `LA` `f64`s, `IW` of `LIW` and `IKEEP` of `3 N` `ipfint`s); `IW` is reinterpreted
        // as `u32` (same size and alignment as the 32-bit `ipfint`, every bit pattern valid).
        // Aliasing: separate allocations, so the slices do not overlap, and nothing else
        // touches them during the call. Initialisation: `IRN`, `ICN` and `A[..NZ]` hold what
        // Ipopt wrote; `IKEEP` was written whole by `MA27AD` (or an earlier `MA27BD`); `A[NZ..]`
        // and `IW` may be uninitialised (new, or grown by Ipopt) and are zeroed through their
        // raw pointers before slices are formed — which also means no stale factors are ever
        // solved with, whatever happens next.
        let (irn, icn, values, reals, iw, ikeep) = unsafe {
            (
                std::slice::from_raw_parts(irn, nzz),
                std::slice::from_raw_parts(icn, nzz),
                std::slice::from_raw_parts(a.cast_const(), nzz),
                zeroed(a.add(nzz), la - nzz),
                zeroed(iw.cast::<u32>(), liw),
                std::slice::from_raw_parts_mut(ikeep, 3 * nn),
            )
        };
        let mut settings = Settings::default();
        if !cntl.is_null() {
            // SAFETY: `CNTL` has 5 entries; CNTL(1) is the pivot tolerance Ipopt sets.
            let u = unsafe { *cntl };
            settings = settings.with_max_refinement_steps(refinement_steps(u));
        }
        let (rows, cols) = pattern(nn, irn, icn).map_err(|e| (code(&e), 0))?;
        if nn > 0 && ikeep[2 * nn] != IKEEP_MAGIC as Int {
            return Err(fail);
        }
        let (mut ldl, fresh) = if ordered(ikeep, nn) {
            let perm: Vec<u32> = ikeep[..nn].iter().map(|&v| v as u32).collect();
            let partner: Vec<u32> = ikeep[nn..2 * nn].iter().map(|&v| v as u32).collect();
            let ldl = Ldl::with_order(nn, &rows, &cols, &perm, &partner, settings);
            (ldl.map_err(|e| (code(&e), 0))?, false)
        } else {
            // The first factorisation of this structure: pair by value, order.
            let ldl = Ldl::new(nn, &rows, &cols, values, settings);
            (ldl.map_err(|e| (code(&e), 0))?, true)
        };
        // Re-pairs and re-orders when the values ask for it (a zero diagonal appeared...).
        let inertia = ldl.factor(values);
        if fresh || ldl.analyses() > 1 {
            write_ikeep(ikeep, nn, ldl.perm(), ldl.partner());
        }
        let inertia = match inertia {
            Ok(i) => i,
            Err(LdlError::Singular { rank, .. }) => {
                return Err((-5, Int::try_from(rank).unwrap_or(Int::MAX)));
            }
            Err(e) => return Err((code(&e), 0)),
        };
        let (need_la, need_liw) = storage(nzz, &ldl);
        let too_big = |v: usize| Int::try_from(v).unwrap_or(Int::MAX);
        if need_liw > iw.len() {
            return Err((-3, too_big(need_liw)));
        }
        if need_la > nzz + reals.len() {
            return Err((-4, too_big(need_la)));
        }
        iw[0] = IW_MAGIC;
        iw[1] = nzz as u32;
        ldl.export(&mut iw[IW_HEADER..], reals)
            .map_err(|e| (code(&e), 0))?;
        // SAFETY: checked non-null; Ipopt's `maxfrt_`, the length of `MA27CD`'s `W`.
        unsafe { *maxfrt = too_big(ldl.view().work_len().max(1)) };
        info[14] = too_big(inertia.negative);
        Ok(())
    });
    match catch_unwind(body) {
        Ok(Ok(())) => {}
        Ok(Err((c, e))) => {
            info[0] = c;
            info[1] = e;
        }
        Err(_) => info[0] = FAIL,
    }
}

/// `MA27CD`: solve with the factors `MA27BD` stored (see the module docs).
///
/// # Safety
/// Ipopt's contract: `A` of `LA`, `IW` of `LIW` as `MA27BD` left them, `W` of `MAXFRT`, `RHS`
/// of `N`. The last argument is never read or written.
#[allow(clippy::too_many_arguments)]
unsafe extern "C" fn ma27cd(
    n: *mut Int,
    a: *mut f64,
    la: *mut Int,
    iw: *mut Int,
    liw: *mut Int,
    w: *mut f64,
    maxfrt: *mut Int,
    rhs: *mut f64,
    _iw1: *mut Int,
    _nsteps: *mut Int,
    _icntl: *mut Int,
    _last: *mut f64,
) {
    // SAFETY: null or readable.
    let Some(nn) = (unsafe { read_len(n) }) else {
        return;
    };
    if rhs.is_null() {
        return;
    }
    // SAFETY: `RHS` has `N` aligned `f64`s, initialised by Ipopt (the right-hand side), a
    // separate allocation nothing else touches during the call.
    let rhs = unsafe { std::slice::from_raw_parts_mut(rhs, nn) };
    let body = AssertUnwindSafe(|| -> Result<(), ()> {
        // SAFETY: null or readable.
        let dims = unsafe { (read_len(la), read_len(liw), read_len(maxfrt)) };
        let (Some(la), Some(liw), Some(maxfrt)) = dims else {
            return Err(());
        };
        if a.is_null() || iw.is_null() || w.is_null() || liw < IW_HEADER {
            return Err(());
        }
        // SAFETY: validity and alignment: lengths as Ipopt allocated them; `IW` read as `u32`
        // (same size and alignment as `ipfint`). Aliasing: `A`, `IW`, `W` and `RHS` are
        // separate allocations. Initialisation: `A` and `IW` were written whole by `MA27BD`
        // (zeroed, then the factors); `W` is Ipopt's uninitialised workspace, zeroed through
        // its raw pointer before a slice is formed.
        let (a, iw, w) = unsafe {
            (
                std::slice::from_raw_parts(a.cast_const(), la),
                std::slice::from_raw_parts(iw.cast_const().cast::<u32>(), liw),
                zeroed(w, maxfrt),
            )
        };
        if iw[0] != IW_MAGIC || iw[1] as usize > la {
            return Err(());
        }
        let view = FactorView::from_flat(&iw[IW_HEADER..], &a[iw[1] as usize..]).map_err(|_| ())?;
        if view.n() != nn || w.len() < view.work_len() {
            return Err(());
        }
        view.solve(rhs, w).map_err(|_| ())
    });
    if !matches!(catch_unwind(body), Ok(Ok(()))) {
        rhs.fill(f64::NAN);
    }
}

/// `MA27ID`: MA27's default controls (`ICNTL` 30 integers, `CNTL` 5 reals).
///
/// # Safety
/// `ICNTL` and `CNTL` are null or hold 30 and 5 entries (Ipopt's `icntl_[30]`, `cntl_[5]`).
unsafe extern "C" fn ma27id(icntl: *mut Int, cntl: *mut f64) {
    if !icntl.is_null() {
        // SAFETY: 30 aligned entries by MA27's interface (Ipopt's `icntl_[30]`, uninitialised
        // before this call: zeroed through the raw pointer first), not otherwise accessed.
        let icntl = unsafe { zeroed(icntl, 30) };
        // Message units (unused: the adapter never prints).
        icntl[0] = 6;
        icntl[1] = 6;
    }
    if !cntl.is_null() {
        // SAFETY: 5 aligned entries by MA27's interface (Ipopt's `cntl_[5]`, uninitialised
        // before this call: zeroed through the raw pointer first), not otherwise accessed.
        let cntl = unsafe { zeroed(cntl, 5) };
        // CNTL(1): pivot threshold (Ipopt overwrites it with `ma27_pivtol`).
        cntl.copy_from_slice(&[0.1, 1.0, 0.0, 0.0, 0.0]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pivot_tolerance_sets_the_refinement_steps() {
        assert_eq!(refinement_steps(1e-8), 2);
        assert_eq!(refinement_steps(0.0), 2);
        assert_eq!(refinement_steps(f64::NAN), 2);
        assert_eq!(refinement_steps(1e-6), 6);
        assert_eq!(refinement_steps(1e-4), 10);
        assert_eq!(refinement_steps(0.5), 10);
    }

    /// The caller's side of the four entry points for one 3×3 matrix with 5 triplets: the
    /// arrays Ipopt keeps between the calls, and one method per call.
    struct Caller {
        n: Int,
        nz: Int,
        icn: [Int; 5],
        ikeep: [Int; 9],
        nsteps: Int,
        maxfrt: Int,
        icntl: [Int; 30],
        cntl: [f64; 5],
        a: Vec<f64>,
        la: Int,
        iw: Vec<Int>,
    }

    impl Caller {
        fn new(icn: [Int; 5]) -> Self {
            let mut c = Caller {
                n: 3,
                nz: 5,
                icn,
                ikeep: [0; 9],
                nsteps: 0,
                maxfrt: 0,
                icntl: [0; 30],
                cntl: [0.0; 5],
                a: Vec::new(),
                la: 0,
                iw: Vec::new(),
            };
            // SAFETY: both arrays are live and longer than MA27ID writes (30 and 5).
            unsafe { ma27id(c.icntl.as_mut_ptr(), c.cntl.as_mut_ptr()) };
            c.cntl[0] = 1e-8;
            c
        }

        /// MA27AD on the row indices `irn`; returns INFO.
        fn analyse(&mut self, irn: &[Int; 5]) -> [Int; 20] {
            let (mut info, mut iflag, mut liw, mut ops) = ([0 as Int; 20], 0 as Int, 0 as Int, 0.0);
            // SAFETY: every pointer is to a live array of the documented length (IKEEP 3N,
            // INFO 20, ICNTL 30, CNTL 5); IW and IW1 may be null (the adapter does not use them).
            unsafe {
                ma27ad(
                    &mut self.n,
                    &mut self.nz,
                    irn.as_ptr(),
                    self.icn.as_ptr(),
                    std::ptr::null_mut(),
                    &mut liw,
                    self.ikeep.as_mut_ptr(),
                    std::ptr::null_mut(),
                    &mut self.nsteps,
                    &mut iflag,
                    self.icntl.as_mut_ptr(),
                    self.cntl.as_mut_ptr(),
                    info.as_mut_ptr(),
                    &mut ops,
                );
            }
            info
        }

        /// MA27BD on the values in `self.a`, telling it that IW has length `liw` (at most
        /// `self.iw.len()`); returns INFO.
        fn factor(&mut self, irn: &[Int; 5], mut liw: Int) -> [Int; 20] {
            assert!(liw as usize <= self.iw.len());
            let mut info = [0 as Int; 20];
            // SAFETY: as in `analyse`; A has `la` entries and IW at least `liw`.
            unsafe {
                ma27bd(
                    &mut self.n,
                    &mut self.nz,
                    irn.as_ptr(),
                    self.icn.as_ptr(),
                    self.a.as_mut_ptr(),
                    &mut self.la,
                    self.iw.as_mut_ptr(),
                    &mut liw,
                    self.ikeep.as_mut_ptr(),
                    &mut self.nsteps,
                    &mut self.maxfrt,
                    std::ptr::null_mut(),
                    self.icntl.as_mut_ptr(),
                    self.cntl.as_mut_ptr(),
                    info.as_mut_ptr(),
                );
            }
            info
        }

        /// MA27CD: solves in place with the last factorisation.
        fn solve(&mut self, rhs: &mut [f64; 3]) {
            self.solve_with_work(rhs, vec![0.0; self.maxfrt as usize]);
        }

        /// MA27CD with the workspace `w` (at least MAXFRT entries) as given.
        fn solve_with_work(&mut self, rhs: &mut [f64; 3], mut w: Vec<f64>) {
            assert!(w.len() >= self.maxfrt as usize);
            let mut liw = self.iw.len() as Int;
            // SAFETY: as in `factor`; W has MAXFRT entries, RHS N.
            unsafe {
                ma27cd(
                    &mut self.n,
                    self.a.as_mut_ptr(),
                    &mut self.la,
                    self.iw.as_mut_ptr(),
                    &mut liw,
                    w.as_mut_ptr(),
                    &mut self.maxfrt,
                    rhs.as_mut_ptr(),
                    std::ptr::null_mut(),
                    &mut self.nsteps,
                    self.icntl.as_mut_ptr(),
                    self.cntl.as_mut_ptr(),
                );
            }
        }
    }

    /// The adapter through its C entry points on `[[4, 1, 2], [1, 0, 0], [2, 0, -1]]`
    /// (1-based triplets, MA27 style), as Ipopt calls it: AD, BD, CD.
    #[test]
    fn entry_points_solve_a_small_kkt_matrix() {
        let irn: [Int; 5] = [1, 2, 3, 2, 3];
        let vals = [4.0, 1.0, 2.0, 0.0, -1.0];
        let mut c = Caller::new([1, 1, 1, 2, 3]);
        let info = c.analyse(&irn);
        assert_eq!(info[0], 0);
        let (la, liw) = (info[4], info[5]);
        assert!(la >= c.nz && liw > 0);
        c.la = la;
        c.a = vec![0.0; la as usize];
        c.a[..5].copy_from_slice(&vals);
        c.iw = vec![0 as Int; liw as usize];
        let info = c.factor(&irn, liw);
        assert_eq!(info[0], 0, "info {info:?}");
        // Eigenvalues of the matrix: two negative, one positive.
        assert_eq!(info[14], 2);
        assert_eq!(&c.a[..5], &vals, "Ipopt's values stay where they were");
        // A x = b for x = (1, 2, 3).
        let mut rhs = [4.0 + 2.0 + 6.0, 1.0, 2.0 - 3.0];
        c.solve(&mut rhs);
        for (x, want) in rhs.iter().zip([1.0, 2.0, 3.0]) {
            assert!((x - want).abs() < 1e-13, "{rhs:?}");
        }
        // Too small an IW: -3 and the length needed.
        let info = c.factor(&irn, 3);
        assert_eq!(info[0], -3);
        assert!(info[1] > 3 && info[1] <= liw);
        // A singular matrix (the constraint row zeroed): INFO(1) = -5.
        c.a[1] = 0.0;
        c.a[2] = 0.0;
        let info = c.factor(&irn, liw);
        assert_eq!(info[0], -5);
        // A NaN value: a fatal error, not a factorisation.
        c.a[0] = f64::NAN;
        let info = c.factor(&irn, liw);
        assert_eq!(info[0], FAIL);
        // An index out of range in the analysis: INFO(1) = 1.
        let info = c.analyse(&[1, 2, 4, 2, 3]);
        assert_eq!(info[0], 1);
    }

    /// Ipopt hands over INFO, IKEEP, IW, W, ICNTL, CNTL and the tail of A without filling
    /// them: whatever they hold (here garbage standing in for uninitialised memory), the
    /// adapter writes them before it reads them, and the solve is the same.
    #[test]
    fn buffers_ipopt_did_not_fill_are_written_before_they_are_read() {
        let irn: [Int; 5] = [1, 2, 3, 2, 3];
        let vals = [4.0, 1.0, 2.0, 0.0, -1.0];
        let mut c = Caller::new([1, 1, 1, 2, 3]);
        c.icntl = [-7; 30];
        c.cntl = [f64::NAN; 5];
        // SAFETY: both arrays are live and as long as MA27ID writes (30 and 5).
        unsafe { ma27id(c.icntl.as_mut_ptr(), c.cntl.as_mut_ptr()) };
        assert_eq!(c.cntl, [0.1, 1.0, 0.0, 0.0, 0.0]);
        assert!(c.icntl[2..].iter().all(|&v| v == 0));
        c.cntl[0] = 1e-8;
        c.ikeep = [Int::MIN; 9];
        let info = c.analyse(&irn);
        assert_eq!(info[0], 0);
        let (la, liw) = (info[4], info[5]);
        c.la = la;
        c.a = vec![f64::NAN; la as usize];
        c.a[..5].copy_from_slice(&vals);
        c.iw = vec![Int::MAX; liw as usize];
        let info = c.factor(&irn, liw);
        assert_eq!(info[0], 0, "info {info:?}");
        assert_eq!(info[14], 2);
        let mut rhs = [4.0 + 2.0 + 6.0, 1.0, 2.0 - 3.0];
        c.solve_with_work(&mut rhs, vec![f64::NAN; c.maxfrt as usize]);
        for (x, want) in rhs.iter().zip([1.0, 2.0, 3.0]) {
            assert!((x - want).abs() < 1e-13, "{rhs:?}");
        }
    }
}
