//! Referring expressions: how a person would name an object, and which objects each naming
//! fits. A naming that fits several objects is a source of referential ambiguity.

use std::collections::BTreeMap;

use crate::model::{Domain, Scene, SceneObject};

/// One way to refer to an object and every object (of the pool) it fits.
#[derive(Debug, Clone, PartialEq)]
pub struct Description {
    /// The words, e.g. "the red cube", "Tom's office", "the cafe".
    pub phrase: String,
    /// Ids of the pool objects the phrase fits, in scene order; contains the target.
    pub referents: Vec<String>,
}

impl Description {
    /// Whether the phrase picks out exactly one object.
    pub fn is_unique(&self) -> bool {
        self.referents.len() == 1
    }
}

/// The features a naming can use, derived from an object's attributes and name.
fn features(domain: Domain, o: &SceneObject) -> BTreeMap<&'static str, String> {
    let mut f = BTreeMap::new();
    let mut put = |k: &'static str, v: Option<&str>| {
        if let Some(v) = v.filter(|v| !v.is_empty()) {
            f.insert(k, v.replace('_', " "));
        }
    };
    put("name", Some(&o.name));
    match domain {
        Domain::Panda => {
            for k in ["colour", "shape", "size", "side", "depth", "placement"] {
                put(k, o.attr(k));
            }
        }
        Domain::School | Domain::Factory => {
            put("noun", Some(&o.kind));
            put("owner_first", o.attr("owner_first"));
            put("subject", o.attr("subject"));
            let stem = o
                .name
                .trim_end_matches(|c: char| c.is_ascii_digit() || c == ' ');
            put("stem", Some(stem));
        }
        Domain::City => {
            put("category", o.attr("category"));
            put("cuisine", o.attr("cuisine"));
            put("street", o.attr("addr:street"));
            put("brand", o.attr("brand"));
        }
    }
    f
}

/// A naming pattern: the features it uses and how it reads.
struct Pattern {
    keys: &'static [&'static str],
    render: fn(&BTreeMap<&'static str, String>) -> String,
}

fn get<'a>(f: &'a BTreeMap<&'static str, String>, k: &str) -> &'a str {
    f.get(k).map(String::as_str).unwrap_or("")
}

fn panda_patterns() -> Vec<Pattern> {
    vec![
        Pattern {
            keys: &["colour", "shape"],
            render: |f| format!("the {} {}", get(f, "colour"), get(f, "shape")),
        },
        Pattern {
            keys: &["shape"],
            render: |f| format!("the {}", get(f, "shape")),
        },
        Pattern {
            keys: &["colour"],
            render: |f| format!("the {} one", get(f, "colour")),
        },
        Pattern {
            keys: &["colour", "shape", "side"],
            render: |f| {
                let side = match get(f, "side") {
                    "middle" => "in the middle".to_string(),
                    s => format!("on the {s}"),
                };
                format!("the {} {} {side}", get(f, "colour"), get(f, "shape"))
            },
        },
        Pattern {
            keys: &["colour", "shape", "size"],
            render: |f| {
                let size = if get(f, "size") == "small" {
                    "small"
                } else {
                    "big"
                };
                format!("the {size} {} {}", get(f, "colour"), get(f, "shape"))
            },
        },
        Pattern {
            keys: &["colour", "shape", "depth"],
            render: |f| {
                let where_ = if get(f, "depth") == "near" {
                    "closest to you"
                } else {
                    "at the far end of the table"
                };
                format!("the {} {} {where_}", get(f, "colour"), get(f, "shape"))
            },
        },
        Pattern {
            keys: &["colour", "shape", "side", "depth"],
            render: |f| {
                let depth = if get(f, "depth") == "near" {
                    "front"
                } else {
                    "back"
                };
                let side = match get(f, "side") {
                    "middle" => "middle".to_string(),
                    s => s.to_string(),
                };
                format!(
                    "the {} {} at the {depth} {side}",
                    get(f, "colour"),
                    get(f, "shape")
                )
            },
        },
        Pattern {
            keys: &["colour", "shape", "placement"],
            render: |f| {
                let where_ = if get(f, "placement") == "floating" {
                    "hanging above the table"
                } else {
                    "on the table"
                };
                format!("the {} {} {where_}", get(f, "colour"), get(f, "shape"))
            },
        },
        Pattern {
            keys: &["colour", "shape", "side", "depth", "size"],
            render: |f| {
                let size = if get(f, "size") == "small" {
                    "smaller"
                } else {
                    "bigger"
                };
                format!(
                    "the {size} {} {} on the {}, {} side",
                    get(f, "colour"),
                    get(f, "shape"),
                    get(f, "side"),
                    if get(f, "depth") == "near" {
                        "near"
                    } else {
                        "far"
                    }
                )
            },
        },
    ]
}

fn site_patterns() -> Vec<Pattern> {
    vec![
        Pattern {
            keys: &["owner_first"],
            render: |f| format!("{}'s office", get(f, "owner_first")),
        },
        Pattern {
            keys: &["stem"],
            render: |f| article(get(f, "stem")),
        },
        Pattern {
            keys: &["noun"],
            render: |f| format!("the {}", get(f, "noun")),
        },
        Pattern {
            keys: &["name"],
            render: |f| article(get(f, "name")),
        },
    ]
}

fn city_patterns() -> Vec<Pattern> {
    vec![
        Pattern {
            keys: &["name"],
            render: |f| get(f, "name").to_string(),
        },
        Pattern {
            keys: &["category"],
            render: |f| format!("the {}", category_noun(get(f, "category"))),
        },
        Pattern {
            keys: &["cuisine"],
            render: |f| cuisine_noun(get(f, "cuisine")),
        },
        Pattern {
            keys: &["brand"],
            render: |f| get(f, "brand").to_string(),
        },
        Pattern {
            keys: &["category", "street"],
            render: |f| {
                format!(
                    "the {} on {}",
                    category_noun(get(f, "category")),
                    get(f, "street")
                )
            },
        },
        Pattern {
            keys: &["street"],
            render: |f| format!("the place on {}", get(f, "street")),
        },
    ]
}

/// How people say an OSM category value (`convenience` → "convenience store").
fn category_noun(category: &str) -> String {
    match category {
        "convenience" => "convenience store",
        "beauty" => "beauty salon",
        "clothes" => "clothing store",
        "fast food" => "fast food place",
        "alcohol" => "liquor store",
        "books" => "bookshop",
        "shoes" => "shoe store",
        "mobile phone" => "phone shop",
        "car repair" => "garage",
        "building" => "building",
        other => other,
    }
    .to_string()
}

/// "the coffee shop", "the thai place".
fn cuisine_noun(cuisine: &str) -> String {
    let first = cuisine.split([';', ',']).next().unwrap_or(cuisine).trim();
    if first.contains("coffee") {
        "the coffee shop".to_string()
    } else {
        format!("the {first} place")
    }
}

/// "the lobby" for common nouns, the bare name for possessives and proper-looking names.
fn article(name: &str) -> String {
    let proper = name.contains("'s ") || name.chars().next().is_some_and(char::is_uppercase);
    if proper {
        name.to_string()
    } else {
        format!("the {name}")
    }
}

/// Every naming of `target` that its features support, with the pool objects each fits;
/// the pool is the set of objects a listener would consider (e.g. all goal objects).
pub fn descriptions(
    scene: &Scene,
    target: &SceneObject,
    pool: &[&SceneObject],
) -> Vec<Description> {
    let patterns = match scene.domain {
        Domain::Panda => panda_patterns(),
        Domain::School | Domain::Factory => site_patterns(),
        Domain::City => city_patterns(),
    };
    let mine = features(scene.domain, target);
    let all: Vec<(&SceneObject, BTreeMap<&'static str, String>)> = pool
        .iter()
        .map(|o| (*o, features(scene.domain, o)))
        .collect();
    let mut out: Vec<Description> = Vec::new();
    for pattern in patterns {
        if !pattern.keys.iter().all(|k| mine.contains_key(k)) {
            continue;
        }
        let referents: Vec<String> = all
            .iter()
            .filter(|(_, f)| pattern.keys.iter().all(|k| f.get(k) == mine.get(k)))
            .map(|(o, _)| o.id.clone())
            .collect();
        let phrase = (pattern.render)(&mine);
        if referents.contains(&target.id) && !out.iter().any(|d| d.phrase == phrase) {
            out.push(Description { phrase, referents });
        }
    }
    out
}

/// The first naming that picks out `target` alone, else the one that fits fewest objects.
pub fn precise(scene: &Scene, target: &SceneObject, pool: &[&SceneObject]) -> Description {
    let all = descriptions(scene, target, pool);
    all.iter()
        .find(|d| d.is_unique())
        .or_else(|| all.iter().min_by_key(|d| d.referents.len()))
        .cloned()
        .unwrap_or_else(|| Description {
            phrase: article(&target.name),
            referents: vec![target.id.clone()],
        })
}

/// Namings of `target` that fit several objects (candidates for a referential ambiguity).
pub fn ambiguous(scene: &Scene, target: &SceneObject, pool: &[&SceneObject]) -> Vec<Description> {
    descriptions(scene, target, pool)
        .into_iter()
        .filter(|d| !d.is_unique())
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn two_toms_make_toms_office_ambiguous_and_the_full_name_precise() {
        let scene = crate::sites::school().expect("school");
        let pool: Vec<&SceneObject> = scene.objects.iter().collect();
        let tom = scene.object("office_tom_alvarez").expect("exists");
        let amb = ambiguous(&scene, tom, &pool);
        assert!(
            amb.iter()
                .any(|d| d.phrase == "Tom's office" && d.referents.len() == 2)
        );
        let p = precise(&scene, tom, &pool);
        assert!(p.is_unique(), "{p:?}");
        assert_eq!(p.phrase, "Tom Alvarez's office");
    }

    #[test]
    fn panda_duplicates_have_an_ambiguous_colour_and_shape_naming() {
        let scene = crate::panda::generate(3).expect("panda");
        let pool: Vec<&SceneObject> = scene
            .objects
            .iter()
            .filter(|o| o.kind == "object")
            .collect();
        let dup = pool
            .iter()
            .find(|o| pool.iter().filter(|q| q.name == o.name).count() > 1)
            .expect("the generator forces a duplicate");
        let amb = ambiguous(&scene, dup, &pool);
        assert!(amb.iter().any(|d| d.phrase == format!("the {}", dup.name)));
    }
}
