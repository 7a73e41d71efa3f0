//! Tokens of LTL text, with the same operator spellings as the STL syntax (DESIGN §3) plus
//! `X`, `U`, `R`/`release`, `W`, and the Spin/Spot extras `[]`, `<>`, `M`, `1`, `0`.
//! Every token carries its 1-based line and column so errors can point at it.

use super::parser::LtlParseError;

/// What a token is.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum TokenKind {
    /// `!`, `~`, `not`.
    Not,
    /// `&`, `&&`, `and`, `/\`.
    And,
    /// `|`, `||`, `or`, `\/`.
    Or,
    /// `->`, `=>`, `implies`.
    Implies,
    /// `<->`, `<=>`, `iff`.
    Iff,
    /// `X`, `next`.
    Next,
    /// `F`, `<>`, `eventually`.
    Finally,
    /// `G`, `[]`, `always`.
    Globally,
    /// `U`, `until`.
    Until,
    /// `R`, `V`, `release`.
    Release,
    /// `W`, `wuntil`, `unless`.
    WeakUntil,
    /// `M` (strong release), desugared by the parser.
    StrongRelease,
    /// `true`, `1`, `tt`.
    True,
    /// `false`, `0`, `ff`.
    False,
    /// `(`.
    LParen,
    /// `)`.
    RParen,
    /// A proposition name, possibly with an argument list such as `at(cafe_2)`.
    Ident(String),
}

impl TokenKind {
    /// How the token reads in an error message.
    pub fn describe(&self) -> String {
        match self {
            TokenKind::Ident(name) => format!("proposition `{name}`"),
            TokenKind::Not => "`!`".into(),
            TokenKind::And => "`&`".into(),
            TokenKind::Or => "`|`".into(),
            TokenKind::Implies => "`->`".into(),
            TokenKind::Iff => "`<->`".into(),
            TokenKind::Next => "`X`".into(),
            TokenKind::Finally => "`F`".into(),
            TokenKind::Globally => "`G`".into(),
            TokenKind::Until => "`U`".into(),
            TokenKind::Release => "`R`".into(),
            TokenKind::WeakUntil => "`W`".into(),
            TokenKind::StrongRelease => "`M`".into(),
            TokenKind::True => "`true`".into(),
            TokenKind::False => "`false`".into(),
            TokenKind::LParen => "`(`".into(),
            TokenKind::RParen => "`)`".into(),
        }
    }
}

/// A token and where it starts.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Token {
    /// What it is.
    pub kind: TokenKind,
    /// 1-based line.
    pub line: usize,
    /// 1-based column, in characters.
    pub column: usize,
}

/// Words that are operators or constants, never proposition names.
fn keyword(word: &str) -> Option<TokenKind> {
    Some(match word {
        "not" => TokenKind::Not,
        "and" => TokenKind::And,
        "or" => TokenKind::Or,
        "implies" => TokenKind::Implies,
        "iff" => TokenKind::Iff,
        "X" | "next" => TokenKind::Next,
        "F" | "eventually" => TokenKind::Finally,
        "G" | "always" => TokenKind::Globally,
        "U" | "until" => TokenKind::Until,
        "R" | "V" | "release" => TokenKind::Release,
        "W" | "wuntil" | "unless" => TokenKind::WeakUntil,
        "M" => TokenKind::StrongRelease,
        "true" | "tt" => TokenKind::True,
        "false" | "ff" => TokenKind::False,
        _ => return None,
    })
}

/// True when `word` may not be used as a proposition name.
pub fn is_keyword(word: &str) -> bool {
    keyword(word).is_some() || is_unary_run(word)
}

/// `GF`, `FG`, `XXF`…: Spot reads a run of unary operator letters as nested operators.
fn is_unary_run(word: &str) -> bool {
    word.len() > 1 && word.chars().all(|c| matches!(c, 'X' | 'F' | 'G'))
}

/// True when `name` lexes as exactly one proposition token.
pub fn is_valid_prop_name(name: &str) -> bool {
    match tokenize(name) {
        Ok(tokens) => {
            tokens.len() == 1 && matches!(&tokens[0].kind, TokenKind::Ident(n) if n == name)
        }
        Err(_) => false,
    }
}

fn is_ident_start(c: char) -> bool {
    c.is_ascii_alphabetic() || c == '_'
}

fn is_ident_char(c: char) -> bool {
    c.is_ascii_alphanumeric() || c == '_'
}

/// Splits LTL text into tokens.
pub fn tokenize(text: &str) -> Result<Vec<Token>, LtlParseError> {
    let chars: Vec<char> = text.chars().collect();
    let mut tokens = Vec::new();
    let (mut i, mut line, mut column) = (0usize, 1usize, 1usize);
    while i < chars.len() {
        let c = chars[i];
        if c == '\n' {
            i += 1;
            line += 1;
            column = 1;
            continue;
        }
        if c.is_whitespace() {
            i += 1;
            column += 1;
            continue;
        }
        let start_column = column;
        let rest: String = chars[i..chars.len().min(i + 3)].iter().collect();
        let symbol = [
            ("<->", TokenKind::Iff),
            ("<=>", TokenKind::Iff),
            ("->", TokenKind::Implies),
            ("=>", TokenKind::Implies),
            ("&&", TokenKind::And),
            ("||", TokenKind::Or),
            ("/\\", TokenKind::And),
            ("\\/", TokenKind::Or),
            ("[]", TokenKind::Globally),
            ("<>", TokenKind::Finally),
            ("!", TokenKind::Not),
            ("~", TokenKind::Not),
            ("&", TokenKind::And),
            ("|", TokenKind::Or),
            ("(", TokenKind::LParen),
            (")", TokenKind::RParen),
            ("1", TokenKind::True),
            ("0", TokenKind::False),
        ]
        .into_iter()
        .find(|(s, _)| rest.starts_with(s));
        if let Some((s, kind)) = symbol {
            let n = s.chars().count();
            // `10` or `0a` are not constants: numbers only stand alone.
            let digit_run = matches!(kind, TokenKind::True | TokenKind::False)
                && chars.get(i + 1).is_some_and(|&d| is_ident_char(d));
            if !digit_run {
                tokens.push(Token {
                    kind,
                    line,
                    column: start_column,
                });
                i += n;
                column += n;
                continue;
            }
        }
        if is_ident_start(c) {
            let start = i;
            while i < chars.len() && is_ident_char(chars[i]) {
                i += 1;
            }
            let mut word: String = chars[start..i].iter().collect();
            // `at(cafe_2)`: an argument list glued to the name is part of the proposition.
            if chars.get(i) == Some(&'(')
                && keyword(&word).is_none()
                && !is_unary_run(&word)
                && let Some(end) = argument_list_end(&chars, i)
            {
                word.extend(chars[i..end].iter().filter(|c| !c.is_whitespace()));
                i = end;
            }
            let width = i - start;
            if is_unary_run(&word) {
                for (k, letter) in word.chars().enumerate() {
                    let kind = keyword(&letter.to_string()).unwrap_or(TokenKind::Next);
                    tokens.push(Token {
                        kind,
                        line,
                        column: start_column + k,
                    });
                }
            } else {
                let kind = keyword(&word).unwrap_or(TokenKind::Ident(word));
                tokens.push(Token {
                    kind,
                    line,
                    column: start_column,
                });
            }
            column += width;
            continue;
        }
        return Err(LtlParseError::new(
            line,
            column,
            "an operator, a parenthesis or a proposition",
            format!("`{c}`"),
        ));
    }
    Ok(tokens)
}

/// The index just past `)` when `chars[open..]` is `(ident (, ident)*)` on one line.
fn argument_list_end(chars: &[char], open: usize) -> Option<usize> {
    let mut i = open + 1;
    let mut expect_ident = true;
    loop {
        while i < chars.len() && chars[i] == ' ' {
            i += 1;
        }
        let c = *chars.get(i)?;
        if expect_ident {
            if !is_ident_char(c) {
                return None;
            }
            while i < chars.len() && is_ident_char(chars[i]) {
                i += 1;
            }
            expect_ident = false;
        } else if c == ',' {
            i += 1;
            expect_ident = true;
        } else if c == ')' {
            return Some(i + 1);
        } else {
            return None;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn kinds(text: &str) -> Vec<TokenKind> {
        tokenize(text)
            .expect("lexes")
            .into_iter()
            .map(|t| t.kind)
            .collect()
    }

    #[test]
    fn every_spelling_of_and_lexes_to_the_same_token() {
        for s in ["a & b", "a && b", "a and b", "a /\\ b"] {
            assert_eq!(kinds(s)[1], TokenKind::And, "{s}");
        }
    }

    #[test]
    fn a_run_of_unary_letters_splits_into_operators() {
        assert_eq!(
            kinds("GFa"),
            vec![TokenKind::Ident("GFa".into())],
            "a run glued to a name stays a name"
        );
        assert_eq!(
            kinds("GF a"),
            vec![
                TokenKind::Globally,
                TokenKind::Finally,
                TokenKind::Ident("a".into())
            ]
        );
    }

    #[test]
    fn argument_lists_are_part_of_the_proposition() {
        assert_eq!(
            kinds("F at(cafe_2, x)"),
            vec![TokenKind::Finally, TokenKind::Ident("at(cafe_2,x)".into())]
        );
    }

    #[test]
    fn columns_are_one_based_and_count_lines() {
        let t = tokenize("a &\n  b").expect("lexes");
        assert_eq!((t[2].line, t[2].column), (2, 3));
    }

    #[test]
    fn a_stray_character_is_reported_with_its_column() {
        let e = tokenize("a & $").expect_err("rejects `$`");
        assert_eq!((e.line, e.column), (1, 5));
    }
}
