//! What the dialogue has taught: constraints on the intended task, each checkable against the
//! aspects of any formula. Regeneration keeps every one of them (paper §III-D).

use clarify_logic::stl::Interval;
use serde::{Deserialize, Serialize};

use crate::aspects::Aspects;

/// Tolerance when comparing times said in an answer with a formula's bounds, in seconds.
const TIME_TOLERANCE: f64 = 1e-6;

/// One learned fact about the intended task.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Constraint {
    /// The task does (or does not) reach this referent.
    Goal {
        /// Referent id.
        id: String,
        /// Whether it is a goal.
        wanted: bool,
    },
    /// The task does (or does not) keep clear of this referent.
    Avoid {
        /// Referent id.
        id: String,
        /// Whether it is avoided.
        wanted: bool,
    },
    /// `first` must be reached before `then`.
    Before {
        /// Earlier goal.
        first: String,
        /// Later goal.
        then: String,
    },
    /// `first` need not (must not be required to) come before `then`.
    NotBefore {
        /// The goal that is not required first.
        first: String,
        /// The other goal.
        then: String,
    },
    /// The goal's time window, in seconds.
    Window {
        /// Goal id.
        goal: String,
        /// The window.
        window: Interval,
    },
    /// How long to stay at the goal (`None`: no stay).
    Stay {
        /// Goal id.
        goal: String,
        /// Stay in seconds.
        stay: Option<f64>,
    },
    /// Whether the goals are alternatives.
    Choice {
        /// True: one goal is enough.
        alternatives: bool,
    },
    /// Whether a goal is visited again and again.
    Repeat {
        /// Goal id.
        goal: String,
        /// Whether it repeats.
        wanted: bool,
    },
}

impl Constraint {
    /// Whether a formula with these aspects meets the constraint; `None` when it says nothing
    /// about it.
    pub fn check(&self, a: &Aspects) -> Option<bool> {
        match self {
            Constraint::Goal { id, wanted } => Some(a.goals.contains_key(id) == *wanted),
            Constraint::Avoid { id, wanted } => Some(a.avoid.contains(id) == *wanted),
            Constraint::Before { first, then } => {
                if !a.goals.contains_key(first) || !a.goals.contains_key(then) {
                    return None;
                }
                Some(a.before.contains(&(first.clone(), then.clone())))
            }
            Constraint::NotBefore { first, then } => {
                if !a.goals.contains_key(first) || !a.goals.contains_key(then) {
                    return None;
                }
                Some(!a.before.contains(&(first.clone(), then.clone())))
            }
            Constraint::Window { goal, window } => {
                let g = a.goals.get(goal)?;
                let w = g.window?;
                Some(
                    (w.lo - window.lo).abs() < TIME_TOLERANCE
                        && (w.hi - window.hi).abs() < TIME_TOLERANCE,
                )
            }
            Constraint::Stay { goal, stay } => {
                let g = a.goals.get(goal)?;
                Some(match (g.stay, stay) {
                    (Some(x), Some(y)) => (x - y).abs() < TIME_TOLERANCE,
                    (None, None) => true,
                    _ => false,
                })
            }
            Constraint::Choice { alternatives } => {
                (a.goals.len() > 1).then_some(a.choice == *alternatives)
            }
            Constraint::Repeat { goal, wanted } => {
                a.goals.get(goal)?;
                Some(a.repeat.contains(goal) == *wanted)
            }
        }
    }

    /// Whether two constraints contradict each other, so the newer one replaces the older.
    pub fn replaces(&self, older: &Constraint) -> bool {
        use Constraint as C;
        match (self, older) {
            (C::Goal { id: a, .. }, C::Goal { id: b, .. })
            | (C::Avoid { id: a, .. }, C::Avoid { id: b, .. }) => a == b,
            (C::Window { goal: a, .. }, C::Window { goal: b, .. })
            | (C::Stay { goal: a, .. }, C::Stay { goal: b, .. })
            | (C::Repeat { goal: a, .. }, C::Repeat { goal: b, .. }) => a == b,
            (C::Choice { .. }, C::Choice { .. }) => true,
            (C::Before { first: a, then: b }, C::Before { first: c, then: d })
            | (C::Before { first: a, then: b }, C::NotBefore { first: c, then: d })
            | (C::NotBefore { first: a, then: b }, C::Before { first: c, then: d }) => {
                (a == c && b == d) || (a == d && b == c)
            }
            _ => false,
        }
    }
}

/// Adds a constraint to a learned set, replacing any older one it contradicts.
pub fn learn(set: &mut Vec<Constraint>, c: Constraint) {
    set.retain(|old| !c.replaces(old));
    set.push(c);
}

/// Utility of a formula given the constraints just learned (paper §III-D: the answer scores
/// the two contrasted specs): 0.9 if it meets every applicable one, 0.1 if it breaks any, 0.5
/// when none applies.
pub fn utility(constraints: &[Constraint], a: &Aspects) -> f64 {
    let verdicts: Vec<bool> = constraints.iter().filter_map(|c| c.check(a)).collect();
    if verdicts.is_empty() {
        0.5
    } else if verdicts.iter().all(|&v| v) {
        0.9
    } else {
        let kept = verdicts.iter().filter(|&&v| v).count() as f64 / verdicts.len() as f64;
        0.1 + 0.2 * kept
    }
}

/// Whether a formula meets every constraint that applies to it.
pub fn consistent(constraints: &[Constraint], a: &Aspects) -> bool {
    constraints.iter().all(|c| c.check(a) != Some(false))
}
