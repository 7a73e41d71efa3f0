//! Deterministic finite automata by formula progression, for finite and co-safe tasks.
//!
//! A state is the obligation left on the rest of the word, kept as a canonical DNF over the
//! formula's temporal subformulas (absorption-minimal, so the state space is finite); reading
//! a letter σ progresses it: `δ(φ, σ) = prog(φ, σ)`. Two acceptance modes:
//! * [`DfaMode::Ltlf`]: finite words under LTLf; accept when the obligation holds on the empty
//!   rest. Two markers make the end of the word visible: `alive` (from a strong `X`: the word
//!   must go on) and `end` (from a weak `X`: the word may stop here).
//! * [`DfaMode::GoodPrefix`]: infinite-word semantics; accept when the obligation is `true`,
//!   i.e. the word read so far is a good prefix: every continuation satisfies the formula.
//!
//! The result is minimised (Moore), so over the full alphabet its size is the minimal size.

use std::collections::{BTreeSet, HashMap};

use super::ast::Ltl;
use super::graph;
use super::guard::{Alphabet, AutomatonError, Cube};
use super::nnf::{Nnf, Semantics, to_nnf};
use super::word::{FiniteWord, Letter};

/// Over the full alphabet a DFA has 2^n letters per state; beyond this many propositions
/// give the letters explicitly with [`Dfa::over_letters`].
pub const MAX_FULL_ALPHABET_PROPS: usize = 12;

/// The most progression states explored before giving up.
pub const MAX_DFA_STATES: usize = 100_000;

/// What the accepting states mean.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DfaMode {
    /// The finite word read so far satisfies the formula under LTLf.
    Ltlf,
    /// Every infinite continuation of the word read so far satisfies the formula.
    GoodPrefix,
}

/// A complete DFA over an explicit list of letters.
#[derive(Debug, Clone, PartialEq)]
pub struct Dfa {
    /// The propositions of the formula.
    pub alphabet: Alphabet,
    /// The letters (bitmasks over `alphabet`) the DFA reads, in column order of `next`.
    pub letters: Vec<u64>,
    /// The initial state.
    pub initial: usize,
    /// Whether each state is accepting.
    pub accepting: Vec<bool>,
    /// `next[q][k]`: the state after reading `letters[k]` in state `q`.
    pub next: Vec<Vec<usize>>,
    /// What acceptance means.
    pub mode: DfaMode,
    column: HashMap<u64, usize>,
}

impl Dfa {
    /// The minimal DFA of `f` over all 2^n letters of its propositions.
    pub fn new(f: &Ltl, mode: DfaMode) -> Result<Dfa, AutomatonError> {
        let props = f.props();
        if props.len() > MAX_FULL_ALPHABET_PROPS {
            return Err(AutomatonError::TooLarge {
                what: "propositions for a full-alphabet DFA (give the letters explicitly)",
                limit: MAX_FULL_ALPHABET_PROPS,
            });
        }
        let alphabet = Alphabet::new(props)?;
        let letters: Vec<u64> = alphabet.all_masks().collect();
        Self::build(f, alphabet, letters, mode)
    }

    /// The minimal DFA of `f` restricted to the given letters (e.g. the labels of a map);
    /// reading any other letter is undefined ([`Dfa::step`] returns `None`).
    pub fn over_letters(f: &Ltl, letters: &[Letter], mode: DfaMode) -> Result<Dfa, AutomatonError> {
        let alphabet = Alphabet::new(f.props())?;
        let masks: BTreeSet<u64> = letters.iter().map(|l| alphabet.mask(l)).collect();
        Self::build(f, alphabet, masks.into_iter().collect(), mode)
    }

    fn build(
        f: &Ltl,
        alphabet: Alphabet,
        letters: Vec<u64>,
        mode: DfaMode,
    ) -> Result<Dfa, AutomatonError> {
        let semantics = match mode {
            DfaMode::Ltlf => Semantics::Finite,
            DfaMode::GoodPrefix => Semantics::Infinite,
        };
        let mut p = Progression::new(semantics);
        let nnf = to_nnf(f, &alphabet, semantics);
        // LTLf words are non-empty, so the initial state's own verdict (the empty word) is
        // never asked for; leaving it to the end-of-word convention, as MONA does, lets it
        // merge with equal states and gives the minimal sizes MONA reports.
        let start = p.dnf(&nnf);
        let mut ids: HashMap<Dnf, usize> = HashMap::from([(start.clone(), 0)]);
        let mut states = vec![start];
        let mut next: Vec<Vec<usize>> = Vec::new();
        let mut q = 0;
        while q < states.len() {
            let mut row = Vec::with_capacity(letters.len());
            for &mask in &letters {
                let target = p.step(&states[q].clone(), mask);
                let len = states.len();
                let id = *ids.entry(target.clone()).or_insert(len);
                if id == len {
                    if len == MAX_DFA_STATES {
                        return Err(AutomatonError::TooLarge {
                            what: "DFA states",
                            limit: MAX_DFA_STATES,
                        });
                    }
                    states.push(target);
                }
                row.push(id);
            }
            next.push(row);
            q += 1;
        }
        let accepting: Vec<bool> = states
            .iter()
            .map(|s| match mode {
                DfaMode::Ltlf => p.accepts_empty(s),
                DfaMode::GoodPrefix => s == &vec![Vec::<u32>::new()],
            })
            .collect();
        Ok(minimise(alphabet, letters, accepting, next, mode))
    }

    /// Number of states.
    pub fn num_states(&self) -> usize {
        self.next.len()
    }

    /// The state after reading `letter` in `q`; `None` when the DFA does not read that letter.
    pub fn step(&self, q: usize, letter: &Letter) -> Option<usize> {
        self.step_mask(q, self.alphabet.mask(letter))
    }

    /// [`Dfa::step`] on a letter bitmask.
    pub fn step_mask(&self, q: usize, mask: u64) -> Option<usize> {
        self.column.get(&mask).map(|&k| self.next[q][k])
    }

    /// True when the DFA accepts the finite word.
    pub fn accepts(&self, word: &FiniteWord) -> bool {
        let mut q = self.initial;
        for l in word.letters() {
            match self.step(q, l) {
                Some(r) => q = r,
                None => return false,
            }
        }
        self.accepting[q]
    }

    /// The edges of state `q` grouped by target, each guard a small cover of its letters.
    pub fn guarded_edges(&self, q: usize) -> Vec<(Cube, usize)> {
        let mut by_target: Vec<(usize, Vec<u64>)> = Vec::new();
        for (k, &t) in self.next[q].iter().enumerate() {
            match by_target.iter_mut().find(|(x, _)| *x == t) {
                Some((_, ms)) => ms.push(self.letters[k]),
                None => by_target.push((t, vec![self.letters[k]])),
            }
        }
        let full = self.letters.len() == 1usize << self.alphabet.props().len();
        let n = self.alphabet.props().len();
        let mut out = Vec::new();
        for (t, masks) in by_target {
            let cubes = if full {
                cover(&masks, n)
            } else {
                masks.iter().map(|&m| minterm(m, n)).collect()
            };
            out.extend(cubes.into_iter().map(|c| (c, t)));
        }
        out
    }
}

fn minimise(
    alphabet: Alphabet,
    letters: Vec<u64>,
    accepting: Vec<bool>,
    next: Vec<Vec<usize>>,
    mode: DfaMode,
) -> Dfa {
    let class = graph::coarsest_partition(next.len(), |q, class| {
        (
            accepting[q],
            next[q].iter().map(|&t| class[t]).collect::<Vec<_>>(),
        )
    });
    let count = class.iter().max().map_or(0, |m| m + 1);
    let mut new_next = vec![Vec::new(); count];
    let mut new_acc = vec![false; count];
    for q in 0..next.len() {
        let c = class[q];
        if new_next[c].is_empty() {
            new_next[c] = next[q].iter().map(|&t| class[t]).collect();
            new_acc[c] = accepting[q];
        }
    }
    let column = letters.iter().enumerate().map(|(k, &m)| (m, k)).collect();
    Dfa {
        alphabet,
        letters,
        initial: class[0],
        accepting: new_acc,
        next: new_next,
        mode,
        column,
    }
}

fn minterm(mask: u64, n: usize) -> Cube {
    let all = if n == 64 { u64::MAX } else { (1u64 << n) - 1 };
    Cube {
        pos: mask,
        neg: all & !mask,
    }
}

/// A cover of a set of letters by disjoint cubes: Shannon expansion on the propositions in
/// order, emitting a cube as soon as a branch holds all or none of its letters.
fn cover(masks: &[u64], n: usize) -> Vec<Cube> {
    fn split(masks: &[u64], var: usize, n: usize, cube: Cube, out: &mut Vec<Cube>) {
        if masks.is_empty() {
            return;
        }
        if masks.len() == 1usize << (n - var) {
            out.push(cube);
            return;
        }
        let (hi, lo): (Vec<u64>, Vec<u64>) = masks.iter().partition(|&&m| m >> var & 1 == 1);
        let with = |c: Cube, other: Cube| c.and(other).unwrap_or(c);
        split(&lo, var + 1, n, with(cube, Cube::neg(var)), out);
        split(&hi, var + 1, n, with(cube, Cube::pos(var)), out);
    }
    let mut unique: Vec<u64> = masks.to_vec();
    unique.sort_unstable();
    unique.dedup();
    let mut out = Vec::new();
    split(&unique, 0, n, Cube::TRUE, &mut out);
    out
}

/// A disjunction of clauses; a clause is a sorted conjunction of atom ids.
type Dnf = Vec<Vec<u32>>;

/// Atom id of "the word goes on" (from a strong next on finite words).
const ALIVE: u32 = 0;
/// Atom id of "the word ends here" (from a weak next on finite words).
const END: u32 = 1;

fn or(a: &Dnf, b: &Dnf) -> Dnf {
    normalise(a.iter().chain(b.iter()).cloned().collect())
}

fn and(a: &Dnf, b: &Dnf) -> Dnf {
    let mut out = Vec::with_capacity(a.len() * b.len());
    for x in a {
        for y in b {
            let mut c: Vec<u32> = x.iter().chain(y.iter()).copied().collect();
            c.sort_unstable();
            c.dedup();
            out.push(c);
        }
    }
    normalise(out)
}

/// Sorts clauses and removes every clause that contains another (absorption).
fn normalise(mut clauses: Dnf) -> Dnf {
    clauses.sort_by(|x, y| x.len().cmp(&y.len()).then(x.cmp(y)));
    clauses.dedup();
    let mut kept: Dnf = Vec::new();
    for c in clauses {
        if !kept.iter().any(|k| is_subset(k, &c)) {
            kept.push(c);
        }
    }
    kept.sort();
    kept
}

fn is_subset(small: &[u32], big: &[u32]) -> bool {
    let mut j = 0;
    for &x in small {
        while j < big.len() && big[j] < x {
            j += 1;
        }
        if j == big.len() || big[j] != x {
            return false;
        }
        j += 1;
    }
    true
}

fn top() -> Dnf {
    vec![Vec::new()]
}

struct Progression {
    semantics: Semantics,
    atoms: Vec<Nnf>,
    ids: HashMap<Nnf, u32>,
    memo: HashMap<(u32, u64), Dnf>,
}

impl Progression {
    fn new(semantics: Semantics) -> Self {
        // Ids 0 and 1 are the `alive`/`end` markers; their slots hold placeholders.
        Progression {
            semantics,
            atoms: vec![Nnf::True, Nnf::False],
            ids: HashMap::new(),
            memo: HashMap::new(),
        }
    }

    fn atom(&mut self, f: &Nnf) -> u32 {
        if let Some(&i) = self.ids.get(f) {
            return i;
        }
        self.atoms.push(f.clone());
        let id = u32::try_from(self.atoms.len() - 1).unwrap_or(u32::MAX);
        self.ids.insert(f.clone(), id);
        id
    }

    fn dnf(&mut self, f: &Nnf) -> Dnf {
        match f {
            Nnf::True => top(),
            Nnf::False => Vec::new(),
            Nnf::And(xs) => xs.iter().fold(top(), |acc, x| {
                let d = self.dnf(x);
                and(&acc, &d)
            }),
            Nnf::Or(xs) => xs.iter().fold(Vec::new(), |acc, x| {
                let d = self.dnf(x);
                or(&acc, &d)
            }),
            other => vec![vec![self.atom(other)]],
        }
    }

    /// `prog(f, σ)` for a formula with boolean structure.
    fn prog(&mut self, f: &Nnf, mask: u64) -> Dnf {
        match f {
            Nnf::True => top(),
            Nnf::False => Vec::new(),
            Nnf::And(xs) => xs.iter().fold(top(), |acc, x| {
                let d = self.prog(x, mask);
                and(&acc, &d)
            }),
            Nnf::Or(xs) => xs.iter().fold(Vec::new(), |acc, x| {
                let d = self.prog(x, mask);
                or(&acc, &d)
            }),
            other => {
                let id = self.atom(other);
                self.prog_atom(id, mask)
            }
        }
    }

    fn prog_atom(&mut self, id: u32, mask: u64) -> Dnf {
        if id == ALIVE {
            return top();
        }
        if id == END {
            return Vec::new();
        }
        if let Some(d) = self.memo.get(&(id, mask)) {
            return d.clone();
        }
        let f = self.atoms[id as usize].clone();
        let own = vec![vec![id]];
        let d = match &f {
            Nnf::Lit(i, pol) => {
                if (mask >> i & 1 == 1) == *pol {
                    top()
                } else {
                    Vec::new()
                }
            }
            Nnf::Next(a) => {
                let d = self.dnf(a);
                match self.semantics {
                    Semantics::Finite => and(&vec![vec![ALIVE]], &d),
                    Semantics::Infinite => d,
                }
            }
            Nnf::WeakNext(a) => {
                let d = self.dnf(a);
                or(&d, &vec![vec![END]])
            }
            Nnf::Finally(a) => {
                let d = self.prog(a, mask);
                or(&d, &own)
            }
            Nnf::Globally(a) => {
                let d = self.prog(a, mask);
                and(&d, &own)
            }
            Nnf::Until(a, b) => {
                let (pa, pb) = (self.prog(a, mask), self.prog(b, mask));
                or(&pb, &and(&pa, &own))
            }
            Nnf::Release(a, b) => {
                let (pa, pb) = (self.prog(a, mask), self.prog(b, mask));
                and(&pb, &or(&pa, &own))
            }
            Nnf::True | Nnf::False | Nnf::And(_) | Nnf::Or(_) => self.prog(&f, mask),
        };
        self.memo.insert((id, mask), d.clone());
        d
    }

    fn step(&mut self, state: &Dnf, mask: u64) -> Dnf {
        let mut out = Vec::new();
        for clause in state {
            let mut c = top();
            for &a in clause {
                let d = self.prog_atom(a, mask);
                c = and(&c, &d);
                if c.is_empty() {
                    break;
                }
            }
            out = or(&out, &c);
        }
        out
    }

    /// Whether the obligation holds on the empty rest of a finite word.
    fn accepts_empty(&self, state: &Dnf) -> bool {
        state.iter().any(|clause| {
            clause.iter().all(|&a| {
                a == END
                    || a != ALIVE
                        && matches!(
                            self.atoms[a as usize],
                            Nnf::Globally(_) | Nnf::Release(..) | Nnf::WeakNext(_)
                        )
            })
        })
    }
}

#[cfg(test)]
mod tests {
    use super::super::parser::parse;
    use super::super::word::parse_letters;
    use super::*;

    fn dfa(text: &str, mode: DfaMode) -> Dfa {
        Dfa::new(&parse(text).expect("formula"), mode).expect("small")
    }

    fn word(w: &str) -> FiniteWord {
        FiniteWord::new(parse_letters(w).expect("word")).expect("non-empty")
    }

    #[test]
    fn visit_dfa_has_two_to_the_n_states() {
        assert_eq!(dfa("F a & F b & F c", DfaMode::Ltlf).num_states(), 8);
    }

    #[test]
    fn sequenced_and_ordered_visit_have_their_minimal_sizes() {
        assert_eq!(dfa("F (a & F (b & F c))", DfaMode::Ltlf).num_states(), 4);
        assert_eq!(
            dfa("(!b U a) & (!c U b) & F c", DfaMode::Ltlf).num_states(),
            5
        );
    }

    #[test]
    fn strong_next_rejects_a_word_that_stops_too_early() {
        let d = dfa("X a", DfaMode::Ltlf);
        assert!(!d.accepts(&word("{a}")));
        assert!(d.accepts(&word("{}{a}")));
        let w = dfa("!X a", DfaMode::Ltlf);
        assert!(w.accepts(&word("{a}")));
        assert!(!w.accepts(&word("{}{a}")));
    }

    #[test]
    fn good_prefix_dfa_accepts_once_the_task_is_done() {
        let d = dfa("F a & F b", DfaMode::GoodPrefix);
        assert!(d.accepts(&word("{a}{}{b}")));
        assert!(!d.accepts(&word("{a}{}")));
        let g = dfa("G a", DfaMode::GoodPrefix);
        assert!(!g.accepts(&word("{a}{a}")));
    }

    #[test]
    fn guards_cover_exactly_the_letters_of_each_edge() {
        let d = dfa("F (a & b)", DfaMode::Ltlf);
        for q in 0..d.num_states() {
            for m in 0..4u64 {
                let targets: Vec<usize> = d
                    .guarded_edges(q)
                    .iter()
                    .filter(|(c, _)| c.admits(m))
                    .map(|&(_, t)| t)
                    .collect();
                assert_eq!(targets, vec![d.next[q][m as usize]]);
            }
        }
    }
}
