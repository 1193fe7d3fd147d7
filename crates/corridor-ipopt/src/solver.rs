//! [`IpoptSolver`]: the safe wrapper around one `IpoptProblem` per solve.

use crate::options::OptionValue;
use crate::settings::{IpoptSettings, ResolvedOption};
use corridor_nlp::{
    check_bounds, ArgumentMismatch, BackendFailure, BoundKind, Callback, EvalError, Evaluation,
    InvalidSetting, Matrix, Multipliers, Nlp, NlpSolver, ProblemError, Solution, SolveStatus,
    SolverError, SolverKind,
};
use ipopt_sys as sys;
use std::cell::Cell;
use std::ffi::{c_void, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::ptr::NonNull;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, MutexGuard, PoisonError};
use std::time::{Duration, Instant};

/// Serialises every `IpoptProblem`'s whole life (create, options, solve, free) in the
/// process: Debian's Ipopt 3.11.9 with sequential MUMPS keeps global state, and a lock around
/// `IpoptSolve` alone still crashed (`FreeIpoptProblem` destroys the MUMPS instance).
static IPOPT_LOCK: Mutex<()> = Mutex::new(());

thread_local! {
    /// Set while this thread is inside a solve: a nested solve from a callback would
    /// deadlock on [`IPOPT_LOCK`], so it is refused instead.
    static IN_SOLVE: Cell<bool> = const { Cell::new(false) };
}

/// Takes the process-wide Ipopt lock. Poison-tolerant: a panic while it was held was caught
/// in a callback or happened in our own code after Ipopt returned, and left Ipopt consistent.
fn lock_ipopt() -> MutexGuard<'static, ()> {
    IPOPT_LOCK.lock().unwrap_or_else(PoisonError::into_inner)
}

/// Marks this thread as inside a solve until dropped.
struct NestGuard;
impl NestGuard {
    fn enter() -> Result<Self, SolverError> {
        if IN_SOLVE.with(Cell::get) {
            // Ipopt is not reentrant: a nested solve would deadlock on IPOPT_LOCK.
            return Err(BackendFailure::Reentered.into());
        }
        IN_SOLVE.with(|c| c.set(true));
        Ok(NestGuard)
    }
}
impl Drop for NestGuard {
    fn drop(&mut self) {
        IN_SOLVE.with(|c| c.set(false));
    }
}

/// An option value ready for C.
#[derive(Clone, Debug)]
enum CValue {
    Str(CString),
    Int(i32),
    Num(f64),
}

#[derive(Clone, Debug)]
struct COption {
    name: CString,
    value: CValue,
}

impl COption {
    /// The error of Ipopt refusing this option.
    fn refused(&self) -> SolverError {
        let value = match &self.value {
            CValue::Str(v) => format!("{v:?}"),
            CValue::Int(v) => v.to_string(),
            CValue::Num(v) => v.to_string(),
        };
        let name = self.name.to_string_lossy();
        InvalidSetting::new(name, value, "Ipopt refused the option").into()
    }
}

fn to_c(options: &[ResolvedOption]) -> Result<Vec<COption>, SolverError> {
    options
        .iter()
        .map(|o| {
            let nul = |_| InvalidSetting::new(o.name, &o.value, "contains a NUL byte");
            Ok(COption {
                name: CString::new(o.name).map_err(nul)?,
                value: match &o.value {
                    OptionValue::Str(s) => CValue::Str(CString::new(s.as_str()).map_err(nul)?),
                    OptionValue::Int(v) => CValue::Int(*v),
                    OptionValue::Num(v) => CValue::Num(*v),
                },
            })
        })
        .collect()
}

/// The Ipopt backend: solves a [`corridor_nlp::Nlp`] with Ipopt's interior-point method.
///
/// Built once from validated [`IpoptSettings`]; each [`NlpSolver::solve`] creates a fresh
/// `IpoptProblem` (Ipopt 3.11 copies the bounds at creation and has no way to change them,
/// and recreating costs the same as re-solving, measured), sets the options, solves and
/// frees it, all under a process-wide lock. Solves from several threads are therefore safe
/// and serialised.
///
/// Available with feature `ffi` (default).
#[derive(Debug)]
pub struct IpoptSolver {
    settings: IpoptSettings,
    common: Vec<COption>,
    cold: Vec<COption>,
    warm: Vec<COption>,
    output_file: Option<(CString, i32)>,
    time_limit: Option<Duration>,
    /// The limit set through [`NlpSolver::set_time_limit`] (the earlier of it and
    /// `time_limit` applies).
    extra_time_limit: Option<Duration>,
    interrupt: Option<Arc<AtomicBool>>,
    last_code: Option<i32>,
}

impl IpoptSolver {
    /// A solver with `settings`, validated here so a solve never meets a bad option.
    ///
    /// # Errors
    /// [`SolverError::InvalidSettings`] for a field out of range, an unknown or refused raw
    /// option, or a value Ipopt would reject.
    pub fn new(settings: IpoptSettings) -> Result<Self, SolverError> {
        let r = settings.resolve()?;
        if settings.linear_solver == crate::LinearSolver::Ldl && !cfg!(ipopt_hsl_loader) {
            return Err(InvalidSetting::new(
                "linear_solver",
                "LinearSolver::Ldl",
                "needs Ipopt's HSL loader (LSL_setMA27, HSLLoader.h), which the linked Ipopt \
                 does not have",
            )
            .into());
        }
        Ok(Self {
            common: to_c(&r.common)?,
            cold: to_c(&r.cold)?,
            warm: to_c(&r.warm)?,
            output_file: r.output_file,
            time_limit: r.time_limit,
            extra_time_limit: None,
            settings,
            interrupt: None,
            last_code: None,
        })
    }

    /// The settings this solver was built with.
    pub fn settings(&self) -> &IpoptSettings {
        &self.settings
    }

    /// Lets another thread stop a running solve: once `flag` is `true`, the solve stops at
    /// its next iteration with [`SolveStatus::UserStop`]. The flag is not reset by the solver.
    pub fn with_interrupt(mut self, flag: Arc<AtomicBool>) -> Self {
        self.interrupt = Some(flag);
        self
    }

    /// Ipopt's raw `ApplicationReturnStatus` of the last solve that reached `IpoptSolve`
    /// (`0` = `Solve_Succeeded`, …), for diagnostics.
    pub fn last_return_code(&self) -> Option<i32> {
        self.last_code
    }
}

impl Default for IpoptSolver {
    /// A solver with [`IpoptSettings::default`].
    fn default() -> Self {
        // The default settings are a constant that a unit test validates.
        Self::new(IpoptSettings::default()).expect("default IpoptSettings are valid")
    }
}

/// Why a callback failed.
#[derive(Debug)]
enum Failure {
    Eval(EvalError),
    Panic(String),
    Arguments(ArgumentMismatch),
}

impl Failure {
    /// The solve's error for this failure of `callback`.
    fn into_error(self, callback: Callback) -> SolverError {
        match self {
            Failure::Eval(e) => SolverError::Evaluation(e),
            Failure::Panic(message) => SolverError::CallbackPanic { callback, message },
            Failure::Arguments(mismatch) => {
                BackendFailure::CallbackArguments { callback, mismatch }.into()
            }
        }
    }
}

/// What the callbacks see, at a stable address (a local of [`IpoptSolver::solve`]) passed to
/// Ipopt as `user_data`.
struct State<'a> {
    nlp: &'a mut dyn Nlp,
    n: usize,
    m: usize,
    /// Jacobian structure as Ipopt wants it; one structural zero is appended when `m > 0`
    /// and the problem's Jacobian is empty (Ipopt 3.11 refuses `nele_jac = 0` then).
    jac_rows: Vec<sys::Index>,
    jac_cols: Vec<sys::Index>,
    /// Entries the problem writes (the rest is the structural zero above).
    jac_nnz: usize,
    hess_rows: Vec<sys::Index>,
    hess_cols: Vec<sys::Index>,
    /// The first failure and the callback it happened in; once set, every callback returns
    /// FALSE.
    failure: Option<(Callback, Failure)>,
    /// Last iteration number the intermediate callback saw.
    iterations: usize,
    deadline: Option<Instant>,
    timed_out: bool,
    interrupt: Option<&'a AtomicBool>,
    interrupted: bool,
}

fn c_bool(b: bool) -> sys::Bool {
    sys::Bool::from(b)
}

fn panic_message(payload: Box<dyn std::any::Any + Send>) -> String {
    let msg = corridor_api::panic_message(&*payload);
    // Dropping a payload can itself panic; never let that unwind into C.
    let _ = catch_unwind(AssertUnwindSafe(move || drop(payload)));
    msg
}

fn dims_match(state: &State<'_>, n: sys::Index, m: Option<sys::Index>) -> Result<(), Failure> {
    let n_ok = usize::try_from(n).is_ok_and(|n| n == state.n);
    let m_ok = m.is_none_or(|m| usize::try_from(m).is_ok_and(|m| m == state.m));
    if n_ok && m_ok {
        Ok(())
    } else {
        Err(Failure::Arguments(ArgumentMismatch::Dimensions {
            n: i64::from(n),
            m: m.map(i64::from),
            expected_n: state.n,
            expected_m: state.m,
        }))
    }
}

fn null(argument: &'static str) -> Failure {
    Failure::Arguments(ArgumentMismatch::NullPointer { argument })
}

/// The failure of Ipopt asking for `asked` nonzeros of `matrix` whose pattern has `expected`.
fn entries(matrix: Matrix, asked: sys::Index, expected: usize) -> Failure {
    Failure::Arguments(ArgumentMismatch::Entries {
        matrix,
        asked: i64::from(asked),
        expected,
    })
}

/// Runs the body of `callback`: fails fast once anything failed, catches panics, records
/// failures. `Ok(false)` returns FALSE to Ipopt without recording a failure (a requested
/// stop).
///
/// # Safety
/// `user_data` is null or the `State` that [`IpoptSolver::solve`] passed to `IpoptSolve`,
/// which is alive and not otherwise accessed for the duration of the call.
unsafe fn run<F>(user_data: sys::UserDataPtr, callback: Callback, body: F) -> sys::Bool
where
    F: FnOnce(&mut State<'_>) -> Result<bool, Failure>,
{
    if user_data.is_null() {
        return c_bool(false);
    }
    // SAFETY: per this function's contract, user_data is our live, unaliased State.
    let state = unsafe { &mut *user_data.cast::<State<'_>>() };
    if state.failure.is_some() {
        return c_bool(false);
    }
    match catch_unwind(AssertUnwindSafe(|| body(&mut *state))) {
        Ok(Ok(go_on)) => c_bool(go_on),
        Ok(Err(failure)) => {
            state.failure = Some((callback, failure));
            c_bool(false)
        }
        Err(payload) => {
            state.failure = Some((callback, Failure::Panic(panic_message(payload))));
            c_bool(false)
        }
    }
}

/// An input array of `len` numbers from Ipopt.
///
/// # Safety
/// `p` is null or points to `len` initialised numbers that stay unchanged during the borrow.
unsafe fn input<'a>(
    p: *const sys::Number,
    len: usize,
    what: &'static str,
) -> Result<&'a [f64], Failure> {
    if len == 0 {
        return Ok(&[]);
    }
    if p.is_null() {
        return Err(null(what));
    }
    // SAFETY: non-null, `len` initialised numbers per the contract.
    Ok(unsafe { std::slice::from_raw_parts(p, len) })
}

/// An output array of `len` numbers that Ipopt hands us uninitialised: zeroed first, so a
/// `&mut [f64]` over it only ever sees initialised memory.
///
/// # Safety
/// `p` is null or points to `len` writable numbers that nothing else accesses during the
/// borrow.
unsafe fn output<'a>(
    p: *mut sys::Number,
    len: usize,
    what: &'static str,
) -> Result<&'a mut [f64], Failure> {
    if len == 0 {
        return Ok(&mut []);
    }
    if p.is_null() {
        return Err(null(what));
    }
    // SAFETY: p is valid for `len` writes; all-zero bits are the f64 0.0.
    unsafe {
        std::ptr::write_bytes(p, 0, len);
        Ok(std::slice::from_raw_parts_mut(p, len))
    }
}

/// Copies a sparsity structure into Ipopt's index arrays.
///
/// # Safety
/// `rows`/`cols` are null or point to `src_rows.len()` writable indices.
unsafe fn write_structure(
    rows: *mut sys::Index,
    cols: *mut sys::Index,
    src_rows: &[sys::Index],
    src_cols: &[sys::Index],
) -> Result<(), Failure> {
    let len = src_rows.len();
    if len == 0 {
        return Ok(());
    }
    if rows.is_null() || cols.is_null() {
        return Err(null("structure index"));
    }
    // SAFETY: both arrays are valid for `len` writes, and disjoint from our vectors.
    unsafe {
        std::ptr::copy_nonoverlapping(src_rows.as_ptr(), rows, len);
        std::ptr::copy_nonoverlapping(src_cols.as_ptr(), cols, len);
    }
    Ok(())
}

unsafe extern "C" fn eval_f(
    n: sys::Index,
    x: *mut sys::Number,
    _new_x: sys::Bool,
    obj_value: *mut sys::Number,
    user_data: sys::UserDataPtr,
) -> sys::Bool {
    // SAFETY: Ipopt passes back the user_data we gave IpoptSolve.
    unsafe {
        run(
            user_data,
            Callback::Evaluation(Evaluation::Objective),
            |s| {
                dims_match(s, n, None)?;
                // SAFETY: Ipopt's x has n initialised numbers.
                let x = input(x, s.n, "x")?;
                if obj_value.is_null() {
                    return Err(null("obj_value"));
                }
                let v = s.nlp.objective(x).map_err(Failure::Eval)?;
                // SAFETY: obj_value is a valid, non-null out-pointer.
                obj_value.write(v);
                Ok(true)
            },
        )
    }
}

unsafe extern "C" fn eval_grad_f(
    n: sys::Index,
    x: *mut sys::Number,
    _new_x: sys::Bool,
    grad_f: *mut sys::Number,
    user_data: sys::UserDataPtr,
) -> sys::Bool {
    // SAFETY: Ipopt passes back our user_data; x has n numbers, grad_f room for n.
    unsafe {
        run(user_data, Callback::Evaluation(Evaluation::Gradient), |s| {
            dims_match(s, n, None)?;
            let x = input(x, s.n, "x")?;
            let grad = output(grad_f, s.n, "grad_f")?;
            s.nlp.objective_gradient(x, grad).map_err(Failure::Eval)?;
            Ok(true)
        })
    }
}

unsafe extern "C" fn eval_g(
    n: sys::Index,
    x: *mut sys::Number,
    _new_x: sys::Bool,
    m: sys::Index,
    g: *mut sys::Number,
    user_data: sys::UserDataPtr,
) -> sys::Bool {
    // SAFETY: Ipopt passes back our user_data; x has n numbers, g room for m.
    unsafe {
        run(
            user_data,
            Callback::Evaluation(Evaluation::Constraints),
            |s| {
                dims_match(s, n, Some(m))?;
                if s.m == 0 {
                    return Ok(true);
                }
                let x = input(x, s.n, "x")?;
                let g = output(g, s.m, "g")?;
                s.nlp.constraints(x, g).map_err(Failure::Eval)?;
                Ok(true)
            },
        )
    }
}

unsafe extern "C" fn eval_jac_g(
    n: sys::Index,
    x: *mut sys::Number,
    _new_x: sys::Bool,
    m: sys::Index,
    nele_jac: sys::Index,
    i_row: *mut sys::Index,
    j_col: *mut sys::Index,
    values: *mut sys::Number,
    user_data: sys::UserDataPtr,
) -> sys::Bool {
    // SAFETY: Ipopt passes back our user_data; structure mode (values null) gives nele_jac
    // writable indices in i_row/j_col; value mode x with n numbers and values with nele_jac.
    unsafe {
        run(user_data, Callback::Evaluation(Evaluation::Jacobian), |s| {
            dims_match(s, n, Some(m))?;
            let nele = s.jac_rows.len();
            if usize::try_from(nele_jac) != Ok(nele) {
                return Err(entries(Matrix::Jacobian, nele_jac, nele));
            }
            if values.is_null() {
                write_structure(i_row, j_col, &s.jac_rows, &s.jac_cols)?;
            } else {
                let x = input(x, s.n, "x")?;
                let out = output(values, nele, "Jacobian values")?;
                let nnz = s.jac_nnz;
                s.nlp
                    .jacobian_values(x, &mut out[..nnz])
                    .map_err(Failure::Eval)?;
            }
            Ok(true)
        })
    }
}

unsafe extern "C" fn eval_h(
    n: sys::Index,
    x: *mut sys::Number,
    _new_x: sys::Bool,
    obj_factor: sys::Number,
    m: sys::Index,
    lambda: *mut sys::Number,
    _new_lambda: sys::Bool,
    nele_hess: sys::Index,
    i_row: *mut sys::Index,
    j_col: *mut sys::Index,
    values: *mut sys::Number,
    user_data: sys::UserDataPtr,
) -> sys::Bool {
    // SAFETY: as for eval_jac_g; in value mode lambda has m numbers.
    unsafe {
        run(user_data, Callback::Evaluation(Evaluation::Hessian), |s| {
            dims_match(s, n, Some(m))?;
            let nele = s.hess_rows.len();
            if usize::try_from(nele_hess) != Ok(nele) {
                return Err(entries(Matrix::Hessian, nele_hess, nele));
            }
            if values.is_null() {
                write_structure(i_row, j_col, &s.hess_rows, &s.hess_cols)?;
            } else {
                let x = input(x, s.n, "x")?;
                let lambda = input(lambda, s.m, "lambda")?;
                let out = output(values, nele, "Hessian values")?;
                s.nlp
                    .hessian_values(x, obj_factor, lambda, out)
                    .map_err(Failure::Eval)?;
            }
            Ok(true)
        })
    }
}

unsafe extern "C" fn intermediate(
    _alg_mod: sys::Index,
    iter_count: sys::Index,
    _obj_value: sys::Number,
    _inf_pr: sys::Number,
    _inf_du: sys::Number,
    _mu: sys::Number,
    _d_norm: sys::Number,
    _regularization_size: sys::Number,
    _alpha_du: sys::Number,
    _alpha_pr: sys::Number,
    _ls_trials: sys::Index,
    user_data: sys::UserDataPtr,
) -> sys::Bool {
    // SAFETY: Ipopt passes back our user_data. `run` already returns FALSE (stop) once any
    // callback failed, so a failure caught during a line search cannot be lost.
    unsafe {
        run(user_data, Callback::Intermediate, |s| {
            s.iterations = usize::try_from(iter_count).unwrap_or(0);
            if s.deadline.is_some_and(|d| Instant::now() >= d) {
                s.timed_out = true;
                return Ok(false);
            }
            if s.interrupt.is_some_and(|f| f.load(Ordering::Relaxed)) {
                s.interrupted = true;
                return Ok(false);
            }
            Ok(true)
        })
    }
}

/// One `IpoptProblem`, freed on drop while the process-wide lock is still held.
struct Problem {
    raw: NonNull<sys::IpoptProblemInfo>,
    // Declared after `raw` and released after `Drop::drop` has freed the problem.
    _lock: MutexGuard<'static, ()>,
}

impl Drop for Problem {
    fn drop(&mut self) {
        // SAFETY: raw came from CreateIpoptProblem, is freed exactly once, here, and the
        // lock is still held (fields drop after this body).
        unsafe { sys::FreeIpoptProblem(self.raw.as_ptr()) }
    }
}

impl Problem {
    fn add(&self, o: &COption) -> bool {
        let p = self.raw.as_ptr();
        // SAFETY: p is a live problem; name and string values are NUL-terminated CStrings
        // that outlive the call (Ipopt copies them). Ipopt does not write through them.
        let ok = unsafe {
            match &o.value {
                CValue::Str(v) => sys::AddIpoptStrOption(p, o.name.as_ptr() as _, v.as_ptr() as _),
                CValue::Int(v) => sys::AddIpoptIntOption(p, o.name.as_ptr() as _, *v),
                CValue::Num(v) => sys::AddIpoptNumOption(p, o.name.as_ptr() as _, *v),
            }
        };
        ok != c_bool(false)
    }
}

/// Converts a count or an index to Ipopt's `Index`.
fn index(value: usize, what: &'static str) -> Result<sys::Index, ProblemError> {
    sys::Index::try_from(value).map_err(|_| ProblemError::IndexRange {
        what,
        value,
        max: sys::Index::MAX.unsigned_abs().into(),
    })
}

/// Checks that the initial point is finite.
fn check_initial_point(x: &[f64]) -> Result<(), ProblemError> {
    match x.iter().position(|v| !v.is_finite()) {
        Some(index) => Err(ProblemError::InitialPoint {
            index,
            value: x[index],
        }),
        None => Ok(()),
    }
}

/// Pointer to a slice's data for C, null when empty (Ipopt treats NULL as "not given").
fn ptr_or_null(v: &mut [f64]) -> *mut f64 {
    if v.is_empty() {
        std::ptr::null_mut()
    } else {
        v.as_mut_ptr()
    }
}

/// Maps Ipopt's return code; `timed_out` says whether our wall-clock limit made the stop.
fn map_status(
    code: sys::ApplicationReturnStatus,
    timed_out: bool,
) -> Result<SolveStatus, SolverError> {
    use sys::ApplicationReturnStatus as A;
    Ok(match code {
        A::Solve_Succeeded => SolveStatus::Solved,
        A::Solved_To_Acceptable_Level => SolveStatus::Acceptable,
        A::Infeasible_Problem_Detected => SolveStatus::Infeasible,
        A::Search_Direction_Becomes_Too_Small => SolveStatus::SearchDirectionTooSmall,
        A::Diverging_Iterates => SolveStatus::Diverging,
        A::User_Requested_Stop if timed_out => SolveStatus::TimeLimit,
        A::User_Requested_Stop => SolveStatus::UserStop,
        A::Maximum_Iterations_Exceeded => SolveStatus::MaxIterations,
        A::Restoration_Failed => SolveStatus::RestorationFailed,
        A::Error_In_Step_Computation => SolveStatus::NumericalError,
        A::Maximum_CpuTime_Exceeded => SolveStatus::TimeLimit,
        A::Invalid_Number_Detected => SolveStatus::InvalidNumber,
        A::Not_Enough_Degrees_Of_Freedom => {
            return Err(ProblemError::TooFewDegreesOfFreedom { status: code.0 }.into())
        }
        A::Invalid_Problem_Definition => {
            return Err(ProblemError::Rejected { status: code.0 }.into())
        }
        A::Invalid_Option => {
            return Err(InvalidSetting::new(
                "options",
                "(as set)",
                format!(
                    "Ipopt rejected an option at initialisation (ApplicationReturnStatus {})",
                    code.0
                ),
            )
            .into())
        }
        A::Unrecoverable_Exception
        | A::NonIpopt_Exception_Thrown
        | A::Insufficient_Memory
        | A::Internal_Error => return Err(BackendFailure::Internal { status: code.0 }.into()),
        // 3.14's Maximum_WallTime_Exceeded, when linked against a 3.14 build.
        other if other.0 == -5 => SolveStatus::TimeLimit,
        other => SolveStatus::Other(other.0),
    })
}

/// Bound multipliers of fixed variables (`x_L = x_U`). Ipopt 3.11 removes such variables
/// (`fixed_variable_treatment = make_parameter`) and returns zero for their multipliers;
/// here they get the values that satisfy stationarity for them:
/// `r_i = (grad f + J^T lambda)_i`, `z_L,i = max(r_i, 0)`, `z_U,i = max(-r_i, 0)`.
fn fixed_variable_multipliers(
    nlp: &mut dyn Nlp,
    x: &[f64],
    x_l: &[f64],
    x_u: &[f64],
    lambda: &[f64],
    z_l: &mut [f64],
    z_u: &mut [f64],
) -> Result<(), SolverError> {
    let fixed = |i: usize| x_l[i] == x_u[i];
    if !(0..x.len()).any(fixed) || !x.iter().chain(lambda).all(|v| v.is_finite()) {
        return Ok(());
    }
    let mut r = vec![0.0; x.len()];
    nlp.objective_gradient(x, &mut r)?;
    let jac = nlp.jacobian_pattern();
    let mut values = vec![0.0; jac.nnz()];
    nlp.jacobian_values(x, &mut values)?;
    for ((row, col), v) in nlp.jacobian_pattern().iter().zip(&values) {
        r[col] += v * lambda[row];
    }
    for (i, r) in r.iter().enumerate() {
        if fixed(i) {
            z_l[i] = r.max(0.0);
            z_u[i] = (-r).max(0.0);
        }
    }
    Ok(())
}

impl NlpSolver for IpoptSolver {
    fn name(&self) -> &str {
        "ipopt"
    }

    fn kind(&self) -> SolverKind {
        SolverKind::Converging
    }

    /// Checked in the intermediate callback, i.e. once per Ipopt iteration: a solve overruns
    /// the limit by at most one iteration (plus problem creation and freeing).
    fn set_time_limit(&mut self, limit: Option<Duration>) {
        self.extra_time_limit = limit;
    }

    fn solve(
        &mut self,
        nlp: &mut dyn Nlp,
        warm: Option<&Multipliers>,
    ) -> Result<Solution, SolverError> {
        let started = Instant::now();
        // --- Everything is checked before C sees it. ---
        let (n, m) = (nlp.num_variables(), nlp.num_constraints());
        if n == 0 {
            return Err(ProblemError::NoVariables.into());
        }
        let n_c = index(n, "number of variables")?;
        let m_c = index(m, "number of constraints")?;
        let jac = nlp.jacobian_pattern();
        if jac.nrows() != m || jac.ncols() != n {
            return Err(ProblemError::PatternShape {
                matrix: Matrix::Jacobian,
                rows: jac.nrows(),
                cols: jac.ncols(),
                expected_rows: m,
                expected_cols: n,
            }
            .into());
        }
        let jac_nnz = jac.nnz();
        let mut jac_rows = Vec::with_capacity(jac_nnz.max(1));
        let mut jac_cols = Vec::with_capacity(jac_nnz.max(1));
        for (r, c) in jac.iter() {
            jac_rows.push(index(r, "Jacobian row")?);
            jac_cols.push(index(c, "Jacobian column")?);
        }
        if m > 0 && jac_nnz == 0 {
            jac_rows.push(0);
            jac_cols.push(0);
        }
        let hess = nlp.hessian_pattern();
        if hess.nrows() != n || hess.ncols() != n {
            return Err(ProblemError::PatternShape {
                matrix: Matrix::Hessian,
                rows: hess.nrows(),
                cols: hess.ncols(),
                expected_rows: n,
                expected_cols: n,
            }
            .into());
        }
        let mut hess_rows = Vec::with_capacity(hess.nnz());
        let mut hess_cols = Vec::with_capacity(hess.nnz());
        for (k, (r, c)) in hess.iter().enumerate() {
            if r < c {
                return Err(ProblemError::HessianAboveDiagonal {
                    entry: k,
                    row: r,
                    col: c,
                }
                .into());
            }
            hess_rows.push(index(r, "Hessian row")?);
            hess_cols.push(index(c, "Hessian column")?);
        }
        let nele_jac = index(jac_rows.len(), "Jacobian nonzeros")?;
        let nele_hess = index(hess_rows.len(), "Hessian nonzeros")?;

        let (mut x_l, mut x_u) = (vec![0.0; n], vec![0.0; n]);
        nlp.variable_bounds(&mut x_l, &mut x_u);
        check_bounds(BoundKind::Variable, &x_l, &x_u)?;
        let (mut g_l, mut g_u) = (vec![0.0; m], vec![0.0; m]);
        nlp.constraint_bounds(&mut g_l, &mut g_u);
        check_bounds(BoundKind::Constraint, &g_l, &g_u)?;
        let mut x = vec![0.0; n];
        nlp.initial_point(&mut x);
        check_initial_point(&x)?;
        let (mut mult_g, mut mult_x_l, mut mult_x_u) = match warm {
            Some(w) => {
                w.check(n, m)?;
                (w.g.clone(), w.x_lower.clone(), w.x_upper.clone())
            }
            None => (vec![0.0; m], vec![0.0; n], vec![0.0; n]),
        };
        let mut g = vec![f64::NAN; m];
        let mut obj = f64::NAN;

        let _nest = NestGuard::enter()?;
        let mut state = State {
            nlp,
            n,
            m,
            jac_rows,
            jac_cols,
            jac_nnz,
            hess_rows,
            hess_cols,
            failure: None,
            iterations: 0,
            deadline: corridor_nlp::earlier_limit(self.time_limit, self.extra_time_limit)
                .map(|d| started + d),
            timed_out: false,
            interrupt: self.interrupt.as_deref(),
            interrupted: false,
        };

        // --- Create, configure, solve and free under the lock. ---
        let lock = lock_ipopt();
        #[cfg(ipopt_hsl_loader)]
        if self.settings.linear_solver == crate::LinearSolver::Ldl {
            crate::ma27::register();
            if !crate::ma27::available() {
                return Err(BackendFailure::LinearSolverMissing {
                    solver: "MA27",
                    reason: "Ipopt's HSL loader does not report it after LSL_setMA27",
                }
                .into());
            }
        }
        // SAFETY: the bound arrays have n and m entries (Ipopt copies them); the sizes and
        // callbacks match the problem; index_style 0 = C.
        let raw = unsafe {
            sys::CreateIpoptProblem(
                n_c,
                x_l.as_mut_ptr(),
                x_u.as_mut_ptr(),
                m_c,
                ptr_or_null(&mut g_l),
                ptr_or_null(&mut g_u),
                nele_jac,
                nele_hess,
                0,
                Some(eval_f),
                Some(eval_g),
                Some(eval_grad_f),
                Some(eval_jac_g),
                Some(eval_h),
            )
        };
        let problem = Problem {
            raw: NonNull::new(raw).ok_or(BackendFailure::ProblemNotCreated)?,
            _lock: lock,
        };
        let phase = if warm.is_some() {
            &self.warm
        } else {
            &self.cold
        };
        for o in self.common.iter().chain(phase) {
            if !problem.add(o) {
                return Err(o.refused());
            }
        }
        if let Some((path, level)) = &self.output_file {
            // SAFETY: live problem; path is a NUL-terminated CString Ipopt only reads.
            let ok = unsafe { sys::OpenIpoptOutputFile(raw, path.as_ptr() as _, *level) };
            if ok == c_bool(false) {
                return Err(InvalidSetting::new(
                    "output_file",
                    format!("{path:?}"),
                    "Ipopt cannot open the file",
                )
                .into());
            }
        }
        // SAFETY: live problem; `intermediate` matches Intermediate_CB.
        unsafe { sys::SetIntermediateCallback(raw, Some(intermediate)) };

        let user_data: *mut State<'_> = &mut state;
        // SAFETY: x has n entries; g, mult_g m; mult_x_L/U n (or NULL when empty); they and
        // `state` outlive the call and are not touched by us until it returns; every
        // callback reaches `state` only through `user_data`.
        let code = unsafe {
            sys::IpoptSolve(
                raw,
                x.as_mut_ptr(),
                ptr_or_null(&mut g),
                &mut obj,
                ptr_or_null(&mut mult_g),
                mult_x_l.as_mut_ptr(),
                mult_x_u.as_mut_ptr(),
                user_data.cast::<c_void>(),
            )
        };
        drop(problem); // frees the problem, then releases the lock
        self.last_code = Some(code.0);

        let State {
            nlp,
            failure,
            iterations,
            timed_out,
            ..
        } = state;
        if let Some((callback, failure)) = failure {
            return Err(failure.into_error(callback));
        }
        let status = map_status(code, timed_out)?;
        // Multipliers of absent bounds (Ipopt: beyond ±1e19) are zero by convention.
        for i in 0..n {
            if x_l[i] <= -1e19 {
                mult_x_l[i] = 0.0;
            }
            if x_u[i] >= 1e19 {
                mult_x_u[i] = 0.0;
            }
        }
        fixed_variable_multipliers(nlp, &x, &x_l, &x_u, &mult_g, &mut mult_x_l, &mut mult_x_u)?;
        Ok(Solution {
            status,
            x,
            objective: obj,
            g,
            multipliers: Multipliers {
                g: mult_g,
                x_lower: mult_x_l,
                x_upper: mult_x_u,
            },
            iterations,
            solve_time: started.elapsed(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_settings_are_valid() {
        assert!(IpoptSolver::new(IpoptSettings::default()).is_ok());
    }
}
