//! Scenes for Clarify: the grounded world an instruction talks about (DESIGN §4).
//!
//! ```text
//!   model     Scene, SceneObject, Geometry, TransitionSystem, Domain; propositions and their
//!             robustness; JSON reading with validation
//!   geometry  signed distances (ball, box, polygon)
//!   ids       lower-snake-case unique ids
//!   panda     the seeded tabletop generator (TeLoGraF rules, 14 objects)
//!   city      OpenStreetMap landmark maps → transition systems
//!   sites     the hand-authored Go2 sites (school, factory) from data/sites/
//!   draw      SVG drawings: tabletop top view, city graph, floor plans
//!   task      benchmark tasks: φ* per family, ambiguous instruction, hidden facts
//!   load      built-in names and files: `load("panda:7")`, `load("scene.json")`
//! ```
//!
//! # Conventions (the planners, language modules and benchmark rely on them)
//! * **Propositions.** Panda: `reach(<object id>)`, `avoid(<object id>)` for every object.
//!   Sites: `at(<region id>)` for places (rooms, offices, labs, docks, chargers, stations,
//!   corridors, doors …) and `avoid(<zone id>)` for keep-out kinds ([`model::KEEP_OUT_KINDS`]:
//!   hazards, people zones, machines, conveyors …); walls induce nothing. City: LTL over the
//!   plain landmark ids (shown as `at(ID)` by the CLI).
//! * **Robustness** ([`Scene::proposition_robustness`]): `reach`/`at` = −signed distance
//!   (for a ball `r − ‖p − c‖`; boxes and polygons exact signed distance), `avoid` = +signed
//!   distance; Panda in 3-D, sites in the floor plane, City Boolean (±∞).
//! * **Ids** are lower snake case and unique; colliding names are all numbered
//!   (`orange_cube_1`, `orange_cube_2`).
//! * **Time.** STL bounds are seconds and multiples of `scene.dt`: Panda dt 0.05 s, 64 steps;
//!   sites dt 1.0 s, 64 steps (the sites grammar of the VAE uses the same grid; a Go2 at ≤ 1 m/s
//!   crosses either site in under a minute);
//!   City one move per step.
//! * **Vocabulary.** [`Scene::propositions`] lists the grounded propositions in a fixed order.

pub mod city;
pub mod draw;
pub mod error;
pub mod geometry;
pub mod ids;
pub mod load;
pub mod model;
pub mod panda;
pub mod sites;
pub mod task;

pub use error::SceneError;
pub use load::load;
pub use model::{Domain, Geometry, Induced, Scene, SceneObject, TransitionSystem};
