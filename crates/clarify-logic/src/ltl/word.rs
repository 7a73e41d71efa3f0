//! Words over sets of propositions: a letter is the set of propositions true at one step.
//! A [`Lasso`] is an infinite word prefix·cycle^ω; a [`FiniteWord`] is a non-empty finite word
//! (LTLf). Text form: `{a,b}{}{c}` — one brace group per letter, `{}` for none true.

use std::collections::BTreeSet;

use thiserror::Error;

/// The propositions true at one step.
pub type Letter = BTreeSet<String>;

/// Why a word was rejected.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum WordError {
    /// The text is not a sequence of brace groups.
    #[error("column {column}: expected {expected}, found {found}")]
    Syntax {
        /// 1-based column.
        column: usize,
        /// What was expected there.
        expected: String,
        /// What was found.
        found: String,
    },
    /// A lasso needs at least one letter in its cycle.
    #[error("the cycle of a lasso word is empty; give at least one letter, e.g. `{{}}`")]
    EmptyCycle,
    /// LTLf is defined on non-empty words only.
    #[error("the finite word is empty; give at least one letter, e.g. `{{}}`")]
    EmptyWord,
}

/// An ultimately periodic word prefix·cycle^ω.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Lasso {
    prefix: Vec<Letter>,
    cycle: Vec<Letter>,
}

impl Lasso {
    /// A lasso; the cycle must be non-empty.
    pub fn new(prefix: Vec<Letter>, cycle: Vec<Letter>) -> Result<Self, WordError> {
        if cycle.is_empty() {
            return Err(WordError::EmptyCycle);
        }
        Ok(Lasso { prefix, cycle })
    }

    /// The finite prefix.
    pub fn prefix(&self) -> &[Letter] {
        &self.prefix
    }

    /// The repeated cycle (non-empty).
    pub fn cycle(&self) -> &[Letter] {
        &self.cycle
    }

    /// Number of distinct positions: prefix length plus cycle length.
    pub fn len(&self) -> usize {
        self.prefix.len() + self.cycle.len()
    }

    /// Always false: a lasso has at least one cycle letter.
    pub fn is_empty(&self) -> bool {
        false
    }

    /// The letter at position `i < len()`.
    pub fn letter(&self, i: usize) -> &Letter {
        if i < self.prefix.len() {
            &self.prefix[i]
        } else {
            &self.cycle[i - self.prefix.len()]
        }
    }

    /// The position after `i`: the last cycle position wraps to the cycle start.
    pub fn successor(&self, i: usize) -> usize {
        if i + 1 < self.len() {
            i + 1
        } else {
            self.prefix.len()
        }
    }
}

/// A non-empty finite word, read under LTLf semantics.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FiniteWord {
    letters: Vec<Letter>,
}

impl FiniteWord {
    /// A finite word; it must be non-empty.
    pub fn new(letters: Vec<Letter>) -> Result<Self, WordError> {
        if letters.is_empty() {
            return Err(WordError::EmptyWord);
        }
        Ok(FiniteWord { letters })
    }

    /// The letters.
    pub fn letters(&self) -> &[Letter] {
        &self.letters
    }

    /// Number of letters (at least one).
    pub fn len(&self) -> usize {
        self.letters.len()
    }

    /// Always false: a finite word has at least one letter.
    pub fn is_empty(&self) -> bool {
        false
    }
}

/// A letter from proposition names.
pub fn letter<S: AsRef<str>>(props: &[S]) -> Letter {
    props.iter().map(|p| p.as_ref().to_string()).collect()
}

/// Parses `{a,b}{}{c}` into letters; whitespace between tokens is ignored; empty text is the
/// empty sequence.
pub fn parse_letters(text: &str) -> Result<Vec<Letter>, WordError> {
    let chars: Vec<char> = text.chars().collect();
    let mut i = 0;
    let mut letters = Vec::new();
    let err = |i: usize, expected: &str| WordError::Syntax {
        column: i + 1,
        expected: expected.into(),
        found: chars
            .get(i)
            .map_or("end of input".into(), |c| format!("`{c}`")),
    };
    let skip_ws = |i: &mut usize| {
        while *i < chars.len() && chars[*i].is_whitespace() {
            *i += 1;
        }
    };
    loop {
        skip_ws(&mut i);
        if i == chars.len() {
            return Ok(letters);
        }
        if chars[i] != '{' {
            return Err(err(i, "`{`"));
        }
        i += 1;
        let mut current = Letter::new();
        skip_ws(&mut i);
        if chars.get(i) == Some(&'}') {
            i += 1;
            letters.push(current);
            continue;
        }
        loop {
            skip_ws(&mut i);
            let start = i;
            let mut depth = 0usize;
            // A proposition may carry an argument list, `at(cafe_2)`, whose commas are its own.
            while i < chars.len() {
                let c = chars[i];
                match c {
                    '(' => depth += 1,
                    ')' if depth > 0 => depth -= 1,
                    ',' | '}' if depth == 0 => break,
                    _ => {}
                }
                if !(c.is_ascii_alphanumeric() || "_(),. ".contains(c)) {
                    return Err(err(i, "a proposition name, `,` or `}`"));
                }
                i += 1;
            }
            let name: String = chars[start..i]
                .iter()
                .filter(|c| !c.is_whitespace())
                .collect();
            if name.is_empty() {
                return Err(err(i, "a proposition name"));
            }
            current.insert(name);
            match chars.get(i) {
                Some(',') => i += 1,
                Some('}') => {
                    i += 1;
                    break;
                }
                _ => return Err(err(i, "`,` or `}`")),
            }
        }
        letters.push(current);
    }
}

/// Prints letters in the `{a,b}{}` form.
pub fn format_letters(letters: &[Letter]) -> String {
    letters
        .iter()
        .map(|l| format!("{{{}}}", l.iter().cloned().collect::<Vec<_>>().join(",")))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn brace_groups_parse_into_letters_with_empty_letters_kept() {
        let w = parse_letters("{a,b}{} { c }").expect("parses");
        assert_eq!(w, vec![letter(&["a", "b"]), Letter::new(), letter(&["c"])]);
        assert_eq!(format_letters(&w), "{a,b}{}{c}");
    }

    #[test]
    fn propositions_with_argument_lists_keep_their_commas() {
        let w = parse_letters("{at(a,b),c}").expect("parses");
        assert_eq!(w, vec![letter(&["at(a,b)", "c"])]);
    }

    #[test]
    fn a_missing_brace_is_reported_with_its_column() {
        let e = parse_letters("{a}b").expect_err("stray name");
        assert_eq!(
            e,
            WordError::Syntax {
                column: 4,
                expected: "`{`".into(),
                found: "`b`".into()
            }
        );
        assert!(parse_letters("{a").is_err());
        assert!(parse_letters("{a,}").is_err());
    }

    #[test]
    fn the_lasso_successor_wraps_to_the_cycle_start() {
        let l = Lasso::new(vec![letter(&["a"])], vec![letter(&["b"]), letter(&["c"])])
            .expect("non-empty cycle");
        assert_eq!((l.successor(0), l.successor(1), l.successor(2)), (1, 2, 1));
        assert_eq!(Lasso::new(vec![], vec![]), Err(WordError::EmptyCycle));
    }
}
