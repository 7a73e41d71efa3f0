//! The keep-out set the safety filter guards: walls, pillars and keep-out zones as convex
//! floor shapes, with signed distance and its gradient.

use clarify_logic::stl::Formula;
use clarify_scene::model::{KEEP_OUT_KINDS, STRUCTURE_KINDS};
use clarify_scene::{Geometry, Scene};

use super::TrackingError;
use crate::milp::MilpError;
use crate::milp::geometry::convex_rings;

/// A convex obstacle on the floor.
#[derive(Debug, Clone, PartialEq)]
pub enum Shape {
    /// Counter-clockwise convex polygon.
    Polygon(Vec<[f64; 2]>),
    /// A disc.
    Disc {
        /// Centre.
        center: [f64; 2],
        /// Radius.
        radius: f64,
    },
}

/// One obstacle piece and the scene object it came from.
#[derive(Debug, Clone, PartialEq)]
pub struct Obstacle {
    /// Scene object id.
    pub id: String,
    /// Its convex shape.
    pub shape: Shape,
}

impl Obstacle {
    /// Signed distance from `p` (negative inside) and the outward unit gradient.
    pub fn distance(&self, p: [f64; 2]) -> (f64, [f64; 2]) {
        match &self.shape {
            Shape::Disc { center, radius } => {
                let d = [p[0] - center[0], p[1] - center[1]];
                let n = (d[0] * d[0] + d[1] * d[1]).sqrt();
                if n < 1e-12 {
                    (-radius, [1.0, 0.0])
                } else {
                    (n - radius, [d[0] / n, d[1] / n])
                }
            }
            Shape::Polygon(ring) => polygon_distance(ring, p),
        }
    }
}

fn polygon_distance(ring: &[[f64; 2]], p: [f64; 2]) -> (f64, [f64; 2]) {
    let n = ring.len();
    let mut best = (f64::INFINITY, [1.0, 0.0]);
    let mut inside = true;
    let mut deepest = (f64::NEG_INFINITY, [1.0, 0.0]);
    for i in 0..n {
        let a = ring[i];
        let b = ring[(i + 1) % n];
        let e = [b[0] - a[0], b[1] - a[1]];
        let len2 = e[0] * e[0] + e[1] * e[1];
        let len = len2.sqrt();
        let normal = [e[1] / len, -e[0] / len];
        let side = normal[0] * (p[0] - a[0]) + normal[1] * (p[1] - a[1]);
        if side > 0.0 {
            inside = false;
        }
        if side > deepest.0 {
            deepest = (side, normal);
        }
        let t = (((p[0] - a[0]) * e[0] + (p[1] - a[1]) * e[1]) / len2).clamp(0.0, 1.0);
        let q = [a[0] + t * e[0], a[1] + t * e[1]];
        let d = [p[0] - q[0], p[1] - q[1]];
        let dist = (d[0] * d[0] + d[1] * d[1]).sqrt();
        if dist < best.0 {
            let grad = if dist > 1e-12 {
                [d[0] / dist, d[1] / dist]
            } else {
                normal
            };
            best = (dist, grad);
        }
    }
    if inside { deepest } else { best }
}

/// Every obstacle piece the robot must keep its disc out of for `formula` in `scene`: walls,
/// pillars and keep-out zones, except objects a goal proposition of the formula names.
pub fn keep_out_set(scene: &Scene, formula: &Formula) -> Result<Vec<Obstacle>, TrackingError> {
    let goals: Vec<String> = formula
        .props()
        .into_iter()
        .filter(|p| p.name != "avoid")
        .flat_map(|p| p.args)
        .collect();
    let mut out = Vec::new();
    for o in &scene.objects {
        let kind = o.kind.as_str();
        let guarded =
            STRUCTURE_KINDS.contains(&kind) || KEEP_OUT_KINDS.contains(&kind) || kind == "obstacle";
        let named_avoid = formula
            .props()
            .iter()
            .any(|p| p.name == "avoid" && p.args.iter().any(|a| a == &o.id));
        if !(guarded || named_avoid) || goals.contains(&o.id) {
            continue;
        }
        let pieces = shapes(&o.geometry)
            .map_err(|e| TrackingError::Scene(format!("object `{}`: {e}", o.id)))?;
        for shape in pieces {
            out.push(Obstacle {
                id: o.id.clone(),
                shape,
            });
        }
    }
    Ok(out)
}

fn shapes(g: &Geometry) -> Result<Vec<Shape>, MilpError> {
    Ok(match g {
        Geometry::Box {
            center,
            half_extents: h,
        } => {
            let (cx, cy) = (center[0], center[1]);
            vec![Shape::Polygon(vec![
                [cx - h[0], cy - h[1]],
                [cx + h[0], cy - h[1]],
                [cx + h[0], cy + h[1]],
                [cx - h[0], cy + h[1]],
            ])]
        }
        Geometry::Sphere { center, radius } => vec![Shape::Disc {
            center: [center[0], center[1]],
            radius: *radius,
        }],
        Geometry::Polygon { vertices } => convex_rings(vertices)?
            .into_iter()
            .map(Shape::Polygon)
            .collect(),
        Geometry::Node { .. } => Vec::new(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn unit_square() -> Obstacle {
        Obstacle {
            id: "sq".into(),
            shape: Shape::Polygon(vec![[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]),
        }
    }

    #[test]
    fn distance_to_a_square_is_exact_outside_and_negative_inside() {
        let sq = unit_square();
        let (d, g) = sq.distance([2.0, 0.5]);
        assert!((d - 1.0).abs() < 1e-12 && (g[0] - 1.0).abs() < 1e-12);
        let (d, _) = sq.distance([2.0, 2.0]);
        assert!((d - 2f64.sqrt()).abs() < 1e-12);
        let (d, g) = sq.distance([0.5, 0.9]);
        assert!((d + 0.1).abs() < 1e-12 && (g[1] - 1.0).abs() < 1e-12);
    }
}
