//! City scenes from the shipped OpenStreetMap landmark maps (`data/osm/`, © OpenStreetMap
//! contributors, ODbL 1.0; compiled by Lang2LTL and Lang2LTL-2).
//!
//! * **Positions**: lat/long where present, by an equirectangular projection about the
//!   centroid (x east, y north, metres); otherwise a deterministic layout seeded by the map
//!   name in a square about 1 km wide, where landmarks sharing `addr:street` lie along that
//!   street ordered by house number. A landmark lacking coordinates in a map that has them is
//!   placed inside the others' bounding box, seeded the same way.
//! * **Sampling**: maps over 40 landmarks are sampled to 40, seeded by the map name (Lang2LTL's
//!   `random.sample(lmks, 40)`).
//! * **Transition system**: node `i < L` is landmark `i` (label `[id]`); every landmark hangs
//!   off its own unlabelled junction `junction_i` by a short spur, so travelling never forces
//!   a visit; junctions are joined by symmetric 3-nearest-neighbour edges plus a minimum
//!   spanning tree (so the graph is connected), weighted by Euclidean length; the last node is
//!   the unlabelled `start` near the centroid, tied to its nearest junction. Every node has a
//!   `stay` self-loop, the edge `(i, i, 0.0)`.
//! * **Propositions**: the plain landmark ids (LTL); the CLI prints them as `at(ID)`.

use std::collections::{BTreeMap, BTreeSet};

use rand::Rng;
use rand::SeedableRng;
use rand::seq::SliceRandom;
use rand_chacha::ChaCha8Rng;
use serde_json::Value;

use crate::error::SceneError;
use crate::ids::{disambiguate, snake_case};
use crate::model::{Domain, Geometry, Scene, SceneObject, TransitionSystem};

/// Most landmarks kept per map (Lang2LTL).
pub const MAX_LANDMARKS: usize = 40;
/// Length of the spur from a junction to its landmark (m).
pub const SPUR_M: f64 = 15.0;
/// Neighbours per junction in the k-nearest-neighbour graph.
pub const K_NEAREST: usize = 3;
const EARTH_RADIUS_M: f64 = 6_371_000.0;
const LAYOUT_SIDE_M: f64 = 1000.0;

macro_rules! maps {
    ($($dir:literal / $name:literal),* $(,)?) => {
        /// Every shipped map: (name, JSON text), in name order.
        pub const MAPS: &[(&str, &str)] = &[
            $(($name, include_str!(concat!("../../../data/osm/", $dir, "/", $name, ".json"))),)*
        ];
    };
}

maps!(
    "lang2ltl2_osm" / "auckland",
    "lang2ltl2_osm" / "blackstone",
    "lang2ltl_lmks" / "boston",
    "lang2ltl_lmks" / "charlotte_1",
    "lang2ltl_lmks" / "charlotte_2",
    "lang2ltl_lmks" / "chicago_1",
    "lang2ltl_lmks" / "chicago_2",
    "lang2ltl_lmks" / "columbus_1",
    "lang2ltl_lmks" / "columbus_2",
    "lang2ltl_lmks" / "denver_1",
    "lang2ltl_lmks" / "denver_2",
    "lang2ltl_lmks" / "houston",
    "lang2ltl_lmks" / "indianapolis",
    "lang2ltl_lmks" / "jacksonville_1",
    "lang2ltl_lmks" / "jacksonville_2",
    "lang2ltl_lmks" / "los_angeles_1",
    "lang2ltl_lmks" / "los_angeles_2",
    "lang2ltl_lmks" / "new_york_1",
    "lang2ltl_lmks" / "new_york_2",
    "lang2ltl_lmks" / "philadelphia_1",
    "lang2ltl_lmks" / "philadelphia_2",
    "lang2ltl_lmks" / "san_diego_1",
    "lang2ltl_lmks" / "san_diego_2",
    "lang2ltl_lmks" / "seattle",
);

/// The ODbL notice shown wherever city data is displayed.
pub const ATTRIBUTION: &str = "Map data © OpenStreetMap contributors, ODbL 1.0 \
     (https://opendatacommons.org/licenses/odbl/); landmark lists from Lang2LTL / Lang2LTL-2.";

/// Names of the shipped maps.
pub fn map_names() -> Vec<&'static str> {
    MAPS.iter().map(|(n, _)| *n).collect()
}

/// Builds the scene `city:MAP`.
pub fn load(map: &str) -> Result<Scene, SceneError> {
    let text = MAPS
        .iter()
        .find(|(n, _)| *n == map)
        .map(|(_, t)| *t)
        .ok_or_else(|| SceneError::UnknownMap {
            name: map.to_string(),
            available: map_names().join(", "),
        })?;
    from_osm_json(map, text)
}

struct Landmark {
    name: String,
    tags: BTreeMap<String, String>,
    latlong: Option<(f64, f64)>,
}

/// Builds a city scene from a Lang2LTL-format landmark file (`{name: {tag: value}}`).
pub fn from_osm_json(map: &str, text: &str) -> Result<Scene, SceneError> {
    let file = format!("data/osm/{map}.json");
    let parsed: BTreeMap<String, BTreeMap<String, Value>> =
        serde_json::from_str(text).map_err(|e| SceneError::Parse {
            file: file.clone(),
            message: e.to_string(),
        })?;
    let mut landmarks: Vec<Landmark> = parsed
        .into_iter()
        .map(|(name, tags)| to_landmark(name, tags))
        .collect();
    if landmarks.is_empty() {
        return Err(SceneError::Invalid {
            scene: file,
            reason: "the map has no landmarks".into(),
        });
    }
    let seed = name_seed(map);
    if landmarks.len() > MAX_LANDMARKS {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut keep: Vec<usize> = (0..landmarks.len()).collect();
        keep.shuffle(&mut rng);
        let keep: BTreeSet<usize> = keep.into_iter().take(MAX_LANDMARKS).collect();
        landmarks = landmarks
            .into_iter()
            .enumerate()
            .filter(|(i, _)| keep.contains(i))
            .map(|(_, l)| l)
            .collect();
    }
    let positions = layout(&landmarks, seed);
    let ids = disambiguate(
        &landmarks
            .iter()
            .map(|l| snake_case(&l.name))
            .collect::<Vec<_>>(),
    );
    let graph = build_graph(&ids, &positions, seed);
    let objects = landmarks
        .into_iter()
        .zip(ids)
        .enumerate()
        .map(|(i, (l, id))| SceneObject {
            id,
            name: l.name,
            kind: "landmark".into(),
            attributes: l.tags,
            geometry: Geometry::Node {
                node: i,
                position: positions[i],
            },
        })
        .collect();
    let (lo, hi) = extent(&graph.positions);
    let start = graph.positions[graph.start];
    Ok(Scene {
        name: format!("city:{map}"),
        domain: Domain::City,
        bounds: [
            [lo[0] - 50.0, lo[1] - 50.0, 0.0],
            [hi[0] + 50.0, hi[1] + 50.0, 0.0],
        ],
        start: [start[0], start[1], 0.0],
        dt: 1.0,
        horizon_steps: 100,
        objects,
        graph: Some(graph),
    })
}

fn to_landmark(name: String, tags: BTreeMap<String, Value>) -> Landmark {
    let num = |k: &str| tags.get(k).and_then(Value::as_f64);
    let latlong = num("lat").zip(num("long"));
    let mut attributes: BTreeMap<String, String> = tags
        .iter()
        .map(|(k, v)| {
            let s = match v {
                Value::String(s) => s.clone(),
                other => other.to_string(),
            };
            (k.clone(), s)
        })
        .collect();
    if let Some(category) = category(&attributes) {
        attributes.insert("category".into(), category);
    }
    Landmark {
        name,
        tags: attributes,
        latlong,
    }
}

/// The landmark's category from its main OSM tag (`amenity=cafe` → `cafe`).
fn category(tags: &BTreeMap<String, String>) -> Option<String> {
    const KEYS: [&str; 9] = [
        "amenity", "shop", "tourism", "leisure", "office", "craft", "historic", "railway",
        "building",
    ];
    KEYS.iter().find_map(|k| {
        tags.get(*k).map(|v| {
            if v == "yes" {
                (*k).to_string()
            } else {
                v.clone()
            }
        })
    })
}

/// FNV-1a of the map name: the layout and sampling seed.
fn name_seed(name: &str) -> u64 {
    name.bytes().fold(0xcbf2_9ce4_8422_2325u64, |h, b| {
        (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
    })
}

fn layout(landmarks: &[Landmark], seed: u64) -> Vec<[f64; 2]> {
    let known: Vec<(f64, f64)> = landmarks.iter().filter_map(|l| l.latlong).collect();
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x5eed);
    if known.is_empty() {
        return street_layout(landmarks, &mut rng);
    }
    let n = known.len() as f64;
    let lat0 = known.iter().map(|k| k.0).sum::<f64>() / n;
    let lon0 = known.iter().map(|k| k.1).sum::<f64>() / n;
    let project = |(lat, lon): (f64, f64)| {
        [
            EARTH_RADIUS_M * (lon - lon0).to_radians() * lat0.to_radians().cos(),
            EARTH_RADIUS_M * (lat - lat0).to_radians(),
        ]
    };
    let projected: Vec<[f64; 2]> = known.iter().map(|k| project(*k)).collect();
    let (lo, hi) = extent(&projected);
    landmarks
        .iter()
        .map(|l| match l.latlong {
            Some(k) => project(k),
            None => [
                rng.gen_range(lo[0]..=hi[0].max(lo[0] + 1.0)),
                rng.gen_range(lo[1]..=hi[1].max(lo[1] + 1.0)),
            ],
        })
        .collect()
}

/// Streets are random lines through the square; a street's landmarks are spread along it in
/// house-number order; landmarks without a street are scattered.
fn street_layout(landmarks: &[Landmark], rng: &mut impl Rng) -> Vec<[f64; 2]> {
    let half = LAYOUT_SIDE_M / 2.0;
    let mut by_street: BTreeMap<&str, Vec<usize>> = BTreeMap::new();
    for (i, l) in landmarks.iter().enumerate() {
        if let Some(street) = l.tags.get("addr:street") {
            by_street.entry(street.as_str()).or_default().push(i);
        }
    }
    let mut out = vec![[0.0, 0.0]; landmarks.len()];
    let mut placed = vec![false; landmarks.len()];
    for members in by_street.values_mut() {
        members.sort_by_key(|&i| house_number(&landmarks[i]));
        let angle = rng.gen_range(0.0..std::f64::consts::PI);
        let (dx, dy) = (angle.cos(), angle.sin());
        let anchor = [
            rng.gen_range(-0.6 * half..0.6 * half),
            rng.gen_range(-0.6 * half..0.6 * half),
        ];
        let spacing = (0.8 * LAYOUT_SIDE_M / members.len().max(1) as f64).clamp(25.0, 80.0);
        let offset = (members.len() as f64 - 1.0) / 2.0;
        for (k, &i) in members.iter().enumerate() {
            let t = (k as f64 - offset) * spacing;
            // Alternate sides of the street so neighbours do not coincide.
            let side = if k % 2 == 0 { 12.0 } else { -12.0 };
            out[i] = [
                (anchor[0] + t * dx - side * dy).clamp(-half, half),
                (anchor[1] + t * dy + side * dx).clamp(-half, half),
            ];
            placed[i] = true;
        }
    }
    for (i, done) in placed.iter().enumerate() {
        if !done {
            out[i] = [rng.gen_range(-half..half), rng.gen_range(-half..half)];
        }
    }
    out
}

fn house_number(l: &Landmark) -> u64 {
    l.tags
        .get("addr:housenumber")
        .and_then(|h| {
            let digits: String = h.chars().take_while(char::is_ascii_digit).collect();
            digits.parse().ok()
        })
        .unwrap_or(0)
}

fn build_graph(ids: &[String], positions: &[[f64; 2]], seed: u64) -> TransitionSystem {
    let l = ids.len();
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x6a7c);
    let junctions: Vec<[f64; 2]> = positions
        .iter()
        .map(|p| {
            let a = rng.gen_range(0.0..std::f64::consts::TAU);
            [p[0] + SPUR_M * a.cos(), p[1] + SPUR_M * a.sin()]
        })
        .collect();
    let mut edges: BTreeSet<(usize, usize)> = BTreeSet::new();
    let d = |a: usize, b: usize| dist(junctions[a], junctions[b]);
    for a in 0..l {
        let mut others: Vec<usize> = (0..l).filter(|&b| b != a).collect();
        others.sort_by(|&x, &y| d(a, x).total_cmp(&d(a, y)));
        for &b in others.iter().take(K_NEAREST) {
            edges.insert((a.min(b), a.max(b)));
        }
    }
    edges.extend(spanning_tree(&junctions));
    let (lo, hi) = extent(positions);
    let centre = [(lo[0] + hi[0]) / 2.0, (lo[1] + hi[1]) / 2.0];
    let nearest = (0..l)
        .min_by(|&x, &y| dist(junctions[x], centre).total_cmp(&dist(junctions[y], centre)))
        .unwrap_or(0);
    let start_pos = [centre[0] + 20.0, centre[1] + 20.0];
    let start = 2 * l;
    let mut all_edges: Vec<(usize, usize, f64)> = Vec::new();
    for i in 0..l {
        all_edges.push((i, l + i, SPUR_M));
    }
    for (a, b) in edges {
        all_edges.push((l + a, l + b, d(a, b)));
    }
    all_edges.push((start, l + nearest, dist(start_pos, junctions[nearest])));
    for v in 0..=start {
        all_edges.push((v, v, 0.0));
    }
    let mut nodes: Vec<String> = ids.to_vec();
    nodes.extend((0..l).map(|i| format!("junction_{i}")));
    nodes.push("start".into());
    let mut node_positions = positions.to_vec();
    node_positions.extend(junctions);
    node_positions.push(start_pos);
    let mut labels: Vec<Vec<String>> = ids.iter().map(|id| vec![id.clone()]).collect();
    labels.extend(std::iter::repeat_n(Vec::new(), l + 1));
    TransitionSystem {
        nodes,
        positions: node_positions,
        edges: all_edges,
        start,
        labels,
    }
}

/// Prim's minimum spanning tree over the points, as (min, max) index pairs.
fn spanning_tree(points: &[[f64; 2]]) -> Vec<(usize, usize)> {
    let n = points.len();
    if n < 2 {
        return Vec::new();
    }
    let mut in_tree = vec![false; n];
    let mut best = vec![(f64::INFINITY, 0usize); n];
    in_tree[0] = true;
    for v in 1..n {
        best[v] = (dist(points[0], points[v]), 0);
    }
    let mut out = Vec::with_capacity(n - 1);
    for _ in 1..n {
        let Some(v) = (0..n)
            .filter(|&v| !in_tree[v])
            .min_by(|&a, &b| best[a].0.total_cmp(&best[b].0))
        else {
            break;
        };
        in_tree[v] = true;
        let u = best[v].1;
        out.push((u.min(v), u.max(v)));
        for w in 0..n {
            let dw = dist(points[v], points[w]);
            if !in_tree[w] && dw < best[w].0 {
                best[w] = (dw, v);
            }
        }
    }
    out
}

fn extent(points: &[[f64; 2]]) -> ([f64; 2], [f64; 2]) {
    points.iter().fold(
        ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]),
        |(lo, hi), p| {
            (
                [lo[0].min(p[0]), lo[1].min(p[1])],
                [hi[0].max(p[0]), hi[1].max(p[1])],
            )
        },
    )
}

fn dist(a: [f64; 2], b: [f64; 2]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_map_loads_with_a_connected_graph_of_at_most_forty_landmarks() {
        for name in map_names() {
            let scene = load(name).expect("map loads");
            let graph = scene.graph.as_ref().expect("city has a graph");
            assert!(graph.is_connected(), "{name} is not connected");
            assert!(scene.objects.len() <= MAX_LANDMARKS);
            assert_eq!(graph.nodes.len(), 2 * scene.objects.len() + 1);
            scene.validate(name).expect("valid");
        }
    }

    #[test]
    fn auckland_uses_projected_coordinates_at_city_scale() {
        let scene = load("auckland").expect("loads");
        let [lo, hi] = scene.bounds;
        let width = (hi[0] - lo[0]).max(hi[1] - lo[1]);
        assert!(width > 100.0 && width < 3000.0, "width {width}");
    }

    #[test]
    fn loading_is_deterministic_and_samples_big_maps() {
        let a = load("seattle").expect("loads");
        assert_eq!(a.objects.len(), MAX_LANDMARKS);
        assert_eq!(a, load("seattle").expect("loads"));
    }

    #[test]
    fn unknown_map_lists_the_available_ones() {
        let err = load("atlantis").unwrap_err().to_string();
        assert!(err.contains("boston") && err.contains("atlantis"));
    }
}
