//! State-based Büchi automata from LTL: NNF → VWAA → TGBA → degeneralised BA (with a level
//! counter that resets on SCC changes and collapses in SCCs where every edge accepts), then
//! dead-state removal and merging of equal states. Also emptiness, lasso acceptance and the
//! product with a labelled graph.

use std::collections::VecDeque;

use super::ast::Ltl;
use super::graph;
use super::guard::{Alphabet, AutomatonError, Cube};
use super::nnf::{Semantics, to_nnf};
use super::tgba::Tgba;
use super::vwaa::{MAX_VWAA_STATES, Vwaa};
use super::word::{Lasso, Letter};

/// A Büchi edge: on letters satisfying `guard`, move to `target`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct BuchiEdge {
    /// Letters that enable it.
    pub guard: Cube,
    /// Target state.
    pub target: usize,
}

/// A state-based Büchi automaton: a run is accepting when it visits accepting states
/// infinitely often.
#[derive(Debug, Clone, PartialEq)]
pub struct Buchi {
    /// The propositions the guards range over.
    pub alphabet: Alphabet,
    /// The initial state.
    pub initial: usize,
    /// Whether each state is accepting.
    pub accepting: Vec<bool>,
    /// Outgoing edges of each state.
    pub edges: Vec<Vec<BuchiEdge>>,
}

impl Buchi {
    /// The Büchi automaton of `f` over the propositions of `f`.
    pub fn from_ltl(f: &Ltl) -> Result<Buchi, AutomatonError> {
        let alphabet = Alphabet::new(f.props())?;
        let nnf = to_nnf(f, &alphabet, Semantics::Infinite);
        let vwaa = Vwaa::new(&nnf).map_err(|_| AutomatonError::TooLarge {
            what: "very weak alternating automaton states",
            limit: MAX_VWAA_STATES,
        })?;
        let tgba = Tgba::from_vwaa(&vwaa).map_err(|_| AutomatonError::TooLarge {
            what: "acceptance sets (until subformulas)",
            limit: 64,
        })?;
        let mut ba = degeneralise(&tgba, alphabet);
        ba.simplify();
        Ok(ba)
    }

    /// Number of states.
    pub fn num_states(&self) -> usize {
        self.edges.len()
    }

    /// Number of edges.
    pub fn num_edges(&self) -> usize {
        self.edges.iter().map(Vec::len).sum()
    }

    /// States reachable from `q` by reading `letter`.
    pub fn successors<'a>(&'a self, q: usize, letter: &Letter) -> impl Iterator<Item = usize> + 'a {
        let mask = self.alphabet.mask(letter);
        self.successors_mask(q, mask)
    }

    /// States reachable from `q` by reading the letter with bitmask `mask`.
    pub fn successors_mask(&self, q: usize, mask: u64) -> impl Iterator<Item = usize> + '_ {
        self.edges[q]
            .iter()
            .filter(move |e| e.guard.admits(mask))
            .map(|e| e.target)
    }

    /// True when the automaton accepts the lasso word.
    pub fn accepts(&self, word: &Lasso) -> bool {
        let positions = LabelledGraph {
            labels: (0..word.len()).map(|i| word.letter(i).clone()).collect(),
            successors: (0..word.len()).map(|i| vec![word.successor(i)]).collect(),
            start: 0,
        };
        self.product(&positions).has_accepting_lasso()
    }

    /// True when no word is accepted.
    pub fn is_empty(&self) -> bool {
        self.accepting_word().is_none()
    }

    /// Some accepted lasso word, or `None` when the language is empty.
    pub fn accepting_word(&self) -> Option<Lasso> {
        let succ = self.successor_lists();
        let scc = graph::tarjan(&succ);
        let cyclic = cyclic_components(&succ, &scc);
        let reach = graph::reachable(&succ, &[self.initial]);
        let f = (0..self.num_states())
            .find(|&q| reach[q] && self.accepting[q] && cyclic[scc.component[q]])?;
        let prefix = self.path(self.initial, |q| q == f, |_| true)?;
        let stem = self.path_by_edge(f, f, |q| scc.component[q] == scc.component[f])?;
        let letters = |path: &[BuchiEdge]| -> Vec<Letter> {
            path.iter()
                .map(|e| self.alphabet.letter(e.guard.pos))
                .collect()
        };
        Lasso::new(letters(&prefix), letters(&stem)).ok()
    }

    /// Shortest edge path from `from` to a state satisfying `goal` (possibly empty).
    fn path(
        &self,
        from: usize,
        goal: impl Fn(usize) -> bool,
        allowed: impl Fn(usize) -> bool,
    ) -> Option<Vec<BuchiEdge>> {
        if goal(from) {
            return Some(Vec::new());
        }
        self.bfs(from, goal, allowed)
    }

    /// Shortest non-empty edge path from `from` back to `to`.
    fn path_by_edge(
        &self,
        from: usize,
        to: usize,
        allowed: impl Fn(usize) -> bool,
    ) -> Option<Vec<BuchiEdge>> {
        self.bfs(from, |q| q == to, allowed)
    }

    fn bfs(
        &self,
        from: usize,
        goal: impl Fn(usize) -> bool,
        allowed: impl Fn(usize) -> bool,
    ) -> Option<Vec<BuchiEdge>> {
        let mut parent: Vec<Option<(usize, BuchiEdge)>> = vec![None; self.num_states()];
        let mut queue = VecDeque::from([from]);
        let mut seen = vec![false; self.num_states()];
        seen[from] = true;
        while let Some(q) = queue.pop_front() {
            for e in &self.edges[q] {
                if !allowed(e.target) {
                    continue;
                }
                if goal(e.target) {
                    let mut path = vec![*e];
                    let mut at = q;
                    while at != from {
                        let (p, pe) = parent[at]?;
                        path.push(pe);
                        at = p;
                    }
                    path.reverse();
                    return Some(path);
                }
                if !seen[e.target] {
                    seen[e.target] = true;
                    parent[e.target] = Some((q, *e));
                    queue.push_back(e.target);
                }
            }
        }
        None
    }

    fn successor_lists(&self) -> Vec<Vec<usize>> {
        self.edges
            .iter()
            .map(|es| es.iter().map(|e| e.target).collect())
            .collect()
    }

    /// The synchronous product with a labelled graph (the automaton reads each node's label,
    /// the start node's included, DESIGN §4 of the City notes).
    pub fn product(&self, g: &LabelledGraph) -> Product {
        let masks: Vec<u64> = g.labels.iter().map(|l| self.alphabet.mask(l)).collect();
        let mut index = std::collections::HashMap::new();
        let mut states = Vec::new();
        let mut queue = VecDeque::new();
        let mut initial = Vec::new();
        let mut intern =
            |s: (usize, usize), states: &mut Vec<(usize, usize)>, queue: &mut VecDeque<usize>| {
                *index.entry(s).or_insert_with(|| {
                    states.push(s);
                    queue.push_back(states.len() - 1);
                    states.len() - 1
                })
            };
        for q in self.successors_mask(self.initial, masks[g.start]) {
            let id = intern((g.start, q), &mut states, &mut queue);
            if !initial.contains(&id) {
                initial.push(id);
            }
        }
        let mut successors: Vec<Vec<usize>> = Vec::new();
        while let Some(id) = queue.pop_front() {
            let (s, q) = states[id];
            let mut out = Vec::new();
            for &t in &g.successors[s] {
                for r in self.successors_mask(q, masks[t]) {
                    out.push(intern((t, r), &mut states, &mut queue));
                }
            }
            out.sort_unstable();
            out.dedup();
            // States are dequeued in creation order, so `id == successors.len()`.
            successors.push(out);
        }
        let accepting = states.iter().map(|&(_, q)| self.accepting[q]).collect();
        Product {
            states,
            successors,
            accepting,
            initial,
        }
    }

    /// Removes states with no accepting future, merges states with equal futures, and drops
    /// edges whose guard another edge to the same target already covers.
    pub fn simplify(&mut self) {
        self.remove_dead();
        let class = graph::coarsest_partition(self.num_states(), |q, class| {
            let mut sig: Vec<(Cube, usize)> = self.edges[q]
                .iter()
                .map(|e| (e.guard, class[e.target]))
                .collect();
            sig.sort();
            sig.dedup();
            (self.accepting[q], sig)
        });
        let count = class.iter().max().map_or(0, |m| m + 1);
        let mut edges = vec![Vec::new(); count];
        let mut accepting = vec![false; count];
        let mut filled = vec![false; count];
        for q in 0..self.num_states() {
            let c = class[q];
            if !filled[c] {
                filled[c] = true;
                accepting[c] = self.accepting[q];
                edges[c] = prune_covered(
                    self.edges[q]
                        .iter()
                        .map(|e| BuchiEdge {
                            guard: e.guard,
                            target: class[e.target],
                        })
                        .collect(),
                );
            }
        }
        self.initial = class[self.initial];
        self.edges = edges;
        self.accepting = accepting;
        self.remove_dead();
    }

    fn remove_dead(&mut self) {
        let succ = self.successor_lists();
        let scc = graph::tarjan(&succ);
        let cyclic = cyclic_components(&succ, &scc);
        let mut good_comp = vec![false; scc.count];
        for q in 0..self.num_states() {
            if self.accepting[q] && cyclic[scc.component[q]] {
                good_comp[scc.component[q]] = true;
            }
        }
        let live = graph::can_reach(&succ, |q| good_comp[scc.component[q]]);
        let reach = graph::reachable(&succ, &[self.initial]);
        let keep: Vec<bool> = (0..self.num_states())
            .map(|q| q == self.initial || (live[q] && reach[q]))
            .collect();
        let mut map = vec![usize::MAX; keep.len()];
        let mut n = 0;
        for q in 0..keep.len() {
            if keep[q] {
                map[q] = n;
                n += 1;
            }
        }
        let mut edges = Vec::with_capacity(n);
        let mut accepting = Vec::with_capacity(n);
        for q in 0..keep.len() {
            if !keep[q] {
                continue;
            }
            accepting.push(self.accepting[q] && live[q]);
            edges.push(
                self.edges[q]
                    .iter()
                    .filter(|e| keep[e.target] && live[e.target])
                    .map(|e| BuchiEdge {
                        guard: e.guard,
                        target: map[e.target],
                    })
                    .collect(),
            );
        }
        self.initial = map[self.initial];
        self.edges = edges;
        self.accepting = accepting;
    }
}

/// Components that contain a cycle (an internal edge, self-loops included).
fn cyclic_components(succ: &[Vec<usize>], scc: &graph::Scc) -> Vec<bool> {
    let mut cyclic = vec![false; scc.count];
    for (v, ws) in succ.iter().enumerate() {
        for &w in ws {
            if scc.component[v] == scc.component[w] {
                cyclic[scc.component[v]] = true;
            }
        }
    }
    cyclic
}

/// Drops an edge when another edge to the same target has a weaker guard.
fn prune_covered(mut edges: Vec<BuchiEdge>) -> Vec<BuchiEdge> {
    edges.sort();
    edges.dedup();
    let keep: Vec<bool> = edges
        .iter()
        .map(|e| {
            !edges
                .iter()
                .any(|o| o != e && o.target == e.target && e.guard.implies(o.guard))
        })
        .collect();
    edges
        .into_iter()
        .zip(keep)
        .filter_map(|(e, k)| k.then_some(e))
        .collect()
}

/// Degeneralisation with a level counter: level `k` (all sets seen) is the accepting copy.
/// Entering another SCC resets the level, since only the SCC a run ends in matters; in SCCs
/// whose every internal edge carries all marks the level is pinned to `k`.
fn degeneralise(t: &Tgba, alphabet: Alphabet) -> Buchi {
    let k = t.num_sets;
    let succ: Vec<Vec<usize>> = t
        .edges
        .iter()
        .map(|es| es.iter().map(|e| e.target).collect())
        .collect();
    let scc = graph::tarjan(&succ);
    let mut full = vec![true; scc.count];
    for (q, es) in t.edges.iter().enumerate() {
        for e in es {
            if scc.component[e.target] == scc.component[q] && e.marks != t.all_marks() {
                full[scc.component[q]] = false;
            }
        }
    }
    let entry_level = |q: usize| if full[scc.component[q]] { k } else { 0 };
    let mut index = std::collections::HashMap::new();
    let mut keys: Vec<(usize, usize)> = vec![(t.initial, entry_level(t.initial))];
    index.insert(keys[0], 0);
    let mut edges: Vec<Vec<BuchiEdge>> = Vec::new();
    let mut next = 0;
    while next < keys.len() {
        let (q, level) = keys[next];
        let mut out = Vec::new();
        for e in &t.edges[q] {
            let target_level = if scc.component[e.target] != scc.component[q] {
                entry_level(e.target)
            } else if full[scc.component[q]] {
                k
            } else {
                let mut j = if level == k { 0 } else { level };
                while j < k && e.marks >> j & 1 == 1 {
                    j += 1;
                }
                j
            };
            let key = (e.target, target_level);
            let len = keys.len();
            let id = *index.entry(key).or_insert(len);
            if id == len {
                keys.push(key);
            }
            out.push(BuchiEdge {
                guard: e.guard,
                target: id,
            });
        }
        edges.push(out);
        next += 1;
    }
    Buchi {
        alphabet,
        initial: 0,
        accepting: keys.iter().map(|&(_, l)| l == k).collect(),
        edges,
    }
}

/// A graph whose nodes carry letters, e.g. a map's transition system or a lasso's positions.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LabelledGraph {
    /// The letter (true propositions) of each node.
    pub labels: Vec<Letter>,
    /// Successors of each node.
    pub successors: Vec<Vec<usize>>,
    /// The start node.
    pub start: usize,
}

/// The product of a Büchi automaton with a labelled graph, restricted to reachable states.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Product {
    /// Each product state as (graph node, automaton state after reading the node's label).
    pub states: Vec<(usize, usize)>,
    /// Successors of each product state.
    pub successors: Vec<Vec<usize>>,
    /// Whether each product state is accepting.
    pub accepting: Vec<bool>,
    /// Initial product states (all at the start node).
    pub initial: Vec<usize>,
}

impl Product {
    /// True when some path from an initial state reaches an accepting state on a cycle.
    pub fn has_accepting_lasso(&self) -> bool {
        let scc = graph::tarjan(&self.successors);
        let cyclic = cyclic_components(&self.successors, &scc);
        (0..self.states.len()).any(|v| self.accepting[v] && cyclic[scc.component[v]])
    }
}
