//! Prompts and JSON schemas for the four language roles: our formula grammar, the scene's
//! closed proposition vocabulary and few-shot examples (DESIGN §8; see
//! `shared/reference/llm-backends.md` for the anchors: AutoTAMP's syntax checker loop,
//! Lang2LTL's closed vocabulary, KnowNo's "none of these" option).

use serde_json::{Value, json};

use crate::vocab::{Logic, Vocabulary};

/// The system prompt: the task, the grammar and the scene vocabulary.
pub fn system(vocab: &Vocabulary) -> String {
    let mut s = String::from(
        "You help a robot understand an ambiguous instruction. You write task specifications \
         in temporal logic over a closed set of propositions, and you answer only with JSON \
         following the given schema.\n\n",
    );
    match vocab.logic {
        Logic::Ltl => s.push_str(
            "Logic: LTL. Grammar: f := p | !f | f & f | f | f | f -> f | F f | G f | X f | f U f | (f). \
             Propositions are landmark ids. Visit a: `F a`; a then b: `F (a & F b)`; never b: `G !b`; \
             not b until a: `!b U a`; patrol a forever: `G F a`.\n",
        ),
        Logic::StlReach | Logic::StlAt => {
            let goal = if vocab.logic == Logic::StlAt { "at" } else { "reach" };
            s.push_str(&format!(
                "Logic: STL with time bounds in seconds. Grammar: f := p | !f | f & f | f | f | F[a,b] f | G[a,b] f | f U[a,b] f | (f). \
                 Bounds are multiples of {dt} s within [0, {h}]. Reach x between a and b seconds: `F[a,b] {goal}(x)`; \
                 stay d seconds: `F[a,b] (G[0,d] {goal}(x))`; x then y: `F[0,{h}] ({goal}(x) & F[0,{h}] {goal}(y))`; \
                 keep clear of z: `G[0,{h}] avoid(z)`; not y before x: `(!{goal}(y)) U[0,{h}] {goal}(x)`.\n",
                dt = vocab.dt,
                h = vocab.horizon
            ));
        }
    }
    s.push_str("\nScene objects (id: name, kind, attributes) — use only these ids:\n");
    for r in &vocab.referents {
        if !r.goal_ok && !r.avoid_ok {
            continue;
        }
        let attrs: Vec<String> = r
            .attributes
            .iter()
            .filter(|(k, _)| !k.contains(':') || k.starts_with("addr:street"))
            .map(|(k, v)| format!("{k}={v}"))
            .collect();
        s.push_str(&format!(
            "- {}: {}, {}{}{}\n",
            r.id,
            r.name,
            r.kind,
            if attrs.is_empty() { "" } else { ", " },
            attrs.join(", ")
        ));
    }
    s
}

/// Few-shot examples for proposing candidates in this scene's logic.
pub fn examples(vocab: &Vocabulary) -> &'static str {
    match vocab.logic {
        Logic::Ltl => {
            "Example: \"go to the bank and then the cafe, never the school\" → {\"candidates\":[{\"spec\":\"F (bank_1 & F cafe_2) & G !school_3\",\"prior\":0.8},{\"spec\":\"F bank_1 & F cafe_2 & G !school_3\",\"prior\":0.3}]}"
        }
        _ => {
            "Example: \"touch the cube within 2 seconds\" with two cubes → {\"candidates\":[{\"spec\":\"F[0,2] reach(red_cube)\",\"prior\":0.6},{\"spec\":\"F[0,2] reach(blue_cube)\",\"prior\":0.5}]}"
        }
    }
}

/// Schema of a candidate set.
pub fn candidates_schema() -> Value {
    json!({
        "type": "object",
        "properties": {"candidates": {"type": "array", "items": {
            "type": "object",
            "properties": {"spec": {"type": "string"}, "prior": {"type": "number"}},
            "required": ["spec", "prior"], "additionalProperties": false}}},
        "required": ["candidates"], "additionalProperties": false
    })
}

/// Schema of a question.
pub fn question_schema() -> Value {
    json!({
        "type": "object",
        "properties": {
            "question": {"type": "string"},
            "attribute": {"type": "string", "enum": ["object", "avoid", "order", "time_window", "stay", "choice", "repeat", "confirm"]}
        },
        "required": ["question", "attribute"], "additionalProperties": false
    })
}

/// Schema of two utilities.
pub fn scores_schema() -> Value {
    json!({
        "type": "object",
        "properties": {"best": {"type": "number"}, "challenger": {"type": "number"}},
        "required": ["best", "challenger"], "additionalProperties": false
    })
}

/// Schema of a simulated user's answer.
pub fn answer_schema() -> Value {
    json!({
        "type": "object",
        "properties": {"answer": {"type": "string"}},
        "required": ["answer"], "additionalProperties": false
    })
}
