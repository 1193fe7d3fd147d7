//! The same problems with both linear solvers: MUMPS and corridor-ldl through Ipopt's MA27
//! hooks (`LinearSolver::Ldl`). Same optima, and the same iteration counts (both factorise
//! exactly and report the exact inertia, so Ipopt takes the same steps up to rounding).
#![cfg(feature = "ffi")]

mod common;

use common::{assert_hs071_optimal, Hs071, Infeasible, Rosenbrock};
use corridor_ipopt::{Hessian, IpoptSettings, IpoptSolver, LinearSolver, OptionValue};
use corridor_nlp::{kkt, Nlp, NlpSolver, Solution, SolveStatus};

/// Builds a fresh problem.
type MakeNlp = Box<dyn Fn() -> Box<dyn Nlp>>;

const BOTH: [LinearSolver; 2] = [LinearSolver::Mumps, LinearSolver::Ldl];

fn solver(ls: LinearSolver) -> IpoptSolver {
    IpoptSolver::new(IpoptSettings::default().with_linear_solver(ls)).unwrap()
}

fn solve(ls: LinearSolver, nlp: &mut dyn Nlp) -> Solution {
    solver(ls).solve(nlp, None).unwrap()
}

#[test]
fn hs071_with_either_solver_reaches_the_known_optimum() {
    for ls in BOTH {
        let mut nlp = Hs071::default();
        let s = solve(ls, &mut nlp);
        assert_hs071_optimal(&s);
        let r = kkt::residuals(&mut nlp, &s).unwrap();
        assert!(r.max() < 1e-6, "{ls:?}: KKT residuals {r:?}");
    }
}

#[test]
fn iteration_counts_match_mumps() {
    let problems: Vec<(&str, MakeNlp)> = vec![
        ("hs071", Box::new(|| Box::new(Hs071::default()))),
        ("rosenbrock", Box::new(|| Box::new(Rosenbrock::default()))),
        ("infeasible", Box::new(|| Box::new(Infeasible::default()))),
    ];
    for (name, make) in &problems {
        let m = solve(LinearSolver::Mumps, make().as_mut());
        let l = solve(LinearSolver::Ldl, make().as_mut());
        assert_eq!(m.status, l.status, "{name}");
        assert_eq!(
            m.iterations, l.iterations,
            "{name}: MUMPS vs Ldl iterations"
        );
        for (a, b) in m.x.iter().zip(&l.x) {
            assert!(
                (a - b).abs() < 1e-6 * (1.0 + a.abs()),
                "{name}: {:?} vs {:?}",
                m.x,
                l.x
            );
        }
    }
}

#[test]
fn warm_start_and_limited_memory_with_ldl() {
    let mut warm_iterations = vec![];
    for ls in BOTH {
        let mut s = solver(ls);
        let cold = s.solve(&mut Hs071::default(), None).unwrap();
        let warm = s
            .solve(&mut Hs071::starting_at(&cold.x), Some(&cold.multipliers))
            .unwrap();
        assert_hs071_optimal(&warm);
        assert!(
            warm.iterations <= 3,
            "{ls:?}: {} iterations",
            warm.iterations
        );
        warm_iterations.push(warm.iterations);
    }
    assert_eq!(
        warm_iterations[0], warm_iterations[1],
        "MUMPS vs Ldl warm iterations"
    );
    let lbfgs = IpoptSettings::default()
        .with_linear_solver(LinearSolver::Ldl)
        .with_hessian(Hessian::LimitedMemory);
    let r = IpoptSolver::new(lbfgs)
        .unwrap()
        .solve(&mut Rosenbrock::default(), None)
        .unwrap();
    assert_eq!(r.status, SolveStatus::Solved);
    assert!((r.x[0] - 1.0).abs() < 1e-6 && (r.x[1] - 1.0).abs() < 1e-6);
}

#[test]
fn ma27_options_reach_the_ldl_route() {
    // The strictest pivot threshold Ipopt allows still solves HS071.
    let settings = IpoptSettings::default()
        .with_linear_solver(LinearSolver::Ldl)
        .with_option("ma27_pivtol", OptionValue::Num(1e-4));
    let s = IpoptSolver::new(settings)
        .unwrap()
        .solve(&mut Hs071::default(), None)
        .unwrap();
    assert_hs071_optimal(&s);
    // Ignoring singularity cannot work with factors that do not exist: refused.
    assert!(IpoptSettings::default()
        .with_linear_solver(LinearSolver::Ldl)
        .with_option("ma27_ignore_singularity", OptionValue::from("yes"))
        .validate()
        .is_err());
}

#[test]
fn both_solvers_in_one_process_and_from_threads() {
    let handles: Vec<_> = (0..4)
        .map(|i| {
            std::thread::spawn(move || {
                for _ in 0..5 {
                    let s = solve(BOTH[i % 2], &mut Hs071::default());
                    assert_hs071_optimal(&s);
                }
            })
        })
        .collect();
    for h in handles {
        h.join().unwrap();
    }
}
