//! The by-definition evaluator: the test oracle for the fast semantics (DESIGN §3).
//!
//! Every node is evaluated at every sample straight from the definitions: windows by scanning
//! all later samples, until by the double max-min over witnesses. Quadratic or cubic, and
//! deliberately sharing no code with the fast evaluators beyond the AST.

use proptest::prelude::*;

use super::arbitrary::signal;
use super::ast::{CmpOp, Expr, Formula, Interval, Predicate, Prop};
use super::options::{EvalOptions, NextAtEnd, UntilSemantics};
use super::trace::Trace;

const TOL: f64 = 1e-9;

fn in_window(times: &[f64], i: usize, j: usize, iv: Interval) -> bool {
    let d = times[j] - times[i];
    j >= i && d >= iv.lo - TOL && d <= iv.hi + TOL
}

fn expr_at(e: &Expr, trace: &Trace, i: usize) -> f64 {
    match e {
        Expr::Num(c) => *c,
        Expr::Var(v) => trace.column(v).expect("oracle traces hold every signal")[i],
        Expr::Neg(a) => -expr_at(a, trace, i),
        Expr::Add(a, b) => expr_at(a, trace, i) + expr_at(b, trace, i),
        Expr::Sub(a, b) => expr_at(a, trace, i) - expr_at(b, trace, i),
        Expr::Mul(a, b) => expr_at(a, trace, i) * expr_at(b, trace, i),
        Expr::Div(a, b) => expr_at(a, trace, i) / expr_at(b, trace, i),
    }
}

/// Robustness at every sample, by definition.
pub(crate) fn robustness(f: &Formula, trace: &Trace, opts: &EvalOptions) -> Vec<f64> {
    let n = trace.len();
    let t = trace.times();
    let all = |g: &dyn Fn(usize) -> f64| (0..n).map(g).collect::<Vec<f64>>();
    match f {
        Formula::True => vec![f64::INFINITY; n],
        Formula::False => vec![f64::NEG_INFINITY; n],
        Formula::Pred(p) => all(&|i| {
            let (l, r) = (expr_at(&p.lhs, trace, i), expr_at(&p.rhs, trace, i));
            match p.op {
                CmpOp::Gt | CmpOp::Ge => l - r,
                CmpOp::Lt | CmpOp::Le => r - l,
                CmpOp::Eq => -(l - r).abs(),
                CmpOp::Ne => (l - r).abs(),
            }
        }),
        Formula::Prop(p) => trace.column(&p.key()).expect("prop column").to_vec(),
        Formula::Not(a) => robustness(a, trace, opts).iter().map(|x| -x).collect(),
        Formula::And(v) => {
            let parts: Vec<Vec<f64>> = v.iter().map(|c| robustness(c, trace, opts)).collect();
            all(&|i| parts.iter().map(|p| p[i]).fold(f64::INFINITY, f64::min))
        }
        Formula::Or(v) => {
            let parts: Vec<Vec<f64>> = v.iter().map(|c| robustness(c, trace, opts)).collect();
            all(&|i| parts.iter().map(|p| p[i]).fold(f64::NEG_INFINITY, f64::max))
        }
        Formula::Implies(a, b) => {
            let (x, y) = (robustness(a, trace, opts), robustness(b, trace, opts));
            all(&|i| (-x[i]).max(y[i]))
        }
        Formula::Iff(a, b) => {
            let (x, y) = (robustness(a, trace, opts), robustness(b, trace, opts));
            all(&|i| (-x[i]).max(y[i]).min((-y[i]).max(x[i])))
        }
        Formula::Next(a) => {
            let x = robustness(a, trace, opts);
            all(&|i| match (i + 1 < n, opts.next) {
                (true, _) => x[i + 1],
                (false, NextAtEnd::Weak) => f64::INFINITY,
                (false, NextAtEnd::Strong) => f64::NEG_INFINITY,
            })
        }
        Formula::Eventually(iv, a) => {
            let x = robustness(a, trace, opts);
            all(&|i| {
                (0..n)
                    .filter(|&j| in_window(t, i, j, *iv))
                    .map(|j| x[j])
                    .fold(f64::NEG_INFINITY, f64::max)
            })
        }
        Formula::Always(iv, a) => {
            let x = robustness(a, trace, opts);
            all(&|i| {
                (0..n)
                    .filter(|&j| in_window(t, i, j, *iv))
                    .map(|j| x[j])
                    .fold(f64::INFINITY, f64::min)
            })
        }
        Formula::Until(iv, a, b) => {
            let (phi, psi) = (robustness(a, trace, opts), robustness(b, trace, opts));
            all(&|i| {
                (0..n)
                    .filter(|&j| in_window(t, i, j, *iv))
                    .map(|j| {
                        let upto = match opts.until {
                            UntilSemantics::Closed => j + 1,
                            UntilSemantics::Strict => j,
                        };
                        let hold = (i..upto).map(|k| phi[k]).fold(f64::INFINITY, f64::min);
                        psi[j].min(hold)
                    })
                    .fold(f64::NEG_INFINITY, f64::max)
            })
        }
    }
}

/// Boolean verdicts at every sample, by definition.
pub(crate) fn satisfaction(f: &Formula, trace: &Trace, opts: &EvalOptions) -> Vec<bool> {
    let n = trace.len();
    let t = trace.times();
    let all = |g: &dyn Fn(usize) -> bool| (0..n).map(g).collect::<Vec<bool>>();
    match f {
        Formula::True => vec![true; n],
        Formula::False => vec![false; n],
        Formula::Pred(p) => all(&|i| {
            let (l, r) = (expr_at(&p.lhs, trace, i), expr_at(&p.rhs, trace, i));
            match p.op {
                CmpOp::Gt => l > r,
                CmpOp::Ge => l >= r,
                CmpOp::Lt => l < r,
                CmpOp::Le => l <= r,
                CmpOp::Eq => l == r,
                CmpOp::Ne => l != r,
            }
        }),
        Formula::Prop(p) => trace
            .column(&p.key())
            .expect("prop column")
            .iter()
            .map(|v| *v >= 0.0)
            .collect(),
        Formula::Not(a) => satisfaction(a, trace, opts).iter().map(|x| !x).collect(),
        Formula::And(v) => {
            let parts: Vec<Vec<bool>> = v.iter().map(|c| satisfaction(c, trace, opts)).collect();
            all(&|i| parts.iter().all(|p| p[i]))
        }
        Formula::Or(v) => {
            let parts: Vec<Vec<bool>> = v.iter().map(|c| satisfaction(c, trace, opts)).collect();
            all(&|i| parts.iter().any(|p| p[i]))
        }
        Formula::Implies(a, b) => {
            let (x, y) = (satisfaction(a, trace, opts), satisfaction(b, trace, opts));
            all(&|i| !x[i] || y[i])
        }
        Formula::Iff(a, b) => {
            let (x, y) = (satisfaction(a, trace, opts), satisfaction(b, trace, opts));
            all(&|i| x[i] == y[i])
        }
        Formula::Next(a) => {
            let x = satisfaction(a, trace, opts);
            all(&|i| {
                if i + 1 < n {
                    x[i + 1]
                } else {
                    opts.next == NextAtEnd::Weak
                }
            })
        }
        Formula::Eventually(iv, a) => {
            let x = satisfaction(a, trace, opts);
            all(&|i| (0..n).any(|j| in_window(t, i, j, *iv) && x[j]))
        }
        Formula::Always(iv, a) => {
            let x = satisfaction(a, trace, opts);
            all(&|i| (0..n).all(|j| !in_window(t, i, j, *iv) || x[j]))
        }
        Formula::Until(iv, a, b) => {
            let (phi, psi) = (satisfaction(a, trace, opts), satisfaction(b, trace, opts));
            all(&|i| {
                (0..n).any(|j| {
                    let upto = match opts.until {
                        UntilSemantics::Closed => j + 1,
                        UntilSemantics::Strict => j,
                    };
                    in_window(t, i, j, *iv) && psi[j] && (i..upto).all(|k| phi[k])
                })
            })
        }
    }
}

/// Small intervals in time units: integer, fractional, half-unbounded and unbounded.
fn eval_interval() -> impl Strategy<Value = Interval> {
    prop_oneof![
        (0u32..4, 0u32..5).prop_map(|(a, w)| Interval::new(f64::from(a), f64::from(a + w))),
        (0.0f64..3.0, 0.0f64..3.0).prop_map(|(a, w)| Interval::new(a, a + w)),
        (0u32..3).prop_map(|a| Interval::new(f64::from(a), f64::INFINITY)),
        Just(Interval::UNBOUNDED),
    ]
}

/// Formulas over `x`, `y`, `z_1`, `speed` and `reach(a)` with constants on a coarse grid (ties).
pub(crate) fn eval_formula() -> impl Strategy<Value = Formula> {
    let cmp = prop::sample::select(vec![
        CmpOp::Lt,
        CmpOp::Le,
        CmpOp::Gt,
        CmpOp::Ge,
        CmpOp::Eq,
        CmpOp::Ne,
    ]);
    let side = prop_oneof![
        3 => signal().prop_map(Expr::Var),
        1 => (signal(), signal()).prop_map(|(a, b)| Expr::Add(Box::new(Expr::Var(a)), Box::new(Expr::Var(b)))),
    ];
    let atom = prop_oneof![
        1 => Just(Formula::True),
        1 => Just(Formula::False),
        6 => (side, cmp, -4i32..4).prop_map(|(lhs, op, c)| Formula::Pred(Predicate { lhs, op, rhs: Expr::Num(f64::from(c) / 2.0) })),
        2 => Just(Formula::Prop(Prop::unary("reach", "a"))),
    ];
    atom.prop_recursive(4, 16, 3, |inner| {
        prop_oneof![
            inner.clone().prop_map(|a| Formula::Not(Box::new(a))),
            inner.clone().prop_map(|a| Formula::Next(Box::new(a))),
            (eval_interval(), inner.clone()).prop_map(|(i, a)| Formula::Eventually(i, Box::new(a))),
            (eval_interval(), inner.clone()).prop_map(|(i, a)| Formula::Always(i, Box::new(a))),
            prop::collection::vec(inner.clone(), 2..4).prop_map(Formula::And),
            prop::collection::vec(inner.clone(), 2..4).prop_map(Formula::Or),
            (inner.clone(), inner.clone())
                .prop_map(|(a, b)| Formula::Implies(Box::new(a), Box::new(b))),
            (inner.clone(), inner.clone())
                .prop_map(|(a, b)| Formula::Iff(Box::new(a), Box::new(b))),
            (eval_interval(), inner.clone(), inner.clone()).prop_map(|(i, a, b)| Formula::Until(
                i,
                Box::new(a),
                Box::new(b)
            )),
            (eval_interval(), inner.clone(), inner).prop_map(|(i, a, b)| Formula::Until(
                i,
                Box::new(a),
                Box::new(b)
            )),
        ]
    })
}

/// Traces of 1–24 samples with uniform or irregular time steps and values on a half-unit grid.
pub(crate) fn eval_trace() -> impl Strategy<Value = Trace> {
    (1usize..24, any::<bool>()).prop_flat_map(|(n, uniform)| {
        let gaps = if uniform {
            Just(vec![1.0; n]).boxed()
        } else {
            prop::collection::vec(prop_oneof![Just(0.5), Just(1.0), 0.05f64..2.0], n).boxed()
        };
        let col = || prop::collection::vec((-6i32..6).prop_map(|v| f64::from(v) / 2.0), n);
        (gaps, col(), col(), col(), col(), col()).prop_map(|(gaps, x, y, z, s, r)| {
            let times: Vec<f64> = gaps
                .iter()
                .scan(-gaps[0], |t, g| {
                    *t += g;
                    Some(*t)
                })
                .collect();
            Trace::new(
                times,
                vec![
                    ("x".into(), x),
                    ("y".into(), y),
                    ("z_1".into(), z),
                    ("speed".into(), s),
                    ("reach(a)".into(), r),
                ],
            )
            .expect("generated traces are well formed")
        })
    })
}

/// Any combination of the three evaluation options, with the end of trace truncated.
pub(crate) fn eval_options() -> impl Strategy<Value = EvalOptions> {
    (any::<bool>(), any::<bool>()).prop_map(|(strict_until, strong_next)| EvalOptions {
        until: if strict_until {
            UntilSemantics::Strict
        } else {
            UntilSemantics::Closed
        },
        next: if strong_next {
            NextAtEnd::Strong
        } else {
            NextAtEnd::Weak
        },
        ..EvalOptions::default()
    })
}

#[cfg(test)]
mod tests {
    use super::super::{robustness_trace, satisfaction_trace};
    use super::*;

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(512))]

        #[test]
        fn fast_robustness_equals_the_definition(f in eval_formula(), tr in eval_trace(), o in eval_options()) {
            let fast = robustness_trace(&f, &tr, &o).unwrap();
            let slow = robustness(&f, &tr, &o);
            prop_assert_eq!(fast, slow, "formula {}", f);
        }

        #[test]
        fn fast_boolean_semantics_equals_the_definition(f in eval_formula(), tr in eval_trace(), o in eval_options()) {
            let fast = satisfaction_trace(&f, &tr, &o).unwrap();
            let slow = satisfaction(&f, &tr, &o);
            prop_assert_eq!(fast, slow, "formula {}", f);
        }

        #[test]
        fn the_sign_of_robustness_agrees_with_the_verdict_when_nonzero(f in eval_formula(), tr in eval_trace(), o in eval_options()) {
            let rho = robustness_trace(&f, &tr, &o).unwrap();
            let sat = satisfaction_trace(&f, &tr, &o).unwrap();
            for (r, s) in rho.iter().zip(&sat) {
                if *r > 0.0 { prop_assert!(*s, "ρ = {} > 0 but violated: {}", r, f); }
                if *r < 0.0 { prop_assert!(!*s, "ρ = {} < 0 but satisfied: {}", r, f); }
            }
        }
    }
}
