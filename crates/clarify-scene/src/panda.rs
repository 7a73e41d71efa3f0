//! The Franka Panda tabletop generator (TeLoGraF `generate_panda_scene.py`, 14 objects).
//!
//! Robot base at (0, 0, 0.6); table top z = 0.62 over x ∈ [0, 0.9], y ∈ [−0.75, 0.75].
//! Eight goal objects (`kind = "object"`): cubes, balls or cylinders of half-size
//! U[0.03, 0.05] resting on the table, kept 0.2 m inside the table edge and — our addition, so
//! goals stay inside the arm's reach — 0.30–0.75 m from the base horizontally. Six obstacles
//! (`kind = "obstacle"`): boxes or balls of half-size U[0.05, 0.10], half on the table, half
//! floating up to 0.5 m above it. Separation as TeLoGraF: `|c_i − c_j| − √3 (a_i + a_j) ≥ 0.01`
//! and 0.3 m from the robot's start links (the base column and the start TCP).
//!
//! Colours come from a small palette and shapes from three, so descriptions collide (referential
//! ambiguity); the generator forces at least one exact colour+shape duplicate among the goals.

use std::collections::BTreeMap;

use rand::Rng;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use crate::error::SceneError;
use crate::ids::disambiguate;
use crate::model::{Domain, Geometry, Scene, SceneObject};

/// Table top height (m).
pub const TABLE_Z: f64 = 0.62;
/// Robot base position.
pub const BASE: [f64; 3] = [0.0, 0.0, 0.6];
/// Start TCP position: the ready pose `[0, −π/4, 0, −3π/4, 0, π/2, π/4]` with the hand TCP,
/// (0.307, 0, 0.487) relative to the base.
pub const START_TCP: [f64; 3] = [0.307, 0.0, 1.087];
/// Number of goal objects per scene.
pub const GOALS: usize = 8;
/// Number of obstacles per scene.
pub const OBSTACLES: usize = 6;

const GOAL_COLOURS: [&str; 5] = ["red", "blue", "green", "yellow", "orange"];
const GOAL_SHAPES: [&str; 3] = ["cube", "ball", "cylinder"];
const OBSTACLE_COLOURS: [&str; 4] = ["grey", "black", "white", "brown"];
const OBSTACLE_SHAPES: [&str; 2] = ["box", "ball"];

struct Placed {
    center: [f64; 3],
    half: f64,
}

/// Generates the tabletop scene `panda:SEED`.
pub fn generate(seed: u64) -> Result<Scene, SceneError> {
    let name = format!("panda:{seed}");
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let fail = |reason: String| SceneError::Generation {
        generator: name.clone(),
        reason,
    };
    let mut placed: Vec<Placed> = Vec::new();
    let mut described: Vec<(String, String, String)> = Vec::new();
    for i in 0..GOALS + OBSTACLES {
        let goal = i < GOALS;
        let p = place(goal, &placed, &mut rng)
            .ok_or_else(|| fail(format!("object {i} found no free spot in 1000 tries")))?;
        placed.push(p);
        let (colours, shapes): (&[&str], &[&str]) = if goal {
            (&GOAL_COLOURS, &GOAL_SHAPES)
        } else {
            (&OBSTACLE_COLOURS, &OBSTACLE_SHAPES)
        };
        let colour = colours[rng.gen_range(0..colours.len())].to_string();
        let shape = shapes[rng.gen_range(0..shapes.len())].to_string();
        let kind = if goal { "object" } else { "obstacle" };
        described.push((colour, shape, kind.to_string()));
    }
    force_duplicate(&mut described, &mut rng);
    let bases: Vec<String> = described
        .iter()
        .map(|(c, s, _)| format!("{c}_{s}"))
        .collect();
    let ids = disambiguate(&bases);
    let objects = described
        .into_iter()
        .zip(placed)
        .zip(ids)
        .map(|(((colour, shape, kind), p), id)| object(id, colour, shape, kind, &p))
        .collect();
    Ok(Scene {
        name,
        domain: Domain::Panda,
        bounds: [[0.0, -0.75, TABLE_Z], [0.9, 0.75, TABLE_Z + 0.6]],
        start: START_TCP,
        dt: 0.05,
        horizon_steps: 64,
        objects,
        graph: None,
    })
}

/// Draws a centre and half-size satisfying the placement and separation rules.
fn place(goal: bool, placed: &[Placed], rng: &mut impl Rng) -> Option<Placed> {
    for _ in 0..1000 {
        let (half, center) = if goal {
            let a = rng.gen_range(0.03..0.05);
            let c = [
                rng.gen_range(0.2..0.7),
                rng.gen_range(-0.55..0.55),
                TABLE_Z + a,
            ];
            let horizontal = (c[0] * c[0] + c[1] * c[1]).sqrt();
            if !(0.30..=0.75).contains(&horizontal) {
                continue;
            }
            (a, c)
        } else {
            let a = rng.gen_range(0.05..0.10);
            let floating = rng.gen_bool(0.5);
            let z = if floating {
                TABLE_Z + rng.gen_range(a + 0.1..0.5)
            } else {
                TABLE_Z + a
            };
            (
                a,
                [
                    rng.gen_range(a..0.9 - a),
                    rng.gen_range(-0.75 + a..0.75 - a),
                    z,
                ],
            )
        };
        let sqrt3 = 3f64.sqrt();
        let separated = placed
            .iter()
            .all(|q| dist(center, q.center) - sqrt3 * (half + q.half) >= 0.01);
        let clear_of_robot = robot_points()
            .iter()
            .all(|r| dist(center, *r) - sqrt3 * half >= 0.3);
        if separated && clear_of_robot {
            return Some(Placed { center, half });
        }
    }
    None
}

fn robot_points() -> [[f64; 3]; 4] {
    [BASE, [0.0, 0.0, 0.933], [0.15, 0.0, 1.1], START_TCP]
}

/// Makes sure two goals share colour and shape, so "the red cube" is genuinely ambiguous.
fn force_duplicate(described: &mut [(String, String, String)], rng: &mut impl Rng) {
    let goals = &described[..GOALS];
    let mut counts: BTreeMap<(&str, &str), usize> = BTreeMap::new();
    for (c, s, _) in goals {
        *counts.entry((c.as_str(), s.as_str())).or_insert(0) += 1;
    }
    if counts.values().any(|n| *n > 1) {
        return;
    }
    let from = rng.gen_range(0..GOALS);
    let to = (from + rng.gen_range(1..GOALS)) % GOALS;
    let (c, s) = (described[from].0.clone(), described[from].1.clone());
    described[to].0 = c;
    described[to].1 = s;
}

fn object(id: String, colour: String, shape: String, kind: String, p: &Placed) -> SceneObject {
    let geometry = if shape == "ball" {
        Geometry::Sphere {
            center: p.center,
            radius: p.half,
        }
    } else {
        Geometry::Box {
            center: p.center,
            half_extents: [p.half; 3],
        }
    };
    let mut attributes = BTreeMap::new();
    let size = if kind == "object" {
        if p.half < 0.04 { "small" } else { "large" }
    } else if p.half < 0.075 {
        "small"
    } else {
        "large"
    };
    // The robot faces +x; +y is its left.
    let side = if p.center[1] > 0.15 {
        "left"
    } else if p.center[1] < -0.15 {
        "right"
    } else {
        "middle"
    };
    let depth = if p.center[0] < 0.45 { "near" } else { "far" };
    let placement = if p.center[2] - p.half > TABLE_Z + 1e-6 {
        "floating"
    } else {
        "on_table"
    };
    for (k, v) in [
        ("colour", colour.as_str()),
        ("shape", shape.as_str()),
        ("size", size),
        ("side", side),
        ("depth", depth),
        ("placement", placement),
    ] {
        attributes.insert(k.to_string(), v.to_string());
    }
    SceneObject {
        name: format!("{colour} {shape}"),
        id,
        kind,
        attributes,
        geometry,
    }
}

fn dist(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_seed_gives_fourteen_separated_objects() {
        for seed in 0..30 {
            let scene = generate(seed).expect("generator succeeds");
            assert_eq!(scene.objects.len(), 14);
            let goals = scene.objects.iter().filter(|o| o.kind == "object").count();
            assert_eq!(goals, GOALS);
            scene.validate("test").expect("valid scene");
        }
    }

    #[test]
    fn same_seed_gives_identical_json() {
        let a = generate(42).expect("ok").to_json_pretty();
        let b = generate(42).expect("ok").to_json_pretty();
        assert_eq!(a, b);
        assert_ne!(a, generate(43).expect("ok").to_json_pretty());
    }

    #[test]
    fn goal_descriptions_always_collide() {
        for seed in 0..50 {
            let scene = generate(seed).expect("ok");
            let names: Vec<&str> = scene
                .objects
                .iter()
                .filter(|o| o.kind == "object")
                .map(|o| o.name.as_str())
                .collect();
            let unique: std::collections::BTreeSet<_> = names.iter().collect();
            assert!(unique.len() < names.len(), "seed {seed}: {names:?}");
        }
    }
}
