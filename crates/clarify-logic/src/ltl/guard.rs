//! Edge guards: conjunctions of literals (cubes) over a fixed, indexed set of atomic
//! propositions. Letters that occur in practice are few (one per map node), so guards are
//! evaluated on concrete letters and no BDDs are needed.

use serde::{Deserialize, Serialize};
use thiserror::Error;

use super::word::Letter;

/// Guards are bitmasks, so a formula may mention at most this many propositions.
pub const MAX_PROPS: usize = 64;

/// Why an automaton could not be built.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum AutomatonError {
    /// The formula mentions more propositions than a guard can hold.
    #[error(
        "the formula mentions {0} propositions; at most {MAX_PROPS} are supported, split the task"
    )]
    TooManyProps(usize),
    /// An intermediate automaton outgrew a fixed limit.
    #[error("the formula needs more than {limit} {what}; simplify or split the task")]
    TooLarge {
        /// What overflowed.
        what: &'static str,
        /// The limit.
        limit: usize,
    },
}

/// The atomic propositions of an automaton, in index order.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Alphabet {
    props: Vec<String>,
}

impl Alphabet {
    /// An alphabet over these propositions (at most [`MAX_PROPS`]).
    pub fn new(props: Vec<String>) -> Result<Self, AutomatonError> {
        if props.len() > MAX_PROPS {
            return Err(AutomatonError::TooManyProps(props.len()));
        }
        Ok(Alphabet { props })
    }

    /// The propositions, index order.
    pub fn props(&self) -> &[String] {
        &self.props
    }

    /// Index of a proposition, if it is in the alphabet.
    pub fn index(&self, prop: &str) -> Option<usize> {
        self.props.iter().position(|p| p == prop)
    }

    /// A letter as a bitmask; propositions outside the alphabet are irrelevant and dropped.
    pub fn mask(&self, letter: &Letter) -> u64 {
        letter
            .iter()
            .filter_map(|p| self.index(p))
            .fold(0, |m, i| m | (1 << i))
    }

    /// A bitmask as a letter.
    pub fn letter(&self, mask: u64) -> Letter {
        self.props
            .iter()
            .enumerate()
            .filter(|(i, _)| mask >> i & 1 == 1)
            .map(|(_, p)| p.clone())
            .collect()
    }

    /// Every letter over the alphabet, as bitmasks (2^n of them).
    pub fn all_masks(&self) -> impl Iterator<Item = u64> {
        0..(1u64 << self.props.len())
    }
}

/// A conjunction of literals: `pos` must be true, `neg` must be false.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct Cube {
    /// Propositions that must hold.
    pub pos: u64,
    /// Propositions that must not hold.
    pub neg: u64,
}

impl Cube {
    /// The guard `true`.
    pub const TRUE: Cube = Cube { pos: 0, neg: 0 };

    /// The literal `p_i`.
    pub fn pos(i: usize) -> Cube {
        Cube {
            pos: 1 << i,
            neg: 0,
        }
    }

    /// The literal `¬p_i`.
    pub fn neg(i: usize) -> Cube {
        Cube {
            pos: 0,
            neg: 1 << i,
        }
    }

    /// Conjunction; `None` when contradictory.
    pub fn and(self, other: Cube) -> Option<Cube> {
        let c = Cube {
            pos: self.pos | other.pos,
            neg: self.neg | other.neg,
        };
        (c.pos & c.neg == 0).then_some(c)
    }

    /// True when every letter satisfying `self` satisfies `other`.
    pub fn implies(self, other: Cube) -> bool {
        self.pos & other.pos == other.pos && self.neg & other.neg == other.neg
    }

    /// True when the letter (bitmask) satisfies the cube.
    pub fn admits(self, letter: u64) -> bool {
        letter & self.pos == self.pos && letter & self.neg == 0
    }

    /// The cube in HOA syntax over proposition indices (`0&!1`, `t`).
    pub fn to_hoa(self) -> String {
        self.render(|i| i.to_string(), "t", "&", "!")
    }

    /// The cube in readable syntax over proposition names (`a & !b`, `true`).
    pub fn to_text(self, alphabet: &Alphabet) -> String {
        self.render(|i| alphabet.props[i].clone(), "true", " & ", "!")
    }

    fn render(self, name: impl Fn(usize) -> String, top: &str, and: &str, not: &str) -> String {
        let mut parts = Vec::new();
        for i in 0..MAX_PROPS {
            if self.pos >> i & 1 == 1 {
                parts.push(name(i));
            } else if self.neg >> i & 1 == 1 {
                parts.push(format!("{not}{}", name(i)));
            }
        }
        if parts.is_empty() {
            top.into()
        } else {
            parts.join(and)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn contradictory_cubes_do_not_conjoin() {
        assert_eq!(Cube::pos(0).and(Cube::neg(0)), None);
        let c = Cube::pos(0).and(Cube::neg(1)).expect("consistent");
        assert!(c.admits(0b01) && !c.admits(0b11) && !c.admits(0b00));
        assert!(c.implies(Cube::pos(0)) && !Cube::pos(0).implies(c));
        assert_eq!(c.to_hoa(), "0&!1");
    }

    #[test]
    fn letters_outside_the_alphabet_are_dropped_from_masks() {
        let a = Alphabet::new(vec!["a".into(), "b".into()]).expect("small");
        let l: Letter = ["b".to_string(), "z".to_string()].into_iter().collect();
        assert_eq!(a.mask(&l), 0b10);
        assert_eq!(a.letter(0b10), ["b".to_string()].into_iter().collect());
    }
}
