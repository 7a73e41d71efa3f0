//! Property tests: every automaton agrees with the direct semantics (STYLE: semantics as data,
//! checked against a plain oracle).

use proptest::prelude::*;

use super::Ltl;
use super::buchi::Buchi;
use super::dfa::{Dfa, DfaMode};
use super::printer::tests::arb_ltl;
use super::semantics::{holds_on_finite, holds_on_lasso};
use super::word::{FiniteWord, Lasso, Letter};

const PROPS: &[&str] = &["a", "b", "c"];

fn arb_letter() -> impl Strategy<Value = Letter> {
    proptest::sample::subsequence(PROPS, 0..=PROPS.len())
        .prop_map(|ps| ps.into_iter().map(String::from).collect())
}

fn arb_lasso() -> impl Strategy<Value = Lasso> {
    (
        proptest::collection::vec(arb_letter(), 0..4),
        proptest::collection::vec(arb_letter(), 1..4),
    )
        .prop_map(|(p, c)| Lasso::new(p, c).expect("cycle is non-empty"))
}

fn arb_finite() -> impl Strategy<Value = FiniteWord> {
    proptest::collection::vec(arb_letter(), 1..6)
        .prop_map(|w| FiniteWord::new(w).expect("non-empty"))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(400))]

    #[test]
    fn buchi_acceptance_equals_the_lasso_semantics(f in arb_ltl(PROPS), w in arb_lasso()) {
        let ba = Buchi::from_ltl(&f).expect("small formula");
        prop_assert_eq!(ba.accepts(&w), holds_on_lasso(&f, &w), "formula {}", f);
    }

    #[test]
    fn a_formula_and_its_negation_never_both_accept(f in arb_ltl(PROPS), w in arb_lasso()) {
        let pos = Buchi::from_ltl(&f).expect("small formula");
        let neg = Buchi::from_ltl(&Ltl::not(f.clone())).expect("small formula");
        prop_assert!(!(pos.accepts(&w) && neg.accepts(&w)), "formula {}", f);
        prop_assert!(pos.accepts(&w) || neg.accepts(&w), "formula {}", f);
    }

    #[test]
    fn the_witness_of_a_nonempty_automaton_satisfies_the_formula(f in arb_ltl(PROPS)) {
        let ba = Buchi::from_ltl(&f).expect("small formula");
        if let Some(w) = ba.accepting_word() {
            prop_assert!(holds_on_lasso(&f, &w), "formula {} word {:?}", f, w);
        }
    }

    #[test]
    fn dfa_acceptance_equals_the_ltlf_semantics(f in arb_ltl(PROPS), w in arb_finite()) {
        let dfa = Dfa::new(&f, DfaMode::Ltlf).expect("small formula");
        prop_assert_eq!(dfa.accepts(&w), holds_on_finite(&f, &w), "formula {}", f);
    }

    #[test]
    fn good_prefixes_satisfy_the_formula_on_every_continuation(
        f in arb_ltl(PROPS), w in arb_finite(), rest in arb_lasso()
    ) {
        let dfa = Dfa::new(&f, DfaMode::GoodPrefix).expect("small formula");
        if dfa.accepts(&w) {
            let mut prefix = w.letters().to_vec();
            prefix.extend(rest.prefix().iter().cloned());
            let word = Lasso::new(prefix, rest.cycle().to_vec()).expect("non-empty cycle");
            prop_assert!(holds_on_lasso(&f, &word), "formula {}", f);
        }
    }
}
