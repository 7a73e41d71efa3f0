//! The scene model shared by every domain.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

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
