//! The City planner (DESIGN §5): the product of the task's automaton with the map's
//! transition system, searched by Dijkstra on edge length.
//!
//! * **Co-safe tasks** (visit, ordered visit, …): the LTLf DFA; one Dijkstra from the start to
//!   any product state with an accepting DFA state gives the shortest finite path. Its word is
//!   a good prefix, so stopping there (the `stay` self-loop) also satisfies the LTL reading.
//! * **ω-tasks** (patrolling, avoidance forever, …): the Büchi automaton; one multi-source
//!   Dijkstra gives the shortest prefix to every accepting product state f, then one Dijkstra
//!   per f, inside f's SCC, the shortest cycle through f; the lasso minimising
//!   prefix + cycle wins (f visited in order of prefix length, stopping once the prefix alone
//!   is no better than the best lasso).
//!
//! Grounding hypotheses change only labels, so formulas are *lifted* before translation
//! (propositions renamed `p0, p1, …` in first-occurrence order) and each lifted formula is
//! translated once and cached. A proposition `at(X)` reads the label `X`. Every plan is checked
//! with clarify-logic's direct semantics before it is returned.

use std::cmp::Ordering;
use std::collections::{BinaryHeap, HashMap};
use std::sync::{Arc, Mutex};
use std::time::Instant;

use clarify_logic::Spec;
use clarify_logic::ltl::graph::tarjan;
use clarify_logic::ltl::{
    Buchi, Dfa, DfaMode, FiniteWord, LabelledGraph, Lasso, Letter, Ltl, holds_on_finite,
    holds_on_lasso,
};
use clarify_scene::{Scene, TransitionSystem};

use crate::planner::{GraphPath, Plan, PlanError, PlanOptions, Planner, SolverStats, Trajectory};

/// Most propositions for which the DFA is built over the full alphabet (and cached).
const FULL_ALPHABET_PROPS: usize = 8;

/// The automaton × transition-system planner, with a cache of lifted-formula translations
/// shared by its clones.
#[derive(Debug, Clone, Default)]
pub struct AutomatonPlanner {
    cache: Arc<Mutex<HashMap<String, Arc<Translation>>>>,
}

/// The automata of one lifted formula.
#[derive(Debug)]
struct Translation {
    /// The LTLf DFA over the full alphabet, for co-safe formulas with few propositions.
    dfa: Option<Dfa>,
    /// The Büchi automaton, for every other formula.
    buchi: Option<Buchi>,
}

/// A formula with propositions renamed `p0, p1, …`, and the original names in that order.
struct Lifted {
    formula: Ltl,
    originals: Vec<String>,
}

impl AutomatonPlanner {
    /// A planner with an empty translation cache.
    pub fn new() -> Self {
        Self::default()
    }

    /// Number of lifted formulas translated so far.
    pub fn cached_translations(&self) -> usize {
        self.cache.lock().map_or(0, |c| c.len())
    }

    /// The translation of a lifted formula, from the cache when present.
    fn translation(&self, lifted: &Lifted) -> Result<(Arc<Translation>, bool), PlanError> {
        let key = lifted.formula.to_string();
        if let Some(t) = self.cache.lock().ok().and_then(|c| c.get(&key).cloned()) {
            return Ok((t, true));
        }
        let f = &lifted.formula;
        let co_safe = f.is_syntactically_co_safe();
        let translation = if co_safe && lifted.originals.len() <= FULL_ALPHABET_PROPS {
            let dfa = Dfa::new(f, DfaMode::Ltlf).map_err(|e| PlanError::BadSpec(e.to_string()))?;
            Translation {
                dfa: Some(dfa),
                buchi: None,
            }
        } else if co_safe {
            // Too many propositions for a cached full-alphabet DFA: built per map below.
            Translation {
                dfa: None,
                buchi: None,
            }
        } else {
            let ba = Buchi::from_ltl(f).map_err(|e| PlanError::BadSpec(e.to_string()))?;
            Translation {
                dfa: None,
                buchi: Some(ba),
            }
        };
        let t = Arc::new(translation);
        if let Ok(mut c) = self.cache.lock() {
            c.insert(key, Arc::clone(&t));
        }
        Ok((t, false))
    }

    /// Plans `formula` on a transition system; the core of [`Planner::plan`].
    pub fn plan_on(
        &self,
        ts: &TransitionSystem,
        formula: &Ltl,
    ) -> Result<(GraphPath, SolverStats), PlanError> {
        ts.validate().map_err(PlanError::BadSpec)?;
        let lifted = lift(formula);
        check_props_exist(ts, &lifted.originals)?;
        let map = MapView::new(ts, &lifted.originals);
        let (translation, cache_hit) = self.translation(&lifted)?;
        let mut stats = SolverStats {
            starts: 1,
            ..SolverStats::default()
        };
        stats
            .counters
            .insert("cache_hit".into(), f64::from(u8::from(cache_hit)));
        let path = if let Some(ba) = &translation.buchi {
            stats.status = "buchi_lasso".into();
            stats
                .counters
                .insert("automaton_states".into(), ba.num_states() as f64);
            map.lasso_search(ba, &mut stats)
        } else {
            let built;
            let dfa = match &translation.dfa {
                Some(d) => d,
                None => {
                    built = Dfa::over_letters(&lifted.formula, &map.letters, DfaMode::Ltlf)
                        .map_err(|e| PlanError::BadSpec(e.to_string()))?;
                    &built
                }
            };
            stats.status = "dfa_reach".into();
            stats
                .counters
                .insert("automaton_states".into(), dfa.num_states() as f64);
            map.finite_search(dfa, &mut stats)
        };
        let path = path.ok_or_else(|| PlanError::Infeasible {
            reason: format!("automaton: no path in the map satisfies {formula}"),
            best_robustness: None,
        })?;
        let graph_path = map.graph_path(ts, &path);
        if !satisfies(formula, &graph_path) {
            return Err(PlanError::Solver(format!(
                "automaton: the path found does not satisfy {formula} under the direct semantics"
            )));
        }
        Ok((graph_path, stats))
    }
}

impl Planner for AutomatonPlanner {
    fn name(&self) -> &'static str {
        "automaton"
    }

    fn plan(&self, scene: &Scene, spec: &Spec, _options: &PlanOptions) -> Result<Plan, PlanError> {
        let started = Instant::now();
        let Spec::Ltl(formula) = spec else {
            return Err(PlanError::Unsupported(
                "the automaton planner takes LTL specs; write the City task in LTL".into(),
            ));
        };
        let Some(ts) = &scene.graph else {
            return Err(PlanError::Unsupported(format!(
                "scene `{}` has no transition system; the automaton planner needs a graph domain",
                scene.name
            )));
        };
        let (path, stats) = self.plan_on(ts, formula)?;
        // The verifier reads the map's labels, which are bare landmark ids.
        let bare = Spec::Ltl(without_at(formula));
        Plan::verified(
            self.name(),
            scene,
            &bare,
            Trajectory::Graph(path),
            stats,
            started,
        )
    }
}

/// The label a proposition reads: `at(X)` reads `X`.
fn label_of(prop: &str) -> &str {
    prop.strip_prefix("at(")
        .and_then(|r| r.strip_suffix(')'))
        .unwrap_or(prop)
}

/// The formula with every `at(X)` written as the bare label `X`.
fn without_at(f: &Ltl) -> Ltl {
    match f {
        Ltl::Prop(p) => Ltl::prop(label_of(p)),
        other => other.map_children(without_at),
    }
}

fn lift(f: &Ltl) -> Lifted {
    let originals = f.props();
    fn rename(f: &Ltl, originals: &[String]) -> Ltl {
        match f {
            Ltl::Prop(p) => {
                let i = originals.iter().position(|o| o == p).unwrap_or(0);
                Ltl::prop(format!("p{i}"))
            }
            other => other.map_children(|c| rename(c, originals)),
        }
    }
    Lifted {
        formula: rename(f, &originals),
        originals,
    }
}

fn check_props_exist(ts: &TransitionSystem, props: &[String]) -> Result<(), PlanError> {
    for p in props {
        let label = label_of(p);
        if !ts.labels.iter().flatten().any(|l| l == label) {
            return Err(PlanError::BadSpec(format!(
                "proposition `{p}` names no landmark of the map; use a landmark id such as `{}`",
                ts.labels
                    .iter()
                    .flatten()
                    .next()
                    .map_or("cafe_2", String::as_str)
            )));
        }
    }
    Ok(())
}

/// True when the path's word satisfies the formula: LTLf for a finite path, LTL for a lasso.
fn satisfies(formula: &Ltl, path: &GraphPath) -> bool {
    let letters: Vec<Letter> = path
        .word
        .iter()
        .map(|l| l.iter().cloned().collect())
        .collect();
    match path.cycle_start {
        None => FiniteWord::new(letters).is_ok_and(|w| holds_on_finite(formula, &w)),
        Some(c) => {
            let cycle = letters[c.min(letters.len())..].to_vec();
            let prefix = letters[..c.min(letters.len())].to_vec();
            Lasso::new(prefix, cycle).is_ok_and(|w| holds_on_lasso(formula, &w))
        }
    }
}

/// A path found in the product: graph nodes, and where its cycle starts (ω-tasks).
struct NodePath {
    nodes: Vec<usize>,
    cycle_start: Option<usize>,
    length: f64,
}

/// The map as the search sees it: weighted adjacency and lifted letters per node.
struct MapView<'a> {
    adjacency: Vec<Vec<(usize, f64)>>,
    /// Lifted letter (`p_i` true where the i-th original proposition's label is at the node).
    letters: Vec<Letter>,
    /// The same letters as bitmasks over `p0…pk`.
    masks: Vec<u64>,
    /// The original proposition names, for the returned word.
    originals: &'a [String],
    start: usize,
}

impl<'a> MapView<'a> {
    fn new(ts: &TransitionSystem, originals: &'a [String]) -> Self {
        let mut letters = Vec::with_capacity(ts.nodes.len());
        let mut masks = Vec::with_capacity(ts.nodes.len());
        for labels in &ts.labels {
            let mut letter = Letter::new();
            let mut mask = 0u64;
            for (i, p) in originals.iter().enumerate() {
                if labels.iter().any(|l| l == label_of(p)) {
                    letter.insert(format!("p{i}"));
                    mask |= 1 << i.min(63);
                }
            }
            letters.push(letter);
            masks.push(mask);
        }
        MapView {
            adjacency: ts.adjacency(),
            letters,
            masks,
            originals,
            start: ts.start,
        }
    }

    /// The letter the returned word shows at a node: its labels plus every formula
    /// proposition (in the formula's own spelling, e.g. `at(X)`) true there.
    fn shown_letter(&self, ts: &TransitionSystem, node: usize) -> Vec<String> {
        let mut letter: Vec<String> = ts.labels[node].clone();
        for (i, p) in self.originals.iter().enumerate() {
            if self.masks[node] >> i & 1 == 1 && !letter.contains(p) {
                letter.push(p.clone());
            }
        }
        letter.sort();
        letter
    }

    fn graph_path(&self, ts: &TransitionSystem, path: &NodePath) -> GraphPath {
        GraphPath {
            nodes: path.nodes.clone(),
            names: path.nodes.iter().map(|&n| ts.nodes[n].clone()).collect(),
            word: path
                .nodes
                .iter()
                .map(|&n| self.shown_letter(ts, n))
                .collect(),
            cycle_start: path.cycle_start,
            length: path.length,
        }
    }

    /// Shortest finite path whose word the DFA accepts.
    fn finite_search(&self, dfa: &Dfa, stats: &mut SolverStats) -> Option<NodePath> {
        let q0 = dfa.step(dfa.initial, &self.letters[self.start])?;
        let mut dist: HashMap<(usize, usize), f64> = HashMap::from([((self.start, q0), 0.0)]);
        let mut parent: HashMap<(usize, usize), (usize, usize)> = HashMap::new();
        let mut heap = BinaryHeap::from([Entry(0.0, (self.start, q0))]);
        let mut pops = 0u64;
        while let Some(Entry(d, (s, q))) = heap.pop() {
            pops += 1;
            if d > dist.get(&(s, q)).copied().unwrap_or(f64::INFINITY) {
                continue;
            }
            if dfa.accepting[q] {
                stats.iterations = pops;
                stats
                    .counters
                    .insert("product_states".into(), dist.len() as f64);
                let mut nodes = vec![s];
                let mut at = (s, q);
                while let Some(&p) = parent.get(&at) {
                    nodes.push(p.0);
                    at = p;
                }
                nodes.reverse();
                return Some(NodePath {
                    nodes,
                    cycle_start: None,
                    length: d,
                });
            }
            for &(t, w) in &self.adjacency[s] {
                let Some(r) = dfa.step(q, &self.letters[t]) else {
                    continue;
                };
                let nd = d + w;
                if nd < dist.get(&(t, r)).copied().unwrap_or(f64::INFINITY) {
                    dist.insert((t, r), nd);
                    parent.insert((t, r), (s, q));
                    heap.push(Entry(nd, (t, r)));
                }
            }
        }
        stats.iterations = pops;
        stats
            .counters
            .insert("product_states".into(), dist.len() as f64);
        None
    }

    /// Shortest accepting lasso (prefix + one pass of the cycle) in the Büchi product.
    fn lasso_search(&self, ba: &Buchi, stats: &mut SolverStats) -> Option<NodePath> {
        let graph = LabelledGraph {
            labels: self.letters.clone(),
            successors: self
                .adjacency
                .iter()
                .map(|a| a.iter().map(|&(t, _)| t).collect())
                .collect(),
            start: self.start,
        };
        let product = ba.product(&graph);
        let n = product.states.len();
        stats.counters.insert("product_states".into(), n as f64);
        let weight = |v: usize, u: usize| -> f64 {
            let (a, b) = (product.states[v].0, product.states[u].0);
            self.adjacency[a]
                .iter()
                .filter(|&&(t, _)| t == b)
                .map(|&(_, w)| w)
                .fold(f64::INFINITY, f64::min)
        };
        let succ: Vec<Vec<(usize, f64)>> = (0..n)
            .map(|v| {
                product.successors[v]
                    .iter()
                    .map(|&u| (u, weight(v, u)))
                    .collect()
            })
            .collect();
        let sources: Vec<(usize, f64)> = product.initial.iter().map(|&v| (v, 0.0)).collect();
        let (dist, parent) = dijkstra(&succ, &sources, |_| true);
        let mut pred: Vec<Vec<(usize, f64)>> = vec![Vec::new(); n];
        for (v, out) in succ.iter().enumerate() {
            for &(u, w) in out {
                pred[u].push((v, w));
            }
        }
        let scc = tarjan(&product.successors);
        let finals: Vec<usize> = (0..n)
            .filter(|&v| product.accepting[v] && dist[v].is_finite())
            .collect();
        stats.iterations = finals.len() as u64;
        let mut best: Option<(f64, Vec<usize>, Vec<usize>)> = None;
        for f in finals {
            let Some((cost, prefix, cycle)) =
                best_lasso_through(f, &succ, &pred, &scc.component, &dist, &parent)
            else {
                continue;
            };
            if best.as_ref().is_none_or(|(c, _, _)| cost < *c) {
                best = Some((cost, prefix, cycle));
            }
        }
        let (total, prefix, cycle) = best?;
        let mut nodes: Vec<usize> = prefix.iter().map(|&v| product.states[v].0).collect();
        let cycle_start = nodes.len();
        nodes.extend(cycle.iter().map(|&v| product.states[v].0));
        Some(NodePath {
            nodes,
            cycle_start: Some(cycle_start),
            length: total,
        })
    }
}

/// The cheapest lasso whose cycle passes through the accepting state `f`: over every entry
/// state `v` of f's SCC, prefix d(v) plus the cycle v → f → v (for v = f, the shortest
/// non-empty cycle through f). Returns (cost, prefix states ending at v, cycle states after
/// v ending at v).
fn best_lasso_through(
    f: usize,
    succ: &[Vec<(usize, f64)>],
    pred: &[Vec<(usize, f64)>],
    component: &[usize],
    dist: &[f64],
    parent: &[Option<usize>],
) -> Option<(f64, Vec<usize>, Vec<usize>)> {
    let comp = component[f];
    let inside = |u: usize| component[u] == comp;
    let (to_v, from_f) = dijkstra(succ, &[(f, 0.0)], inside);
    let (to_f, toward_f) = dijkstra(pred, &[(f, 0.0)], inside);
    // The shortest non-empty cycle through f: one step to a successor u, then back to f.
    let back = succ[f]
        .iter()
        .filter(|&&(u, _)| inside(u) && to_f[u].is_finite())
        .map(|&(u, w)| (w + to_f[u], u))
        .min_by(|a, b| a.0.total_cmp(&b.0));
    let mut best: Option<(f64, usize)> = back.map(|(c, _)| (dist[f] + c, f));
    for v in 0..succ.len() {
        if v == f || !inside(v) || !dist[v].is_finite() || !to_f[v].is_finite() {
            continue;
        }
        let cost = dist[v] + to_v[v] + to_f[v];
        if best.is_none_or(|(c, _)| cost < c) {
            best = Some((cost, v));
        }
    }
    let (cost, v) = best?;
    // Path v → f along the reverse tree (`toward_f[x]` is x's next state toward f).
    let follow = |mut x: usize| {
        let mut out = Vec::new();
        while x != f {
            let next = toward_f[x]?;
            out.push(next);
            x = next;
        }
        Some(out)
    };
    let mut prefix = walk_back(parent, v);
    prefix.push(v);
    let cycle = if v == f {
        let (_, u) = back?;
        let mut c = vec![u];
        c.extend(follow(u)?);
        c
    } else {
        let mut c = follow(v)?;
        c.extend(walk_back(&from_f, v).into_iter().skip(1));
        c.push(v);
        c
    };
    Some((cost, prefix, cycle))
}

/// The states on the Dijkstra tree path from a source to `v`, `v` excluded (parents form a
/// tree, so the walk ends at a source).
fn walk_back(parent: &[Option<usize>], v: usize) -> Vec<usize> {
    let mut out = Vec::new();
    let mut at = v;
    while let Some(p) = parent[at] {
        out.push(p);
        at = p;
    }
    out.reverse();
    out
}

/// Dijkstra from weighted sources over states passing `allowed`; distances and parents.
/// A source keeps no parent, so a cycle search seeded with f's successors ends back at f.
fn dijkstra(
    succ: &[Vec<(usize, f64)>],
    sources: &[(usize, f64)],
    allowed: impl Fn(usize) -> bool,
) -> (Vec<f64>, Vec<Option<usize>>) {
    let n = succ.len();
    let mut dist = vec![f64::INFINITY; n];
    let mut parent = vec![None; n];
    let mut heap = BinaryHeap::new();
    for &(s, d) in sources {
        if d < dist[s] {
            dist[s] = d;
            heap.push(Entry(d, s));
        }
    }
    while let Some(Entry(d, v)) = heap.pop() {
        if d > dist[v] {
            continue;
        }
        for &(u, w) in &succ[v] {
            if !allowed(u) {
                continue;
            }
            let nd = d + w;
            if nd < dist[u] {
                dist[u] = nd;
                parent[u] = Some(v);
                heap.push(Entry(nd, u));
            }
        }
    }
    (dist, parent)
}

/// A min-heap entry ordered by distance.
#[derive(Debug, Clone, Copy)]
struct Entry<T>(f64, T);

impl<T> PartialEq for Entry<T> {
    fn eq(&self, other: &Self) -> bool {
        self.0.total_cmp(&other.0) == Ordering::Equal
    }
}

impl<T> Eq for Entry<T> {}

impl<T> PartialOrd for Entry<T> {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

impl<T> Ord for Entry<T> {
    fn cmp(&self, other: &Self) -> Ordering {
        other.0.total_cmp(&self.0)
    }
}

#[cfg(test)]
mod tests {
    use clarify_logic::ltl::parse;

    use super::*;

    /// A map from named nodes (`""` = unlabelled), undirected edges, and a start; every node
    /// gets its `stay` self-loop as the City maps do.
    fn map(labels: &[&str], edges: &[(usize, usize, f64)], start: usize) -> TransitionSystem {
        let n = labels.len();
        let mut all: Vec<(usize, usize, f64)> = edges.to_vec();
        all.extend((0..n).map(|i| (i, i, 0.0)));
        TransitionSystem {
            nodes: (0..n)
                .map(|i| {
                    if labels[i].is_empty() {
                        format!("junction_{i}")
                    } else {
                        labels[i].to_string()
                    }
                })
                .collect(),
            positions: (0..n).map(|i| [i as f64, 0.0]).collect(),
            edges: all,
            start,
            labels: labels
                .iter()
                .map(|l| {
                    if l.is_empty() {
                        vec![]
                    } else {
                        vec![l.to_string()]
                    }
                })
                .collect(),
        }
    }

    fn plan(ts: &TransitionSystem, f: &str) -> GraphPath {
        AutomatonPlanner::new()
            .plan_on(ts, &parse(f).expect("formula"))
            .expect("plans")
            .0
    }

    /// start ─1─ a ─1─ b, and start ─5─ b.
    fn triangle() -> TransitionSystem {
        map(&["", "a", "b"], &[(0, 1, 1.0), (1, 2, 1.0), (0, 2, 5.0)], 0)
    }

    #[test]
    fn visiting_two_landmarks_takes_the_shortest_tour() {
        let p = plan(&triangle(), "F a & F b");
        assert_eq!(p.nodes, vec![0, 1, 2]);
        assert_eq!(p.length, 2.0);
        assert_eq!(p.cycle_start, None);
        assert_eq!(
            p.word,
            vec![vec![], vec!["a".to_string()], vec!["b".to_string()]]
        );
    }

    #[test]
    fn a_sequence_goes_back_when_the_order_demands_it() {
        let p = plan(&triangle(), "F (b & F a)");
        assert_eq!(p.nodes, vec![0, 1, 2, 1]);
        assert_eq!(p.length, 3.0);
    }

    /// start ─1─ bank ─1─ cafe, and start ─3─ junction ─3─ cafe.
    fn detour() -> TransitionSystem {
        map(
            &["", "bank", "cafe", ""],
            &[(0, 1, 1.0), (1, 2, 1.0), (0, 3, 3.0), (3, 2, 3.0)],
            0,
        )
    }

    #[test]
    fn avoidance_forces_the_detour_for_finite_and_infinite_tasks() {
        let finite = plan(&detour(), "!bank U cafe");
        assert_eq!(finite.nodes, vec![0, 3, 2]);
        assert_eq!(finite.length, 6.0);
        let forever = plan(&detour(), "F cafe & G !bank");
        assert_eq!(forever.length, 6.0);
        assert!(!forever.nodes.contains(&1), "{:?}", forever.nodes);
        let c = forever.cycle_start.expect("an ω-task gets a lasso");
        assert!(forever.nodes[c..].iter().all(|&n| n != 1));
    }

    #[test]
    fn patrolling_returns_the_cheapest_lasso() {
        // start ─1─ a ─2─ b, start ─10─ b: prefix start→a (1), cycle a→b→a (4).
        let ts = map(
            &["", "a", "b"],
            &[(0, 1, 1.0), (1, 2, 2.0), (0, 2, 10.0)],
            0,
        );
        let p = plan(&ts, "G F a & G F b");
        assert_eq!(p.length, 5.0);
        let c = p.cycle_start.expect("lasso");
        let cycle: Vec<usize> = p.nodes[c..].to_vec();
        assert!(cycle.contains(&1) && cycle.contains(&2), "{:?}", p.nodes);
        assert!(satisfies(&parse("G F a & G F b").expect("formula"), &p));
    }

    #[test]
    fn at_propositions_read_the_landmark_labels() {
        let p = plan(&triangle(), "F at(b)");
        assert_eq!(p.nodes, vec![0, 1, 2]);
        assert!(p.word[2].contains(&"at(b)".to_string()));
    }

    #[test]
    fn groundings_of_one_lifted_formula_share_a_translation() {
        let planner = AutomatonPlanner::new();
        let ts = triangle();
        let (_, first) = planner
            .plan_on(&ts, &parse("F a & G !b").expect("formula"))
            .expect("plans");
        let (_, second) = planner
            .plan_on(&ts, &parse("F b & G !a").expect("formula"))
            .expect("plans");
        assert_eq!(planner.cached_translations(), 1);
        assert_eq!(first.counters["cache_hit"], 0.0);
        assert_eq!(second.counters["cache_hit"], 1.0);
    }

    #[test]
    fn an_unsatisfiable_task_is_infeasible_and_an_unknown_landmark_a_bad_spec() {
        let planner = AutomatonPlanner::new();
        let ts = triangle();
        let r = planner.plan_on(&ts, &parse("F a & G !a").expect("formula"));
        assert!(matches!(r, Err(PlanError::Infeasible { .. })), "{r:?}");
        let r = planner.plan_on(&ts, &parse("F museum").expect("formula"));
        assert!(
            matches!(r, Err(PlanError::BadSpec(ref m)) if m.contains("museum")),
            "{r:?}"
        );
    }

    #[test]
    fn every_city_map_plans_visit_order_patrol_and_avoid_tasks() {
        let planner = AutomatonPlanner::new();
        for name in clarify_scene::city::map_names() {
            let scene = clarify_scene::city::load(name).expect("shipped map loads");
            let ts = scene
                .graph
                .as_ref()
                .expect("a city has a transition system");
            let ids: Vec<&String> = ts.labels.iter().flatten().take(3).collect();
            let (a, b, c) = (ids[0], ids[1], ids[2]);
            for task in [
                format!("F {a} & F at({b})"),
                format!("(!{b} U {a}) & (!{c} U {b}) & F {c}"),
                format!("G F {a} & G F {b}"),
                format!("F {a} & G !{c}"),
            ] {
                let spec = Spec::Ltl(parse(&task).expect("formula"));
                let plan = planner
                    .plan(&scene, &spec, &PlanOptions::default())
                    .unwrap_or_else(|e| panic!("{name}: {task}: {e}"));
                assert_eq!(plan.robustness, f64::INFINITY, "{name}: {task}");
            }
        }
        assert_eq!(
            planner.cached_translations(),
            4,
            "one translation per lifted task"
        );
    }

    #[test]
    fn a_start_label_counts_as_the_first_letter() {
        let ts = map(&["a", "b"], &[(0, 1, 1.0)], 0);
        let p = plan(&ts, "a & F b");
        assert_eq!(p.nodes, vec![0, 1]);
        let r = AutomatonPlanner::new().plan_on(&ts, &parse("b").expect("formula"));
        assert!(matches!(r, Err(PlanError::Infeasible { .. })), "{r:?}");
    }
}
