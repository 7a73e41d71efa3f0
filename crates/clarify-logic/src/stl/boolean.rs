//! Boolean semantics, evaluated on its own (DESIGN §3: ρ = 0 does not decide a verdict).
//!
//! A predicate holds by its comparison (`x > 0` is false at x = 0, `x >= 0` true); a grounded
//! proposition holds where its robustness column is ≥ 0 (DESIGN §1: a plan is verified when
//! robustness ≥ 0). Windows count true samples with prefix sums, so every operator is O(n).

use super::ast::{Formula, Interval};
use super::atoms::{holds, predicate_sides, proposition_column};
use super::options::{
    EvalError, EvalOptions, NextAtEnd, UntilSemantics, check_covered, covered_len, sample_index,
};
use super::trace::Trace;
use super::window::windows;

/// Whether `f` holds at the first sample.
pub fn satisfied(f: &Formula, trace: &Trace, opts: &EvalOptions) -> Result<bool, EvalError> {
    check_covered(f, trace, opts, 0)?;
    Ok(verdicts(f, trace, opts)?[0])
}

/// Whether `f` holds at time `at`, which must be a sample time (within 1e-9).
pub fn satisfied_at(
    f: &Formula,
    trace: &Trace,
    at: f64,
    opts: &EvalOptions,
) -> Result<bool, EvalError> {
    let i = sample_index(trace, at)?;
    check_covered(f, trace, opts, i)?;
    Ok(verdicts(f, trace, opts)?[i])
}

/// The verdict at every sample; under `EndOfTrace::Strict`, only at the covered leading samples.
pub fn satisfaction_trace(
    f: &Formula,
    trace: &Trace,
    opts: &EvalOptions,
) -> Result<Vec<bool>, EvalError> {
    let k = covered_len(f, trace, opts)?;
    let mut v = verdicts(f, trace, opts)?;
    v.truncate(k);
    Ok(v)
}

fn verdicts(f: &Formula, trace: &Trace, opts: &EvalOptions) -> Result<Vec<bool>, EvalError> {
    let n = trace.len();
    Ok(match f {
        Formula::True => vec![true; n],
        Formula::False => vec![false; n],
        Formula::Pred(p) => {
            let (l, r) = predicate_sides(p, trace)?;
            l.iter().zip(&r).map(|(a, b)| holds(p.op, *a, *b)).collect()
        }
        Formula::Prop(p) => proposition_column(p, trace)?
            .iter()
            .map(|v| *v >= 0.0)
            .collect(),
        Formula::Not(a) => verdicts(a, trace, opts)?.into_iter().map(|b| !b).collect(),
        Formula::And(parts) => {
            let mut acc = vec![true; n];
            for p in parts {
                let v = verdicts(p, trace, opts)?;
                acc.iter_mut().zip(&v).for_each(|(x, y)| *x &= *y);
            }
            acc
        }
        Formula::Or(parts) => {
            let mut acc = vec![false; n];
            for p in parts {
                let v = verdicts(p, trace, opts)?;
                acc.iter_mut().zip(&v).for_each(|(x, y)| *x |= *y);
            }
            acc
        }
        Formula::Implies(a, b) => {
            let l = verdicts(a, trace, opts)?;
            let r = verdicts(b, trace, opts)?;
            l.iter().zip(&r).map(|(x, y)| !x || *y).collect()
        }
        Formula::Iff(a, b) => {
            let l = verdicts(a, trace, opts)?;
            let r = verdicts(b, trace, opts)?;
            l.iter().zip(&r).map(|(x, y)| x == y).collect()
        }
        Formula::Next(a) => {
            let mut v = verdicts(a, trace, opts)?;
            v.remove(0);
            v.push(opts.next == NextAtEnd::Weak);
            v
        }
        Formula::Eventually(iv, a) => {
            let v = verdicts(a, trace, opts)?;
            let count = prefix_count(&v);
            let w = windows(trace.times(), *iv);
            (0..n).map(|i| count[w.hi[i]] > count[w.lo[i]]).collect()
        }
        Formula::Always(iv, a) => {
            let v = verdicts(a, trace, opts)?;
            let count = prefix_count(&v);
            let w = windows(trace.times(), *iv);
            (0..n)
                .map(|i| count[w.hi[i]] - count[w.lo[i]] == w.hi[i] - w.lo[i])
                .collect()
        }
        Formula::Until(iv, a, b) => {
            let phi = verdicts(a, trace, opts)?;
            let psi = verdicts(b, trace, opts)?;
            until(&phi, &psi, trace.times(), *iv, opts.until)
        }
    })
}

/// `count[k]` = number of true values among the first `k`.
fn prefix_count(v: &[bool]) -> Vec<usize> {
    let mut count = Vec::with_capacity(v.len() + 1);
    count.push(0);
    for (k, b) in v.iter().enumerate() {
        count.push(count[k] + usize::from(*b));
    }
    count
}

/// `φ U ψ` holds at `i` when some witness `j ∈ W(i)` has ψ and φ holds on `[i, j]` (closed) or
/// `[i, j)` (strict), i.e. `j` is before (or, strict, at) the first sample where φ fails.
fn until(
    phi: &[bool],
    psi: &[bool],
    times: &[f64],
    iv: Interval,
    sem: UntilSemantics,
) -> Vec<bool> {
    let n = phi.len();
    let mut first_fail = vec![n; n + 1];
    for k in (0..n).rev() {
        first_fail[k] = if phi[k] { first_fail[k + 1] } else { k };
    }
    let count = prefix_count(psi);
    let w = windows(times, iv);
    (0..n)
        .map(|i| {
            let reach = match sem {
                UntilSemantics::Closed => first_fail[i],
                UntilSemantics::Strict => (first_fail[i] + 1).min(n),
            };
            let hi = w.hi[i].min(reach);
            hi > w.lo[i] && count[hi] > count[w.lo[i]]
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::super::options::EndOfTrace;
    use super::super::parser::parse;
    use super::*;

    fn sat(src: &str, tr: &Trace, opts: &EvalOptions) -> Vec<bool> {
        satisfaction_trace(&parse(src).unwrap(), tr, opts).unwrap()
    }

    #[test]
    fn strict_and_non_strict_comparisons_differ_where_robustness_is_zero() {
        let tr = Trace::uniform(1.0, vec![("x".into(), vec![0.0])]).unwrap();
        let o = EvalOptions::default();
        assert_eq!(sat("x > 0", &tr, &o), vec![false]);
        assert_eq!(sat("x >= 0", &tr, &o), vec![true]);
        assert_eq!(sat("x == 0 & !(x != 0)", &tr, &o), vec![true]);
    }

    #[test]
    fn a_proposition_holds_where_its_robustness_is_not_negative() {
        let tr = Trace::uniform(1.0, vec![("at(l1)".into(), vec![0.0, -0.5])]).unwrap();
        assert_eq!(
            sat("at(l1)", &tr, &EvalOptions::default()),
            vec![true, false]
        );
    }

    #[test]
    fn temporal_operators_and_options_in_boolean_semantics() {
        let tr = Trace::uniform(
            1.0,
            vec![
                ("x".into(), vec![1.0, 1.0, -1.0]),
                ("y".into(), vec![0.0, 0.0, 1.0]),
            ],
        )
        .unwrap();
        let o = EvalOptions::default();
        assert_eq!(sat("F[1,2] y > 0", &tr, &o), vec![true, true, false]);
        assert_eq!(sat("G[0,1] x > 0", &tr, &o), vec![true, false, false]);
        assert_eq!(sat("G[3,4] x > 0", &tr, &o), vec![true, true, true]);
        assert_eq!(sat("x > 0 U y > 0", &tr, &o), vec![false, false, false]);
        let strict_until = EvalOptions {
            until: UntilSemantics::Strict,
            ..o
        };
        assert_eq!(
            sat("x > 0 U y > 0", &tr, &strict_until),
            vec![true, true, true]
        );
        assert_eq!(sat("X x > 0", &tr, &o), vec![true, false, true]);
        let strong = EvalOptions {
            next: NextAtEnd::Strong,
            ..o
        };
        assert_eq!(sat("X x > 0", &tr, &strong), vec![true, false, false]);
        let strict_end = EvalOptions {
            end: EndOfTrace::Strict,
            ..o
        };
        assert_eq!(sat("F[0,1] y > 0", &tr, &strict_end), vec![false, true]);
        assert!(satisfied(&parse("F[0,1] y > 0").unwrap(), &tr, &o).is_ok());
        assert!(satisfied_at(&parse("y > 0").unwrap(), &tr, 2.0, &o).unwrap());
    }
}
