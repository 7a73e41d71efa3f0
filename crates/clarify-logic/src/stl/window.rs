//! Time windows over sampled traces and the linear-time sliding extrema that bounded `F`/`G`
//! and `U` are built from.
//!
//! The window of sample `i` under `[a,b]` is `W(i) = { j ≥ i : t_j − t_i ∈ [a,b] }` (DESIGN §3,
//! tolerance 1e-9); it is a contiguous index range `[lo_i, hi_i)`, and both ends are
//! non-decreasing in `i`, which is what the monotone wedge (Lemire 2006) needs.

use std::collections::VecDeque;

use super::ast::Interval;

/// Tolerance when comparing time differences with interval bounds.
pub const TIME_TOL: f64 = 1e-9;

/// The half-open index range `[lo, hi)` of every sample's window; empty when `lo >= hi`.
#[derive(Debug, Clone)]
pub(crate) struct Windows {
    pub lo: Vec<usize>,
    pub hi: Vec<usize>,
}

/// Computes every window in one two-pointer pass, O(n).
pub(crate) fn windows(times: &[f64], iv: Interval) -> Windows {
    let n = times.len();
    let mut lo = Vec::with_capacity(n);
    let mut hi = Vec::with_capacity(n);
    let (mut l, mut h) = (0, 0);
    for (i, &t) in times.iter().enumerate() {
        l = l.max(i);
        while l < n && times[l] - t < iv.lo - TIME_TOL {
            l += 1;
        }
        h = h.max(l);
        while h < n && times[h] - t <= iv.hi + TIME_TOL {
            h += 1;
        }
        lo.push(l);
        hi.push(h);
    }
    Windows { lo, hi }
}

/// Which extremum a sliding window keeps.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Extremum {
    Max,
    Min,
}

impl Extremum {
    /// The value of an empty window: −∞ for max (`F`), +∞ for min (`G`).
    pub fn empty(self) -> f64 {
        match self {
            Extremum::Max => f64::NEG_INFINITY,
            Extremum::Min => f64::INFINITY,
        }
    }

    /// Whether `a` is at least as extreme as `b`, so `b` can never be the answer again.
    #[inline]
    pub fn dominates(self, a: f64, b: f64) -> bool {
        match self {
            Extremum::Max => a >= b,
            Extremum::Min => a <= b,
        }
    }
}

/// `out[i] = ext_{j∈[lo_i,hi_i)} v[j]` by the monotone wedge, O(n) for monotone windows.
pub(crate) fn sliding(v: &[f64], w: &Windows, ext: Extremum) -> Vec<f64> {
    let n = v.len();
    let mut out = Vec::with_capacity(n);
    let mut wedge: VecDeque<usize> = VecDeque::new();
    let mut next = 0;
    for i in 0..n {
        let (lo, hi) = (w.lo[i], w.hi[i]);
        while next < hi {
            while wedge.back().is_some_and(|&k| ext.dominates(v[next], v[k])) {
                wedge.pop_back();
            }
            wedge.push_back(next);
            next += 1;
        }
        while wedge.front().is_some_and(|&k| k < lo) {
            wedge.pop_front();
        }
        out.push(wedge.front().map_or(ext.empty(), |&k| v[k]));
    }
    out
}

/// `out[i] = ext_{j ≥ lo_i} v[j]` for an unbounded window, by a backward suffix recurrence.
pub(crate) fn suffix(v: &[f64], lo: &[usize], ext: Extremum) -> Vec<f64> {
    let n = v.len();
    let mut acc = vec![ext.empty(); n + 1];
    for j in (0..n).rev() {
        acc[j] = if ext.dominates(v[j], acc[j + 1]) {
            v[j]
        } else {
            acc[j + 1]
        };
    }
    lo.iter().map(|&l| acc[l]).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn windows_follow_time_not_index_on_non_uniform_traces() {
        let t = [0.0, 0.5, 2.0, 2.1, 5.0];
        let w = windows(&t, Interval::new(1.0, 2.0));
        assert_eq!(w.lo, vec![2, 2, 4, 4, 5]);
        assert_eq!(w.hi, vec![3, 4, 4, 4, 5]);
    }

    #[test]
    fn interval_bounds_are_inclusive_within_tolerance() {
        let t = [0.0, 0.1, 0.2, 0.30000000000000004];
        let w = windows(&t, Interval::new(0.1, 0.3));
        assert_eq!((w.lo[0], w.hi[0]), (1, 4));
    }

    #[test]
    fn sliding_extrema_match_brute_force() {
        let v = [3.0, -1.0, 4.0, 1.0, -5.0, 9.0, 2.0, 6.0];
        let t: Vec<f64> = (0..v.len()).map(|k| k as f64).collect();
        let w = windows(&t, Interval::new(1.0, 3.0));
        let max = sliding(&v, &w, Extremum::Max);
        let min = sliding(&v, &w, Extremum::Min);
        for i in 0..v.len() {
            let win = &v[w.lo[i]..w.hi[i].max(w.lo[i])];
            let bmax = win.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            let bmin = win.iter().copied().fold(f64::INFINITY, f64::min);
            assert_eq!((max[i], min[i]), (bmax, bmin), "at {i}");
        }
    }
}
