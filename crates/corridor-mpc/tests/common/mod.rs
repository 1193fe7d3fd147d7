//! Helpers shared by the integration tests: a deterministic random source, the double
//! lane change road, problem builders and finite-difference checks.
#![allow(dead_code, clippy::needless_range_loop)]

use corridor_api::{CorridorSample, State};
use corridor_models::KinematicBicycle;
use corridor_mpc::{Layout, MpcTranscription, Nlp, ProblemData, PAPER_DT};

/// xorshift64*: deterministic, good enough to pick test points.
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Self {
        Self(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1)
    }
    pub fn next_f64(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        let r = self.0.wrapping_mul(0x2545_F491_4F6C_DD1D);
        (r >> 11) as f64 / (1u64 << 53) as f64
    }
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next_f64()
    }
}

/// The double-lane-change centre line (Falcone et al. 2007): `Y(X)` (m) and `dY/dX`.
pub fn dlc_center(x: f64) -> (f64, f64) {
    let c = corridor_test_problems::dlc::double_lane_change(x);
    (c.y, c.slope)
}

/// A 5 m wide road along the double-lane-change centre line; `s` is measured along `X`.
pub fn dlc_corridor(x: f64, _y: f64, s: f64) -> CorridorSample {
    let xc = x + s;
    let (yc, dy) = dlc_center(xc);
    CorridorSample::new(xc, yc, dy.atan(), 2.5, 2.5)
}

/// One MPC step of the double lane change at 10 m/s from `start`, paper weights with
/// comfort weight `a`.
pub fn dlc_problem(start: State, horizon: usize, a: f64) -> ProblemData {
    ProblemData::on_road(start, &dlc_corridor, 10.0, horizon, PAPER_DT, a)
}

pub fn transcribe(data: &ProblemData) -> MpcTranscription<KinematicBicycle> {
    MpcTranscription::new(KinematicBicycle::paper(), data).expect("valid test problem")
}

/// A random point near a plausible trajectory: states around the corridor centre, speeds
/// 2..15 m/s, moderate controls.
pub fn random_point(layout: &Layout, data: &ProblemData, rng: &mut Rng) -> Vec<f64> {
    let mut w = vec![0.0; layout.num_variables()];
    for k in 0..=layout.horizon() {
        let (cx, cy) = if k == 0 {
            (data.initial_state.x, data.initial_state.y)
        } else {
            let c = &data.steps[k - 1].corridor;
            (c.center_x, c.center_y)
        };
        let s = layout.state_index(k);
        w[s] = cx + rng.uniform(-1.0, 1.0);
        w[s + 1] = cy + rng.uniform(-1.0, 1.0);
        w[s + 2] = rng.uniform(-0.5, 0.5);
        w[s + 3] = rng.uniform(2.0, 15.0);
        if k < layout.horizon() {
            let c = layout.control_index(k);
            w[c] = rng.uniform(-3.0, 2.0);
            w[c + 1] = rng.uniform(-0.5, 0.5);
        }
    }
    w
}

/// Mixed absolute/relative error: `|a - b| / max(1, |a|, |b|)`.
pub fn mixed_error(a: f64, b: f64) -> f64 {
    (a - b).abs() / 1f64.max(a.abs()).max(b.abs())
}

/// The tolerance of every derivative check.
pub const TOL: f64 = 1e-6;

thread_local! {
    /// Relative step of [`fd_column`] (default 1e-4). Fourth-order central differences have
    /// truncation ~h⁴ and round-off ~eps |f| / h: a test whose |f| is large (the paper's 1e3
    /// speed weight at random points, |f| ~ 1e6) needs a larger step, see [`with_fd_step`].
    static FD_STEP: std::cell::Cell<f64> = const { std::cell::Cell::new(1e-4) };
}

/// Runs `f` with the relative finite-difference step set to `h`.
pub fn with_fd_step<T>(h: f64, f: impl FnOnce() -> T) -> T {
    let old = FD_STEP.with(|c| c.replace(h));
    let out = f();
    FD_STEP.with(|c| c.set(old));
    out
}

/// Fourth-order central difference of `f` (vector valued, `out` length `m`) along
/// coordinate `i` of `x`, written into `out`.
pub fn fd_column(
    x: &[f64],
    i: usize,
    m: usize,
    mut f: impl FnMut(&[f64], &mut [f64]),
    out: &mut [f64],
) {
    let h = FD_STEP.with(|h| h.get()) * x[i].abs().max(1.0);
    let mut xp = x.to_vec();
    let mut vals = [vec![0.0; m], vec![0.0; m], vec![0.0; m], vec![0.0; m]];
    for (slot, step) in [2.0, 1.0, -1.0, -2.0].iter().enumerate() {
        xp[i] = x[i] + step * h;
        f(&xp, &mut vals[slot]);
    }
    for r in 0..m {
        out[r] = (8.0 * (vals[1][r] - vals[2][r]) - (vals[0][r] - vals[3][r])) / (12.0 * h);
    }
}

/// Dense `m x n` matrix from a sparse triplet pattern and values.
pub fn densify(
    rows: &[usize],
    cols: &[usize],
    values: &[f64],
    m: usize,
    n: usize,
    symmetric: bool,
) -> Vec<Vec<f64>> {
    let mut d = vec![vec![0.0; n]; m];
    for ((&r, &c), &v) in rows.iter().zip(cols).zip(values) {
        d[r][c] += v;
        if symmetric && r != c {
            d[c][r] += v;
        }
    }
    d
}

/// Largest mixed error of the gradient against central differences of the objective.
pub fn gradient_error(nlp: &mut dyn Nlp, w: &[f64]) -> f64 {
    let n = nlp.num_variables();
    let mut grad = vec![0.0; n];
    nlp.objective_gradient(w, &mut grad).unwrap();
    let mut worst: f64 = 0.0;
    let mut col = [0.0];
    for i in 0..n {
        fd_column(
            w,
            i,
            1,
            |x, out| out[0] = nlp.objective(x).unwrap(),
            &mut col,
        );
        worst = worst.max(mixed_error(grad[i], col[0]));
    }
    worst
}

/// Largest mixed error of the whole Jacobian (dense, so entries missing from the pattern
/// count too) against central differences of `g`, restricted to `rows` if given.
pub fn jacobian_error(nlp: &mut dyn Nlp, w: &[f64], rows: Option<std::ops::Range<usize>>) -> f64 {
    let (n, m) = (nlp.num_variables(), nlp.num_constraints());
    let p = nlp.jacobian_pattern().clone();
    let mut vals = vec![0.0; p.nnz()];
    nlp.jacobian_values(w, &mut vals).unwrap();
    let dense = densify(p.rows(), p.cols(), &vals, m, n, false);
    let rows = rows.unwrap_or(0..m);
    let mut col = vec![0.0; m];
    let mut worst: f64 = 0.0;
    for i in 0..n {
        fd_column(w, i, m, |x, out| nlp.constraints(x, out).unwrap(), &mut col);
        for r in rows.clone() {
            worst = worst.max(mixed_error(dense[r][i], col[r]));
        }
    }
    worst
}

/// `sigma grad f + J^T lambda` at `w`.
pub fn lagrangian_gradient(nlp: &mut dyn Nlp, w: &[f64], sigma: f64, lambda: &[f64]) -> Vec<f64> {
    let n = nlp.num_variables();
    let mut grad = vec![0.0; n];
    nlp.objective_gradient(w, &mut grad).unwrap();
    for g in &mut grad {
        *g *= sigma;
    }
    let p = nlp.jacobian_pattern().clone();
    let mut vals = vec![0.0; p.nnz()];
    nlp.jacobian_values(w, &mut vals).unwrap();
    for ((r, c), v) in p.iter().zip(&vals) {
        grad[c] += v * lambda[r];
    }
    grad
}

/// Largest mixed error of the (dense, symmetric) Hessian of the Lagrangian against central
/// differences of the Lagrangian gradient, and the largest asymmetry of that difference
/// matrix.
pub fn hessian_error(nlp: &mut dyn Nlp, w: &[f64], sigma: f64, lambda: &[f64]) -> (f64, f64) {
    let n = nlp.num_variables();
    let p = nlp.hessian_pattern().clone();
    assert!(
        p.iter().all(|(r, c)| r >= c),
        "pattern not lower triangular"
    );
    let mut vals = vec![0.0; p.nnz()];
    nlp.hessian_values(w, sigma, lambda, &mut vals).unwrap();
    let dense = densify(p.rows(), p.cols(), &vals, n, n, true);
    let mut fd = vec![vec![0.0; n]; n];
    let mut col = vec![0.0; n];
    for i in 0..n {
        fd_column(
            w,
            i,
            n,
            |x, out| out.copy_from_slice(&lagrangian_gradient(nlp, x, sigma, lambda)),
            &mut col,
        );
        for r in 0..n {
            fd[r][i] = col[r];
        }
    }
    let (mut worst, mut asym): (f64, f64) = (0.0, 0.0);
    for r in 0..n {
        for c in 0..n {
            worst = worst.max(mixed_error(dense[r][c], fd[r][c]));
            asym = asym.max(mixed_error(fd[r][c], fd[c][r]));
        }
    }
    (worst, asym)
}
