//! Graph algorithms the automata share: strongly connected components (iterative Tarjan),
//! backward reachability, and the coarsest partition stable under a state signature (used to
//! merge equivalent states and to minimise DFAs).

use std::collections::HashMap;
use std::hash::Hash;

/// Strongly connected components of a graph.
#[derive(Debug, Clone)]
pub struct Scc {
    /// Component of each node.
    pub component: Vec<usize>,
    /// Number of components.
    pub count: usize,
}

/// Tarjan's algorithm without recursion, so deep automata cannot overflow the stack.
pub fn tarjan(succ: &[Vec<usize>]) -> Scc {
    let n = succ.len();
    let mut index = vec![usize::MAX; n];
    let mut low = vec![0; n];
    let mut on_stack = vec![false; n];
    let mut component = vec![usize::MAX; n];
    let mut stack = Vec::new();
    let mut count = 0;
    let mut counter = 0;
    for root in 0..n {
        if index[root] != usize::MAX {
            continue;
        }
        let mut work: Vec<(usize, usize)> = vec![(root, 0)];
        index[root] = counter;
        low[root] = counter;
        counter += 1;
        stack.push(root);
        on_stack[root] = true;
        while let Some(top) = work.last_mut() {
            let v = top.0;
            if top.1 < succ[v].len() {
                let w = succ[v][top.1];
                top.1 += 1;
                if index[w] == usize::MAX {
                    index[w] = counter;
                    low[w] = counter;
                    counter += 1;
                    stack.push(w);
                    on_stack[w] = true;
                    work.push((w, 0));
                } else if on_stack[w] {
                    low[v] = low[v].min(index[w]);
                }
            } else {
                work.pop();
                if let Some(&(parent, _)) = work.last() {
                    low[parent] = low[parent].min(low[v]);
                }
                if low[v] == index[v] {
                    while let Some(w) = stack.pop() {
                        on_stack[w] = false;
                        component[w] = count;
                        if w == v {
                            break;
                        }
                    }
                    count += 1;
                }
            }
        }
    }
    Scc { component, count }
}

/// Nodes from which some node satisfying `target` is reachable (targets included).
pub fn can_reach(succ: &[Vec<usize>], target: impl Fn(usize) -> bool) -> Vec<bool> {
    let n = succ.len();
    let mut pred = vec![Vec::new(); n];
    for (v, ws) in succ.iter().enumerate() {
        for &w in ws {
            pred[w].push(v);
        }
    }
    let mut seen: Vec<bool> = (0..n).map(&target).collect();
    let mut queue: Vec<usize> = (0..n).filter(|&v| seen[v]).collect();
    while let Some(w) = queue.pop() {
        for &v in &pred[w] {
            if !seen[v] {
                seen[v] = true;
                queue.push(v);
            }
        }
    }
    seen
}

/// Nodes reachable from `start`.
pub fn reachable(succ: &[Vec<usize>], start: &[usize]) -> Vec<bool> {
    let mut seen = vec![false; succ.len()];
    let mut queue = Vec::new();
    for &s in start {
        if !seen[s] {
            seen[s] = true;
            queue.push(s);
        }
    }
    while let Some(v) = queue.pop() {
        for &w in &succ[v] {
            if !seen[w] {
                seen[w] = true;
                queue.push(w);
            }
        }
    }
    seen
}

/// The coarsest partition of `0..n` in which two nodes share a class only if their signatures
/// (computed from the current classes) are equal; starts from one class and refines until
/// stable (Moore's algorithm). Classes are numbered by first member.
pub fn coarsest_partition<S: Hash + Eq>(
    n: usize,
    signature: impl Fn(usize, &[usize]) -> S,
) -> Vec<usize> {
    let mut class = vec![0; n];
    let mut count = usize::from(n > 0);
    loop {
        let mut ids: HashMap<(usize, S), usize> = HashMap::new();
        let next: Vec<usize> = (0..n)
            .map(|q| {
                let key = (class[q], signature(q, &class));
                let len = ids.len();
                *ids.entry(key).or_insert(len)
            })
            .collect();
        let new_count = ids.len();
        class = next;
        if new_count == count {
            return class;
        }
        count = new_count;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tarjan_separates_a_cycle_from_its_tail() {
        let succ = vec![vec![1], vec![2], vec![1], vec![]];
        let scc = tarjan(&succ);
        assert_eq!(scc.count, 3);
        assert_eq!(scc.component[1], scc.component[2]);
        assert_ne!(scc.component[0], scc.component[1]);
    }

    #[test]
    fn partition_refinement_merges_nodes_with_equal_futures() {
        // 0 → 1 → 3, 0 → 2 → 3; nodes 1 and 2 look alike.
        let succ = [vec![1, 2], vec![3], vec![3], vec![]];
        let class = coarsest_partition(4, |q, c| {
            let mut s: Vec<usize> = succ[q].iter().map(|&w| c[w]).collect();
            s.sort();
            s.dedup();
            s
        });
        assert_eq!(class[1], class[2]);
        assert_ne!(class[0], class[3]);
        assert_ne!(class[0], class[1]);
    }
}
