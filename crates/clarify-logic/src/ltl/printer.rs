//! The canonical LTL text: every binary node in parentheses, unary operators as `!φ`, `X φ`,
//! `F φ`, `G φ`, so `parse(φ.to_string()) == φ` for every formula (property-tested below).
//! Also Spot's prefix notation, for Lang2LTL interop.

use std::fmt;

use super::ast::Ltl;

impl fmt::Display for Ltl {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Ltl::True => write!(f, "true"),
            Ltl::False => write!(f, "false"),
            Ltl::Prop(p) => write!(f, "{p}"),
            Ltl::Not(a) => write!(f, "!{a}"),
            Ltl::Next(a) => write!(f, "X {a}"),
            Ltl::Finally(a) => write!(f, "F {a}"),
            Ltl::Globally(a) => write!(f, "G {a}"),
            Ltl::And(a, b) => write!(f, "({a} & {b})"),
            Ltl::Or(a, b) => write!(f, "({a} | {b})"),
            Ltl::Implies(a, b) => write!(f, "({a} -> {b})"),
            Ltl::Iff(a, b) => write!(f, "({a} <-> {b})"),
            Ltl::Until(a, b) => write!(f, "({a} U {b})"),
            Ltl::Release(a, b) => write!(f, "({a} R {b})"),
            Ltl::WeakUntil(a, b) => write!(f, "({a} W {b})"),
        }
    }
}

impl Ltl {
    /// The formula in Spot's prefix notation (`& F a F b`; `i` implies, `e` iff).
    pub fn to_prefix(&self) -> String {
        let mut out = String::new();
        self.write_prefix(&mut out);
        out
    }

    fn write_prefix(&self, out: &mut String) {
        let op = match self {
            Ltl::True => "1",
            Ltl::False => "0",
            Ltl::Prop(p) => p,
            Ltl::Not(_) => "!",
            Ltl::Next(_) => "X",
            Ltl::Finally(_) => "F",
            Ltl::Globally(_) => "G",
            Ltl::And(..) => "&",
            Ltl::Or(..) => "|",
            Ltl::Implies(..) => "i",
            Ltl::Iff(..) => "e",
            Ltl::Until(..) => "U",
            Ltl::Release(..) => "R",
            Ltl::WeakUntil(..) => "W",
        };
        out.push_str(op);
        for c in self.children() {
            out.push(' ');
            c.write_prefix(out);
        }
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use proptest::prelude::*;

    use super::super::lexer::is_keyword;
    use super::super::parser::{parse, parse_prefix};
    use super::*;

    /// Random formulas over a few propositions, with every operator.
    pub(crate) fn arb_ltl(props: &'static [&'static str]) -> impl Strategy<Value = Ltl> {
        let leaf = prop_oneof![
            1 => Just(Ltl::True),
            1 => Just(Ltl::False),
            6 => proptest::sample::select(props).prop_map(Ltl::prop),
        ];
        leaf.prop_recursive(5, 40, 2, |inner| {
            let b = |a: Ltl| Box::new(a);
            prop_oneof![
                inner.clone().prop_map(move |a| Ltl::Not(b(a))),
                inner.clone().prop_map(move |a| Ltl::Next(b(a))),
                inner.clone().prop_map(move |a| Ltl::Finally(b(a))),
                inner.clone().prop_map(move |a| Ltl::Globally(b(a))),
                (inner.clone(), inner.clone()).prop_map(move |(x, y)| Ltl::And(b(x), b(y))),
                (inner.clone(), inner.clone()).prop_map(move |(x, y)| Ltl::Or(b(x), b(y))),
                (inner.clone(), inner.clone()).prop_map(move |(x, y)| Ltl::Implies(b(x), b(y))),
                (inner.clone(), inner.clone()).prop_map(move |(x, y)| Ltl::Iff(b(x), b(y))),
                (inner.clone(), inner.clone()).prop_map(move |(x, y)| Ltl::Until(b(x), b(y))),
                (inner.clone(), inner.clone()).prop_map(move |(x, y)| Ltl::Release(b(x), b(y))),
                (inner.clone(), inner).prop_map(move |(x, y)| Ltl::WeakUntil(b(x), b(y))),
            ]
        })
    }

    fn arb_name() -> impl Strategy<Value = String> {
        "[a-z_][a-z0-9_]{0,6}".prop_filter("not a keyword", |s| !is_keyword(s))
    }

    fn arb_named_ltl() -> impl Strategy<Value = Ltl> {
        (arb_ltl(&["a", "b", "c"]), arb_name(), arb_name()).prop_map(|(f, x, y)| rename(&f, &x, &y))
    }

    fn rename(f: &Ltl, x: &str, y: &str) -> Ltl {
        match f {
            Ltl::Prop(p) if p == "a" => Ltl::prop(x),
            Ltl::Prop(p) if p == "b" => Ltl::prop(y),
            other => other.map_children(|c| rename(c, x, y)),
        }
    }

    proptest! {
        #[test]
        fn printing_then_parsing_gives_the_same_formula(f in arb_named_ltl()) {
            prop_assert_eq!(parse(&f.to_string()).expect("canonical text parses"), f);
        }

        #[test]
        fn prefix_printing_then_parsing_gives_the_same_formula(f in arb_ltl(&["a", "b", "cafe_2"])) {
            prop_assert_eq!(parse_prefix(&f.to_prefix()).expect("prefix text parses"), f);
        }
    }

    #[test]
    fn canonical_text_parenthesises_binary_nodes_only() {
        let f = parse("F a & G (b -> X !c)").expect("parses");
        assert_eq!(f.to_string(), "(F a & G (b -> X !c))");
        assert_eq!(f.to_prefix(), "& F a G i b X ! c");
    }
}
