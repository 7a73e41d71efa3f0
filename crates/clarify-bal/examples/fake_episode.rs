//! Runs one episode of Algorithm 1 against the fakes and prints the dialogue and the per-round
//! scores, to see the loop at work without a VAE, an LLM or a planner.
//!
//! `cargo run --release -p clarify-bal --example fake_episode [-- approval|auto|auto-per-candidate|budget]`

use clarify_bal::fakes::{FakeCodec, FakeLanguage, FakePlanner, FakeUser, Universe};
use clarify_bal::{
    Candidate, EntropyScope, EpisodeConfig, Journal, StopMode, canonical_formula, parse_journal,
    run_episode,
};
use clarify_logic::Spec;
use clarify_logic::ltl::Ltl;
use std::io::Write;
use std::sync::{Arc, Mutex};

#[derive(Clone, Default)]
struct Buf(Arc<Mutex<Vec<u8>>>);

impl Write for Buf {
    fn write(&mut self, b: &[u8]) -> std::io::Result<usize> {
        self.0
            .lock()
            .map_err(|_| std::io::Error::other("poisoned"))?
            .extend_from_slice(b);
        Ok(b.len())
    }
    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mode = std::env::args().nth(1).unwrap_or_default();
    let stop = match mode.as_str() {
        "auto" | "auto-per-candidate" => StopMode::Auto,
        "budget" => StopMode::Budget,
        _ => StopMode::Approval,
    };
    let entropy_scope = if mode == "auto-per-candidate" {
        EntropyScope::PerCandidate
    } else {
        EntropyScope::Total
    };
    let universe = Universe::new(6, 16, 11);
    let p = |i: usize| Ltl::prop(format!("p{i}"));
    let f = |a: Ltl| Ltl::Finally(Box::new(a));
    let truth = canonical_formula(&Spec::Ltl(f(Ltl::and(p(2), f(p(4))))));
    let initial = vec![
        Candidate {
            spec: Spec::Ltl(Ltl::and(f(p(2)), f(p(4)))),
            prior: 0.7,
        },
        Candidate {
            spec: Spec::Ltl(f(p(2))),
            prior: 0.6,
        },
        Candidate {
            spec: Spec::Ltl(f(p(4))),
            prior: 0.5,
        },
        Candidate {
            spec: Spec::Ltl(f(p(1))),
            prior: 0.3,
        },
    ];
    let codec = FakeCodec::new(universe.clone());
    let buf = Buf::default();
    let config = EpisodeConfig {
        stop,
        entropy_scope,
        seed: 5,
        ..EpisodeConfig::default()
    };
    let result = run_episode(
        &mut FakeLanguage::new(initial, vec![]),
        &mut FakeUser::new(universe, &truth),
        &codec,
        &mut FakePlanner::default(),
        "go to p2 and p4",
        &config,
        Some(Journal::to_writer(buf.clone())),
    )?;
    let text = String::from_utf8(buf.0.lock().map_err(|_| "poisoned")?.clone())?;
    for r in parse_journal(&text, "episode")?.rounds {
        let q = r.query.as_ref();
        println!(
            "round {}: best {} (μ {:.3}), H {:.3}, pool {}, challenger {} (α {:.3}), answer {:?}, {:.2} ms",
            r.round,
            r.best.formula,
            r.best_mean,
            r.entropy,
            q.map_or(0, |q| q.pool_size),
            q.map_or("-".into(), |q| q.challenger.formula.clone()),
            q.map_or(0.0, |q| q.alpha),
            r.answer.unwrap_or_default(),
            r.timings.gp_ms + r.timings.vae_ms
        );
    }
    println!(
        "truth {truth}\nresult {} after {} rounds ({:?}, approved {:?})",
        result.formula, result.rounds, result.reason, result.approved
    );
    Ok(())
}
