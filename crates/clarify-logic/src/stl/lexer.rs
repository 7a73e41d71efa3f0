//! Tokens of the STL concrete syntax, accepting the spellings of RTAMT, argus, mstlo and banquo
//! (DESIGN §3): `G`/`always`/`[]`/`□`, `&`/`&&`/`and`/`/\`/`∧`, and so on.

use super::parser::ParseError;

/// One lexical token.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Tok {
    /// A number literal (unsigned; `inf` and `∞` included) with its source text.
    Num(f64, String),
    /// A signal, object or predicate name.
    Ident(String),
    True,
    False,
    Not,
    And,
    Or,
    Implies,
    Iff,
    Always,
    Eventually,
    Next,
    Until,
    Lt,
    Le,
    Gt,
    Ge,
    EqEq,
    Ne,
    Plus,
    Minus,
    Star,
    Slash,
    LParen,
    RParen,
    LBrack,
    RBrack,
    LBrace,
    RBrace,
    Comma,
    Colon,
    DotDot,
    /// End of input.
    End,
}

impl Tok {
    /// How the token reads in an error message.
    pub(crate) fn describe(&self) -> String {
        match self {
            Tok::Num(_, s) => format!("number `{s}`"),
            Tok::Ident(s) => format!("name `{s}`"),
            Tok::End => "end of input".into(),
            other => format!("`{}`", other.spelling()),
        }
    }

    fn spelling(&self) -> &'static str {
        match self {
            Tok::True => "true",
            Tok::False => "false",
            Tok::Not => "!",
            Tok::And => "&",
            Tok::Or => "|",
            Tok::Implies => "->",
            Tok::Iff => "<->",
            Tok::Always => "G",
            Tok::Eventually => "F",
            Tok::Next => "X",
            Tok::Until => "U",
            Tok::Lt => "<",
            Tok::Le => "<=",
            Tok::Gt => ">",
            Tok::Ge => ">=",
            Tok::EqEq => "==",
            Tok::Ne => "!=",
            Tok::Plus => "+",
            Tok::Minus => "-",
            Tok::Star => "*",
            Tok::Slash => "/",
            Tok::LParen => "(",
            Tok::RParen => ")",
            Tok::LBrack => "[",
            Tok::RBrack => "]",
            Tok::LBrace => "{",
            Tok::RBrace => "}",
            Tok::Comma => ",",
            Tok::Colon => ":",
            Tok::DotDot => "..",
            Tok::Num(..) | Tok::Ident(_) | Tok::End => "",
        }
    }
}

/// A token and the byte offset where it starts.
#[derive(Debug, Clone)]
pub(crate) struct Spanned {
    pub tok: Tok,
    pub at: usize,
}

/// Multi-character operators, longest first so that `<->` wins over `<-` and `<=`.
const SYMBOLS: &[(&str, Tok)] = &[
    ("<->", Tok::Iff),
    ("<=>", Tok::Iff),
    ("!==", Tok::Ne),
    ("&&", Tok::And),
    ("||", Tok::Or),
    ("/\\", Tok::And),
    ("\\/", Tok::Or),
    ("->", Tok::Implies),
    ("=>", Tok::Implies),
    ("<>", Tok::Eventually),
    ("[]", Tok::Always),
    ("<=", Tok::Le),
    (">=", Tok::Ge),
    ("==", Tok::EqEq),
    ("!=", Tok::Ne),
    ("..", Tok::DotDot),
    ("∧", Tok::And),
    ("∨", Tok::Or),
    ("¬", Tok::Not),
    ("□", Tok::Always),
    ("◇", Tok::Eventually),
    ("○", Tok::Next),
    ("→", Tok::Implies),
    ("↔", Tok::Iff),
    ("∞", Tok::Num(f64::INFINITY, String::new())),
    ("≤", Tok::Le),
    ("≥", Tok::Ge),
    ("&", Tok::And),
    ("|", Tok::Or),
    ("!", Tok::Not),
    ("~", Tok::Not),
    ("<", Tok::Lt),
    (">", Tok::Gt),
    ("+", Tok::Plus),
    ("-", Tok::Minus),
    ("*", Tok::Star),
    ("/", Tok::Slash),
    ("(", Tok::LParen),
    (")", Tok::RParen),
    ("[", Tok::LBrack),
    ("]", Tok::RBrack),
    ("{", Tok::LBrace),
    ("}", Tok::RBrace),
    (",", Tok::Comma),
    (":", Tok::Colon),
];

/// The keyword a word spells, if any.
fn keyword(word: &str) -> Option<Tok> {
    Some(match word {
        "true" => Tok::True,
        "false" => Tok::False,
        "not" => Tok::Not,
        "and" => Tok::And,
        "or" => Tok::Or,
        "implies" => Tok::Implies,
        "iff" => Tok::Iff,
        "G" | "always" | "alw" | "globally" => Tok::Always,
        "F" | "eventually" | "ev" | "finally" => Tok::Eventually,
        "X" | "next" => Tok::Next,
        "U" | "until" => Tok::Until,
        "inf" => Tok::Num(f64::INFINITY, "inf".into()),
        _ => return None,
    })
}

fn is_ident_start(c: char) -> bool {
    c.is_ascii_alphabetic() || c == '_'
}

fn is_ident_char(c: char) -> bool {
    c.is_ascii_alphanumeric() || c == '_' || c == '.'
}

/// Splits `src` into tokens, ending with [`Tok::End`].
pub(crate) fn lex(src: &str) -> Result<Vec<Spanned>, ParseError> {
    let mut out = Vec::new();
    let mut i = 0;
    let bytes = src.as_bytes();
    while i < src.len() {
        let rest = &src[i..];
        let c = rest.chars().next().unwrap_or(' ');
        if c.is_whitespace() {
            i += c.len_utf8();
            continue;
        }
        if c.is_ascii_digit() || (c == '.' && bytes.get(i + 1).is_some_and(u8::is_ascii_digit)) {
            let len = number_len(rest);
            let text = &rest[..len];
            let value = text
                .parse::<f64>()
                .map_err(|_| ParseError::at(src, i, "a number", format!("`{text}`")))?;
            out.push(Spanned {
                tok: Tok::Num(value, text.to_string()),
                at: i,
            });
            i += len;
            continue;
        }
        if is_ident_start(c) {
            let len = rest
                .find(|ch: char| !is_ident_char(ch))
                .unwrap_or(rest.len());
            // Breach writes `alw_[0,1]`: a trailing `_` before an interval is not part of the name.
            let breach_suffix = len > 1
                && rest[..len].ends_with('_')
                && matches!(rest[len..].chars().next(), Some('[') | Some('{'));
            let word = &rest[..len - usize::from(breach_suffix)];
            let tok = keyword(word).unwrap_or_else(|| Tok::Ident(word.to_string()));
            out.push(Spanned { tok, at: i });
            i += len;
            continue;
        }
        match SYMBOLS.iter().find(|(s, _)| rest.starts_with(s)) {
            Some((s, tok)) => {
                let tok = match tok {
                    Tok::Num(v, _) => Tok::Num(*v, (*s).to_string()),
                    t => t.clone(),
                };
                out.push(Spanned { tok, at: i });
                i += s.len();
            }
            None => {
                return Err(ParseError::at(
                    src,
                    i,
                    "an operator, a name, a number or a parenthesis",
                    format!("`{c}`"),
                ));
            }
        }
    }
    out.push(Spanned {
        tok: Tok::End,
        at: src.len(),
    });
    Ok(out)
}

/// Length in bytes of the number literal at the start of `s`: digits, an optional fraction and
/// an optional exponent (`1`, `0.5`, `.5`, `1e-7`, `2.5E+3`).
fn number_len(s: &str) -> usize {
    let b = s.as_bytes();
    let digits = |mut k: usize| {
        while k < b.len() && b[k].is_ascii_digit() {
            k += 1;
        }
        k
    };
    let mut k = digits(0);
    // A `.` starts a fraction only when a digit follows, so `0..5` lexes as `0`, `..`, `5`.
    if k < b.len() && b[k] == b'.' && b.get(k + 1).is_some_and(u8::is_ascii_digit) {
        k = digits(k + 1);
    } else if k < b.len() && b[k] == b'.' && b.get(k + 1) != Some(&b'.') {
        k += 1;
    }
    if k < b.len() && (b[k] == b'e' || b[k] == b'E') {
        let mut e = k + 1;
        if e < b.len() && (b[e] == b'+' || b[e] == b'-') {
            e += 1;
        }
        if e < b.len() && b[e].is_ascii_digit() {
            k = digits(e);
        }
    }
    k
}
