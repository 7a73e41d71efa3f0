//! Linear-time robustness of `φ U[a,b] ψ` (DESIGN §3).
//!
//! With `W(i) = [lo_i, hi_i)`, the φ-requirement on `[i, lo_i)` is common to every witness `j`, so
//! `ρ(i) = min( min φ[i..lo_i), core(lo_i, hi_i) )` where
//! `core(s, r) = max_{j∈[s,r)} min(ψ_j, min φ[s..j])` (closed; `[s..j)` when strict).
//!
//! Unbounded `core(s, n)` is the backward recurrence `v_s = min(φ_s, max(ψ_s, v_{s+1}))` (closed)
//! or `v_s = max(ψ_s, min(φ_s, v_{s+1}))` (strict), `v_n = −∞`. Bounded `core` walks `s` downwards
//! keeping the candidates `c_j = min(ψ_j, min φ[s..j])` in a deque ordered by `j` with strictly
//! increasing values: moving to `s − 1` clamps every candidate by `φ_{s−1}` (the clamped ones
//! collapse into one entry), windows shrink only from the right, and the maximum is the back.
//! Each step pushes at most two entries, so the whole pass is O(n), better than O(n·w).

use std::collections::VecDeque;

use super::ast::Interval;
use super::options::UntilSemantics;
use super::window::{Extremum, Windows, sliding, windows};

/// `ρ(φ U_iv ψ)` at every sample.
pub(crate) fn until_robustness(
    phi: &[f64],
    psi: &[f64],
    times: &[f64],
    iv: Interval,
    sem: UntilSemantics,
) -> Vec<f64> {
    let n = phi.len();
    let w = windows(times, iv);
    let core = if iv.hi.is_infinite() {
        let v = unbounded_core(phi, psi, sem);
        w.lo.iter().map(|&s| v[s]).collect()
    } else {
        bounded_core(phi, psi, &w, sem)
    };
    if iv.lo <= 0.0 {
        return core;
    }
    let before = Windows {
        lo: (0..n).collect(),
        hi: w.lo.clone(),
    };
    let guard = sliding(phi, &before, Extremum::Min);
    core.iter().zip(&guard).map(|(c, g)| c.min(*g)).collect()
}

/// `core(s, n)` for every `s ∈ [0, n]`, by the backward recurrence.
fn unbounded_core(phi: &[f64], psi: &[f64], sem: UntilSemantics) -> Vec<f64> {
    let n = phi.len();
    let mut v = vec![f64::NEG_INFINITY; n + 1];
    for s in (0..n).rev() {
        v[s] = match sem {
            UntilSemantics::Closed => phi[s].min(psi[s].max(v[s + 1])),
            UntilSemantics::Strict => psi[s].max(phi[s].min(v[s + 1])),
        };
    }
    v
}

/// `core(lo_i, hi_i)` for every `i`, by the clamping deque.
fn bounded_core(phi: &[f64], psi: &[f64], w: &Windows, sem: UntilSemantics) -> Vec<f64> {
    let n = phi.len();
    let mut out = vec![f64::NEG_INFINITY; n];
    // (j, c_j), j ascending from front to back, c_j strictly increasing.
    let mut cands: VecDeque<(usize, f64)> = VecDeque::new();
    let mut start = n;
    for i in (0..n).rev() {
        let (s, r) = (w.lo[i], w.hi[i]);
        while start > s {
            start -= 1;
            let entry = match sem {
                UntilSemantics::Closed => psi[start].min(phi[start]),
                UntilSemantics::Strict => psi[start],
            };
            clamp(&mut cands, phi[start]);
            while cands.front().is_some_and(|&(_, c)| c <= entry) {
                cands.pop_front();
            }
            cands.push_front((start, entry));
        }
        while cands.back().is_some_and(|&(j, _)| j >= r) {
            cands.pop_back();
        }
        if let Some(&(_, c)) = cands.back() {
            out[i] = c;
        }
    }
    out
}

/// Applies `c ← min(c, bound)` to every candidate, merging the clamped ones into the one with the
/// smallest index (it stays in the window longest).
fn clamp(cands: &mut VecDeque<(usize, f64)>, bound: f64) {
    let mut merged = None;
    while let Some(&(j, c)) = cands.back() {
        if c < bound {
            break;
        }
        merged = Some(j);
        cands.pop_back();
    }
    if let Some(j) = merged {
        cands.push_back((j, bound));
    }
}
