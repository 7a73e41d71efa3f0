//! `clarify demo`: one full episode with the embedded defaults — a generated task, the shipped
//! VAE, the offline language module, the rule-based user and the domain's planner.

use std::sync::Arc;

use clarify_scene::Domain;
use serde::Serialize;

use crate::BenchError;
use crate::interactive::{Interactive, InteractiveOptions, Status};
use crate::pipeline::satisfies;
use crate::record::Exchange;

/// One round as the demo shows it.
#[derive(Debug, Clone, Serialize)]
pub struct DemoRound {
    /// The current best specification in words.
    pub best_words: String,
    /// The current best specification.
    pub best: String,
    /// The plan of it, in one line.
    pub plan: String,
    /// Top candidates: formula, posterior mean, posterior standard deviation.
    pub top: Vec<(String, f64, f64)>,
    /// The question asked after this round, if any.
    pub question: Option<String>,
    /// The user's answer, if any.
    pub answer: Option<String>,
}

/// Everything the demo prints.
#[derive(Debug, Clone, Serialize)]
pub struct DemoReport {
    /// Domain name.
    pub domain: String,
    /// Seed.
    pub seed: u64,
    /// The ambiguous instruction.
    pub instruction: String,
    /// The final specification φ̂.
    pub spec: String,
    /// The hidden ground truth φ*.
    pub truth: String,
    /// Whether the final plan satisfies φ*.
    pub success: bool,
    /// Questions asked.
    pub rounds: usize,
    /// The dialogue.
    pub dialogue: Vec<Exchange>,
    /// Round by round.
    pub trace: Vec<DemoRound>,
    /// The final plan, in one line.
    pub plan: String,
    /// The scene with the final plan, as SVG.
    #[serde(skip)]
    pub svg: String,
}

/// Runs the demo episode.
pub fn run_demo(domain: Domain, seed: u64, budget: usize) -> Result<DemoReport, BenchError> {
    let task = crate::bench::feasible_task(domain, None, seed)?;
    let truth = task.spec_text();
    let scene = Arc::new(task.scene.clone());
    let options = InteractiveOptions {
        seed,
        budget,
        ..InteractiveOptions::default()
    };
    let mut ep = Interactive::start(task.scene.clone(), &task.instruction, options)?;
    let mut trace = Vec::new();
    loop {
        let (best_words, best) = ep.best_reading().unwrap_or_default();
        let mut round = DemoRound {
            best_words,
            best,
            plan: ep.plan_line(),
            top: ep.top_candidates(3),
            question: None,
            answer: None,
        };
        match ep.status() {
            Status::Approval => {
                let ok = ep
                    .current_plan()
                    .is_some_and(|p| satisfies(&scene, &task.spec, &p.0));
                ep.decide(ok)?;
                if let Status::Asking(q) = ep.status() {
                    let a = ep.simulated_answer(&truth)?;
                    round.question = Some(q.text.clone());
                    round.answer = Some(a.clone());
                    ep.answer(&a)?;
                }
                trace.push(round);
            }
            Status::Asking(q) => {
                let a = ep.simulated_answer(&truth)?;
                round.question = Some(q.text.clone());
                round.answer = Some(a.clone());
                ep.answer(&a)?;
                trace.push(round);
            }
            Status::Done => {
                // A round whose plan was approved is already in the trace.
                if trace.is_empty() {
                    trace.push(round);
                }
                break;
            }
        }
    }
    let success = ep
        .current_plan()
        .is_some_and(|p| satisfies(&scene, &task.spec, &p.0));
    let (_, spec) = ep.best_reading().unwrap_or_default();
    let dialogue: Vec<Exchange> = trace
        .iter()
        .filter_map(|r| {
            Some(Exchange {
                question: r.question.clone()?,
                answer: r.answer.clone()?,
            })
        })
        .collect();
    Ok(DemoReport {
        domain: domain.name().to_string(),
        seed,
        instruction: task.instruction.clone(),
        spec,
        truth,
        success,
        rounds: dialogue.len(),
        dialogue,
        trace,
        plan: ep.plan_line(),
        svg: ep.svg(),
    })
}
