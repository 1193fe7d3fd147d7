//! corridor-ldl against nalgebra's dense symmetric eigen-decomposition and LU: residuals,
//! inertia, singular matrices, MA27 triplet semantics and bad input.

use corridor_ldl::{FactorView, Inertia, Ldl, LdlError, Settings};
use nalgebra::{DMatrix, DVector};

/// xorshift64*: a seeded generator, so every failure is reproducible.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }
    fn unif(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unif()
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
}

/// Triplets (lower triangle, as Ipopt passes them) of a random KKT matrix `[H Jᵀ; J −C]`.
struct Kkt {
    n: usize,
    rows: Vec<u32>,
    cols: Vec<u32>,
    vals: Vec<f64>,
}

fn random_kkt(rng: &mut Rng, nx: usize, m: usize, indefinite: bool, with_c: bool) -> Kkt {
    let n = nx + m;
    let (mut rows, mut cols, mut vals) = (vec![], vec![], vec![]);
    let mut push = |r: usize, c: usize, v: f64| {
        rows.push(r as u32);
        cols.push(c as u32);
        vals.push(v);
    };
    for i in 0..nx {
        let d = if indefinite {
            rng.range(-2.0, 4.0)
        } else {
            rng.range(1.0, 4.0)
        };
        push(i, i, d);
        for j in 0..i {
            if rng.unif() < 0.15 {
                push(i, j, rng.range(-0.5, 0.5));
            }
        }
    }
    for c in 0..m {
        let r = nx + c;
        // At least one entry per constraint row, on a distinct variable (full row rank likely).
        push(
            r,
            c % nx,
            rng.range(0.5, 2.0) * if rng.unif() < 0.5 { -1.0 } else { 1.0 },
        );
        for j in 0..nx {
            if j != c % nx && rng.unif() < 0.2 {
                push(r, j, rng.range(-1.0, 1.0));
            }
        }
        // The C block's diagonal is in the pattern, as in Ipopt, usually with value 0.
        push(r, r, if with_c { -rng.range(0.0, 1e-3) } else { 0.0 });
    }
    Kkt {
        n,
        rows,
        cols,
        vals,
    }
}

fn dense(k: &Kkt) -> DMatrix<f64> {
    let mut a = DMatrix::zeros(k.n, k.n);
    for ((&r, &c), &v) in k.rows.iter().zip(&k.cols).zip(&k.vals) {
        a[(r as usize, c as usize)] += v;
        if r != c {
            a[(c as usize, r as usize)] += v;
        }
    }
    a
}

/// Inertia from the eigenvalues, and the smallest |eigenvalue| relative to the largest.
fn eigen_inertia(a: &DMatrix<f64>) -> (Inertia, f64) {
    let eig = a.clone().symmetric_eigen();
    let ev = eig.eigenvalues;
    let big = ev.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let small = ev.iter().fold(f64::INFINITY, |m, v| m.min(v.abs()));
    let inertia = Inertia {
        positive: ev.iter().filter(|&&v| v > 0.0).count(),
        negative: ev.iter().filter(|&&v| v < 0.0).count(),
    };
    (inertia, small / big)
}

fn check_solution(a: &DMatrix<f64>, b: &DVector<f64>, x: &[f64], what: &str) {
    let x = DVector::from_column_slice(x);
    let r = a * &x - b;
    let scale = a.amax() * x.amax() + b.amax();
    let rel = r.amax() / scale;
    assert!(rel < 1e-12, "{what}: relative residual {rel:e}");
}

#[test]
fn random_kkt_matrices_match_the_dense_reference() {
    let mut rng = Rng(0x5eed_1234_abcd_0001);
    let mut checked = 0;
    let mut pairs = 0;
    for trial in 0..300 {
        let nx = 2 + rng.below(30);
        let m = rng.below(nx + 1);
        let k = random_kkt(&mut rng, nx, m, trial % 2 == 1, trial % 3 == 2);
        let a = dense(&k);
        let (want, cond) = eigen_inertia(&a);
        let mut ldl = Ldl::new(k.n, &k.rows, &k.cols, &k.vals, Settings::default()).unwrap();
        let got = ldl.factor(&k.vals);
        if cond < 1e-8 {
            // Numerically singular: either answer is acceptable, but a success must be right.
            if got.is_err() {
                continue;
            }
        }
        let got = got.unwrap_or_else(|e| panic!("trial {trial} (cond {cond:e}): {e}"));
        assert_eq!(got, want, "trial {trial}: inertia");
        pairs += ldl.num_pairs();
        let b = DVector::from_fn(k.n, |_, _| rng.range(-1.0, 1.0));
        let mut x: Vec<f64> = b.iter().copied().collect();
        ldl.solve(&mut x).unwrap();
        check_solution(&a, &b, &x, &format!("trial {trial}"));
        checked += 1;
    }
    assert!(checked > 250, "only {checked} matrices checked");
    assert!(pairs > 100, "only {pairs} 2x2 pivots used");
}

#[test]
fn refactorisation_with_new_values_reuses_or_reorders() {
    let mut rng = Rng(77);
    let k = random_kkt(&mut rng, 20, 8, true, false);
    let mut ldl = Ldl::new(k.n, &k.rows, &k.cols, &k.vals, Settings::default()).unwrap();
    for round in 0..10 {
        // New values, same pattern; C = 0 stays (so the pairing stays acceptable).
        let vals: Vec<f64> = k
            .vals
            .iter()
            .zip(k.rows.iter().zip(&k.cols))
            .map(|(&v, (&r, &c))| {
                if r == c && r >= 20 {
                    0.0
                } else {
                    v * rng.range(0.5, 1.5)
                }
            })
            .collect();
        let kk = Kkt {
            vals: vals.clone(),
            n: k.n,
            rows: k.rows.clone(),
            cols: k.cols.clone(),
        };
        let a = dense(&kk);
        let (want, cond) = eigen_inertia(&a);
        assert!(cond > 1e-10);
        assert_eq!(ldl.factor(&vals).unwrap(), want, "round {round}");
        let mut x = vec![1.0; k.n];
        ldl.solve(&mut x).unwrap();
        check_solution(&a, &DVector::from_element(k.n, 1.0), &x, "refactor");
    }
    assert_eq!(ldl.analyses(), 1, "same zero pattern: the ordering is kept");
    // A variable's Hessian diagonal that becomes zero makes the pairing unacceptable.
    let mut vals = k.vals.clone();
    for ((v, &r), &c) in vals.iter_mut().zip(&k.rows).zip(&k.cols) {
        if r == c && r < 20 {
            *v = 0.0;
        }
    }
    let kk = Kkt {
        vals: vals.clone(),
        n: k.n,
        rows: k.rows.clone(),
        cols: k.cols.clone(),
    };
    let (want, cond) = eigen_inertia(&dense(&kk));
    match ldl.factor(&vals) {
        Ok(got) => assert_eq!(got, want),
        Err(LdlError::Singular { .. }) => assert!(cond < 1e-6, "cond {cond:e}"),
        Err(e) => panic!("{e}"),
    }
    assert_eq!(
        ldl.analyses(),
        2,
        "new zero diagonals: paired and ordered again"
    );
}

#[test]
fn swap_blocks_and_pure_saddle_points() {
    // [[0, 1], [1, 0]] (eigenvalues ±1), given as its lower triangle.
    let mut ldl = Ldl::new(2, &[1], &[0], &[1.0], Settings::default()).unwrap();
    assert_eq!(
        ldl.factor(&[1.0]).unwrap(),
        Inertia {
            positive: 1,
            negative: 1
        }
    );
    let mut b = vec![2.0, 3.0];
    ldl.solve(&mut b).unwrap();
    assert_eq!(b, vec![3.0, 2.0]);
    // Block diagonal of three swaps and a negative 1x1: inertia (3, 4).
    let rows = [1, 3, 5, 6];
    let cols = [0, 2, 4, 6];
    let vals = [2.0, -1.0, 0.5, -3.0];
    let mut ldl = Ldl::new(7, &rows, &cols, &vals, Settings::default()).unwrap();
    assert_eq!(ldl.num_pairs(), 3);
    assert_eq!(
        ldl.factor(&vals).unwrap(),
        Inertia {
            positive: 3,
            negative: 4
        }
    );
}

#[test]
fn singular_matrices_are_reported() {
    // Two identical constraint rows: [[1,0,1,1],[0,1,1,1],[1,1,0,0],[1,1,0,0]].
    let rows = [0, 1, 2, 2, 3, 3, 2, 3];
    let cols = [0, 1, 0, 1, 0, 1, 2, 3];
    let vals = [1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 0.0, 0.0];
    let mut ldl = Ldl::new(4, &rows, &cols, &vals, Settings::default()).unwrap();
    assert!(matches!(ldl.factor(&vals), Err(LdlError::Singular { .. })));
    assert_eq!(ldl.solve(&mut [0.0; 4]), Err(LdlError::NotFactored));
    // A zero row.
    let mut ldl = Ldl::new(
        3,
        &[0, 1, 2],
        &[0, 1, 2],
        &[1.0, 0.0, 2.0],
        Settings::default(),
    )
    .unwrap();
    assert!(matches!(
        ldl.factor(&[1.0, 0.0, 2.0]),
        Err(LdlError::Singular { .. })
    ));
    // Rank one in a 2x2 with nonzero diagonal: [[1, 2], [2, 4]].
    let mut ldl = Ldl::new(
        2,
        &[0, 1, 1],
        &[0, 0, 1],
        &[1.0, 2.0, 4.0],
        Settings::default(),
    )
    .unwrap();
    assert!(matches!(
        ldl.factor(&[1.0, 2.0, 4.0]),
        Err(LdlError::Singular { .. })
    ));
}

#[test]
fn pivot_tolerance_rejects_growth() {
    // [[1e-6, 1], [1, 1]]: the 1x1 pivot 1e-6 gives L = 1e6.
    let (rows, cols, vals) = ([0, 1, 1], [0, 0, 1], [1e-6, 1.0, 1.0]);
    let mut loose = Ldl::new(2, &rows, &cols, &vals, Settings::default()).unwrap();
    assert_eq!(
        loose.factor(&vals).unwrap(),
        Inertia {
            positive: 1,
            negative: 1
        }
    );
    let tight = Settings::default().with_pivot_tolerance(1e-4);
    let mut ldl = Ldl::new(2, &rows, &cols, &vals, tight).unwrap();
    assert!(matches!(ldl.factor(&vals), Err(LdlError::Singular { .. })));
}

#[test]
fn duplicates_and_both_triangles_are_summed() {
    let mut rng = Rng(4242);
    let k = random_kkt(&mut rng, 12, 5, true, false);
    // Split every value into two triplets; give half of the off-diagonal ones transposed.
    let (mut rows, mut cols, mut vals) = (vec![], vec![], vec![]);
    for (t, ((&r, &c), &v)) in k.rows.iter().zip(&k.cols).zip(&k.vals).enumerate() {
        let w = rng.range(-1.0, 2.0);
        rows.push(r);
        cols.push(c);
        vals.push(w * v);
        if t % 2 == 0 {
            rows.push(c);
            cols.push(r);
        } else {
            rows.push(r);
            cols.push(c);
        }
        vals.push((1.0 - w) * v);
    }
    let a = dense(&k);
    let (want, _) = eigen_inertia(&a);
    let mut ldl = Ldl::new(k.n, &rows, &cols, &vals, Settings::default()).unwrap();
    assert_eq!(ldl.nnz_a(), {
        let mut plain = Ldl::new(k.n, &k.rows, &k.cols, &k.vals, Settings::default()).unwrap();
        plain.factor(&k.vals).unwrap();
        plain.nnz_a()
    });
    assert_eq!(ldl.factor(&vals).unwrap(), want);
    let mut x = vec![1.0; k.n];
    ldl.solve(&mut x).unwrap();
    check_solution(&a, &DVector::from_element(k.n, 1.0), &x, "duplicates");
}

#[test]
fn bad_input_is_a_typed_error() {
    let s = Settings::default();
    assert!(matches!(
        Ldl::new(2, &[0, 2], &[0, 0], &[1.0, 1.0], s),
        Err(LdlError::IndexOutOfRange {
            entry: 1,
            row: 2,
            ..
        })
    ));
    assert!(matches!(
        Ldl::new(2, &[0, 1], &[0], &[1.0, 1.0], s),
        Err(LdlError::LengthMismatch { .. })
    ));
    assert!(matches!(
        Ldl::new(2, &[0, 1], &[0, 1], &[1.0, f64::NAN], s),
        Err(LdlError::NotFinite { entry: 1, .. })
    ));
    let mut ldl = Ldl::new(2, &[0, 1], &[0, 1], &[1.0, 1.0], s).unwrap();
    assert!(matches!(
        ldl.factor(&[1.0, f64::INFINITY]),
        Err(LdlError::NotFinite { entry: 1, .. })
    ));
    assert!(matches!(
        ldl.factor(&[1.0]),
        Err(LdlError::LengthMismatch { .. })
    ));
    assert!(matches!(
        Ldl::with_order(2, &[0, 1], &[0, 1], &[0, 0], &[0, 1], s),
        Err(LdlError::BadPermutation { .. })
    ));
    assert!(matches!(
        Ldl::with_order(2, &[0, 1], &[0, 1], &[0, 1], &[1, 1], s),
        Err(LdlError::BadPairing { .. })
    ));
    ldl.factor(&[1.0, 1.0]).unwrap();
    assert!(matches!(
        ldl.solve(&mut [1.0; 3]),
        Err(LdlError::LengthMismatch { .. })
    ));
    assert!(matches!(
        FactorView::from_flat(&[1, 2, 3], &[]),
        Err(LdlError::BadStorage(_))
    ));
}

#[test]
fn flat_storage_round_trip_solves_the_same() {
    let mut rng = Rng(99);
    let k = random_kkt(&mut rng, 25, 10, true, false);
    let mut ldl = Ldl::new(k.n, &k.rows, &k.cols, &k.vals, Settings::default()).unwrap();
    ldl.factor(&k.vals).unwrap();
    let (ni, nr) = ldl.flat_len();
    let mut ints = vec![0u32; ni + 7];
    let mut reals = vec![0.0; nr + 3];
    assert!(ldl.export(&mut ints[..ni - 1], &mut reals).is_err());
    ldl.export(&mut ints, &mut reals).unwrap();
    let view = FactorView::from_flat(&ints, &reals).unwrap();
    let b: Vec<f64> = (0..k.n).map(|i| (i as f64).sin()).collect();
    let (mut x1, mut x2) = (b.clone(), b.clone());
    ldl.solve(&mut x1).unwrap();
    let mut work = vec![0.0; view.work_len()];
    view.solve(&mut x2, &mut work).unwrap();
    assert_eq!(x1, x2);
    check_solution(&dense(&k), &DVector::from_column_slice(&b), &x2, "flat");
    ints[0] = 0;
    assert!(FactorView::from_flat(&ints, &reals).is_err());
}

#[test]
fn badly_scaled_kkt_matrices_keep_inertia_and_small_backward_error() {
    let mut rng = Rng(0xbad5_ca1e);
    for trial in 0..60 {
        let nx = 5 + rng.below(20);
        let m = rng.below(nx);
        let k = random_kkt(&mut rng, nx, m, trial % 2 == 0, false);
        let (want, cond) = eigen_inertia(&dense(&k));
        if cond < 1e-6 {
            continue;
        }
        // D A D with D spanning 12 orders of magnitude: same inertia (congruence).
        let d: Vec<f64> = (0..k.n).map(|_| 10f64.powf(rng.range(-6.0, 6.0))).collect();
        let vals: Vec<f64> = k
            .rows
            .iter()
            .zip(&k.cols)
            .zip(&k.vals)
            .map(|((&r, &c), &v)| d[r as usize] * v * d[c as usize])
            .collect();
        let scaled = Kkt {
            n: k.n,
            rows: k.rows.clone(),
            cols: k.cols.clone(),
            vals: vals.clone(),
        };
        let a = dense(&scaled);
        let mut ldl = Ldl::new(k.n, &k.rows, &k.cols, &vals, Settings::default()).unwrap();
        assert_eq!(ldl.factor(&vals).unwrap(), want, "trial {trial}");
        let b: Vec<f64> = (0..k.n).map(|i| d[i] * rng.range(-1.0, 1.0)).collect();
        let mut x = b.clone();
        ldl.solve(&mut x).unwrap();
        // Componentwise backward error max_i |b - A x|_i / (|A| |x| + |b|)_i.
        let xv = DVector::from_column_slice(&x);
        let r = DVector::from_column_slice(&b) - &a * &xv;
        let den = a.abs() * xv.abs() + DVector::from_column_slice(&b).abs();
        let omega = r
            .iter()
            .zip(den.iter())
            .fold(0.0f64, |m, (r, d)| m.max(r.abs() / d));
        assert!(omega < 1e-13, "trial {trial}: backward error {omega:e}");
    }
}
