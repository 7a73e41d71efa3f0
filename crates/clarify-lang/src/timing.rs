//! Time phrases in instructions and answers: "within 10 seconds", "between 1 and 2 s",
//! "after 1.5 seconds", "no later than 3 s", "for half a second" (a stay), "in 500 ms".

use crate::lexicon::unit_seconds;
use crate::text::{number, word_number};

/// What a time phrase says.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TimeCue {
    /// A window `[lo, hi]` in seconds; a missing end is the horizon's.
    Window {
        /// Earliest time, if said.
        lo: Option<f64>,
        /// Latest time, if said.
        hi: Option<f64>,
    },
    /// A duration to stay, in seconds.
    Stay(f64),
}

/// Words that introduce an upper bound, and whether a unit must follow the number.
const UPPER: &[(&str, bool)] = &[
    ("not after", false),
    ("no later than", false),
    ("no more than", false),
    ("but before", false),
    ("and before", false),
    ("within the first", false),
    ("within", false),
    ("in under", false),
    ("in less than", false),
    ("less than", false),
    ("under", false),
    ("in the first", false),
    ("during the first", false),
    ("no later than", false),
    ("not later than", false),
    ("at most", false),
    ("at the latest by", false),
    ("by", true),
    ("before", true),
    ("in", true),
    ("up to", true),
];

/// Words that introduce a lower bound, and whether a unit must follow.
const LOWER: &[(&str, bool)] = &[
    ("no earlier than", false),
    ("not earlier than", false),
    ("not before", false),
    ("sometime after", true),
    ("at least", true),
    ("later than", false),
    ("after", true),
    ("past", true),
];

/// Reads a quantity at `j`: digits, a number word, "half a", or "a"/"an" before a unit.
fn quantity(t: &[String], j: usize) -> Option<(f64, usize)> {
    let w = t.get(j)?;
    if w == "half" && t.get(j + 1).is_some_and(|a| a == "a" || a == "an") {
        return Some((0.5, 2));
    }
    if (w == "a" || w == "an") && t.get(j + 1).is_some_and(|u| unit_seconds(u).is_some()) {
        return Some((1.0, 1));
    }
    if let Some(v) = number(w) {
        // "one and a half"
        if t.get(j + 1).is_some_and(|a| a == "and")
            && t.get(j + 2).is_some_and(|a| a == "a")
            && t.get(j + 3).is_some_and(|h| h == "half")
        {
            return Some((v + 0.5, 4));
        }
        return Some((v, 1));
    }
    if w == "one" {
        return word_number(w).map(|v| (v, 1));
    }
    None
}

/// Reads a unit at `j`, returning seconds per unit.
fn unit(t: &[String], j: usize, dt: f64) -> Option<f64> {
    unit_seconds(t.get(j)?).map(|s| s.unwrap_or(dt))
}

/// A quantity with an optional unit: (seconds, tokens used, whether a unit was present).
fn duration(t: &[String], j: usize, dt: f64) -> Option<(f64, usize, bool)> {
    let (v, n) = quantity(t, j)?;
    match unit(t, j + n, dt) {
        Some(s) => Some((v * s, n + 1, true)),
        None => Some((v, n, false)),
    }
}

fn starts_with(t: &[String], i: usize, phrase: &str) -> Option<usize> {
    let words: Vec<&str> = phrase.split(' ').collect();
    let fits = words.len() <= t.len().saturating_sub(i)
        && words.iter().zip(&t[i..]).all(|(w, x)| *w == x.as_str());
    fits.then_some(words.len())
}

/// Reads a time phrase starting at token `i`: what it says and how many tokens it spans
/// (with a trailing "from now" or "mark", which say nothing more).
pub fn time_at(t: &[String], i: usize, dt: f64) -> Option<(TimeCue, usize)> {
    let (cue, n) = time_phrase(t, i, dt)?;
    let tail = ["from now", "from the start", "mark"]
        .iter()
        .find_map(|p| starts_with(t, i + n, p))
        .unwrap_or(0);
    Some((cue, n + tail))
}

fn time_phrase(t: &[String], i: usize, dt: f64) -> Option<(TimeCue, usize)> {
    for lead in ["between", "from"] {
        if let Some(k) = starts_with(t, i, lead)
            && let Some(r) = range(t, i + k, dt, false)
        {
            return Some((r.0, k + r.1));
        }
    }
    if let Some(r) = range(t, i, dt, true) {
        return Some(r);
    }
    if let Some(k) = starts_with(t, i, "for")
        && let Some((d, n, has_unit)) = duration(t, i + k, dt)
        && has_unit
    {
        return Some((TimeCue::Stay(d), k + n));
    }
    for (lead, needs_unit) in UPPER {
        if let Some(k) = starts_with(t, i, lead)
            && let Some((d, n, has_unit)) = duration(t, i + k, dt)
            && (has_unit || !needs_unit)
        {
            let cue = TimeCue::Window {
                lo: None,
                hi: Some(d),
            };
            return Some((cue, k + n));
        }
    }
    for (lead, needs_unit) in LOWER {
        if let Some(k) = starts_with(t, i, lead)
            && let Some((d, n, has_unit)) = duration(t, i + k, dt)
            && (has_unit || !needs_unit)
        {
            let cue = TimeCue::Window {
                lo: Some(d),
                hi: None,
            };
            return Some((cue, k + n));
        }
    }
    for lead in [
        "right at the",
        "at the",
        "at exactly",
        "exactly at",
        "exactly",
        "at around",
        "at about",
        "for about",
        "for around",
        "about",
        "around",
        "at",
    ] {
        if let Some(k) = starts_with(t, i, lead)
            && let Some((d, n, true)) = duration(t, i + k, dt)
        {
            let cue = TimeCue::Window {
                lo: Some(d),
                hi: Some(d),
            };
            return Some((cue, k + n));
        }
    }
    None
}

/// "N and/to/- M unit" at `j`; with `need_unit` the unit is required (no lead word).
fn range(t: &[String], j: usize, dt: f64, need_unit: bool) -> Option<(TimeCue, usize)> {
    let (a, na, unit_a) = duration(t, j, dt)?;
    let sep = t.get(j + na)?;
    if !matches!(sep.as_str(), "and" | "to" | "until" | "till" | "through") {
        return None;
    }
    let (b, nb, unit_b) = duration(t, j + na + 1, dt)?;
    if need_unit && !unit_b {
        return None;
    }
    // "between 1 and 2 seconds": the first number takes the second's unit
    let a = if unit_a || !unit_b {
        a
    } else {
        let scale = if b != 0.0 {
            b / number_part(t, j + na + 1).unwrap_or(b)
        } else {
            1.0
        };
        a * scale
    };
    let (lo, hi) = if a <= b { (a, b) } else { (b, a) };
    Some((
        TimeCue::Window {
            lo: Some(lo),
            hi: Some(hi),
        },
        na + 1 + nb,
    ))
}

fn number_part(t: &[String], j: usize) -> Option<f64> {
    quantity(t, j).map(|(v, _)| v)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::text::tokens;

    fn cue(s: &str) -> Option<TimeCue> {
        time_at(&tokens(s), 0, 0.05).map(|(c, _)| c)
    }

    fn window(lo: Option<f64>, hi: Option<f64>) -> Option<TimeCue> {
        Some(TimeCue::Window { lo, hi })
    }

    #[test]
    fn upper_bounds_read_with_and_without_units() {
        assert_eq!(cue("within 2 seconds"), window(None, Some(2.0)));
        assert_eq!(cue("within 2"), window(None, Some(2.0)));
        assert_eq!(cue("in 500 ms"), window(None, Some(0.5)));
        assert_eq!(cue("no later than three seconds"), window(None, Some(3.0)));
        assert_eq!(cue("in the cafe"), None);
        assert_eq!(cue("by the door"), None);
    }

    #[test]
    fn ranges_share_the_trailing_unit() {
        assert_eq!(cue("between 1 and 2 seconds"), window(Some(1.0), Some(2.0)));
        assert_eq!(cue("from 1500 to 2500 ms"), window(Some(1.5), Some(2.5)));
        assert_eq!(cue("1.5 to 2 s"), window(Some(1.5), Some(2.0)));
    }

    #[test]
    fn lower_bounds_stays_and_points() {
        assert_eq!(cue("after 1.5 seconds"), window(Some(1.5), None));
        assert_eq!(cue("after the cube"), None);
        assert_eq!(cue("for half a second"), Some(TimeCue::Stay(0.5)));
        assert_eq!(cue("for 4 steps"), Some(TimeCue::Stay(0.2)));
        assert_eq!(cue("at 2 s"), window(Some(2.0), Some(2.0)));
        assert_eq!(cue("within a second"), window(None, Some(1.0)));
        assert_eq!(cue("at exactly 1.5 s"), window(Some(1.5), Some(1.5)));
        assert_eq!(cue("exactly 0.5 s later"), window(Some(0.5), Some(0.5)));
    }

    #[test]
    fn the_generators_time_phrases_read_whole() {
        let whole = |s: &str| time_at(&tokens(s), 0, 0.05);
        assert_eq!(
            whole("right at the 2.9 s mark"),
            Some((
                TimeCue::Window {
                    lo: Some(2.9),
                    hi: Some(2.9)
                },
                6
            ))
        );
        assert_eq!(
            cue("no more than 2.8 seconds later"),
            window(None, Some(2.8))
        );
        assert_eq!(cue("sometime after 0.3 s"), window(Some(0.3), None));
        assert_eq!(whole("within 3 s from now").map(|(_, n)| n), Some(5));
    }
}
