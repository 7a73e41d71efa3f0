//! The transition-based generalised Büchi automaton of a VWAA (Gastin–Oddoux §3): states are
//! conjunctions of VWAA states, one acceptance set per `U`/`F` state, then simplified:
//! dominated edges pruned, marks off SCC-crossing edges, dead states removed, equal states
//! merged.

use std::collections::HashMap;

use super::graph::{self, Scc};
use super::guard::Cube;
use super::vwaa::{StateSet, Vwaa};

/// A TGBA edge: guard, target, and the acceptance sets it belongs to (bit `j` = set `j`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct TgbaEdge {
    /// Letters that enable it.
    pub guard: Cube,
    /// Target state.
    pub target: usize,
    /// Acceptance sets, one bit each.
    pub marks: u64,
}

/// A transition-based generalised Büchi automaton.
#[derive(Debug, Clone)]
pub struct Tgba {
    /// Outgoing edges per state.
    pub edges: Vec<Vec<TgbaEdge>>,
    /// Initial state.
    pub initial: usize,
    /// Number of acceptance sets; a run is accepting when it sees every set infinitely often.
    pub num_sets: usize,
}

/// The TGBA needs more acceptance sets than an edge mark can hold.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TooManySets;

impl Tgba {
    /// Translates a VWAA.
    pub fn from_vwaa(v: &Vwaa) -> Result<Tgba, TooManySets> {
        let until: Vec<usize> = (0..v.states.len()).filter(|&q| v.is_until[q]).collect();
        if until.len() > 64 {
            return Err(TooManySets);
        }
        // Acceptance set of each VWAA state, for the until states.
        let mut slot = vec![None; v.states.len()];
        for (j, &u) in until.iter().enumerate() {
            slot[u] = Some(j);
        }
        let mut ids: HashMap<Option<StateSet>, usize> = HashMap::new();
        let mut keys: Vec<Option<StateSet>> = Vec::new();
        let mut edges: Vec<Vec<TgbaEdge>> = Vec::new();
        // A disjunctive start gets a fresh initial state whose edges are the union.
        let start = match v.initial.as_slice() {
            [single] => Some(*single),
            _ => None,
        };
        ids.insert(start, 0);
        keys.push(start);
        let mut next = 0;
        while next < keys.len() {
            let moves = match keys[next] {
                Some(e) => conjunction_moves(v, &slot, e),
                None => v
                    .initial
                    .iter()
                    .flat_map(|&e| conjunction_moves(v, &slot, e))
                    .collect(),
            };
            let mut out = Vec::with_capacity(moves.len());
            for (guard, target, fulfilled) in moves {
                let marks = acceptance(&until, target, fulfilled);
                let len = keys.len();
                let id = *ids.entry(Some(target)).or_insert(len);
                if id == len {
                    keys.push(Some(target));
                }
                out.push((guard, target, marks, id));
            }
            edges.push(prune_dominated(out));
            next += 1;
        }
        let mut tgba = Tgba {
            edges,
            initial: 0,
            num_sets: until.len(),
        };
        tgba.simplify();
        Ok(tgba)
    }

    /// Number of states.
    pub fn num_states(&self) -> usize {
        self.edges.len()
    }

    /// The set of all acceptance marks.
    pub fn all_marks(&self) -> u64 {
        if self.num_sets == 64 {
            u64::MAX
        } else {
            (1u64 << self.num_sets) - 1
        }
    }

    /// Strips marks off edges between SCCs, drops marks every SCC edge carries, removes
    /// states from which no accepting cycle is reachable and merges states with equal edges.
    pub fn simplify(&mut self) {
        self.strip_crossing_marks();
        self.drop_universal_marks();
        self.remove_dead();
        self.merge_equal();
        self.strip_crossing_marks();
        self.remove_dead();
    }

    fn sccs(&self) -> Scc {
        let succ: Vec<Vec<usize>> = self
            .edges
            .iter()
            .map(|es| es.iter().map(|e| e.target).collect())
            .collect();
        graph::tarjan(&succ)
    }

    fn strip_crossing_marks(&mut self) {
        let scc = self.sccs();
        for (q, es) in self.edges.iter_mut().enumerate() {
            for e in es.iter_mut() {
                if scc.component[e.target] != scc.component[q] {
                    e.marks = 0;
                }
            }
        }
    }

    /// A set that every edge inside an SCC belongs to constrains nothing: drop it.
    fn drop_universal_marks(&mut self) {
        let scc = self.sccs();
        let mut common = self.all_marks();
        for (q, es) in self.edges.iter().enumerate() {
            for e in es {
                if scc.component[e.target] == scc.component[q] {
                    common &= e.marks;
                }
            }
        }
        if common == 0 {
            return;
        }
        let kept: Vec<usize> = (0..self.num_sets)
            .filter(|j| common >> j & 1 == 0)
            .collect();
        for es in &mut self.edges {
            for e in es.iter_mut() {
                e.marks = kept
                    .iter()
                    .enumerate()
                    .fold(0, |m, (new, &old)| m | ((e.marks >> old & 1) << new));
            }
        }
        self.num_sets = kept.len();
    }

    /// States of SCCs whose internal edges together carry every mark, and that have an edge.
    pub fn accepting_components(&self, scc: &Scc) -> Vec<bool> {
        let mut marks = vec![0u64; scc.count];
        let mut has_edge = vec![false; scc.count];
        for (q, es) in self.edges.iter().enumerate() {
            for e in es {
                let c = scc.component[q];
                if scc.component[e.target] == c {
                    has_edge[c] = true;
                    marks[c] |= e.marks;
                }
            }
        }
        (0..scc.count)
            .map(|c| has_edge[c] && marks[c] == self.all_marks())
            .collect()
    }

    fn remove_dead(&mut self) {
        let scc = self.sccs();
        let good = self.accepting_components(&scc);
        let live = graph::can_reach(&self.edges_as_succ(), |q| good[scc.component[q]]);
        self.restrict(&live);
    }

    fn edges_as_succ(&self) -> Vec<Vec<usize>> {
        self.edges
            .iter()
            .map(|es| es.iter().map(|e| e.target).collect())
            .collect()
    }

    /// Keeps the live states (the initial one always), renumbered in order.
    fn restrict(&mut self, live: &[bool]) {
        let mut map = vec![usize::MAX; live.len()];
        let mut n = 0;
        for q in 0..live.len() {
            if live[q] || q == self.initial {
                map[q] = n;
                n += 1;
            }
        }
        let mut edges = Vec::with_capacity(n);
        for (q, es) in self.edges.iter().enumerate() {
            if map[q] == usize::MAX {
                continue;
            }
            edges.push(
                es.iter()
                    .filter(|e| live[e.target])
                    .map(|e| TgbaEdge {
                        target: map[e.target],
                        ..*e
                    })
                    .collect(),
            );
        }
        self.initial = map[self.initial];
        self.edges = edges;
    }

    fn merge_equal(&mut self) {
        let class = graph::coarsest_partition(self.edges.len(), |q, class| {
            let mut sig: Vec<(Cube, usize, u64)> = self.edges[q]
                .iter()
                .map(|e| (e.guard, class[e.target], e.marks))
                .collect();
            sig.sort();
            sig.dedup();
            sig
        });
        let count = class.iter().max().map_or(0, |m| m + 1);
        let mut edges: Vec<Option<Vec<TgbaEdge>>> = vec![None; count];
        for (q, es) in self.edges.iter().enumerate() {
            if edges[class[q]].is_none() {
                let mut merged: Vec<TgbaEdge> = es
                    .iter()
                    .map(|e| TgbaEdge {
                        target: class[e.target],
                        ..*e
                    })
                    .collect();
                merged.sort();
                merged.dedup();
                edges[class[q]] = Some(merged);
            }
        }
        self.initial = class[self.initial];
        self.edges = edges.into_iter().map(Option::unwrap_or_default).collect();
    }
}

/// A move of a conjunction under construction: guard, targets, and the acceptance sets of
/// the until states whose own chosen move left them (bit `j` for until state `u_j`).
type PartialMove = (Cube, StateSet, u64);

/// The moves of a conjunction of VWAA states: the product of their moves, each remembering
/// which until states it lets go. Pruning after every factor is safe because a move that is
/// implied (weaker guard, fewer targets, at least the same until states let go) stays
/// implied whatever the remaining factors add.
fn conjunction_moves(v: &Vwaa, slot: &[Option<usize>], e: StateSet) -> Vec<PartialMove> {
    let mut acc: Vec<PartialMove> = vec![(Cube::TRUE, StateSet::EMPTY, 0)];
    for q in e.iter() {
        let mut next = Vec::with_capacity(acc.len() * v.delta[q].len());
        for &(g, t, f) in &acc {
            for &(h, u) in &v.delta[q] {
                let Some(gh) = g.and(h) else { continue };
                let left = match slot[q] {
                    Some(j) if !u.contains(q) => 1u64 << j,
                    _ => 0,
                };
                next.push((gh, t.union(u), f | left));
            }
        }
        acc = prune_partial(next);
        if acc.is_empty() {
            break;
        }
    }
    acc
}

fn prune_partial(mut moves: Vec<PartialMove>) -> Vec<PartialMove> {
    moves.sort();
    moves.dedup();
    let keep: Vec<bool> = (0..moves.len())
        .map(|i| {
            let (g, e, f) = moves[i];
            !moves
                .iter()
                .enumerate()
                .any(|(j, &(h, t, k))| j != i && g.implies(h) && t.is_subset(e) && f & k == f)
        })
        .collect();
    moves
        .into_iter()
        .zip(keep)
        .filter_map(|(m, k)| k.then_some(m))
        .collect()
}

/// The edge is in set `j` (until state `u_j`) when `u_j` is not a target, or `u_j` was a
/// source state whose chosen move left it (the run's `u_j` branch ended; a fresh `u_j` may
/// start). This is the edge-wise form of Gastin–Oddoux's condition; it accepts a subset of
/// their edges and the same language.
fn acceptance(until: &[usize], target: StateSet, fulfilled: u64) -> u64 {
    let mut marks = fulfilled;
    for (j, &u) in until.iter().enumerate() {
        if !target.contains(u) {
            marks |= 1 << j;
        }
    }
    marks
}

/// Drops edges another edge of the same state subsumes: `(α, e', A)` goes when some
/// `(β, e'', B)` has `α ⇒ β`, `e'' ⊆ e'` and `A ⊆ B`.
fn prune_dominated(moves: Vec<(Cube, StateSet, u64, usize)>) -> Vec<TgbaEdge> {
    let mut out: Vec<TgbaEdge> = Vec::new();
    for (i, &(g, e, a, id)) in moves.iter().enumerate() {
        let dominated = moves.iter().enumerate().any(|(j, &(h, f, b, _))| {
            j != i
                && g.implies(h)
                && f.is_subset(e)
                && a & b == a
                && ((g, e, a) != (h, f, b) || j < i)
        });
        if !dominated {
            out.push(TgbaEdge {
                guard: g,
                target: id,
                marks: a,
            });
        }
    }
    out.sort();
    out.dedup();
    out
}
