//! Text normalisation shared by the instruction analyser, the answer parser and the simulated
//! users: lower-cased tokens, light stemming, spelled-out numbers and fuzzy word similarity.

/// Splits text into lower-case tokens: words (apostrophes folded: "tom's" → "tom", "s"), numbers
/// (with a decimal point kept) and the punctuation marks `,` `.` `;` `?` `!` as clause breaks.
pub fn tokens(text: &str) -> Vec<String> {
    let lowered = text.to_lowercase().replace(['’', '‘'], "'");
    let chars: Vec<char> = lowered.chars().collect();
    let mut out = Vec::new();
    let mut current = String::new();
    let flush = |current: &mut String, out: &mut Vec<String>| {
        if !current.is_empty() {
            out.push(std::mem::take(current));
        }
    };
    for (i, &c) in chars.iter().enumerate() {
        let next_is_digit = chars.get(i + 1).is_some_and(|n| n.is_ascii_digit());
        let in_number = current.chars().next().is_some_and(|f| f.is_ascii_digit());
        if c.is_alphanumeric() {
            // a digit run followed by letters ("10s", "2sec") splits into number and unit
            if in_number && c.is_alphabetic() {
                flush(&mut current, &mut out);
            }
            current.push(c);
        } else if c == '.' && in_number && next_is_digit {
            current.push(c);
        } else if c == '\'' {
            flush(&mut current, &mut out);
        } else {
            flush(&mut current, &mut out);
            if matches!(c, ',' | '.' | ';' | '?' | '!' | ':') {
                out.push(c.to_string());
            }
        }
    }
    flush(&mut current, &mut out);
    // "don't" → "don", "t": rejoin the common contractions into their negation
    let mut joined: Vec<String> = Vec::with_capacity(out.len());
    for t in out {
        if t == "t" && joined.last().is_some_and(|p| is_contraction_stem(p)) {
            if let Some(last) = joined.last_mut() {
                *last = "not".into();
            }
        } else {
            joined.push(t);
        }
    }
    joined
}

fn is_contraction_stem(w: &str) -> bool {
    matches!(
        w,
        "don"
            | "doesn"
            | "didn"
            | "won"
            | "shouldn"
            | "mustn"
            | "can"
            | "isn"
            | "aren"
            | "haven"
            | "wouldn"
            | "couldn"
    )
}

/// Whether a token is a clause-breaking punctuation mark.
pub fn is_punct(t: &str) -> bool {
    matches!(t, "," | "." | ";" | "?" | "!" | ":")
}

/// A light stem: lower-case, British/American colour spelling folded, plural endings removed.
pub fn stem(word: &str) -> String {
    let w = word.to_lowercase();
    let w = match w.as_str() {
        "grey" => "gray".to_string(),
        "colour" => "color".to_string(),
        _ => w,
    };
    if w.len() > 4 && w.ends_with("ies") {
        return format!("{}y", &w[..w.len() - 3]);
    }
    if w.len() > 4 && (w.ends_with("ches") || w.ends_with("shes") || w.ends_with("xes")) {
        return w[..w.len() - 2].to_string();
    }
    if w.len() > 3 && w.ends_with('s') && !w.ends_with("ss") && !w.ends_with("us") {
        return w[..w.len() - 1].to_string();
    }
    w
}

/// Levenshtein edit distance between two strings, by characters.
pub fn edit_distance(a: &str, b: &str) -> usize {
    let a: Vec<char> = a.chars().collect();
    let b: Vec<char> = b.chars().collect();
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    let mut cur = vec![0; b.len() + 1];
    for i in 1..=a.len() {
        cur[0] = i;
        for j in 1..=b.len() {
            let sub = prev[j - 1] + usize::from(a[i - 1] != b[j - 1]);
            cur[j] = sub.min(prev[j] + 1).min(cur[j - 1] + 1);
        }
        std::mem::swap(&mut prev, &mut cur);
    }
    prev[b.len()]
}

/// Similarity of two words in [0, 1]: 1 for equal stems, graded for small typos in longer
/// words ("cafe" ~ "caffe", "pharmacy" ~ "pharmacie"), 0 otherwise.
pub fn word_similarity(a: &str, b: &str) -> f64 {
    let (a, b) = (stem(a), stem(b));
    if a == b {
        return 1.0;
    }
    let n = a.chars().count().max(b.chars().count());
    // short words must match exactly: "cub" vs "cube" is a different word, "red" vs "bed" too
    if n < 5 || a.chars().next() != b.chars().next() {
        return 0.0;
    }
    let d = edit_distance(&a, &b);
    let allowed = if n >= 8 { 2 } else { 1 };
    if d <= allowed {
        1.0 - d as f64 / n as f64
    } else {
        0.0
    }
}

/// The value of a spelled-out number word ("two" → 2, "half" → 0.5), if it is one.
pub fn word_number(w: &str) -> Option<f64> {
    let v = match w {
        "zero" => 0.0,
        "half" => 0.5,
        "one" | "a" | "an" => 1.0,
        "two" => 2.0,
        "three" => 3.0,
        "four" => 4.0,
        "five" => 5.0,
        "six" => 6.0,
        "seven" => 7.0,
        "eight" => 8.0,
        "nine" => 9.0,
        "ten" => 10.0,
        "eleven" => 11.0,
        "twelve" => 12.0,
        "fifteen" => 15.0,
        "twenty" => 20.0,
        "thirty" => 30.0,
        "forty" => 40.0,
        "fifty" => 50.0,
        "sixty" => 60.0,
        "hundred" => 100.0,
        _ => return None,
    };
    Some(v)
}

/// Parses a token as a number: digits ("2.5") or a number word other than the articles.
pub fn number(t: &str) -> Option<f64> {
    if t.chars().next().is_some_and(|c| c.is_ascii_digit()) {
        return t.parse().ok();
    }
    if matches!(t, "a" | "an" | "one") {
        return None;
    }
    word_number(t)
}

/// Formats seconds for a sentence: "2 seconds", "1.5 seconds", "0.25 seconds".
pub fn seconds(x: f64) -> String {
    let r = (x * 100.0).round() / 100.0;
    let s = if (r - r.round()).abs() < 1e-9 {
        format!("{}", r.round() as i64)
    } else {
        format!("{r}")
    };
    if s == "1" {
        "1 second".into()
    } else {
        format!("{s} seconds")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tokens_split_words_numbers_units_and_contractions() {
        assert_eq!(
            tokens("Don't go to Tom's office within 2.5s, then stop!"),
            vec![
                "not", "go", "to", "tom", "s", "office", "within", "2.5", "s", ",", "then", "stop",
                "!"
            ]
        );
    }

    #[test]
    fn stems_fold_plurals_and_spelling() {
        assert_eq!(stem("cubes"), "cube");
        assert_eq!(stem("boxes"), "box");
        assert_eq!(stem("libraries"), "library");
        assert_eq!(stem("grey"), "gray");
        assert_eq!(stem("bus"), "bus");
    }

    #[test]
    fn similarity_tolerates_typos_only_in_longer_words() {
        assert_eq!(word_similarity("cube", "cubes"), 1.0);
        assert!(word_similarity("pharmacy", "pharmcy") > 0.8);
        assert_eq!(word_similarity("red", "bed"), 0.0);
        assert_eq!(word_similarity("bank", "back"), 0.0);
    }

    #[test]
    fn numbers_read_digits_and_words_but_not_articles() {
        assert_eq!(number("2.5"), Some(2.5));
        assert_eq!(number("three"), Some(3.0));
        assert_eq!(number("a"), None);
    }

    #[test]
    fn seconds_print_without_trailing_zeros() {
        assert_eq!(seconds(2.0), "2 seconds");
        assert_eq!(seconds(1.0), "1 second");
        assert_eq!(seconds(1.25), "1.25 seconds");
    }
}
