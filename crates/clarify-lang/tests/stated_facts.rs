//! Recall of stated facts: for generated benchmark tasks, every fact of φ* that the instruction
//! says (not in `task.hidden`) should already be in the best candidate the offline analyser
//! builds, since each one it misses costs the robot a clarification question later.
//!
//! The small test runs in the default suite with a floor; the larger one prints the table:
//! `cargo test --release -p clarify-lang --test stated_facts -- --ignored --nocapture`
//! (`CLARIFY_FACTS_N` sets the tasks per domain, default 300; `CLARIFY_FACTS_VERBOSE=1`
//! prints every task whose best candidate misses a stated fact).

use std::collections::{BTreeMap, BTreeSet};

use clarify_lang::aspects::Aspects;
use clarify_lang::candidates::{CandidateConfig, build};
use clarify_lang::instruction::analyse;
use clarify_lang::vocab::Vocabulary;
use clarify_logic::stl::Interval;
use clarify_scene::Domain;
use clarify_scene::task::{AmbiguityKind, Task, always_feasible, generate, spec_text};

/// How many of the best candidates the top-k recall looks at.
const TOP_K: usize = 3;

const DOMAINS: [Domain; 4] = [Domain::Panda, Domain::School, Domain::Factory, Domain::City];

/// One fact of φ* that the instruction states.
#[derive(Debug, Clone, PartialEq)]
enum Fact {
    /// A goal named by a description that fits only it.
    Goal(String),
    /// A goal's time window (as written: relative inside a sequence).
    Window(String, Interval),
    /// A goal with no deadline, in a task whose timing was said.
    Untimed(String),
    /// How long to stay at a goal.
    Stay(String, f64),
    /// One goal before another.
    Order(String, String),
    /// Some goals are alternatives.
    Choice,
    /// A goal visited again and again.
    Repeat(String),
    /// A referent kept clear of.
    Avoid(String),
}

impl Fact {
    fn kind(&self) -> &'static str {
        match self {
            Fact::Goal(_) => "goal",
            Fact::Window(..) => "window",
            Fact::Untimed(_) => "untimed",
            Fact::Stay(..) => "stay",
            Fact::Order(..) => "order",
            Fact::Choice => "choice",
            Fact::Repeat(_) => "repeat",
            Fact::Avoid(_) => "avoid",
        }
    }

    /// Whether a candidate's aspects carry this fact.
    fn holds_in(&self, a: &Aspects, horizon: f64) -> bool {
        let same = |x: f64, y: f64| (x - y).abs() < 1e-6;
        match self {
            Fact::Goal(g) => a.goals.contains_key(g),
            Fact::Window(g, w) => a
                .goals
                .get(g)
                .and_then(|x| x.window)
                .is_some_and(|x| same(x.lo, w.lo) && same(x.hi, w.hi)),
            Fact::Untimed(g) => a.goals.get(g).is_some_and(|x| untimed(x.window, horizon)),
            Fact::Stay(g, d) => a
                .goals
                .get(g)
                .and_then(|x| x.stay)
                .is_some_and(|s| same(s, *d)),
            Fact::Order(e, l) => a.before.contains(&(e.clone(), l.clone())),
            Fact::Choice => a.choice,
            Fact::Repeat(g) => a.repeat.contains(g),
            Fact::Avoid(z) => a.avoid.contains(z),
        }
    }
}

/// A window that says no deadline: the whole horizon, as [`Aspects::of`] normalises it.
fn untimed(w: Option<Interval>, horizon: f64) -> bool {
    w.is_none_or(|w| w.lo <= 1e-9 && w.hi >= horizon - 1e-9)
}

/// Which parts of φ* the instruction leaves out, read from `task.hidden`.
#[derive(Default)]
struct Hidden {
    /// Goals or obstacles named by a description that fits several objects.
    vague: BTreeSet<String>,
    /// Goals never named (alternatives left out).
    unnamed: BTreeSet<String>,
    /// Goals whose window or stay was left out.
    timing: BTreeSet<String>,
    /// Ordered pairs left out.
    order: BTreeSet<(String, String)>,
    /// Whether the alternatives were left out.
    choice: bool,
    /// Repeated goals left out.
    repeat: BTreeSet<String>,
    /// Avoidances left out.
    avoid: BTreeSet<String>,
}

/// The referent ids a hidden fact's words name.
fn ids_in(text: &str, known: &BTreeSet<String>) -> Vec<String> {
    text.split(|c: char| !(c.is_alphanumeric() || c == '_'))
        .filter(|w| known.contains(*w))
        .map(str::to_string)
        .collect()
}

impl Hidden {
    fn of(task: &Task, known: &BTreeSet<String>) -> Self {
        let mut h = Hidden::default();
        for fact in &task.hidden {
            let f = fact.fact.as_str();
            if fact.kind == AmbiguityKind::Referential {
                // "\"phrase\" means ID, not OTHERS"
                if let Some(rest) = f.rsplit_once("\" means ").map(|(_, r)| r)
                    && let Some((id, _)) = rest.split_once(", not ")
                {
                    h.vague.insert(id.to_string());
                }
            } else if let Some(rest) = f.strip_prefix("keep away from ") {
                h.avoid.extend(ids_in(rest, known));
            } else if let Some(rest) = f.strip_prefix("reach ") {
                h.timing.extend(ids_in(rest, known).into_iter().take(1));
            } else if let Some(rest) = f.strip_prefix("stay at ") {
                h.timing.extend(ids_in(rest, known).into_iter().take(1));
            } else if let Some(rest) = f.strip_prefix("the order ") {
                let ids = ids_in(rest, known);
                for (i, a) in ids.iter().enumerate() {
                    for b in &ids[i + 1..] {
                        h.order.insert((a.clone(), b.clone()));
                    }
                }
            } else if let Some((a, b)) = f.split_once(" must be reached before ") {
                let b = b.trim_end_matches(" is entered");
                h.order.insert((a.to_string(), b.to_string()));
            } else if let Some(rest) = f.strip_prefix("instead of ") {
                h.choice = true;
                if let Some((_, others)) = rest.split_once(", ") {
                    h.unnamed.extend(ids_in(others, known));
                }
            } else if let Some(rest) = f.strip_prefix("keep returning to ") {
                h.repeat.extend(ids_in(rest, known));
            } else {
                panic!("a hidden fact this measurement cannot read: {fact}");
            }
        }
        h
    }
}

/// Every fact of φ* the instruction states.
fn stated_facts(task: &Task, vocab: &Vocabulary) -> Vec<Fact> {
    let truth = Aspects::of(&task.spec, vocab);
    let known: BTreeSet<String> = vocab.referents.iter().map(|r| r.id.clone()).collect();
    let hidden = Hidden::of(task, &known);
    // a fact about a goal the words do not pin down cannot be checked by id
    let named = |g: &String| !hidden.vague.contains(g) && !hidden.unnamed.contains(g);
    let stl = matches!(task.spec, clarify_logic::Spec::Stl(_));
    let timing_said = hidden.timing.is_empty();
    let mut facts = Vec::new();
    for (g, aspect) in truth.goals.iter().filter(|(g, _)| named(g)) {
        facts.push(Fact::Goal(g.clone()));
        if !stl || hidden.timing.contains(g) {
            continue;
        }
        match aspect.window {
            Some(w) if !untimed(Some(w), vocab.horizon) => facts.push(Fact::Window(g.clone(), w)),
            _ if timing_said => facts.push(Fact::Untimed(g.clone())),
            _ => {}
        }
        if let Some(d) = aspect.stay {
            facts.push(Fact::Stay(g.clone(), d));
        }
    }
    for (e, l) in &truth.before {
        if named(e) && named(l) && !hidden.order.contains(&(e.clone(), l.clone())) {
            facts.push(Fact::Order(e.clone(), l.clone()));
        }
    }
    if truth.choice && !hidden.choice {
        facts.push(Fact::Choice);
    }
    for g in truth.repeat.iter().filter(|g| named(g)) {
        if !hidden.repeat.contains(g) {
            facts.push(Fact::Repeat(g.clone()));
        }
    }
    for z in &truth.avoid {
        if !hidden.vague.contains(z) && !hidden.avoid.contains(z) {
            facts.push(Fact::Avoid(z.clone()));
        }
    }
    facts
}

/// Counts of stated facts and how many the best / top-k candidates carry.
#[derive(Default, Clone, Copy)]
struct Count {
    total: usize,
    top1: usize,
    topk: usize,
}

impl Count {
    fn add(&mut self, top1: bool, topk: bool) {
        self.total += 1;
        self.top1 += usize::from(top1);
        self.topk += usize::from(topk);
    }

    fn recall(&self) -> f64 {
        if self.total == 0 {
            1.0
        } else {
            self.top1 as f64 / self.total as f64
        }
    }

    fn cell(&self) -> String {
        if self.total == 0 {
            return format!("{:>19}", "-");
        }
        let pct = |k: usize| 100.0 * k as f64 / self.total as f64;
        format!(
            "{:5.1}/{:5.1} ({:4})",
            pct(self.top1),
            pct(self.topk),
            self.total
        )
    }
}

const KINDS: [&str; 8] = [
    "goal", "window", "untimed", "stay", "order", "choice", "repeat", "avoid",
];

/// Per-domain counts: by fact kind, over all facts, and whole tasks with every fact right.
#[derive(Default)]
struct DomainTally {
    kinds: BTreeMap<&'static str, Count>,
    all: Count,
    tasks: Count,
}

fn measure(domain: Domain, n: u64, verbose: bool) -> DomainTally {
    let mut tally = DomainTally::default();
    for seed in 0..n {
        let Ok((task, _)) = generate(domain, None, seed, &mut always_feasible) else {
            continue;
        };
        let vocab = Vocabulary::from_scene(&task.scene);
        let analysis = analyse(&vocab, &task.instruction);
        let candidates = build(&vocab, &analysis, &[], CandidateConfig::default());
        let aspects: Vec<Aspects> = candidates
            .iter()
            .take(TOP_K)
            .map(|c| Aspects::of(&c.spec, &vocab))
            .collect();
        let facts = stated_facts(&task, &vocab);
        let mut missed = Vec::new();
        let (mut task_top1, mut task_topk) = (true, true);
        for fact in &facts {
            let top1 = aspects
                .first()
                .is_some_and(|a| fact.holds_in(a, vocab.horizon));
            let topk = aspects.iter().any(|a| fact.holds_in(a, vocab.horizon));
            tally.kinds.entry(fact.kind()).or_default().add(top1, topk);
            tally.all.add(top1, topk);
            task_top1 &= top1;
            task_topk &= topk;
            if !top1 {
                missed.push(fact);
            }
        }
        tally.tasks.add(task_top1, task_topk);
        if verbose && !missed.is_empty() {
            println!(
                "--- {} seed {seed} [{:?}]\n  {}\n  truth  {}\n  missed {missed:?}",
                domain.name(),
                task.family,
                task.instruction,
                task.spec_text()
            );
            for h in &task.hidden {
                println!("  hidden {h}");
            }
            for c in candidates.iter().take(TOP_K) {
                println!("  cand   {} ({})", spec_text(&c.spec), c.prior);
            }
        }
    }
    tally
}

fn report(n: u64) -> Vec<(Domain, DomainTally)> {
    let verbose = std::env::var("CLARIFY_FACTS_VERBOSE").is_ok();
    let tallies: Vec<(Domain, DomainTally)> = DOMAINS
        .iter()
        .map(|&d| (d, measure(d, n, verbose)))
        .collect();
    println!("stated-fact recall, top-1/top-{TOP_K} % (facts), {n} seeds per domain");
    print!("{:9}", "kind");
    for (d, _) in &tallies {
        print!(" | {:>19}", d.name());
    }
    println!();
    let rows = KINDS
        .iter()
        .map(|k| (*k, None))
        .chain([("all facts", Some(false)), ("all right", Some(true))]);
    for (name, whole) in rows {
        print!("{name:9}");
        for (_, t) in &tallies {
            let c = match whole {
                None => t.kinds.get(name).copied().unwrap_or_default(),
                Some(false) => t.all,
                Some(true) => t.tasks,
            };
            print!(" | {}", c.cell());
        }
        println!();
    }
    tallies
}

#[test]
fn the_best_candidate_carries_what_the_instruction_states() {
    for (domain, tally) in report(60) {
        let recall = tally.all.recall();
        assert!(
            recall >= 0.98,
            "{}: the best candidate carries only {:.1}% of the stated facts",
            domain.name(),
            100.0 * recall
        );
    }
}

#[test]
#[ignore = "measurement: prints stated-fact recall over many generated tasks"]
fn stated_fact_recall_on_many_generated_tasks() {
    let n = std::env::var("CLARIFY_FACTS_N")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(300);
    report(n);
}
