//! Questions from the structural difference of two formulas (paper §III-D: "the question
//! targets the attribute that best distinguishes the two candidate specifications"), phrased
//! in varied natural language, each with the table that says what each kind of answer means.

use clarify_bal::Question;
use clarify_logic::stl::Interval;
use rand::Rng;
use rand::seq::SliceRandom;

use crate::aspects::{Aspects, Difference};
use crate::constraints::Constraint;
use crate::grounding::describe;
use crate::text::seconds;
use crate::vocab::{Logic, Vocabulary};

/// A question together with what its possible answers teach.
#[derive(Debug, Clone, PartialEq)]
pub struct Contrast {
    /// The difference asked about.
    pub difference: Difference,
    /// The question.
    pub question: Question,
    /// What "yes" teaches.
    pub yes: Vec<Constraint>,
    /// What "no" teaches.
    pub no: Vec<Constraint>,
    /// The options in the order the question says them (referent ids or labels), and what
    /// choosing each teaches ("the first", "the second", or naming it).
    pub options: Vec<(String, Vec<Constraint>)>,
    /// What "neither"/"none" teaches.
    pub neither: Vec<Constraint>,
    /// What "both"/"all" teaches.
    pub both: Vec<Constraint>,
    /// What "either is fine"/"doesn't matter"/"any time" teaches.
    pub indifferent: Vec<Constraint>,
    /// The goal a time or stay answer is about.
    pub goal: Option<String>,
}

impl Contrast {
    fn new(difference: Difference, text: String) -> Self {
        let attribute = difference.attribute().to_string();
        Contrast {
            difference,
            question: Question { text, attribute },
            yes: vec![],
            no: vec![],
            options: vec![],
            neither: vec![],
            both: vec![],
            indifferent: vec![],
            goal: None,
        }
    }
}

fn verb(vocab: &Vocabulary, rng: &mut impl Rng) -> &'static str {
    let verbs: &[&str] = match vocab.logic {
        Logic::StlReach => &["reach", "go to", "move to", "touch"],
        Logic::StlAt => &["go to", "head to", "stop at"],
        Logic::Ltl => &["go to", "visit", "stop at"],
    };
    verbs.choose(rng).copied().unwrap_or("go to")
}

fn pick<'a>(rng: &mut impl Rng, options: &[&'a str]) -> &'a str {
    options.choose(rng).copied().unwrap_or("")
}

fn fill(template: &str, pairs: &[(&str, &str)]) -> String {
    let mut s = template.to_string();
    for (k, v) in pairs {
        s = s.replace(k, v);
    }
    let mut chars = s.chars();
    match chars.next() {
        Some(c) => c.to_uppercase().collect::<String>() + chars.as_str(),
        None => s,
    }
}

/// A window in words: "within 2 seconds", "between 1 and 2 seconds", "any time".
pub fn window_words(w: Option<Interval>, horizon: f64) -> String {
    match w {
        None => "at any time".into(),
        Some(i) if i.lo <= 1e-9 && i.hi >= horizon - 1e-9 => "at any time".into(),
        Some(i) if i.lo <= 1e-9 => format!("within {}", seconds(i.hi)),
        Some(i) if i.hi >= horizon - 1e-9 => format!("after {}", seconds(i.lo)),
        Some(i) => format!("between {} and {}", trim(i.lo), seconds(i.hi)),
    }
}

fn trim(x: f64) -> String {
    seconds(x)
        .trim_end_matches(" seconds")
        .trim_end_matches(" second")
        .to_string()
}

/// Builds the question for the most important difference between `best` and `challenger`.
pub fn contrast(
    vocab: &Vocabulary,
    best: &Aspects,
    challenger: &Aspects,
    difference: Difference,
    rng: &mut impl Rng,
) -> Contrast {
    let v = verb(vocab, rng);
    match difference.clone() {
        Difference::Object {
            only_best,
            only_challenger,
        } => object_question(vocab, difference, &only_best, &only_challenger, v, rng),
        Difference::Avoid { id, .. } => {
            let z = describe(vocab, &id, &[]);
            let t = pick(
                rng,
                &[
                    "Should I keep away from {z} the whole time?",
                    "Do I need to stay clear of {z}?",
                    "Is it important to avoid {z}?",
                    "Should I steer around {z}, or is it fine to pass close to it?",
                    "Must I keep my distance from {z}?",
                ],
            );
            let mut c = Contrast::new(difference, fill(t, &[("{z}", &z)]));
            c.yes = vec![Constraint::Avoid {
                id: id.clone(),
                wanted: true,
            }];
            c.no = vec![Constraint::Avoid {
                id: id.clone(),
                wanted: false,
            }];
            c.indifferent = c.no.clone();
            c.options = vec![(id.clone(), c.yes.clone())];
            c
        }
        Difference::Order { first, then, .. } => {
            let others = [first.clone(), then.clone()];
            let a = describe(vocab, &first, &others);
            let b = describe(vocab, &then, &others);
            let t = pick(
                rng,
                &[
                    "Which should come first: {a} or {b}?",
                    "Should I {v} {a} before {b}?",
                    "Does {a} have to come before {b}?",
                    "In what order: {a} first, or {b} first?",
                    "Do you want me to {v} {a} first and only then {b}?",
                ],
            );
            let text = fill(t, &[("{a}", &a), ("{b}", &b), ("{v}", v)]);
            let mut c = Contrast::new(difference, text);
            let ab = Constraint::Before {
                first: first.clone(),
                then: then.clone(),
            };
            let ba = Constraint::Before {
                first: then.clone(),
                then: first.clone(),
            };
            c.yes = vec![ab.clone()];
            c.no = vec![Constraint::NotBefore {
                first: first.clone(),
                then: then.clone(),
            }];
            c.options = vec![(first.clone(), vec![ab]), (then.clone(), vec![ba])];
            c.indifferent = vec![
                Constraint::NotBefore {
                    first: first.clone(),
                    then: then.clone(),
                },
                Constraint::NotBefore {
                    first: then,
                    then: first,
                },
            ];
            c
        }
        Difference::Window {
            goal,
            best: wb,
            challenger: wc,
        } => {
            let g = describe(vocab, &goal, &[]);
            let (x, y) = (
                window_words(wb, vocab.horizon),
                window_words(wc, vocab.horizon),
            );
            let t = pick(
                rng,
                &[
                    "When should I {v} {g}: {x}, or {y}?",
                    "Is there a deadline for {g}? Should it be {x}, or {y}?",
                    "How soon do you need me at {g} — {x} or {y}?",
                    "Timing question: {g} {x}, or {y}?",
                ],
            );
            let text = fill(t, &[("{g}", &g), ("{x}", &x), ("{y}", &y), ("{v}", v)]);
            let mut c = Contrast::new(difference, text);
            let whole = Interval::new(0.0, vocab.horizon);
            let as_c = |w: Option<Interval>| Constraint::Window {
                goal: goal.clone(),
                window: w.unwrap_or(whole),
            };
            c.options = vec![(x, vec![as_c(wb)]), (y, vec![as_c(wc)])];
            c.indifferent = vec![as_c(None)];
            c.goal = Some(goal);
            c
        }
        Difference::Stay {
            goal,
            best: sb,
            challenger: sc,
        } => {
            let g = describe(vocab, &goal, &[]);
            let words = |s: Option<f64>| {
                s.map_or("just touch it and move on".to_string(), |d| {
                    format!("stay there for {}", seconds(d))
                })
            };
            let (x, y) = (words(sb), words(sc));
            let t = pick(
                rng,
                &[
                    "At {g}, should I {x}, or {y}?",
                    "How long should I stay at {g}: {x}, or {y}?",
                    "Once I'm at {g}, do you want me to {x} or to {y}?",
                ],
            );
            let text = fill(t, &[("{g}", &g), ("{x}", &x), ("{y}", &y)]);
            let mut c = Contrast::new(difference, text);
            let as_c = |s: Option<f64>| Constraint::Stay {
                goal: goal.clone(),
                stay: s,
            };
            c.options = vec![(x, vec![as_c(sb)]), (y, vec![as_c(sc)])];
            let longer = match (sb, sc) {
                (Some(x), Some(y)) => Some(x.max(y)),
                (x, y) => x.or(y),
            };
            c.yes = vec![as_c(longer)];
            c.no = vec![as_c(None)];
            c.goal = Some(goal);
            c
        }
        Difference::Choice { .. } => {
            let goals: Vec<String> = best
                .goals
                .keys()
                .chain(challenger.goals.keys())
                .cloned()
                .collect();
            let mut names: Vec<String> = Vec::new();
            for gid in &goals {
                let d = describe(vocab, gid, &goals);
                if !names.contains(&d) {
                    names.push(d);
                }
            }
            let list = names.join(" and ");
            let t = pick(
                rng,
                &[
                    "Do you need me to {v} all of them ({list}), or is any one of them enough?",
                    "Should I {v} every one of {list}, or would just one do?",
                    "Is one of {list} enough, or do you need all of them?",
                ],
            );
            let text = fill(t, &[("{list}", &list), ("{v}", v)]);
            let mut c = Contrast::new(difference, text);
            let all = vec![Constraint::Choice {
                alternatives: false,
            }];
            let one = vec![Constraint::Choice { alternatives: true }];
            c.both = all.clone();
            c.options = vec![
                ("all of them".into(), all.clone()),
                ("one of them".into(), one.clone()),
            ];
            c.yes = if t.starts_with("Is one") {
                one.clone()
            } else {
                all
            };
            c.no = if t.starts_with("Is one") {
                c.both.clone()
            } else {
                one.clone()
            };
            c.indifferent = one;
            c
        }
        Difference::Repeat { goal, .. } => {
            let g = describe(vocab, &goal, &[]);
            let t = pick(
                rng,
                &[
                    "Should I keep coming back to {g} over and over, or is once enough?",
                    "Do you want me to visit {g} repeatedly, forever?",
                    "Is one visit to {g} enough, or should I keep returning?",
                ],
            );
            let mut c = Contrast::new(difference, fill(t, &[("{g}", &g)]));
            let yes = vec![Constraint::Repeat {
                goal: goal.clone(),
                wanted: true,
            }];
            let no = vec![Constraint::Repeat {
                goal: goal.clone(),
                wanted: false,
            }];
            if t.starts_with("Is one") {
                c.yes = no.clone();
                c.no = yes.clone();
            } else {
                c.yes = yes.clone();
                c.no = no.clone();
            }
            c.options = vec![("over and over".into(), yes), ("once".into(), no)];
            c
        }
        Difference::Same => {
            let text = format!("So I will {}. Is that right?", summary(vocab, best));
            Contrast::new(difference, text)
        }
    }
}

fn object_question(
    vocab: &Vocabulary,
    difference: Difference,
    only_best: &[String],
    only_challenger: &[String],
    v: &str,
    rng: &mut impl Rng,
) -> Contrast {
    match (only_best.first(), only_challenger.first()) {
        (Some(x), Some(y)) => {
            let both = [x.clone(), y.clone()];
            let (dx, dy) = (describe(vocab, x, &both), describe(vocab, y, &both));
            let t = pick(
                rng,
                &[
                    "Which one did you mean: {x} or {y}?",
                    "Just to check, should I {v} {x} or {y}?",
                    "Do you want me to {v} {x}, or {y}?",
                    "I see more than one match. Is it {x} or {y}?",
                    "Did you mean {x}, or rather {y}?",
                ],
            );
            let text = fill(t, &[("{x}", &dx), ("{y}", &dy), ("{v}", v)]);
            let mut c = Contrast::new(difference, text);
            let gx = Constraint::Goal {
                id: x.clone(),
                wanted: true,
            };
            let gy = Constraint::Goal {
                id: y.clone(),
                wanted: true,
            };
            let nx = Constraint::Goal {
                id: x.clone(),
                wanted: false,
            };
            let ny = Constraint::Goal {
                id: y.clone(),
                wanted: false,
            };
            c.options = vec![
                (x.clone(), vec![gx.clone(), ny.clone()]),
                (y.clone(), vec![gy.clone(), nx.clone()]),
            ];
            c.neither = vec![nx, ny];
            c.both = vec![gx, gy];
            c
        }
        (Some(x), None) | (None, Some(x)) => {
            let dx = describe(vocab, x, &[]);
            let t = pick(
                rng,
                &[
                    "Should I also {v} {x}?",
                    "Do you want me to {v} {x} as well?",
                    "Is {x} part of the task too?",
                    "Does the task include {x}?",
                ],
            );
            let text = fill(t, &[("{x}", &dx), ("{v}", v)]);
            let mut c = Contrast::new(difference, text);
            c.yes = vec![Constraint::Goal {
                id: x.clone(),
                wanted: true,
            }];
            c.no = vec![Constraint::Goal {
                id: x.clone(),
                wanted: false,
            }];
            c.options = vec![(x.clone(), c.yes.clone())];
            c.neither = c.no.clone();
            c
        }
        (None, None) => Contrast::new(Difference::Same, "Is this what you want?".into()),
    }
}

/// An open question (the LM baselines' free-form clarification when no slot is uncertain):
/// whatever the answer says is read as constraints directly.
pub fn open_question(rng: &mut impl Rng) -> Contrast {
    let t = pick(
        rng,
        &[
            "Is there anything else I should know, like timing, order, or things to stay away from?",
            "Did I miss anything? For example a deadline, an order, or something to avoid?",
            "Anything else about how I should do this?",
        ],
    );
    let mut c = Contrast::new(Difference::Same, t.to_string());
    c.question.attribute = "open".into();
    c
}

/// A one-line description of a task: "reach the blue cube within 2 seconds, then …".
pub fn summary(vocab: &Vocabulary, a: &Aspects) -> String {
    let goals: Vec<String> = a.goal_ids();
    let mut parts: Vec<String> = goals.iter().map(|g| goal_clause(vocab, a, g)).collect();
    if parts.is_empty() {
        parts.push("stay put".into());
    }
    let joiner = if a.choice { " or " } else { " and " };
    let mut s = parts.join(joiner);
    for (x, y) in &a.before {
        s.push_str(&format!(
            ", {} before {}",
            describe(vocab, x, &[]),
            describe(vocab, y, &[])
        ));
    }
    if !a.avoid.is_empty() {
        let avoid: Vec<String> = a.avoid.iter().map(|z| describe(vocab, z, &[])).collect();
        s.push_str(&format!(", keeping clear of {}", avoid.join(" and ")));
    }
    s
}

/// One goal of a [`summary`]: "go to the blue cube between 1 and 2 seconds and stay there for
/// 0.5 seconds", with every aspect of the goal a user would check.
pub fn goal_clause(vocab: &Vocabulary, a: &Aspects, goal: &str) -> String {
    let info = a.goals.get(goal);
    let when = window_words(info.and_then(|x| x.window), vocab.horizon);
    let mut s = format!("go to {}", describe(vocab, goal, &[]));
    if when != "at any time" {
        s.push(' ');
        s.push_str(&when);
    }
    if let Some(d) = info.and_then(|x| x.stay) {
        s.push_str(&format!(" and stay there for {}", seconds(d)));
    }
    if a.repeat.contains(goal) {
        s.push_str(" again and again");
    }
    s
}
