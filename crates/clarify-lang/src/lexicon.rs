//! Cue words and phrases: how people say order, alternatives, timing, repetition and safety.
//! Phrases are matched on the token stream from [`crate::text::tokens`], longest first.

/// What a cue phrase does to the analysis of an instruction.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Cue {
    /// The next goal comes after the previous one ("then", "after that", "followed by").
    Then,
    /// The next mention is later than the previous one ("A before B").
    Before,
    /// The next mention is earlier than the previous one ("A after B").
    After,
    /// The next goal comes before those already mentioned ("but first", "start with").
    First,
    /// The next goal comes after all others ("finally", "end at").
    Last,
    /// Goals may be reached in any order ("in any order", "both").
    AnyOrder,
    /// One goal is enough ("or", "one of").
    Or,
    /// Opens a list of alternatives ("either A or B").
    Either,
    /// Closes a list of alternatives ("A or B, whichever is easier").
    Whichever,
    /// Binds the next two goals into one alternative ("either both A and B or C").
    Both,
    /// A plain conjunction or list separator.
    And,
    /// Negation of the next goal ("don't", "never", "without").
    Not,
    /// Keep clear of the next referent ("avoid", "stay away from", "careful around").
    Avoid,
    /// "until": the negated goal before it waits for the goal after it.
    Until,
    /// Care without a named referent ("carefully", "be careful", "safely").
    Careful,
    /// Repeat the goals forever ("keep visiting", "forever", "patrol").
    Repeat,
    /// A verb or filler that ends a referring expression ("go to", "please", "reach").
    Verb,
}

/// Cue phrases, each as its tokens; matched longest first.
pub const PHRASES: &[(&str, Cue)] = &[
    ("and then", Cue::Then),
    ("and after that", Cue::Then),
    ("after that", Cue::Then),
    ("after which", Cue::Then),
    ("afterwards", Cue::Then),
    ("afterward", Cue::Then),
    ("followed by", Cue::Then),
    ("and next", Cue::Then),
    ("then", Cue::Then),
    ("next", Cue::Then),
    ("later", Cue::Then),
    ("subsequently", Cue::Then),
    ("once done", Cue::Then),
    ("when you get a chance", Cue::Verb),
    ("when you have a chance", Cue::Verb),
    ("whenever you can", Cue::Verb),
    ("when done", Cue::Then),
    ("before", Cue::Before),
    ("prior to", Cue::Before),
    ("ahead of", Cue::Before),
    ("after", Cue::After),
    ("once", Cue::After),
    ("but first", Cue::First),
    ("first of all", Cue::First),
    ("first", Cue::First),
    ("firstly", Cue::First),
    ("start with", Cue::First),
    ("start at", Cue::First),
    ("begin with", Cue::First),
    ("begin at", Cue::First),
    ("to begin", Cue::First),
    ("finally", Cue::Last),
    ("lastly", Cue::Last),
    ("at the end", Cue::Last),
    ("end at", Cue::Last),
    ("end with", Cue::Last),
    ("finish at", Cue::Last),
    ("finish with", Cue::Last),
    ("last", Cue::Last),
    ("in any order", Cue::AnyOrder),
    ("in either order", Cue::AnyOrder),
    ("in whatever order", Cue::AnyOrder),
    ("in whichever order", Cue::AnyOrder),
    ("in no particular order", Cue::AnyOrder),
    ("any order", Cue::AnyOrder),
    ("order does not matter", Cue::AnyOrder),
    ("order doesn matter", Cue::AnyOrder),
    ("both", Cue::Both),
    ("all of", Cue::AnyOrder),
    ("as well as", Cue::And),
    ("and also", Cue::And),
    ("and", Cue::And),
    ("plus", Cue::And),
    ("also", Cue::And),
    ("either", Cue::Either),
    ("or", Cue::Or),
    ("one of", Cue::Or),
    ("whichever is easier", Cue::Whichever),
    ("whichever is closer", Cue::Whichever),
    ("whichever", Cue::Whichever),
    ("not", Cue::Not),
    ("never", Cue::Not),
    ("without", Cue::Not),
    ("no", Cue::Not),
    ("nor", Cue::Not),
    ("neither", Cue::Not),
    ("stay away from", Cue::Avoid),
    ("anywhere near", Cue::Avoid),
    ("keep away from", Cue::Avoid),
    ("stay clear of", Cue::Avoid),
    ("keep clear of", Cue::Avoid),
    ("steer clear of", Cue::Avoid),
    ("keep your distance from", Cue::Avoid),
    ("keep a distance from", Cue::Avoid),
    ("stay out of", Cue::Avoid),
    ("keep out of", Cue::Avoid),
    ("away from", Cue::Avoid),
    ("clear of", Cue::Avoid),
    ("avoid", Cue::Avoid),
    ("avoiding", Cue::Avoid),
    ("dodge", Cue::Avoid),
    ("bypass", Cue::Avoid),
    ("skip", Cue::Avoid),
    ("careful with", Cue::Avoid),
    ("careful around", Cue::Avoid),
    ("careful of", Cue::Avoid),
    ("careful near", Cue::Avoid),
    ("mind the", Cue::Avoid),
    ("watch out for", Cue::Avoid),
    ("until", Cue::Until),
    ("till", Cue::Until),
    ("unless", Cue::Until),
    ("carefully", Cue::Careful),
    ("careful", Cue::Careful),
    ("safely", Cue::Careful),
    ("safe", Cue::Careful),
    ("gently", Cue::Careful),
    ("cautiously", Cue::Careful),
    ("anything", Cue::Careful),
    ("everything", Cue::Careful),
    ("keep visiting", Cue::Repeat),
    ("keep going to", Cue::Repeat),
    ("keep going", Cue::Repeat),
    ("keep cycling", Cue::Repeat),
    ("over and over", Cue::Repeat),
    ("again and again", Cue::Repeat),
    ("infinitely often", Cue::Repeat),
    ("back and forth", Cue::Repeat),
    ("forever", Cue::Repeat),
    ("indefinitely", Cue::Repeat),
    ("repeatedly", Cue::Repeat),
    ("continuously", Cue::Repeat),
    ("endlessly", Cue::Repeat),
    ("patrol", Cue::Repeat),
    ("patrolling", Cue::Repeat),
    ("loop", Cue::Repeat),
    ("cycle", Cue::Repeat),
    ("regularly", Cue::Repeat),
];

/// Verbs and fillers that end a referring expression but carry no cue of their own.
pub const VERBS: &[&str] = &[
    "go",
    "goes",
    "going",
    "gone",
    "went",
    "visit",
    "visits",
    "visiting",
    "visited",
    "reach",
    "reaches",
    "reaching",
    "reached",
    "get",
    "gets",
    "getting",
    "got",
    "move",
    "moving",
    "head",
    "heading",
    "drive",
    "driving",
    "walk",
    "walking",
    "navigate",
    "travel",
    "touch",
    "touching",
    "grab",
    "grabbing",
    "pick",
    "picking",
    "up",
    "take",
    "bring",
    "fetch",
    "come",
    "stop",
    "stopping",
    "arrive",
    "arriving",
    "approach",
    "approaching",
    "find",
    "check",
    "inspect",
    "deliver",
    "drop",
    "put",
    "push",
    "tap",
    "run",
    "make",
    "way",
    "pass",
    "passing",
    "past",
    "enter",
    "entering",
    "proceed",
    "swing",
    "by",
    "to",
    "toward",
    "towards",
    "into",
    "over",
    "please",
    "can",
    "could",
    "you",
    "would",
    "i",
    "want",
    "need",
    "like",
    "me",
    "should",
    "must",
    "have",
    "has",
    "been",
    "be",
    "will",
    "let",
    "us",
    "robot",
    "do",
    "does",
    "did",
    "don",
    "ve",
    "re",
    "ll",
    "d",
    "is",
    "are",
    "am",
    "was",
    "knock",
    "knocking",
    "bump",
    "bumping",
    "hit",
    "hitting",
    "crash",
    "crashing",
    "collide",
    "colliding",
    "near",
    "close",
    "around",
    "through",
    "via",
    "so",
    "just",
    "at",
    "least",
    "too",
    "it",
    "there",
    "we",
    "stay",
    "remain",
    "hold",
    "wait",
    "linger",
    "hover",
    "keep",
    "dwell",
    "hang",
    "remaining",
    "staying",
    "holding",
    "waiting",
    "while",
    "during",
    "whole",
    "time",
    "entire",
    "task",
    "way",
    "route",
    "trip",
    "sure",
    "ensure",
    "make",
    "also",
    "but",
    "yet",
    "however",
    "though",
    "if",
    "possible",
    "quick",
    "quickly",
    "fast",
    "soon",
    "asap",
    "hurry",
    "visit",
    "tour",
    "return",
    "back",
    "show",
    "up",
    "end",
    "up",
];

/// Location phrases of referring expressions that contain verb or cue words ("closest to
/// you", "at the far end of the table"), each with the descriptor words it means; the
/// scanner keeps them inside the expression instead of ending it there.
pub const DESCRIPTOR_PHRASES: &[(&str, &[&str])] = &[
    ("closest to you", &["near"]),
    ("nearest to you", &["near"]),
    ("farthest from you", &["far"]),
    ("at the far end of the table", &["far"]),
    ("at the near end of the table", &["near"]),
    ("hanging above the table", &["floating"]),
    ("floating above the table", &["floating"]),
    ("above the table", &["floating"]),
    ("on the table", &["table"]),
    ("at the front", &["near"]),
    ("at the back", &["far"]),
    (", near side", &["near"]),
    (", far side", &["far"]),
    ("near side", &["near"]),
    ("far side", &["far"]),
    ("in the middle", &["middle"]),
];

/// Finds the longest descriptor phrase starting at `i`: its descriptor words and its length.
pub fn descriptor_at(tokens: &[String], i: usize) -> Option<(&'static [&'static str], usize)> {
    let mut best: Option<(&'static [&'static str], usize)> = None;
    for (phrase, words) in DESCRIPTOR_PHRASES {
        let n = fits(tokens, i, phrase);
        if n > 0 && best.is_none_or(|(_, m)| n > m) {
            best = Some((words, n));
        }
    }
    best
}

/// How many tokens `phrase` spans when it starts at `i` (0 when it does not).
fn fits(tokens: &[String], i: usize, phrase: &str) -> usize {
    let words = crate::text::tokens(phrase);
    let rest = tokens.get(i..).unwrap_or_default();
    let ok = words.len() <= rest.len() && words.iter().zip(rest).all(|(w, t)| w == t);
    if ok { words.len() } else { 0 }
}

/// Verbs after which a duration is a stay ("stay there for 2 seconds").
pub const STAY_VERBS: &[&str] = &[
    "stay",
    "remain",
    "hold",
    "wait",
    "linger",
    "hover",
    "keep",
    "dwell",
    "staying",
    "remaining",
    "holding",
    "waiting",
    "pause",
    "rest",
    "hang",
    "sit",
    "there",
];

/// A time unit and its length in seconds; `None` for grid steps (scaled by the scene's dt).
pub fn unit_seconds(t: &str) -> Option<Option<f64>> {
    match t {
        "s" | "sec" | "secs" | "second" | "seconds" => Some(Some(1.0)),
        "ms" | "millisecond" | "milliseconds" | "msec" => Some(Some(0.001)),
        "min" | "mins" | "minute" | "minutes" => Some(Some(60.0)),
        "step" | "steps" | "tick" | "ticks" | "timestep" | "timesteps" => Some(None),
        _ => None,
    }
}

/// Finds the longest cue phrase starting at `i`, returning the cue and its length in tokens.
pub fn phrase_at(tokens: &[String], i: usize) -> Option<(Cue, usize)> {
    let mut best: Option<(Cue, usize)> = None;
    for (phrase, cue) in PHRASES {
        let words: Vec<&str> = phrase.split(' ').collect();
        let fits = words.len() <= tokens.len() - i
            && words
                .iter()
                .zip(&tokens[i..])
                .all(|(w, t)| *w == t.as_str());
        if fits && best.is_none_or(|(_, n)| words.len() > n) {
            best = Some((*cue, words.len()));
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::text::tokens;

    #[test]
    fn the_longest_phrase_wins() {
        let t = tokens("and then the cafe");
        assert_eq!(phrase_at(&t, 0), Some((Cue::Then, 2)));
        let t = tokens("stay away from the school");
        assert_eq!(phrase_at(&t, 0), Some((Cue::Avoid, 3)));
    }

    #[test]
    fn units_scale_to_seconds() {
        assert_eq!(unit_seconds("ms"), Some(Some(0.001)));
        assert_eq!(unit_seconds("steps"), Some(None));
        assert_eq!(unit_seconds("cube"), None);
    }
}
