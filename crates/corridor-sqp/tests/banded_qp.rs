//! The banded interior-point QP solver against Clarabel on random stage-structured convex QPs,
//! against a dense solve on an equality-only QP, on infeasible QPs, and on bad input.
// Dense and CSC loops index several arrays at once.
#![allow(clippy::needless_range_loop)]

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};
use corridor_sqp::banded::{BandedQp, BandedQpError, BandedQpSettings, BandedQpStatus};

/// xorshift64*: a small deterministic generator, uniform in `[-1, 1)`.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        let v = self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11;
        2.0 * (v as f64 / (1u64 << 53) as f64) - 1.0
    }
}

/// Column-compressed form of `(row, col, value)` triplets (duplicates summed).
fn csc(nrows: usize, ncols: usize, mut t: Vec<(usize, usize, f64)>) -> CscMatrix<f64> {
    t.sort_by_key(|&(r, c, _)| (c, r));
    let mut colptr = vec![0usize; ncols + 1];
    let mut rowval: Vec<usize> = Vec::new();
    let mut nzval: Vec<f64> = Vec::new();
    let mut last = None;
    for (r, c, v) in t {
        assert!(r < nrows && c < ncols);
        if last == Some((r, c)) {
            *nzval.last_mut().unwrap() += v;
            continue;
        }
        last = Some((r, c));
        colptr[c + 1] += 1;
        rowval.push(r);
        nzval.push(v);
    }
    for c in 0..ncols {
        colptr[c + 1] += colptr[c];
    }
    CscMatrix::new(nrows, ncols, colptr, rowval, nzval)
}

/// A random convex QP with the optimal-control structure: `stages` blocks of `nv` variables,
/// `ne_per` equality rows coupling block `k` and `k + 1`, `ni_per` inequality rows and bounds
/// on single blocks, a block-tridiagonal positive semidefinite `P`. Feasible by construction
/// (a random point satisfies everything, some inequalities with equality).
struct RandomQp {
    n: usize,
    m: usize,
    ne: usize,
    p: CscMatrix<f64>,
    a: CscMatrix<f64>,
    q: Vec<f64>,
    b: Vec<f64>,
}

fn random_qp(seed: u64, stages: usize, nv: usize, ne_per: usize, ni_per: usize) -> RandomQp {
    let mut rng = Rng(seed);
    let n = stages * nv;
    let mut p = Vec::new();
    // P: sum of outer products of random vectors on two neighbouring blocks, plus a small
    // diagonal on some variables only (so P alone can be singular: the QP relies on A).
    for k in 0..stages {
        let width = if k + 1 < stages { 2 * nv } else { nv };
        for _ in 0..2 {
            let v: Vec<f64> = (0..width).map(|_| rng.next()).collect();
            for i in 0..width {
                for j in 0..=i {
                    let (gi, gj) = (k * nv + i, k * nv + j);
                    p.push((gj.min(gi), gi.max(gj), v[i] * v[j]));
                }
            }
        }
        p.push((k * nv, k * nv, 1e-3));
    }
    let x_feas: Vec<f64> = (0..n).map(|_| rng.next()).collect();
    let mut a = Vec::new();
    let mut b = Vec::new();
    let mut row = 0;
    // Equalities: x_{k+1, i} - sum_j c_ij x_{k, j} = r  (full row rank by the unit entries).
    for k in 0..stages - 1 {
        for i in 0..ne_per {
            let mut val = 0.0;
            a.push((row, (k + 1) * nv + i, 1.0));
            val += x_feas[(k + 1) * nv + i];
            for j in 0..nv {
                let c = rng.next();
                a.push((row, k * nv + j, c));
                val += c * x_feas[k * nv + j];
            }
            b.push(val);
            row += 1;
        }
    }
    let ne = row;
    // Inequalities on one block, and bounds on a few variables.
    for k in 0..stages {
        for _ in 0..ni_per {
            let mut val = 0.0;
            for j in 0..nv {
                let c = rng.next();
                a.push((row, k * nv + j, c));
                val += c * x_feas[k * nv + j];
            }
            let slack = if rng.next() > 0.0 {
                0.0
            } else {
                rng.next().abs()
            };
            b.push(val + slack);
            row += 1;
        }
        let i = k * nv + nv - 1;
        a.push((row, i, 1.0));
        b.push(x_feas[i] + 0.5 * rng.next().abs());
        row += 1;
        a.push((row, i, -1.0));
        b.push(-x_feas[i] + 0.5 * rng.next().abs());
        row += 1;
    }
    let m = row;
    let q = (0..n).map(|_| 3.0 * rng.next()).collect();
    RandomQp {
        n,
        m,
        ne,
        p: csc(n, n, p),
        a: csc(m, n, a),
        q,
        b,
    }
}

/// The random QP of `seed` (1..=20 in the tests), in one of four sizes by `seed % 4`.
fn sized_random_qp(seed: u64) -> RandomQp {
    let (stages, nv, ne_per, ni_per) = match seed % 4 {
        0 => (10, 3, 2, 1),
        1 => (25, 4, 3, 2),
        2 => (40, 6, 4, 2),
        _ => (5, 2, 1, 3),
    };
    random_qp(seed * 7919, stages, nv, ne_per, ni_per)
}

fn banded(qp: &RandomQp) -> BandedQp {
    banded_with(qp, BandedQpSettings::default())
}

fn banded_with(qp: &RandomQp, settings: BandedQpSettings) -> BandedQp {
    BandedQp::new(
        qp.n,
        qp.m,
        qp.ne,
        &qp.p.colptr,
        &qp.p.rowval,
        &qp.a.colptr,
        &qp.a.rowval,
        settings,
    )
    .expect("banded structure")
}

fn clarabel(qp: &RandomQp) -> (SolverStatus, Vec<f64>, Vec<f64>, f64) {
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .tol_gap_abs(1e-12)
        .tol_gap_rel(1e-12)
        .tol_feas(1e-12)
        .build()
        .unwrap();
    let cones = [
        SupportedConeT::ZeroConeT(qp.ne),
        SupportedConeT::NonnegativeConeT(qp.m - qp.ne),
    ];
    let mut s = DefaultSolver::new(&qp.p, &qp.q, &qp.a, &qp.b, &cones, settings).unwrap();
    s.solve();
    let sol = &s.solution;
    (sol.status, sol.x.clone(), sol.z.clone(), sol.obj_val)
}

fn objective(qp: &RandomQp, x: &[f64]) -> f64 {
    let mut px = vec![0.0; qp.n];
    sym_mul(&qp.p, x, &mut px);
    0.5 * dot(x, &px) + dot(&qp.q, x)
}

fn sym_mul(p: &CscMatrix<f64>, x: &[f64], out: &mut [f64]) {
    for c in 0..p.n {
        for k in p.colptr[c]..p.colptr[c + 1] {
            let r = p.rowval[k];
            out[r] += p.nzval[k] * x[c];
            if r != c {
                out[c] += p.nzval[k] * x[r];
            }
        }
    }
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

fn inf(v: &[f64]) -> f64 {
    v.iter().fold(0.0f64, |a, x| a.max(x.abs()))
}

/// `(stationarity, primal, complementarity, dual sign)` residuals of `(x, y)`.
fn kkt(qp: &RandomQp, x: &[f64], y: &[f64]) -> (f64, f64, f64, f64) {
    let mut r = qp.q.clone();
    sym_mul(&qp.p, x, &mut r);
    let mut ax = vec![0.0; qp.m];
    for c in 0..qp.n {
        for k in qp.a.colptr[c]..qp.a.colptr[c + 1] {
            let row = qp.a.rowval[k];
            r[c] += qp.a.nzval[k] * y[row];
            ax[row] += qp.a.nzval[k] * x[c];
        }
    }
    let mut primal = 0.0f64;
    let mut compl = 0.0f64;
    let mut sign = 0.0f64;
    for j in 0..qp.m {
        let s = qp.b[j] - ax[j];
        if j < qp.ne {
            primal = primal.max(s.abs());
        } else {
            primal = primal.max(-s);
            compl = compl.max((s * y[j]).abs());
            sign = sign.max(-y[j]);
        }
    }
    (inf(&r), primal, compl, sign)
}

#[test]
fn random_banded_qps_match_clarabel() {
    let mut solved = 0;
    let mut almost = 0;
    let (mut warm_iterations, mut cold_iterations) = (0, 0);
    for seed in 1..=20u64 {
        let qp = sized_random_qp(seed);
        let (status, xc, _, fc) = clarabel(&qp);
        assert_eq!(
            status,
            SolverStatus::Solved,
            "seed {seed}: Clarabel {status:?}"
        );
        let mut solver = banded(&qp);
        let st = solver
            .solve(&qp.p.nzval, &qp.a.nzval, &qp.q, &qp.b)
            .unwrap();
        // Degenerate QPs (half of the random inequalities are active at the feasible point)
        // may stop at the reduced tolerance; the comparisons below are the real test.
        assert!(
            matches!(st, BandedQpStatus::Solved | BandedQpStatus::AlmostSolved),
            "seed {seed}: {st:?}"
        );
        if st == BandedQpStatus::AlmostSolved {
            almost += 1;
        }
        let x = solver.x();
        let f = objective(&qp, x);
        let rel_f = (f - fc).abs() / fc.abs().max(1.0);
        assert!(
            rel_f <= 1e-8,
            "seed {seed}: f = {f}, Clarabel {fc}, relative {rel_f:e}"
        );
        let dx = x
            .iter()
            .zip(&xc)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(
            dx <= 1e-8 * inf(&xc).max(1.0),
            "seed {seed}: |x - x_clarabel| = {dx:e}"
        );
        let (stat, primal, compl, sign) = kkt(&qp, x, solver.y());
        let scale = inf(&qp.q).max(1.0);
        assert!(stat <= 1e-8 * scale, "seed {seed}: stationarity {stat:e}");
        assert!(
            primal <= 1e-9 * inf(&qp.b).max(1.0),
            "seed {seed}: primal {primal:e}"
        );
        assert!(
            compl <= 1e-8 * scale,
            "seed {seed}: complementarity {compl:e}"
        );
        assert!(
            sign <= 0.0,
            "seed {seed}: negative inequality multiplier {sign:e}"
        );
        solved += 1;
        // A second solve of the same data (the warm path: no setup) gives the same answer.
        let x1 = solver.x().to_vec();
        let st2 = solver
            .solve(&qp.p.nzval, &qp.a.nzval, &qp.q, &qp.b)
            .unwrap();
        assert_eq!(st2, st);
        assert_eq!(solver.x(), &x1[..]);
        // Warm started from the solution (multipliers raised to the floor): same answer.
        let (y1, cold) = (solver.y().to_vec(), solver.iterations());
        solver.set_start(&x1, &y1, 1e-4).unwrap();
        let st3 = solver
            .solve(&qp.p.nzval, &qp.a.nzval, &qp.q, &qp.b)
            .unwrap();
        assert!(matches!(
            st3,
            BandedQpStatus::Solved | BandedQpStatus::AlmostSolved
        ));
        let dxw = solver
            .x()
            .iter()
            .zip(&x1)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(
            dxw <= 1e-8 * inf(&x1).max(1.0),
            "seed {seed}: warm start moved x by {dxw:e}"
        );
        warm_iterations += solver.iterations();
        cold_iterations += cold;
    }
    assert_eq!(solved, 20);
    eprintln!(
        "{almost} of 20 stopped at the reduced tolerance; iterations cold {cold_iterations}, warm started at the solution {warm_iterations}"
    );
    assert!(warm_iterations < cold_iterations);
    assert!(almost <= 2, "{almost} of 20 only almost solved");
}

#[test]
fn envelope_grows_linearly_with_the_number_of_stages() {
    let sizes: Vec<usize> = [10, 20, 40, 80]
        .iter()
        .map(|&s| banded(&random_qp(3, s, 4, 3, 2)).envelope_size())
        .collect();
    let bw: Vec<usize> = [10, 20, 40, 80]
        .iter()
        .map(|&s| banded(&random_qp(3, s, 4, 3, 2)).bandwidth())
        .collect();
    // Same bandwidth for every length; the same envelope per added stage (affine in N).
    assert!(bw.windows(2).all(|w| w[0] == w[1]), "{bw:?}");
    let per_stage: Vec<usize> = [(0, 10), (1, 20), (2, 40)]
        .iter()
        .map(|&(i, added)| (sizes[i + 1] - sizes[i]) / added)
        .collect();
    assert!(per_stage.windows(2).all(|w| w[0] == w[1]), "{sizes:?}");
    assert_eq!(sizes[1] - sizes[0], 10 * per_stage[0], "{sizes:?}");
}

/// Dense Gaussian elimination with partial pivoting.
fn dense_solve(mut a: Vec<Vec<f64>>, mut b: Vec<f64>) -> Vec<f64> {
    let n = b.len();
    for k in 0..n {
        let piv = (k..n)
            .max_by(|&i, &j| a[i][k].abs().total_cmp(&a[j][k].abs()))
            .unwrap();
        a.swap(k, piv);
        b.swap(k, piv);
        for i in k + 1..n {
            let f = a[i][k] / a[k][k];
            for j in k..n {
                a[i][j] -= f * a[k][j];
            }
            b[i] -= f * b[k];
        }
    }
    let mut x = vec![0.0; n];
    for i in (0..n).rev() {
        let s: f64 = (i + 1..n).map(|j| a[i][j] * x[j]).sum();
        x[i] = (b[i] - s) / a[i][i];
    }
    x
}

#[test]
fn equality_only_qp_matches_a_dense_kkt_solve() {
    let qp = random_qp(11, 12, 3, 2, 0);
    // Keep only the equality rows (and drop the bounds): rebuild A with the first ne rows.
    let mut t = Vec::new();
    for c in 0..qp.n {
        for k in qp.a.colptr[c]..qp.a.colptr[c + 1] {
            if qp.a.rowval[k] < qp.ne {
                t.push((qp.a.rowval[k], c, qp.a.nzval[k]));
            }
        }
    }
    // Strictly convex P: add the identity.
    let mut pt = Vec::new();
    for c in 0..qp.n {
        for k in qp.p.colptr[c]..qp.p.colptr[c + 1] {
            pt.push((qp.p.rowval[k], c, qp.p.nzval[k]));
        }
        pt.push((c, c, 1.0));
    }
    let eq = RandomQp {
        n: qp.n,
        m: qp.ne,
        ne: qp.ne,
        p: csc(qp.n, qp.n, pt),
        a: csc(qp.ne, qp.n, t),
        q: qp.q.clone(),
        b: qp.b[..qp.ne].to_vec(),
    };
    let dim = eq.n + eq.ne;
    let mut k = vec![vec![0.0; dim]; dim];
    for c in 0..eq.n {
        for e in eq.p.colptr[c]..eq.p.colptr[c + 1] {
            let r = eq.p.rowval[e];
            k[r][c] += eq.p.nzval[e];
            if r != c {
                k[c][r] += eq.p.nzval[e];
            }
        }
        for e in eq.a.colptr[c]..eq.a.colptr[c + 1] {
            let r = eq.a.rowval[e];
            k[eq.n + r][c] += eq.a.nzval[e];
            k[c][eq.n + r] += eq.a.nzval[e];
        }
    }
    let mut rhs: Vec<f64> = eq.q.iter().map(|v| -v).collect();
    rhs.extend_from_slice(&eq.b);
    let dense = dense_solve(k, rhs);
    let mut solver = banded(&eq);
    let st = solver
        .solve(&eq.p.nzval, &eq.a.nzval, &eq.q, &eq.b)
        .unwrap();
    assert_eq!(st, BandedQpStatus::Solved);
    assert_eq!(solver.iterations(), 0, "an equality QP is one KKT solve");
    for (i, (a, b)) in solver.x().iter().zip(&dense[..eq.n]).enumerate() {
        assert!(
            (a - b).abs() <= 1e-10 * b.abs().max(1.0),
            "x[{i}]: {a} vs {b}"
        );
    }
    for (i, (a, b)) in solver.y().iter().zip(&dense[eq.n..]).enumerate() {
        assert!(
            (a - b).abs() <= 1e-9 * b.abs().max(1.0),
            "y[{i}]: {a} vs {b}"
        );
    }
}

#[test]
fn infeasible_qps_are_reported_as_such() {
    // x_0 = 1 and x_0 <= 0.
    let p = csc(2, 2, vec![(0, 0, 1.0), (1, 1, 1.0)]);
    let a = csc(2, 2, vec![(0, 0, 1.0), (1, 0, 1.0)]);
    let mut solver = BandedQp::new(
        2,
        2,
        1,
        &p.colptr,
        &p.rowval,
        &a.colptr,
        &a.rowval,
        BandedQpSettings::default(),
    )
    .unwrap();
    let st = solver.solve(&p.nzval, &a.nzval, &[1.0, -1.0], &[1.0, 0.0]);
    assert_eq!(st, Ok(BandedQpStatus::Infeasible));

    // A random staged QP with one inequality row contradicting an equality row.
    let mut qp = random_qp(5, 20, 4, 3, 2);
    let (status, ..) = clarabel(&qp);
    assert_eq!(status, SolverStatus::Solved);
    // The upper bound of the last variable of block 10 below its lower bound.
    let (up, lo) = (qp.ne + 10 * 4 + 2, qp.ne + 10 * 4 + 3);
    qp.b[up] = -qp.b[lo] - 1.0;
    let (status, ..) = clarabel(&qp);
    assert_eq!(status, SolverStatus::PrimalInfeasible);
    let mut solver = banded(&qp);
    let st = solver
        .solve(&qp.p.nzval, &qp.a.nzval, &qp.q, &qp.b)
        .unwrap();
    assert_eq!(st, BandedQpStatus::Infeasible);
    assert!(solver.x().iter().all(|v| v.is_finite()));
}

#[test]
fn bad_input_is_an_error() {
    let qp = random_qp(2, 6, 3, 2, 1);
    let mut solver = banded(&qp);
    assert_eq!(
        solver.solve(&qp.p.nzval, &qp.a.nzval, &qp.q[1..], &qp.b),
        Err(BandedQpError::Length {
            what: "q",
            got: qp.n - 1,
            expected: qp.n
        })
    );
    let mut b = qp.b.clone();
    b[3] = f64::NAN;
    assert_eq!(
        solver.solve(&qp.p.nzval, &qp.a.nzval, &qp.q, &b),
        Err(BandedQpError::NotFinite {
            what: "b",
            index: 3
        })
    );
    // A lower-triangle entry in P.
    let err = BandedQp::new(
        2,
        0,
        0,
        &[0, 2, 2],
        &[0, 1],
        &[0, 0, 0],
        &[],
        BandedQpSettings::default(),
    );
    assert!(matches!(
        err,
        Err(BandedQpError::Structure { what: "P", .. })
    ));
    assert!(matches!(
        BandedQp::new(
            1,
            1,
            2,
            &[0, 1],
            &[0],
            &[0, 1],
            &[0],
            BandedQpSettings::default()
        ),
        Err(BandedQpError::EqualityRows { ne: 2, m: 1 })
    ));
    // A dense P of dimension 300 is not banded.
    let n = 300;
    let mut colptr = vec![0];
    let mut rowval = Vec::new();
    for c in 0..n {
        rowval.extend(0..=c);
        colptr.push(rowval.len());
    }
    let err = BandedQp::new(
        n,
        0,
        0,
        &colptr,
        &rowval,
        &vec![0; n + 1],
        &[],
        BandedQpSettings::default(),
    );
    assert!(matches!(
        err,
        Err(BandedQpError::NotBanded { dim: 300, .. })
    ));
}

/// Solves `qp` warm started from `(x, y)`. When the solve succeeds, checks the answer against
/// Clarabel's objective `fc` and the KKT conditions and returns the largest complementarity
/// product `|s_j y_j|`; `None` when the interior point from that start fails (the caller,
/// `corridor_sqp`'s QP layer, then asks Clarabel). An accepted guess must be a solution.
fn warm_solve(qp: &RandomQp, solver: &mut BandedQp, x: &[f64], y: &[f64], fc: f64) -> Option<f64> {
    solver.set_start(x, y, 1e-6).unwrap();
    let st = solver
        .solve(&qp.p.nzval, &qp.a.nzval, &qp.q, &qp.b)
        .unwrap();
    if solver.guess_accepted() {
        assert_eq!(st, BandedQpStatus::Solved);
        assert_eq!(solver.iterations(), 1);
    }
    if !matches!(st, BandedQpStatus::Solved | BandedQpStatus::AlmostSolved) {
        return None;
    }
    let f = objective(qp, solver.x());
    assert!(
        (f - fc).abs() <= 1e-8 * fc.abs().max(1.0),
        "f = {f}, Clarabel {fc}"
    );
    let (stat, primal, compl, sign) = kkt(qp, solver.x(), solver.y());
    let scale = inf(&qp.q).max(1.0);
    assert!(stat <= 1e-8 * scale, "stationarity {stat:e}");
    assert!(primal <= 1e-9 * inf(&qp.b).max(1.0), "primal {primal:e}");
    assert!(compl <= 1e-8 * scale, "complementarity {compl:e}");
    assert!(sign <= 0.0, "negative inequality multiplier {sign:e}");
    Some(compl)
}

#[test]
fn the_active_set_guess_answers_only_at_a_kkt_point() {
    let (mut right, mut refused_wrong) = (0, 0);
    let (mut wrong_cases, mut all_held_accepted) = (0, 0);
    for seed in 1..=20u64 {
        let qp = sized_random_qp(seed);
        let (_, _, _, fc) = clarabel(&qp);
        let mut solver = banded(&qp);
        solver
            .solve(&qp.p.nzval, &qp.a.nzval, &qp.q, &qp.b)
            .unwrap();
        // A cold solve never guesses.
        assert!(!solver.guess_accepted());
        let (x, y) = (solver.x().to_vec(), solver.y().to_vec());
        // The solution's own active set (multiplier above slack): answered by the guess,
        // with complementarity products at the level of the refinement's residuals (a tenth
        // of the 1e-10 tolerance on the held rows, zero multipliers on the others) — unless
        // the QP is degenerate enough that the guess fails its test, in which case the
        // interior point answers.
        let compl = warm_solve(&qp, &mut solver, &x, &y, fc)
            .unwrap_or_else(|| panic!("seed {seed}: warm start from the solution failed"));
        if solver.guess_accepted() {
            right += 1;
            assert!(
                compl <= 1e-10 * inf(&qp.q).max(1.0),
                "seed {seed}: {compl:e}"
            );
        }
        // Wrong guesses: nothing active, at a solution where some row carries a clear
        // multiplier (the guess's point violates that row), and every inequality row active
        // (more rows than the QP can hold at equality in general). Each must be refused or
        // be a solution (checked in `warm_solve`); the first must be refused.
        let active = y[qp.ne..].iter().any(|&v| v > 1e-3);
        warm_solve(&qp, &mut solver, &x, &vec![0.0; qp.m], fc);
        if active {
            wrong_cases += 1;
            if !solver.guess_accepted() {
                refused_wrong += 1;
            }
        }
        warm_solve(&qp, &mut solver, &x, &vec![1.0; qp.m], fc);
        if solver.guess_accepted() {
            all_held_accepted += 1;
        }
    }
    eprintln!(
        "guess from the solution accepted on {right} of 20 QPs; empty guess refused on \
         {refused_wrong} of {wrong_cases}; all rows held accepted on {all_held_accepted}"
    );
    assert_eq!(refused_wrong, wrong_cases);
    assert!(
        wrong_cases >= 10,
        "only {wrong_cases} QPs with a clearly active row"
    );
    assert!(
        right >= 15,
        "guess from the solution accepted on only {right} of 20"
    );
}

#[test]
fn the_active_set_guess_can_be_switched_off() {
    let qp = sized_random_qp(1);
    let settings = BandedQpSettings {
        active_set_guess: false,
        ..BandedQpSettings::default()
    };
    let mut solver = banded_with(&qp, settings);
    solver
        .solve(&qp.p.nzval, &qp.a.nzval, &qp.q, &qp.b)
        .unwrap();
    let (x, y) = (solver.x().to_vec(), solver.y().to_vec());
    solver.set_start(&x, &y, 1e-6).unwrap();
    solver
        .solve(&qp.p.nzval, &qp.a.nzval, &qp.q, &qp.b)
        .unwrap();
    assert!(!solver.guess_accepted());
    assert!(solver.iterations() > 1);
}
