//! Built-in scene names and scene files.

use crate::error::SceneError;
use crate::model::Scene;
use crate::{city, panda, sites};

/// The Panda seed `panda` (without `:SEED`) stands for.
pub const DEFAULT_PANDA_SEED: u64 = 0;

/// Loads a scene by built-in name (`panda`, `panda:SEED`, `city:MAP`, `school`, `factory`) or
/// from a JSON file path (anything containing `/` or ending in `.json`).
pub fn load(name_or_path: &str) -> Result<Scene, SceneError> {
    let name = name_or_path.trim();
    if name.ends_with(".json") || name.contains('/') || name.contains('\\') {
        return load_file(name);
    }
    match name.split_once(':') {
        None => match name {
            "panda" => panda::generate(DEFAULT_PANDA_SEED),
            "school" => sites::school(),
            "factory" => sites::factory(),
            "city" => Err(SceneError::UnknownMap {
                name: String::new(),
                available: city::map_names().join(", "),
            }),
            _ => Err(SceneError::UnknownScene(name.to_string())),
        },
        Some(("panda", seed)) => {
            let seed: u64 = seed.parse().map_err(|_| {
                SceneError::UnknownScene(format!(
                    "{name} (the seed after `panda:` must be a non-negative integer)"
                ))
            })?;
            panda::generate(seed)
        }
        Some(("city", map)) => city::load(map),
        _ => Err(SceneError::UnknownScene(name.to_string())),
    }
}

/// Reads and validates a scene JSON file.
pub fn load_file(path: &str) -> Result<Scene, SceneError> {
    let text = std::fs::read_to_string(path).map_err(|source| SceneError::Io {
        file: path.to_string(),
        source,
    })?;
    Scene::from_json(&text, path)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn built_in_names_resolve() {
        assert_eq!(load("panda").expect("ok").name, "panda:0");
        assert_eq!(load("panda:5").expect("ok").name, "panda:5");
        assert_eq!(load("city:boston").expect("ok").name, "city:boston");
        assert_eq!(load("school").expect("ok").name, "school");
        assert_eq!(load("factory").expect("ok").name, "factory");
    }

    #[test]
    fn bad_names_are_errors_that_say_what_exists() {
        assert!(
            load("kitchen")
                .unwrap_err()
                .to_string()
                .contains("city:MAP")
        );
        assert!(load("panda:x").is_err());
        assert!(
            load("city:nowhere")
                .unwrap_err()
                .to_string()
                .contains("boston")
        );
    }

    #[test]
    fn missing_file_is_an_io_error_naming_the_path() {
        let err = load("/nonexistent/scene.json").unwrap_err().to_string();
        assert!(err.contains("/nonexistent/scene.json"));
    }
}
