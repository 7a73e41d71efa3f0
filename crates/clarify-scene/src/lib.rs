//! Scenes for Clarify: the grounded world an instruction talks about (DESIGN §4).
//!
//! A [`Scene`] holds objects, regions and landmarks with their semantic attributes and
//! geometry, and induces the grounded propositions (`reach(o)`, `avoid(o)`, `at(l)`,
//! `in(r)`) whose robustness functions the planners and monitors use.

pub mod model;

pub use model::{Domain, Geometry, Scene, SceneObject, TransitionSystem};
