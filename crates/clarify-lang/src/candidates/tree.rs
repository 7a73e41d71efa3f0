//! Compiling a sketch whose goals nest as a tree of alternatives ("either both A and B or C,
//! and D"), in the shapes the multi-goal template family writes: each goal the leaf its
//! one-goal sketch compiles to, conjunctions and disjunctions over them, the avoidances
//! conjoined at the root.

use clarify_logic::Spec;
use clarify_logic::ltl::Ltl;
use clarify_logic::stl::Formula;

use crate::instruction::GoalTree;
use crate::sketch::{Combine, Sketch};
use crate::vocab::Vocabulary;

/// The formula of `sketch` with its goals (indexed by the tree's leaves) nested as `tree`.
pub(super) fn compile(vocab: &Vocabulary, sketch: &Sketch, tree: &GoalTree) -> Spec {
    let part = |goals: Vec<crate::sketch::Goal>, avoid: Vec<String>| {
        let mut s = Sketch::new(goals, Combine::All);
        s.avoid = avoid;
        s.repeat = sketch.repeat;
        s.compile(vocab)
    };
    let leaf = |i: usize| sketch.goals.get(i).map(|g| part(vec![g.clone()], vec![]));
    let avoids = sketch.avoid.iter().map(|z| part(vec![], vec![z.clone()]));
    match nest(tree, &leaf) {
        Some(Spec::Stl(core)) => {
            let mut parts = match core {
                Formula::And(v) => v,
                other => vec![other],
            };
            parts.extend(avoids.filter_map(|s| match s {
                Spec::Stl(f) => Some(f),
                Spec::Ltl(_) => None,
            }));
            Spec::Stl(Formula::and(parts))
        }
        Some(Spec::Ltl(core)) => Spec::Ltl(Ltl::all(std::iter::once(core).chain(
            avoids.filter_map(|s| match s {
                Spec::Ltl(f) => Some(f),
                Spec::Stl(_) => None,
            }),
        ))),
        None => sketch.compile(vocab),
    }
}

/// The tree over compiled leaves; `None` when a leaf is missing or the logics mix.
fn nest(tree: &GoalTree, leaf: &impl Fn(usize) -> Option<Spec>) -> Option<Spec> {
    let (parts, all) = match tree {
        GoalTree::Goal(i) => return leaf(*i),
        GoalTree::All(parts) => (parts, true),
        GoalTree::Any(parts) => (parts, false),
    };
    let specs: Vec<Spec> = parts.iter().map(|p| nest(p, leaf)).collect::<Option<_>>()?;
    if specs.iter().all(|s| matches!(s, Spec::Stl(_))) {
        let fs = specs.into_iter().filter_map(|s| match s {
            Spec::Stl(f) => Some(f),
            Spec::Ltl(_) => None,
        });
        let fs: Vec<Formula> = fs.collect();
        Some(Spec::Stl(if all {
            Formula::and(fs)
        } else {
            Formula::or(fs)
        }))
    } else if specs.iter().all(|s| matches!(s, Spec::Ltl(_))) {
        let fs = specs.into_iter().filter_map(|s| match s {
            Spec::Ltl(f) => Some(f),
            Spec::Stl(_) => None,
        });
        Some(Spec::Ltl(if all { Ltl::all(fs) } else { Ltl::any(fs) }))
    } else {
        None
    }
}
