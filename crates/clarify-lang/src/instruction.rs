//! Analysis of an instruction: referring expressions grounded to referents, each with its role
//! (goal or avoidance), time window and stay, plus the order, alternative, precedence, safety
//! and repetition cues that relate them. Candidate construction enumerates what the analysis
//! leaves open.

mod list;

pub use list::GoalTree;

use clarify_logic::stl::Interval;

use crate::grounding::{Match, ground_expression};
use crate::lexicon::{Cue, STAY_VERBS, VERBS, descriptor_at, phrase_at};
use crate::sketch::Combine;
use crate::text::{is_punct, tokens};
use crate::timing::{TimeCue, time_at};
use crate::vocab::Vocabulary;
use list::Symbol;

/// Whether a mention is something to reach or something to keep clear of.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Role {
    /// Reach it.
    Goal,
    /// Keep clear of it.
    Avoid,
}

/// One grounded referring expression.
#[derive(Debug, Clone, PartialEq)]
pub struct Mention {
    /// The words of the expression as said.
    pub words: Vec<String>,
    /// The referents it may mean, best first, with match scores.
    pub matches: Vec<Match>,
    /// Goal or avoidance.
    pub role: Role,
    /// A time window said for it, in seconds (`hi` = horizon when only a lower bound was said).
    pub window: Option<Interval>,
    /// A stay said for it, in seconds.
    pub stay: Option<f64>,
    /// Which sentence it is in.
    pub sentence: usize,
}

/// What the instruction says, before any choice among its readings.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Analysis {
    /// Grounded mentions, in the order said.
    pub mentions: Vec<Mention>,
    /// Strict orderings between goal mentions (indices into `mentions`): earlier, later.
    pub before: Vec<(usize, usize)>,
    /// Precedences "don't X until Y": (Y, X) as indices, X not reached before Y.
    pub precedences: Vec<(usize, usize)>,
    /// How the goals combine, where a cue said so.
    pub combine: Option<Combine>,
    /// How the goal list nests, when it offers alternatives ("either both A and B or C").
    pub tree: Option<GoalTree>,
    /// A safety cue that names no referent ("carefully", "don't knock anything over").
    pub careful: bool,
    /// A repetition cue ("keep visiting", "forever").
    pub repeat: bool,
    /// Expressions that grounded to nothing (for error messages and LLM repair prompts).
    pub unknown: Vec<String>,
}

impl Analysis {
    /// Indices of the goal mentions.
    pub fn goal_indices(&self) -> Vec<usize> {
        (0..self.mentions.len())
            .filter(|&i| self.mentions[i].role == Role::Goal)
            .collect()
    }
}

/// Scanner state between tokens.
#[derive(Default)]
struct Scan {
    buffer: Vec<String>,
    negate: bool,
    avoid: bool,
    negated_since: Option<usize>,
    then: bool,
    first: bool,
    last: bool,
    before_of: Option<usize>,
    after_of: Option<usize>,
    /// A sentence-initial "after"/"before": (is_after, the mention it introduced)
    clause: Option<(bool, Option<usize>)>,
    until_of: Option<usize>,
    pending_time: Option<TimeCue>,
    stay_verb: bool,
    sentence: usize,
    sentence_start: usize,
    /// The list's goals and connectives so far, over all sentences.
    symbols: Vec<Symbol>,
}

/// Analyses an instruction against a scene's vocabulary.
pub fn analyse(vocab: &Vocabulary, instruction: &str) -> Analysis {
    let t = tokens(instruction);
    let mut a = Analysis::default();
    let mut s = Scan::default();
    let mut i = 0;
    let names = name_sequences(vocab);
    // where the last name that held a cue word or a mark ended: its "." ("Sew Ying Chong
    // Co.") ends no sentence
    let mut name_end = None;
    while i < t.len() {
        // a name that contains cue words ("first aid point", "Bank of America") is one phrase
        if let Some(n) = names.iter().find(|n| t[i..].starts_with(n)).map(Vec::len) {
            s.buffer
                .extend(t[i..i + n].iter().filter(|w| !is_punct(w)).cloned());
            i += n;
            name_end = Some(i);
            continue;
        }
        // a location phrase continues the expression even where it holds a verb ("closest to
        // you", "at the back left")
        if !s.buffer.is_empty()
            && let Some((words, n)) = descriptor_at(&t, i)
        {
            s.buffer.extend(words.iter().map(|w| w.to_string()));
            i += n;
            continue;
        }
        if let Some((cue, n)) = time_at(&t, i, vocab.dt) {
            flush(vocab, &mut a, &mut s);
            // "not before 1 s and not after 2 s": that "and" joined two bounds, not two goals
            drop_trailing_and(&mut s);
            attach_time(vocab, &mut a, &mut s, cue);
            i += n;
            continue;
        }
        if is_punct(&t[i]) {
            flush(vocab, &mut a, &mut s);
            // a comma continues a list ("avoid A, B, and C"); other marks end the sentence
            if t[i] == "," {
                s.symbols.push(Symbol::Comma);
            } else {
                s.symbols.push(Symbol::End);
                end_sentence(&mut s, a.mentions.len());
            }
            i += 1;
            continue;
        }
        if let Some((cue, n)) = phrase_at(&t, i) {
            let before = a.mentions.len();
            flush(vocab, &mut a, &mut s);
            let after_mark = i > 0 && is_punct(&t[i - 1]) && name_end != Some(i);
            let at_clause_start = i == 0 || after_mark || s.sentence_start == a.mentions.len();
            let bare_answer = cue == Cue::Not && t.get(i + n).is_none_or(|x| is_punct(x));
            if cue == Cue::First && a.mentions.len() > before {
                // "X first, then Y": X was the first; what follows comes after it
                s.then = true;
            } else if !bare_answer {
                // a bare "No," or "Neither," answers a question; it negates no referent
                apply_cue(&mut a, &mut s, cue, at_clause_start);
            }
            match cue {
                Cue::And => s.symbols.push(Symbol::And),
                Cue::Or => s.symbols.push(Symbol::Or),
                Cue::Both => s.symbols.push(Symbol::Both),
                _ => {}
            }
            i += n;
            continue;
        }
        let w = t[i].as_str();
        if VERBS.contains(&w) && !adjective_use(vocab, &s.buffer, w) {
            flush(vocab, &mut a, &mut s);
            if STAY_VERBS.contains(&w) {
                s.stay_verb = true;
                // "A and stay there for 1 s": that "and" adds a stay, not a goal
                drop_trailing_and(&mut s);
            }
            // a new verb after an avoided referent starts a positive clause ("avoid X and go to Y")
            if s.negated_since.is_some()
                && !matches!(w, "to" | "by" | "at" | "near" | "close" | "around")
            {
                s.negate = false;
                s.avoid = false;
                s.negated_since = None;
            }
            i += 1;
            continue;
        }
        s.buffer.push(t[i].clone());
        i += 1;
    }
    flush(vocab, &mut a, &mut s);
    a.tree = list::parse(&s.symbols);
    a
}

/// Whether a verb or preposition word is an adjective here: right after an article, and a
/// word the scene describes referents by ("the near green cylinder", Panda `depth`), so it
/// continues the expression rather than ending it.
fn adjective_use(vocab: &Vocabulary, buffer: &[String], w: &str) -> bool {
    let after_article = buffer
        .last()
        .is_some_and(|b| matches!(b.as_str(), "the" | "a" | "an" | "this" | "that"));
    let stemmed = crate::text::stem(w);
    after_article
        && vocab
            .referents
            .iter()
            .any(|r| r.descriptors.contains(&stemmed))
}

fn drop_trailing_and(s: &mut Scan) {
    if s.symbols.last() == Some(&Symbol::And) {
        s.symbols.pop();
    }
}

/// Referent names of two or more tokens that contain a cue or verb word or a punctuation mark
/// ("St. James Church", "Which Wich?"), longest first.
fn name_sequences(vocab: &Vocabulary) -> Vec<Vec<String>> {
    let mut out: Vec<Vec<String>> = vocab
        .referents
        .iter()
        .map(|r| tokens(&r.name))
        .filter(|n| n.len() >= 2)
        .filter(|n| {
            n.iter().enumerate().any(|(i, w)| {
                VERBS.contains(&w.as_str()) || is_punct(w) || phrase_at(n, i).is_some()
            })
        })
        .collect();
    out.sort_by_key(|n| std::cmp::Reverse(n.len()));
    out.dedup();
    out
}

fn end_sentence(s: &mut Scan, mentions: usize) {
    let sentence = s.sentence + 1;
    *s = Scan {
        sentence,
        sentence_start: mentions,
        symbols: std::mem::take(&mut s.symbols),
        ..Scan::default()
    };
}

fn apply_cue(a: &mut Analysis, s: &mut Scan, cue: Cue, at_clause_start: bool) {
    let last_goal = a.goal_indices().last().copied();
    match cue {
        Cue::Then => {
            s.then = true;
            clear_negation(s);
        }
        Cue::Before | Cue::After => {
            let is_after = cue == Cue::After;
            let last_in_sentence = last_goal.filter(|&g| g >= s.sentence_start);
            match (last_in_sentence, s.negated_since) {
                (_, Some(x)) if !is_after => {
                    // "don't go to X before Y" = "don't go to X until Y"
                    s.until_of = Some(x);
                    clear_negation(s);
                }
                (Some(g), _) if !at_clause_start => {
                    if is_after {
                        s.after_of = Some(g);
                    } else {
                        s.before_of = Some(g);
                    }
                    clear_negation(s);
                }
                _ => s.clause = Some((is_after, None)),
            }
        }
        Cue::First => s.first = true,
        Cue::Last => s.last = true,
        Cue::AnyOrder => a.combine = Some(Combine::All),
        Cue::Both => {
            if a.combine.is_none() {
                a.combine = Some(Combine::All);
            }
        }
        Cue::Or | Cue::Either | Cue::Whichever => {
            // alternatives outweigh a "both" that only paired two of them
            a.combine = Some(Combine::Any);
        }
        Cue::And => {
            // a list continues the current role; nothing else to do
        }
        Cue::Not => {
            s.negate = true;
            s.negated_since = None;
        }
        Cue::Avoid => {
            s.avoid = true;
            s.negated_since = None;
        }
        Cue::Until => {
            let negated = a
                .mentions
                .iter()
                .rposition(|m| m.role == Role::Avoid)
                .filter(|&m| m >= s.sentence_start);
            if let Some(m) = negated {
                s.until_of = Some(m);
            }
            clear_negation(s);
        }
        Cue::Careful => {
            if s.negate || s.avoid || cue == Cue::Careful {
                a.careful = true;
            }
        }
        Cue::Repeat => a.repeat = true,
        Cue::Verb => {}
    }
}

fn clear_negation(s: &mut Scan) {
    s.negate = false;
    s.avoid = false;
    s.negated_since = None;
}

fn attach_time(vocab: &Vocabulary, a: &mut Analysis, s: &mut Scan, cue: TimeCue) {
    let target = a
        .mentions
        .iter()
        .rposition(|m| m.role == Role::Goal)
        .filter(|&m| m >= s.sentence_start);
    match target {
        Some(m) => set_time(vocab, &mut a.mentions[m], cue, s.stay_verb),
        None => s.pending_time = Some(cue),
    }
    s.stay_verb = false;
}

fn set_time(vocab: &Vocabulary, m: &mut Mention, cue: TimeCue, stay_verb: bool) {
    match cue {
        TimeCue::Stay(d) => m.stay = Some(vocab.snap(d)),
        TimeCue::Window { lo, hi } if stay_verb && (lo.is_none() || lo == hi) => {
            // "stay there about 2 seconds", "hold it 2 s": a stay, not a window
            m.stay = hi.map(|h| vocab.snap(h));
        }
        TimeCue::Window { lo, hi } => {
            // "after 1 s but before 3 s": a second phrase keeps the bound the first one set
            let (old_lo, old_hi) = m.window.map_or((None, None), |w| {
                (
                    Some(w.lo).filter(|&x| x > 0.0),
                    Some(w.hi).filter(|&x| x < vocab.horizon),
                )
            });
            let lo = vocab.snap(lo.or(old_lo).unwrap_or(0.0));
            let hi = vocab.snap(hi.or(old_hi).unwrap_or(vocab.horizon));
            m.window = Some(Interval::new(lo.min(hi), hi.max(lo)));
        }
    }
}

fn flush(vocab: &Vocabulary, a: &mut Analysis, s: &mut Scan) {
    if s.buffer.is_empty() {
        return;
    }
    let words = std::mem::take(&mut s.buffer);
    let matches = ground_expression(vocab, &words);
    if matches.is_empty() {
        let content: Vec<&String> = words.iter().filter(|w| w.len() > 2).collect();
        if !content.is_empty() {
            a.unknown.push(words.join(" "));
        }
        return;
    }
    let role = if s.negate || s.avoid {
        Role::Avoid
    } else {
        Role::Goal
    };
    let idx = a.mentions.len();
    let mut m = Mention {
        words,
        matches,
        role,
        window: None,
        stay: None,
        sentence: s.sentence,
    };
    if role == Role::Goal
        && let Some(cue) = s.pending_time.take()
    {
        set_time(vocab, &mut m, cue, s.stay_verb);
    }
    a.mentions.push(m);
    if role == Role::Goal {
        s.symbols.push(Symbol::Goal(idx));
    }
    if role == Role::Avoid {
        s.negated_since = Some(idx);
        return;
    }
    relate(a, s, idx);
}

/// Records the ordering cues that the new goal mention `idx` completes.
fn relate(a: &mut Analysis, s: &mut Scan, idx: usize) {
    let previous: Vec<usize> = a.goal_indices().into_iter().filter(|&g| g < idx).collect();
    if let Some(x) = s.until_of.take() {
        // "don't go to X until Y": X becomes a goal that waits for Y
        a.mentions[x].role = Role::Goal;
        a.precedences.push((idx, x));
        return;
    }
    if let Some((is_after, first)) = s.clause {
        match first {
            None => s.clause = Some((is_after, Some(idx))),
            Some(f) => {
                let pair = if is_after { (f, idx) } else { (idx, f) };
                a.before.push(pair);
                s.clause = None;
            }
        }
        s.then = false;
        return;
    }
    let pair = match (s.before_of.take(), s.after_of.take()) {
        (Some(g), _) => Some((g, idx)),
        (None, Some(g)) => Some((idx, g)),
        (None, None) => None,
    };
    if let Some(pair) = pair {
        // "A has to come before B" after the goal list constrains goals already listed: a
        // precedence (B not before A), not the order of a visiting sequence
        let listed_earlier = a.mentions[..s.sentence_start.min(a.mentions.len())]
            .iter()
            .any(|m| m.role == Role::Goal);
        if listed_earlier {
            a.precedences.push(pair);
        } else {
            a.before.push(pair);
        }
    } else if s.first {
        let in_sentence: Vec<usize> = previous
            .iter()
            .copied()
            .filter(|&g| g >= s.sentence_start)
            .collect();
        if let Some(&g) = in_sentence.first() {
            a.before.push((idx, g));
        }
        s.first = false;
        if in_sentence.is_empty() {
            s.then = false;
            return;
        }
    } else if (s.then || s.last)
        && let Some(&g) = previous.last()
    {
        a.before.push((g, idx));
    }
    s.then = false;
    s.last = false;
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::vocab::fixtures;

    fn city(text: &str) -> (Vocabulary, Analysis) {
        let v = Vocabulary::from_scene(&fixtures::city());
        let a = analyse(&v, text);
        (v, a)
    }

    fn top(a: &Analysis, i: usize) -> &str {
        &a.mentions[i].matches[0].id
    }

    #[test]
    fn then_orders_goals_and_never_marks_an_avoidance() {
        let (_, a) =
            city("go to the bank and then the cafe on Main Street, but never pass the school");
        assert_eq!(a.mentions.len(), 3);
        assert_eq!(top(&a, 0), "bank_of_america");
        assert_eq!(top(&a, 1), "blue_bottle");
        assert_eq!(a.mentions[2].role, Role::Avoid);
        assert_eq!(top(&a, 2), "lincoln_school");
        assert_eq!(a.before, vec![(0, 1)]);
    }

    #[test]
    fn dont_until_becomes_a_precedence() {
        let (_, a) = city("don't go to the pharmacy until you've been to the post office");
        assert_eq!(a.mentions.len(), 2);
        assert!(a.mentions.iter().all(|m| m.role == Role::Goal));
        assert_eq!(a.precedences, vec![(1, 0)]);
    }

    #[test]
    fn keep_visiting_forever_is_a_repetition() {
        let (_, a) = city("keep visiting the library and the park forever");
        assert!(a.repeat);
        assert_eq!(a.goal_indices().len(), 2);
    }

    #[test]
    fn after_at_the_start_orders_the_two_clauses() {
        let (_, a) = city("After you stop at the post office, head to the library.");
        assert_eq!(a.before, vec![(0, 1)]);
        let (_, b) = city("visit the park after the library");
        assert_eq!(b.before, vec![(1, 0)]);
        let (_, c) = city("go to the park, but first the bank");
        assert_eq!(c.before, vec![(1, 0)]);
    }

    #[test]
    fn or_makes_alternatives_and_any_order_a_conjunction() {
        let (_, a) = city("go to the pharmacy or the post office");
        assert_eq!(a.combine, Some(Combine::Any));
        let (_, b) = city("visit the library and the park in any order");
        assert_eq!(b.combine, Some(Combine::All));
    }

    #[test]
    fn time_phrases_attach_to_their_goal() {
        let v = Vocabulary::from_scene(&fixtures::panda());
        let a = analyse(
            &v,
            "reach the blue cube within 2 seconds and hold it there for 0.5 s",
        );
        assert_eq!(a.mentions[0].window, Some(Interval::new(0.0, 2.0)));
        assert_eq!(a.mentions[0].stay, Some(0.5));
        let b = analyse(&v, "Between 1 and 2 seconds, touch the green cylinder.");
        assert_eq!(b.mentions[0].window, Some(Interval::new(1.0, 2.0)));
    }

    #[test]
    fn point_and_bounded_windows_in_the_generators_words() {
        let v = Vocabulary::from_scene(&fixtures::panda());
        let a = analyse(
            &v,
            "Okay, so go to the blue cube right at the 2.9 s mark, and the green cylinder \
             sometime after 0.05 s but before 1.5 s.",
        );
        assert_eq!(a.mentions[0].window, Some(Interval::new(2.9, 2.9)));
        assert_eq!(a.mentions[1].window, Some(Interval::new(0.05, 1.5)));
    }

    #[test]
    fn either_both_and_or_nests_the_alternatives() {
        let v = Vocabulary::from_scene(&fixtures::panda());
        let a = analyse(
            &v,
            "touch either both the blue cube and the green cylinder and stay there for 1 s \
             or the small orange cube",
        );
        let expected = GoalTree::Any(vec![
            GoalTree::All(vec![GoalTree::Goal(0), GoalTree::Goal(1)]),
            GoalTree::Goal(2),
        ]);
        assert_eq!(a.tree, Some(expected));
        assert_eq!(a.mentions[1].stay, Some(1.0));
    }

    #[test]
    fn a_before_stated_after_the_goal_list_is_a_precedence() {
        let (_, a) = city("go to the pharmacy. The post office has to come before the pharmacy.");
        assert_eq!(a.precedences, vec![(1, 2)]);
        assert!(a.before.is_empty());
    }

    #[test]
    fn a_depth_word_after_an_article_describes_rather_than_relates() {
        let mut scene = fixtures::panda();
        for o in &mut scene.objects {
            let depth = if o.id == "orange_cube_2" {
                "near"
            } else {
                "far"
            };
            o.attributes.insert("depth".into(), depth.into());
        }
        let v = Vocabulary::from_scene(&scene);
        let a = analyse(&v, "go to the near orange cube");
        assert_eq!(a.mentions.len(), 1);
        assert_eq!(a.mentions[0].matches[0].id, "orange_cube_2");
    }

    #[test]
    fn safety_words_without_a_referent_set_the_careful_flag() {
        let v = Vocabulary::from_scene(&fixtures::panda());
        let a = analyse(
            &v,
            "carefully pick the blue cube, don't knock anything over",
        );
        assert!(a.careful);
        assert_eq!(a.mentions.len(), 1);
        let b = analyse(&v, "go to the blue cube and avoid the red balls");
        assert_eq!(b.mentions[1].role, Role::Avoid);
        assert_eq!(b.mentions[1].matches.len(), 2);
    }
}
