//! Property tests: random constraint expressions evaluated by the AD path give the value of
//! `Expr::evaluate` exactly, and gradients and Hessians that match finite differences.

#![allow(clippy::needless_range_loop)] // matrix code reads better with indices

mod common;

use common::{mixed_error, TOL};
use corridor_api::evaluate_postfix_with;
use corridor_api::{Expr, State};
use corridor_mpc::ad::{Dual, Dual2, Trace};
use proptest::prelude::*;

fn leaf() -> impl Strategy<Value = Expr> {
    prop_oneof![
        (-3.0f64..3.0).prop_map(Expr::Const),
        Just(Expr::x()),
        Just(Expr::y()),
        Just(Expr::psi()),
        Just(Expr::v()),
    ]
}

/// Every operator, with no care for the domain: for the value comparison (NaN included).
fn any_expr() -> impl Strategy<Value = Expr> {
    leaf().prop_recursive(5, 48, 2, |e| {
        prop_oneof![
            (e.clone(), e.clone()).prop_map(|(a, b)| a + b),
            (e.clone(), e.clone()).prop_map(|(a, b)| a - b),
            (e.clone(), e.clone()).prop_map(|(a, b)| a * b),
            (e.clone(), e.clone()).prop_map(|(a, b)| a / b),
            (e.clone(), e.clone()).prop_map(|(a, b)| a.atan2(b)),
            e.clone().prop_map(|a| -a),
            e.clone().prop_map(Expr::sqrt),
            e.clone().prop_map(Expr::sin),
            e.clone().prop_map(Expr::cos),
            e.clone().prop_map(Expr::tan),
            e.clone().prop_map(Expr::atan),
            e.clone().prop_map(Expr::exp),
            e.clone().prop_map(Expr::ln),
            e.clone().prop_map(Expr::tanh),
            (e.clone(), -3i32..5).prop_map(|(a, n)| a.powi(n)),
        ]
    })
}

/// Every operator, applied only where it is smooth (arguments of sqrt, ln, division and
/// negative powers kept >= 0.5, tan of a tanh, atan2 with a positive second argument):
/// for the derivative comparison.
fn smooth_expr() -> impl Strategy<Value = Expr> {
    let pos = |a: Expr| a.clone() * a + 0.5;
    leaf().prop_recursive(4, 32, 2, move |e| {
        prop_oneof![
            (e.clone(), e.clone()).prop_map(|(a, b)| a + b),
            (e.clone(), e.clone()).prop_map(|(a, b)| a - b),
            (e.clone(), e.clone()).prop_map(|(a, b)| a * b),
            (e.clone(), e.clone()).prop_map(move |(a, b)| a / pos(b)),
            (e.clone(), e.clone()).prop_map(move |(a, b)| a.atan2(pos(b))),
            e.clone().prop_map(|a| -a),
            e.clone().prop_map(move |a| pos(a).sqrt()),
            e.clone().prop_map(Expr::sin),
            e.clone().prop_map(Expr::cos),
            e.clone().prop_map(|a| a.tanh().tan()),
            e.clone().prop_map(Expr::atan),
            e.clone().prop_map(|a| a.tanh().exp()),
            e.clone().prop_map(move |a| pos(a).ln()),
            e.clone().prop_map(Expr::tanh),
            (e.clone(), 0i32..5).prop_map(|(a, n)| a.powi(n)),
            (e.clone(), -3i32..0).prop_map(move |(a, n)| pos(a).powi(n)),
        ]
    })
}

fn gradient(ops: &[corridor_api::PostfixOp], p: &[f64]) -> [f64; 4] {
    let d: [Dual<4>; 4] = std::array::from_fn(|i| Dual::variable(p[i], i));
    evaluate_postfix_with(ops, &d, &mut Vec::new()).unwrap().eps
}

fn value(ops: &[corridor_api::PostfixOp], p: &[f64]) -> f64 {
    evaluate_postfix_with(ops, &[p[0], p[1], p[2], p[3]], &mut Vec::new()).unwrap()
}

fn same(a: f64, b: f64) -> bool {
    a == b || (a.is_nan() && b.is_nan())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(400))]

    #[test]
    fn ad_values_equal_expr_evaluate(
        e in any_expr(),
        x in -3.0f64..3.0, y in -3.0f64..3.0, psi in -3.0f64..3.0, v in -3.0f64..3.0,
    ) {
        let ops = e.postfix().unwrap();
        let z = State::new(x, y, psi, v);
        let expect = e.evaluate(&z);
        let p = [x, y, psi, v];
        prop_assert!(same(value(&ops, &p), expect));
        let d: [Dual<4>; 4] = std::array::from_fn(|i| Dual::variable(p[i], i));
        prop_assert!(same(evaluate_postfix_with(&ops, &d, &mut Vec::new()).unwrap().re, expect));
        let d2: [Dual2<4>; 4] = std::array::from_fn(|i| Dual2::variable(p[i], i));
        prop_assert!(same(evaluate_postfix_with(&ops, &d2, &mut Vec::new()).unwrap().re, expect));
    }

    #[test]
    fn ad_gradient_and_hessian_match_finite_differences(
        e in smooth_expr(),
        x in -2.0f64..2.0, y in -2.0f64..2.0, psi in -2.0f64..2.0, v in -2.0f64..2.0,
    ) {
        let ops = e.postfix().unwrap();
        let p = [x, y, psi, v];
        prop_assume!(value(&ops, &p).abs() < 1e6);
        let d2: [Dual2<4>; 4] = std::array::from_fn(|i| Dual2::variable(p[i], i));
        let h = evaluate_postfix_with(&ops, &d2, &mut Vec::new()).unwrap();
        let g = gradient(&ops, &p);
        let t: [Trace<4>; 4] = std::array::from_fn(Trace::variable);
        let structure = evaluate_postfix_with(&ops, &t, &mut Vec::new()).unwrap();
        let mut col = [0.0; 1];
        let mut hcol = [0.0; 4];
        for j in 0..4 {
            common::fd_column(&p, j, 1, |q, out| out[0] = value(&ops, q), &mut col);
            prop_assert!(mixed_error(g[j], col[0]) <= TOL, "d/d{j}: {} vs {}", g[j], col[0]);
            prop_assert!(mixed_error(h.grad[j], g[j]) <= 1e-14);
            if g[j] != 0.0 {
                prop_assert!(structure.depends_on(j), "structure misses input {j}");
            }
            common::fd_column(&p, j, 4, |q, out| out.copy_from_slice(&gradient(&ops, q)), &mut hcol);
            for r in 0..4 {
                let ad = h.hessian(r, j);
                prop_assert!(mixed_error(ad, hcol[r]) <= TOL, "d2/d{r}d{j}: {ad} vs {}", hcol[r]);
                if ad != 0.0 {
                    prop_assert!(structure.hessian_has(r, j), "structure misses ({r}, {j})");
                }
            }
        }
    }
}
