//! Why a scene could not be loaded, built or queried.

use thiserror::Error;

/// A scene error; every variant names the file, scene or proposition at fault.
#[derive(Debug, Error)]
pub enum SceneError {
    /// A scene file could not be read.
    #[error("cannot read scene file `{file}`: {source}")]
    Io {
        /// The path given.
        file: String,
        /// The underlying error.
        source: std::io::Error,
    },
    /// A scene file is not valid scene JSON (missing or unknown field, wrong type, bad syntax).
    #[error("scene file `{file}`: {message}")]
    Parse {
        /// The path or built-in name.
        file: String,
        /// serde's message, which names the field and the line.
        message: String,
    },
    /// A scene parsed but breaks a rule (duplicate id, bad geometry, dangling graph index).
    #[error("scene `{scene}` is invalid: {reason}")]
    Invalid {
        /// Scene name or file.
        scene: String,
        /// What is wrong and where.
        reason: String,
    },
    /// A built-in scene name that does not exist.
    #[error(
        "unknown scene `{0}`; use panda, panda:SEED, city:MAP, school, factory or a JSON file path"
    )]
    UnknownScene(String),
    /// A `city:MAP` name whose map is not among the shipped OSM maps.
    #[error("unknown city map `{name}`; available maps: {available}")]
    UnknownMap {
        /// The name asked for.
        name: String,
        /// Comma-separated list of map names.
        available: String,
    },
    /// A proposition the scene does not ground (unknown predicate or object id).
    #[error("scene `{scene}` has no proposition `{prop}`: {reason}")]
    UnknownProposition {
        /// Scene name.
        scene: String,
        /// The proposition as written.
        prop: String,
        /// Why it is not grounded (unknown id, wrong predicate for this domain).
        reason: String,
    },
    /// A generator could not satisfy its placement rules (separation, workspace).
    #[error("scene generator `{generator}` failed: {reason}")]
    Generation {
        /// Generator name, e.g. `panda:7`.
        generator: String,
        /// Which rule could not be met.
        reason: String,
    },
}
