//! The very weak alternating automaton of an NNF formula (Gastin–Oddoux, CAV'01, §2):
//! one state per temporal subformula that can be pending, transitions as sets of
//! (cube, conjunction of successor states), and co-Büchi acceptance on the `U`/`F` states.

use std::collections::HashMap;

use super::guard::Cube;
use super::nnf::Nnf;

/// The most VWAA states a translation may use (the width of [`StateSet`]).
pub const MAX_VWAA_STATES: usize = 256;

/// A set of VWAA states: a conjunction of pending obligations.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Default)]
pub struct StateSet([u64; 4]);

impl StateSet {
    /// The empty conjunction (`true`).
    pub const EMPTY: StateSet = StateSet([0; 4]);

    /// The set holding one state.
    pub fn single(i: usize) -> Self {
        let mut s = StateSet::EMPTY;
        s.0[i / 64] |= 1 << (i % 64);
        s
    }

    /// Union.
    pub fn union(self, o: StateSet) -> Self {
        StateSet(std::array::from_fn(|k| self.0[k] | o.0[k]))
    }

    /// True when `self ⊆ o`.
    pub fn is_subset(self, o: StateSet) -> bool {
        (0..4).all(|k| self.0[k] & !o.0[k] == 0)
    }

    /// True when state `i` is in the set.
    pub fn contains(self, i: usize) -> bool {
        self.0[i / 64] >> (i % 64) & 1 == 1
    }

    /// The states, ascending.
    pub fn iter(self) -> impl Iterator<Item = usize> {
        (0..4).flat_map(move |k| {
            let mut word = self.0[k];
            std::iter::from_fn(move || {
                (word != 0).then(|| {
                    let bit = word.trailing_zeros() as usize;
                    word &= word - 1;
                    k * 64 + bit
                })
            })
        })
    }
}

/// One alternating transition: on letters satisfying `guard`, go to all of `targets`.
pub type Move = (Cube, StateSet);

/// The VWAA: states are NNF subformulas; `delta[q]` lists the moves of state `q`.
#[derive(Debug, Clone)]
pub struct Vwaa {
    /// The formula each state stands for.
    pub states: Vec<Nnf>,
    /// Moves of each state.
    pub delta: Vec<Vec<Move>>,
    /// Whether each state is a co-Büchi (`U`/`F`) state that must not be stayed in forever.
    pub is_until: Vec<bool>,
    /// The initial conjunctions (a disjunction of them).
    pub initial: Vec<StateSet>,
}

/// The VWAA needs more states than [`StateSet`] can hold.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TooManyStates;

impl Vwaa {
    /// Builds the automaton of `f`, exploring only the states reachable from `f`.
    pub fn new(f: &Nnf) -> Result<Self, TooManyStates> {
        let mut b = Builder::default();
        let initial = b.bar(f)?;
        let mut next = 0;
        while next < b.states.len() {
            let moves = b.delta_of(&b.states[next].clone())?;
            b.delta.push(moves);
            next += 1;
        }
        let is_until = b
            .states
            .iter()
            .map(|s| matches!(s, Nnf::Until(..) | Nnf::Finally(_)))
            .collect();
        Ok(Vwaa {
            states: b.states,
            delta: b.delta,
            is_until,
            initial,
        })
    }
}

#[derive(Default)]
struct Builder {
    states: Vec<Nnf>,
    index: HashMap<Nnf, usize>,
    delta: Vec<Vec<Move>>,
}

impl Builder {
    fn state(&mut self, f: &Nnf) -> Result<usize, TooManyStates> {
        if let Some(&i) = self.index.get(f) {
            return Ok(i);
        }
        if self.states.len() == MAX_VWAA_STATES {
            return Err(TooManyStates);
        }
        self.states.push(f.clone());
        self.index.insert(f.clone(), self.states.len() - 1);
        Ok(self.states.len() - 1)
    }

    /// `f` as a disjunction of conjunctions of states (Gastin–Oddoux's f̄).
    fn bar(&mut self, f: &Nnf) -> Result<Vec<StateSet>, TooManyStates> {
        Ok(match f {
            Nnf::True => vec![StateSet::EMPTY],
            Nnf::False => vec![],
            Nnf::And(xs) => {
                let mut acc = vec![StateSet::EMPTY];
                for x in xs {
                    let bx = self.bar(x)?;
                    acc = prune_sets(
                        acc.iter()
                            .flat_map(|a| bx.iter().map(move |b| a.union(*b)))
                            .collect(),
                    );
                }
                acc
            }
            Nnf::Or(xs) => {
                let mut acc = Vec::new();
                for x in xs {
                    acc.extend(self.bar(x)?);
                }
                prune_sets(acc)
            }
            other => vec![StateSet::single(self.state(other)?)],
        })
    }

    /// The moves of formula `f` (its one-step unfolding).
    fn delta_of(&mut self, f: &Nnf) -> Result<Vec<Move>, TooManyStates> {
        let own = |b: &mut Self| -> Result<Vec<Move>, TooManyStates> {
            Ok(vec![(Cube::TRUE, StateSet::single(b.state(f)?))])
        };
        Ok(match f {
            Nnf::True => vec![(Cube::TRUE, StateSet::EMPTY)],
            Nnf::False => vec![],
            Nnf::Lit(i, true) => vec![(Cube::pos(*i), StateSet::EMPTY)],
            Nnf::Lit(i, false) => vec![(Cube::neg(*i), StateSet::EMPTY)],
            Nnf::And(xs) => {
                let mut acc = vec![(Cube::TRUE, StateSet::EMPTY)];
                for x in xs {
                    let dx = self.delta_of(x)?;
                    acc = product(&acc, &dx);
                }
                acc
            }
            Nnf::Or(xs) => {
                let mut acc = Vec::new();
                for x in xs {
                    acc.extend(self.delta_of(x)?);
                }
                prune_moves(acc)
            }
            Nnf::Next(a) | Nnf::WeakNext(a) => {
                self.bar(a)?.into_iter().map(|e| (Cube::TRUE, e)).collect()
            }
            Nnf::Until(a, b) => {
                let mut moves = self.delta_of(b)?;
                let da = self.delta_of(a)?;
                moves.extend(product(&da, &own(self)?));
                prune_moves(moves)
            }
            Nnf::Finally(a) => {
                let mut moves = self.delta_of(a)?;
                moves.extend(own(self)?);
                prune_moves(moves)
            }
            Nnf::Release(a, b) => {
                let db = self.delta_of(b)?;
                let mut stay = self.delta_of(a)?;
                stay.extend(own(self)?);
                product(&db, &prune_moves(stay))
            }
            Nnf::Globally(a) => {
                let da = self.delta_of(a)?;
                product(&da, &own(self)?)
            }
        })
    }
}

/// The conjunction of two move sets of one state, with implied moves pruned.
pub fn product(a: &[Move], b: &[Move]) -> Vec<Move> {
    prune_moves(product_raw(a, b))
}

/// The conjunction of two move sets: pairwise guard conjunction and target union.
fn product_raw(a: &[Move], b: &[Move]) -> Vec<Move> {
    let mut out = Vec::with_capacity(a.len() * b.len());
    for (ga, ea) in a {
        for (gb, eb) in b {
            if let Some(g) = ga.and(*gb) {
                out.push((g, ea.union(*eb)));
            }
        }
    }
    out.sort();
    out.dedup();
    out
}

/// Drops moves implied by another: `(α, e)` goes when some `(β, e')` has `α ⇒ β`, `e' ⊆ e`.
pub fn prune_moves(mut moves: Vec<Move>) -> Vec<Move> {
    moves.sort();
    moves.dedup();
    let keep: Vec<bool> = (0..moves.len())
        .map(|i| {
            let (g, e) = moves[i];
            !moves
                .iter()
                .enumerate()
                .any(|(j, &(h, f))| j != i && g.implies(h) && f.is_subset(e) && (g, e) != (h, f))
        })
        .collect();
    moves
        .into_iter()
        .zip(keep)
        .filter_map(|(m, k)| k.then_some(m))
        .collect()
}

fn prune_sets(mut sets: Vec<StateSet>) -> Vec<StateSet> {
    sets.sort();
    sets.dedup();
    let keep: Vec<bool> = sets
        .iter()
        .map(|s| !sets.iter().any(|o| o != s && o.is_subset(*s)))
        .collect();
    sets.into_iter()
        .zip(keep)
        .filter_map(|(s, k)| k.then_some(s))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::super::guard::Alphabet;
    use super::super::nnf::{Semantics, to_nnf};
    use super::super::parser::parse;
    use super::*;

    fn vwaa(text: &str) -> Vwaa {
        let f = parse(text).expect("formula");
        let a = Alphabet::new(f.props()).expect("alphabet");
        Vwaa::new(&to_nnf(&f, &a, Semantics::Infinite)).expect("small")
    }

    #[test]
    fn until_has_a_goal_move_and_a_waiting_move() {
        let v = vwaa("a U b");
        assert_eq!(v.states.len(), 1);
        assert!(v.is_until[0]);
        let mut moves = v.delta[0].clone();
        moves.sort();
        assert_eq!(
            moves,
            vec![
                (Cube::pos(0), StateSet::single(0)),
                (Cube::pos(1), StateSet::EMPTY),
            ]
        );
    }

    #[test]
    fn conjunctions_start_in_several_states_at_once() {
        let v = vwaa("F a & F b");
        assert_eq!(
            v.initial,
            vec![StateSet::single(0).union(StateSet::single(1))]
        );
    }
}
