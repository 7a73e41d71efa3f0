//! Turning a [`Reading`] into the words a low-initiative user would say, leaving out what
//! the chosen ambiguities hide and recording each omission as a hidden fact.

use std::cell::RefCell;
use std::collections::{BTreeMap, BTreeSet};

use rand::Rng;
use rand::seq::SliceRandom;

use super::reading::{Core, Reading, Visit};
use super::{AmbiguityKind, HiddenFact};
use crate::model::Domain;

/// What the instruction leaves out.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Omissions {
    /// Time windows and stay durations.
    pub timing: bool,
    /// The order of a sequence.
    pub order: bool,
    /// Precedence constraints ("Y before X").
    pub befores: bool,
    /// Alternatives of an `or` (only the first is named).
    pub alternatives: bool,
    /// Repetition (LTL patrolling).
    pub repeat: bool,
    /// Avoidance constraints.
    pub avoids: bool,
}

/// How each slot is named and what it grounds to.
#[derive(Debug, Clone)]
pub struct Naming {
    /// The phrase used in the instruction.
    pub phrase: String,
    /// The grounded id.
    pub id: String,
    /// Other objects the phrase also fits (a referential ambiguity when not empty).
    pub others: Vec<String>,
}

/// Renders the instruction and the facts it hides (timing, order, avoidances …).
pub fn render(
    domain: Domain,
    reading: &Reading,
    names: &BTreeMap<String, Naming>,
    omit: Omissions,
    rng: &mut impl Rng,
) -> (String, Vec<HiddenFact>) {
    let mut w = Writer {
        domain,
        names,
        omit,
        hidden: Vec::new(),
        spoken: RefCell::new(BTreeSet::new()),
    };
    let verb = *pick(rng, visit_verbs(domain));
    let (opener, end) = *pick(rng, &OPENERS);
    let mut core = reading.core.clone();
    if omit.befores {
        // Goals that only appear in an omitted precedence still have to be visited.
        let mentioned = Reading {
            core: core.clone(),
            ..Reading::default()
        }
        .goal_slots();
        for slot in reading.goal_slots() {
            if !mentioned.contains(&slot) {
                core.push(Core::Visit(Visit {
                    slot,
                    window: None,
                    stay: None,
                    repeat: false,
                }));
            }
        }
    }
    let goals = w.core_text(&core, rng);
    let mut text = format!("{opener}{verb} {goals}{end}");
    if let Some(b) = w.befores_text(&reading.befores, rng) {
        text.push(' ');
        text.push_str(&b);
    }
    if let Some(a) = w.avoids_text(&reading.avoids, rng) {
        text.push(' ');
        text.push_str(&a);
    }
    let closer = *pick(rng, &CLOSERS);
    text.push_str(closer);
    let mut hidden: Vec<HiddenFact> = w
        .spoken
        .borrow()
        .iter()
        .filter_map(|slot| names.get(slot))
        .filter(|n| !n.others.is_empty())
        .map(|n| HiddenFact {
            kind: AmbiguityKind::Referential,
            fact: format!(
                "\"{}\" means {}, not {}",
                n.phrase,
                n.id,
                n.others.join(" or ")
            ),
        })
        .collect();
    hidden.append(&mut w.hidden);
    (capitalise(&text), hidden)
}

const OPENERS: [(&str, &str); 9] = [
    ("", "."),
    ("Please ", "."),
    ("Could you ", "?"),
    ("Can you ", "?"),
    ("I need you to ", "."),
    ("Hey, ", "."),
    ("When you get a chance, ", "."),
    ("I'd like you to ", "."),
    ("Okay, so ", "."),
];

const CLOSERS: [&str; 6] = ["", "", "", " Thanks!", " Thank you.", " Cheers."];

fn visit_verbs(domain: Domain) -> &'static [&'static str] {
    match domain {
        Domain::Panda => &[
            "move the gripper to",
            "touch",
            "go to",
            "reach",
            "tap",
            "bring the hand over to",
        ],
        Domain::School | Domain::Factory => &[
            "go to",
            "head over to",
            "stop by",
            "swing by",
            "drop by",
            "make your way to",
        ],
        Domain::City => &[
            "go to", "drive to", "head to", "stop at", "visit", "swing by",
        ],
    }
}

fn pick<'a, T>(rng: &mut impl Rng, options: &'a [T]) -> &'a T {
    &options[rng.gen_range(0..options.len())]
}

fn capitalise(s: &str) -> String {
    let mut c = s.chars();
    match c.next() {
        Some(first) => first.to_uppercase().chain(c).collect(),
        None => String::new(),
    }
}

/// Seconds as a person would say them: whole numbers plain, else up to two decimals.
pub fn seconds(x: f64) -> String {
    if (x - x.round()).abs() < 1e-9 {
        format!("{}", x.round() as i64)
    } else {
        let s = format!("{x:.2}");
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    }
}

fn join_list(items: &[String], conjunction: &str) -> String {
    match items {
        [] => String::new(),
        [one] => one.clone(),
        [a, b] => format!("{a} {conjunction} {b}"),
        [init @ .., last] => format!("{}, {conjunction} {last}", init.join(", ")),
    }
}

struct Writer<'a> {
    domain: Domain,
    names: &'a BTreeMap<String, Naming>,
    omit: Omissions,
    hidden: Vec<HiddenFact>,
    /// Slots whose phrase made it into the text.
    spoken: RefCell<BTreeSet<String>>,
}

impl Writer<'_> {
    fn phrase(&self, slot: &str) -> String {
        self.spoken.borrow_mut().insert(slot.to_string());
        self.names
            .get(slot)
            .map(|n| n.phrase.clone())
            .unwrap_or_else(|| slot.to_string())
    }

    fn id(&self, slot: &str) -> String {
        self.names
            .get(slot)
            .map(|n| n.id.clone())
            .unwrap_or_else(|| slot.to_string())
    }

    fn hide(&mut self, kind: AmbiguityKind, fact: String) {
        self.hidden.push(HiddenFact { kind, fact });
    }

    fn core_text(&mut self, core: &[Core], rng: &mut impl Rng) -> String {
        if !core.is_empty() && core.iter().all(|c| matches!(c, Core::Visit(v) if v.repeat)) {
            return self.patrol_text(core, rng);
        }
        let parts: Vec<String> = core.iter().map(|c| self.part_text(c, 0, rng)).collect();
        join_list(&parts, "and")
    }

    fn patrol_text(&mut self, core: &[Core], rng: &mut impl Rng) -> String {
        let slots: Vec<String> = core
            .iter()
            .filter_map(|c| match c {
                Core::Visit(v) => Some(v.slot.clone()),
                _ => None,
            })
            .collect();
        let list = join_list(
            &slots.iter().map(|s| self.phrase(s)).collect::<Vec<_>>(),
            "and",
        );
        if self.omit.repeat {
            let ids: Vec<String> = slots.iter().map(|s| self.id(s)).collect();
            self.hide(
                AmbiguityKind::Preference,
                format!(
                    "keep returning to {} forever, not just once",
                    ids.join(", ")
                ),
            );
            return list;
        }
        let forms = [
            format!("{list}, and keep cycling between them"),
            format!("{list} over and over again"),
            format!("{list}, back and forth, and don't stop"),
        ];
        pick(rng, &forms).clone()
    }

    fn part_text(&mut self, core: &Core, depth: usize, rng: &mut impl Rng) -> String {
        match core {
            Core::Visit(v) => self.visit_text(v, false, rng),
            Core::Sequence(vs) => self.sequence_text(vs, rng),
            Core::Tree { all: true, parts } => {
                let texts: Vec<String> = parts
                    .iter()
                    .map(|p| self.part_text(p, depth + 1, rng))
                    .collect();
                if depth > 0 && texts.len() == 2 {
                    format!("both {} and {}", texts[0], texts[1])
                } else {
                    join_list(&texts, "and")
                }
            }
            Core::Tree { all: false, parts } => {
                if self.omit.alternatives && !parts.is_empty() {
                    let rest: Vec<String> = parts[1..].iter().map(|p| self.core_ids(p)).collect();
                    self.hide(
                        AmbiguityKind::Preference,
                        format!(
                            "instead of {}, {} would do as well",
                            self.core_ids(&parts[0]),
                            rest.join(" or ")
                        ),
                    );
                    return self.part_text(&parts[0], depth + 1, rng);
                }
                let texts: Vec<String> = parts
                    .iter()
                    .map(|p| self.part_text(p, depth + 1, rng))
                    .collect();
                let either = join_list(&texts, "or");
                if rng.gen_bool(0.5) {
                    format!("either {either}")
                } else {
                    format!("{either}, whichever is easier")
                }
            }
        }
    }

    fn core_ids(&self, core: &Core) -> String {
        match core {
            Core::Visit(v) => self.id(&v.slot),
            Core::Sequence(vs) => vs
                .iter()
                .map(|v| self.id(&v.slot))
                .collect::<Vec<_>>()
                .join(" then "),
            Core::Tree { all, parts } => {
                let word = if *all { " and " } else { " or " };
                let inner: Vec<String> = parts.iter().map(|p| self.core_ids(p)).collect();
                format!("({})", inner.join(word))
            }
        }
    }

    fn visit_text(&mut self, v: &Visit, relative: bool, rng: &mut impl Rng) -> String {
        let mut text = self.phrase(&v.slot);
        let id = self.id(&v.slot);
        if let Some((lo, hi)) = v.window {
            let when = if relative {
                " after the previous one"
            } else {
                ""
            };
            if self.omit.timing {
                self.hide(
                    AmbiguityKind::Preference,
                    format!(
                        "reach {id} between {} and {} s{when}",
                        seconds(lo),
                        seconds(hi)
                    ),
                );
            } else {
                text.push_str(&window_text(lo, hi, relative, rng));
            }
        }
        if let Some(d) = v.stay {
            if self.omit.timing {
                self.hide(
                    AmbiguityKind::Preference,
                    format!("stay at {id} for {} s once there", seconds(d)),
                );
            } else {
                text.push_str(&stay_text(self.domain, d, rng));
            }
        }
        text
    }

    fn sequence_text(&mut self, vs: &[Visit], rng: &mut impl Rng) -> String {
        if self.omit.order {
            let ids: Vec<String> = vs.iter().map(|v| self.id(&v.slot)).collect();
            self.hide(
                AmbiguityKind::Preference,
                format!("the order {}", ids.join(" → ")),
            );
            let mut shuffled: Vec<&Visit> = vs.iter().collect();
            shuffled.shuffle(rng);
            let texts: Vec<String> = shuffled
                .into_iter()
                .map(|v| self.visit_text(v, true, rng))
                .collect();
            return join_list(&texts, "and");
        }
        let mut out = String::new();
        let n = vs.len();
        for (k, v) in vs.iter().enumerate() {
            let item = self.visit_text(v, k > 0, rng);
            let lead = if k == 0 {
                *pick(rng, &["", "first "])
            } else if k + 1 == n {
                *pick(rng, &[", and finally ", ", and then ", ", then "])
            } else {
                *pick(rng, &[", then ", ", after that ", ", next "])
            };
            out.push_str(lead);
            out.push_str(&item);
        }
        out
    }

    fn befores_text(&mut self, befores: &[(String, String)], rng: &mut impl Rng) -> Option<String> {
        if befores.is_empty() {
            return None;
        }
        if self.omit.befores {
            for (a, b) in befores {
                let (a, b) = (self.id(a), self.id(b));
                self.hide(
                    AmbiguityKind::Preference,
                    format!("{a} must be reached before {b} is entered"),
                );
            }
            return None;
        }
        let sentences: Vec<String> = befores
            .iter()
            .map(|(a, b)| {
                let (a, b) = (self.phrase(a), self.phrase(b));
                let forms = [
                    format!("Make sure you've been to {a} before you go to {b}."),
                    format!("Don't go to {b} until you've visited {a}."),
                    format!("{} has to come before {b}.", capitalise(&a)),
                    format!("Only go to {b} once you've been to {a}."),
                ];
                pick(rng, &forms).clone()
            })
            .collect();
        Some(sentences.join(" "))
    }

    fn avoids_text(&mut self, avoids: &[String], rng: &mut impl Rng) -> Option<String> {
        if avoids.is_empty() {
            return None;
        }
        if self.omit.avoids {
            for o in avoids {
                let id = self.id(o);
                self.hide(
                    AmbiguityKind::Safety,
                    format!("keep away from {id} the whole time"),
                );
            }
            return None;
        }
        let list = join_list(
            &avoids.iter().map(|o| self.phrase(o)).collect::<Vec<_>>(),
            "and",
        );
        let forms: &[String] = &match self.domain {
            Domain::Panda => vec![
                format!("Stay clear of {list}."),
                format!("Don't bump into {list}."),
                format!("Keep the arm away from {list}."),
                format!("Careful not to hit {list}."),
            ],
            Domain::School | Domain::Factory => vec![
                format!("Keep out of {list}."),
                format!("Stay away from {list}."),
                format!("Don't go through {list}."),
                format!("Avoid {list} the whole way."),
            ],
            Domain::City => vec![
                format!("Never pass by {list}."),
                format!("Stay away from {list}."),
                format!("Avoid {list} the whole time."),
                format!("Don't go anywhere near {list}."),
            ],
        };
        Some(pick(rng, forms).clone())
    }
}

fn window_text(lo: f64, hi: f64, relative: bool, rng: &mut impl Rng) -> String {
    let (lo_s, hi_s) = (seconds(lo), seconds(hi));
    let forms: Vec<String> = if (hi - lo).abs() < 1e-9 {
        if relative {
            vec![format!(" exactly {lo_s} s later")]
        } else {
            vec![
                format!(" at exactly {lo_s} s"),
                format!(" right at the {lo_s} s mark"),
            ]
        }
    } else if relative {
        if lo <= 1e-9 {
            vec![
                format!(" within {hi_s} s"),
                format!(" no more than {hi_s} seconds later"),
            ]
        } else {
            vec![
                format!(" {lo_s} to {hi_s} s later"),
                format!(" between {lo_s} and {hi_s} seconds later"),
            ]
        }
    } else if lo <= 1e-9 {
        vec![
            format!(" within {hi_s} s"),
            format!(" in the first {hi_s} seconds"),
            format!(" no later than {hi_s} seconds from now"),
        ]
    } else {
        vec![
            format!(" between {lo_s} and {hi_s} s from now"),
            format!(" sometime after {lo_s} s but before {hi_s} s"),
            format!(" not before {lo_s} s and not after {hi_s} s"),
        ]
    };
    pick(rng, &forms).clone()
}

fn stay_text(domain: Domain, d: f64, rng: &mut impl Rng) -> String {
    let d = seconds(d);
    let forms = match domain {
        Domain::Panda => [
            format!(" and hold the gripper there for {d} s"),
            format!(" and keep it there for {d} seconds"),
            format!(" and stay there for {d} s"),
        ],
        _ => [
            format!(" and wait there for {d} s"),
            format!(" and stay there about {d} seconds"),
            format!(" and hang around for {d} s"),
        ],
    };
    pick(rng, &forms).clone()
}
