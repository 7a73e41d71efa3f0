//! Exact quantitative semantics (DESIGN §3): bottom-up, one whole robustness trace per node.
//!
//! Every operator is linear in the trace length: pointwise Boolean operators, the monotone wedge
//! for bounded `F`/`G`, suffix recurrences for unbounded ones, and [`super::until`] for `U`.

use super::ast::Formula;
use super::atoms::{predicate_robustness, proposition_column};
use super::options::{EvalError, EvalOptions, NextAtEnd, check_covered, covered_len, sample_index};
use super::trace::Trace;
use super::until::until_robustness;
use super::window::{Extremum, sliding, suffix, windows};

/// Robustness of `f` at the first sample.
pub fn robustness(f: &Formula, trace: &Trace, opts: &EvalOptions) -> Result<f64, EvalError> {
    check_covered(f, trace, opts, 0)?;
    Ok(whole(f, trace, opts)?[0])
}

/// Robustness of `f` at time `at`, which must be a sample time (within 1e-9).
pub fn robustness_at(
    f: &Formula,
    trace: &Trace,
    at: f64,
    opts: &EvalOptions,
) -> Result<f64, EvalError> {
    let i = sample_index(trace, at)?;
    check_covered(f, trace, opts, i)?;
    Ok(whole(f, trace, opts)?[i])
}

/// Robustness of `f` at every sample; under `EndOfTrace::Strict`, only at the leading samples
/// whose horizon the trace covers.
pub fn robustness_trace(
    f: &Formula,
    trace: &Trace,
    opts: &EvalOptions,
) -> Result<Vec<f64>, EvalError> {
    let k = covered_len(f, trace, opts)?;
    let mut v = whole(f, trace, opts)?;
    v.truncate(k);
    Ok(v)
}

/// Robustness at every sample, windows clipped to the trace.
fn whole(f: &Formula, trace: &Trace, opts: &EvalOptions) -> Result<Vec<f64>, EvalError> {
    let n = trace.len();
    Ok(match f {
        Formula::True => vec![f64::INFINITY; n],
        Formula::False => vec![f64::NEG_INFINITY; n],
        Formula::Pred(p) => predicate_robustness(p, trace)?,
        Formula::Prop(p) => proposition_column(p, trace)?.to_vec(),
        Formula::Not(a) => {
            let mut v = whole(a, trace, opts)?;
            v.iter_mut().for_each(|x| *x = -*x);
            v
        }
        Formula::And(parts) => fold(parts, trace, opts, f64::INFINITY, f64::min)?,
        Formula::Or(parts) => fold(parts, trace, opts, f64::NEG_INFINITY, f64::max)?,
        Formula::Implies(a, b) => {
            let mut l = whole(a, trace, opts)?;
            let r = whole(b, trace, opts)?;
            l.iter_mut().zip(&r).for_each(|(x, y)| *x = (-*x).max(*y));
            l
        }
        Formula::Iff(a, b) => {
            let mut l = whole(a, trace, opts)?;
            let r = whole(b, trace, opts)?;
            l.iter_mut()
                .zip(&r)
                .for_each(|(x, y)| *x = (-*x).max(*y).min((-*y).max(*x)));
            l
        }
        Formula::Next(a) => {
            let mut v = whole(a, trace, opts)?;
            v.remove(0);
            v.push(match opts.next {
                NextAtEnd::Weak => f64::INFINITY,
                NextAtEnd::Strong => f64::NEG_INFINITY,
            });
            v
        }
        Formula::Eventually(iv, a) => temporal(&whole(a, trace, opts)?, trace, *iv, Extremum::Max),
        Formula::Always(iv, a) => temporal(&whole(a, trace, opts)?, trace, *iv, Extremum::Min),
        Formula::Until(iv, a, b) => {
            let phi = whole(a, trace, opts)?;
            let psi = whole(b, trace, opts)?;
            until_robustness(&phi, &psi, trace.times(), *iv, opts.until)
        }
    })
}

fn fold(
    parts: &[Formula],
    trace: &Trace,
    opts: &EvalOptions,
    identity: f64,
    op: fn(f64, f64) -> f64,
) -> Result<Vec<f64>, EvalError> {
    let Some((first, rest)) = parts.split_first() else {
        return Ok(vec![identity; trace.len()]);
    };
    let mut acc = whole(first, trace, opts)?;
    for p in rest {
        let v = whole(p, trace, opts)?;
        acc.iter_mut().zip(&v).for_each(|(x, y)| *x = op(*x, *y));
    }
    Ok(acc)
}

/// `F`/`G` over a window: the wedge when bounded, a suffix scan when unbounded.
fn temporal(v: &[f64], trace: &Trace, iv: super::ast::Interval, ext: Extremum) -> Vec<f64> {
    let w = windows(trace.times(), iv);
    if iv.hi.is_infinite() {
        suffix(v, &w.lo, ext)
    } else {
        sliding(v, &w, ext)
    }
}

#[cfg(test)]
mod tests {
    use super::super::options::{EndOfTrace, UntilSemantics};
    use super::super::parser::parse;
    use super::*;

    const INF: f64 = f64::INFINITY;

    fn trace(x: &[f64], y: &[f64]) -> Trace {
        Trace::uniform(
            1.0,
            vec![("x".into(), x.to_vec()), ("y".into(), y.to_vec())],
        )
        .unwrap()
    }

    fn rho(src: &str, tr: &Trace, opts: &EvalOptions) -> Vec<f64> {
        robustness_trace(&parse(src).unwrap(), tr, opts).unwrap()
    }

    fn rho0(src: &str, tr: &Trace) -> Vec<f64> {
        rho(src, tr, &EvalOptions::default())
    }

    #[test]
    fn predicates_follow_the_comparison_definitions() {
        let tr = trace(&[3.0], &[1.0]);
        assert_eq!(rho0("x > y", &tr), vec![2.0]);
        assert_eq!(rho0("x >= y", &tr), vec![2.0]);
        assert_eq!(rho0("x < y", &tr), vec![-2.0]);
        assert_eq!(rho0("x <= y + 1", &tr), vec![-1.0]);
        assert_eq!(rho0("x == y", &tr), vec![-2.0]);
        assert_eq!(rho0("x != y", &tr), vec![2.0]);
        assert_eq!(rho0("2 * x - y / 2 > 0", &tr), vec![5.5]);
    }

    #[test]
    fn true_false_and_the_boolean_connectives() {
        let tr = trace(&[3.0], &[1.0]);
        assert_eq!(rho0("true", &tr), vec![INF]);
        assert_eq!(rho0("false", &tr), vec![-INF]);
        assert_eq!(rho0("!(x > 0)", &tr), vec![-3.0]);
        assert_eq!(rho0("x > 0 & y > 0 & x > 2", &tr), vec![1.0]);
        assert_eq!(rho0("x < 0 | y < 0", &tr), vec![-1.0]);
        assert_eq!(rho0("x > 0 -> y > 2", &tr), vec![-1.0]);
        assert_eq!(rho0("x < 0 -> y > 2", &tr), vec![3.0]);
        assert_eq!(rho0("x > 0 <-> y > 0", &tr), vec![1.0]);
        assert_eq!(rho0("x > 0 <-> y < 0", &tr), vec![-1.0]);
    }

    #[test]
    fn propositions_read_the_column_of_their_key() {
        let tr = Trace::uniform(1.0, vec![("reach(cube,bin)".into(), vec![-1.0, 0.25])]).unwrap();
        assert_eq!(rho0("F reach(cube, bin)", &tr), vec![0.25, 0.25]);
    }

    #[test]
    fn next_at_the_last_sample_is_weak_by_default_and_strong_on_request() {
        let tr = trace(&[1.0, 2.0], &[0.0, 0.0]);
        assert_eq!(rho0("X x > 0", &tr), vec![2.0, INF]);
        let strong = EvalOptions {
            next: NextAtEnd::Strong,
            ..EvalOptions::default()
        };
        assert_eq!(rho("X x > 0", &tr, &strong), vec![2.0, -INF]);
    }

    #[test]
    fn eventually_and_always_take_max_and_min_over_the_window() {
        let tr = trace(&[1.0, -2.0, 3.0, 0.0], &[0.0; 4]);
        assert_eq!(rho0("F[0,1] x > 0", &tr), vec![1.0, 3.0, 3.0, 0.0]);
        assert_eq!(rho0("G[0,1] x > 0", &tr), vec![-2.0, -2.0, 0.0, 0.0]);
        assert_eq!(rho0("F x > 0", &tr), vec![3.0, 3.0, 3.0, 0.0]);
        assert_eq!(rho0("G[1,inf] x > 0", &tr), vec![-2.0, 0.0, 0.0, INF]);
    }

    #[test]
    fn empty_windows_give_minus_infinity_for_f_and_u_and_plus_infinity_for_g() {
        let tr = trace(&[1.0, 2.0], &[1.0, 2.0]);
        assert_eq!(rho0("F[2,3] x > 0", &tr), vec![-INF, -INF]);
        assert_eq!(rho0("G[2,3] x > 0", &tr), vec![INF, INF]);
        assert_eq!(rho0("x > 0 U[5,6] y > 0", &tr), vec![-INF, -INF]);
        // A window between two samples of an irregular trace is empty too.
        let gap = Trace::new(vec![0.0, 3.0], vec![("x".into(), vec![1.0, 1.0])]).unwrap();
        assert_eq!(rho0("F[1,2] x > 0", &gap), vec![-INF, -INF]);
    }

    #[test]
    fn until_closed_counts_phi_at_switch_time_and_strict_does_not() {
        // φ = x > 0 fails exactly where ψ = y > 0 first holds.
        let tr = trace(&[2.0, -1.0, 5.0], &[-3.0, 4.0, -1.0]);
        assert_eq!(rho0("x > 0 U[0,2] y > 0", &tr), vec![-1.0, -1.0, -1.0]);
        let strict = EvalOptions {
            until: UntilSemantics::Strict,
            ..EvalOptions::default()
        };
        assert_eq!(
            rho("x > 0 U[0,2] y > 0", &tr, &strict),
            vec![2.0, 4.0, -1.0]
        );
        assert_eq!(rho("x > 0 U y > 0", &tr, &strict), vec![2.0, 4.0, -1.0]);
        assert_eq!(rho0("x > 0 U y > 0", &tr), vec![-1.0, -1.0, -1.0]);
    }

    #[test]
    fn until_with_a_late_window_needs_phi_before_it() {
        let tr = trace(&[1.0, -0.5, 2.0, 2.0], &[-1.0, -1.0, 3.0, -1.0]);
        assert_eq!(
            rho0("x > 0 U[2,3] y > 0", &tr),
            vec![-0.5, -1.0, -INF, -INF]
        );
    }

    #[test]
    fn strict_end_of_trace_rejects_short_traces_and_trims_the_trace() {
        let tr = trace(&[1.0, 2.0, 3.0], &[0.0; 3]);
        let strict = EvalOptions {
            end: EndOfTrace::Strict,
            ..EvalOptions::default()
        };
        assert_eq!(rho("G[0,1] x > 0", &tr, &strict), vec![1.0, 2.0]);
        let f = parse("F[0,5] x > 0").unwrap();
        let e = robustness(&f, &tr, &strict).unwrap_err();
        assert!(matches!(e, EvalError::HorizonNotCovered { .. }), "{e}");
        let e = robustness_at(&parse("G[0,1] x > 0").unwrap(), &tr, 2.0, &strict).unwrap_err();
        assert!(matches!(e, EvalError::HorizonNotCovered { .. }), "{e}");
    }

    #[test]
    fn robustness_at_requires_a_sample_time() {
        let tr = trace(&[1.0, 2.0, 3.0], &[0.0; 3]);
        let f = parse("x > 0").unwrap();
        let o = EvalOptions::default();
        assert_eq!(robustness_at(&f, &tr, 2.0, &o).unwrap(), 3.0);
        let e = robustness_at(&f, &tr, 1.5, &o).unwrap_err();
        assert!(matches!(e, EvalError::NotASampleTime { .. }), "{e}");
    }

    #[test]
    fn a_missing_signal_is_named_in_the_error() {
        let tr = trace(&[1.0], &[1.0]);
        let e = robustness(&parse("G (z > 0)").unwrap(), &tr, &EvalOptions::default());
        let msg = e.unwrap_err().to_string();
        assert!(msg.contains("`z`") && msg.contains("x, y"), "{msg}");
    }
}
