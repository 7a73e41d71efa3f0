//! Proptest strategies for random formulas and traces, shared by the property tests.

use proptest::prelude::*;

use super::ast::{CmpOp, Expr, Formula, Interval, Predicate, Prop};

/// A signal name from a small pool, so formulas share signals with traces.
pub(crate) fn signal() -> impl Strategy<Value = String> {
    prop::sample::select(vec!["x", "y", "z_1", "speed"]).prop_map(str::to_string)
}

/// Any finite number, from ordinary to subnormal, of either sign.
fn number() -> impl Strategy<Value = f64> {
    prop_oneof![
        (-100i32..100).prop_map(f64::from),
        prop::num::f64::NORMAL | prop::num::f64::SUBNORMAL | prop::num::f64::ZERO,
        prop::num::f64::POSITIVE.prop_filter("finite", |x| x.is_finite()),
    ]
}

/// A linear arithmetic expression over [`signal`]s.
pub(crate) fn expr() -> impl Strategy<Value = Expr> {
    let leaf = prop_oneof![number().prop_map(Expr::Num), signal().prop_map(Expr::Var)];
    leaf.prop_recursive(3, 12, 2, |inner| {
        prop_oneof![
            inner.clone().prop_map(|a| Expr::Neg(Box::new(a))),
            (inner.clone(), inner.clone()).prop_map(|(a, b)| Expr::Add(Box::new(a), Box::new(b))),
            (inner.clone(), inner.clone()).prop_map(|(a, b)| Expr::Sub(Box::new(a), Box::new(b))),
            (inner.clone(), inner.clone()).prop_map(|(a, b)| Expr::Mul(Box::new(a), Box::new(b))),
            (inner.clone(), inner).prop_map(|(a, b)| Expr::Div(Box::new(a), Box::new(b))),
        ]
    })
}

fn cmp() -> impl Strategy<Value = CmpOp> {
    prop::sample::select(vec![
        CmpOp::Lt,
        CmpOp::Le,
        CmpOp::Gt,
        CmpOp::Ge,
        CmpOp::Eq,
        CmpOp::Ne,
    ])
}

/// An interval `[a,b]`, `[a,∞)` or `[0,∞)`, with bounds that need not be integers.
fn interval() -> impl Strategy<Value = Interval> {
    prop_oneof![
        (0u32..20, 0u32..20).prop_map(|(a, w)| Interval::new(f64::from(a), f64::from(a + w))),
        (0.0f64..1e6, 0.0f64..1e6).prop_map(|(a, w)| Interval::new(a, a + w)),
        (0u32..5).prop_map(|a| Interval::new(f64::from(a), f64::INFINITY)),
        Just(Interval::UNBOUNDED),
    ]
}

fn proposition() -> impl Strategy<Value = Prop> {
    (
        prop::sample::select(vec!["reach", "avoid", "at"]),
        prop::collection::vec(
            prop::sample::select(vec!["orange_cube", "l1", "b2", "7"]),
            1..3,
        ),
    )
        .prop_map(|(name, args)| Prop {
            name: name.to_string(),
            args: args.into_iter().map(str::to_string).collect(),
        })
}

/// Any formula of the AST, with atoms `true`, `false`, predicates and propositions.
pub(crate) fn formula() -> impl Strategy<Value = Formula> {
    let atom = prop_oneof![
        Just(Formula::True),
        Just(Formula::False),
        (expr(), cmp(), expr()).prop_map(|(lhs, op, rhs)| Formula::Pred(Predicate {
            lhs,
            op,
            rhs
        })),
        proposition().prop_map(Formula::Prop),
    ];
    atom.prop_recursive(4, 24, 3, |inner| {
        prop_oneof![
            inner.clone().prop_map(|a| Formula::Not(Box::new(a))),
            inner.clone().prop_map(|a| Formula::Next(Box::new(a))),
            (interval(), inner.clone()).prop_map(|(i, a)| Formula::Eventually(i, Box::new(a))),
            (interval(), inner.clone()).prop_map(|(i, a)| Formula::Always(i, Box::new(a))),
            prop::collection::vec(inner.clone(), 2..4).prop_map(Formula::And),
            prop::collection::vec(inner.clone(), 2..4).prop_map(Formula::Or),
            (inner.clone(), inner.clone())
                .prop_map(|(a, b)| Formula::Implies(Box::new(a), Box::new(b))),
            (inner.clone(), inner.clone())
                .prop_map(|(a, b)| Formula::Iff(Box::new(a), Box::new(b))),
            (interval(), inner.clone(), inner).prop_map(|(i, a, b)| Formula::Until(
                i,
                Box::new(a),
                Box::new(b)
            )),
        ]
    })
}
