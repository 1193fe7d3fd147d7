//! Forward-mode automatic differentiation with static sizes, and structural sparsity.
//!
//! - [`Dual<N>`]: value and gradient over `N` inputs (first order).
//! - [`Dual2<N>`]: value, gradient and Hessian over `N` inputs (second order). The full
//!   symmetric matrix is kept: computing only the lower triangle does less arithmetic but
//!   its triangular loops do not vectorise, and measured 1.45x slower on the RK4 step
//!   (`benches/ad_engines.rs`). Its operations are `#[inline(always)]`: a `Dual2<6>` is 344
//!   bytes, and every call left out of line copies its operands through `memcpy`.
//! - `Dual2Packed<N, T>` (crate-internal): the same with the lower triangle packed into
//!   `T = N (N + 1) / 2` entries, for the few inputs (≤ 8) the transcription's Hessian
//!   parts have curvature in. For 2–4 inputs it is small enough (≤ 15 numbers) to be copied
//!   in registers, which outweighs the triangular loops.
//! - [`Trace<N>`]: no numbers at all, only which inputs a value depends on and which pairs
//!   of inputs meet nonlinearly: evaluating a function on it once gives the structural
//!   sparsity of its gradient and Hessian.
//!
//! All are `Copy`, live on the stack and implement [`corridor_models::Scalar`], so
//! the models' dynamics and the constraint expressions are differentiated by evaluating
//! them on these types — nothing is differentiated by hand. `N` is at most 64 for
//! [`Trace`] (a bit mask per input).

use corridor_models::Scalar;
use std::ops::{Add, Div, Mul, Neg, Sub};

/// A first-order dual number: value `re` and partial derivatives `eps[i] = d/dx_i`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Dual<const N: usize> {
    /// Value.
    pub re: f64,
    /// Gradient with respect to the `N` inputs.
    pub eps: [f64; N],
}

impl<const N: usize> Dual<N> {
    /// A constant (zero gradient).
    #[inline]
    pub const fn constant(re: f64) -> Self {
        Self { re, eps: [0.0; N] }
    }

    /// Input number `i` with value `re` (gradient the unit vector `e_i`). An `i >= N`
    /// gives a constant.
    #[inline]
    pub fn variable(re: f64, i: usize) -> Self {
        let mut d = Self::constant(re);
        if i < N {
            d.eps[i] = 1.0;
        }
        d
    }

    #[inline]
    fn chain(self, f0: f64, f1: f64) -> Self {
        let mut out = Self::constant(f0);
        for i in 0..N {
            out.eps[i] = f1 * self.eps[i];
        }
        out
    }
}

/// A second-order dual number: value, gradient and (lower-triangular) Hessian over `N`
/// inputs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Dual2<const N: usize> {
    /// Value.
    pub re: f64,
    /// Gradient.
    pub grad: [f64; N],
    /// Hessian `hess[i][j] = d^2 / dx_i dx_j` (symmetric, both triangles maintained).
    pub hess: [[f64; N]; N],
}

impl<const N: usize> Dual2<N> {
    /// A constant.
    #[inline(always)]
    pub const fn constant(re: f64) -> Self {
        Self {
            re,
            grad: [0.0; N],
            hess: [[0.0; N]; N],
        }
    }

    /// Input number `i` with value `re`. An `i >= N` gives a constant.
    #[inline(always)]
    pub fn variable(re: f64, i: usize) -> Self {
        let mut d = Self::constant(re);
        if i < N {
            d.grad[i] = 1.0;
        }
        d
    }

    /// The Hessian entry `d^2 / dx_i dx_j`.
    #[inline(always)]
    pub fn hessian(&self, i: usize, j: usize) -> f64 {
        self.hess[i][j]
    }

    /// `f(self)` for a function with value `f0`, first derivative `f1` and second `f2` at
    /// `self.re`.
    #[inline(always)]
    fn chain(self, f0: f64, f1: f64, f2: f64) -> Self {
        let mut out = Self::constant(f0);
        for i in 0..N {
            out.grad[i] = f1 * self.grad[i];
            let gi = f2 * self.grad[i];
            for j in 0..N {
                out.hess[i][j] = f1 * self.hess[i][j] + gi * self.grad[j];
            }
        }
        out
    }

    /// `f(a, b)` for a function of two arguments with the given partial derivatives.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn chain2(a: Self, b: Self, f0: f64, fa: f64, fb: f64, faa: f64, fab: f64, fbb: f64) -> Self {
        let mut out = Self::constant(f0);
        for i in 0..N {
            let (ai, bi) = (a.grad[i], b.grad[i]);
            out.grad[i] = fa * ai + fb * bi;
            for j in 0..N {
                let (aj, bj) = (a.grad[j], b.grad[j]);
                out.hess[i][j] = fa * a.hess[i][j]
                    + fb * b.hess[i][j]
                    + faa * ai * aj
                    + fab * (ai * bj + bi * aj)
                    + fbb * bi * bj;
            }
        }
        out
    }
}

/// Structural dependencies of a value on `N <= 64` inputs: bit `i` of `dep` is set when the
/// value may depend on input `i`; bit `j` of `hess[i]` when `d^2/dx_i dx_j` may be nonzero
/// (kept symmetric). Constants depend on nothing; sums and constant multiples keep the
/// structure; products and nonlinear functions create second-order pairs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Trace<const N: usize> {
    /// Gradient structure.
    pub dep: u64,
    /// Hessian structure, row `i` as a bit mask over `j` (symmetric).
    pub hess: [u64; N],
}

impl<const N: usize> Trace<N> {
    const FITS: () = assert!(N <= 64, "Trace<N> supports at most 64 inputs");

    /// A constant: depends on nothing.
    #[inline(always)]
    pub const fn constant() -> Self {
        #[allow(clippy::let_unit_value)]
        let () = Self::FITS;
        Self {
            dep: 0,
            hess: [0; N],
        }
    }

    /// Input number `i`. An `i >= N` gives a constant.
    #[inline(always)]
    pub fn variable(i: usize) -> Self {
        let mut t = Self::constant();
        if i < N {
            t.dep = 1 << i;
        }
        t
    }

    /// Whether the Hessian entry `(i, j)` may be nonzero.
    pub fn hessian_has(&self, i: usize, j: usize) -> bool {
        i < N && j < N && self.hess[i] & (1 << j) != 0
    }

    /// Whether the value may depend on input `i`.
    pub fn depends_on(&self, i: usize) -> bool {
        i < N && self.dep & (1 << i) != 0
    }

    fn union(a: Self, b: Self) -> Self {
        let mut out = Self {
            dep: a.dep | b.dep,
            hess: a.hess,
        };
        for i in 0..N {
            out.hess[i] |= b.hess[i];
        }
        out
    }

    /// Adds the pairs `d1 x d2` and `d2 x d1`.
    fn couple(mut self, d1: u64, d2: u64) -> Self {
        for i in 0..N {
            if d1 & (1 << i) != 0 {
                self.hess[i] |= d2;
            }
            if d2 & (1 << i) != 0 {
                self.hess[i] |= d1;
            }
        }
        self
    }

    /// A nonlinear function of `self`.
    fn nonlinear(self) -> Self {
        self.couple(self.dep, self.dep)
    }
}

// ---------------------------------------------------------------- arithmetic: Dual

impl<const N: usize> Add for Dual<N> {
    type Output = Self;
    #[inline]
    fn add(mut self, b: Self) -> Self {
        self.re += b.re;
        for i in 0..N {
            self.eps[i] += b.eps[i];
        }
        self
    }
}

impl<const N: usize> Sub for Dual<N> {
    type Output = Self;
    #[inline]
    fn sub(mut self, b: Self) -> Self {
        self.re -= b.re;
        for i in 0..N {
            self.eps[i] -= b.eps[i];
        }
        self
    }
}

impl<const N: usize> Mul for Dual<N> {
    type Output = Self;
    #[inline]
    fn mul(self, b: Self) -> Self {
        let mut out = Self::constant(self.re * b.re);
        for i in 0..N {
            out.eps[i] = self.re * b.eps[i] + b.re * self.eps[i];
        }
        out
    }
}

impl<const N: usize> Div for Dual<N> {
    type Output = Self;
    #[inline]
    fn div(self, b: Self) -> Self {
        let q = self.re / b.re;
        let mut out = Self::constant(q);
        for i in 0..N {
            out.eps[i] = (self.eps[i] - q * b.eps[i]) / b.re;
        }
        out
    }
}

impl<const N: usize> Neg for Dual<N> {
    type Output = Self;
    #[inline]
    fn neg(mut self) -> Self {
        self.re = -self.re;
        for e in &mut self.eps {
            *e = -*e;
        }
        self
    }
}

impl<const N: usize> Add<f64> for Dual<N> {
    type Output = Self;
    #[inline]
    fn add(mut self, c: f64) -> Self {
        self.re += c;
        self
    }
}

impl<const N: usize> Sub<f64> for Dual<N> {
    type Output = Self;
    #[inline]
    fn sub(mut self, c: f64) -> Self {
        self.re -= c;
        self
    }
}

impl<const N: usize> Mul<f64> for Dual<N> {
    type Output = Self;
    #[inline]
    fn mul(mut self, c: f64) -> Self {
        self.re *= c;
        for e in &mut self.eps {
            *e *= c;
        }
        self
    }
}

impl<const N: usize> Div<f64> for Dual<N> {
    type Output = Self;
    #[inline]
    fn div(mut self, c: f64) -> Self {
        self.re /= c;
        for e in &mut self.eps {
            *e /= c;
        }
        self
    }
}

// ---------------------------------------------------------------- arithmetic: Dual2

impl<const N: usize> Add for Dual2<N> {
    type Output = Self;
    #[inline(always)]
    fn add(mut self, b: Self) -> Self {
        self.re += b.re;
        for i in 0..N {
            self.grad[i] += b.grad[i];
            for j in 0..N {
                self.hess[i][j] += b.hess[i][j];
            }
        }
        self
    }
}

impl<const N: usize> Sub for Dual2<N> {
    type Output = Self;
    #[inline(always)]
    fn sub(mut self, b: Self) -> Self {
        self.re -= b.re;
        for i in 0..N {
            self.grad[i] -= b.grad[i];
            for j in 0..N {
                self.hess[i][j] -= b.hess[i][j];
            }
        }
        self
    }
}

impl<const N: usize> Mul for Dual2<N> {
    type Output = Self;
    #[inline(always)]
    fn mul(self, b: Self) -> Self {
        let (a, ar, br) = (&self, self.re, b.re);
        let mut out = Self::constant(ar * br);
        for i in 0..N {
            out.grad[i] = ar * b.grad[i] + br * a.grad[i];
            for j in 0..N {
                out.hess[i][j] = ar * b.hess[i][j]
                    + br * a.hess[i][j]
                    + a.grad[i] * b.grad[j]
                    + b.grad[i] * a.grad[j];
            }
        }
        out
    }
}

impl<const N: usize> Div for Dual2<N> {
    type Output = Self;
    #[inline(always)]
    fn div(self, b: Self) -> Self {
        // q = a / b:  q_i = (a_i - q b_i) / b,  q_ij = (a_ij - q b_ij - b_i q_j - b_j q_i) / b.
        let q = self.re / b.re;
        let mut out = Self::constant(q);
        for i in 0..N {
            out.grad[i] = (self.grad[i] - q * b.grad[i]) / b.re;
        }
        for i in 0..N {
            for j in 0..N {
                out.hess[i][j] = (self.hess[i][j]
                    - q * b.hess[i][j]
                    - b.grad[i] * out.grad[j]
                    - b.grad[j] * out.grad[i])
                    / b.re;
            }
        }
        out
    }
}

impl<const N: usize> Neg for Dual2<N> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        self * -1.0
    }
}

impl<const N: usize> Add<f64> for Dual2<N> {
    type Output = Self;
    #[inline(always)]
    fn add(mut self, c: f64) -> Self {
        self.re += c;
        self
    }
}

impl<const N: usize> Sub<f64> for Dual2<N> {
    type Output = Self;
    #[inline(always)]
    fn sub(mut self, c: f64) -> Self {
        self.re -= c;
        self
    }
}

impl<const N: usize> Mul<f64> for Dual2<N> {
    type Output = Self;
    #[inline(always)]
    fn mul(mut self, c: f64) -> Self {
        self.re *= c;
        for i in 0..N {
            self.grad[i] *= c;
            for j in 0..N {
                self.hess[i][j] *= c;
            }
        }
        self
    }
}

impl<const N: usize> Div<f64> for Dual2<N> {
    type Output = Self;
    #[inline(always)]
    fn div(mut self, c: f64) -> Self {
        self.re /= c;
        for i in 0..N {
            self.grad[i] /= c;
            for j in 0..N {
                self.hess[i][j] /= c;
            }
        }
        self
    }
}

// ---------------------------------------------------------------- arithmetic: Trace

impl<const N: usize> Add for Trace<N> {
    type Output = Self;
    fn add(self, b: Self) -> Self {
        Self::union(self, b)
    }
}

impl<const N: usize> Sub for Trace<N> {
    type Output = Self;
    fn sub(self, b: Self) -> Self {
        Self::union(self, b)
    }
}

impl<const N: usize> Mul for Trace<N> {
    type Output = Self;
    fn mul(self, b: Self) -> Self {
        Self::union(self, b).couple(self.dep, b.dep)
    }
}

impl<const N: usize> Div for Trace<N> {
    type Output = Self;
    fn div(self, b: Self) -> Self {
        // a * (1/b): 1/b is nonlinear in b.
        let recip = b.nonlinear();
        Self::union(self, recip).couple(self.dep, b.dep)
    }
}

impl<const N: usize> Neg for Trace<N> {
    type Output = Self;
    fn neg(self) -> Self {
        self
    }
}

impl<const N: usize> Add<f64> for Trace<N> {
    type Output = Self;
    fn add(self, _c: f64) -> Self {
        self
    }
}

impl<const N: usize> Sub<f64> for Trace<N> {
    type Output = Self;
    fn sub(self, _c: f64) -> Self {
        self
    }
}

impl<const N: usize> Mul<f64> for Trace<N> {
    type Output = Self;
    fn mul(self, _c: f64) -> Self {
        self
    }
}

impl<const N: usize> Div<f64> for Trace<N> {
    type Output = Self;
    fn div(self, _c: f64) -> Self {
        self
    }
}

// ---------------------------------------------------------------- Scalar impls

/// `n (n - 1) a^(n - 2)` and `n a^(n - 1)` without `0 * inf` for `n` in {0, 1}.
#[inline]
fn powi_derivatives(a: f64, n: i32) -> (f64, f64) {
    match n {
        0 => (0.0, 0.0),
        1 => (1.0, 0.0),
        2 => (2.0 * a, 2.0),
        _ => {
            let nf = f64::from(n);
            (nf * a.powi(n - 1), nf * (nf - 1.0) * a.powi(n - 2))
        }
    }
}

impl<const N: usize> Scalar for Dual<N> {
    #[inline]
    fn constant(c: f64) -> Self {
        Dual::constant(c)
    }
    #[inline]
    fn value(&self) -> f64 {
        self.re
    }
    #[inline]
    fn sin(self) -> Self {
        let (s, c) = self.re.sin_cos();
        self.chain(s, c)
    }
    #[inline]
    fn cos(self) -> Self {
        let (s, c) = self.re.sin_cos();
        self.chain(c, -s)
    }
    #[inline]
    fn sin_cos(self) -> (Self, Self) {
        let (s, c) = self.re.sin_cos();
        (self.chain(s, c), self.chain(c, -s))
    }
    #[inline]
    fn tan(self) -> Self {
        let t = self.re.tan();
        self.chain(t, 1.0 + t * t)
    }
    #[inline]
    fn atan(self) -> Self {
        self.chain(self.re.atan(), 1.0 / (1.0 + self.re * self.re))
    }
    #[inline]
    fn atan2(self, x: Self) -> Self {
        let (a, b) = (self.re, x.re);
        let r2 = a * a + b * b;
        let (fa, fb) = (b / r2, -a / r2);
        let mut out = Self::constant(a.atan2(b));
        for i in 0..N {
            out.eps[i] = fa * self.eps[i] + fb * x.eps[i];
        }
        out
    }
    #[inline]
    fn sqrt(self) -> Self {
        let s = self.re.sqrt();
        self.chain(s, 0.5 / s)
    }
    #[inline]
    fn exp(self) -> Self {
        let e = self.re.exp();
        self.chain(e, e)
    }
    #[inline]
    fn ln(self) -> Self {
        self.chain(self.re.ln(), 1.0 / self.re)
    }
    #[inline]
    fn tanh(self) -> Self {
        let t = self.re.tanh();
        self.chain(t, 1.0 - t * t)
    }
    #[inline]
    fn powi(self, n: i32) -> Self {
        let (d1, _) = powi_derivatives(self.re, n);
        self.chain(self.re.powi(n), d1)
    }
}

/// The `Scalar` functions of a second-order type with inherent `constant`, `chain(f0, f1,
/// f2)` (value, first and second derivative of a function of one argument) and `chain2`
/// (the same for two arguments): the elementary derivatives written once for `Dual2` and
/// `Dual2Packed`.
macro_rules! second_order_scalar_functions {
    () => {
        #[inline(always)]
        fn constant(c: f64) -> Self {
            Self::constant(c)
        }
        #[inline(always)]
        fn value(&self) -> f64 {
            self.re
        }
        #[inline(always)]
        fn sin(self) -> Self {
            let (s, c) = self.re.sin_cos();
            self.chain(s, c, -s)
        }
        #[inline(always)]
        fn cos(self) -> Self {
            let (s, c) = self.re.sin_cos();
            self.chain(c, -s, -c)
        }
        #[inline(always)]
        fn sin_cos(self) -> (Self, Self) {
            let (s, c) = self.re.sin_cos();
            (self.chain(s, c, -s), self.chain(c, -s, -c))
        }
        #[inline(always)]
        fn tan(self) -> Self {
            let t = self.re.tan();
            let d = 1.0 + t * t;
            self.chain(t, d, 2.0 * t * d)
        }
        #[inline(always)]
        fn atan(self) -> Self {
            let a = self.re;
            let d = 1.0 / (1.0 + a * a);
            self.chain(a.atan(), d, -2.0 * a * d * d)
        }
        #[inline(always)]
        fn atan2(self, x: Self) -> Self {
            // f(a, b) = atan2(a, b): f_a = b/r², f_b = -a/r², f_aa = -2ab/r⁴, f_bb = 2ab/r⁴,
            // f_ab = (a² - b²)/r⁴.
            let (a, b) = (self.re, x.re);
            let r2 = a * a + b * b;
            let r4 = r2 * r2;
            Self::chain2(
                self,
                x,
                a.atan2(b),
                b / r2,
                -a / r2,
                -2.0 * a * b / r4,
                (a * a - b * b) / r4,
                2.0 * a * b / r4,
            )
        }
        #[inline(always)]
        fn sqrt(self) -> Self {
            let s = self.re.sqrt();
            self.chain(s, 0.5 / s, -0.25 / (s * self.re))
        }
        #[inline(always)]
        fn exp(self) -> Self {
            let e = self.re.exp();
            self.chain(e, e, e)
        }
        #[inline(always)]
        fn ln(self) -> Self {
            let r = 1.0 / self.re;
            self.chain(self.re.ln(), r, -r * r)
        }
        #[inline(always)]
        fn tanh(self) -> Self {
            let t = self.re.tanh();
            let d = 1.0 - t * t;
            self.chain(t, d, -2.0 * t * d)
        }
        #[inline(always)]
        fn powi(self, n: i32) -> Self {
            let (d1, d2) = powi_derivatives(self.re, n);
            self.chain(self.re.powi(n), d1, d2)
        }
    };
}

impl<const N: usize> Scalar for Dual2<N> {
    second_order_scalar_functions!();
}

impl<const N: usize> Scalar for Trace<N> {
    fn constant(_c: f64) -> Self {
        Trace::constant()
    }
    /// A trace carries no number; its value is NaN.
    fn value(&self) -> f64 {
        f64::NAN
    }
    fn sin(self) -> Self {
        self.nonlinear()
    }
    fn cos(self) -> Self {
        self.nonlinear()
    }
    fn tan(self) -> Self {
        self.nonlinear()
    }
    fn atan(self) -> Self {
        self.nonlinear()
    }
    fn atan2(self, x: Self) -> Self {
        Self::union(self, x).nonlinear()
    }
    fn sqrt(self) -> Self {
        self.nonlinear()
    }
    fn exp(self) -> Self {
        self.nonlinear()
    }
    fn ln(self) -> Self {
        self.nonlinear()
    }
    fn tanh(self) -> Self {
        self.nonlinear()
    }
    fn powi(self, n: i32) -> Self {
        match n {
            0 => Trace::constant(),
            1 => self,
            _ => self.nonlinear(),
        }
    }
}

// ---------------------------------------------------------------- Dual2Packed

/// A second-order dual number over `N` inputs with the Hessian's lower triangle packed
/// row by row into `T = N (N + 1) / 2` entries (a compile-time error otherwise).
///
/// For the few inputs of the transcription's dynamics curvature (4 for the kinematic
/// bicycle): `Dual2Packed<4, 10>` is 15 numbers, small enough to be copied in registers,
/// where `Dual2<4>` (21) is copied through `memcpy` calls on every operation of the
/// generic model code (measured: those calls were 40 % of the Hessian's time).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Dual2Packed<const N: usize, const T: usize> {
    re: f64,
    grad: [f64; N],
    /// `hess[t]` is `d^2 / dx_i dx_j` for `(i, j) = PAIRS[t]`, `i >= j`.
    hess: [f64; T],
}

impl<const N: usize, const T: usize> Dual2Packed<N, T> {
    /// The `(i, j)`, `i >= j`, of each packed entry.
    const PAIRS: [(usize, usize); T] = {
        assert!(T == N * (N + 1) / 2, "T must be N (N + 1) / 2");
        let mut out = [(0, 0); T];
        let (mut t, mut i) = (0, 0);
        while i < N {
            let mut j = 0;
            while j <= i {
                out[t] = (i, j);
                t += 1;
                j += 1;
            }
            i += 1;
        }
        out
    };

    #[inline(always)]
    const fn constant(re: f64) -> Self {
        Self {
            re,
            grad: [0.0; N],
            hess: [0.0; T],
        }
    }

    /// Input number `i` with value `re`. An `i >= N` gives a constant.
    #[inline(always)]
    pub(crate) fn variable(re: f64, i: usize) -> Self {
        let mut d = Self::constant(re);
        if i < N {
            d.grad[i] = 1.0;
        }
        d
    }

    /// The Hessian entry `d^2 / dx_i dx_j` (0 outside `0..N`).
    pub(crate) fn hessian(&self, i: usize, j: usize) -> f64 {
        let (i, j) = if i >= j { (i, j) } else { (j, i) };
        if i >= N {
            return 0.0;
        }
        self.hess[i * (i + 1) / 2 + j]
    }

    #[inline(always)]
    fn chain(self, f0: f64, f1: f64, f2: f64) -> Self {
        let mut out = Self::constant(f0);
        for i in 0..N {
            out.grad[i] = f1 * self.grad[i];
        }
        for (t, &(i, j)) in Self::PAIRS.iter().enumerate() {
            out.hess[t] = f1 * self.hess[t] + f2 * self.grad[i] * self.grad[j];
        }
        out
    }

    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn chain2(a: Self, b: Self, f0: f64, fa: f64, fb: f64, faa: f64, fab: f64, fbb: f64) -> Self {
        let mut out = Self::constant(f0);
        for i in 0..N {
            out.grad[i] = fa * a.grad[i] + fb * b.grad[i];
        }
        for (t, &(i, j)) in Self::PAIRS.iter().enumerate() {
            let (ai, aj, bi, bj) = (a.grad[i], a.grad[j], b.grad[i], b.grad[j]);
            out.hess[t] = fa * a.hess[t]
                + fb * b.hess[t]
                + faa * ai * aj
                + fab * (ai * bj + bi * aj)
                + fbb * bi * bj;
        }
        out
    }

    #[inline(always)]
    fn scaled(mut self, c: f64) -> Self {
        self.re *= c;
        for g in &mut self.grad {
            *g *= c;
        }
        for h in &mut self.hess {
            *h *= c;
        }
        self
    }
}

impl<const N: usize, const T: usize> Add for Dual2Packed<N, T> {
    type Output = Self;
    #[inline(always)]
    fn add(mut self, b: Self) -> Self {
        self.re += b.re;
        for i in 0..N {
            self.grad[i] += b.grad[i];
        }
        for t in 0..T {
            self.hess[t] += b.hess[t];
        }
        self
    }
}

impl<const N: usize, const T: usize> Sub for Dual2Packed<N, T> {
    type Output = Self;
    #[inline(always)]
    fn sub(mut self, b: Self) -> Self {
        self.re -= b.re;
        for i in 0..N {
            self.grad[i] -= b.grad[i];
        }
        for t in 0..T {
            self.hess[t] -= b.hess[t];
        }
        self
    }
}

impl<const N: usize, const T: usize> Mul for Dual2Packed<N, T> {
    type Output = Self;
    #[inline(always)]
    fn mul(self, b: Self) -> Self {
        let (ar, br) = (self.re, b.re);
        let mut out = Self::constant(ar * br);
        for i in 0..N {
            out.grad[i] = ar * b.grad[i] + br * self.grad[i];
        }
        for (t, &(i, j)) in Self::PAIRS.iter().enumerate() {
            out.hess[t] = ar * b.hess[t]
                + br * self.hess[t]
                + self.grad[i] * b.grad[j]
                + b.grad[i] * self.grad[j];
        }
        out
    }
}

impl<const N: usize, const T: usize> Div for Dual2Packed<N, T> {
    type Output = Self;
    #[inline(always)]
    fn div(self, b: Self) -> Self {
        // q = a / b:  q_i = (a_i - q b_i) / b,  q_ij = (a_ij - q b_ij - b_i q_j - b_j q_i) / b.
        let q = self.re / b.re;
        let mut out = Self::constant(q);
        for i in 0..N {
            out.grad[i] = (self.grad[i] - q * b.grad[i]) / b.re;
        }
        for (t, &(i, j)) in Self::PAIRS.iter().enumerate() {
            out.hess[t] =
                (self.hess[t] - q * b.hess[t] - b.grad[i] * out.grad[j] - b.grad[j] * out.grad[i])
                    / b.re;
        }
        out
    }
}

impl<const N: usize, const T: usize> Neg for Dual2Packed<N, T> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        self.scaled(-1.0)
    }
}

impl<const N: usize, const T: usize> Add<f64> for Dual2Packed<N, T> {
    type Output = Self;
    #[inline(always)]
    fn add(mut self, c: f64) -> Self {
        self.re += c;
        self
    }
}

impl<const N: usize, const T: usize> Sub<f64> for Dual2Packed<N, T> {
    type Output = Self;
    #[inline(always)]
    fn sub(mut self, c: f64) -> Self {
        self.re -= c;
        self
    }
}

impl<const N: usize, const T: usize> Mul<f64> for Dual2Packed<N, T> {
    type Output = Self;
    #[inline(always)]
    fn mul(self, c: f64) -> Self {
        self.scaled(c)
    }
}

impl<const N: usize, const T: usize> Div<f64> for Dual2Packed<N, T> {
    type Output = Self;
    #[inline(always)]
    fn div(mut self, c: f64) -> Self {
        self.re /= c;
        for g in &mut self.grad {
            *g /= c;
        }
        for h in &mut self.hess {
            *h /= c;
        }
        self
    }
}

impl<const N: usize, const T: usize> Scalar for Dual2Packed<N, T> {
    second_order_scalar_functions!();
}

/// The expression interpreter of `corridor-api` ([`corridor_api::evaluate_postfix_with`])
/// on the dual numbers: each operation is the type's [`Scalar`] one, so a constraint
/// expression gets the same exact derivatives as the model.
macro_rules! expr_scalar_by_scalar {
    ($($ty:ty => [$($generics:tt)*]),* $(,)?) => {$(
        impl<$($generics)*> corridor_api::ExprScalar for $ty {
            #[inline]
            fn constant(c: f64) -> Self {
                <Self as Scalar>::constant(c)
            }
            #[inline]
            fn sqrt(self) -> Self {
                <Self as Scalar>::sqrt(self)
            }
            #[inline]
            fn sin(self) -> Self {
                <Self as Scalar>::sin(self)
            }
            #[inline]
            fn cos(self) -> Self {
                <Self as Scalar>::cos(self)
            }
            #[inline]
            fn tan(self) -> Self {
                <Self as Scalar>::tan(self)
            }
            #[inline]
            fn atan(self) -> Self {
                <Self as Scalar>::atan(self)
            }
            #[inline]
            fn exp(self) -> Self {
                <Self as Scalar>::exp(self)
            }
            #[inline]
            fn ln(self) -> Self {
                <Self as Scalar>::ln(self)
            }
            #[inline]
            fn tanh(self) -> Self {
                <Self as Scalar>::tanh(self)
            }
            #[inline]
            fn powi(self, n: i32) -> Self {
                <Self as Scalar>::powi(self, n)
            }
            #[inline]
            fn atan2(self, x: Self) -> Self {
                <Self as Scalar>::atan2(self, x)
            }
        }
    )*};
}

expr_scalar_by_scalar!(
    Dual<N> => [const N: usize],
    Dual2<N> => [const N: usize],
    Trace<N> => [const N: usize],
    Dual2Packed<N, T> => [const N: usize, const T: usize],
);
