//! Candidate construction (the paper's LLM-Initialize and LLM-Update, offline): every reading
//! of an analysed instruction that the template families admit — which referent each mention
//! means, how the goals combine and in what order, what to keep clear of — scored by grounding
//! match and cue strength, filtered by every constraint learned so far, compiled to formulas,
//! deduplicated, best first, with priors in [0, 1].

mod tree;

use std::collections::BTreeSet;

use clarify_bal::Candidate;

use crate::aspects::{Aspects, canonical};
use crate::constraints::{Constraint, consistent};
use crate::instruction::{Analysis, GoalTree, Role};
use crate::sketch::{Combine, Goal, Sketch};
use crate::vocab::{Logic, Vocabulary};

/// Limits of candidate construction.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CandidateConfig {
    /// Most candidates returned.
    pub max_candidates: usize,
    /// Most referents considered per mention.
    pub max_options: usize,
}

impl Default for CandidateConfig {
    fn default() -> Self {
        CandidateConfig {
            max_candidates: 12,
            max_options: 4,
        }
    }
}

/// One way to fill a goal slot.
#[derive(Debug, Clone)]
struct Option_ {
    goal: Goal,
    p: f64,
}

/// A reading of the goal structure: how goals combine, with precedences as slot pairs.
#[derive(Debug, Clone)]
struct Structure {
    combine: Combine,
    order: Vec<usize>,
    precedences: Vec<(usize, usize)>,
    /// How the goals (by slot) nest, for a list of alternatives; `combine` is then unused.
    tree: Option<GoalTree>,
    p: f64,
}

/// A scored reading before compilation: the sketch and, for alternatives, its goal tree.
type Scored = (f64, Sketch, Option<GoalTree>);

/// Builds the candidate set for an analysed instruction under the learned constraints.
pub fn build(
    vocab: &Vocabulary,
    analysis: &Analysis,
    learned: &[Constraint],
    config: CandidateConfig,
) -> Vec<Candidate> {
    let (slots, mention_slot) = goal_slots(vocab, analysis, learned, config);
    if slots.is_empty() {
        return fallback(vocab, analysis, learned, config);
    }
    let structures = structures(analysis, &mention_slot, slots.len(), learned, &slots);
    let avoid_sets = avoid_sets(vocab, analysis, learned, &slots);
    let repeat = repeat(vocab, analysis, learned);
    let combos = goal_combinations(&slots, 24);
    let mut scored: Vec<Scored> = Vec::new();
    for (goals, pg) in &combos {
        for st in &structures {
            for (avoid, pa) in &avoid_sets {
                let ordered: Vec<Goal> = st.order.iter().map(|&i| goals[i].clone()).collect();
                let mut sketch = Sketch::new(ordered, st.combine);
                sketch.precedences = st
                    .precedences
                    .iter()
                    .map(|&(e, l)| (goals[e].id.clone(), goals[l].id.clone()))
                    .collect();
                sketch.avoid = avoid
                    .iter()
                    .filter(|z| !goals.iter().any(|g| &g.id == *z))
                    .cloned()
                    .collect();
                sketch.repeat = repeat;
                scored.push((pg * st.p * pa, sketch, st.tree.clone()));
            }
        }
    }
    finish(vocab, scored, learned, config)
}

/// Compiles, filters by the learned constraints, deduplicates and turns scores into priors.
fn finish(
    vocab: &Vocabulary,
    mut scored: Vec<Scored>,
    learned: &[Constraint],
    config: CandidateConfig,
) -> Vec<Candidate> {
    scored.sort_by(|a, b| b.0.total_cmp(&a.0));
    let mut seen = BTreeSet::new();
    let mut out: Vec<(f64, Candidate)> = Vec::new();
    for (p, sketch, nesting) in scored {
        let spec = match &nesting {
            Some(t) => tree::compile(vocab, &sketch, t),
            None => sketch.compile(vocab),
        };
        if !consistent(learned, &Aspects::of(&spec, vocab)) || !seen.insert(canonical(&spec)) {
            continue;
        }
        out.push((p, Candidate { spec, prior: 0.0 }));
        if out.len() >= config.max_candidates {
            break;
        }
    }
    let top = out.first().map_or(1.0, |(p, _)| *p).max(f64::MIN_POSITIVE);
    out.into_iter()
        .map(|(p, mut c)| {
            c.prior = ((0.1 + 0.8 * p / top) * 1000.0).round() / 1000.0;
            c
        })
        .collect()
}

/// Goal slots (one per goal mention, plus goals the user added) and, for each mention, its
/// slot index.
fn goal_slots(
    vocab: &Vocabulary,
    analysis: &Analysis,
    learned: &[Constraint],
    config: CandidateConfig,
) -> (Vec<Vec<Option_>>, Vec<Option<usize>>) {
    let unwanted: BTreeSet<&str> = learned
        .iter()
        .filter_map(|c| match c {
            Constraint::Goal { id, wanted: false } => Some(id.as_str()),
            _ => None,
        })
        .collect();
    let wanted: Vec<&str> = learned
        .iter()
        .filter_map(|c| match c {
            Constraint::Goal { id, wanted: true } => Some(id.as_str()),
            Constraint::Window { goal, .. } => Some(goal.as_str()),
            _ => None,
        })
        .collect();
    // what the instruction names precisely as something to keep clear of is no goal reading
    let avoided: BTreeSet<&str> = analysis
        .mentions
        .iter()
        .filter(|m| m.role == Role::Avoid && m.matches.len() == 1)
        .filter_map(|m| m.matches.first().map(|x| x.id.as_str()))
        .collect();
    // nor is a referent another goal mention names precisely ("the cube" among "the blue
    // cube" and "the yellow cube" is a third cube)
    let named: BTreeSet<&str> = analysis
        .mentions
        .iter()
        .filter(|m| m.role == Role::Goal && m.matches.len() == 1)
        .filter_map(|m| m.matches.first().map(|x| x.id.as_str()))
        .collect();
    let mut slots: Vec<Vec<(String, f64, Option<usize>)>> = Vec::new();
    let mut mention_slot = vec![None; analysis.mentions.len()];
    for (mi, m) in analysis.mentions.iter().enumerate() {
        if m.role != Role::Goal {
            continue;
        }
        // a repeated mention of the same referent is the same goal ("go to X … X has to come
        // before Y"), not a second one; within one sentence the same words twice are two goals
        // ("the orange ball, and the orange ball")
        let ids = |m: &crate::instruction::Mention| -> BTreeSet<String> {
            m.matches.iter().map(|x| x.id.clone()).collect()
        };
        let earlier: Vec<usize> = (0..mi)
            .filter(|&e| {
                let x = &analysis.mentions[e];
                x.role == Role::Goal && mention_slot[e].is_some() && x.sentence != m.sentence
            })
            .collect();
        let top = |x: &crate::instruction::Mention| x.matches.first().map(|x| x.id.clone());
        // the same words first, then a precise earlier mention of the same referent; a vague
        // earlier one that may mean it is another goal (precise names leave its readings)
        let same = earlier
            .iter()
            .copied()
            .find(|&e| ids(&analysis.mentions[e]) == ids(m))
            .or_else(|| {
                earlier.iter().copied().find(|&e| {
                    let x = &analysis.mentions[e];
                    x.matches.len() == 1 && top(x) == top(m)
                })
            });
        if let Some(e) = same {
            mention_slot[mi] = mention_slot[e];
            continue;
        }
        let mut opts: Vec<(String, f64, Option<usize>)> = m
            .matches
            .iter()
            .filter(|x| !unwanted.contains(x.id.as_str()))
            .filter(|x| m.matches.len() == 1 || !avoided.contains(x.id.as_str()))
            .filter(|x| m.matches.len() == 1 || !named.contains(x.id.as_str()))
            .filter(|x| vocab.get(&x.id).is_some_and(|r| r.goal_ok))
            .take(config.max_options)
            .map(|x| (x.id.clone(), x.score, Some(mi)))
            .collect();
        if let Some(forced) = opts
            .iter()
            .find(|o| wanted.contains(&o.0.as_str()))
            .cloned()
        {
            opts = vec![forced];
        }
        mention_slot[mi] = Some(slots.len());
        slots.push(opts);
    }
    let covered: BTreeSet<String> = slots.iter().flatten().map(|o| o.0.clone()).collect();
    let mut extra: Vec<&str> = wanted
        .iter()
        .copied()
        .filter(|w| !covered.contains(*w) && vocab.get(w).is_some())
        .collect();
    extra.dedup();
    for slot in slots.iter_mut().filter(|s| s.is_empty()) {
        if let Some(w) = extra.first().copied() {
            extra.remove(0);
            slot.push((w.to_string(), 1.0, None));
        }
    }
    // A goal the user insisted on that no reading offered is most likely what a vague mention
    // meant (its referent lay beyond the options considered), not a goal never spoken of.
    for slot in slots
        .iter_mut()
        .filter(|s| s.len() > 1 && !s.iter().any(|o| wanted.contains(&o.0.as_str())))
    {
        if let Some(w) = extra.first().copied() {
            extra.remove(0);
            let mention = slot.first().and_then(|o| o.2);
            *slot = vec![(w.to_string(), 1.0, mention)];
        }
    }
    for w in extra {
        slots.push(vec![(w.to_string(), 1.0, None)]);
    }
    // a slot the answers emptied is dropped, and the mention indices renumbered
    let mut renumber = vec![None; slots.len()];
    let mut kept = Vec::new();
    for (i, s) in slots.into_iter().enumerate() {
        if !s.is_empty() {
            renumber[i] = Some(kept.len());
            kept.push(s);
        }
    }
    let mention_slot = mention_slot
        .into_iter()
        .map(|s| s.and_then(|i| renumber[i]))
        .collect();
    let slots = kept
        .into_iter()
        .map(|opts| {
            let best = opts.iter().map(|o| o.1).fold(f64::MIN, f64::max);
            let weights: Vec<f64> = opts.iter().map(|o| (10.0 * (o.1 - best)).exp()).collect();
            let total: f64 = weights.iter().sum();
            opts.into_iter()
                .zip(weights)
                .map(|((id, _, mi), w)| {
                    let mention = mi.map(|m| &analysis.mentions[m]);
                    Option_ {
                        goal: goal_with_timing(
                            &id,
                            mention.and_then(|m| m.window),
                            mention.and_then(|m| m.stay),
                            learned,
                        ),
                        p: w / total,
                    }
                })
                .collect()
        })
        .collect();
    (slots, mention_slot)
}

/// A goal with its window and stay: learned ones override what the instruction said.
fn goal_with_timing(
    id: &str,
    window: Option<clarify_logic::stl::Interval>,
    stay: Option<f64>,
    learned: &[Constraint],
) -> Goal {
    let mut g = Goal::new(id);
    g.window = window;
    g.stay = stay;
    for c in learned {
        match c {
            Constraint::Window { goal, window } if goal == id => g.window = Some(*window),
            Constraint::Stay { goal, stay } if goal == id => g.stay = *stay,
            _ => {}
        }
    }
    g
}

/// The most probable assignments of referents to slots (no referent twice).
fn goal_combinations(slots: &[Vec<Option_>], limit: usize) -> Vec<(Vec<Goal>, f64)> {
    let mut combos: Vec<(Vec<Goal>, f64)> = vec![(Vec::new(), 1.0)];
    for slot in slots {
        let mut next = Vec::new();
        for (goals, p) in &combos {
            for o in slot {
                if goals.iter().any(|g: &Goal| g.id == o.goal.id) {
                    continue;
                }
                let mut g = goals.clone();
                g.push(o.goal.clone());
                next.push((g, p * o.p));
            }
        }
        next.sort_by(|a, b| b.1.total_cmp(&a.1));
        next.truncate(limit);
        combos = next;
    }
    combos.retain(|(g, _)| g.len() == slots.len());
    combos
}

/// Readings of the goal structure with their plausibility.
fn structures(
    analysis: &Analysis,
    mention_slot: &[Option<usize>],
    n: usize,
    learned: &[Constraint],
    slots: &[Vec<Option_>],
) -> Vec<Structure> {
    let natural: Vec<usize> = (0..n).collect();
    if n == 1 {
        return vec![Structure {
            combine: Combine::All,
            order: natural,
            precedences: vec![],
            tree: None,
            p: 1.0,
        }];
    }
    let map = |pairs: &[(usize, usize)]| -> Vec<(usize, usize)> {
        pairs
            .iter()
            .filter_map(|&(a, b)| {
                Some((
                    mention_slot.get(a).copied()??,
                    mention_slot.get(b).copied()??,
                ))
            })
            .filter(|(a, b)| a != b)
            .collect()
    };
    let mut before = map(&analysis.before);
    let precedences = map(&analysis.precedences);
    // orderings the user taught, by slot (a slot is identified by any referent it may hold)
    let slot_of = |id: &str| slots.iter().position(|s| s.iter().any(|o| o.goal.id == id));
    let mut taught = Vec::new();
    for c in learned {
        if let Constraint::Before { first, then } = c
            && let (Some(a), Some(b)) = (slot_of(first), slot_of(then))
        {
            taught.push((a, b));
        }
    }
    before.extend(taught.iter().copied());
    let sequence = topological(n, &before);
    let all = |prec: Vec<(usize, usize)>, p: f64| Structure {
        combine: Combine::All,
        order: natural.clone(),
        precedences: prec,
        tree: None,
        p,
    };
    let seq = |p: f64| Structure {
        combine: Combine::Sequence,
        order: sequence.clone(),
        precedences: vec![],
        tree: None,
        p,
    };
    let mut out = if !precedences.is_empty() {
        vec![all(precedences.clone(), 0.8), seq(0.15), all(vec![], 0.05)]
    } else if let Some(t) = analysis
        .tree
        .as_ref()
        .and_then(|t| slot_tree(t, mention_slot, n))
    {
        vec![
            Structure {
                combine: Combine::All,
                order: natural.clone(),
                precedences: vec![],
                tree: Some(t),
                p: 0.75,
            },
            Structure {
                combine: Combine::Any,
                order: natural.clone(),
                precedences: vec![],
                tree: None,
                p: 0.1,
            },
            all(vec![], 0.15),
        ]
    } else if analysis.combine == Some(Combine::Any) {
        vec![
            Structure {
                combine: Combine::Any,
                order: natural.clone(),
                precedences: vec![],
                tree: None,
                p: 0.8,
            },
            all(vec![], 0.2),
        ]
    } else if !before.is_empty() {
        let chain = before.len() + 1 >= n;
        let s = if chain { 0.7 } else { 0.4 };
        vec![seq(s), all(before.clone(), 0.9 - s), all(vec![], 0.1)]
    } else if analysis.combine == Some(Combine::All) || analysis.repeat {
        vec![all(vec![], 0.85), seq(0.15)]
    } else {
        vec![all(vec![], 0.6), seq(0.4)]
    };
    if !taught.is_empty() {
        out.push(all(taught, 0.3));
    }
    if learned
        .iter()
        .any(|c| matches!(c, Constraint::Choice { alternatives: true }))
    {
        out.push(Structure {
            combine: Combine::Any,
            order: natural,
            precedences: vec![],
            tree: None,
            p: 0.5,
        });
    }
    out
}

/// The goal tree over slots instead of mentions; a slot the tree does not mention (a goal
/// named in another sentence) is conjoined at the root.
fn slot_tree(tree: &GoalTree, mention_slot: &[Option<usize>], n: usize) -> Option<GoalTree> {
    fn map(t: &GoalTree, mention_slot: &[Option<usize>]) -> Option<GoalTree> {
        let (parts, all) = match t {
            GoalTree::Goal(m) => {
                return mention_slot.get(*m).copied().flatten().map(GoalTree::Goal);
            }
            GoalTree::All(parts) => (parts, true),
            GoalTree::Any(parts) => (parts, false),
        };
        let mut kept: Vec<GoalTree> = parts.iter().filter_map(|p| map(p, mention_slot)).collect();
        match kept.len() {
            0 => None,
            1 => kept.pop(),
            _ if all => Some(GoalTree::All(kept)),
            _ => Some(GoalTree::Any(kept)),
        }
    }
    let mapped = map(tree, mention_slot)?;
    let covered = mapped.mentions();
    let missing: Vec<GoalTree> = (0..n)
        .filter(|i| !covered.contains(i))
        .map(GoalTree::Goal)
        .collect();
    if missing.is_empty() {
        return Some(mapped);
    }
    let mut parts = match mapped {
        GoalTree::All(parts) => parts,
        other => vec![other],
    };
    parts.extend(missing);
    Some(GoalTree::All(parts))
}

/// An order of `0..n` that respects the `(earlier, later)` pairs where it can, ties in index
/// order.
fn topological(n: usize, before: &[(usize, usize)]) -> Vec<usize> {
    let mut placed: Vec<usize> = Vec::new();
    while placed.len() < n {
        let ready = (0..n).find(|&i| {
            !placed.contains(&i)
                && before
                    .iter()
                    .all(|&(e, l)| l != i || placed.contains(&e) || e == i)
        });
        // a cycle in what was said: place the lowest remaining index
        let pick = ready.unwrap_or_else(|| (0..n).find(|i| !placed.contains(i)).unwrap_or(0));
        placed.push(pick);
    }
    placed
}

/// Readings of what to keep clear of, with plausibility.
fn avoid_sets(
    vocab: &Vocabulary,
    analysis: &Analysis,
    learned: &[Constraint],
    slots: &[Vec<Option_>],
) -> Vec<(Vec<String>, f64)> {
    let goal_ids: BTreeSet<&str> = slots.iter().flatten().map(|o| o.goal.id.as_str()).collect();
    let mut base: Vec<String> = Vec::new();
    let mut alternatives: Vec<(Vec<String>, f64)> = Vec::new();
    for m in analysis.mentions.iter().filter(|m| m.role == Role::Avoid) {
        let ids: Vec<String> = m
            .matches
            .iter()
            .filter(|x| vocab.get(&x.id).is_some_and(|r| r.avoid_ok))
            .map(|x| x.id.clone())
            .collect();
        if ids.is_empty() {
            continue;
        }
        let plural = m.words.iter().any(|w| w.ends_with('s') && w.len() > 3)
            || m.words.iter().any(|w| w == "all" || w == "any");
        if ids.len() == 1 || plural || !alternatives.is_empty() {
            base.extend(ids);
        } else {
            let k = ids.len() as f64;
            alternatives.push((ids.clone(), 0.5));
            for id in ids {
                alternatives.push((vec![id], 0.5 / k));
            }
        }
    }
    let hazards: Vec<String> = vocab
        .referents
        .iter()
        .filter(|r| r.is_hazard() && !goal_ids.contains(r.id.as_str()))
        .map(|r| r.id.clone())
        .collect();
    if alternatives.is_empty() && !hazards.is_empty() {
        let explicit = !base.is_empty();
        if analysis.careful {
            alternatives.push((hazards.clone(), 0.5));
            alternatives.push((vec![], 0.15));
            let k = hazards.len() as f64;
            for h in &hazards {
                alternatives.push((vec![h.clone()], 0.35 / k));
            }
        } else if !explicit && vocab.logic != Logic::Ltl {
            // Commonsense safety the instruction may have left out: keeping clear of every
            // hazard is the reading a careful robot starts from, since a plan that does so
            // also serves a user who did not mind them.
            alternatives.push((hazards.clone(), 0.6));
            alternatives.push((vec![], 0.4));
        }
    }
    if alternatives.is_empty() {
        alternatives.push((vec![], 1.0));
    }
    let mut out: Vec<(Vec<String>, f64)> = Vec::new();
    for (alt, p) in alternatives {
        let mut set: Vec<String> = base.iter().chain(alt.iter()).cloned().collect();
        for c in learned {
            if let Constraint::Avoid { id, wanted } = c {
                set.retain(|z| z != id);
                if *wanted {
                    set.push(id.clone());
                }
            }
        }
        let mut dedup = Vec::new();
        for z in set {
            if !dedup.contains(&z) {
                dedup.push(z);
            }
        }
        match out.iter_mut().find(|(s, _)| *s == dedup) {
            Some(existing) => existing.1 += p,
            None => out.push((dedup, p)),
        }
    }
    out
}

/// Whether goals repeat (LTL only): a cue or a learned answer says so.
fn repeat(vocab: &Vocabulary, analysis: &Analysis, learned: &[Constraint]) -> bool {
    if vocab.logic != Logic::Ltl {
        return false;
    }
    let taught = learned.iter().rev().find_map(|c| match c {
        Constraint::Repeat { wanted, .. } => Some(*wanted),
        _ => None,
    });
    taught.unwrap_or(analysis.repeat)
}

/// Single-goal readings over every non-hazard referent, when nothing in the instruction
/// grounded.
fn fallback(
    vocab: &Vocabulary,
    analysis: &Analysis,
    learned: &[Constraint],
    config: CandidateConfig,
) -> Vec<Candidate> {
    let avoid = avoid_sets(vocab, analysis, learned, &[]);
    let scored = vocab
        .referents
        .iter()
        .filter(|r| !r.is_hazard() && r.goal_ok)
        .flat_map(|r| {
            avoid.iter().map(move |(set, p)| {
                let mut s = Sketch::new(vec![Goal::new(r.id.clone())], Combine::All);
                s.avoid = set.iter().filter(|z| **z != r.id).cloned().collect();
                (*p, s, None)
            })
        })
        .collect();
    finish(vocab, scored, learned, config)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::aspects::same_task;
    use crate::instruction::analyse;
    use crate::vocab::fixtures;
    use clarify_logic::Spec;
    use clarify_logic::ltl::Ltl;

    fn propose(v: &Vocabulary, text: &str, learned: &[Constraint]) -> Vec<Candidate> {
        build(v, &analyse(v, text), learned, CandidateConfig::default())
    }

    #[test]
    fn an_ambiguous_referent_yields_one_candidate_per_reading() {
        let v = Vocabulary::from_scene(&fixtures::panda());
        let c = propose(&v, "reach the orange cube", &[]);
        let goals: BTreeSet<String> = c
            .iter()
            .flat_map(|c| Aspects::of(&c.spec, &v).goal_ids())
            .collect();
        assert!(goals.contains("orange_cube_1") && goals.contains("orange_cube_2"));
        assert!(c.windows(2).all(|w| w[0].prior >= w[1].prior));
        assert!(c.iter().all(|c| (0.0..=1.0).contains(&c.prior)));
    }

    #[test]
    fn the_city_example_reads_as_a_sequence_with_an_avoidance() {
        let v = Vocabulary::from_scene(&fixtures::city());
        let c = propose(
            &v,
            "go to the bank and then the cafe on Main Street, but never pass the school",
            &[],
        );
        let expected = Spec::Ltl(Ltl::and(
            Ltl::finally(Ltl::and(
                Ltl::prop("bank_of_america"),
                Ltl::finally(Ltl::prop("blue_bottle")),
            )),
            Ltl::globally(Ltl::not(Ltl::prop("lincoln_school"))),
        ));
        assert!(same_task(&c[0].spec, &expected), "got {:?}", c[0].spec);
    }

    #[test]
    fn learned_constraints_are_kept_by_every_candidate() {
        let v = Vocabulary::from_scene(&fixtures::panda());
        let learned = vec![
            Constraint::Goal {
                id: "orange_cube_2".into(),
                wanted: true,
            },
            Constraint::Avoid {
                id: "red_ball_1".into(),
                wanted: true,
            },
        ];
        let c = propose(&v, "reach the orange cube", &learned);
        assert!(!c.is_empty());
        for cand in &c {
            let a = Aspects::of(&cand.spec, &v);
            assert!(a.goals.contains_key("orange_cube_2"));
            assert!(a.avoid.contains("red_ball_1"));
        }
    }

    #[test]
    fn a_goal_the_user_named_replaces_a_rejected_reading() {
        let v = Vocabulary::from_scene(&fixtures::panda());
        let learned = vec![
            Constraint::Goal {
                id: "orange_cube_1".into(),
                wanted: false,
            },
            Constraint::Goal {
                id: "orange_cube_2".into(),
                wanted: false,
            },
            Constraint::Goal {
                id: "green_cylinder".into(),
                wanted: true,
            },
        ];
        let c = propose(&v, "reach the orange cube", &learned);
        let a = Aspects::of(&c[0].spec, &v);
        assert_eq!(a.goal_ids(), vec!["green_cylinder".to_string()]);
    }

    #[test]
    fn nothing_grounded_falls_back_to_single_goals() {
        let v = Vocabulary::from_scene(&fixtures::panda());
        let c = propose(&v, "go over there", &[]);
        assert!(c.len() >= 4);
    }
}
