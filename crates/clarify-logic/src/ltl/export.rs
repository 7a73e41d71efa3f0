//! Automata as text for other tools: HOA v1 (read by Spot, Owl, and most ω-automata tools),
//! Graphviz DOT, and JSON.
//!
//! Büchi automata are written with state-based `Buchi` acceptance. DFAs are written in the
//! same shape (accepting states in set 0, `deterministic complete`) with the header
//! `clarify-finite-words: true` saying that acceptance is over finite words; tools that do
//! not know the header may ignore it (HOA §3: headers starting in lower case are optional).

use serde_json::{Value, json};

use super::buchi::Buchi;
use super::dfa::{Dfa, DfaMode};
use super::guard::{Alphabet, Cube};

/// A uniform view of the two automaton kinds for the writers.
struct View<'a> {
    alphabet: &'a Alphabet,
    initial: usize,
    accepting: Vec<bool>,
    edges: Vec<Vec<(Cube, usize)>>,
    kind: &'static str,
}

impl Buchi {
    /// HOA v1 text; `name` is usually the formula.
    pub fn to_hoa(&self, name: &str) -> String {
        self.view().hoa(name, &[])
    }

    /// Graphviz DOT text.
    pub fn to_dot(&self, name: &str) -> String {
        self.view().dot(name)
    }

    /// JSON: `{"type": "buchi", "props": [...], "initial": q, "states": [...]}`.
    pub fn to_json(&self) -> Value {
        self.view().json()
    }

    fn view(&self) -> View<'_> {
        View {
            alphabet: &self.alphabet,
            initial: self.initial,
            accepting: self.accepting.clone(),
            edges: self
                .edges
                .iter()
                .map(|es| es.iter().map(|e| (e.guard, e.target)).collect())
                .collect(),
            kind: "buchi",
        }
    }
}

impl Dfa {
    /// HOA v1 text (finite-word acceptance flagged in a header, see the module comment).
    pub fn to_hoa(&self, name: &str) -> String {
        let mode = match self.mode {
            DfaMode::Ltlf => "ltlf",
            DfaMode::GoodPrefix => "good-prefix",
        };
        self.view().hoa(
            name,
            &[
                "clarify-finite-words: true".to_string(),
                format!("clarify-dfa-mode: {mode}"),
            ],
        )
    }

    /// Graphviz DOT text.
    pub fn to_dot(&self, name: &str) -> String {
        self.view().dot(name)
    }

    /// JSON: `{"type": "dfa", "props": [...], "initial": q, "states": [...]}`.
    pub fn to_json(&self) -> Value {
        let mut v = self.view().json();
        v["mode"] = json!(match self.mode {
            DfaMode::Ltlf => "ltlf",
            DfaMode::GoodPrefix => "good_prefix",
        });
        v
    }

    fn view(&self) -> View<'_> {
        View {
            alphabet: &self.alphabet,
            initial: self.initial,
            accepting: self.accepting.clone(),
            edges: (0..self.num_states())
                .map(|q| self.guarded_edges(q))
                .collect(),
            kind: "dfa",
        }
    }
}

/// A string as an HOA/DOT double-quoted string.
fn quoted(s: &str) -> String {
    format!("\"{}\"", s.replace('\\', "\\\\").replace('"', "\\\""))
}

impl View<'_> {
    fn hoa(&self, name: &str, extra: &[String]) -> String {
        let props = self.alphabet.props();
        let mut out = String::new();
        out.push_str("HOA: v1\n");
        out.push_str(&format!("name: {}\n", quoted(name)));
        out.push_str(&format!("States: {}\n", self.edges.len()));
        out.push_str(&format!("Start: {}\n", self.initial));
        out.push_str(&format!("AP: {}", props.len()));
        for p in props {
            out.push_str(&format!(" {}", quoted(p)));
        }
        out.push('\n');
        out.push_str("acc-name: Buchi\nAcceptance: 1 Inf(0)\n");
        let mut properties = "trans-labels explicit-labels state-acc".to_string();
        if self.kind == "dfa" {
            properties.push_str(" deterministic complete");
        }
        out.push_str(&format!("properties: {properties}\n"));
        for line in extra {
            out.push_str(line);
            out.push('\n');
        }
        out.push_str("--BODY--\n");
        for (q, es) in self.edges.iter().enumerate() {
            if self.accepting[q] {
                out.push_str(&format!("State: {q} {{0}}\n"));
            } else {
                out.push_str(&format!("State: {q}\n"));
            }
            for (g, t) in es {
                out.push_str(&format!("[{}] {t}\n", g.to_hoa()));
            }
        }
        out.push_str("--END--\n");
        out
    }

    fn dot(&self, name: &str) -> String {
        let mut out = String::new();
        out.push_str(&format!("digraph {} {{\n", quoted(self.kind)));
        out.push_str("  rankdir=LR;\n");
        out.push_str(&format!("  label={};\n", quoted(name)));
        out.push_str("  init [shape=point];\n");
        for q in 0..self.edges.len() {
            let shape = if self.accepting[q] {
                "doublecircle"
            } else {
                "circle"
            };
            out.push_str(&format!("  {q} [shape={shape}];\n"));
        }
        out.push_str(&format!("  init -> {};\n", self.initial));
        for (q, es) in self.edges.iter().enumerate() {
            for (g, t) in es {
                out.push_str(&format!(
                    "  {q} -> {t} [label={}];\n",
                    quoted(&g.to_text(self.alphabet))
                ));
            }
        }
        out.push_str("}\n");
        out
    }

    fn json(&self) -> Value {
        let props = self.alphabet.props();
        let names = |mask: u64| -> Vec<String> {
            (0..props.len())
                .filter(|i| mask >> i & 1 == 1)
                .map(|i| props[i].clone())
                .collect()
        };
        let states: Vec<Value> = self
            .edges
            .iter()
            .enumerate()
            .map(|(q, es)| {
                json!({
                    "id": q,
                    "accepting": self.accepting[q],
                    "edges": es.iter().map(|(g, t)| json!({
                        "guard": g.to_text(self.alphabet),
                        "pos": names(g.pos),
                        "neg": names(g.neg),
                        "to": t,
                    })).collect::<Vec<_>>(),
                })
            })
            .collect();
        json!({
            "type": self.kind,
            "props": props,
            "initial": self.initial,
            "states": states,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::super::parser::parse;
    use super::*;

    #[test]
    fn hoa_lists_states_aps_and_labelled_edges() {
        let ba = Buchi::from_ltl(&parse("G F a").expect("formula")).expect("small");
        let hoa = ba.to_hoa("G F a");
        assert!(hoa.starts_with("HOA: v1\nname: \"G F a\"\n"));
        assert!(hoa.contains("AP: 1 \"a\"\n"));
        assert!(hoa.contains("Acceptance: 1 Inf(0)\n"));
        assert!(hoa.contains("State: "));
        assert!(hoa.ends_with("--END--\n"));
        assert_eq!(
            hoa.matches("State: ").count(),
            ba.num_states(),
            "one State line per state"
        );
    }

    #[test]
    fn json_names_guard_literals() {
        let d = Dfa::new(&parse("F a").expect("formula"), DfaMode::Ltlf).expect("small");
        let v = d.to_json();
        assert_eq!(v["type"], "dfa");
        assert_eq!(v["states"].as_array().map(Vec::len), Some(2));
        assert_eq!(v["mode"], "ltlf");
    }

    #[test]
    fn dot_marks_accepting_states_with_double_circles() {
        let d = Dfa::new(&parse("F a").expect("formula"), DfaMode::Ltlf).expect("small");
        assert_eq!(d.to_dot("F a").matches("doublecircle").count(), 1);
    }
}
