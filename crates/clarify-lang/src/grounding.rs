//! Grounding of referring expressions against the scene: which referents a phrase such as
//! "the orange cube on the left" or "the cafe on Main Street" can mean, with match scores that
//! become candidate priors; and the reverse, a short description that tells one referent apart
//! from the others it is contrasted with.

use crate::text::{is_punct, stem, tokens, word_similarity};
use crate::vocab::{Referent, STOP_WORDS, Vocabulary};

/// Words that pick a referent by its position rather than by what it is.
const POSITION_WORDS: &[&str] = &[
    "left",
    "leftmost",
    "right",
    "rightmost",
    "front",
    "nearest",
    "closest",
    "near",
    "back",
    "far",
    "farthest",
    "furthest",
    "rear",
];

/// Minimum match score for a referent to be a candidate meaning at all.
pub const MIN_SCORE: f64 = 0.5;
/// Referents within this margin of the best score stay candidates (the ambiguity set).
pub const SCORE_MARGIN: f64 = 0.2;

/// A referent an expression may mean, with its match score in [0, 1].
#[derive(Debug, Clone, PartialEq)]
pub struct Match {
    /// Referent id.
    pub id: String,
    /// Match score (fraction of the expression's words the referent explains).
    pub score: f64,
}

/// Words of conversation that an answer wraps around a referring expression ("I think
/// definitely the restrooms", "well, the blue one, please"): they describe nothing, and
/// counting them would dilute the match score of the words that do.
const FILLER_WORDS: &[&str] = &[
    "i",
    "think",
    "guess",
    "mean",
    "meant",
    "definitely",
    "certainly",
    "absolutely",
    "probably",
    "maybe",
    "actually",
    "really",
    "just",
    "please",
    "hmm",
    "well",
    "oh",
    "ok",
    "okay",
    "yes",
    "yeah",
    "yep",
    "sure",
];

/// The content words of a phrase: stemmed, without stop words or conversational fillers.
pub fn content_words(words: &[String]) -> Vec<String> {
    words
        .iter()
        .filter(|w| !FILLER_WORDS.contains(&w.as_str()))
        .map(|w| stem(w))
        .filter(|w| !STOP_WORDS.contains(&w.as_str()) && !w.is_empty())
        .collect()
}

/// Grounds an expression (its tokens) to the referents it may mean, best first; empty when it
/// names nothing in the scene.
pub fn ground_expression(vocab: &Vocabulary, words: &[String]) -> Vec<Match> {
    let content = content_words(words);
    // a position word the scene also names as an attribute (Panda `side`) is both: it scores
    // as a descriptor, and geometry still tells apart the referents it fits equally well (two
    // balls both on the right), so "the orange ball on the right" picks the one further right
    let described = |w: &str| {
        vocab
            .referents
            .iter()
            .any(|r| r.descriptors.iter().any(|d| d == w))
    };
    let position: Vec<&String> = content
        .iter()
        .filter(|w| POSITION_WORDS.contains(&w.as_str()))
        .collect();
    let descriptive: Vec<String> = content
        .iter()
        .filter(|w| !POSITION_WORDS.contains(&w.as_str()) || described(w))
        .cloned()
        .collect();
    if descriptive.is_empty() {
        return Vec::new();
    }
    let mut scored: Vec<Match> = vocab
        .referents
        .iter()
        .map(|r| Match {
            id: r.id.clone(),
            score: score(r, &descriptive),
        })
        .filter(|m| m.score >= MIN_SCORE)
        .collect();
    scored.sort_by(|a, b| b.score.total_cmp(&a.score));
    let Some(best) = scored.first().map(|m| m.score) else {
        return scored;
    };
    scored.retain(|m| m.score >= best - SCORE_MARGIN);
    if let Some(word) = position.first() {
        apply_position(vocab, word, described(word), &mut scored);
    }
    prefer_spelled_id(vocab, words, &mut scored);
    prefer_exact_name(vocab, words, &mut scored);
    scored
}

/// Whether two match scores are the same for ranking purposes.
fn tied(a: f64, b: f64) -> bool {
    (a - b).abs() < 1e-9
}

/// Demotes every match but `keep` (a position word or a spelled id picked it), and re-sorts.
fn demote_all_but(keep: usize, matches: &mut [Match]) {
    for (i, m) in matches.iter_mut().enumerate() {
        if i != keep {
            m.score *= 0.6;
        }
    }
    matches.sort_by(|a, b| b.score.total_cmp(&a.score));
}

/// A phrase that spells a referent's numbered id ("the grey box (grey box 2)", the fallback
/// [`describe`] gives when no attribute or side tells same-named objects apart) means that
/// referent, though the number is no descriptor of it.
fn prefer_spelled_id(vocab: &Vocabulary, words: &[String], matches: &mut [Match]) {
    if matches.len() < 2 {
        return;
    }
    let said: Vec<&String> = words.iter().filter(|w| !is_punct(w)).collect();
    let spelled = |id: &str| {
        let parts: Vec<&str> = id.split('_').collect();
        parts.len() >= 2
            && parts
                .last()
                .is_some_and(|p| p.chars().all(|c| c.is_ascii_digit()))
            && said
                .windows(parts.len())
                .any(|w| w.iter().zip(&parts).all(|(a, b)| a.as_str() == *b))
    };
    let hits: Vec<usize> = (0..matches.len())
        .filter(|&i| vocab.get(&matches[i].id).is_some() && spelled(&matches[i].id))
        .collect();
    if let [only] = hits.as_slice() {
        let best = matches[0].score;
        matches[*only].score = matches[*only].score.max(best);
        demote_all_but(*only, matches);
    }
}

/// Among equally good matches, the referent whose whole name is the expression, in order,
/// is the one meant ("Washington St @ Kneeland St" is not "Kneeland St & Washington St"; "the
/// door to the lobby" is not the lobby, whose use "entrance hall" also says door).
fn prefer_exact_name(vocab: &Vocabulary, words: &[String], matches: &mut [Match]) {
    // the words that can tell names apart: no marks, stop words ("it's", "the") or fillers
    let telling = |w: &String| {
        !is_punct(w) && !STOP_WORDS.contains(&w.as_str()) && !FILLER_WORDS.contains(&w.as_str())
    };
    let said: Vec<&String> = words.iter().filter(|w| telling(w)).collect();
    let exact = |m: &Match| {
        vocab.get(&m.id).is_some_and(|r| {
            let name: Vec<String> = tokens(&r.name).into_iter().filter(telling).collect();
            name.len() == said.len() && name.iter().zip(&said).all(|(n, w)| n == *w)
        })
    };
    let best = matches.first().map_or(0.0, |m| m.score);
    let top: Vec<bool> = matches.iter().map(|m| tied(m.score, best)).collect();
    let exact_top: Vec<bool> = matches
        .iter()
        .zip(&top)
        .map(|(m, t)| *t && exact(m))
        .collect();
    if top.iter().filter(|t| **t).count() < 2 || exact_top.iter().filter(|e| **e).count() != 1 {
        return;
    }
    for (m, e) in matches.iter_mut().zip(&exact_top) {
        if !e {
            m.score *= 0.9;
        }
    }
    matches.sort_by(|a, b| b.score.total_cmp(&a.score));
}

/// Fraction of the expression's words a referent explains, with a small bonus when the whole
/// name is said (so "Bank of America" beats another bank for "bank of america").
fn score(r: &Referent, words: &[String]) -> f64 {
    let matched: f64 = words
        .iter()
        .map(|w| {
            r.descriptors
                .iter()
                .map(|d| word_similarity(w, d))
                .fold(0.0, f64::max)
        })
        .sum();
    let base = matched / words.len() as f64;
    let full_name = !r.name_words.is_empty()
        && r.name_words
            .iter()
            .all(|n| words.iter().any(|w| word_similarity(w, n) >= 0.8));
    let name_bonus = if full_name { 0.1 } else { 0.0 };
    (base * 0.9 + name_bonus).min(1.0)
}

/// Re-ranks matches by a position word: the referent that best fits it gets the top score,
/// the others keep a reduced one (a position word is seldom said when only one fits). When
/// the word is also an attribute (`among_best`), it has already scored; geometry then only
/// breaks the tie among the referents that scored best.
fn apply_position(vocab: &Vocabulary, word: &str, among_best: bool, matches: &mut [Match]) {
    if matches.len() < 2 {
        return;
    }
    // robot frame: +y is to the robot's left, small x is near the robot
    let key = |m: &Match| -> Option<f64> {
        let p = vocab.get(&m.id)?.position?;
        Some(match word {
            "left" | "leftmost" => p[1],
            "right" | "rightmost" => -p[1],
            "front" | "nearest" | "closest" | "near" => -p[0],
            _ => p[0],
        })
    };
    let top = matches[0].score;
    let contenders = if among_best {
        matches.iter().take_while(|m| tied(m.score, top)).count()
    } else {
        matches.len()
    };
    if contenders < 2 {
        return;
    }
    let best = matches[..contenders]
        .iter()
        .enumerate()
        .filter_map(|(i, m)| key(m).map(|k| (i, k)))
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(i, _)| i);
    if let Some(b) = best {
        demote_all_but(b, matches);
    }
}

/// A short phrase that names `id` and, where its name is shared with any of `others` (or with
/// anything in the scene when `others` is empty), adds the attribute that tells them apart.
/// Only a phrase this module's own grounding resolves to `id` is used, so whoever reads it
/// back (the robot, or a user answering the robot) lands on the same object.
pub fn describe(vocab: &Vocabulary, id: &str, others: &[String]) -> String {
    let Some(r) = vocab.get(id) else {
        return id.replace('_', " ");
    };
    let phrases = descriptions(vocab, r, others);
    let resolves = |phrase: &String| {
        let matches: Vec<Match> = ground_expression(vocab, &tokens(phrase))
            .into_iter()
            .filter(|m| others.is_empty() || m.id == id || others.contains(&m.id))
            .collect();
        matches.first().is_some_and(|m| m.id == id)
            && matches
                .get(1)
                .is_none_or(|n| n.score < matches[0].score - 1e-9)
    };
    match phrases.iter().find(|p| resolves(p)) {
        Some(p) => p.clone(),
        None => phrases.into_iter().next().unwrap_or_else(|| r.name.clone()),
    }
}

/// The phrases that could name `r`, most natural first: its bare name when nothing shares it,
/// else the name with one telling attribute, then a position, then its id.
fn descriptions(vocab: &Vocabulary, r: &Referent, others: &[String]) -> Vec<String> {
    let same_name: Vec<&Referent> = vocab
        .referents
        .iter()
        .filter(|o| o.id != r.id && o.name.eq_ignore_ascii_case(&r.name))
        .filter(|o| others.is_empty() || others.contains(&o.id))
        .collect();
    let proper = r.name.chars().next().is_some_and(char::is_uppercase);
    let article = if proper { "" } else { "the " };
    if same_name.is_empty() {
        return vec![format!("{article}{}", r.name)];
    }
    let mut out = Vec::new();
    for key in [
        "size",
        "color",
        "colour",
        "owner",
        "side",
        "depth",
        "placement",
        "addr:street",
        "street",
        "floor",
        "material",
        "room_number",
        "role",
    ] {
        if let Some(v) = r.attr(key)
            && same_name.iter().all(|o| o.attr(key) != Some(v))
        {
            out.push(match key {
                "size" | "color" | "colour" | "material" | "depth" => {
                    format!("{article}{v} {}", r.name)
                }
                "side" if v == "middle" => format!("{article}{} in the middle", r.name),
                "side" => format!("{article}{} on the {v}", r.name),
                "placement" => format!("{article}{} {}", r.name, v.replace('_', " ")),
                "room_number" => format!("{article}{} in room {v}", r.name),
                "role" => format!("the {v}'s {}", r.name.to_lowercase()),
                "owner" => format!("{v}'s {}", r.name),
                "floor" => format!("{article}{} on floor {v}", r.name),
                _ => format!("{article}{} on {v}", r.name),
            });
        }
    }
    if let (Some(p), true) = (r.position, same_name.iter().all(|o| o.position.is_some())) {
        let ys: Vec<f64> = same_name
            .iter()
            .filter_map(|o| o.position.map(|q| q[1]))
            .collect();
        if ys.iter().all(|&y| p[1] > y) {
            out.push(format!("{article}{} on the left", r.name));
        }
        if ys.iter().all(|&y| p[1] < y) {
            out.push(format!("{article}{} on the right", r.name));
        }
    }
    out.push(format!("{article}{} ({})", r.name, r.id.replace('_', " ")));
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::text::tokens;
    use crate::vocab::fixtures;

    fn ids(v: &Vocabulary, phrase: &str) -> Vec<String> {
        ground_expression(v, &tokens(phrase))
            .into_iter()
            .map(|m| m.id)
            .collect()
    }

    #[test]
    fn a_shared_name_grounds_to_every_referent_with_it() {
        let v = Vocabulary::from_scene(&fixtures::panda());
        let got = ids(&v, "the orange cube");
        assert_eq!(got.len(), 2);
        assert!(got.iter().all(|id| id.starts_with("orange_cube")));
    }

    #[test]
    fn an_attribute_word_resolves_the_ambiguity() {
        let v = Vocabulary::from_scene(&fixtures::panda());
        assert_eq!(ids(&v, "the big orange box")[0], "orange_cube_2");
    }

    #[test]
    fn position_words_rank_by_geometry() {
        let v = Vocabulary::from_scene(&fixtures::panda());
        assert_eq!(ids(&v, "the orange cube on the left")[0], "orange_cube_1");
        assert_eq!(ids(&v, "the right orange cube")[0], "orange_cube_2");
    }

    /// The fixture with a `side` attribute that both orange cubes share, so "left" and
    /// "right" are descriptors of the scene and still must not tie the two cubes.
    fn panda_with_sides() -> Vocabulary {
        let mut scene = fixtures::panda();
        for o in &mut scene.objects {
            let side = if o.id == "blue_cube" { "left" } else { "right" };
            o.attributes.insert("side".into(), side.into());
        }
        Vocabulary::from_scene(&scene)
    }

    #[test]
    fn geometry_breaks_the_tie_a_shared_side_attribute_leaves() {
        let v = panda_with_sides();
        let m = ground_expression(&v, &tokens("the orange cube on the right"));
        assert_eq!(m[0].id, "orange_cube_2");
        assert!(m[1].score < m[0].score);
        assert_eq!(ids(&v, "the orange cube on the left")[0], "orange_cube_1");
    }

    #[test]
    fn a_spelled_numbered_id_names_that_referent() {
        let v = Vocabulary::from_scene(&fixtures::panda());
        assert_eq!(ids(&v, "the red ball (red ball 2)")[0], "red_ball_2");
        assert_eq!(ids(&v, "the red ball (red ball 1)")[0], "red_ball_1");
    }

    #[test]
    fn conversational_fillers_do_not_dilute_the_match() {
        let v = Vocabulary::from_scene(&fixtures::panda());
        let m = ground_expression(&v, &tokens("i think definitely the blue cube"));
        assert_eq!(m[0].id, "blue_cube");
        assert!(m[0].score > 0.9);
    }

    #[test]
    fn categories_streets_and_typos_ground_landmarks() {
        let v = Vocabulary::from_scene(&fixtures::city());
        assert_eq!(ids(&v, "the coffee shop on main street")[0], "blue_bottle");
        assert_eq!(ids(&v, "the pharmcy")[0], "cvs");
        assert_eq!(ids(&v, "the cafe").len(), 2);
    }

    #[test]
    fn a_phrase_naming_nothing_grounds_to_nothing() {
        let v = Vocabulary::from_scene(&fixtures::city());
        assert!(ids(&v, "the spaceship").is_empty());
    }

    #[test]
    fn descriptions_add_the_distinguishing_attribute() {
        let v = Vocabulary::from_scene(&fixtures::panda());
        assert_eq!(describe(&v, "orange_cube_1", &[]), "the small orange cube");
        assert_eq!(describe(&v, "blue_cube", &[]), "the blue cube");
        let c = Vocabulary::from_scene(&fixtures::city());
        assert_eq!(describe(&c, "starbucks", &[]), "Starbucks");
    }
}
