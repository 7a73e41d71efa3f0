//! Values of the atoms over a whole trace: arithmetic expressions, predicate robustness
//! (DESIGN §3: `e1 > e2` ↦ e1 − e2, `==` ↦ −|e1 − e2|, ...) and proposition columns.

use super::ast::{CmpOp, Expr, Predicate, Prop};
use super::options::EvalError;
use super::trace::Trace;

/// An expression's value at every sample, vectorised node by node.
pub(crate) fn expr_values(e: &Expr, trace: &Trace) -> Result<Vec<f64>, EvalError> {
    let n = trace.len();
    Ok(match e {
        Expr::Num(c) => vec![*c; n],
        Expr::Var(name) => trace
            .column(name)
            .ok_or_else(|| EvalError::missing(name, trace))?
            .to_vec(),
        Expr::Neg(a) => {
            let mut v = expr_values(a, trace)?;
            v.iter_mut().for_each(|x| *x = -*x);
            v
        }
        Expr::Add(a, b) => zip(a, b, trace, |x, y| x + y)?,
        Expr::Sub(a, b) => zip(a, b, trace, |x, y| x - y)?,
        Expr::Mul(a, b) => zip(a, b, trace, |x, y| x * y)?,
        Expr::Div(a, b) => zip(a, b, trace, |x, y| x / y)?,
    })
}

fn zip(
    a: &Expr,
    b: &Expr,
    trace: &Trace,
    op: impl Fn(f64, f64) -> f64,
) -> Result<Vec<f64>, EvalError> {
    let mut l = expr_values(a, trace)?;
    // A constant right operand (the usual `x < 0.5`) needs no vector of its own.
    if let Expr::Num(c) = b {
        l.iter_mut().for_each(|x| *x = op(*x, *c));
        return Ok(l);
    }
    let r = expr_values(b, trace)?;
    l.iter_mut().zip(&r).for_each(|(x, y)| *x = op(*x, *y));
    Ok(l)
}

/// The robustness of one comparison of two values.
#[inline]
pub(crate) fn compare(op: CmpOp, l: f64, r: f64) -> f64 {
    match op {
        CmpOp::Gt | CmpOp::Ge => l - r,
        CmpOp::Lt | CmpOp::Le => r - l,
        CmpOp::Eq => -(l - r).abs(),
        CmpOp::Ne => (l - r).abs(),
    }
}

/// The Boolean verdict of one comparison (strict operators are strict: ρ = 0 does not decide).
#[inline]
pub(crate) fn holds(op: CmpOp, l: f64, r: f64) -> bool {
    match op {
        CmpOp::Gt => l > r,
        CmpOp::Ge => l >= r,
        CmpOp::Lt => l < r,
        CmpOp::Le => l <= r,
        CmpOp::Eq => l == r,
        CmpOp::Ne => l != r,
    }
}

/// Both sides of a predicate at every sample.
pub(crate) fn predicate_sides(
    p: &Predicate,
    trace: &Trace,
) -> Result<(Vec<f64>, Vec<f64>), EvalError> {
    let l = expr_values(&p.lhs, trace)?;
    let r = match &p.rhs {
        Expr::Num(c) => vec![*c; trace.len()],
        e => expr_values(e, trace)?,
    };
    Ok((l, r))
}

/// A predicate's robustness at every sample.
pub(crate) fn predicate_robustness(p: &Predicate, trace: &Trace) -> Result<Vec<f64>, EvalError> {
    let mut l = expr_values(&p.lhs, trace)?;
    if let Expr::Num(c) = p.rhs {
        l.iter_mut().for_each(|x| *x = compare(p.op, *x, c));
    } else {
        let r = expr_values(&p.rhs, trace)?;
        l.iter_mut()
            .zip(&r)
            .for_each(|(x, y)| *x = compare(p.op, *x, *y));
    }
    Ok(l)
}

/// A proposition's column, whose values are its robustness at each sample.
pub(crate) fn proposition_column<'t>(p: &Prop, trace: &'t Trace) -> Result<&'t [f64], EvalError> {
    let key = p.key();
    trace
        .column(&key)
        .ok_or_else(|| EvalError::missing(&key, trace))
}
