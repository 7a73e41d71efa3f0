//! The answer parser: free text → what it says (yes/no, "the first"/"the second", "neither",
//! "both", indifference, referents named positively or negatively, times with units, stays,
//! orderings), and the constraints that means for the question that was asked.

use clarify_logic::stl::Interval;

use crate::constraints::Constraint;
use crate::grounding::SCORE_MARGIN;
use crate::instruction::{Analysis, GoalTree, Role, analyse};
use crate::question::Contrast;
use crate::text::{is_punct, tokens};
use crate::timing::{TimeCue, time_at};
use crate::vocab::Vocabulary;

/// What an answer says, before it is read against a question.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Facts {
    /// Yes (`true`) or no (`false`), if said.
    pub yes: Option<bool>,
    /// "the first" (0), "the second" (1), …
    pub ordinal: Option<usize>,
    /// "neither", "none of them".
    pub neither: bool,
    /// "both", "all of them".
    pub both: bool,
    /// "either is fine", "doesn't matter", "any time", "no preference".
    pub indifferent: bool,
    /// "just one", "any one", "one is enough".
    pub one: bool,
    /// "forever", "over and over".
    pub repeat: bool,
    /// "once", "one time".
    pub once: bool,
    /// A window said, in seconds (`None` ends are open).
    pub window: Option<(Option<f64>, Option<f64>)>,
    /// A stay said, in seconds.
    pub stay: Option<f64>,
    /// "just touch it", "no need to stay": no stay.
    pub no_stay: bool,
    /// A keep-clear cue ("stay away", "avoid it", "careful").
    pub avoid_cue: bool,
    /// Referents a "skip …" / "leave out …" sentence names: not goals.
    pub skipped: Vec<String>,
    /// The grounded analysis of the answer (mentions with roles, orderings).
    pub analysis: Analysis,
}

const YES: &[&str] = &[
    "yes",
    "yeah",
    "yep",
    "yup",
    "sure",
    "correct",
    "right",
    "exactly",
    "definitely",
    "absolutely",
    "indeed",
    "affirmative",
    "certainly",
    "ok",
    "okay",
    "please",
    "yea",
    "aye",
    "course",
];
const NO: &[&str] = &[
    "no",
    "nope",
    "nah",
    "not",
    "never",
    "negative",
    "wrong",
    "incorrect",
];
const INDIFFERENT: &[&str] = &[
    "not matter",
    "not really matter",
    "not care",
    "s fine",
    "s ok",
    "s okay",
    "no preference",
    "either is fine",
    "either one is fine",
    "either way",
    "whatever",
    "any time",
    "anytime",
    "whenever",
    "no rush",
    "no hurry",
    "no deadline",
    "no time limit",
    "any order",
    "either order",
    "whichever",
    "up to you",
    "your call",
    "it fine",
    "is fine",
    "that fine",
    "no problem",
    "not important",
    "not a problem",
    "not needed",
    "no need",
    "not necessary",
];
const ORDINALS: &[(&str, usize)] = &[
    ("the first", 0),
    ("first one", 0),
    ("former", 0),
    ("option 1", 0),
    ("option one", 0),
    ("number 1", 0),
    ("number one", 0),
    ("the earlier", 0),
    ("the second", 1),
    ("second one", 1),
    ("latter", 1),
    ("option 2", 1),
    ("option two", 1),
    ("number 2", 1),
    ("number two", 1),
    ("the other one", 1),
    ("the later", 1),
    ("the last one", 1),
];

fn has_phrase(t: &[String], phrase: &str) -> bool {
    let words: Vec<&str> = phrase.split(' ').collect();
    t.windows(words.len())
        .any(|w| w.iter().zip(&words).all(|(a, b)| a == b))
}

/// Reads what an answer says.
pub fn parse(vocab: &Vocabulary, text: &str) -> Facts {
    let t = tokens(text);
    let mut f = Facts {
        analysis: answer_analysis(vocab, text),
        ..Facts::default()
    };
    f.indifferent = INDIFFERENT.iter().any(|p| has_phrase(&t, p));
    f.skipped = take_skipped(&mut f.analysis, &t);
    f.neither = [
        "neither",
        "none of them",
        "none of those",
        "not either",
        "nor",
    ]
    .iter()
    .any(|p| has_phrase(&t, p));
    f.both = [
        "both",
        "all of them",
        "all of those",
        "every one",
        "each of them",
        "all three",
        "all four",
        "all",
    ]
    .iter()
    .any(|p| has_phrase(&t, p));
    f.one = [
        "just one",
        "any one",
        "one is enough",
        "one of them",
        "only one",
        "one will do",
        "one would do",
        "single one",
        "either of them",
        "either one",
    ]
    .iter()
    .any(|p| has_phrase(&t, p));
    f.repeat = [
        "forever",
        "over and over",
        "again and again",
        "keep coming",
        "keep returning",
        "keep going",
        "repeatedly",
        "keep visiting",
        "indefinitely",
        "every time",
        "continuously",
    ]
    .iter()
    .any(|p| has_phrase(&t, p));
    f.once = ["once", "one time", "single visit", "one visit"]
        .iter()
        .any(|p| has_phrase(&t, p))
        && !f.repeat;
    f.no_stay = [
        "just touch",
        "no need to stay",
        "don stay",
        "not stay",
        "no stay",
        "move on",
        "right away",
        "straight away",
        "just pass",
        "just reach",
        "just go",
    ]
    .iter()
    .any(|p| has_phrase(&t, p));
    f.avoid_cue = [
        "stay away",
        "keep away",
        "avoid",
        "stay clear",
        "keep clear",
        "careful",
        "keep your distance",
        "steer clear",
        "don touch",
        "not touch",
        "don go near",
        "not go near",
        "keep off",
        "stay off",
        "not hit",
        "don hit",
        "don bump",
        "not bump",
        "keep out",
        "stay out",
    ]
    .iter()
    .any(|p| has_phrase(&t, p.replace("don ", "not ").as_str()) || has_phrase(&t, p));
    // "the first" inside a name ("the first aid point") picks no option
    let unnamed = without_names(vocab, &t);
    f.ordinal = ORDINALS
        .iter()
        .find(|(p, _)| has_phrase(&unnamed, p))
        .map(|(_, k)| *k);
    f.yes = first_polarity(&t);
    let mut i = 0;
    while i < t.len() {
        if let Some((cue, n)) = time_at(&t, i, vocab.dt) {
            match cue {
                TimeCue::Window { lo, hi } => {
                    // "after 1 s but before 3 s": a later phrase fills the bound still open
                    f.window = Some(match f.window {
                        None => (lo, hi),
                        Some((a, b)) => (a.or(lo), b.or(hi)),
                    });
                }
                TimeCue::Stay(d) => f.stay = Some(d),
            }
            i += n;
        } else {
            i += 1;
        }
    }
    if f.window.is_none() && f.stay.is_none() {
        f.window = bare_number(&t, vocab.dt);
    }
    f
}

/// The tokens with every multi-word referent name said in them blanked out, so a cue word
/// inside a name is not read as a cue.
fn without_names(vocab: &Vocabulary, t: &[String]) -> Vec<String> {
    let mut out = t.to_vec();
    for r in &vocab.referents {
        let name = tokens(&r.name);
        if name.len() < 2 {
            continue;
        }
        let mut i = 0;
        while i + name.len() <= out.len() {
            if out[i..i + name.len()] == name[..] {
                for w in &mut out[i..i + name.len()] {
                    w.clear();
                }
                i += name.len();
            } else {
                i += 1;
            }
        }
    }
    out
}

/// The analysis of an answer, each mention keeping only the referents still within
/// [`SCORE_MARGIN`] of its best: where a position word or a spelled id picked one of several
/// same-named objects, the others are no longer what the user means, and reading the answer
/// against a question's options must not fall back to them.
/// A mention that says the whole name of its strictly best match ("Canal Street", not the
/// shop on Canal Street) keeps only that one.
fn answer_analysis(vocab: &Vocabulary, text: &str) -> Analysis {
    let mut a = analyse(vocab, text);
    for m in &mut a.mentions {
        let Some(best) = m.matches.first().map(|x| x.score) else {
            continue;
        };
        m.matches.retain(|x| x.score >= best - SCORE_MARGIN - 1e-9);
        let strict = m.matches.get(1).is_none_or(|x| x.score < best - 1e-9);
        if strict && says_whole_name(vocab, &m.words, &m.matches[0].id) {
            m.matches.truncate(1);
        }
    }
    a
}

/// Whether `words` hold the whole name of `id`, in order.
fn says_whole_name(vocab: &Vocabulary, words: &[String], id: &str) -> bool {
    let Some(r) = vocab.get(id) else {
        return false;
    };
    let name: Vec<String> = tokens(&r.name)
        .into_iter()
        .filter(|w| !is_punct(w))
        .collect();
    !name.is_empty() && words.windows(name.len()).any(|w| w == name.as_slice())
}

/// The referents a "skip …" / "leave … out" sentence names, taken out of the analysis: the
/// analyser reads "skip" as keeping clear, but an answer that skips a referent only says it is
/// no goal.
fn take_skipped(a: &mut Analysis, t: &[String]) -> Vec<String> {
    let skips = |words: &[String]| {
        words.iter().any(|w| w == "skip")
            || (words.iter().any(|w| w == "leave") && words.iter().any(|w| w == "out"))
    };
    // sentences numbered as the analyser numbers them: every mark but a comma ends one
    let skipping: Vec<usize> = t
        .split(|w| is_punct(w) && w != ",")
        .enumerate()
        .filter(|(_, words)| skips(words))
        .map(|(i, _)| i)
        .collect();
    let gone: Vec<usize> = (0..a.mentions.len())
        .filter(|&i| {
            let m = &a.mentions[i];
            m.role == Role::Avoid && skipping.contains(&m.sentence)
        })
        .collect();
    let mut skipped: Vec<String> = Vec::new();
    for &i in &gone {
        if let Some(best) = a.mentions[i].matches.first()
            && !skipped.contains(&best.id)
        {
            skipped.push(best.id.clone());
        }
    }
    drop_mentions(a, &gone);
    skipped
}

/// Removes mentions from an analysis, renumbering the orderings and the goal tree that index
/// the ones kept.
fn drop_mentions(a: &mut Analysis, gone: &[usize]) {
    if gone.is_empty() {
        return;
    }
    let renumber = |i: usize| -> Option<usize> {
        (!gone.contains(&i)).then(|| i - gone.iter().filter(|&&g| g < i).count())
    };
    let pairs = |v: &[(usize, usize)]| -> Vec<(usize, usize)> {
        v.iter()
            .filter_map(|&(x, y)| Some((renumber(x)?, renumber(y)?)))
            .collect()
    };
    a.before = pairs(&a.before);
    a.precedences = pairs(&a.precedences);
    a.tree = a.tree.take().and_then(|t| renumber_tree(t, &renumber));
    let mut i = 0;
    a.mentions.retain(|_| {
        i += 1;
        !gone.contains(&(i - 1))
    });
}

fn renumber_tree(t: GoalTree, renumber: &dyn Fn(usize) -> Option<usize>) -> Option<GoalTree> {
    match t {
        GoalTree::Goal(m) => renumber(m).map(GoalTree::Goal),
        GoalTree::All(parts) => Some(GoalTree::All(
            parts
                .into_iter()
                .filter_map(|p| renumber_tree(p, renumber))
                .collect(),
        )),
        GoalTree::Any(parts) => Some(GoalTree::Any(
            parts
                .into_iter()
                .filter_map(|p| renumber_tree(p, renumber))
                .collect(),
        )),
    }
}

/// The first yes/no word, reading "not" only where it starts a clause ("not that one") so a
/// negation inside a sentence ("it does not matter") is not a "no".
fn first_polarity(t: &[String]) -> Option<bool> {
    for (i, w) in t.iter().enumerate() {
        let clause_start = i == 0 || is_punct(&t[i - 1]);
        if YES.contains(&w.as_str()) {
            // "please don't" is a refusal, "not sure" is no answer
            if w == "please" && t.get(i + 1).is_some_and(|n| n == "not") {
                return Some(false);
            }
            return Some(true);
        }
        if NO.contains(&w.as_str()) && (w != "not" || clause_start) && w != "never" {
            return Some(false);
        }
        if w == "never" && clause_start {
            return Some(false);
        }
    }
    None
}

/// A bare number with a unit ("2 seconds", "about 1.5 s") read as a deadline.
fn bare_number(t: &[String], dt: f64) -> Option<(Option<f64>, Option<f64>)> {
    t.iter().enumerate().find_map(|(i, w)| {
        let v = crate::text::number(w)?;
        let scale = crate::lexicon::unit_seconds(t.get(i + 1)?)?.unwrap_or(dt);
        Some((None, Some(v * scale)))
    })
}

/// What an answer teaches about the question it answers; empty when it cannot be read.
pub fn interpret(vocab: &Vocabulary, contrast: &Contrast, facts: &Facts) -> Vec<Constraint> {
    if contrast.question.attribute == "open"
        || (contrast.question.attribute == "confirm" && facts.yes != Some(true))
    {
        let mut out = open_constraints(facts);
        out.retain(|c| !matches!(c, Constraint::Goal { id, .. } if facts.skipped.contains(id)));
        out.extend(facts.skipped.iter().map(|id| Constraint::Goal {
            id: id.clone(),
            wanted: false,
        }));
        return out;
    }
    if let Some(goal) = &contrast.goal {
        if contrast.question.attribute == "time_window"
            && let Some((lo, hi)) = facts.window
        {
            let lo = vocab.snap(lo.unwrap_or(0.0));
            let hi = vocab.snap(hi.unwrap_or(vocab.horizon));
            let window = Interval::new(lo.min(hi), hi.max(lo));
            return vec![Constraint::Window {
                goal: goal.clone(),
                window,
            }];
        }
        if contrast.question.attribute == "stay" {
            if let Some(d) = facts.stay.or(facts.window.and_then(|w| w.1)) {
                return vec![Constraint::Stay {
                    goal: goal.clone(),
                    stay: Some(vocab.snap(d)),
                }];
            }
            if facts.no_stay {
                return vec![Constraint::Stay {
                    goal: goal.clone(),
                    stay: None,
                }];
            }
        }
    }
    if let Some(k) = facts.ordinal
        && let Some((_, c)) = contrast.options.get(k)
    {
        return c.clone();
    }
    if let Some(c) = from_mentions(contrast, facts) {
        return c;
    }
    if facts.neither && !contrast.neither.is_empty() {
        return contrast.neither.clone();
    }
    if facts.both && !contrast.both.is_empty() {
        return contrast.both.clone();
    }
    match contrast.question.attribute.as_str() {
        "choice" if facts.one => return contrast.indifferent.clone(),
        "repeat" if facts.repeat || facts.once => {
            let k = if facts.repeat { 0 } else { 1 };
            return contrast
                .options
                .get(k)
                .map(|o| o.1.clone())
                .unwrap_or_default();
        }
        "avoid" if facts.avoid_cue && facts.yes != Some(false) => return contrast.yes.clone(),
        _ => {}
    }
    if facts.indifferent && !contrast.indifferent.is_empty() {
        return contrast.indifferent.clone();
    }
    match facts.yes {
        Some(true) if !contrast.yes.is_empty() => contrast.yes.clone(),
        Some(false) if !contrast.no.is_empty() => contrast.no.clone(),
        _ => Vec::new(),
    }
}

/// Everything a free-form answer states: named goals (with their times), avoidances and
/// orderings.
pub fn open_constraints(facts: &Facts) -> Vec<Constraint> {
    let a = &facts.analysis;
    let mut out = Vec::new();
    let top = |i: usize| {
        a.mentions
            .get(i)
            .and_then(|m| m.matches.first())
            .map(|x| x.id.clone())
    };
    for m in &a.mentions {
        let Some(best) = m.matches.first() else {
            continue;
        };
        match m.role {
            Role::Avoid => {
                let plural = m.words.iter().any(|w| w.ends_with('s') && w.len() > 3);
                let ids: Vec<&str> = if plural {
                    m.matches.iter().map(|x| x.id.as_str()).collect()
                } else {
                    vec![best.id.as_str()]
                };
                for id in ids {
                    out.push(Constraint::Avoid {
                        id: id.to_string(),
                        wanted: true,
                    });
                }
            }
            Role::Goal => {
                out.push(Constraint::Goal {
                    id: best.id.clone(),
                    wanted: true,
                });
                if let Some(w) = m.window {
                    out.push(Constraint::Window {
                        goal: best.id.clone(),
                        window: w,
                    });
                }
                if let Some(d) = m.stay {
                    out.push(Constraint::Stay {
                        goal: best.id.clone(),
                        stay: Some(d),
                    });
                }
                if a.repeat {
                    out.push(Constraint::Repeat {
                        goal: best.id.clone(),
                        wanted: true,
                    });
                }
            }
        }
    }
    for &(e, l) in a.before.iter().chain(a.precedences.iter()) {
        if let (Some(first), Some(then)) = (top(e), top(l)) {
            out.push(Constraint::Before { first, then });
        }
    }
    if facts.one {
        out.push(Constraint::Choice { alternatives: true });
    }
    out
}

/// Reads referents the answer names against the question's options.
fn from_mentions(contrast: &Contrast, facts: &Facts) -> Option<Vec<Constraint>> {
    let a = &facts.analysis;
    let option_ids: Vec<&str> = contrast.options.iter().map(|(id, _)| id.as_str()).collect();
    // the best-matching option each mention names, or its top referent
    let named: Vec<(usize, String, Role)> = a
        .mentions
        .iter()
        .enumerate()
        .filter_map(|(i, m)| {
            let hit = m
                .matches
                .iter()
                .find(|x| option_ids.contains(&x.id.as_str()))
                .or(m.matches.first())?;
            Some((i, hit.id.clone(), m.role))
        })
        .collect();
    if named.is_empty() {
        return None;
    }
    let attribute = contrast.question.attribute.as_str();
    if attribute == "order" {
        if let Some(&(e, _)) = a.before.first() {
            // Among tied readings of the earlier mention, the one the question offered.
            let matches = &a.mentions.get(e)?.matches;
            let first = &matches
                .iter()
                .find(|x| option_ids.contains(&x.id.as_str()))
                .or(matches.first())?
                .id;
            return contrast
                .options
                .iter()
                .find(|(id, _)| id == first)
                .map(|o| o.1.clone());
        }
        let (_, id, _) = named
            .iter()
            .find(|(_, id, _)| option_ids.contains(&id.as_str()))?;
        // "the cafe first" names the earlier one; "the bank last" the later one
        let words: Vec<&str> = a
            .mentions
            .iter()
            .flat_map(|m| m.words.iter().map(String::as_str))
            .collect();
        let later = facts.analysis.before.is_empty() && words.contains(&"last");
        let idx = option_ids.iter().position(|o| o == id)?;
        let idx = if later { 1 - idx.min(1) } else { idx };
        return contrast.options.get(idx).map(|o| o.1.clone());
    }
    if attribute == "avoid" {
        let (_, id, role) = named
            .iter()
            .find(|(_, id, _)| option_ids.contains(&id.as_str()))?;
        let wanted = *role == Role::Avoid || facts.avoid_cue || facts.yes == Some(true);
        let wanted = wanted && facts.yes != Some(false) && !facts.indifferent;
        return Some(vec![Constraint::Avoid {
            id: id.clone(),
            wanted,
        }]);
    }
    if attribute != "object" {
        return None;
    }
    let positive: Vec<&String> = named
        .iter()
        .filter(|n| n.2 == Role::Goal)
        .map(|n| &n.1)
        .collect();
    let negative: Vec<&String> = named
        .iter()
        .filter(|n| n.2 == Role::Avoid)
        .map(|n| &n.1)
        .collect();
    let mut out = Vec::new();
    for id in &negative {
        out.push(Constraint::Goal {
            id: (*id).clone(),
            wanted: false,
        });
    }
    if let Some(id) = positive.iter().find(|id| option_ids.contains(&id.as_str())) {
        if contrast.options.len() == 1 && facts.yes == Some(false) && negative.is_empty() {
            return Some(contrast.no.clone());
        }
        let chosen = contrast
            .options
            .iter()
            .find(|(o, _)| o == *id)
            .map(|o| o.1.clone())
            .unwrap_or_default();
        out.extend(chosen);
        return Some(out);
    }
    if let Some(other) = positive.first() {
        // a referent outside the options: it is the goal, and the options are not
        out.push(Constraint::Goal {
            id: (*other).clone(),
            wanted: true,
        });
        for o in &option_ids {
            if o != other {
                out.push(Constraint::Goal {
                    id: o.to_string(),
                    wanted: false,
                });
            }
        }
        return Some(out);
    }
    (!out.is_empty()).then_some(out)
}
