//! LTL parsers: the infix syntax of DESIGN §3 and Spot's prefix notation (`& F a F b`, with
//! `i` for implication and `e` for equivalence), which Lang2LTL data uses.
//!
//! Infix precedence, loosest first: `<->`, `->` (right-associative), `|`, `&`, the binary
//! temporal operators `U R W M` (right-associative), then the unary `! X F G`.

use thiserror::Error;

use super::ast::Ltl;
use super::lexer::{Token, TokenKind, tokenize};

/// Why LTL text did not parse, and where.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
#[error("line {line}, column {column}: expected {expected}, found {found}")]
pub struct LtlParseError {
    /// 1-based line of the offending token.
    pub line: usize,
    /// 1-based column of the offending token.
    pub column: usize,
    /// What the parser was looking for.
    pub expected: String,
    /// What it found instead.
    pub found: String,
}

impl LtlParseError {
    /// An error at a position.
    pub fn new(
        line: usize,
        column: usize,
        expected: impl Into<String>,
        found: impl Into<String>,
    ) -> Self {
        LtlParseError {
            line,
            column,
            expected: expected.into(),
            found: found.into(),
        }
    }
}

/// Parses LTL text, infix or Spot prefix notation; when both fail, the error is the one that
/// got furthest into the text.
pub fn parse(text: &str) -> Result<Ltl, LtlParseError> {
    let tokens = tokenize(text)?;
    let infix = Parser::new(&tokens, text).infix_formula();
    match infix {
        Ok(f) => Ok(f),
        Err(infix_err) => match Parser::new(&tokens, text).prefix_formula() {
            Ok(f) => Ok(f),
            Err(prefix_err) => {
                let further =
                    (prefix_err.line, prefix_err.column) > (infix_err.line, infix_err.column);
                Err(if further && starts_prefix(&tokens) {
                    prefix_err
                } else {
                    infix_err
                })
            }
        },
    }
}

/// Parses the infix syntax only.
pub fn parse_infix(text: &str) -> Result<Ltl, LtlParseError> {
    Parser::new(&tokenize(text)?, text).infix_formula()
}

/// Parses Spot's prefix notation only (`U ! b a`, `i a b`, `e a b`).
pub fn parse_prefix(text: &str) -> Result<Ltl, LtlParseError> {
    Parser::new(&tokenize(text)?, text).prefix_formula()
}

/// True when the text opens with something only prefix notation can open with.
fn starts_prefix(tokens: &[Token]) -> bool {
    tokens.iter().find(|t| !is_unary(&t.kind)).is_some_and(|t| {
        is_binary(&t.kind) || matches!(&t.kind, TokenKind::Ident(n) if n == "i" || n == "e")
    })
}

fn is_unary(kind: &TokenKind) -> bool {
    matches!(
        kind,
        TokenKind::Not | TokenKind::Next | TokenKind::Finally | TokenKind::Globally
    )
}

fn is_binary(kind: &TokenKind) -> bool {
    matches!(
        kind,
        TokenKind::And
            | TokenKind::Or
            | TokenKind::Implies
            | TokenKind::Iff
            | TokenKind::Until
            | TokenKind::Release
            | TokenKind::WeakUntil
            | TokenKind::StrongRelease
    )
}

/// Applies a unary operator token.
fn unary(kind: &TokenKind, a: Ltl) -> Ltl {
    match kind {
        TokenKind::Not => Ltl::not(a),
        TokenKind::Next => Ltl::Next(Box::new(a)),
        TokenKind::Finally => Ltl::finally(a),
        _ => Ltl::globally(a),
    }
}

/// Applies a binary operator token; `a M b` is desugared to `b U (a & b)`.
fn binary(kind: &TokenKind, a: Ltl, b: Ltl) -> Ltl {
    match kind {
        TokenKind::And => Ltl::and(a, b),
        TokenKind::Or => Ltl::or(a, b),
        TokenKind::Implies => Ltl::Implies(Box::new(a), Box::new(b)),
        TokenKind::Iff => Ltl::Iff(Box::new(a), Box::new(b)),
        TokenKind::Until => Ltl::until(a, b),
        TokenKind::Release => Ltl::Release(Box::new(a), Box::new(b)),
        TokenKind::WeakUntil => Ltl::WeakUntil(Box::new(a), Box::new(b)),
        _ => Ltl::until(b.clone(), Ltl::and(a, b)),
    }
}

struct Parser<'a> {
    tokens: &'a [Token],
    pos: usize,
    /// Where the end of input sits, for "found end of input" errors.
    end: (usize, usize),
}

impl<'a> Parser<'a> {
    fn new(tokens: &'a [Token], text: &str) -> Self {
        let line = text.lines().count().max(1);
        let column = text.lines().last().map_or(0, |l| l.chars().count()) + 1;
        Parser {
            tokens,
            pos: 0,
            end: (line, column),
        }
    }

    fn peek(&self) -> Option<&'a TokenKind> {
        self.tokens.get(self.pos).map(|t| &t.kind)
    }

    fn error(&self, expected: &str) -> LtlParseError {
        match self.tokens.get(self.pos) {
            Some(t) => LtlParseError::new(t.line, t.column, expected, t.kind.describe()),
            None => LtlParseError::new(self.end.0, self.end.1, expected, "end of input"),
        }
    }

    fn finish(&self, f: Ltl) -> Result<Ltl, LtlParseError> {
        if self.pos < self.tokens.len() {
            Err(self.error("an operator or end of input"))
        } else {
            Ok(f)
        }
    }

    fn infix_formula(mut self) -> Result<Ltl, LtlParseError> {
        let f = self.iff()?;
        self.finish(f)
    }

    fn iff(&mut self) -> Result<Ltl, LtlParseError> {
        let mut a = self.implies()?;
        while self.peek() == Some(&TokenKind::Iff) {
            self.pos += 1;
            let b = self.implies()?;
            a = Ltl::Iff(Box::new(a), Box::new(b));
        }
        Ok(a)
    }

    fn implies(&mut self) -> Result<Ltl, LtlParseError> {
        let a = self.or()?;
        if self.peek() == Some(&TokenKind::Implies) {
            self.pos += 1;
            let b = self.implies()?;
            return Ok(Ltl::Implies(Box::new(a), Box::new(b)));
        }
        Ok(a)
    }

    fn or(&mut self) -> Result<Ltl, LtlParseError> {
        let mut a = self.and()?;
        while self.peek() == Some(&TokenKind::Or) {
            self.pos += 1;
            a = Ltl::or(a, self.and()?);
        }
        Ok(a)
    }

    fn and(&mut self) -> Result<Ltl, LtlParseError> {
        let mut a = self.temporal()?;
        while self.peek() == Some(&TokenKind::And) {
            self.pos += 1;
            a = Ltl::and(a, self.temporal()?);
        }
        Ok(a)
    }

    fn temporal(&mut self) -> Result<Ltl, LtlParseError> {
        let a = self.unary()?;
        match self.peek() {
            Some(
                kind @ (TokenKind::Until
                | TokenKind::Release
                | TokenKind::WeakUntil
                | TokenKind::StrongRelease),
            ) => {
                self.pos += 1;
                let b = self.temporal()?;
                Ok(binary(kind, a, b))
            }
            _ => Ok(a),
        }
    }

    fn unary(&mut self) -> Result<Ltl, LtlParseError> {
        match self.peek() {
            Some(kind) if is_unary(kind) => {
                self.pos += 1;
                let a = self.unary()?;
                Ok(unary(kind, a))
            }
            _ => self.atom(),
        }
    }

    fn atom(&mut self) -> Result<Ltl, LtlParseError> {
        let f = match self.peek() {
            Some(TokenKind::True) => Ltl::True,
            Some(TokenKind::False) => Ltl::False,
            Some(TokenKind::Ident(name)) => Ltl::Prop(name.clone()),
            Some(TokenKind::LParen) => {
                self.pos += 1;
                let f = self.iff()?;
                if self.peek() != Some(&TokenKind::RParen) {
                    return Err(self.error("`)`"));
                }
                f
            }
            _ => return Err(self.error("a formula")),
        };
        self.pos += 1;
        Ok(f)
    }

    fn prefix_formula(mut self) -> Result<Ltl, LtlParseError> {
        let f = self.prefix()?;
        self.finish(f)
    }

    fn prefix(&mut self) -> Result<Ltl, LtlParseError> {
        let Some(kind) = self.peek() else {
            return Err(self.error("a formula"));
        };
        let binary_kind = match kind {
            TokenKind::Ident(n) if n == "i" => Some(TokenKind::Implies),
            TokenKind::Ident(n) if n == "e" => Some(TokenKind::Iff),
            k if is_binary(k) => Some(k.clone()),
            _ => None,
        };
        if let Some(op) = binary_kind {
            self.pos += 1;
            let a = self.prefix()?;
            let b = self.prefix()?;
            return Ok(binary(&op, a, b));
        }
        if is_unary(kind) {
            self.pos += 1;
            let a = self.prefix()?;
            return Ok(unary(kind, a));
        }
        if *kind == TokenKind::LParen {
            self.pos += 1;
            let f = self.prefix()?;
            if self.peek() != Some(&TokenKind::RParen) {
                return Err(self.error("`)`"));
            }
            self.pos += 1;
            return Ok(f);
        }
        self.atom()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p(s: &str) -> Ltl {
        Ltl::prop(s)
    }

    #[test]
    fn and_binds_tighter_than_or_and_until_tighter_than_and() {
        assert_eq!(
            parse("a U b & c | d").expect("parses"),
            Ltl::or(Ltl::and(Ltl::until(p("a"), p("b")), p("c")), p("d"))
        );
    }

    #[test]
    fn implication_and_until_are_right_associative() {
        assert_eq!(
            parse("a -> b -> c").expect("parses"),
            Ltl::Implies(
                Box::new(p("a")),
                Box::new(Ltl::Implies(Box::new(p("b")), Box::new(p("c"))))
            )
        );
        assert_eq!(
            parse("a U b U c").expect("parses"),
            Ltl::until(p("a"), Ltl::until(p("b"), p("c")))
        );
    }

    #[test]
    fn unary_operators_bind_tightest() {
        assert_eq!(
            parse("F a & G !b").expect("parses"),
            Ltl::and(Ltl::finally(p("a")), Ltl::globally(Ltl::not(p("b"))))
        );
        assert_eq!(
            parse("[] <> a").expect("parses"),
            Ltl::globally(Ltl::finally(p("a")))
        );
    }

    #[test]
    fn word_spellings_parse_like_symbols() {
        assert_eq!(
            parse("always (not a or eventually b) and next c until d").expect("parses"),
            parse("G (!a | F b) & X c U d").expect("parses")
        );
        assert_eq!(
            parse("a release b").expect("parses"),
            Ltl::Release(Box::new(p("a")), Box::new(p("b")))
        );
    }

    #[test]
    fn spot_prefix_notation_parses_lang2ltl_patterns() {
        assert_eq!(
            parse("& F a F b").expect("parses"),
            Ltl::and(Ltl::finally(p("a")), Ltl::finally(p("b")))
        );
        assert_eq!(
            parse("& U ! b a F b").expect("parses"),
            Ltl::and(Ltl::until(Ltl::not(p("b")), p("a")), Ltl::finally(p("b")))
        );
        assert_eq!(
            parse("i a e b c").expect("parses"),
            Ltl::Implies(
                Box::new(p("a")),
                Box::new(Ltl::Iff(Box::new(p("b")), Box::new(p("c"))))
            )
        );
    }

    #[test]
    fn strong_release_is_desugared_to_until() {
        assert_eq!(
            parse("a M b").expect("parses"),
            Ltl::until(p("b"), Ltl::and(p("a"), p("b")))
        );
    }

    #[test]
    fn a_missing_operand_is_reported_at_end_of_input() {
        let e = parse("F (a &").expect_err("incomplete");
        assert_eq!((e.line, e.column), (1, 7));
        assert_eq!(e.found, "end of input");
    }

    #[test]
    fn an_unclosed_parenthesis_names_the_expected_token() {
        let e = parse("(a & b c").expect_err("unclosed");
        assert_eq!((e.line, e.column, e.expected.as_str()), (1, 8, "`)`"));
    }

    #[test]
    fn a_bad_prefix_formula_reports_the_prefix_error() {
        let e = parse("& F a").expect_err("one operand short");
        assert_eq!(e.found, "end of input");
    }

    #[test]
    fn keywords_are_not_propositions() {
        assert!(parse("U").is_err());
        assert!(parse("a & F").is_err());
    }
}
