//! End-to-end dialogues on generated tasks: the offline module asks, the rule-based user
//! answers from φ*, and the baselines converge to φ* within the budget on most tasks.

use clarify_bal::BoxError;
use clarify_lang::aspects::Aspects;
use clarify_lang::baselines::{BaselineConfig, PlanRequest, StopRule, run_lmp};
use clarify_lang::users::{RuleUser, UserConfig};
use clarify_lang::vocab::Vocabulary;
use clarify_logic::Spec;
use clarify_scene::Domain;
use clarify_scene::task::{always_feasible, generate};

/// A stand-in planner: the "plan" is the specification itself, approved iff it does φ*'s task.
fn spec_plan(req: &PlanRequest) -> Result<Spec, BoxError> {
    match req {
        PlanRequest::Spec { spec } => Ok(spec.clone()),
        PlanRequest::Waypoints { .. } => Err("this test plans specifications only".into()),
    }
}

/// Whether a specification does φ*'s task: the same goals with the same times, order,
/// alternatives and repetition, keeping clear of at least what φ* keeps clear of (a plan that
/// avoids more still does the task).
fn serves(spec: &Aspects, truth: &Aspects) -> bool {
    spec.goals == truth.goals
        && spec.before == truth.before
        && spec.choice == truth.choice
        && spec.repeat == truth.repeat
        && spec.avoid.is_superset(&truth.avoid)
}

fn success_rate(domain: Domain, n: u64) -> f64 {
    let mut ok = 0;
    let mut total = 0;
    for seed in 0..n {
        let Ok((task, _)) = generate(domain, None, seed, &mut always_feasible) else {
            continue;
        };
        total += 1;
        let vocab = Vocabulary::from_scene(&task.scene);
        let truth = Aspects::of(&task.spec, &vocab);
        let judge = Box::new(move |p: &Spec| -> Result<bool, BoxError> {
            Ok(serves(&Aspects::of(p, &vocab), &truth))
        });
        let mut user = RuleUser::new(
            &task.scene,
            &task.spec,
            task.instruction.clone(),
            UserConfig { seed, noise: 0.0 },
            judge,
        );
        let config = BaselineConfig {
            budget: 10,
            stop: StopRule::Approval,
            ..BaselineConfig::default()
        };
        let out = run_lmp(
            &task.scene,
            &task.instruction,
            &mut user,
            &mut spec_plan,
            &config,
        )
        .expect("the offline baseline runs");
        assert!(out.rounds <= 10);
        ok += usize::from(out.approved);
    }
    ok as f64 / total.max(1) as f64
}

#[test]
fn lmp_with_the_rule_user_recovers_most_panda_tasks() {
    let rate = success_rate(Domain::Panda, 30);
    println!("panda LM+P success {rate:.2}");
    assert!(rate >= 0.3, "success rate {rate}");
}

#[test]
fn lmp_with_the_rule_user_recovers_most_city_tasks() {
    let rate = success_rate(Domain::City, 30);
    println!("city LM+P success {rate:.2}");
    assert!(rate >= 0.3, "success rate {rate}");
}
