//! Precedence parser for the STL grammar of DESIGN §3.
//!
//! Loosest to tightest: `<->` (non-associative), `->` (right), `|`, `&` (n-ary, an
//! unparenthesised chain becomes one node), `U` (right), the prefix operators, atoms. A `(` at an
//! atom is first read as a parenthesised formula and, when that is followed by an arithmetic or
//! comparison operator or fails, re-read as an arithmetic expression: `(x + 1) > 2` and
//! `(x > 1)` are both atoms.

use super::ast::{CmpOp, Expr, Formula, Interval, Predicate, Prop};
use super::lexer::{Spanned, Tok, lex};

/// Nesting deeper than this is rejected instead of overflowing the stack.
const MAX_DEPTH: usize = 200;

/// Why a formula did not parse, with the place (1-based line and column, in characters).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("line {line}, column {column}: expected {expected}, found {found}")]
pub struct ParseError {
    /// 1-based line of the offending token.
    pub line: usize,
    /// 1-based column (in characters) of the offending token.
    pub column: usize,
    /// What the parser expected there.
    pub expected: String,
    /// What it found instead.
    pub found: String,
}

impl ParseError {
    /// An error at byte offset `at` of `src`.
    pub(crate) fn at(src: &str, at: usize, expected: &str, found: String) -> Self {
        let before = &src[..at.min(src.len())];
        let line = before.matches('\n').count() + 1;
        let line_start = before.rfind('\n').map_or(0, |k| k + 1);
        let column = before[line_start..].chars().count() + 1;
        ParseError {
            line,
            column,
            expected: expected.to_string(),
            found,
        }
    }
}

/// Parses an STL formula in any of the accepted spellings (DESIGN §3).
pub fn parse(src: &str) -> Result<Formula, ParseError> {
    let toks = lex(src)?;
    let mut p = Parser {
        src,
        toks,
        pos: 0,
        depth: 0,
    };
    let f = p.formula()?;
    p.expect(Tok::End, "an operator or end of input")?;
    Ok(f)
}

/// Parses a linear arithmetic expression such as `3.1*x + 2*y` (used by tests and tools).
pub fn parse_expr(src: &str) -> Result<Expr, ParseError> {
    let toks = lex(src)?;
    let mut p = Parser {
        src,
        toks,
        pos: 0,
        depth: 0,
    };
    let e = p.expr()?;
    p.expect(Tok::End, "an arithmetic operator or end of input")?;
    Ok(e)
}

struct Parser<'a> {
    src: &'a str,
    toks: Vec<Spanned>,
    pos: usize,
    depth: usize,
}

impl Parser<'_> {
    fn peek(&self) -> &Tok {
        &self.toks[self.pos.min(self.toks.len() - 1)].tok
    }

    fn peek_at(&self, k: usize) -> &Tok {
        &self.toks[(self.pos + k).min(self.toks.len() - 1)].tok
    }

    fn bump(&mut self) -> Tok {
        let t = self.peek().clone();
        if self.pos < self.toks.len() - 1 {
            self.pos += 1;
        }
        t
    }

    fn eat(&mut self, t: &Tok) -> bool {
        if self.peek() == t {
            self.bump();
            true
        } else {
            false
        }
    }

    fn error(&self, expected: &str) -> ParseError {
        let s = &self.toks[self.pos.min(self.toks.len() - 1)];
        ParseError::at(self.src, s.at, expected, s.tok.describe())
    }

    fn expect(&mut self, t: Tok, expected: &str) -> Result<(), ParseError> {
        if self.eat(&t) {
            Ok(())
        } else {
            Err(self.error(expected))
        }
    }

    fn enter(&mut self) -> Result<(), ParseError> {
        self.depth += 1;
        if self.depth > MAX_DEPTH {
            Err(self.error("less deeply nested input"))
        } else {
            Ok(())
        }
    }

    fn formula(&mut self) -> Result<Formula, ParseError> {
        self.enter()?;
        let lhs = self.implication()?;
        let f = if self.eat(&Tok::Iff) {
            Formula::Iff(Box::new(lhs), Box::new(self.implication()?))
        } else {
            lhs
        };
        self.depth -= 1;
        Ok(f)
    }

    fn implication(&mut self) -> Result<Formula, ParseError> {
        let lhs = self.disjunction()?;
        if self.eat(&Tok::Implies) {
            self.enter()?;
            let rhs = self.implication()?;
            self.depth -= 1;
            Ok(Formula::Implies(Box::new(lhs), Box::new(rhs)))
        } else {
            Ok(lhs)
        }
    }

    fn disjunction(&mut self) -> Result<Formula, ParseError> {
        let mut parts = vec![self.conjunction()?];
        while self.eat(&Tok::Or) {
            parts.push(self.conjunction()?);
        }
        Ok(Formula::or(parts))
    }

    fn conjunction(&mut self) -> Result<Formula, ParseError> {
        let mut parts = vec![self.until()?];
        while self.eat(&Tok::And) {
            parts.push(self.until()?);
        }
        Ok(Formula::and(parts))
    }

    fn until(&mut self) -> Result<Formula, ParseError> {
        let lhs = self.unary()?;
        if self.eat(&Tok::Until) {
            let interval = self.optional_interval()?;
            self.enter()?;
            let rhs = self.until()?;
            self.depth -= 1;
            Ok(Formula::Until(interval, Box::new(lhs), Box::new(rhs)))
        } else {
            Ok(lhs)
        }
    }

    fn unary(&mut self) -> Result<Formula, ParseError> {
        self.enter()?;
        let f = match self.peek() {
            Tok::Not => {
                self.bump();
                Formula::Not(Box::new(self.unary()?))
            }
            Tok::Next => {
                self.bump();
                Formula::Next(Box::new(self.unary()?))
            }
            Tok::Always => {
                self.bump();
                let i = self.optional_interval()?;
                Formula::Always(i, Box::new(self.unary()?))
            }
            Tok::Eventually => {
                self.bump();
                let i = self.optional_interval()?;
                Formula::Eventually(i, Box::new(self.unary()?))
            }
            _ => self.atom()?,
        };
        self.depth -= 1;
        Ok(f)
    }

    fn atom(&mut self) -> Result<Formula, ParseError> {
        match self.peek().clone() {
            Tok::True => {
                self.bump();
                Ok(Formula::True)
            }
            Tok::False => {
                self.bump();
                Ok(Formula::False)
            }
            Tok::Ident(name) if *self.peek_at(1) == Tok::LParen => {
                self.bump();
                self.bump();
                self.proposition(name)
            }
            Tok::LParen => {
                let start = self.pos;
                let as_formula = self.parenthesised_formula();
                match as_formula {
                    Ok(f) if !starts_arithmetic(self.peek()) => Ok(f),
                    Ok(_) => {
                        self.pos = start;
                        self.predicate()
                    }
                    Err(formula_err) => {
                        let formula_end = self.pos;
                        self.pos = start;
                        // Report whichever reading got further: that is what the user meant.
                        self.predicate().map_err(|expr_err| {
                            if self.pos >= formula_end {
                                expr_err
                            } else {
                                formula_err
                            }
                        })
                    }
                }
            }
            _ => self.predicate(),
        }
    }

    fn parenthesised_formula(&mut self) -> Result<Formula, ParseError> {
        self.expect(Tok::LParen, "`(`")?;
        let f = self.formula()?;
        self.expect(Tok::RParen, "`)` or an operator")?;
        Ok(f)
    }

    fn proposition(&mut self, name: String) -> Result<Formula, ParseError> {
        let mut args = Vec::new();
        loop {
            match self.bump() {
                Tok::Ident(a) => args.push(a),
                Tok::Num(_, text) if !text.is_empty() => args.push(text),
                _ => {
                    self.pos -= 1;
                    return Err(self.error("a proposition argument (an object or region id)"));
                }
            }
            if !self.eat(&Tok::Comma) {
                break;
            }
        }
        self.expect(Tok::RParen, "`,` or `)` closing the proposition")?;
        Ok(Formula::Prop(Prop { name, args }))
    }

    fn predicate(&mut self) -> Result<Formula, ParseError> {
        let lhs = self.expr()?;
        let op = match self.peek() {
            Tok::Lt => CmpOp::Lt,
            Tok::Le => CmpOp::Le,
            Tok::Gt => CmpOp::Gt,
            Tok::Ge => CmpOp::Ge,
            Tok::EqEq => CmpOp::Eq,
            Tok::Ne => CmpOp::Ne,
            _ => {
                return Err(self.error(
                    "a comparison (`<`, `<=`, `>`, `>=`, `==`, `!=`) or an arithmetic operator",
                ));
            }
        };
        self.bump();
        let rhs = self.expr()?;
        Ok(Formula::Pred(Predicate { lhs, op, rhs }))
    }

    fn optional_interval(&mut self) -> Result<Interval, ParseError> {
        let close = match self.peek() {
            Tok::LBrack => Tok::RBrack,
            Tok::LBrace => Tok::RBrace,
            _ => return Ok(Interval::UNBOUNDED),
        };
        self.bump();
        let lo_at = self.pos;
        let lo = self.bound()?;
        if !(self.eat(&Tok::Comma) || self.eat(&Tok::Colon) || self.eat(&Tok::DotDot)) {
            return Err(self.error("`,` or `:` between the interval bounds"));
        }
        let hi = self.bound()?;
        let hi_end = self.pos;
        self.expect(close, "`]` closing the interval")?;
        if !lo.is_finite() || lo > hi {
            let at = self.toks[lo_at].at;
            let end = self.toks[hi_end].at;
            return Err(ParseError::at(
                self.src,
                at,
                "an interval [a,b] with 0 <= a <= b and a finite",
                format!("`[{}]`", self.src[at..end].trim()),
            ));
        }
        Ok(Interval::new(lo, hi))
    }

    fn bound(&mut self) -> Result<f64, ParseError> {
        match self.peek().clone() {
            Tok::Num(v, _) => {
                self.bump();
                Ok(v)
            }
            _ => Err(self.error("a non-negative number or `inf` as an interval bound")),
        }
    }

    fn expr(&mut self) -> Result<Expr, ParseError> {
        self.enter()?;
        let mut e = self.term()?;
        loop {
            if self.eat(&Tok::Plus) {
                e = Expr::Add(Box::new(e), Box::new(self.term()?));
            } else if self.eat(&Tok::Minus) {
                e = Expr::Sub(Box::new(e), Box::new(self.term()?));
            } else {
                break;
            }
        }
        self.depth -= 1;
        Ok(e)
    }

    fn term(&mut self) -> Result<Expr, ParseError> {
        let mut e = self.factor()?;
        loop {
            if self.eat(&Tok::Star) {
                e = Expr::Mul(Box::new(e), Box::new(self.factor()?));
            } else if self.eat(&Tok::Slash) {
                e = Expr::Div(Box::new(e), Box::new(self.factor()?));
            } else {
                break;
            }
        }
        Ok(e)
    }

    fn factor(&mut self) -> Result<Expr, ParseError> {
        self.enter()?;
        let e = match self.peek().clone() {
            Tok::Minus => {
                self.bump();
                // A minus directly before a literal is part of the literal, so `-1` is one
                // number; the printer writes negation of anything else as `-(e)`.
                if let Tok::Num(v, _) = self.peek().clone() {
                    self.bump();
                    Expr::Num(-v)
                } else {
                    Expr::Neg(Box::new(self.factor()?))
                }
            }
            Tok::Num(v, _) => {
                self.bump();
                Expr::Num(v)
            }
            Tok::Ident(name) => {
                self.bump();
                self.breach_time_index()?;
                Expr::Var(name)
            }
            Tok::LParen => {
                self.bump();
                let e = self.expr()?;
                self.expect(Tok::RParen, "`)` or an arithmetic operator")?;
                e
            }
            _ => return Err(self.error("a formula, a signal name or a number")),
        };
        self.depth -= 1;
        Ok(e)
    }

    /// Accepts Breach's `x[t]` for the signal `x` at the current time.
    fn breach_time_index(&mut self) -> Result<(), ParseError> {
        if *self.peek() == Tok::LBrack
            && *self.peek_at(1) == Tok::Ident("t".into())
            && *self.peek_at(2) == Tok::RBrack
        {
            self.pos += 3;
        }
        Ok(())
    }
}

/// Whether a token continues an arithmetic expression or a comparison after a `)`.
fn starts_arithmetic(t: &Tok) -> bool {
    matches!(
        t,
        Tok::Plus
            | Tok::Minus
            | Tok::Star
            | Tok::Slash
            | Tok::Lt
            | Tok::Le
            | Tok::Gt
            | Tok::Ge
            | Tok::EqEq
            | Tok::Ne
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn x_gt(c: f64) -> Formula {
        Formula::Pred(Predicate {
            lhs: Expr::Var("x".into()),
            op: CmpOp::Gt,
            rhs: Expr::Num(c),
        })
    }

    #[test]
    fn every_spelling_of_always_gives_the_same_formula() {
        let want = Formula::always(0.0, 2.0, x_gt(0.0));
        for s in [
            "G[0,2] (x > 0)",
            "always[0:2](x>0)",
            "alw_[0,2] x[t] > 0",
            "globally{0,2} x > 0",
            "[][0..2] (x > 0)",
            "□[0,2] x > 0",
        ] {
            assert_eq!(parse(s).unwrap(), want, "{s}");
        }
    }

    #[test]
    fn unparenthesised_chains_flatten_but_parenthesised_ones_nest() {
        let a = || x_gt(1.0);
        assert_eq!(
            parse("x > 1 & x > 1 and x > 1").unwrap(),
            Formula::And(vec![a(), a(), a()])
        );
        assert_eq!(
            parse("(x > 1 && x > 1) & x > 1").unwrap(),
            Formula::And(vec![Formula::And(vec![a(), a()]), a()])
        );
    }

    #[test]
    fn until_binds_tighter_than_and_and_implication_is_right_associative() {
        let f = parse("a > 0 U[0,1] b > 0 & c > 0 -> d > 0 -> e > 0").unwrap();
        let Formula::Implies(lhs, rhs) = f else {
            panic!("not an implication")
        };
        assert!(matches!(*lhs, Formula::And(ref v) if matches!(v[0], Formula::Until(..))));
        assert!(matches!(*rhs, Formula::Implies(..)));
    }

    #[test]
    fn parenthesised_arithmetic_is_a_predicate() {
        let f = parse("(x + 1) * 2 >= -y").unwrap();
        assert!(matches!(f, Formula::Pred(Predicate { op: CmpOp::Ge, .. })));
        let g = parse("((x > 1))").unwrap();
        assert_eq!(g, x_gt(1.0));
    }

    #[test]
    fn linear_predicates_and_propositions_parse() {
        let f = parse("3.1*x + 2*y <= 12 | reach(orange_cube) | at(a, b)").unwrap();
        let Formula::Or(parts) = f else {
            panic!("not a disjunction")
        };
        assert_eq!(parts[1], Formula::prop("reach", "orange_cube"));
        assert_eq!(
            parts[2],
            Formula::Prop(Prop {
                name: "at".into(),
                args: vec!["a".into(), "b".into()]
            })
        );
    }

    #[test]
    fn errors_name_line_column_and_what_was_expected() {
        let e = parse("G[0,2] (x >)").unwrap_err();
        assert_eq!((e.line, e.column), (1, 12));
        assert!(e.expected.contains("number"), "{e}");
        let e = parse("x > 0 &\n  & y > 0").unwrap_err();
        assert_eq!((e.line, e.column), (2, 3));
        let e = parse("F[3,1] x > 0").unwrap_err();
        assert_eq!((e.line, e.column), (1, 3));
        assert!(e.expected.contains("a <= b"), "{e}");
        let e = parse("x > 0 $").unwrap_err();
        assert_eq!(e.column, 7);
    }

    #[test]
    fn unbounded_operators_take_the_whole_future() {
        assert_eq!(
            parse("F x > 0").unwrap(),
            Formula::Eventually(Interval::UNBOUNDED, Box::new(x_gt(0.0)))
        );
        assert_eq!(
            parse("G[2,inf] x > 0").unwrap(),
            Formula::always(2.0, f64::INFINITY, x_gt(0.0))
        );
    }

    #[test]
    fn absurd_nesting_is_an_error_not_a_crash() {
        let s = format!("{}x > 0{}", "(".repeat(5000), ")".repeat(5000));
        assert!(parse(&s).is_err());
    }

    #[test]
    fn negative_literals_and_negations_are_distinct() {
        assert_eq!(parse_expr("-1").unwrap(), Expr::Num(-1.0));
        assert_eq!(
            parse_expr("-(1)").unwrap(),
            Expr::Neg(Box::new(Expr::Num(1.0)))
        );
    }
}
