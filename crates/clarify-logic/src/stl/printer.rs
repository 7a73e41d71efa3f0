//! The one canonical, fully parenthesised form of a formula (DESIGN §3), e.g.
//! `G[0,10] ((x > 1.0) -> (F[0,3] (y < 2.0)))`.
//!
//! Every binary node and every predicate is wrapped in parentheses, a prefix operator applied to
//! anything but an atom wraps its argument, and numbers are written in Rust's shortest form that
//! reads back to the same `f64`, so `parse(&f.to_string()) == Ok(f)`. Predicate constants keep a
//! decimal point (`0.0`) so argus reads them as floats; interval bounds are written plainly.

use std::fmt::{self, Display, Formatter};

use super::ast::{CmpOp, Expr, Formula, Interval, Predicate, Prop};

impl Display for Formula {
    fn fmt(&self, f: &mut Formatter<'_>) -> fmt::Result {
        match self {
            Formula::True => write!(f, "true"),
            Formula::False => write!(f, "false"),
            Formula::Pred(p) => write!(f, "{p}"),
            Formula::Prop(p) => write!(f, "{p}"),
            Formula::Not(a) => write!(f, "!{}", Operand(a)),
            Formula::Next(a) => write!(f, "X {}", Operand(a)),
            Formula::Eventually(i, a) => write!(f, "F{} {}", Bounds(i), Operand(a)),
            Formula::Always(i, a) => write!(f, "G{} {}", Bounds(i), Operand(a)),
            Formula::And(v) => write_chain(f, v, "&"),
            Formula::Or(v) => write_chain(f, v, "|"),
            Formula::Implies(a, b) => write!(f, "({} -> {})", Operand(a), Operand(b)),
            Formula::Iff(a, b) => write!(f, "({} <-> {})", Operand(a), Operand(b)),
            Formula::Until(i, a, b) => {
                write!(f, "({} U{} {})", Operand(a), Bounds(i), Operand(b))
            }
        }
    }
}

fn write_chain(f: &mut Formatter<'_>, parts: &[Formula], op: &str) -> fmt::Result {
    write!(f, "(")?;
    for (k, p) in parts.iter().enumerate() {
        if k > 0 {
            write!(f, " {op} ")?;
        }
        write!(f, "{}", Operand(p))?;
    }
    write!(f, ")")
}

/// A subformula in operand position: prefix operators get parentheses so nothing is left to
/// precedence.
struct Operand<'a>(&'a Formula);

impl Display for Operand<'_> {
    fn fmt(&self, f: &mut Formatter<'_>) -> fmt::Result {
        match self.0 {
            Formula::Not(_) | Formula::Next(_) | Formula::Eventually(..) | Formula::Always(..) => {
                write!(f, "({})", self.0)
            }
            other => write!(f, "{other}"),
        }
    }
}

/// An interval suffix: nothing for `[0, ∞)`, else `[a,b]` with `inf` for an open end.
struct Bounds<'a>(&'a Interval);

impl Display for Bounds<'_> {
    fn fmt(&self, f: &mut Formatter<'_>) -> fmt::Result {
        if self.0.is_unbounded() {
            return Ok(());
        }
        write!(f, "[{},{}]", Plain(self.0.lo), Plain(self.0.hi))
    }
}

/// A number without a forced decimal point: `10`, `0.5`, `inf`.
struct Plain(f64);

impl Display for Plain {
    fn fmt(&self, f: &mut Formatter<'_>) -> fmt::Result {
        if self.0.is_infinite() {
            write!(f, "{}", if self.0 > 0.0 { "inf" } else { "-inf" })
        } else {
            // `Display` for f64 is the shortest decimal that reads back to the same value.
            write!(f, "{}", self.0)
        }
    }
}

impl Display for Predicate {
    fn fmt(&self, f: &mut Formatter<'_>) -> fmt::Result {
        write!(f, "({} {} {})", self.lhs, self.op, self.rhs)
    }
}

impl Display for Prop {
    fn fmt(&self, f: &mut Formatter<'_>) -> fmt::Result {
        write!(f, "{}({})", self.name, self.args.join(","))
    }
}

impl Display for CmpOp {
    fn fmt(&self, f: &mut Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            CmpOp::Lt => "<",
            CmpOp::Le => "<=",
            CmpOp::Gt => ">",
            CmpOp::Ge => ">=",
            CmpOp::Eq => "==",
            CmpOp::Ne => "!=",
        })
    }
}

impl Display for Expr {
    fn fmt(&self, f: &mut Formatter<'_>) -> fmt::Result {
        match self {
            Expr::Num(x) if x.is_infinite() => write!(f, "{}", Plain(*x)),
            // `Debug` is the shortest round-trip form that keeps a decimal point or an exponent.
            Expr::Num(x) => write!(f, "{x:?}"),
            Expr::Var(name) => f.write_str(name),
            Expr::Neg(a) => write!(f, "-({a})"),
            Expr::Add(a, b) => write!(f, "({a} + {b})"),
            Expr::Sub(a, b) => write!(f, "({a} - {b})"),
            Expr::Mul(a, b) => write!(f, "({a} * {b})"),
            Expr::Div(a, b) => write!(f, "({a} / {b})"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::arbitrary::formula;
    use super::super::parser::parse;
    use proptest::prelude::*;

    #[test]
    fn canonical_form_matches_the_design_example() {
        let f = parse("G[0,10](x>1 -> F[0,3] y<2)").unwrap();
        assert_eq!(f.to_string(), "G[0,10] ((x > 1.0) -> (F[0,3] (y < 2.0)))");
    }

    #[test]
    fn canonical_form_of_every_operator() {
        let cases = [
            ("!x>0", "!(x > 0.0)"),
            ("X reach(a)", "X reach(a)"),
            ("F G x > 0", "F (G (x > 0.0))"),
            ("a>0 U[1,inf] b>0", "((a > 0.0) U[1,inf] (b > 0.0))"),
            ("a>0 <-> !b>0", "((a > 0.0) <-> (!(b > 0.0)))"),
            ("true | false | at(l1,l2)", "(true | false | at(l1,l2))"),
            (
                "-x + -(2) * y / 3e-7 != 0",
                "((-(x) + ((-(2.0) * y) / 3e-7)) != 0.0)",
            ),
        ];
        for (src, want) in cases {
            assert_eq!(parse(src).unwrap().to_string(), want, "{src}");
        }
    }

    proptest! {
        #[test]
        fn printing_then_parsing_gives_back_the_same_formula(f in formula()) {
            let printed = f.to_string();
            let back = parse(&printed);
            prop_assert_eq!(back.as_ref(), Ok(&f), "printed as {}", printed);
        }
    }
}
