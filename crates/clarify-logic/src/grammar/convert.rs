//! Formula ↔ leftmost-derivation production sequence, both directions, for STL and LTL.

use super::{Grammar, GrammarError, Logic, NonTerminal, Rule, Vocabulary};
use crate::Spec;
use crate::ltl::Ltl;
use crate::stl::{Formula, Interval};

/// Relative tolerance for "this bound lies on the time grid".
const GRID_TOL: f64 = 1e-6;

impl Grammar {
    /// The leftmost derivation of a specification, one token per production, without padding.
    pub fn encode(&self, spec: &Spec, vocab: &Vocabulary) -> Result<Vec<usize>, GrammarError> {
        match spec {
            Spec::Stl(f) => self.encode_stl(f, vocab),
            Spec::Ltl(f) => self.encode_ltl(f, vocab),
        }
    }

    /// The leftmost derivation of an STL formula.
    pub fn encode_stl(&self, f: &Formula, vocab: &Vocabulary) -> Result<Vec<usize>, GrammarError> {
        self.expect_logic(Logic::Stl)?;
        let mut out = Vec::new();
        self.push_stl(f, vocab, &mut out)?;
        Ok(out)
    }

    /// The leftmost derivation of an LTL formula.
    pub fn encode_ltl(&self, f: &Ltl, vocab: &Vocabulary) -> Result<Vec<usize>, GrammarError> {
        self.expect_logic(Logic::Ltl)?;
        let mut out = Vec::new();
        self.push_ltl(f, vocab, &mut out)?;
        Ok(out)
    }

    /// The specification a derivation spells; trailing padding is allowed, anything else after
    /// the derivation ends is an error.
    pub fn decode(&self, tokens: &[usize], vocab: &Vocabulary) -> Result<Spec, GrammarError> {
        let mut reader = Reader {
            grammar: self,
            tokens,
            at: 0,
        };
        let spec = match self.logic() {
            Logic::Stl => Spec::Stl(reader.stl(vocab)?),
            Logic::Ltl => Spec::Ltl(reader.ltl(vocab)?),
        };
        reader.finish()?;
        Ok(spec)
    }

    fn expect_logic(&self, got: Logic) -> Result<(), GrammarError> {
        if self.logic() == got {
            Ok(())
        } else {
            Err(GrammarError::WrongLogic {
                grammar: self.name().to_string(),
                expected: self.logic(),
                got,
            })
        }
    }

    fn unsupported(&self, construct: &str) -> GrammarError {
        GrammarError::Unsupported {
            grammar: self.name().to_string(),
            construct: construct.to_string(),
        }
    }

    fn slot_token(&self, slot: usize, prop: String) -> Result<usize, GrammarError> {
        if slot >= self.spec().slots {
            return Err(GrammarError::SlotOutOfRange {
                grammar: self.name().to_string(),
                prop,
                slot,
                slots: self.spec().slots,
            });
        }
        Ok(self.token(Rule::Slot(slot)))
    }

    fn push_stl(
        &self,
        f: &Formula,
        vocab: &Vocabulary,
        out: &mut Vec<usize>,
    ) -> Result<(), GrammarError> {
        match f {
            Formula::Prop(p) => out.push(self.slot_token(vocab.slot_of_prop(p)?, p.key())?),
            Formula::And(parts) | Formula::Or(parts) => {
                if parts.len() < 2 {
                    return Err(
                        self.unsupported("a conjunction or disjunction of fewer than two operands")
                    );
                }
                let rule = if matches!(f, Formula::And(_)) {
                    Rule::And
                } else {
                    Rule::Or
                };
                out.push(self.token(rule));
                self.push_stl(&parts[0], vocab, out)?;
                for (i, part) in parts.iter().enumerate().skip(1) {
                    let more = if i + 1 == parts.len() {
                        Rule::MoreEnd
                    } else {
                        Rule::MoreCont
                    };
                    out.push(self.token(more));
                    self.push_stl(part, vocab, out)?;
                }
            }
            Formula::Not(a) => {
                out.push(self.token(Rule::Not));
                self.push_stl(a, vocab, out)?;
            }
            Formula::Implies(a, b) => {
                out.push(self.token(Rule::Implies));
                self.push_stl(a, vocab, out)?;
                self.push_stl(b, vocab, out)?;
            }
            Formula::Eventually(iv, a) | Formula::Always(iv, a) => {
                let rule = if matches!(f, Formula::Eventually(..)) {
                    Rule::Eventually
                } else {
                    Rule::Always
                };
                out.push(self.token(rule));
                self.push_interval(iv, out)?;
                self.push_stl(a, vocab, out)?;
            }
            Formula::Until(iv, a, b) => {
                out.push(self.token(Rule::Until));
                self.push_interval(iv, out)?;
                self.push_stl(a, vocab, out)?;
                self.push_stl(b, vocab, out)?;
            }
            Formula::True => return Err(self.unsupported("`true`")),
            Formula::False => return Err(self.unsupported("`false`")),
            Formula::Pred(_) => return Err(self.unsupported("a linear predicate over signals")),
            Formula::Iff(..) => return Err(self.unsupported("`<->`")),
            Formula::Next(_) => return Err(self.unsupported("`X` (next)")),
        }
        Ok(())
    }

    fn grid_steps(&self, value: f64) -> Result<usize, GrammarError> {
        let dt = self.spec().dt;
        let off_grid = GrammarError::OffGrid {
            value,
            dt,
            max: self.spec().steps,
        };
        let k = (value / dt).round();
        if k.is_nan() || k < 0.0 || (value - k * dt).abs() > GRID_TOL * value.abs().max(1.0) {
            return Err(off_grid);
        }
        Ok(k as usize)
    }

    fn push_interval(&self, iv: &Interval, out: &mut Vec<usize>) -> Result<(), GrammarError> {
        let max = self.spec().steps;
        let lo = self.grid_steps(iv.lo)?;
        if lo > max {
            return Err(GrammarError::OffGrid {
                value: iv.lo,
                dt: self.spec().dt,
                max,
            });
        }
        if iv.hi == f64::INFINITY {
            out.push(self.token(Rule::From));
            out.push(self.token(Rule::Lo(lo)));
            return Ok(());
        }
        let hi = self.grid_steps(iv.hi)?;
        if hi < lo || hi - lo > max {
            return Err(GrammarError::OffGrid {
                value: iv.hi,
                dt: self.spec().dt,
                max,
            });
        }
        out.push(self.token(Rule::Bounded));
        out.push(self.token(Rule::Lo(lo)));
        out.push(self.token(Rule::Len(hi - lo)));
        Ok(())
    }

    fn push_ltl(
        &self,
        f: &Ltl,
        vocab: &Vocabulary,
        out: &mut Vec<usize>,
    ) -> Result<(), GrammarError> {
        let (rule, kids): (Rule, Vec<&Ltl>) = match f {
            Ltl::Prop(p) => {
                out.push(self.slot_token(vocab.slot_of_key(p)?, p.clone())?);
                return Ok(());
            }
            Ltl::True => return Err(self.unsupported("`true`")),
            Ltl::False => return Err(self.unsupported("`false`")),
            Ltl::Iff(..) => return Err(self.unsupported("`<->`")),
            Ltl::Not(a) => (Rule::Not, vec![a]),
            Ltl::Next(a) => (Rule::Next, vec![a]),
            Ltl::Finally(a) => (Rule::Eventually, vec![a]),
            Ltl::Globally(a) => (Rule::Always, vec![a]),
            Ltl::And(a, b) => (Rule::And, vec![a, b]),
            Ltl::Or(a, b) => (Rule::Or, vec![a, b]),
            Ltl::Implies(a, b) => (Rule::Implies, vec![a, b]),
            Ltl::Until(a, b) => (Rule::Until, vec![a, b]),
            Ltl::Release(a, b) => (Rule::Release, vec![a, b]),
            Ltl::WeakUntil(a, b) => (Rule::WeakUntil, vec![a, b]),
        };
        out.push(self.token(rule));
        for k in kids {
            self.push_ltl(k, vocab, out)?;
        }
        Ok(())
    }
}

/// Seconds of a tick count, rounded to 1e-9 s as the template sampler writes them, so decimal
/// grids round-trip exactly (0.05 · 63 = 3.15, not 3.1500000000000004).
fn seconds(ticks: usize, dt: f64) -> f64 {
    (ticks as f64 * dt * 1e9).round() / 1e9
}

/// A cursor over a token sequence that rebuilds the formula by recursive descent.
struct Reader<'a> {
    grammar: &'a Grammar,
    tokens: &'a [usize],
    at: usize,
}

impl Reader<'_> {
    fn bad(&self, reason: impl Into<String>) -> GrammarError {
        GrammarError::BadSequence {
            at: self.at,
            reason: reason.into(),
        }
    }

    /// Reads the next production, which must rewrite `nt`.
    fn next(&mut self, nt: NonTerminal) -> Result<Rule, GrammarError> {
        let &token = self.tokens.get(self.at).ok_or_else(|| {
            self.bad(format!(
                "the derivation ends while {} is still open",
                nt.name()
            ))
        })?;
        let production = self
            .grammar
            .productions()
            .get(token)
            .ok_or_else(|| self.bad(format!("token {token} is not a production")))?;
        if production.lhs != nt {
            return Err(self.bad(format!(
                "expected a production of {}, found `{}`",
                nt.name(),
                production.text
            )));
        }
        self.at += 1;
        Ok(production.rule)
    }

    fn finish(&self) -> Result<(), GrammarError> {
        let pad = self.grammar.pad();
        match self.tokens[self.at..].iter().position(|&t| t != pad) {
            None => Ok(()),
            Some(i) => Err(GrammarError::BadSequence {
                at: self.at + i,
                reason: "tokens after the end of the derivation".into(),
            }),
        }
    }

    fn steps(&mut self, nt: NonTerminal) -> Result<usize, GrammarError> {
        match self.next(nt)? {
            Rule::Lo(k) | Rule::Len(k) => Ok(k),
            other => Err(self.bad(format!("expected a number of steps, found {other:?}"))),
        }
    }

    fn interval(&mut self) -> Result<Interval, GrammarError> {
        let dt = self.grammar.spec().dt;
        match self.next(NonTerminal::Interval)? {
            Rule::Bounded => {
                let lo = self.steps(NonTerminal::Lo)?;
                let len = self.steps(NonTerminal::Len)?;
                Ok(Interval::new(seconds(lo, dt), seconds(lo + len, dt)))
            }
            Rule::From => {
                let lo = self.steps(NonTerminal::Lo)?;
                Ok(Interval::new(seconds(lo, dt), f64::INFINITY))
            }
            other => Err(self.bad(format!("expected an interval, found {other:?}"))),
        }
    }

    fn stl(&mut self, vocab: &Vocabulary) -> Result<Formula, GrammarError> {
        Ok(match self.next(NonTerminal::Phi)? {
            Rule::Slot(k) => Formula::Prop(vocab.prop(k)?.clone()),
            rule @ (Rule::And | Rule::Or) => {
                let mut parts = vec![self.stl(vocab)?];
                loop {
                    let more = self.next(NonTerminal::More)?;
                    parts.push(self.stl(vocab)?);
                    if more == Rule::MoreEnd {
                        break;
                    }
                }
                if rule == Rule::And {
                    Formula::And(parts)
                } else {
                    Formula::Or(parts)
                }
            }
            Rule::Not => Formula::not(self.stl(vocab)?),
            Rule::Implies => {
                let a = self.stl(vocab)?;
                Formula::Implies(Box::new(a), Box::new(self.stl(vocab)?))
            }
            Rule::Eventually => {
                let iv = self.interval()?;
                Formula::Eventually(iv, Box::new(self.stl(vocab)?))
            }
            Rule::Always => {
                let iv = self.interval()?;
                Formula::Always(iv, Box::new(self.stl(vocab)?))
            }
            Rule::Until => {
                let iv = self.interval()?;
                let a = self.stl(vocab)?;
                Formula::Until(iv, Box::new(a), Box::new(self.stl(vocab)?))
            }
            other => return Err(self.bad(format!("{other:?} does not build an STL formula"))),
        })
    }

    fn ltl(&mut self, vocab: &Vocabulary) -> Result<Ltl, GrammarError> {
        let rule = self.next(NonTerminal::Phi)?;
        let unary = |r: &mut Self, make: fn(Box<Ltl>) -> Ltl| -> Result<Ltl, GrammarError> {
            Ok(make(Box::new(r.ltl(vocab)?)))
        };
        let binary =
            |r: &mut Self, make: fn(Box<Ltl>, Box<Ltl>) -> Ltl| -> Result<Ltl, GrammarError> {
                let a = r.ltl(vocab)?;
                Ok(make(Box::new(a), Box::new(r.ltl(vocab)?)))
            };
        match rule {
            Rule::Slot(k) => Ok(Ltl::Prop(vocab.key(k)?.to_string())),
            Rule::Not => unary(self, Ltl::Not),
            Rule::Next => unary(self, Ltl::Next),
            Rule::Eventually => unary(self, Ltl::Finally),
            Rule::Always => unary(self, Ltl::Globally),
            Rule::And => binary(self, Ltl::And),
            Rule::Or => binary(self, Ltl::Or),
            Rule::Implies => binary(self, Ltl::Implies),
            Rule::Until => binary(self, Ltl::Until),
            Rule::Release => binary(self, Ltl::Release),
            Rule::WeakUntil => binary(self, Ltl::WeakUntil),
            other => Err(self.bad(format!("{other:?} does not build an LTL formula"))),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn panda_vocab() -> Vocabulary {
        Vocabulary::synthetic(Logic::Stl, 8)
    }

    fn slot(k: usize) -> Formula {
        Formula::prop("slot", &format!("s{k}"))
    }

    #[test]
    fn nary_conjunction_round_trips_through_more() {
        let g = Grammar::stl_panda();
        let v = panda_vocab();
        let f = Formula::And(vec![
            Formula::eventually(0.5, 1.0, slot(0)),
            Formula::always(0.0, 3.2, Formula::not(slot(1))),
            Formula::until(0.0, f64::INFINITY, Formula::not(slot(2)), slot(3)),
        ]);
        let tokens = g.encode_stl(&f, &v).unwrap();
        assert_eq!(g.decode(&tokens, &v).unwrap(), Spec::Stl(f));
    }

    #[test]
    fn off_grid_bound_is_rejected_with_its_value() {
        let g = Grammar::stl_panda();
        let err = g.encode_stl(&Formula::eventually(0.0, 0.123, slot(0)), &panda_vocab());
        assert!(matches!(err, Err(GrammarError::OffGrid { .. })));
    }

    #[test]
    fn unknown_proposition_and_wrong_logic_are_errors() {
        let g = Grammar::stl_panda();
        let f = Formula::prop("reach", "nowhere");
        assert!(matches!(
            g.encode_stl(&f, &panda_vocab()),
            Err(GrammarError::UnknownProposition(_))
        ));
        let ltl = Ltl::prop("slot_0");
        assert!(matches!(
            g.encode_ltl(&ltl, &panda_vocab()),
            Err(GrammarError::WrongLogic { .. })
        ));
    }

    #[test]
    fn truncated_or_overlong_sequences_are_rejected() {
        let g = Grammar::ltl_city();
        let v = Vocabulary::synthetic(Logic::Ltl, 4);
        let tokens = g
            .encode_ltl(&Ltl::until(Ltl::prop("slot_0"), Ltl::prop("slot_1")), &v)
            .unwrap();
        assert!(g.decode(&tokens[..2], &v).is_err());
        let mut extra = tokens.clone();
        extra.push(tokens[1]);
        assert!(g.decode(&extra, &v).is_err());
        let mut padded = tokens;
        padded.extend([g.pad(), g.pad()]);
        assert!(g.decode(&padded, &v).is_ok());
    }

    /// Samples a random derivation of `grammar` with bounded depth, for round-trip tests.
    /// A leftmost derivation steered by `choices`. Past depth 4 (or a few hundred tokens) every
    /// non-terminal takes its production with the fewest children, so the derivation always
    /// ends; without that, list and operator rules can recurse without bound and exhaust memory.
    fn random_derivation(grammar: &Grammar, choices: &[usize], slots: usize) -> Option<Vec<usize>> {
        let mut out = Vec::new();
        let mut stack = vec![(NonTerminal::Phi, 0usize)];
        let mut c = choices.iter().cycle();
        while let Some((nt, depth)) = stack.pop() {
            if out.len() > 2_000 {
                return None;
            }
            let range = grammar.allowed(nt);
            let pick = c.next().copied().unwrap_or(0);
            let mut token = range.start + pick % range.len();
            let forced = depth > 4 || out.len() > 300;
            if nt == NonTerminal::Phi && (forced || pick % 3 == 0) {
                token = grammar.token(Rule::Slot(pick % slots));
            } else if forced {
                token = range
                    .clone()
                    .min_by_key(|&t| grammar.productions()[t].rhs.len())
                    .unwrap_or(token);
            }
            if let Rule::Slot(k) = grammar.productions()[token].rule {
                token = grammar.token(Rule::Slot(k % slots));
            }
            out.push(token);
            for &child in grammar.productions()[token].rhs.iter().rev() {
                stack.push((child, depth + 1));
            }
        }
        Some(out)
    }

    fn vocabulary_of(logic: Logic, keys: Vec<String>) -> Vocabulary {
        Vocabulary::new(logic, &keys).unwrap()
    }

    proptest! {
        #[test]
        fn template_formulas_of_every_family_round_trip(seed in 0u64..u64::MAX, family in 0usize..4) {
            use crate::templates::{Family, TemplateConfig, sample_ltl, sample_stl};
            use rand::SeedableRng;
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
            let family = Family::ALL[family];
            for (grammar, config) in [
                (Grammar::stl_panda(), TemplateConfig::panda()),
                (Grammar::stl_sites(), TemplateConfig::planar(64, 1.0)),
            ] {
                let f = sample_stl(family, &config, &mut rng).unwrap();
                let v = vocabulary_of(Logic::Stl, f.props().iter().map(|p| p.key()).collect());
                let tokens = grammar.encode_stl(&f, &v).unwrap();
                prop_assert_eq!(grammar.decode(&tokens, &v).unwrap(), Spec::Stl(f));
            }
            let g = Grammar::ltl_city();
            let f = sample_ltl(family, &TemplateConfig::city(), &mut rng).unwrap();
            let v = vocabulary_of(Logic::Ltl, f.props());
            let tokens = g.encode_ltl(&f, &v).unwrap();
            prop_assert_eq!(g.decode(&tokens, &v).unwrap(), Spec::Ltl(f));
        }

        #[test]
        fn random_stl_derivations_round_trip(choices in proptest::collection::vec(0usize..1000, 1..60)) {
            let g = Grammar::stl_panda();
            let v = panda_vocab();
            let Some(tokens) = random_derivation(&g, &choices, v.len()) else { return Ok(()) };
            let spec = g.decode(&tokens, &v).unwrap();
            prop_assert_eq!(g.encode(&spec, &v).unwrap(), tokens);
        }

        #[test]
        fn random_ltl_derivations_round_trip(choices in proptest::collection::vec(0usize..1000, 1..60)) {
            let g = Grammar::ltl_city();
            let v = Vocabulary::synthetic(Logic::Ltl, 6);
            let Some(tokens) = random_derivation(&g, &choices, v.len()) else { return Ok(()) };
            let spec = g.decode(&tokens, &v).unwrap();
            prop_assert_eq!(g.encode(&spec, &v).unwrap(), tokens);
        }
    }
}
