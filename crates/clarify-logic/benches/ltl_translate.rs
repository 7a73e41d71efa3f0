//! LTL translation: automaton sizes for the Lang2LTL pattern families next to the known
//! minimal sizes, then criterion timings of LTL → Büchi and LTLf → DFA for n = 1..5.
//!
//! Run: `cargo bench -p clarify-logic --bench ltl_translate` (the size table is printed first;
//! `-- --test` prints it and runs each benchmark once).

use std::hint::black_box;
use std::time::Duration;

use clarify_logic::ltl::patterns::Pattern;
use clarify_logic::ltl::{Buchi, Dfa, DfaMode};
use criterion::{BenchmarkId, Criterion, criterion_group};

/// The minimal complete LTLf DFA sizes (MONA, reference notes), where known.
fn minimal_dfa(p: Pattern, n: usize) -> Option<usize> {
    Some(match p {
        Pattern::Visit => 1 << n,
        Pattern::SequencedVisit => n + 1,
        Pattern::OrderedVisit if n >= 2 => n + 2,
        Pattern::StrictlyOrderedVisit if n >= 2 => 2 * n + 1,
        Pattern::LowerRestrictedAvoidance => 2 * n,
        Pattern::UpperRestrictedAvoidance | Pattern::ExactRestrictedAvoidance => 2 * n + 2,
        _ => return None,
    })
}

/// The minimal Büchi sizes known from the literature (Cichoń et al. 2009).
fn minimal_buchi(p: Pattern, n: usize) -> Option<usize> {
    match p {
        Pattern::Visit => Some(1 << n),
        Pattern::Patrolling => Some(n + 1),
        _ => None,
    }
}

fn show(x: Option<usize>) -> String {
    x.map_or("-".into(), |v| v.to_string())
}

fn print_size_table() {
    println!(
        "| family | n | formula size | BA states | BA edges | min BA | DFA states | min DFA |"
    );
    println!("|---|---|---|---|---|---|---|---|");
    for p in Pattern::ALL {
        for n in 1..=6 {
            let f = p.formula(n);
            let ba = Buchi::from_ltl(&f).ok();
            let dfa = Dfa::new(&f, DfaMode::Ltlf).ok();
            println!(
                "| {} | {n} | {} | {} | {} | {} | {} | {} |",
                p.name(),
                f.size(),
                show(ba.as_ref().map(Buchi::num_states)),
                show(ba.as_ref().map(Buchi::num_edges)),
                show(minimal_buchi(p, n)),
                show(dfa.as_ref().map(Dfa::num_states)),
                show(minimal_dfa(p, n)),
            );
        }
    }
}

fn translation(c: &mut Criterion) {
    let mut group = c.benchmark_group("ltl_to_buchi");
    group.measurement_time(Duration::from_secs(1));
    group.warm_up_time(Duration::from_millis(300));
    group.sample_size(20);
    for p in Pattern::ALL {
        for n in 1..=5 {
            let f = p.formula(n);
            group.bench_with_input(BenchmarkId::new(p.name(), n), &f, |b, f| {
                b.iter(|| Buchi::from_ltl(black_box(f)).map(|ba| ba.num_states()))
            });
        }
    }
    group.finish();
    let mut group = c.benchmark_group("ltlf_to_dfa");
    group.measurement_time(Duration::from_secs(1));
    group.warm_up_time(Duration::from_millis(300));
    group.sample_size(20);
    for p in Pattern::ALL {
        for n in 1..=5 {
            let f = p.formula(n);
            group.bench_with_input(BenchmarkId::new(p.name(), n), &f, |b, f| {
                b.iter(|| Dfa::new(black_box(f), DfaMode::Ltlf).map(|d| d.num_states()))
            });
        }
    }
    group.finish();
}

criterion_group!(benches, translation);

fn main() {
    print_size_table();
    benches();
    Criterion::default().configure_from_args().final_summary();
}
