//! The goal list of an instruction as a tree of alternatives: "either both A and B or C, and
//! D" is `(A ∧ B) ∨ C` together with `D`. The scanner records the list's connectives as
//! [`Symbol`]s; [`parse`] nests them by how tightly each binds: "both … and …" tightest, then
//! "or" (with the commas of an "A, B, or C" list), then a plain "and" or comma loosest.

/// How goal mentions nest in a list that offers alternatives.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum GoalTree {
    /// One goal mention (an index into the analysis' mentions).
    Goal(usize),
    /// Every part.
    All(Vec<GoalTree>),
    /// Any one part.
    Any(Vec<GoalTree>),
}

impl GoalTree {
    /// The goal mentions in this tree, left to right.
    pub fn mentions(&self) -> Vec<usize> {
        match self {
            GoalTree::Goal(m) => vec![*m],
            GoalTree::All(parts) | GoalTree::Any(parts) => {
                parts.iter().flat_map(GoalTree::mentions).collect()
            }
        }
    }
}

/// One connective or goal of the list, in the order said.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Symbol {
    /// A goal mention.
    Goal(usize),
    /// "and" between list items.
    And,
    /// "or".
    Or,
    /// A comma.
    Comma,
    /// "both", which binds the next two goals.
    Both,
    /// The end of a sentence.
    End,
}

/// How two neighbouring items are joined.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Join {
    Comma,
    And,
    Or,
}

/// The tree of the first sentence that lists goals, when it offers alternatives ("or").
pub fn parse(symbols: &[Symbol]) -> Option<GoalTree> {
    let sentence = first_goal_sentence(symbols);
    if !sentence.contains(&Symbol::Or) {
        return None;
    }
    let (items, joins) = items(sentence);
    // split at "and": each run joined by "or" or commas is one part of the conjunction
    let mut parts: Vec<Vec<GoalTree>> = vec![Vec::new()];
    let mut run_joins: Vec<Vec<Join>> = vec![Vec::new()];
    for (k, item) in items.into_iter().enumerate() {
        if k > 0 {
            match joins[k - 1] {
                Join::And => {
                    parts.push(Vec::new());
                    run_joins.push(Vec::new());
                }
                j => run_joins.last_mut()?.push(j),
            }
        }
        parts.last_mut()?.push(item);
    }
    let mut conjuncts = Vec::new();
    for (run, js) in parts.into_iter().zip(run_joins) {
        if js.contains(&Join::Or) {
            conjuncts.push(GoalTree::Any(run));
        } else {
            // commas without an "or" list conjuncts
            conjuncts.extend(run);
        }
    }
    let tree = match conjuncts.len() {
        0 => return None,
        1 => conjuncts.pop()?,
        _ => GoalTree::All(conjuncts),
    };
    matches!(&tree, GoalTree::Any(_) | GoalTree::All(_)).then_some(tree)
}

/// The symbols of the first sentence that mentions a goal.
fn first_goal_sentence(symbols: &[Symbol]) -> &[Symbol] {
    symbols
        .split(|s| *s == Symbol::End)
        .find(|s| s.iter().any(|x| matches!(x, Symbol::Goal(_))))
        .unwrap_or_default()
}

/// Items (goals, or "both" pairs) and the joins between neighbours.
fn items(sentence: &[Symbol]) -> (Vec<GoalTree>, Vec<Join>) {
    let mut items: Vec<GoalTree> = Vec::new();
    let mut joins: Vec<Join> = Vec::new();
    let mut pending: Option<Join> = None;
    let mut both: Option<Vec<GoalTree>> = None;
    let mut push = |item: GoalTree, pending: &mut Option<Join>, items: &mut Vec<GoalTree>| {
        if !items.is_empty() {
            joins.push(pending.unwrap_or(Join::And));
        }
        *pending = None;
        items.push(item);
    };
    for symbol in sentence {
        match *symbol {
            Symbol::Goal(m) => match both.as_mut() {
                Some(pair) => {
                    pair.push(GoalTree::Goal(m));
                    if pair.len() == 2 {
                        let pair = both.take().unwrap_or_default();
                        push(GoalTree::All(pair), &mut pending, &mut items);
                    }
                }
                None => push(GoalTree::Goal(m), &mut pending, &mut items),
            },
            Symbol::Both => both = Some(Vec::new()),
            // the "and" inside "both A and B"
            Symbol::And if both.as_ref().is_some_and(|p| p.len() == 1) => {}
            Symbol::And => pending = Some(stronger(pending, Join::And)),
            Symbol::Or => pending = Some(Join::Or),
            Symbol::Comma => pending = Some(stronger(pending, Join::Comma)),
            Symbol::End => {}
        }
    }
    // a "both" that never got its second goal is a plain goal
    if let Some(pair) = both {
        for item in pair {
            push(item, &mut pending, &mut items);
        }
    }
    (items, joins)
}

/// ", and" is an "and", ", or" an "or": the word decides, a comma alone is weakest.
fn stronger(pending: Option<Join>, next: Join) -> Join {
    match (pending, next) {
        (Some(Join::Or), _) => Join::Or,
        (Some(Join::And), Join::Comma) => Join::And,
        (_, j) => j,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use GoalTree::{All, Any, Goal};
    use Symbol as S;

    #[test]
    fn both_binds_tighter_than_or_and_or_tighter_than_and() {
        // either both A and B or C and D
        let s = [
            S::Both,
            S::Goal(0),
            S::And,
            S::Goal(1),
            S::Or,
            S::Goal(2),
            S::And,
            S::Goal(3),
        ];
        let expected = All(vec![
            Any(vec![All(vec![Goal(0), Goal(1)]), Goal(2)]),
            Goal(3),
        ]);
        assert_eq!(parse(&s), Some(expected));
    }

    #[test]
    fn a_comma_list_ending_in_or_is_one_choice() {
        // A, B, or C, whichever is easier
        let s = [
            S::Goal(0),
            S::Comma,
            S::Goal(1),
            S::Comma,
            S::Or,
            S::Goal(2),
            S::Comma,
        ];
        assert_eq!(parse(&s), Some(Any(vec![Goal(0), Goal(1), Goal(2)])));
    }

    #[test]
    fn a_list_without_or_has_no_tree() {
        let s = [S::Goal(0), S::Comma, S::Goal(1), S::And, S::Goal(2)];
        assert_eq!(parse(&s), None);
    }
}
