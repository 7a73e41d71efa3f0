//! Round trip of the simulated user's words: for every referent of many scenes, the phrase
//! `describe` gives it must ground back to it, and every sentence the rule-based user builds
//! around that phrase (corrections, volunteered facts, object choices, orderings) must read
//! back, through `answer::parse` and `answer::interpret`, as constraints on exactly that
//! referent with the window, stay or order it said. A miss here makes a dialogue loop: the
//! user repeats a correction the robot keeps learning about the wrong object.
//!
//! The default test asserts a floor per domain and template; to print the table:
//! `cargo test --release -p clarify-lang --test answer_roundtrip -- --nocapture`
//! (`CLARIFY_ROUNDTRIP_VERBOSE=1` prints every miss).

use std::collections::BTreeMap;

use clarify_bal::Question;
use clarify_lang::answer::{interpret, parse};
use clarify_lang::aspects::Difference;
use clarify_lang::constraints::Constraint;
use clarify_lang::grounding::{describe, ground_expression};
use clarify_lang::question::{Contrast, window_words};
use clarify_lang::text::{seconds, tokens};
use clarify_lang::vocab::{Logic, Referent, Vocabulary};
use clarify_logic::stl::Interval;

/// The least fraction of sentences of one template in one domain that must read back right.
const FLOOR: f64 = 0.995;

/// Templates whose misses lie outside the reading side, with a looser floor until fixed there:
/// a volunteered "Go to X before Y" in `users.rs` describes X and Y only against each other
/// (`describe(…, &pair)`), which in an open answer can fit a third same-named object; and an
/// ordering answer whose first mention ties two same-named objects is read by `interpret`
/// through its top match rather than the option among them.
const OWNED_ELSEWHERE: &[(&str, f64)] = &[
    ("Go to {d} before {e}. (pair)", 0.98),
    ("{d} first, then {o}.", 0.99),
    ("First {d}, then {o}.", 0.99),
];

/// City maps the test walks (a spread of sizes and naming styles).
const CITY_MAPS: &[&str] = &[
    "boston",
    "chicago_1",
    "new_york_1",
    "san_diego_1",
    "seattle",
    "auckland",
    "blackstone",
];

/// The openers `RuleUser::decorate` puts before an answer, and the "Not quite." of a
/// correction; each sentence gets one, in turn.
const OPENERS: &[&str] = &["", "Hmm, ", "Well, ", "Oh, ", "I think ", "Not quite. "];

fn scenes() -> Vec<clarify_scene::Scene> {
    let mut names: Vec<String> = (0..40).map(|s| format!("panda:{s}")).collect();
    names.push("school".into());
    names.push("factory".into());
    names.extend(CITY_MAPS.iter().map(|m| format!("city:{m}")));
    names
        .iter()
        .map(|n| clarify_scene::load(n).unwrap_or_else(|e| panic!("scene {n}: {e}")))
        .collect()
}

/// Per (domain, template): sentences tried, sentences misread.
#[derive(Default)]
struct Tally {
    cells: BTreeMap<(String, String), (usize, usize)>,
    verbose: bool,
}

impl Tally {
    fn record(&mut self, domain: &str, template: &str, ok: bool, what: impl FnOnce() -> String) {
        let cell = self
            .cells
            .entry((domain.to_string(), template.to_string()))
            .or_default();
        cell.0 += 1;
        if !ok {
            cell.1 += 1;
            if self.verbose {
                println!("MISS [{domain}] {template}: {}", what());
            }
        }
    }

    fn print(&self) {
        println!(
            "{:<10} {:<44} {:>6} {:>6} {:>8}",
            "domain", "template", "n", "miss", "rate"
        );
        for ((d, t), (n, miss)) in &self.cells {
            let rate = *miss as f64 / (*n).max(1) as f64;
            println!("{d:<10} {t:<44} {n:>6} {miss:>6} {:>7.2}%", rate * 100.0);
        }
    }
}

fn contrast(attribute: &str, difference: Difference) -> Contrast {
    Contrast {
        difference,
        question: Question {
            text: String::new(),
            attribute: attribute.into(),
        },
        yes: vec![],
        no: vec![],
        options: vec![],
        neither: vec![],
        both: vec![],
        indifferent: vec![],
        goal: None,
    }
}

fn open() -> Contrast {
    contrast("open", Difference::Same)
}

fn goal(id: &str, wanted: bool) -> Constraint {
    Constraint::Goal {
        id: id.into(),
        wanted,
    }
}

/// Whether `got` says exactly `expected`: each expected constraint, and nothing else except
/// a repeated one or a plain "it is a goal" about a referent the sentence is about.
fn says_exactly(got: &[Constraint], expected: &[Constraint]) -> bool {
    let about: Vec<&str> = expected
        .iter()
        .filter_map(|c| match c {
            Constraint::Goal { id, .. } => Some(id.as_str()),
            Constraint::Window { goal, .. } | Constraint::Stay { goal, .. } => Some(goal.as_str()),
            Constraint::Before { first, .. } => Some(first.as_str()),
            _ => None,
        })
        .chain(expected.iter().filter_map(|c| match c {
            Constraint::Before { then, .. } => Some(then.as_str()),
            _ => None,
        }))
        .collect();
    let same = |a: &Constraint, b: &Constraint| match (a, b) {
        (Constraint::Window { goal: g, window: w }, Constraint::Window { goal: h, window: v }) => {
            g == h && (w.lo - v.lo).abs() < 1e-6 && (w.hi - v.hi).abs() < 1e-6
        }
        (Constraint::Stay { goal: g, stay: s }, Constraint::Stay { goal: h, stay: t }) => {
            g == h
                && match (s, t) {
                    (Some(x), Some(y)) => (x - y).abs() < 1e-6,
                    (None, None) => true,
                    _ => false,
                }
        }
        _ => a == b,
    };
    let all_said = expected.iter().all(|e| got.iter().any(|g| same(g, e)));
    let nothing_else = got.iter().all(|g| {
        expected.iter().any(|e| same(g, e))
            || matches!(g, Constraint::Goal { id, wanted: true } if about.contains(&id.as_str()))
    });
    all_said && nothing_else
}

/// Goal referents of the same name as `r` first, then the rest, without `r`.
fn neighbours<'a>(vocab: &'a Vocabulary, r: &Referent, goal_only: bool) -> Vec<&'a Referent> {
    let mut out: Vec<&Referent> = vocab
        .referents
        .iter()
        .filter(|o| o.id != r.id && (o.goal_ok || !goal_only))
        .collect();
    out.sort_by_key(|o| !o.name.eq_ignore_ascii_case(&r.name));
    out
}

/// A window, a stay and the words for them, varied with the referent's index.
fn timing(vocab: &Vocabulary, k: usize) -> (Interval, f64) {
    let h = vocab.horizon;
    let lo = vocab.snap(h * (0.1 + 0.05 * (k % 7) as f64));
    let hi = vocab
        .snap(h * (0.55 + 0.05 * (k % 8) as f64))
        .max(lo + vocab.dt);
    let stay = vocab.snap(h * (0.05 + 0.02 * (k % 5) as f64)).max(vocab.dt);
    (Interval::new(lo, hi), stay)
}

/// The sentences of the open reading (corrections of a summary, volunteered facts), each with
/// what it must teach.
fn open_sentences(
    vocab: &Vocabulary,
    r: &Referent,
    k: usize,
) -> Vec<(&'static str, String, Vec<Constraint>)> {
    let id = r.id.as_str();
    let d = describe(vocab, id, &[]);
    let mut out = Vec::new();
    if r.goal_ok {
        out.push((
            "I want you to go to {d}.",
            format!("I want you to go to {d}."),
            vec![goal(id, true)],
        ));
        out.push(("Skip {d}.", format!("Skip {d}."), vec![goal(id, false)]));
        out.push((
            "Keep visiting {d} forever.",
            format!("Keep visiting {d} forever."),
            vec![
                goal(id, true),
                Constraint::Repeat {
                    goal: id.into(),
                    wanted: true,
                },
            ],
        ));
        if vocab.logic != Logic::Ltl {
            let (w, stay) = timing(vocab, k);
            let window = Constraint::Window {
                goal: id.into(),
                window: w,
            };
            let stay_c = Constraint::Stay {
                goal: id.into(),
                stay: Some(stay),
            };
            let within = Interval::new(0.0, w.hi);
            let after = Interval::new(w.lo, vocab.horizon);
            let ww = |i: Interval| window_words(Some(i), vocab.horizon);
            out.push((
                "Go to {d} between A and B seconds.",
                format!("Go to {d} {}.", ww(w)),
                vec![goal(id, true), window.clone()],
            ));
            out.push((
                "Go to {d} within B seconds.",
                format!("Go to {d} {}.", ww(within)),
                vec![
                    goal(id, true),
                    Constraint::Window {
                        goal: id.into(),
                        window: within,
                    },
                ],
            ));
            out.push((
                "Go to {d} after A seconds.",
                format!("Go to {d} {}.", ww(after)),
                vec![
                    goal(id, true),
                    Constraint::Window {
                        goal: id.into(),
                        window: after,
                    },
                ],
            ));
            out.push((
                "Go to {d} between A and B s and stay C s.",
                format!("Go to {d} {} and stay there for {}.", ww(w), seconds(stay)),
                vec![goal(id, true), window, stay_c.clone()],
            ));
            out.push((
                "Go to {d} and stay there for C seconds.",
                format!("Go to {d} and stay there for {}.", seconds(stay)),
                vec![goal(id, true), stay_c.clone()],
            ));
            out.push((
                "At {d}, stay there for C seconds.",
                format!("At {d}, stay there for {}.", seconds(stay)),
                vec![goal(id, true), stay_c],
            ));
        }
        if let Some(e) = neighbours(vocab, r, true).first() {
            let before = Constraint::Before {
                first: id.into(),
                then: e.id.clone(),
            };
            let expected = vec![goal(id, true), goal(&e.id, true), before];
            let de = describe(vocab, &e.id, &[]);
            out.push((
                "Go to {d} before {e}.",
                format!("Go to {d} before {de}."),
                expected.clone(),
            ));
            let pair = [r.id.clone(), e.id.clone()];
            out.push((
                "Go to {d} before {e}. (pair)",
                format!(
                    "Go to {} before {}.",
                    describe(vocab, id, &pair),
                    describe(vocab, &e.id, &pair)
                ),
                expected,
            ));
        }
    }
    if r.avoid_ok {
        out.push((
            "Stay away from {d}.",
            format!("Stay away from {d}."),
            vec![Constraint::Avoid {
                id: id.into(),
                wanted: true,
            }],
        ));
    }
    out
}

/// The object question "is it X or Y?" with `id` and `other` as its options.
fn which_one(id: &str, other: &str) -> Contrast {
    let mut c = contrast(
        "object",
        Difference::Object {
            only_best: vec![id.into()],
            only_challenger: vec![other.into()],
        },
    );
    c.options = vec![
        (id.into(), vec![goal(id, true), goal(other, false)]),
        (other.into(), vec![goal(other, true), goal(id, false)]),
    ];
    c.neither = vec![goal(id, false), goal(other, false)];
    c.both = vec![goal(id, true), goal(other, true)];
    c
}

/// The answers to object and order questions about `r`, each with its question and what it
/// must teach.
fn question_answers(
    vocab: &Vocabulary,
    r: &Referent,
) -> Vec<(&'static str, String, Contrast, Vec<Constraint>)> {
    let id = r.id.as_str();
    let mut out = Vec::new();
    if !r.goal_ok {
        return out;
    }
    let near = neighbours(vocab, r, true);
    if let Some(o) = near.first() {
        let pair = [r.id.clone(), o.id.clone()];
        let d = describe(vocab, id, &pair);
        let c = which_one(&o.id, id);
        let expected = vec![goal(id, true), goal(&o.id, false)];
        for t in [
            "{d}.",
            "I meant {d}.",
            "{d}, please.",
            "The one I want is {d}.",
            "Definitely {d}.",
            "Go for {d}.",
        ] {
            let text = capitalise(&t.replace("{d}", &d));
            out.push((t, text, c.clone(), expected.clone()));
        }
        let mut order = contrast(
            "order",
            Difference::Order {
                first: o.id.clone(),
                then: id.into(),
                in_best: true,
            },
        );
        let ab = Constraint::Before {
            first: o.id.clone(),
            then: id.into(),
        };
        let ba = Constraint::Before {
            first: id.into(),
            then: o.id.clone(),
        };
        order.yes = vec![ab.clone()];
        order.options = vec![(o.id.clone(), vec![ab]), (id.into(), vec![ba.clone()])];
        let od = describe(vocab, &o.id, &pair);
        for t in [
            "{d} first.",
            "Start with {d}.",
            "{d} first, then {o}.",
            "First {d}, then {o}.",
            "{d} has to come first.",
        ] {
            let text = capitalise(&t.replace("{d}", &d).replace("{o}", &od));
            out.push((t, text, order.clone(), vec![ba.clone()]));
        }
    }
    if let [a, b, ..] = near.as_slice() {
        let d = describe(vocab, id, &[]);
        let c = which_one(&a.id, &b.id);
        let expected = vec![goal(id, true), goal(&a.id, false), goal(&b.id, false)];
        for t in [
            "Neither, I meant {d}.",
            "Neither of those. It's {d}.",
            "None of them, {d}.",
        ] {
            out.push((t, t.replace("{d}", &d), c.clone(), expected.clone()));
        }
    }
    let d = describe(vocab, id, &[]);
    let mut single = contrast(
        "object",
        Difference::Object {
            only_best: vec![id.into()],
            only_challenger: vec![],
        },
    );
    single.yes = vec![goal(id, true)];
    single.no = vec![goal(id, false)];
    single.options = vec![(id.into(), single.yes.clone())];
    single.neither = single.no.clone();
    for t in ["No, not {d}.", "No, leave {d} out."] {
        out.push((
            t,
            t.replace("{d}", &d),
            single.clone(),
            vec![goal(id, false)],
        ));
    }
    out
}

fn capitalise(s: &str) -> String {
    let mut c = s.chars();
    match c.next() {
        Some(f) => f.to_uppercase().collect::<String>() + c.as_str(),
        None => String::new(),
    }
}

/// `RuleUser::decorate`'s lowering of the first letter after an opener.
fn open_with(opener: &str, sentence: &str) -> String {
    if opener.is_empty() || opener.ends_with(". ") || sentence.starts_with("I ") {
        return format!("{opener}{sentence}");
    }
    let mut c = sentence.chars();
    match c.next() {
        Some(f) => format!("{opener}{}{}", f.to_lowercase(), c.as_str()),
        None => opener.to_string(),
    }
}

fn run() -> Tally {
    let mut tally = Tally {
        verbose: std::env::var("CLARIFY_ROUNDTRIP_VERBOSE").is_ok_and(|v| v == "1"),
        ..Tally::default()
    };
    let mut turn = 0usize;
    for scene in scenes() {
        let vocab = Vocabulary::from_scene(&scene);
        let domain = format!("{:?}", vocab.domain).to_lowercase();
        for (k, r) in vocab.referents.iter().enumerate() {
            let d = describe(&vocab, &r.id, &[]);
            let m = ground_expression(&vocab, &tokens(&d));
            let strictly_first = m.first().is_some_and(|x| x.id == r.id)
                && m.get(1).is_none_or(|y| y.score < m[0].score - 1e-9);
            tally.record(&domain, "ground(describe(id))", strictly_first, || {
                format!("{}: {d:?} -> {m:?}", scene.name)
            });
            for (template, sentence, expected) in open_sentences(&vocab, r, k) {
                let text = open_with(OPENERS[turn % OPENERS.len()], &sentence);
                turn += 1;
                let got = interpret(&vocab, &open(), &parse(&vocab, &text));
                let ok = says_exactly(&got, &expected);
                tally.record(&domain, template, ok, || {
                    format!("{}: {text:?} -> {got:?}, want {expected:?}", scene.name)
                });
            }
            for (template, sentence, c, expected) in question_answers(&vocab, r) {
                // a correction's "Not quite." only opens a summary's answer
                let text = open_with(OPENERS[turn % (OPENERS.len() - 1)], &sentence);
                turn += 1;
                let got = interpret(&vocab, &c, &parse(&vocab, &text));
                let ok = says_exactly(&got, &expected);
                tally.record(&domain, template, ok, || {
                    format!("{}: {text:?} -> {got:?}, want {expected:?}", scene.name)
                });
            }
        }
    }
    tally
}

#[test]
fn the_users_descriptions_and_answers_read_back_to_the_same_referent() {
    let tally = run();
    tally.print();
    let below: Vec<String> = tally
        .cells
        .iter()
        .filter(|((_, t), (n, miss))| {
            let floor = OWNED_ELSEWHERE
                .iter()
                .find(|(o, _)| o == t)
                .map_or(FLOOR, |(_, f)| *f);
            1.0 - *miss as f64 / ((*n).max(1) as f64) < floor
        })
        .map(|((d, t), (n, miss))| format!("{d} / {t}: {miss} of {n} misread"))
        .collect();
    assert!(below.is_empty(), "below the floor: {below:#?}");
}
