//! Signed distances to scene geometry: negative inside, positive outside.
//!
//! Proposition robustness is built from these (`reach`/`at` = −distance, `avoid` = +distance),
//! so a planner climbing robustness moves towards goals and away from obstacles.

use crate::model::Geometry;

/// Signed Euclidean distance from `p` to a ball.
pub fn sphere(p: [f64; 3], center: [f64; 3], radius: f64) -> f64 {
    norm3(sub3(p, center)) - radius
}

/// Signed distance from `p` to an axis-aligned box (exact inside and outside).
pub fn boxed(p: [f64; 3], center: [f64; 3], half: [f64; 3]) -> f64 {
    let q: Vec<f64> = (0..3).map(|i| (p[i] - center[i]).abs() - half[i]).collect();
    let outside = q.iter().map(|v| v.max(0.0).powi(2)).sum::<f64>().sqrt();
    let inside = q.iter().copied().fold(f64::NEG_INFINITY, f64::max).min(0.0);
    outside + inside
}

/// Signed distance from `(x, y)` to a simple polygon (either orientation).
pub fn polygon(p: [f64; 2], vertices: &[[f64; 2]]) -> f64 {
    if vertices.is_empty() {
        return f64::INFINITY;
    }
    let mut best = f64::INFINITY;
    let mut inside = false;
    let n = vertices.len();
    for i in 0..n {
        let a = vertices[i];
        let b = vertices[(i + 1) % n];
        best = best.min(segment_distance(p, a, b));
        // Even-odd crossing test along +x.
        if (a[1] > p[1]) != (b[1] > p[1]) {
            let x = a[0] + (p[1] - a[1]) * (b[0] - a[0]) / (b[1] - a[1]);
            if p[0] < x {
                inside = !inside;
            }
        }
    }
    if inside { -best } else { best }
}

/// Signed distance from `p` to any geometry; `planar` measures in the floor plane (x, y) only,
/// as the Go2 sites do.
pub fn signed_distance(p: [f64; 3], geometry: &Geometry, planar: bool) -> f64 {
    match geometry {
        Geometry::Sphere { center, radius } => {
            if planar {
                norm2([p[0] - center[0], p[1] - center[1]]) - radius
            } else {
                sphere(p, *center, *radius)
            }
        }
        Geometry::Box {
            center,
            half_extents,
        } => {
            if planar {
                boxed(
                    [p[0], p[1], 0.0],
                    [center[0], center[1], 0.0],
                    [half_extents[0], half_extents[1], f64::INFINITY],
                )
            } else {
                boxed(p, *center, *half_extents)
            }
        }
        Geometry::Polygon { vertices } => polygon([p[0], p[1]], vertices),
        Geometry::Node { position, .. } => norm2([p[0] - position[0], p[1] - position[1]]),
    }
}

/// A representative point of a geometry (centre, centroid or node position), for drawing,
/// distances between objects and phrasing ("the cube on the left").
pub fn centroid(geometry: &Geometry) -> [f64; 3] {
    match geometry {
        Geometry::Sphere { center, .. } | Geometry::Box { center, .. } => *center,
        Geometry::Polygon { vertices } => {
            let n = vertices.len().max(1) as f64;
            let (x, y) = vertices
                .iter()
                .fold((0.0, 0.0), |(x, y), v| (x + v[0], y + v[1]));
            [x / n, y / n, 0.0]
        }
        Geometry::Node { position, .. } => [position[0], position[1], 0.0],
    }
}

fn segment_distance(p: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    let ab = [b[0] - a[0], b[1] - a[1]];
    let ap = [p[0] - a[0], p[1] - a[1]];
    let len2 = ab[0] * ab[0] + ab[1] * ab[1];
    let t = if len2 > 0.0 {
        ((ap[0] * ab[0] + ap[1] * ab[1]) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    norm2([ap[0] - t * ab[0], ap[1] - t * ab[1]])
}

fn sub3(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn norm3(v: [f64; 3]) -> f64 {
    (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
}

fn norm2(v: [f64; 2]) -> f64 {
    (v[0] * v[0] + v[1] * v[1]).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn box_distance_is_negative_inside_and_euclidean_outside() {
        let c = [0.0, 0.0, 0.0];
        let h = [1.0, 1.0, 1.0];
        assert!((boxed([0.0, 0.0, 0.0], c, h) + 1.0).abs() < 1e-12);
        assert!((boxed([0.5, 0.0, 0.0], c, h) + 0.5).abs() < 1e-12);
        assert!((boxed([2.0, 0.0, 0.0], c, h) - 1.0).abs() < 1e-12);
        assert!((boxed([2.0, 2.0, 1.0], c, h) - 2f64.sqrt()).abs() < 1e-12);
    }

    #[test]
    fn polygon_distance_has_the_right_sign_and_size() {
        let square = [[0.0, 0.0], [4.0, 0.0], [4.0, 2.0], [0.0, 2.0]];
        assert!((polygon([1.0, 1.0], &square) + 1.0).abs() < 1e-12);
        assert!((polygon([6.0, 1.0], &square) - 2.0).abs() < 1e-12);
        assert!((polygon([2.0, -3.0], &square) - 3.0).abs() < 1e-12);
    }

    #[test]
    fn sphere_distance_is_radius_minus_norm_negated() {
        assert!((sphere([0.0, 0.0, 3.0], [0.0; 3], 1.0) - 2.0).abs() < 1e-12);
    }
}
