//! Measurements reported in the closing note of issue 11 (ignored by default; they print):
//! `cargo test --release -p clarify-lang --test measure -- --ignored --nocapture`
//! (`CLARIFY_MEASURE_N` sets the number of generated tasks per domain, default 500).

use clarify_bal::LanguageModule;
use clarify_lang::aspects::{Aspects, same_task};
use clarify_lang::{OfflineConfig, OfflineLanguage};
use clarify_scene::Domain;
use clarify_scene::task::{always_feasible, generate};

fn n_tasks() -> u64 {
    std::env::var("CLARIFY_MEASURE_N")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(500)
}

#[test]
#[ignore = "measurement: prints containment of φ* in the initial candidate set"]
fn initial_candidates_contain_the_truth_on_generated_tasks() {
    let verbose = std::env::var("CLARIFY_MEASURE_VERBOSE").is_ok();
    for domain in [Domain::Panda, Domain::City, Domain::School, Domain::Factory] {
        let (mut exact, mut untimed, mut goals, mut total) = (0, 0, 0, 0);
        for seed in 0..n_tasks() {
            let Ok((task, _)) = generate(domain, None, seed, &mut always_feasible) else {
                continue;
            };
            total += 1;
            let mut lang = OfflineLanguage::new(&task.scene, OfflineConfig::default());
            let cands = lang.propose(&task.instruction).unwrap_or_default();
            let v = lang.vocabulary().clone();
            let truth = Aspects::of(&task.spec, &v);
            let hit = cands.iter().any(|c| same_task(&c.spec, &task.spec));
            let strip = |a: &Aspects| {
                let mut a = a.clone();
                for g in a.goals.values_mut() {
                    g.window = None;
                    g.stay = None;
                }
                a
            };
            let hit_untimed = cands
                .iter()
                .any(|c| strip(&Aspects::of(&c.spec, &v)) == strip(&truth));
            let hit_goals = cands
                .iter()
                .any(|c| Aspects::of(&c.spec, &v).goals.keys().eq(truth.goals.keys()));
            exact += usize::from(hit);
            untimed += usize::from(hit_untimed);
            goals += usize::from(hit_goals);
            if verbose && !hit_untimed {
                println!(
                    "--- {} seed {seed} [{:?}]\n  {}\n  truth {}",
                    domain.name(),
                    task.family,
                    task.instruction,
                    task.spec_text()
                );
                for c in cands.iter().take(3) {
                    println!(
                        "  cand  {} ({})",
                        clarify_scene::task::spec_text(&c.spec),
                        c.prior
                    );
                }
            }
        }
        let pct = |k: usize| 100.0 * k as f64 / total.max(1) as f64;
        println!(
            "{:8} tasks {total:4}  exact {:5.1}%  up-to-timing {:5.1}%  goal set {:5.1}%",
            domain.name(),
            pct(exact),
            pct(untimed),
            pct(goals)
        );
    }
}
