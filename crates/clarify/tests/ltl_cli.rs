//! The `clarify ltl` command-line contract (DESIGN §9): canonical forms, automata in HOA/DOT/
//! JSON, word acceptance under LTL and LTLf, and exit 2 with line and column on bad input.

use predicates::prelude::*;

mod common;
use common::{clarify, json_of};

#[test]
fn check_prints_the_canonical_form_of_infix_and_prefix_formulas() {
    clarify()
        .args(["ltl", "check", "--formula", "F cafe_2 && G !bank"])
        .assert()
        .success()
        .stdout("(F cafe_2 & G !bank)\n");
    clarify()
        .args(["ltl", "check", "--formula", "& U ! b a F b"])
        .assert()
        .success()
        .stdout("((!b U a) & F b)\n");
}

#[test]
fn a_bad_formula_exits_2_naming_line_and_column() {
    clarify()
        .args(["ltl", "check", "--formula", "F (a & )"])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("line 1, column 8"));
    clarify()
        .args(["ltl", "accepts", "--formula", "a U", "--prefix", "{a}"])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("column 4"));
}

#[test]
fn automaton_prints_hoa_with_one_state_line_per_state() {
    let out = clarify()
        .args(["ltl", "automaton", "--formula", "G F a & G F b"])
        .assert()
        .success()
        .get_output()
        .stdout
        .clone();
    let hoa = String::from_utf8(out).expect("utf-8");
    assert!(hoa.starts_with("HOA: v1\n"));
    assert!(hoa.contains("States: 3\n"), "{hoa}");
    assert!(hoa.contains("AP: 2 \"a\" \"b\"\n"));
    assert_eq!(hoa.matches("State: ").count(), 3);
    assert!(hoa.trim_end().ends_with("--END--"));
}

#[test]
fn automaton_prints_json_and_dot() {
    let v = json_of(&[
        "ltl",
        "automaton",
        "--formula",
        "F a & F b",
        "--format",
        "json",
    ]);
    assert_eq!(v["type"], "buchi");
    assert_eq!(v["states"].as_array().map(Vec::len), Some(4));
    let v = json_of(&[
        "ltl",
        "automaton",
        "--formula",
        "(!b U a) & F b",
        "--format",
        "json",
        "--kind",
        "dfa",
    ]);
    assert_eq!(v["type"], "dfa");
    assert_eq!(v["states"].as_array().map(Vec::len), Some(4));
    clarify()
        .args(["ltl", "automaton", "--formula", "F a", "--format", "dot"])
        .assert()
        .success()
        .stdout(
            predicate::str::starts_with("digraph").and(predicate::str::contains("doublecircle")),
        );
}

#[test]
fn accepts_reads_lasso_words_under_ltl() {
    let yes = json_of(&[
        "ltl",
        "accepts",
        "--formula",
        "G F a",
        "--prefix",
        "{}{b}",
        "--cycle",
        "{a}{}",
        "--json",
    ]);
    assert_eq!(yes, serde_json::json!({"accepted": true}));
    let no = json_of(&[
        "ltl",
        "accepts",
        "--formula",
        "G F a",
        "--prefix",
        "{a}",
        "--cycle",
        "{}",
        "--json",
    ]);
    assert_eq!(no, serde_json::json!({"accepted": false}));
}

#[test]
fn accepts_without_a_cycle_reads_a_finite_word_with_strong_next() {
    let last = json_of(&[
        "ltl",
        "accepts",
        "--formula",
        "X true",
        "--prefix",
        "{a}",
        "--json",
    ]);
    assert_eq!(last["accepted"], false);
    let two = json_of(&[
        "ltl",
        "accepts",
        "--formula",
        "X true",
        "--prefix",
        "{a}{}",
        "--json",
    ]);
    assert_eq!(two["accepted"], true);
    clarify()
        .args(["ltl", "accepts", "--formula", "F b", "--prefix", "{a}{b}"])
        .assert()
        .success()
        .stdout("true\n");
}

#[test]
fn the_automaton_and_the_semantics_give_the_same_verdicts() {
    for (f, prefix, cycle) in [
        ("(!b U a) & F b", "{}{a}", "{b}"),
        ("G (a -> X !a)", "", "{a}{}"),
        ("F G !a", "{a}", "{a}{}"),
    ] {
        let by_semantics = json_of(&[
            "ltl",
            "accepts",
            "--formula",
            f,
            "--prefix",
            prefix,
            "--cycle",
            cycle,
            "--json",
        ]);
        let by_automaton = json_of(&[
            "ltl",
            "accepts",
            "--formula",
            f,
            "--prefix",
            prefix,
            "--cycle",
            cycle,
            "--json",
            "--automaton",
        ]);
        assert_eq!(by_semantics, by_automaton, "{f}");
    }
}

#[test]
fn an_empty_finite_word_or_cycle_is_bad_input() {
    clarify()
        .args(["ltl", "accepts", "--formula", "a", "--prefix", ""])
        .assert()
        .code(2);
    clarify()
        .args([
            "ltl",
            "accepts",
            "--formula",
            "a",
            "--prefix",
            "{a}",
            "--cycle",
            "",
        ])
        .assert()
        .code(2);
    clarify()
        .args(["ltl", "accepts", "--formula", "a", "--prefix", "{a"])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("--prefix: column 3"));
}
