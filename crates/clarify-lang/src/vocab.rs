//! The closed proposition vocabulary of one scene: which referents exist, how an instruction can
//! name them (descriptor words with synonyms), and which proposition a goal or an avoidance on
//! each one becomes in the scene's logic (DESIGN §4: Panda `reach(o)`/`avoid(o)`, sites
//! `at(r)`/`avoid(z)`, City LTL with plain landmark ids).

use std::collections::BTreeMap;

use clarify_logic::stl::{Formula, Prop};
use clarify_scene::{Domain, Geometry, Scene};

use crate::text::{stem, tokens};

/// Attribute keys that carry no words a person would use to pick an object out.
const IGNORED_KEYS: &[&str] = &[
    "hours",
    "phone",
    "website",
    "url",
    "wikidata",
    "wikipedia",
    "postcode",
    "lat",
    "long",
    "height",
    "levels",
    "state",
    "country",
    "city",
    "email",
    "fax",
    "wheelchair",
    "source",
];

/// Words that never identify a referent, even when they occur in its name.
pub const STOP_WORDS: &[&str] = &[
    "the", "a", "an", "of", "and", "at", "on", "in", "to", "for", "by", "with", "s", "one", "ones",
    "this", "that", "these", "those", "some", "any", "my", "our", "your", "its", "yes", "no",
    "thing", "object", "place", "spot", "there", "it", "them", "building",
];

/// Synonym groups: any word of a group also describes a referent described by another.
const SYNONYMS: &[&[&str]] = &[
    &[
        "cafe",
        "café",
        "coffee",
        "coffeehouse",
        "coffeeshop",
        "espresso",
    ],
    &["restaurant", "eatery", "diner", "bistro", "dining"],
    &["fast_food", "fast", "burger", "takeaway", "takeout"],
    &["pharmacy", "drugstore", "chemist", "apothecary"],
    &["supermarket", "grocery", "groceries", "market", "grocer"],
    &["convenience", "corner", "minimart"],
    &["bank", "atm"],
    &["post_office", "post", "mail", "postal"],
    &["library", "books"],
    &["park", "garden", "playground"],
    &["fuel", "gas", "petrol"],
    &["hotel", "inn", "lodging", "motel"],
    &["bar", "pub", "tavern"],
    &["cinema", "theatre", "theater", "movies"],
    &["college", "university", "campus"],
    &["school", "academy"],
    &["hospital", "clinic"],
    &["place_of_worship", "church", "chapel", "temple"],
    &["cube", "box", "block", "brick"],
    &["ball", "sphere", "orb"],
    &["cylinder", "can", "tube", "cylindrical"],
    &["small", "little", "tiny", "smaller", "smallest"],
    &[
        "large", "big", "huge", "larger", "bigger", "biggest", "largest",
    ],
    &["gray", "grey", "silver"],
    &["purple", "violet"],
    &["office", "room"],
    &["corridor", "hallway", "hall", "aisle"],
    &["door", "doorway", "entrance", "exit"],
    &["charger", "charging", "dock"],
    &[
        "people_zone",
        "people",
        "crowd",
        "person",
        "persons",
        "humans",
        "workers",
    ],
    &["hazard", "danger", "dangerous", "hazardous"],
    &["obstacle", "obstruction"],
    &["machine", "machinery", "equipment"],
    &["lab", "laboratory"],
    &["toilet", "restroom", "bathroom", "washroom"],
    &["kitchen", "kitchenette", "pantry"],
];

/// How a goal or an avoidance is written in a scene's logic.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Logic {
    /// STL with `reach(o)` goals and `avoid(o)` safety (Panda).
    StlReach,
    /// STL with `at(r)` goals and `avoid(z)` safety (Go2 sites).
    StlAt,
    /// LTL over plain landmark ids (City).
    Ltl,
}

/// One thing an instruction can refer to.
#[derive(Debug, Clone, PartialEq)]
pub struct Referent {
    /// Identifier used in propositions.
    pub id: String,
    /// Human-readable name.
    pub name: String,
    /// Object kind from the scene (`object`, `obstacle`, `landmark`, `room`, …).
    pub kind: String,
    /// Semantic attributes from the scene.
    pub attributes: BTreeMap<String, String>,
    /// Stemmed words that describe it, with their synonyms.
    pub descriptors: Vec<String>,
    /// Stemmed words of its name alone (an exact name match outranks an attribute match).
    pub name_words: Vec<String>,
    /// Planar position (x, y) where the scene gives one, for "left"/"right"/"near" words.
    pub position: Option<[f64; 2]>,
    /// Whether the scene admits it as a goal (`reach`/`at`, or a City landmark).
    pub goal_ok: bool,
    /// Whether the scene admits keeping clear of it (`avoid`, or `G ¬l` in the City).
    pub avoid_ok: bool,
    /// Whether safety cues ("be careful") plausibly refer to it: Panda obstacles, site
    /// keep-out zones.
    pub hazard: bool,
}

impl Referent {
    /// Whether safety cues ("be careful") plausibly refer to it.
    pub fn is_hazard(&self) -> bool {
        self.hazard
    }

    /// The value of an attribute, if present.
    pub fn attr(&self, key: &str) -> Option<&str> {
        self.attributes.get(key).map(String::as_str)
    }
}

/// The referents of one scene and its proposition conventions.
#[derive(Debug, Clone)]
pub struct Vocabulary {
    /// Scene domain.
    pub domain: Domain,
    /// Proposition convention.
    pub logic: Logic,
    /// Every referent, in scene order.
    pub referents: Vec<Referent>,
    /// Time step of the planner grid in seconds.
    pub dt: f64,
    /// The last time on the planning grid in seconds, `(horizon_steps − 1) · dt`: the whole
    /// horizon window `[0, horizon]` as the template families write it.
    pub horizon: f64,
}

impl Vocabulary {
    /// Builds the vocabulary of a scene.
    pub fn from_scene(scene: &Scene) -> Self {
        let logic = match scene.domain {
            Domain::Panda => Logic::StlReach,
            Domain::City => Logic::Ltl,
            Domain::School | Domain::Factory => Logic::StlAt,
        };
        let goal_ids = scene.goal_ids();
        let referents = scene
            .objects
            .iter()
            .map(|o| {
                let mut words: Vec<String> = Vec::new();
                let push_words = |text: &str, words: &mut Vec<String>| {
                    for t in tokens(&text.replace(['_', ':', '-'], " ")) {
                        let s = stem(&t);
                        let useless = STOP_WORDS.contains(&s.as_str()) || crate::text::is_punct(&s);
                        if !useless && !words.contains(&s) {
                            words.push(s);
                        }
                    }
                };
                push_words(&o.name, &mut words);
                let name_words = words.clone();
                push_words(&o.kind, &mut words);
                for (k, v) in &o.attributes {
                    if IGNORED_KEYS.iter().any(|i| k.contains(i)) || v == "yes" || v == "no" {
                        continue;
                    }
                    push_words(v, &mut words);
                }
                let mut with_synonyms = words.clone();
                for w in &words {
                    for group in SYNONYMS {
                        if group
                            .iter()
                            .any(|g| stem(g) == *w || g.replace('_', " ") == *w)
                        {
                            for g in group.iter() {
                                for part in g.split('_') {
                                    let s = stem(part);
                                    if !with_synonyms.contains(&s) {
                                        with_synonyms.push(s);
                                    }
                                }
                            }
                        }
                    }
                }
                let position = match &o.geometry {
                    Geometry::Sphere { center, .. } | Geometry::Box { center, .. } => {
                        Some([center[0], center[1]])
                    }
                    Geometry::Node { position, .. } => Some(*position),
                    Geometry::Polygon { vertices } if !vertices.is_empty() => {
                        let n = vertices.len() as f64;
                        let (sx, sy) = vertices
                            .iter()
                            .fold((0.0, 0.0), |(sx, sy), v| (sx + v[0], sy + v[1]));
                        Some([sx / n, sy / n])
                    }
                    Geometry::Polygon { .. } => None,
                };
                let induced = o.induced(scene.domain);
                let hazard = match scene.domain {
                    Domain::Panda => o.kind == "obstacle",
                    Domain::City => false,
                    Domain::School | Domain::Factory => induced.avoid,
                };
                Referent {
                    goal_ok: induced.goal && goal_ids.contains(&o.id.as_str()),
                    avoid_ok: induced.avoid || scene.domain == Domain::City,
                    hazard,
                    id: o.id.clone(),
                    name: o.name.clone(),
                    kind: o.kind.clone(),
                    attributes: o.attributes.clone(),
                    descriptors: with_synonyms,
                    name_words,
                    position,
                }
            })
            .collect();
        Vocabulary {
            domain: scene.domain,
            logic,
            referents,
            dt: scene.dt,
            horizon: round_time(scene.dt * scene.horizon_steps.saturating_sub(1) as f64),
        }
    }

    /// The referent with this id.
    pub fn get(&self, id: &str) -> Option<&Referent> {
        self.referents.iter().find(|r| r.id == id)
    }

    /// The display name of an id (the id itself if unknown).
    pub fn name_of(&self, id: &str) -> String {
        self.get(id)
            .map_or_else(|| id.replace('_', " "), |r| r.name.clone())
    }

    /// The STL proposition for reaching a referent.
    pub fn goal_prop(&self, id: &str) -> Formula {
        match self.logic {
            Logic::StlAt => Formula::prop("at", id),
            _ => Formula::prop("reach", id),
        }
    }

    /// The STL proposition that holds while the robot keeps clear of a referent.
    pub fn avoid_prop(&self, id: &str) -> Formula {
        Formula::prop("avoid", id)
    }

    /// Which referent an STL proposition names, and whether it is a goal (`true`) or an
    /// avoidance (`false`); `None` for a proposition outside the vocabulary.
    pub fn read_prop(&self, p: &Prop) -> Option<(String, bool)> {
        let [arg] = p.args.as_slice() else {
            return None;
        };
        let r = self.get(arg)?;
        match (self.logic, p.name.as_str()) {
            (Logic::StlReach, "reach") | (Logic::StlAt, "at") if r.goal_ok => {
                Some((arg.clone(), true))
            }
            (Logic::StlReach | Logic::StlAt, "avoid") if r.avoid_ok => Some((arg.clone(), false)),
            _ => None,
        }
    }

    /// Snaps a time in seconds to the planner grid and clips it to the horizon.
    pub fn snap(&self, t: f64) -> f64 {
        if !t.is_finite() {
            return self.horizon;
        }
        let steps = (t / self.dt).round();
        round_time((steps * self.dt).clamp(0.0, self.horizon))
    }
}

/// Rounds a time in seconds to 1e-9 so decimal grids print exactly (0.05 · 3 = 0.15), as the
/// template families do.
pub fn round_time(t: f64) -> f64 {
    (t * 1e9).round() / 1e9
}

#[cfg(test)]
pub(crate) mod fixtures {
    //! Small hand-made scenes for unit tests (the built-in generators live in clarify-scene).

    use std::collections::BTreeMap;

    use clarify_scene::{Domain, Geometry, Scene, SceneObject};

    fn object(
        id: &str,
        name: &str,
        kind: &str,
        attrs: &[(&str, &str)],
        at: [f64; 3],
    ) -> SceneObject {
        SceneObject {
            id: id.into(),
            name: name.into(),
            kind: kind.into(),
            attributes: attrs
                .iter()
                .map(|(k, v)| (k.to_string(), v.to_string()))
                .collect::<BTreeMap<_, _>>(),
            geometry: Geometry::Box {
                center: at,
                half_extents: [0.04; 3],
            },
        }
    }

    /// A tabletop with two orange cubes, a blue cube, a green cylinder and two red balls.
    pub fn panda() -> Scene {
        let c = |colour: &'static str, shape: &'static str, size: &'static str| {
            vec![("color", colour), ("shape", shape), ("size", size)]
        };
        Scene {
            name: "panda:test".into(),
            domain: Domain::Panda,
            bounds: [[0.0, -0.75, 0.62], [0.9, 0.75, 1.2]],
            start: [0.3, 0.0, 0.9],
            dt: 0.05,
            horizon_steps: 64,
            objects: vec![
                object(
                    "orange_cube_1",
                    "orange cube",
                    "object",
                    &c("orange", "cube", "small"),
                    [0.5, 0.4, 0.65],
                ),
                object(
                    "orange_cube_2",
                    "orange cube",
                    "object",
                    &c("orange", "cube", "large"),
                    [0.6, -0.4, 0.65],
                ),
                object(
                    "blue_cube",
                    "blue cube",
                    "object",
                    &c("blue", "cube", "small"),
                    [0.4, 0.1, 0.65],
                ),
                object(
                    "green_cylinder",
                    "green cylinder",
                    "object",
                    &c("green", "cylinder", "small"),
                    [0.7, 0.2, 0.65],
                ),
                object(
                    "red_ball_1",
                    "red ball",
                    "obstacle",
                    &c("red", "ball", "large"),
                    [0.5, 0.0, 0.7],
                ),
                object(
                    "red_ball_2",
                    "red ball",
                    "obstacle",
                    &c("red", "ball", "small"),
                    [0.3, -0.3, 0.9],
                ),
            ],
            graph: None,
        }
    }

    /// A few city landmarks with categories and street addresses.
    pub fn city() -> Scene {
        let l = |cat: &'static str, street: &'static str, number: &'static str| {
            vec![
                ("category", cat),
                ("street", street),
                ("housenumber", number),
            ]
        };
        let objects = vec![
            object(
                "bank_of_america",
                "Bank of America",
                "landmark",
                &l("bank", "Main Street", "10"),
                [0.0, 0.0, 0.0],
            ),
            object(
                "blue_bottle",
                "Blue Bottle Coffee",
                "landmark",
                &l("cafe", "Main Street", "24"),
                [50.0, 0.0, 0.0],
            ),
            object(
                "starbucks",
                "Starbucks",
                "landmark",
                &l("cafe", "Oak Avenue", "3"),
                [0.0, 80.0, 0.0],
            ),
            object(
                "lincoln_school",
                "Lincoln Elementary School",
                "landmark",
                &l("school", "Oak Avenue", "15"),
                [40.0, 60.0, 0.0],
            ),
            object(
                "cvs",
                "CVS Pharmacy",
                "landmark",
                &l("pharmacy", "Elm Street", "7"),
                [90.0, 20.0, 0.0],
            ),
            object(
                "post_office",
                "US Post Office",
                "landmark",
                &l("post_office", "Elm Street", "30"),
                [100.0, 60.0, 0.0],
            ),
            object(
                "public_library",
                "Public Library",
                "landmark",
                &l("library", "Park Road", "1"),
                [20.0, 120.0, 0.0],
            ),
            object(
                "city_park",
                "Riverside Park",
                "landmark",
                &l("park", "Park Road", "2"),
                [70.0, 130.0, 0.0],
            ),
        ];
        Scene {
            name: "city:test".into(),
            domain: Domain::City,
            bounds: [[0.0, 0.0, 0.0], [150.0, 150.0, 0.0]],
            start: [0.0, 0.0, 0.0],
            dt: 1.0,
            horizon_steps: 64,
            objects,
            graph: None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn descriptors_include_attributes_and_synonyms() {
        let v = Vocabulary::from_scene(&fixtures::city());
        let cafe = v.get("blue_bottle").expect("fixture has blue_bottle");
        assert!(cafe.descriptors.contains(&"cafe".to_string()));
        assert!(cafe.descriptors.contains(&"coffee".to_string()));
        assert!(cafe.descriptors.contains(&"main".to_string()));
        assert!(!cafe.descriptors.contains(&"of".to_string()));
    }

    #[test]
    fn props_read_back_to_referents_by_domain_convention() {
        let v = Vocabulary::from_scene(&fixtures::panda());
        assert_eq!(
            v.read_prop(&Prop::unary("reach", "blue_cube")),
            Some(("blue_cube".into(), true))
        );
        assert_eq!(v.read_prop(&Prop::unary("at", "blue_cube")), None);
        assert_eq!(v.read_prop(&Prop::unary("reach", "ghost")), None);
    }

    #[test]
    fn snapping_rounds_to_the_grid_and_clips_to_the_horizon() {
        let v = Vocabulary::from_scene(&fixtures::panda());
        assert!((v.snap(1.02) - 1.0).abs() < 1e-9);
        assert!((v.snap(10.0) - 3.15).abs() < 1e-9);
    }
}
