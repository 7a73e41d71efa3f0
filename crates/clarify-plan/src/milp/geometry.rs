//! Scene geometry as unions of convex polytopes, the shape a big-M encoding can talk about.
//!
//! Every face is a unit-normal half-space `n·p ≤ b`, so `b − n·p` is the point's depth behind
//! that face in metres. For a convex piece the minimum depth over its faces is exactly the
//! distance to its boundary from inside, and the maximum of `n·p − b` is a lower bound on the
//! distance from outside. Encoding "inside" with an inner approximation and "outside" with an
//! outer one therefore keeps the MILP's margin a lower bound on the exact robustness.

use clarify_scene::Geometry;

use super::MilpError;

/// The face `normal · p ≤ offset`, with a unit normal (the z entry is 0 in 2-D).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HalfSpace {
    /// Outward unit normal.
    pub normal: [f64; 3],
    /// Offset: the face is `normal · p = offset`.
    pub offset: f64,
}

impl HalfSpace {
    /// Depth of `p` behind the face: positive inside, negative outside, in metres.
    pub fn depth(&self, p: [f64; 3]) -> f64 {
        self.offset - dot(self.normal, p)
    }
}

/// A convex polytope `{p : n_i · p ≤ b_i for all i}`.
#[derive(Debug, Clone, PartialEq)]
pub struct Polytope {
    /// Its faces.
    pub faces: Vec<HalfSpace>,
}

impl Polytope {
    /// The polytope with every face pushed out by `r`: contains the `r`-neighbourhood of `self`.
    pub fn inflated(&self, r: f64) -> Polytope {
        Polytope {
            faces: self
                .faces
                .iter()
                .map(|h| HalfSpace {
                    normal: h.normal,
                    offset: h.offset + r,
                })
                .collect(),
        }
    }

    /// Whether the segment `a b` enters the polytope deeper than `tol` (Cyrus–Beck clipping).
    pub fn segment_enters(&self, a: [f64; 3], b: [f64; 3], tol: f64) -> bool {
        let d = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
        let (mut lo, mut hi) = (0.0f64, 1.0f64);
        for h in &self.faces {
            let num = h.offset - tol - dot(h.normal, a);
            let den = dot(h.normal, d);
            if den.abs() < 1e-15 {
                if num < 0.0 {
                    return false;
                }
            } else if den > 0.0 {
                hi = hi.min(num / den);
            } else {
                lo = lo.max(num / den);
            }
            if lo > hi {
                return false;
            }
        }
        true
    }

    /// Minimum depth over the faces: the distance to the boundary from inside.
    pub fn depth(&self, p: [f64; 3]) -> f64 {
        self.faces
            .iter()
            .map(|h| h.depth(p))
            .fold(f64::INFINITY, f64::min)
    }
}

/// A union of convex pieces (a non-convex polygon is split into triangles).
#[derive(Debug, Clone, PartialEq)]
pub struct Region {
    /// The convex pieces.
    pub pieces: Vec<Polytope>,
}

impl Region {
    /// The region with every piece inflated by `r`.
    pub fn inflated(&self, r: f64) -> Region {
        Region {
            pieces: self.pieces.iter().map(|p| p.inflated(r)).collect(),
        }
    }
}

/// Which side of the true shape an approximation must lie on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Approx {
    /// Contained in the shape (for "be inside").
    Inner,
    /// Containing the shape (for "stay outside").
    Outer,
}

/// Number of sides of the regular polygon that stands in for a disc in 2-D.
const DISC_SIDES: usize = 16;

/// Cosine of the covering angle of the 26 cube directions: every unit vector is within this
/// angle of one of them (the circumcentre of a face/edge/corner triangle is at cos ≈ 0.8863),
/// so the polytope with faces at `r·cos` lies inside the ball of radius `r`.
const CUBE26_COVER_COS: f64 = 0.886;

/// A polytope region for a scene geometry in `dim` (2 or 3) dimensions.
pub fn region_of(geometry: &Geometry, dim: usize, approx: Approx) -> Result<Region, MilpError> {
    match geometry {
        Geometry::Box {
            center,
            half_extents,
        } => Ok(Region {
            pieces: vec![axis_box(*center, *half_extents, dim)],
        }),
        Geometry::Sphere { center, radius } => Ok(Region {
            pieces: vec![ball(*center, *radius, dim, approx)],
        }),
        Geometry::Polygon { vertices } => polygon_region(vertices),
        Geometry::Node { .. } => Err(MilpError::Geometry(
            "a graph node has no metric extent; plan City tasks with the automaton planner".into(),
        )),
    }
}

fn axis_box(center: [f64; 3], half: [f64; 3], dim: usize) -> Polytope {
    let mut faces = Vec::with_capacity(2 * dim);
    for k in 0..dim {
        let mut n = [0.0; 3];
        n[k] = 1.0;
        faces.push(HalfSpace {
            normal: n,
            offset: center[k] + half[k],
        });
        n[k] = -1.0;
        faces.push(HalfSpace {
            normal: n,
            offset: -(center[k] - half[k]),
        });
    }
    Polytope { faces }
}

fn ball(center: [f64; 3], radius: f64, dim: usize, approx: Approx) -> Polytope {
    let normals: Vec<[f64; 3]> = if dim == 2 {
        (0..DISC_SIDES)
            .map(|k| {
                let a = 2.0 * std::f64::consts::PI * k as f64 / DISC_SIDES as f64;
                [a.cos(), a.sin(), 0.0]
            })
            .collect()
    } else {
        cube26()
    };
    let reach = match (approx, dim) {
        (Approx::Outer, _) => radius,
        (Approx::Inner, 2) => radius * (std::f64::consts::PI / DISC_SIDES as f64).cos(),
        (Approx::Inner, _) => radius * CUBE26_COVER_COS,
    };
    Polytope {
        faces: normals
            .into_iter()
            .map(|n| HalfSpace {
                normal: n,
                offset: dot(n, center) + reach,
            })
            .collect(),
    }
}

fn cube26() -> Vec<[f64; 3]> {
    let mut out = Vec::with_capacity(26);
    for i in -1i32..=1 {
        for j in -1i32..=1 {
            for k in -1i32..=1 {
                if (i, j, k) == (0, 0, 0) {
                    continue;
                }
                let v = [i as f64, j as f64, k as f64];
                let n = dot(v, v).sqrt();
                out.push([v[0] / n, v[1] / n, v[2] / n]);
            }
        }
    }
    out
}

/// A floor polygon as convex pieces: itself when convex, else an ear-clipped triangulation.
fn polygon_region(vertices: &[[f64; 2]]) -> Result<Region, MilpError> {
    let pieces = convex_rings(vertices)?
        .iter()
        .map(|ring| convex_polygon(ring))
        .collect();
    Ok(Region { pieces })
}

/// A simple polygon as counter-clockwise convex rings (itself, or ear-clipped triangles).
pub fn convex_rings(vertices: &[[f64; 2]]) -> Result<Vec<Vec<[f64; 2]>>, MilpError> {
    let mut ring: Vec<[f64; 2]> = Vec::with_capacity(vertices.len());
    for v in vertices {
        if ring.last().is_none_or(|l| dist2(*l, *v) > 1e-18) {
            ring.push(*v);
        }
    }
    if ring.len() > 1 && dist2(ring[0], ring[ring.len() - 1]) <= 1e-18 {
        ring.pop();
    }
    if ring.len() < 3 {
        return Err(MilpError::Geometry(format!(
            "a polygon needs at least 3 distinct vertices, got {}",
            ring.len()
        )));
    }
    let area = signed_area(&ring);
    if area.abs() < 1e-12 {
        return Err(MilpError::Geometry("a polygon has zero area".into()));
    }
    if area < 0.0 {
        ring.reverse();
    }
    if is_convex(&ring) {
        return Ok(vec![ring]);
    }
    Ok(ear_clip(&ring)?.into_iter().map(|t| t.to_vec()).collect())
}

/// Faces of a counter-clockwise convex polygon; collinear edges are merged away implicitly
/// because each edge gives its own (possibly repeated) face.
fn convex_polygon(ring: &[[f64; 2]]) -> Polytope {
    let n = ring.len();
    let faces = (0..n)
        .filter_map(|i| {
            let a = ring[i];
            let b = ring[(i + 1) % n];
            let (ex, ey) = (b[0] - a[0], b[1] - a[1]);
            let len = (ex * ex + ey * ey).sqrt();
            (len > 1e-12).then(|| {
                // Outward normal of a counter-clockwise edge is the edge turned clockwise.
                let normal = [ey / len, -ex / len, 0.0];
                HalfSpace {
                    normal,
                    offset: normal[0] * a[0] + normal[1] * a[1],
                }
            })
        })
        .collect();
    Polytope { faces }
}

fn signed_area(ring: &[[f64; 2]]) -> f64 {
    let n = ring.len();
    (0..n)
        .map(|i| {
            let (a, b) = (ring[i], ring[(i + 1) % n]);
            a[0] * b[1] - b[0] * a[1]
        })
        .sum::<f64>()
        / 2.0
}

fn cross(o: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])
}

fn is_convex(ring: &[[f64; 2]]) -> bool {
    let n = ring.len();
    (0..n).all(|i| cross(ring[i], ring[(i + 1) % n], ring[(i + 2) % n]) >= -1e-12)
}

fn ear_clip(ring: &[[f64; 2]]) -> Result<Vec<[[f64; 2]; 3]>, MilpError> {
    let mut idx: Vec<usize> = (0..ring.len()).collect();
    let mut out = Vec::with_capacity(ring.len() - 2);
    while idx.len() > 3 {
        let m = idx.len();
        let ear = (0..m).find(|&k| {
            let (a, b, c) = (
                ring[idx[(k + m - 1) % m]],
                ring[idx[k]],
                ring[idx[(k + 1) % m]],
            );
            cross(a, b, c) > 1e-12
                && idx
                    .iter()
                    .map(|&j| ring[j])
                    .filter(|p| *p != a && *p != b && *p != c)
                    .all(|p| !in_triangle(p, a, b, c))
        });
        let Some(k) = ear else {
            return Err(MilpError::Geometry(
                "a polygon is self-intersecting (no ear to clip); fix its vertex order".into(),
            ));
        };
        out.push([
            ring[idx[(k + m - 1) % m]],
            ring[idx[k]],
            ring[idx[(k + 1) % m]],
        ]);
        idx.remove(k);
    }
    out.push([ring[idx[0]], ring[idx[1]], ring[idx[2]]]);
    Ok(out)
}

fn in_triangle(p: [f64; 2], a: [f64; 2], b: [f64; 2], c: [f64; 2]) -> bool {
    cross(a, b, p) >= 0.0 && cross(b, c, p) >= 0.0 && cross(c, a, p) >= 0.0
}

fn dist2(a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)
}

/// Dot product of two 3-vectors.
pub fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn square_depth_is_the_distance_to_the_nearest_edge() {
        let g = Geometry::Polygon {
            vertices: vec![[0.0, 0.0], [2.0, 0.0], [2.0, 2.0], [0.0, 2.0]],
        };
        let r = region_of(&g, 2, Approx::Inner).expect("square");
        assert_eq!(r.pieces.len(), 1);
        assert!((r.pieces[0].depth([0.5, 1.0, 0.0]) - 0.5).abs() < 1e-12);
        assert!((r.pieces[0].depth([3.0, 1.0, 0.0]) + 1.0).abs() < 1e-12);
    }

    #[test]
    fn clockwise_polygons_are_reoriented() {
        let g = Geometry::Polygon {
            vertices: vec![[0.0, 0.0], [0.0, 2.0], [2.0, 2.0], [2.0, 0.0]],
        };
        let r = region_of(&g, 2, Approx::Inner).expect("square");
        assert!(r.pieces[0].depth([1.0, 1.0, 0.0]) > 0.99);
    }

    #[test]
    fn an_l_shape_splits_into_triangles_that_cover_it() {
        let g = Geometry::Polygon {
            vertices: vec![
                [0.0, 0.0],
                [2.0, 0.0],
                [2.0, 1.0],
                [1.0, 1.0],
                [1.0, 2.0],
                [0.0, 2.0],
            ],
        };
        let r = region_of(&g, 2, Approx::Inner).expect("L");
        assert_eq!(r.pieces.len(), 4);
        let inside = |p: [f64; 3]| r.pieces.iter().any(|q| q.depth(p) >= -1e-12);
        assert!(inside([0.5, 1.5, 0.0]) && inside([1.5, 0.5, 0.0]));
        assert!(!inside([1.5, 1.5, 0.0]));
    }

    #[test]
    fn inner_ball_polytopes_stay_inside_the_ball() {
        for dim in [2, 3] {
            let p = ball([0.0; 3], 1.0, dim, Approx::Inner);
            // Push along many directions to the polytope boundary and check the radius there.
            for k in 0..2000 {
                let a = k as f64 * 0.618_034 * std::f64::consts::TAU;
                let z = if dim == 3 {
                    (k as f64 / 1000.0) - 1.0
                } else {
                    0.0
                };
                let s = (1.0 - z * z).sqrt();
                let u = [s * a.cos(), s * a.sin(), z];
                let t = p
                    .faces
                    .iter()
                    .filter(|h| dot(h.normal, u) > 1e-12)
                    .map(|h| h.offset / dot(h.normal, u))
                    .fold(f64::INFINITY, f64::min);
                assert!(t <= 1.0 + 1e-9, "dim {dim}: boundary at radius {t}");
            }
        }
    }

    #[test]
    fn a_segment_through_a_square_enters_it_and_one_beside_it_does_not() {
        let g = Geometry::Box {
            center: [0.0; 3],
            half_extents: [1.0, 1.0, 1.0],
        };
        let r = region_of(&g, 2, Approx::Outer).expect("box");
        let sq = &r.pieces[0];
        assert!(sq.segment_enters([-2.0, 0.5, 0.0], [2.0, 0.5, 0.0], 1e-6));
        assert!(sq.segment_enters([-2.0, -1.5, 0.0], [1.5, 2.0, 0.0], 1e-6));
        assert!(!sq.segment_enters([-2.0, 1.5, 0.0], [2.0, 1.5, 0.0], 1e-6));
        assert!(!sq.segment_enters([-2.0, 0.0, 0.0], [-1.5, 0.0, 0.0], 1e-6));
    }

    #[test]
    fn inflating_pushes_every_face_out() {
        let g = Geometry::Box {
            center: [0.0; 3],
            half_extents: [1.0, 1.0, 1.0],
        };
        let r = region_of(&g, 2, Approx::Outer).expect("box").inflated(0.4);
        assert!((r.pieces[0].depth([0.0; 3]) - 1.4).abs() < 1e-12);
    }
}
