//! Fuzzing the API's validation with proptest: corridor samples, constraint expressions
//! (with non-finite constants, every operator, any nesting) and raw postfix programs. Nothing
//! panics, validation accepts exactly what it documents, errors name the step, the index and
//! the value, and what validates evaluates consistently.
//!
//! Bounded here (a few thousand cases in total, about a second in release); a longer run:
//! `PROPTEST_CASES=200000 cargo test --release -p corridor-api --test fuzz_validation`.

use corridor_api::{
    evaluate_postfix, ApiError, BinaryOp, Constraint, CorridorSample, Expr, ExprError, PostfixOp,
    State, StateVar, UnaryOp, MAX_EXPR_DEPTH,
};
use proptest::prelude::*;

/// Cases per property: `PROPTEST_CASES` when set, else `default`.
fn cases(default: u32) -> ProptestConfig {
    let n = std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default);
    ProptestConfig::with_cases(n)
}

/// Any `f64`, with the awkward ones (NaN, ±inf, ±0, tiny, huge) often.
fn any_number() -> impl Strategy<Value = f64> {
    prop_oneof![
        3 => -10.0f64..10.0,
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(f64::NEG_INFINITY),
        1 => Just(0.0),
        1 => Just(-0.0),
        1 => Just(f64::MIN_POSITIVE),
        1 => Just(f64::MAX),
        1 => Just(-f64::MAX),
        1 => any::<f64>(),
    ]
}

fn var() -> impl Strategy<Value = StateVar> {
    prop_oneof![
        Just(StateVar::X),
        Just(StateVar::Y),
        Just(StateVar::Psi),
        Just(StateVar::V)
    ]
}

fn unary() -> impl Strategy<Value = UnaryOp> {
    prop_oneof![
        Just(UnaryOp::Neg),
        Just(UnaryOp::Sqrt),
        Just(UnaryOp::Sin),
        Just(UnaryOp::Cos),
        Just(UnaryOp::Tan),
        Just(UnaryOp::Atan),
        Just(UnaryOp::Exp),
        Just(UnaryOp::Ln),
        Just(UnaryOp::Tanh),
    ]
}

fn binary() -> impl Strategy<Value = BinaryOp> {
    prop_oneof![
        Just(BinaryOp::Add),
        Just(BinaryOp::Sub),
        Just(BinaryOp::Mul),
        Just(BinaryOp::Div),
        Just(BinaryOp::Atan2),
    ]
}

/// Expressions with any constants (non-finite ones included) and every operator.
fn any_expr() -> impl Strategy<Value = Expr> {
    let leaf = prop_oneof![
        any_number().prop_map(Expr::Const),
        var().prop_map(Expr::Var)
    ];
    leaf.prop_recursive(6, 64, 2, |e| {
        prop_oneof![
            (unary(), e.clone()).prop_map(|(f, a)| Expr::Unary(f, Box::new(a))),
            (binary(), e.clone(), e.clone()).prop_map(|(f, a, b)| Expr::Binary(
                f,
                Box::new(a),
                Box::new(b)
            )),
            (e, -4i32..6).prop_map(|(a, n)| Expr::Powi(Box::new(a), n)),
        ]
    })
}

fn constants(e: &Expr, out: &mut Vec<f64>) {
    match e {
        Expr::Const(c) => out.push(*c),
        Expr::Var(_) => {}
        Expr::Unary(_, a) | Expr::Powi(a, _) => constants(a, out),
        Expr::Binary(_, a, b) => {
            constants(a, out);
            constants(b, out);
        }
    }
}

/// The value by direct recursion on the tree (the reference for the postfix evaluation).
fn reference(e: &Expr, z: &State) -> f64 {
    match e {
        Expr::Const(c) => *c,
        Expr::Var(v) => v.of(z),
        Expr::Unary(f, a) => f.apply(reference(a, z)),
        Expr::Powi(a, n) => reference(a, z).powi(*n),
        Expr::Binary(f, a, b) => f.apply(reference(a, z), reference(b, z)),
    }
}

fn any_op() -> impl Strategy<Value = PostfixOp> {
    prop_oneof![
        any_number().prop_map(PostfixOp::Const),
        var().prop_map(PostfixOp::Var),
        unary().prop_map(PostfixOp::Unary),
        binary().prop_map(PostfixOp::Binary),
        any::<i32>().prop_map(PostfixOp::Powi),
    ]
}

fn same(a: f64, b: f64) -> bool {
    a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan())
}

proptest! {
    #![proptest_config(cases(1000))]

    #[test]
    fn corridor_samples_are_accepted_exactly_when_documented(
        cx in any_number(), cy in any_number(), h in any_number(),
        left in any_number(), right in any_number(), k in 0usize..100,
    ) {
        let c = CorridorSample::new(cx, cy, h, left, right);
        let ok = [cx, cy, h, left, right].iter().all(|v| v.is_finite())
            && left >= 0.0 && right >= 0.0 && left + right > 0.0;
        match c.validate(k) {
            Ok(()) => {
                prop_assert!(ok, "{c:?} accepted");
                for hp in c.boundaries() {
                    prop_assert!(!hp.ax.is_nan() && !hp.ay.is_nan() && !hp.b.is_nan());
                }
            }
            Err(e) => {
                prop_assert!(!ok, "{c:?} refused: {e}");
                let k_named = match &e {
                    ApiError::NonFiniteCorridor { k: kk, .. }
                    | ApiError::NegativeCorridorWidth { k: kk, .. }
                    | ApiError::EmptyCorridor { k: kk, .. } => *kk == k,
                    _ => false,
                };
                prop_assert!(k_named, "{e:?}");
                prop_assert!(e.to_string().contains(&format!("step {k}")), "{e}");
            }
        }
    }

    #[test]
    fn expressions_validate_exactly_when_their_constants_are_finite(
        e in any_expr(), k in 1usize..50, index in 0usize..8,
        x in any_number(), y in any_number(), psi in -4.0f64..4.0, v in -1.0f64..30.0,
    ) {
        let mut cs = Vec::new();
        constants(&e, &mut cs);
        let finite = cs.iter().all(|c| c.is_finite());
        let c = Constraint::custom(e.clone());
        let z = State::new(x, y, psi, v);
        match c.validate(k, index) {
            Ok(()) => {
                prop_assert!(finite);
                let ops = e.postfix().unwrap();
                // Postfix evaluation equals the tree's value, bit for bit.
                prop_assert!(same(evaluate_postfix(&ops, &z), reference(&e, &z)));
                prop_assert!(same(c.evaluate(&z), reference(&e, &z)));
                match c.compile_at(&z, k, index) {
                    Ok(compiled) => {
                        prop_assert_eq!(compiled, ops);
                        prop_assert!(c.evaluate(&z).is_finite());
                    }
                    Err(ApiError::Constraint { k: kk, index: ii, source: ExprError::NonFiniteValue { value, .. } }) => {
                        prop_assert!(kk == k && ii == index);
                        prop_assert!(same(value, c.evaluate(&z)) && !value.is_finite());
                    }
                    Err(other) => prop_assert!(false, "{other:?}"),
                }
            }
            Err(err) => {
                prop_assert!(!finite, "{err:?}");
                let is_constant_error = matches!(
                    &err,
                    ApiError::Constraint { k: kk, index: ii, source: ExprError::NonFiniteConstant { value } }
                        if *kk == k && *ii == index && !value.is_finite()
                );
                prop_assert!(is_constant_error, "{err:?}");
                let msg = err.to_string();
                prop_assert!(msg.contains(&format!("step {k}")) && msg.contains(&format!("constraint {index}")), "{msg}");
                prop_assert!(c.evaluate(&z).is_nan());
            }
        }
    }

    #[test]
    fn raw_postfix_programs_never_panic(
        ops in proptest::collection::vec(any_op(), 0..40),
        x in any_number(), y in any_number(),
    ) {
        // Malformed programs (stack underflow, leftovers) evaluate to NaN; none panics.
        let z = State::new(x, y, 0.1, 5.0);
        let value = evaluate_postfix(&ops, &z);
        let mut depth: i64 = 0;
        let mut underflow = false;
        for op in &ops {
            match op {
                PostfixOp::Const(_) | PostfixOp::Var(_) => depth += 1,
                PostfixOp::Unary(_) | PostfixOp::Powi(_) => underflow |= depth < 1,
                PostfixOp::Binary(_) => {
                    underflow |= depth < 2;
                    depth -= 1;
                }
            }
            if underflow {
                break;
            }
        }
        if underflow || depth != 1 {
            prop_assert!(value.is_nan(), "malformed program gave {value}");
        }
    }
}

/// Nesting past the limit is refused (not a stack overflow), for both the depth and the size.
#[test]
fn deep_and_large_expressions_are_refused() {
    let mut deep = Expr::x();
    for _ in 0..MAX_EXPR_DEPTH + 10 {
        deep = deep.sin();
    }
    assert!(matches!(
        Constraint::custom(deep).validate(3, 1),
        Err(ApiError::Constraint {
            k: 3,
            index: 1,
            source: ExprError::TooDeep { .. }
        })
    ));
    let mut wide = Expr::x();
    for _ in 0..12 {
        wide = wide.clone() + wide;
    }
    assert!(matches!(
        Constraint::custom(wide).validate(1, 0),
        Err(ApiError::Constraint {
            source: ExprError::TooLarge { .. },
            ..
        })
    ));
}
