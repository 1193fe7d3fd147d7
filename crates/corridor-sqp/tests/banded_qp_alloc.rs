//! The banded QP solver does not allocate after setup: the shared per-thread counting
//! allocator (`corridor_test_problems::alloc_count`) sees zero allocations on the test's
//! thread during repeated solves of a stage-structured QP with new data (same structure).

use corridor_sqp::banded::{BandedQp, BandedQpSettings, BandedQpStatus};
use corridor_test_problems::alloc_count::{
    thread_allocations as allocations, ThreadCountingAllocator,
};

#[global_allocator]
static GLOBAL: ThreadCountingAllocator = ThreadCountingAllocator;

/// A chain QP: `stages` blocks `(x_k, u_k)`, `x_{k+1} = x_k + h u_k`, `|u_k| <= 1`,
/// `x_k <= cap`, cost `sum (x_k - target)^2 + r u_k^2 + (u_k - u_{k-1})^2`.
/// `(n, m, ne, P column pointers, P rows, A column pointers, A rows)`.
type Structure = (
    usize,
    usize,
    usize,
    Vec<usize>,
    Vec<usize>,
    Vec<usize>,
    Vec<usize>,
);

fn structure(stages: usize) -> Structure {
    let n = 2 * stages;
    let ne = stages - 1;
    let m = ne + 3 * stages;
    // P upper triangle: diagonals, and (u_{k-1}, u_k).
    let (mut pc, mut pr) = (vec![0], Vec::new());
    for c in 0..n {
        if c % 2 == 1 && c >= 3 {
            pr.push(c - 2);
        }
        pr.push(c);
        pc.push(pr.len());
    }
    // A columns: x_k in dynamics rows k-1 (coef 1) and k (coef -1), cap row; u_k in
    // dynamics row k and its two bound rows.
    let (mut ac, mut ar) = (vec![0], Vec::new());
    for k in 0..stages {
        if k >= 1 {
            ar.push(k - 1);
        }
        if k + 1 < stages {
            ar.push(k);
        }
        ar.push(ne + 3 * k);
        ac.push(ar.len());
        if k + 1 < stages {
            ar.push(k);
        }
        ar.push(ne + 3 * k + 1);
        ar.push(ne + 3 * k + 2);
        ac.push(ar.len());
    }
    (n, m, ne, pc, pr, ac, ar)
}

fn values(
    stages: usize,
    shift: f64,
    pc: &[usize],
    pr: &[usize],
    ac: &[usize],
    ar: &[usize],
) -> (Vec<f64>, Vec<f64>, Vec<f64>, Vec<f64>) {
    let n = 2 * stages;
    let ne = stages - 1;
    let mut p = vec![0.0; pr.len()];
    for c in 0..n {
        for k in pc[c]..pc[c + 1] {
            p[k] = if pr[k] == c {
                if c % 2 == 0 {
                    2.0
                } else {
                    2.0 * 0.1 + 4.0
                }
            } else {
                -2.0
            };
        }
    }
    let mut a = vec![0.0; ar.len()];
    for c in 0..n {
        for k in ac[c]..ac[c + 1] {
            let r = ar[k];
            a[k] = if r < ne {
                if c % 2 == 0 {
                    if r + 1 == c / 2 {
                        1.0
                    } else {
                        -1.0
                    }
                } else {
                    -0.5
                }
            } else if (r - ne) % 3 == 2 {
                -1.0
            } else {
                1.0
            };
        }
    }
    let q: Vec<f64> = (0..n)
        .map(|c| {
            if c % 2 == 0 {
                -2.0 * (3.0 + shift)
            } else {
                0.0
            }
        })
        .collect();
    let mut b = vec![0.0; ne + 3 * stages];
    for k in 0..stages {
        b[ne + 3 * k] = 2.5 + 0.1 * shift;
        b[ne + 3 * k + 1] = 1.0;
        b[ne + 3 * k + 2] = 1.0;
    }
    (p, a, q, b)
}

#[test]
fn solves_after_setup_do_not_allocate() {
    let stages = 40;
    let (n, m, ne, pc, pr, ac, ar) = structure(stages);
    let mut solver =
        BandedQp::new(n, m, ne, &pc, &pr, &ac, &ar, BandedQpSettings::default()).expect("banded");
    // The counter sees the setup's allocations (it is installed).
    assert!(allocations() > 0);
    let data: Vec<_> = (0..3)
        .map(|i| values(stages, 0.3 * i as f64, &pc, &pr, &ac, &ar))
        .collect();
    let (p, a, q, b) = &data[0];
    assert_eq!(solver.solve(p, a, q, b), Ok(BandedQpStatus::Solved));
    let before = allocations();
    let mut statuses = [BandedQpStatus::NumericalError; 3];
    for (st, (p, a, q, b)) in statuses.iter_mut().zip(&data) {
        *st = solver
            .solve(p, a, q, b)
            .unwrap_or(BandedQpStatus::NumericalError);
    }
    let after = allocations();
    assert_eq!(statuses, [BandedQpStatus::Solved; 3]);
    assert!(
        solver.iterations() > 0,
        "the inequalities must make it iterate"
    );
    assert_eq!(after - before, 0, "allocations during warm solves");
}
