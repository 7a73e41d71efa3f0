//! Aspects of a task read back from any formula (one the offline module built, one the grammar
//! VAE decoded, one an LLM wrote): its goals with windows and stays, avoidances, orderings,
//! choices and repetitions; and the structural difference of two formulas, which decides what a
//! clarification question asks about (paper §III-D).

use std::collections::{BTreeMap, BTreeSet};

use clarify_logic::Spec;
use clarify_logic::ltl::Ltl;
use clarify_logic::stl::{Formula, Interval};

use crate::vocab::Vocabulary;

/// What a formula asks of one goal.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct GoalAspect {
    /// The window of the eventuality that reaches it (as written; nested windows are relative).
    pub window: Option<Interval>,
    /// How long to stay there, in seconds.
    pub stay: Option<f64>,
}

/// The aspects of a task that clarification questions are about.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Aspects {
    /// Goals, by referent id.
    pub goals: BTreeMap<String, GoalAspect>,
    /// Referents kept clear of.
    pub avoid: BTreeSet<String>,
    /// Orderings `(earlier, later)`.
    pub before: BTreeSet<(String, String)>,
    /// Whether some goals are alternatives (a disjunction over goals).
    pub choice: bool,
    /// Goals to visit again and again (LTL `G F`).
    pub repeat: BTreeSet<String>,
}

impl Aspects {
    /// Reads the aspects of a specification in a scene's vocabulary.
    pub fn of(spec: &Spec, vocab: &Vocabulary) -> Self {
        let node = match spec {
            Spec::Stl(f) => Node::from_stl(f, vocab),
            Spec::Ltl(f) => Node::from_ltl(f),
        };
        let mut a = Aspects::default();
        a.walk(&node, None);
        if matches!(spec, Spec::Stl(_)) {
            // "No deadline" has two spellings (no window, or the whole horizon); one form
            // keeps answers about timing comparable with every formula.
            let whole = Interval::new(0.0, vocab.horizon);
            for g in a.goals.values_mut() {
                match g.window {
                    None => g.window = Some(whole),
                    Some(w) if w.lo <= 1e-9 && w.hi >= vocab.horizon - 1e-9 => {
                        g.window = Some(whole)
                    }
                    Some(_) => {}
                }
            }
        }
        a
    }

    /// The goal ids, sorted.
    pub fn goal_ids(&self) -> Vec<String> {
        self.goals.keys().cloned().collect()
    }

    fn walk(&mut self, n: &Node, window: Option<Interval>) {
        match n {
            Node::Goal(x) => {
                let e = self.goals.entry(x.clone()).or_default();
                if e.window.is_none() {
                    e.window = window;
                }
            }
            Node::Avoid(x) => {
                self.avoid.insert(x.clone());
            }
            Node::Not(inner) => {
                if let Node::Goal(x) = inner.as_ref() {
                    self.avoid.insert(x.clone());
                }
            }
            Node::And(parts) => parts.iter().for_each(|p| self.walk(p, window)),
            Node::Or(parts) => {
                if parts.iter().filter(|p| !p.goals().is_empty()).count() > 1 {
                    self.choice = true;
                }
                parts.iter().for_each(|p| self.walk(p, window));
            }
            Node::F(w, body) => self.eventually(*w, body),
            Node::G(w, body) => self.always(*w, body, window),
            Node::U(lhs, rhs) => {
                // ¬x U y: y is reached before x is
                if let Node::Not(x) = lhs.as_ref() {
                    for later in x.goals() {
                        for earlier in rhs.goals() {
                            self.before.insert((earlier.clone(), later.clone()));
                        }
                    }
                }
                self.walk(rhs, None);
            }
            Node::Other => {}
        }
    }

    fn eventually(&mut self, w: Option<Interval>, body: &Node) {
        match body {
            Node::G(stay, inner) if matches!(inner.as_ref(), Node::Goal(_)) => {
                self.walk(inner, w);
                if let (Node::Goal(x), Some(s)) = (inner.as_ref(), stay)
                    && let Some(g) = self.goals.get_mut(x)
                {
                    g.stay = Some(s.hi);
                }
            }
            Node::And(parts) => {
                // F(here ∧ F(rest)): the goals here come before the nested ones
                let (nested, here): (Vec<&Node>, Vec<&Node>) =
                    parts.iter().partition(|p| matches!(p, Node::F(..)));
                let here_goals: Vec<String> = here.iter().flat_map(|p| p.goals()).collect();
                for p in &nested {
                    for later in p.goals() {
                        for earlier in &here_goals {
                            self.before.insert((earlier.clone(), later.clone()));
                        }
                    }
                }
                for p in here {
                    self.eventually(w, p);
                }
                for p in nested {
                    self.walk(p, None);
                }
            }
            other => self.walk(other, w),
        }
    }

    fn always(&mut self, w: Option<Interval>, body: &Node, outer: Option<Interval>) {
        match body {
            Node::F(_, inner) => {
                for g in inner.goals() {
                    self.repeat.insert(g);
                }
                self.eventually(None, inner);
                // patrolling a sequence orders its goals too; the walk above recorded that
            }
            Node::Not(inner) => {
                for g in inner.goals() {
                    self.avoid.insert(g);
                }
            }
            Node::Avoid(x) => {
                self.avoid.insert(x.clone());
            }
            Node::Goal(_) => {
                // G[0,d] reach(x) outside an eventuality: stay there from the start
                self.walk(body, w.or(outer));
            }
            other => self.walk(other, w),
        }
    }
}

/// Formulas of both logics in one small shape, with propositions read through the vocabulary.
#[derive(Debug, Clone)]
enum Node {
    Goal(String),
    Avoid(String),
    Not(Box<Node>),
    And(Vec<Node>),
    Or(Vec<Node>),
    F(Option<Interval>, Box<Node>),
    G(Option<Interval>, Box<Node>),
    U(Box<Node>, Box<Node>),
    Other,
}

impl Node {
    fn from_stl(f: &Formula, v: &Vocabulary) -> Node {
        let b = |x: &Formula| Box::new(Node::from_stl(x, v));
        match f {
            Formula::Prop(p) => match v.read_prop(p) {
                Some((id, true)) => Node::Goal(id),
                Some((id, false)) => Node::Avoid(id),
                None => Node::Other,
            },
            Formula::Not(a) => match a.as_ref() {
                Formula::Not(inner) => Node::from_stl(inner, v),
                _ => Node::Not(b(a)),
            },
            Formula::And(parts) => Node::And(parts.iter().map(|p| Node::from_stl(p, v)).collect()),
            Formula::Or(parts) => Node::Or(parts.iter().map(|p| Node::from_stl(p, v)).collect()),
            Formula::Eventually(i, a) => Node::F(Some(*i), b(a)),
            Formula::Always(i, a) => Node::G(Some(*i), b(a)),
            Formula::Until(_, l, r) => Node::U(b(l), b(r)),
            Formula::Implies(l, r) => Node::Or(vec![Node::Not(b(l)), Node::from_stl(r, v)]),
            _ => Node::Other,
        }
    }

    fn from_ltl(f: &Ltl) -> Node {
        let b = |x: &Ltl| Box::new(Node::from_ltl(x));
        match f {
            Ltl::Prop(p) => Node::Goal(p.clone()),
            Ltl::Not(a) => match a.as_ref() {
                Ltl::Not(inner) => Node::from_ltl(inner),
                _ => Node::Not(b(a)),
            },
            Ltl::And(..) => Node::And(
                flatten_ltl(f, true)
                    .into_iter()
                    .map(Node::from_ltl)
                    .collect(),
            ),
            Ltl::Or(..) => Node::Or(
                flatten_ltl(f, false)
                    .into_iter()
                    .map(Node::from_ltl)
                    .collect(),
            ),
            Ltl::Finally(a) => Node::F(None, b(a)),
            Ltl::Globally(a) => Node::G(None, b(a)),
            Ltl::Until(l, r) | Ltl::WeakUntil(l, r) => Node::U(b(l), b(r)),
            Ltl::Implies(l, r) => Node::Or(vec![Node::Not(b(l)), Node::from_ltl(r)]),
            _ => Node::Other,
        }
    }

    /// Goal ids that occur in this subtree, in order, without repeats.
    fn goals(&self) -> Vec<String> {
        let mut out = Vec::new();
        self.collect_goals(&mut out);
        out
    }

    fn collect_goals(&self, out: &mut Vec<String>) {
        match self {
            Node::Goal(x) => {
                if !out.contains(x) {
                    out.push(x.clone());
                }
            }
            Node::Avoid(_) | Node::Other => {}
            Node::Not(a) | Node::F(_, a) | Node::G(_, a) => a.collect_goals(out),
            Node::And(v) | Node::Or(v) => v.iter().for_each(|p| p.collect_goals(out)),
            Node::U(a, b) => {
                a.collect_goals(out);
                b.collect_goals(out);
            }
        }
    }
}

/// The operands of a chain of binary `And` (or `Or`) nodes.
fn flatten_ltl(f: &Ltl, and: bool) -> Vec<&Ltl> {
    match (f, and) {
        (Ltl::And(a, b), true) | (Ltl::Or(a, b), false) => {
            let mut v = flatten_ltl(a, and);
            v.extend(flatten_ltl(b, and));
            v
        }
        _ => vec![f],
    }
}

/// How two formulas differ, in the terms a question can ask about.
#[derive(Debug, Clone, PartialEq)]
pub enum Difference {
    /// They reach different goals.
    Object {
        /// Goals only the best candidate has.
        only_best: Vec<String>,
        /// Goals only the challenger has.
        only_challenger: Vec<String>,
    },
    /// One keeps clear of a referent the other does not.
    Avoid {
        /// The referent.
        id: String,
        /// Whether the best candidate avoids it.
        in_best: bool,
    },
    /// One orders two goals the other does not (or orders them the other way).
    Order {
        /// The earlier goal in the candidate that has the ordering.
        first: String,
        /// The later goal.
        then: String,
        /// Whether the best candidate has this ordering.
        in_best: bool,
    },
    /// The same goal with different time windows.
    Window {
        /// The goal.
        goal: String,
        /// Its window in the best candidate.
        best: Option<Interval>,
        /// Its window in the challenger.
        challenger: Option<Interval>,
    },
    /// The same goal with different stays.
    Stay {
        /// The goal.
        goal: String,
        /// Stay in the best candidate.
        best: Option<f64>,
        /// Stay in the challenger.
        challenger: Option<f64>,
    },
    /// One treats the goals as alternatives, the other needs them all.
    Choice {
        /// Whether the best candidate is the one with alternatives.
        best_is_choice: bool,
    },
    /// One repeats a goal forever, the other visits it once.
    Repeat {
        /// The goal.
        goal: String,
        /// Whether the best candidate repeats it.
        in_best: bool,
    },
    /// No difference the aspects can see.
    Same,
}

impl Difference {
    /// The attribute name a question about this difference targets.
    pub fn attribute(&self) -> &'static str {
        match self {
            Difference::Object { .. } => "object",
            Difference::Avoid { .. } => "avoid",
            Difference::Order { .. } => "order",
            Difference::Window { .. } => "time_window",
            Difference::Stay { .. } => "stay",
            Difference::Choice { .. } => "choice",
            Difference::Repeat { .. } => "repeat",
            Difference::Same => "confirm",
        }
    }
}

/// Every difference between two aspect sets, most important first: which object, then order,
/// timing, alternatives and repetition, then what to avoid.
pub fn differences(best: &Aspects, challenger: &Aspects) -> Vec<Difference> {
    let mut out = Vec::new();
    let only = |a: &Aspects, b: &Aspects| -> Vec<String> {
        a.goals
            .keys()
            .filter(|k| !b.goals.contains_key(*k))
            .cloned()
            .collect()
    };
    let (ob, oc) = (only(best, challenger), only(challenger, best));
    if !ob.is_empty() || !oc.is_empty() {
        out.push(Difference::Object {
            only_best: ob,
            only_challenger: oc,
        });
    }
    for (first, then) in best.before.symmetric_difference(&challenger.before) {
        let both_goals = [first, then]
            .iter()
            .all(|g| best.goals.contains_key(*g) && challenger.goals.contains_key(*g));
        if both_goals {
            out.push(Difference::Order {
                first: first.clone(),
                then: then.clone(),
                in_best: best.before.contains(&(first.clone(), then.clone())),
            });
        }
    }
    for (goal, b) in &best.goals {
        if let Some(c) = challenger.goals.get(goal) {
            if !same_window(b.window, c.window) {
                out.push(Difference::Window {
                    goal: goal.clone(),
                    best: b.window,
                    challenger: c.window,
                });
            }
            if b.stay != c.stay {
                out.push(Difference::Stay {
                    goal: goal.clone(),
                    best: b.stay,
                    challenger: c.stay,
                });
            }
        }
    }
    if best.choice != challenger.choice {
        out.push(Difference::Choice {
            best_is_choice: best.choice,
        });
    }
    for goal in best.repeat.symmetric_difference(&challenger.repeat) {
        out.push(Difference::Repeat {
            goal: goal.clone(),
            in_best: best.repeat.contains(goal),
        });
    }
    // Last: a plan that keeps clear of more than asked usually still does the task, while a
    // wrong goal, order or time never does, so those are worth the earlier questions.
    for id in best.avoid.symmetric_difference(&challenger.avoid) {
        out.push(Difference::Avoid {
            id: id.clone(),
            in_best: best.avoid.contains(id),
        });
    }
    if out.is_empty() {
        out.push(Difference::Same);
    }
    out
}

fn same_window(a: Option<Interval>, b: Option<Interval>) -> bool {
    match (a, b) {
        (Some(x), Some(y)) => (x.lo - y.lo).abs() < 1e-6 && (x.hi - y.hi).abs() < 1e-6,
        (None, None) => true,
        _ => false,
    }
}

/// Whether two specifications are the same task up to the order of conjuncts and disjuncts.
pub fn same_task(a: &Spec, b: &Spec) -> bool {
    canonical(a) == canonical(b)
}

/// A printable canonical key: And/Or operands flattened and sorted.
pub fn canonical(spec: &Spec) -> String {
    match spec {
        Spec::Stl(f) => canon_stl(f),
        Spec::Ltl(f) => canon_ltl(f),
    }
}

fn canon_stl(f: &Formula) -> String {
    let iv = |i: &Interval| format!("[{},{}]", i.lo, i.hi);
    match f {
        Formula::And(v) | Formula::Or(v) => {
            let is_and = matches!(f, Formula::And(_));
            let mut parts = Vec::new();
            for p in v {
                match (p, is_and) {
                    (Formula::And(inner), true) | (Formula::Or(inner), false) => {
                        parts.extend(inner.iter().map(canon_stl))
                    }
                    _ => parts.push(canon_stl(p)),
                }
            }
            parts.sort();
            format!("{}({})", if is_and { "and" } else { "or" }, parts.join(","))
        }
        Formula::Not(a) => format!("not({})", canon_stl(a)),
        Formula::Eventually(i, a) => format!("F{}({})", iv(i), canon_stl(a)),
        Formula::Always(i, a) => format!("G{}({})", iv(i), canon_stl(a)),
        Formula::Until(i, a, b) => format!("U{}({},{})", iv(i), canon_stl(a), canon_stl(b)),
        Formula::Prop(p) => p.key(),
        other => format!("{other:?}"),
    }
}

fn canon_ltl(f: &Ltl) -> String {
    match f {
        Ltl::And(..) | Ltl::Or(..) => {
            let is_and = matches!(f, Ltl::And(..));
            let mut parts: Vec<String> =
                flatten_ltl(f, is_and).into_iter().map(canon_ltl).collect();
            parts.sort();
            format!("{}({})", if is_and { "and" } else { "or" }, parts.join(","))
        }
        Ltl::Not(a) => format!("not({})", canon_ltl(a)),
        Ltl::Finally(a) => format!("F({})", canon_ltl(a)),
        Ltl::Globally(a) => format!("G({})", canon_ltl(a)),
        Ltl::Next(a) => format!("X({})", canon_ltl(a)),
        Ltl::Until(a, b) => format!("U({},{})", canon_ltl(a), canon_ltl(b)),
        Ltl::Prop(p) => p.clone(),
        other => format!("{other:?}"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sketch::{Combine, Goal, Sketch};
    use crate::vocab::fixtures;

    fn panda() -> Vocabulary {
        Vocabulary::from_scene(&fixtures::panda())
    }

    fn spec(v: &Vocabulary, goals: &[&str], combine: Combine, avoid: &[&str]) -> Spec {
        let mut s = Sketch::new(goals.iter().map(|g| Goal::new(*g)).collect(), combine);
        s.avoid = avoid.iter().map(|a| a.to_string()).collect();
        s.compile(v)
    }

    #[test]
    fn a_sequence_reads_back_as_goals_with_an_ordering() {
        let v = panda();
        let a = Aspects::of(
            &spec(
                &v,
                &["blue_cube", "green_cylinder", "orange_cube_1"],
                Combine::Sequence,
                &["red_ball_1"],
            ),
            &v,
        );
        assert_eq!(a.goals.len(), 3);
        assert!(
            a.before
                .contains(&("blue_cube".into(), "green_cylinder".into()))
        );
        assert!(
            a.before
                .contains(&("green_cylinder".into(), "orange_cube_1".into()))
        );
        assert!(a.avoid.contains("red_ball_1"));
    }

    #[test]
    fn different_goals_are_an_object_difference() {
        let v = panda();
        let a = Aspects::of(&spec(&v, &["orange_cube_1"], Combine::All, &[]), &v);
        let b = Aspects::of(&spec(&v, &["orange_cube_2"], Combine::All, &[]), &v);
        assert_eq!(
            differences(&a, &b)[0],
            Difference::Object {
                only_best: vec!["orange_cube_1".into()],
                only_challenger: vec!["orange_cube_2".into()]
            }
        );
    }

    #[test]
    fn each_difference_type_is_found() {
        let v = panda();
        let base = spec(&v, &["blue_cube", "green_cylinder"], Combine::All, &[]);
        let ordered = spec(&v, &["blue_cube", "green_cylinder"], Combine::Sequence, &[]);
        let either = spec(&v, &["blue_cube", "green_cylinder"], Combine::Any, &[]);
        let safe = spec(
            &v,
            &["blue_cube", "green_cylinder"],
            Combine::All,
            &["red_ball_2"],
        );
        let mut timed = Sketch::new(
            vec![Goal::new("blue_cube"), Goal::new("green_cylinder")],
            Combine::All,
        );
        timed.goals[0].window = Some(Interval::new(0.0, 1.0));
        let timed = timed.compile(&v);
        let a = Aspects::of(&base, &v);
        let kind = |s: &Spec| differences(&a, &Aspects::of(s, &v))[0].attribute();
        assert_eq!(kind(&ordered), "order");
        assert_eq!(kind(&either), "choice");
        assert_eq!(kind(&safe), "avoid");
        assert_eq!(kind(&timed), "time_window");
        assert_eq!(kind(&base), "confirm");
    }

    #[test]
    fn ltl_patrol_and_until_read_back() {
        let v = Vocabulary::from_scene(&fixtures::city());
        let f = Ltl::and(
            Ltl::globally(Ltl::finally(Ltl::prop("public_library"))),
            Ltl::until(Ltl::not(Ltl::prop("cvs")), Ltl::prop("post_office")),
        );
        let a = Aspects::of(&Spec::Ltl(f), &v);
        assert!(a.repeat.contains("public_library"));
        assert!(a.before.contains(&("post_office".into(), "cvs".into())));
    }

    #[test]
    fn canonical_keys_ignore_operand_order() {
        let v = panda();
        let a = spec(
            &v,
            &["blue_cube", "green_cylinder"],
            Combine::All,
            &["red_ball_1"],
        );
        let b = spec(
            &v,
            &["green_cylinder", "blue_cube"],
            Combine::All,
            &["red_ball_1"],
        );
        assert!(same_task(&a, &b));
        let c = spec(&v, &["green_cylinder", "blue_cube"], Combine::Sequence, &[]);
        assert!(!same_task(&a, &c));
    }
}
