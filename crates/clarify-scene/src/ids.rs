//! Object identifiers: lower snake case, unique within a scene, disambiguated by index.

use std::collections::BTreeMap;

/// Lower-case words the STL/LTL parsers read as operators or constants; an id equal to one
/// gets a `_place` suffix so it stays a proposition.
pub const RESERVED_WORDS: [&str; 21] = [
    "not",
    "and",
    "or",
    "implies",
    "iff",
    "next",
    "eventually",
    "always",
    "until",
    "release",
    "wuntil",
    "unless",
    "true",
    "tt",
    "false",
    "ff",
    "alw",
    "globally",
    "ev",
    "finally",
    "inf",
];

/// Lower-snake-case form of a display name: ASCII letters and digits kept, runs of anything
/// else become one `_`; a leading digit gets an `l_` prefix and a reserved word a `_place`
/// suffix, so the id is a valid proposition in both logics.
pub fn snake_case(name: &str) -> String {
    let mut out = String::new();
    for ch in name.chars() {
        if ch.is_ascii_alphanumeric() {
            out.push(ch.to_ascii_lowercase());
        } else if !out.ends_with('_') && !out.is_empty() {
            out.push('_');
        }
    }
    let trimmed = out.trim_end_matches('_').to_string();
    match trimmed.chars().next() {
        None => "unnamed".to_string(),
        Some(c) if c.is_ascii_digit() => format!("l_{trimmed}"),
        Some(_) if RESERVED_WORDS.contains(&trimmed.as_str()) => format!("{trimmed}_place"),
        Some(_) => trimmed,
    }
}

/// Unique ids for a list of base ids: a base that occurs once is kept, bases that collide are
/// all numbered from 1 in list order (`orange_cube_1`, `orange_cube_2`) so no object is the
/// "default" one.
pub fn disambiguate(bases: &[String]) -> Vec<String> {
    let mut counts: BTreeMap<&str, usize> = BTreeMap::new();
    for b in bases {
        *counts.entry(b.as_str()).or_insert(0) += 1;
    }
    let mut seen: BTreeMap<&str, usize> = BTreeMap::new();
    let mut out: Vec<String> = Vec::with_capacity(bases.len());
    for b in bases {
        if counts[b.as_str()] == 1 {
            out.push(b.clone());
        } else {
            let n = seen.entry(b.as_str()).or_insert(0);
            *n += 1;
            let mut candidate = format!("{b}_{n}");
            // A numbered id could clash with another base that already ends in a number.
            while counts.contains_key(candidate.as_str()) || out.contains(&candidate) {
                *n += 1;
                candidate = format!("{b}_{n}");
            }
            out.push(candidate);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_become_lower_snake_case_identifiers() {
        assert_eq!(snake_case("Blue Bottle Coffee"), "blue_bottle_coffee");
        assert_eq!(snake_case("7-Eleven"), "l_7_eleven");
        assert_eq!(snake_case("Café  d'Or!"), "caf_d_or");
        assert_eq!(snake_case("***"), "unnamed");
        assert_eq!(snake_case("Always"), "always_place");
    }

    #[test]
    fn colliding_ids_are_all_numbered() {
        let bases: Vec<String> = ["red_cube", "blue_ball", "red_cube"]
            .iter()
            .map(|s| s.to_string())
            .collect();
        assert_eq!(
            disambiguate(&bases),
            ["red_cube_1", "blue_ball", "red_cube_2"]
        );
    }
}
