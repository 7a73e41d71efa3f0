//! Route guidance for floor plans: a grid search through the free space finds the way around
//! walls, and the free axis-aligned rectangles along that way become the MILP's corridor.
//!
//! A whole-building route meets dozens of walls; encoding each as "some face separates every
//! segment" costs binaries per wall, face and step, and CBC spends seconds choosing the doors.
//! The corridor replaces all of them with one staircase of binaries: segment `t` lies in cell
//! `c_t` of a short list of convex free cells, with `c_t` non-decreasing by at most one per
//! step. Convexity keeps the whole segment (not only its samples) out of every obstacle.
//!
//! The free space is the workspace minus the hard obstacles inflated by the robot radius
//! (the same polytopes the lazy encoding uses), so a corridor plan is as safe as a lazy one.

use std::cmp::Ordering;
use std::collections::BinaryHeap;

use good_lp::{Expression, variable};

use super::encode::{Coord, Program};
use super::geometry::Polytope;

/// Grid pitch of the route search (m): fine enough for 1.4 m doors less a 1 m inflated robot.
const PITCH: f64 = 0.1;

/// Step by which a corridor cell grows towards the obstacles around it (m).
const GROW_STEP: f64 = 0.1;

/// An axis-aligned rectangle of free space.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cell {
    /// Lower-left corner.
    pub lo: [f64; 2],
    /// Upper-right corner.
    pub hi: [f64; 2],
}

impl Cell {
    fn contains(&self, p: [f64; 2]) -> bool {
        (0..2).all(|k| p[k] >= self.lo[k] - 1e-9 && p[k] <= self.hi[k] + 1e-9)
    }
}

/// The planar free space: workspace bounds, inflated obstacle pieces and an occupancy grid.
pub struct FreeSpace {
    pieces: Vec<Polytope>,
    lo: [f64; 2],
    hi: [f64; 2],
    cols: usize,
    rows: usize,
    free: Vec<bool>,
}

impl FreeSpace {
    /// The free space of `bounds` (x, y) minus the convex `pieces` (already inflated).
    pub fn new(bounds: [[f64; 3]; 2], pieces: Vec<Polytope>) -> FreeSpace {
        let lo = [bounds[0][0], bounds[0][1]];
        let hi = [bounds[1][0], bounds[1][1]];
        let cols = (((hi[0] - lo[0]) / PITCH).floor() as usize).max(1);
        let rows = (((hi[1] - lo[1]) / PITCH).floor() as usize).max(1);
        let mut space = FreeSpace {
            pieces,
            lo,
            hi,
            cols,
            rows,
            free: Vec::new(),
        };
        // A centre is free when it clears every piece by more than half a diagonal, so the
        // square between any two free diagonal neighbours (whose other corners are free) is
        // free too: the route's steps never cut an obstacle corner.
        let clearance = 0.75 * PITCH;
        space.free = (0..rows * cols)
            .map(|i| {
                let p = space.centre(i);
                space
                    .pieces
                    .iter()
                    .all(|piece| piece.depth([p[0], p[1], 0.0]) < -clearance)
            })
            .collect();
        space
    }

    fn centre(&self, i: usize) -> [f64; 2] {
        let (r, c) = (i / self.cols, i % self.cols);
        [
            self.lo[0] + (c as f64 + 0.5) * PITCH,
            self.lo[1] + (r as f64 + 0.5) * PITCH,
        ]
    }

    fn index_of(&self, p: [f64; 2]) -> usize {
        let c = (((p[0] - self.lo[0]) / PITCH).floor().max(0.0) as usize).min(self.cols - 1);
        let r = (((p[1] - self.lo[1]) / PITCH).floor().max(0.0) as usize).min(self.rows - 1);
        r * self.cols + c
    }

    /// The free grid cell nearest to `p` (breadth-first over the grid).
    fn snap(&self, p: [f64; 2], accept: &dyn Fn([f64; 2]) -> bool) -> Option<usize> {
        let start = self.index_of(p);
        let ok = |i: usize| self.free[i] && accept(self.centre(i));
        if ok(start) {
            return Some(start);
        }
        let mut seen = vec![false; self.free.len()];
        let mut queue = std::collections::VecDeque::from([start]);
        seen[start] = true;
        let mut best: Option<(f64, usize)> = None;
        while let Some(i) = queue.pop_front() {
            let d = dist(self.centre(i), p);
            if let Some((bd, _)) = best
                && d > bd + 2.0 * PITCH
            {
                break;
            }
            if ok(i) && best.is_none_or(|(bd, _)| d < bd) {
                best = Some((d, i));
            }
            for (j, _) in self.neighbours(i, false) {
                if !seen[j] {
                    seen[j] = true;
                    queue.push_back(j);
                }
            }
        }
        best.map(|(_, i)| i)
    }

    /// 8-neighbours of grid cell `i` with step lengths; `free_only` applies the occupancy
    /// and forbids diagonal steps past a blocked orthogonal neighbour.
    fn neighbours(&self, i: usize, free_only: bool) -> Vec<(usize, f64)> {
        let (r, c) = ((i / self.cols) as isize, (i % self.cols) as isize);
        let at = |dr: isize, dc: isize| {
            let (rr, cc) = (r + dr, c + dc);
            (rr >= 0 && cc >= 0 && (rr as usize) < self.rows && (cc as usize) < self.cols)
                .then(|| rr as usize * self.cols + cc as usize)
        };
        let mut out = Vec::with_capacity(8);
        for dr in -1..=1 {
            for dc in -1..=1 {
                if (dr, dc) == (0, 0) {
                    continue;
                }
                let Some(j) = at(dr, dc) else { continue };
                if free_only {
                    if !self.free[j] {
                        continue;
                    }
                    if dr != 0 && dc != 0 {
                        let sides = [at(dr, 0), at(0, dc)];
                        if !sides.iter().all(|s| s.is_some_and(|k| self.free[k])) {
                            continue;
                        }
                    }
                }
                let len = if dr != 0 && dc != 0 {
                    PITCH * std::f64::consts::SQRT_2
                } else {
                    PITCH
                };
                out.push((j, len));
            }
        }
        out
    }

    /// Shortest grid path between two free cells (A* with the octile-consistent Euclidean
    /// heuristic), as cell indices from `from` to `to`.
    fn grid_path(&self, from: usize, to: usize) -> Option<Vec<usize>> {
        let goal = self.centre(to);
        let mut best = vec![f64::INFINITY; self.free.len()];
        let mut parent = vec![usize::MAX; self.free.len()];
        let mut open = BinaryHeap::new();
        best[from] = 0.0;
        open.push(Entry {
            f: dist(self.centre(from), goal),
            g: 0.0,
            node: from,
        });
        while let Some(Entry { g, node, .. }) = open.pop() {
            if node == to {
                let mut path = vec![to];
                while let Some(&last) = path.last()
                    && last != from
                {
                    path.push(parent[last]);
                }
                path.reverse();
                return Some(path);
            }
            if g > best[node] {
                continue;
            }
            for (next, len) in self.neighbours(node, true) {
                let ng = g + len;
                if ng < best[next] {
                    best[next] = ng;
                    parent[next] = node;
                    open.push(Entry {
                        f: ng + dist(self.centre(next), goal),
                        g: ng,
                        node: next,
                    });
                }
            }
        }
        None
    }

    /// A free polyline from `points[0]` through every later point (each snapped to the
    /// nearest free grid cell), starting at the exact first point.
    /// Also returns, per input point, the index in the route where it is (its snapped cell).
    /// A point snaps to the nearest free cell whose centre `keeps` accepts for it (e.g.
    /// "still inside the goal regions that contained the point").
    pub fn route(
        &self,
        points: &[[f64; 2]],
        keeps: &dyn Fn([f64; 2], [f64; 2]) -> bool,
    ) -> Option<(Vec<[f64; 2]>, Vec<usize>)> {
        let first = *points.first()?;
        let mut cells = vec![self.snap(first, &|_| true)?];
        // Route index of each guide point: the first point is the exact start (index 0).
        let mut at = vec![0];
        for p in &points[1..] {
            let to = self
                .snap(*p, &|c| keeps(*p, c))
                .or_else(|| self.snap(*p, &|_| true))?;
            let from = *cells.last()?;
            if to != from {
                let leg = self.grid_path(from, to)?;
                cells.extend_from_slice(&leg[1..]);
            }
            at.push(cells.len());
        }
        let mut route = vec![first];
        route.extend(cells.into_iter().map(|i| self.centre(i)));
        Some((route, at))
    }

    /// Whether the closed rectangle `lo`–`hi` lies in the workspace and meets no piece.
    fn box_free(&self, lo: [f64; 2], hi: [f64; 2]) -> bool {
        (0..2).all(|k| lo[k] >= self.lo[k] - 1e-9 && hi[k] <= self.hi[k] + 1e-9)
            && self
                .pieces
                .iter()
                .all(|piece| piece_overlaps_box(piece, lo, hi).is_none())
    }

    /// Convex free cells covering `route` in order: each is the bounding box of the longest
    /// run of route points it can hold, grown towards the surrounding obstacles; consecutive
    /// cells share a route point, so the robot can always step from one into the next. Also
    /// returns those shared points' route indices.
    pub fn corridor(&self, route: &[[f64; 2]]) -> Option<(Vec<Cell>, Vec<usize>)> {
        let mut cells = Vec::new();
        let mut switches = Vec::new();
        let mut i = 0;
        while i + 1 < route.len() || cells.is_empty() {
            let (mut lo, mut hi) = (route[i], route[i]);
            if !self.box_free(lo, hi) {
                return None;
            }
            let mut j = i;
            while j + 1 < route.len() {
                let p = route[j + 1];
                let (nlo, nhi) = (
                    [lo[0].min(p[0]), lo[1].min(p[1])],
                    [hi[0].max(p[0]), hi[1].max(p[1])],
                );
                if !self.box_free(nlo, nhi) {
                    break;
                }
                (lo, hi) = (nlo, nhi);
                j += 1;
            }
            if j == i && j + 1 < route.len() {
                // Consecutive route points always share a free box; a failure here means the
                // route left the free space (the exact start inside an inflated obstacle).
                return None;
            }
            cells.push(self.grow(Cell { lo, hi }));
            if j + 1 >= route.len() {
                break;
            }
            switches.push(j);
            i = j;
        }
        Some((merge_repeats(cells), switches))
    }

    /// The cell grown side by side, a step at a time, while it stays free.
    fn grow(&self, mut cell: Cell) -> Cell {
        let mut growing = [true; 4];
        while growing.iter().any(|g| *g) {
            for (side, open) in growing.iter_mut().enumerate() {
                if !*open {
                    continue;
                }
                let mut next = cell;
                let (axis, up) = (side / 2, side % 2 == 1);
                if up {
                    next.hi[axis] = (next.hi[axis] + GROW_STEP).min(self.hi[axis]);
                } else {
                    next.lo[axis] = (next.lo[axis] - GROW_STEP).max(self.lo[axis]);
                }
                if next != cell && self.box_free(next.lo, next.hi) {
                    cell = next;
                } else {
                    *open = false;
                }
            }
        }
        cell
    }
}

/// A timed path along the corridor through the guide's points: the via points are the
/// snapped guide points and one shared route point per pair of consecutive cells, so each leg
/// lies in one convex free cell. The robot moves at `speed` and waits at each guide point
/// (route index, guide time) until the guide's time when early; samples at every via point and every `sample_dt` in
/// between, held at the end until `horizon`.
pub fn timed_route(
    route: &[[f64; 2]],
    guide_at: &[(usize, f64)],
    cells: &[Cell],
    switches: &[usize],
    speed: f64,
    sample_dt: f64,
    horizon: f64,
) -> Option<(Vec<f64>, Vec<[f64; 2]>)> {
    // Via points in route order: guide points (with their earliest time) and cell changes.
    let mut via: Vec<(usize, Option<f64>)> = guide_at.iter().map(|&(i, t)| (i, Some(t))).collect();
    via.extend(switches.iter().map(|&i| (i, None)));
    via.sort_by_key(|v| v.0);
    let mut times = vec![0.0];
    let mut points = vec![route[0]];
    let mut t = 0.0;
    for (i, earliest) in via {
        let p = route[i];
        let last = *points.last()?;
        let travel = dist(last, p) / speed;
        if travel > 1e-9 {
            let legs = (travel / sample_dt).ceil().max(1.0) as usize;
            for s in 1..=legs {
                let f = s as f64 / legs as f64;
                times.push(t + f * travel);
                points.push([
                    last[0] + f * (p[0] - last[0]),
                    last[1] + f * (p[1] - last[1]),
                ]);
            }
            t += travel;
        }
        if let Some(e) = earliest
            && e > t + 1e-9
        {
            t = e;
            times.push(t);
            points.push(p);
        }
    }
    if t < horizon - 1e-9 {
        times.push(horizon);
        points.push(*points.last()?);
    }
    segments_in_cells(&points, cells).then_some((times, points))
}

/// Drops a cell that repeats its predecessor (grown cells often coincide).
fn merge_repeats(cells: Vec<Cell>) -> Vec<Cell> {
    let mut out: Vec<Cell> = Vec::with_capacity(cells.len());
    for c in cells {
        if out.last() != Some(&c) {
            out.push(c);
        }
    }
    out
}

/// Some point of the open intersection of a convex piece and a closed box, if they overlap by
/// more than a touch: the box clipped by each face in turn (Sutherland–Hodgman).
fn piece_overlaps_box(piece: &Polytope, lo: [f64; 2], hi: [f64; 2]) -> Option<[f64; 2]> {
    let mut poly = vec![lo, [hi[0], lo[1]], hi, [lo[0], hi[1]]];
    for face in &piece.faces {
        // Keep the part strictly inside the face: offset − n·p > tol.
        let inside = |p: [f64; 2]| face.offset - face.normal[0] * p[0] - face.normal[1] * p[1];
        let tol = 1e-7;
        let mut out = Vec::with_capacity(poly.len() + 2);
        for k in 0..poly.len() {
            let (a, b) = (poly[k], poly[(k + 1) % poly.len()]);
            let (da, db) = (inside(a) - tol, inside(b) - tol);
            if da >= 0.0 {
                out.push(a);
            }
            if (da >= 0.0) != (db >= 0.0) {
                let s = da / (da - db);
                out.push([a[0] + s * (b[0] - a[0]), a[1] + s * (b[1] - a[1])]);
            }
        }
        if out.is_empty() {
            return None;
        }
        poly = out;
    }
    let n = poly.len() as f64;
    Some([
        poly.iter().map(|p| p[0]).sum::<f64>() / n,
        poly.iter().map(|p| p[1]).sum::<f64>() / n,
    ])
}

/// Keeps every segment `p_t p_{t+1}` inside one corridor cell, the cells taken in order:
/// binaries `b[t][k]` (segment t in cell k), one per segment, with `b[t+1][k] ≤ b[t][k] +
/// b[t][k−1]` and the first segment in cell 0. Segment t can only have reached cell t.
pub fn add_corridor(program: &mut Program, cells: &[Cell]) {
    let steps = program.positions.len() - 1;
    let mut b: Vec<Vec<Option<good_lp::Variable>>> = Vec::with_capacity(steps);
    for t in 0..steps {
        let row = (0..cells.len())
            .map(|k| {
                (k <= t).then(|| {
                    program.binaries += 1;
                    program.vars.add(variable().binary())
                })
            })
            .collect();
        b.push(row);
    }
    let lit = |v: Option<good_lp::Variable>| v.map_or(Expression::from(0.0), Expression::from);
    for t in 0..steps {
        let one: Expression = b[t].iter().flatten().map(|v| Expression::from(*v)).sum();
        program.constraints.push(one.eq(1.0));
        for (k, cell) in cells.iter().enumerate() {
            let Some(z) = b[t][k] else { continue };
            if t > 0 {
                let mut came = lit(b[t - 1][k]);
                if k > 0 {
                    came += lit(b[t - 1][k - 1]);
                }
                program.constraints.push(Expression::from(z).leq(came));
            } else if k > 0 {
                program.constraints.push(Expression::from(z).eq(0.0));
            }
            for end in [t, t + 1] {
                for axis in 0..2 {
                    add_inside(program, program.positions[end][axis], cell, axis, z);
                }
            }
        }
    }
}

/// `z = 1 ⇒ lo ≤ coordinate ≤ hi` on one axis, with big-M from the coordinate's own bounds.
fn add_inside(program: &mut Program, coord: Coord, cell: &Cell, axis: usize, z: good_lp::Variable) {
    let (clo, chi, e) = match coord {
        Coord::Fixed(v) => (v, v, Expression::from(v)),
        Coord::Free(var, lo, hi) => (lo, hi, Expression::from(var)),
    };
    let below = (cell.lo[axis] - clo).max(0.0);
    if below > 0.0 {
        // e ≥ lo − below·(1 − z)
        let mut lhs = e.clone();
        lhs += below;
        lhs.add_mul(-below, z);
        program.constraints.push(lhs.geq(cell.lo[axis]));
    }
    let above = (chi - cell.hi[axis]).max(0.0);
    if above > 0.0 {
        // e ≤ hi + above·(1 − z)
        let mut lhs = e;
        lhs -= above;
        lhs.add_mul(above, z);
        program.constraints.push(lhs.leq(cell.hi[axis]));
    }
}

/// Whether every segment of `points` lies in some single cell (a check of the corridor).
pub fn segments_in_cells(points: &[[f64; 2]], cells: &[Cell]) -> bool {
    points
        .windows(2)
        .all(|w| cells.iter().any(|c| c.contains(w[0]) && c.contains(w[1])))
}

#[derive(PartialEq)]
struct Entry {
    f: f64,
    g: f64,
    node: usize,
}

impl Eq for Entry {}

impl Ord for Entry {
    fn cmp(&self, other: &Self) -> Ordering {
        other
            .f
            .total_cmp(&self.f)
            .then_with(|| other.node.cmp(&self.node))
    }
}

impl PartialOrd for Entry {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

fn dist(a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::milp::geometry::{Approx, region_of};
    use clarify_scene::Geometry;

    /// A 10 × 6 room split by a wall at x = 5 with a 2 m gap at the top (y ∈ [4, 6]).
    fn split_room() -> FreeSpace {
        let wall = Geometry::Box {
            center: [5.0, 2.0, 0.0],
            half_extents: [0.1, 2.0, 1.0],
        };
        let pieces = region_of(&wall, 2, Approx::Outer)
            .expect("box")
            .inflated(0.5)
            .pieces;
        FreeSpace::new([[0.0, 0.0, 0.0], [10.0, 6.0, 0.0]], pieces)
    }

    #[test]
    fn the_route_goes_through_the_gap_and_the_cells_cover_it_clear_of_the_wall() {
        let space = split_room();
        let (route, at) = space
            .route(&[[2.0, 1.0], [8.0, 1.0]], &|_, _| true)
            .expect("route");
        assert_eq!(at, vec![0, route.len() - 1]);
        assert!(route.iter().any(|p| p[1] > 4.5), "the route uses the gap");
        let (cells, switches) = space.corridor(&route).expect("corridor");
        let guide_at = [(at[0], 0.0), (at[1], 10.0)];
        let (times, points) =
            timed_route(&route, &guide_at, &cells, &switches, 0.8, 1.0, 20.0).expect("timed");
        assert!(segments_in_cells(&points, &cells));
        assert!(times.windows(2).all(|w| w[1] > w[0]));
        let (end, goal) = (points[points.len() - 1], route[route.len() - 1]);
        assert!(dist(end, goal) < 1e-9, "{end:?} vs {goal:?}");
        assert!(cells.len() >= 2 && cells.len() <= 5, "{cells:?}");
        assert!(segments_in_cells(&route, &cells));
        for c in &cells {
            assert!(space.box_free(c.lo, c.hi));
        }
    }

    #[test]
    fn a_box_that_crosses_the_inflated_wall_is_not_free_and_one_beside_it_is() {
        let space = split_room();
        assert!(!space.box_free([4.0, 1.0], [6.0, 2.0]));
        assert!(space.box_free([1.0, 1.0], [4.3, 2.0]));
        assert!(!space.box_free([1.0, 1.0], [4.5, 2.0]));
    }
}
