//! The two hand-authored Go2 sites, shipped as scene JSON in `data/sites/` and embedded here.
//!
//! * `school` — Hopper Hall, an academic building's ground floor (48 × 24 m): lobby, offices
//!   (two owners named Tom), robotics and chemistry labs, classrooms, library, cafeteria,
//!   copy room, restrooms, a maintenance closet with the charging station; people zones,
//!   hazards (chemical storage, wet floor, stairwell) and a restricted robot test arena.
//! * `factory` — the Riverside assembly plant (60 × 36 m): production hall with machines and
//!   their operator stations, conveyors, loading dock with dock doors and staging area,
//!   warehouse with pallet racks and a forklift lane, offices (two owners named Anna), break
//!   room, charging station, first-aid point.
//!
//! Both are sized for a Go2 (planning disc 0.40 m): doors are at least 1.4 m wide and
//! corridors 4 m. Walls and pillars are listed as objects of kind `wall`/`pillar`: static
//! obstacles for the planners, without propositions.

use crate::error::SceneError;
use crate::model::Scene;

/// The school scene JSON as shipped.
pub const SCHOOL_JSON: &str = include_str!("../../../data/sites/school.json");
/// The factory scene JSON as shipped.
pub const FACTORY_JSON: &str = include_str!("../../../data/sites/factory.json");

/// The academic building.
pub fn school() -> Result<Scene, SceneError> {
    Scene::from_json(SCHOOL_JSON, "data/sites/school.json")
}

/// The factory.
pub fn factory() -> Result<Scene, SceneError> {
    Scene::from_json(FACTORY_JSON, "data/sites/factory.json")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::Domain;

    #[test]
    fn both_sites_load_and_have_places_and_keep_out_zones() {
        for (scene, domain) in [
            (school().expect("school"), Domain::School),
            (factory().expect("factory"), Domain::Factory),
        ] {
            assert_eq!(scene.domain, domain);
            assert!(scene.goal_ids().len() >= 10);
            assert!(scene.obstacle_ids().len() >= 4);
            assert!(scene.objects.iter().any(|o| o.kind == "charger"));
        }
    }

    #[test]
    fn each_site_has_two_owners_sharing_a_first_name() {
        for scene in [school().expect("school"), factory().expect("factory")] {
            let mut firsts: Vec<&str> = scene
                .objects
                .iter()
                .filter_map(|o| o.attr("owner_first"))
                .collect();
            firsts.sort_unstable();
            assert!(firsts.windows(2).any(|w| w[0] == w[1]), "{}", scene.name);
        }
    }

    #[test]
    fn the_start_is_free_space_inside_the_site() {
        for scene in [school().expect("school"), factory().expect("factory")] {
            for o in scene
                .objects
                .iter()
                .filter(|o| o.induced(scene.domain).avoid || o.kind == "wall")
            {
                let d = crate::geometry::signed_distance(scene.start, &o.geometry, true);
                assert!(d > 0.4, "{}: start within 0.4 m of {}", scene.name, o.id);
            }
        }
    }
}
