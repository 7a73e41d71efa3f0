//! The scene model shared by every domain.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::error::SceneError;
use crate::geometry;

/// The four evaluation domains of the paper.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Domain {
    /// Franka Panda tabletop manipulation (STL, gradient planner).
    Panda,
    /// City navigation over OpenStreetMap landmarks (LTL, automaton planner).
    City,
    /// Academic building, Unitree Go2 (STL, MILP planner + tracking).
    School,
    /// Industrial site, Unitree Go2 (STL, MILP planner + tracking).
    Factory,
}

/// Where an object is and how big it is. Coordinates in metres, world frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "lowercase", deny_unknown_fields)]
pub enum Geometry {
    /// A ball (Panda objects and obstacles).
    Sphere {
        /// Centre (x, y, z).
        center: [f64; 3],
        /// Radius.
        radius: f64,
    },
    /// An axis-aligned box (Panda cubes, machines, 3-D bounding boxes).
    Box {
        /// Centre (x, y, z).
        center: [f64; 3],
        /// Half side lengths (x, y, z).
        half_extents: [f64; 3],
    },
    /// A 2-D polygon on the floor (rooms, zones), vertices counter-clockwise.
    Polygon {
        /// Vertices (x, y).
        vertices: Vec<[f64; 2]>,
    },
    /// A node of the scene's transition system (City landmarks), with a drawing position.
    Node {
        /// Index into [`TransitionSystem::nodes`].
        node: usize,
        /// Planar position (x, y) in metres, for drawing and edge weights.
        position: [f64; 2],
    },
}

/// One object, region or landmark.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneObject {
    /// Identifier used in propositions, e.g. `orange_cube_1`, `cafe_2`, `office_tom_a`.
    pub id: String,
    /// Human-readable name, e.g. "orange cube", "Blue Bottle Coffee".
    pub name: String,
    /// What it is: `object`, `obstacle`, `landmark`, `room`, `corridor`, `door`, `machine`,
    /// `people_zone`, `hazard`, `charger`, … (free-form, lower snake case).
    pub kind: String,
    /// Semantic attributes: colour, shape, size, category, address, owner, …
    pub attributes: BTreeMap<String, String>,
    /// Geometry.
    pub geometry: Geometry,
}

/// A labelled graph for discrete domains: states, weighted edges, a start.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TransitionSystem {
    /// Node names: a landmark id, or a junction/start name that carries no label.
    pub nodes: Vec<String>,
    /// Planar node positions (x, y) in metres.
    pub positions: Vec<[f64; 2]>,
    /// Undirected edges (a, b, length in metres).
    pub edges: Vec<(usize, usize, f64)>,
    /// The start node.
    pub start: usize,
    /// The propositions true at each node, e.g. `["cafe_2"]`, or none.
    pub labels: Vec<Vec<String>>,
}

/// A grounded robot environment 𝒢 (paper §III-A).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    /// Scene name, e.g. `panda:7`, `city:boston`, `school`.
    pub name: String,
    /// Which domain it belongs to.
    pub domain: Domain,
    /// Workspace bounds: min corner and max corner (x, y, z); z is ignored in 2-D domains.
    pub bounds: [[f64; 3]; 2],
    /// Robot start state: position (x, y, z) for metric domains.
    pub start: [f64; 3],
    /// Planner time step in seconds (Panda 0.05; Go2 sites 1.0; City 1.0 per graph move).
    pub dt: f64,
    /// Planning horizon in steps (Panda 64); STL interval bounds are multiples of `dt`.
    pub horizon_steps: usize,
    /// Objects, regions and landmarks.
    pub objects: Vec<SceneObject>,
    /// The transition system of a graph domain (City), absent elsewhere.
    pub graph: Option<TransitionSystem>,
}

/// Object kinds in the Go2 sites that the robot must keep out of: they induce `avoid(id)`.
pub const KEEP_OUT_KINDS: [&str; 6] = [
    "hazard",
    "people_zone",
    "machine",
    "conveyor",
    "restricted",
    "obstacle_zone",
];

/// Object kinds that are static structure (planners treat them as obstacles; no proposition).
pub const STRUCTURE_KINDS: [&str; 2] = ["wall", "pillar"];

impl Domain {
    /// The lower-case name used in scene names and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Domain::Panda => "panda",
            Domain::City => "city",
            Domain::School => "school",
            Domain::Factory => "factory",
        }
    }

    /// Whether tasks in this domain are LTL over a transition system (else STL).
    pub fn is_graph(self) -> bool {
        self == Domain::City
    }

    /// Whether the domain is a Go2 site (2-D floor plan, `at`/`avoid` propositions).
    pub fn is_site(self) -> bool {
        matches!(self, Domain::School | Domain::Factory)
    }
}

impl std::str::FromStr for Domain {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.trim().to_ascii_lowercase().as_str() {
            "panda" => Ok(Domain::Panda),
            "city" => Ok(Domain::City),
            "school" => Ok(Domain::School),
            "factory" => Ok(Domain::Factory),
            other => Err(format!(
                "unknown domain `{other}`; use panda, city, school or factory"
            )),
        }
    }
}

/// Which propositions an object induces in a domain.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Induced {
    /// A goal proposition: `reach(id)` (Panda), `at(id)` (sites and City).
    pub goal: bool,
    /// A keep-out proposition `avoid(id)`.
    pub avoid: bool,
}

impl SceneObject {
    /// The attribute value for `key`, if present.
    pub fn attr(&self, key: &str) -> Option<&str> {
        self.attributes.get(key).map(String::as_str)
    }

    /// Which propositions this object induces in `domain` (see the crate docs).
    pub fn induced(&self, domain: Domain) -> Induced {
        match domain {
            Domain::Panda => Induced {
                goal: true,
                avoid: true,
            },
            Domain::City => Induced {
                goal: true,
                avoid: false,
            },
            Domain::School | Domain::Factory => {
                let kind = self.kind.as_str();
                if STRUCTURE_KINDS.contains(&kind) {
                    Induced {
                        goal: false,
                        avoid: false,
                    }
                } else if KEEP_OUT_KINDS.contains(&kind) {
                    Induced {
                        goal: false,
                        avoid: true,
                    }
                } else {
                    Induced {
                        goal: true,
                        avoid: false,
                    }
                }
            }
        }
    }
}

impl Scene {
    /// The name of the goal predicate in this domain: `reach` (Panda) or `at` (sites, City).
    pub fn goal_predicate(&self) -> &'static str {
        match self.domain {
            Domain::Panda => "reach",
            _ => "at",
        }
    }

    /// The object with this id.
    pub fn object(&self, id: &str) -> Option<&SceneObject> {
        self.objects.iter().find(|o| o.id == id)
    }

    /// Ids of objects that can be goals (induce `reach`/`at`), in scene order.
    pub fn goal_ids(&self) -> Vec<&str> {
        self.objects
            .iter()
            .filter(|o| o.induced(self.domain).goal && self.is_task_goal(o))
            .map(|o| o.id.as_str())
            .collect()
    }

    /// Ids of objects a task may ask to avoid, in scene order.
    pub fn obstacle_ids(&self) -> Vec<&str> {
        self.objects
            .iter()
            .filter(|o| match self.domain {
                Domain::Panda => o.kind == "obstacle",
                Domain::City => true,
                _ => o.induced(self.domain).avoid,
            })
            .map(|o| o.id.as_str())
            .collect()
    }

    fn is_task_goal(&self, o: &SceneObject) -> bool {
        match self.domain {
            Domain::Panda => o.kind == "object",
            // Corridors and doors are passed through, not destinations.
            Domain::School | Domain::Factory => !matches!(o.kind.as_str(), "corridor" | "door"),
            Domain::City => true,
        }
    }

    /// The grounded proposition vocabulary in a fixed order (the grammar VAE's slot table):
    /// Panda `reach(id)` for every object then `avoid(id)` for every object; sites `at(id)`
    /// for places then `avoid(id)` for keep-out zones; City the plain landmark ids.
    pub fn propositions(&self) -> Vec<String> {
        if self.domain.is_graph() {
            return self.objects.iter().map(|o| o.id.clone()).collect();
        }
        let goal = self.goal_predicate();
        let goals = self
            .objects
            .iter()
            .filter(|o| o.induced(self.domain).goal)
            .map(|o| format!("{goal}({})", o.id));
        let avoids = self
            .objects
            .iter()
            .filter(|o| o.induced(self.domain).avoid)
            .map(|o| format!("avoid({})", o.id));
        goals.chain(avoids).collect()
    }

    /// Robustness of a grounded proposition at a robot position (metres, world frame).
    ///
    /// `reach(o)`/`at(o)` = −(signed distance to o): for a ball `r − ‖p − c‖`, positive inside;
    /// `avoid(o)` = +(signed distance), positive outside. Panda measures in 3-D, the sites in
    /// the floor plane. City `at(l)` is Boolean: +∞ at the landmark's node position, else −∞.
    pub fn proposition_robustness(
        &self,
        prop: &clarify_logic::stl::Prop,
        position: [f64; 3],
    ) -> Result<f64, SceneError> {
        let unknown = |reason: String| SceneError::UnknownProposition {
            scene: self.name.clone(),
            prop: prop.key(),
            reason,
        };
        let [id] = prop.args.as_slice() else {
            return Err(unknown("propositions take exactly one object id".into()));
        };
        let object = self
            .object(id)
            .ok_or_else(|| unknown(format!("no object with id `{id}`")))?;
        let induced = object.induced(self.domain);
        let goal = self.goal_predicate();
        let sign = if prop.name == goal && induced.goal {
            -1.0
        } else if prop.name == "avoid" && induced.avoid {
            1.0
        } else {
            return Err(unknown(format!(
                "`{}` is a {} and induces {}",
                id,
                object.kind,
                self.induced_names(object).join(", ")
            )));
        };
        if self.domain.is_graph() {
            let d = geometry::signed_distance(position, &object.geometry, true);
            return Ok(if d < 1e-6 {
                f64::INFINITY
            } else {
                f64::NEG_INFINITY
            });
        }
        let planar = self.domain.is_site();
        Ok(sign * geometry::signed_distance(position, &object.geometry, planar))
    }

    /// The propositions one object induces, as written (`reach(id)`, `avoid(id)`, `at(id)`).
    pub fn induced_names(&self, object: &SceneObject) -> Vec<String> {
        let induced = object.induced(self.domain);
        let mut out = Vec::new();
        if induced.goal {
            out.push(format!("{}({})", self.goal_predicate(), object.id));
        }
        if induced.avoid {
            out.push(format!("avoid({})", object.id));
        }
        out
    }

    /// Parses scene JSON; `file` names the source in errors (missing/unknown fields included).
    pub fn from_json(text: &str, file: &str) -> Result<Scene, SceneError> {
        let scene: Scene = serde_json::from_str(text).map_err(|e| SceneError::Parse {
            file: file.to_string(),
            message: e.to_string(),
        })?;
        scene.validate(file)?;
        Ok(scene)
    }

    /// Pretty JSON of the scene, the format [`Scene::from_json`] reads.
    pub fn to_json_pretty(&self) -> String {
        serde_json::to_string_pretty(self).unwrap_or_else(|e| format!("{{\"error\": \"{e}\"}}"))
    }

    /// Checks the rules serde cannot: unique snake-case ids, positive sizes, bounds, time
    /// step, polygon sizes, and that a graph's indices and node references are in range.
    pub fn validate(&self, file: &str) -> Result<(), SceneError> {
        let invalid = |reason: String| SceneError::Invalid {
            scene: file.to_string(),
            reason,
        };
        if !(self.dt.is_finite() && self.dt > 0.0) {
            return Err(invalid(format!(
                "field `dt` = {} must be positive",
                self.dt
            )));
        }
        if self.horizon_steps == 0 {
            return Err(invalid("field `horizon_steps` must be at least 1".into()));
        }
        for axis in 0..3 {
            if self.bounds[0][axis] > self.bounds[1][axis] {
                return Err(invalid(format!(
                    "field `bounds`: min exceeds max on axis {axis}"
                )));
            }
        }
        let mut seen = std::collections::BTreeSet::new();
        for (i, o) in self.objects.iter().enumerate() {
            let valid_id = !o.id.is_empty()
                && o.id.starts_with(|c: char| c.is_ascii_lowercase())
                && o.id
                    .chars()
                    .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_');
            if !valid_id {
                return Err(invalid(format!(
                    "objects[{i}].id `{}` must be lower snake case starting with a letter",
                    o.id
                )));
            }
            if !seen.insert(o.id.as_str()) {
                return Err(invalid(format!("objects[{i}].id `{}` is used twice", o.id)));
            }
            self.validate_geometry(i, o).map_err(invalid)?;
        }
        if let Some(graph) = &self.graph {
            graph
                .validate()
                .map_err(|r| invalid(format!("graph: {r}")))?;
        } else if self.domain.is_graph() {
            return Err(invalid("a city scene needs a `graph`".into()));
        }
        Ok(())
    }

    fn validate_geometry(&self, i: usize, o: &SceneObject) -> Result<(), String> {
        let at = format!("objects[{i}] (`{}`).geometry", o.id);
        match &o.geometry {
            Geometry::Sphere { radius, .. } if !positive(*radius) => {
                Err(format!("{at}.radius must be positive"))
            }
            Geometry::Box { half_extents, .. } if half_extents.iter().any(|h| !positive(*h)) => {
                Err(format!("{at}.half_extents must be positive"))
            }
            Geometry::Polygon { vertices } if vertices.len() < 3 => {
                Err(format!("{at}.vertices needs at least 3 points"))
            }
            Geometry::Node { node, .. } => match &self.graph {
                Some(g) if *node < g.nodes.len() && g.nodes[*node] == o.id => Ok(()),
                Some(_) => Err(format!(
                    "{at}.node {node} is not the graph node named `{}`",
                    o.id
                )),
                None => Err(format!("{at} is a graph node but the scene has no `graph`")),
            },
            _ => Ok(()),
        }
    }
}

/// Whether a size is a positive finite number (NaN is not).
fn positive(x: f64) -> bool {
    x.is_finite() && x > 0.0
}

impl TransitionSystem {
    /// Checks that node lists agree in length and every index is in range.
    pub fn validate(&self) -> Result<(), String> {
        let n = self.nodes.len();
        if self.positions.len() != n || self.labels.len() != n {
            return Err(format!(
                "{n} nodes but {} positions and {} labels",
                self.positions.len(),
                self.labels.len()
            ));
        }
        if self.start >= n {
            return Err(format!("start {} is not a node index (< {n})", self.start));
        }
        for (k, (a, b, w)) in self.edges.iter().enumerate() {
            if *a >= n || *b >= n {
                return Err(format!("edges[{k}] = ({a}, {b}) uses a node index ≥ {n}"));
            }
            if !(w.is_finite() && *w >= 0.0) {
                return Err(format!("edges[{k}] has length {w}; lengths must be ≥ 0"));
            }
        }
        Ok(())
    }

    /// Neighbours of every node (each undirected edge both ways; self-loops once).
    pub fn adjacency(&self) -> Vec<Vec<(usize, f64)>> {
        let mut adj = vec![Vec::new(); self.nodes.len()];
        for &(a, b, w) in &self.edges {
            adj[a].push((b, w));
            if a != b {
                adj[b].push((a, w));
            }
        }
        adj
    }

    /// Whether every node can reach every other (edges are undirected).
    pub fn is_connected(&self) -> bool {
        let adj = self.adjacency();
        let mut seen = vec![false; self.nodes.len()];
        let mut stack = vec![self.start];
        while let Some(v) = stack.pop() {
            if std::mem::replace(&mut seen[v], true) {
                continue;
            }
            stack.extend(adj[v].iter().map(|(u, _)| *u).filter(|u| !seen[*u]));
        }
        seen.iter().all(|s| *s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use clarify_logic::stl::Prop;

    const TINY: &str = r#"{
      "name": "tiny", "domain": "panda", "bounds": [[0,0,0],[1,1,1]], "start": [0,0,0],
      "dt": 0.05, "horizon_steps": 64, "graph": null,
      "objects": [{"id": "red_ball", "name": "red ball", "kind": "object",
                   "attributes": {"colour": "red"},
                   "geometry": {"type": "sphere", "center": [0.5,0.5,0.5], "radius": 0.1}}]
    }"#;

    fn tiny() -> Scene {
        Scene::from_json(TINY, "tiny.json").expect("tiny scene parses")
    }

    #[test]
    fn a_missing_field_is_named_with_the_file() {
        let text = TINY.replace(r#""dt": 0.05,"#, "");
        let err = Scene::from_json(&text, "tiny.json")
            .unwrap_err()
            .to_string();
        assert!(err.contains("tiny.json") && err.contains("`dt`"), "{err}");
    }

    #[test]
    fn an_unknown_field_is_named_with_the_file() {
        let text = TINY.replace(
            r#""kind": "object","#,
            r#""kind": "object", "colour": "red","#,
        );
        let err = Scene::from_json(&text, "tiny.json")
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("tiny.json") && err.contains("`colour`"),
            "{err}"
        );
    }

    #[test]
    fn duplicate_and_malformed_ids_are_rejected() {
        let mut scene = tiny();
        scene.objects.push(scene.objects[0].clone());
        assert!(
            scene
                .validate("x")
                .unwrap_err()
                .to_string()
                .contains("twice")
        );
        let mut scene = tiny();
        scene.objects[0].id = "Red Ball".into();
        assert!(
            scene
                .validate("x")
                .unwrap_err()
                .to_string()
                .contains("snake")
        );
    }

    #[test]
    fn reach_is_radius_minus_distance_and_avoid_its_negation() {
        let scene = tiny();
        let p = [0.5, 0.5, 0.55];
        let reach = scene
            .proposition_robustness(&Prop::unary("reach", "red_ball"), p)
            .expect("grounded");
        assert!((reach - 0.05).abs() < 1e-12);
        let avoid = scene
            .proposition_robustness(&Prop::unary("avoid", "red_ball"), p)
            .expect("grounded");
        assert!((avoid + 0.05).abs() < 1e-12);
    }

    #[test]
    fn ungrounded_propositions_are_errors() {
        let scene = tiny();
        let p = [0.0; 3];
        assert!(
            scene
                .proposition_robustness(&Prop::unary("reach", "blue_ball"), p)
                .is_err()
        );
        assert!(
            scene
                .proposition_robustness(&Prop::unary("at", "red_ball"), p)
                .is_err()
        );
    }

    #[test]
    fn the_vocabulary_lists_reach_then_avoid() {
        assert_eq!(
            tiny().propositions(),
            ["reach(red_ball)", "avoid(red_ball)"]
        );
    }
}
