//! Algorithm 1 end to end with fakes: convergence, stopping modes, the step-by-step interface,
//! journal replay and resume after a crash.

use std::io::Write;
use std::sync::{Arc, Mutex};

use clarify_bal::fakes::{
    FakeCodec, FakeLanguage, FakePlan, FakePlanner, FakeUser, SilentUser, Universe,
};
use clarify_bal::{
    BalError, Candidate, EpisodeConfig, EpisodeResult, EpisodeState, Journal, Prompt, StopMode,
    StopReason, canonical_formula, parse_journal, resume_episode, run_episode,
};
use clarify_logic::Spec;
use clarify_logic::ltl::Ltl;

#[derive(Clone, Default)]
struct SharedBuf(Arc<Mutex<Vec<u8>>>);

impl Write for SharedBuf {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.0.lock().unwrap().extend_from_slice(buf);
        Ok(buf.len())
    }
    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

impl SharedBuf {
    fn text(&self) -> String {
        String::from_utf8(self.0.lock().unwrap().clone()).unwrap()
    }
}

fn p(i: usize) -> Ltl {
    Ltl::prop(format!("p{i}"))
}

fn f(a: Ltl) -> Ltl {
    Ltl::Finally(Box::new(a))
}

fn formula(l: Ltl) -> String {
    canonical_formula(&Spec::Ltl(l))
}

/// The world: six propositions; the user means "p2, then p4"; the language module proposes
/// near misses (each goal alone, both unordered, a distractor).
fn world() -> (Universe, Vec<Candidate>, String) {
    let universe = Universe::new(6, 16, 11);
    let truth = formula(f(Ltl::and(p(2), f(p(4)))));
    let cand = |l: Ltl, prior: f64| Candidate {
        spec: Spec::Ltl(l),
        prior,
    };
    let initial = vec![
        cand(Ltl::and(f(p(2)), f(p(4))), 0.7),
        cand(f(p(2)), 0.6),
        cand(f(p(4)), 0.5),
        cand(f(p(1)), 0.3),
    ];
    (universe, initial, truth)
}

fn config(stop: StopMode) -> EpisodeConfig {
    EpisodeConfig {
        stop,
        seed: 5,
        ..EpisodeConfig::default()
    }
}

/// Journal lines as JSON values with the (wall-clock) timings removed.
fn without_timings(text: &str) -> Vec<serde_json::Value> {
    fn strip(v: &mut serde_json::Value) {
        match v {
            serde_json::Value::Object(m) => {
                m.remove("timings");
                m.values_mut().for_each(strip);
            }
            serde_json::Value::Array(a) => a.iter_mut().for_each(strip),
            _ => {}
        }
    }
    text.lines()
        .map(|l| {
            let mut v: serde_json::Value = serde_json::from_str(l).unwrap();
            strip(&mut v);
            v
        })
        .collect()
}

#[test]
fn the_loop_converges_on_the_users_task_with_a_simulated_user() {
    let (universe, initial, truth) = world();
    let codec = FakeCodec::new(universe.clone());
    let mut language = FakeLanguage::new(initial, vec![]);
    let mut user = FakeUser::new(universe, &truth);
    let mut planner = FakePlanner::default();
    let result = run_episode(
        &mut language,
        &mut user,
        &codec,
        &mut planner,
        "go to p2 and p4",
        &config(StopMode::Approval),
        None,
    )
    .unwrap();
    assert_eq!(result.formula, truth, "dialogue: {:#?}", result.dialogue);
    assert_eq!(result.reason, StopReason::Approved);
    assert!(result.rounds <= 10);
    assert_eq!(result.rounds, result.dialogue.len());
    assert_eq!(result.plan.unwrap().formula, truth);
    assert!(result.timings.gp_ms > 0.0);
    // φ_best often repeats between rounds; the plan is reused then.
    assert!(planner.calls <= result.rounds + 1);
}

#[test]
fn the_challenger_can_be_a_formula_no_candidate_proposed() {
    let (universe, initial, truth) = world();
    let proposed: Vec<String> = initial.iter().map(|c| canonical_formula(&c.spec)).collect();
    let codec = FakeCodec::new(universe.clone());
    let mut language = FakeLanguage::new(initial, vec![]);
    let mut user = FakeUser::new(universe, &truth);
    let buf = SharedBuf::default();
    run_episode(
        &mut language,
        &mut user,
        &codec,
        &mut FakePlanner::default(),
        "go to p2 and p4",
        &config(StopMode::Budget),
        Some(Journal::to_writer(buf.clone())),
    )
    .unwrap();
    let journal = parse_journal(&buf.text(), "test").unwrap();
    let novel = journal
        .rounds
        .iter()
        .filter_map(|r| r.query.as_ref())
        .filter(|q| !proposed.contains(&q.challenger.formula))
        .count();
    assert!(novel > 0);
}

#[test]
fn budget_mode_asks_exactly_the_budget() {
    let (universe, initial, truth) = world();
    let codec = FakeCodec::new(universe.clone());
    let mut language = FakeLanguage::new(initial, vec![]);
    let mut user = FakeUser::new(universe, &truth);
    let cfg = EpisodeConfig {
        budget: 4,
        ..config(StopMode::Budget)
    };
    let r = run_episode(
        &mut language,
        &mut user,
        &codec,
        &mut FakePlanner::default(),
        "go",
        &cfg,
        None,
    )
    .unwrap();
    assert_eq!(r.reason, StopReason::BudgetExhausted);
    assert_eq!((r.rounds, user.answered), (4, 4));
    // In budget mode the user judges only the final plan.
    assert_eq!(user.judged, 1);
    assert!(r.approved.is_some());
}

#[test]
fn auto_stop_ends_on_an_entropy_plateau_or_the_budget() {
    let (universe, initial, truth) = world();
    let codec = FakeCodec::new(universe.clone());
    let mut language = FakeLanguage::new(initial, vec![]);
    let mut user = FakeUser::new(universe, &truth);
    let cfg = EpisodeConfig {
        budget: 30,
        ..config(StopMode::Auto)
    };
    let r = run_episode(
        &mut language,
        &mut user,
        &codec,
        &mut FakePlanner::default(),
        "go",
        &cfg,
        None,
    )
    .unwrap();
    assert_eq!(r.entropy.len(), r.rounds + 1);
    if r.reason == StopReason::EntropyPlateau {
        // The plateau triggered a read-back of φ_best, and the user's confirmation ended it.
        assert!(r.rounds >= 1);
        let last = r.dialogue.last().expect("a read-back was asked");
        assert!(
            last.question.text.matches(r.formula.as_str()).count() == 2,
            "the last question reads φ_best back: {}",
            last.question.text
        );
    } else {
        assert!(matches!(
            r.reason,
            StopReason::BudgetExhausted | StopReason::NoChallenger
        ));
    }
    assert_eq!(user.judged, 1);
}

#[test]
fn ungroundable_formulas_never_reach_the_user() {
    let (universe, initial, truth) = world();
    let codec = FakeCodec::new(universe.clone());
    let mut language = FakeLanguage::new(initial, vec!["p5".to_string()]);
    let mut user = FakeUser::new(universe, &truth);
    let buf = SharedBuf::default();
    run_episode(
        &mut language,
        &mut user,
        &codec,
        &mut FakePlanner::default(),
        "go",
        &config(StopMode::Budget),
        Some(Journal::to_writer(buf.clone())),
    )
    .unwrap();
    let journal = parse_journal(&buf.text(), "test").unwrap();
    for r in &journal.rounds {
        if let Some(q) = &r.query {
            assert!(
                !q.challenger.formula.contains("p5"),
                "{}",
                q.challenger.formula
            );
            assert!(q.pool.grounded < q.pool.decoded || q.pool.decoded == 0);
        }
    }
}

#[test]
fn replaying_a_journal_reproduces_the_episode_exactly() {
    let (universe, initial, truth) = world();
    let codec = FakeCodec::new(universe.clone());
    let first = SharedBuf::default();
    let r1 = run_episode(
        &mut FakeLanguage::new(initial.clone(), vec![]),
        &mut FakeUser::new(universe.clone(), &truth),
        &codec,
        &mut FakePlanner::default(),
        "go to p2 and p4",
        &config(StopMode::Approval),
        Some(Journal::to_writer(first.clone())),
    )
    .unwrap();
    assert!(r1.rounds >= 2, "the episode should need a few questions");
    let recorded = parse_journal(&first.text(), "first").unwrap();
    assert!(recorded.end.is_some());
    let second = SharedBuf::default();
    let r2 = resume_episode(
        &mut FakeLanguage::new(initial, vec![]),
        &mut SilentUser,
        &codec,
        &mut FakePlanner::default(),
        recorded,
        Some(Journal::to_writer(second.clone())),
    )
    .unwrap();
    assert_eq!(
        without_timings(&first.text()),
        without_timings(&second.text())
    );
    assert_eq!(r2.formula, r1.formula);
    assert_eq!(r2.dialogue, r1.dialogue);
    assert_eq!(r2.replayed_rounds, r1.rounds + 1);
}

#[test]
fn a_crashed_episode_resumes_without_asking_answered_questions_again() {
    let (universe, initial, truth) = world();
    let codec = FakeCodec::new(universe.clone());
    let cfg = EpisodeConfig {
        budget: 6,
        ..config(StopMode::Budget)
    };
    let full = SharedBuf::default();
    let reference = run_episode(
        &mut FakeLanguage::new(initial.clone(), vec![]),
        &mut FakeUser::new(universe.clone(), &truth),
        &codec,
        &mut FakePlanner::default(),
        "go",
        &cfg,
        Some(Journal::to_writer(full.clone())),
    )
    .unwrap();
    assert_eq!(reference.rounds, 6);
    // The crash: header and three rounds on disk, then half of the fourth line.
    let text = full.text();
    let lines: Vec<&str> = text.lines().collect();
    let mut crashed: String = lines[..4].iter().map(|l| format!("{l}\n")).collect();
    crashed.push_str(&lines[4][..lines[4].len() / 2]);
    let dir = std::env::temp_dir().join(format!("clarify-bal-resume-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("episode.jsonl");
    std::fs::write(&path, &crashed).unwrap();
    let previous = clarify_bal::read_journal(&path).unwrap();
    assert_eq!(previous.rounds.len(), 3);
    assert!(previous.end.is_none());
    let mut user = FakeUser::new(universe, &truth);
    let resumed = resume_episode(
        &mut FakeLanguage::new(initial, vec![]),
        &mut user,
        &codec,
        &mut FakePlanner::default(),
        previous,
        Some(Journal::create(&path).unwrap()),
    )
    .unwrap();
    assert_eq!(
        user.answered, 3,
        "only the three unanswered questions are asked"
    );
    assert_eq!(resumed.replayed_rounds, 3);
    assert_eq!(resumed.formula, reference.formula);
    assert_eq!(resumed.dialogue, reference.dialogue);
    let rewritten = std::fs::read_to_string(&path).unwrap();
    assert_eq!(without_timings(&rewritten), without_timings(&text));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn the_episode_can_be_driven_step_by_step() {
    let (universe, initial, truth) = world();
    let codec = FakeCodec::new(universe.clone());
    let mut user = FakeUser::new(universe, &truth);
    let mut state = EpisodeState::new(
        FakeLanguage::new(initial, vec![]),
        &codec,
        FakePlanner::default(),
        "go to p2 and p4",
        config(StopMode::Approval),
        None,
    )
    .unwrap();
    assert!(matches!(
        state.give_answer("best=1 challenger=0"),
        Err(BalError::WrongPhase { .. })
    ));
    let mut prompt = state.next_prompt().unwrap();
    let mut steps = 0;
    loop {
        steps += 1;
        assert!(steps < 40);
        prompt = match prompt {
            Prompt::Approval { formula, .. } => {
                assert!(matches!(
                    state.give_answer("x"),
                    Err(BalError::WrongPhase { .. })
                ));
                state.approve(formula == truth).unwrap()
            }
            Prompt::Question {
                question,
                best,
                challenger,
                ..
            } => {
                assert_ne!(canonical_formula(&best), canonical_formula(&challenger));
                assert!(matches!(
                    state.approve(true),
                    Err(BalError::WrongPhase { .. })
                ));
                let a = clarify_bal::User::<clarify_bal::fakes::FakePlan>::answer(
                    &mut user,
                    &question,
                    state.dialogue(),
                )
                .unwrap();
                state.give_answer(&a).unwrap()
            }
            Prompt::Finished { reason } => {
                assert_eq!(reason, StopReason::Approved);
                break;
            }
        };
    }
    // Asking again after the end is harmless.
    assert!(matches!(
        state.next_prompt().unwrap(),
        Prompt::Finished { .. }
    ));
    let result = state.into_result().unwrap();
    assert_eq!(result.formula, truth);
}

#[test]
fn an_unreadable_answer_is_reported_and_the_question_stays_open() {
    let (universe, initial, _) = world();
    let codec = FakeCodec::new(universe);
    let mut state = EpisodeState::new(
        FakeLanguage::new(initial, vec![]),
        &codec,
        FakePlanner::default(),
        "go",
        config(StopMode::Budget),
        None,
    )
    .unwrap();
    let Prompt::Question { question, .. } = state.next_prompt().unwrap() else {
        panic!("budget mode asks a question first");
    };
    assert!(matches!(
        state.give_answer("no idea"),
        Err(BalError::Language {
            stage: "score an answer",
            ..
        })
    ));
    assert!(state.dialogue().is_empty());
    let Prompt::Question {
        question: again, ..
    } = state.next_prompt().unwrap()
    else {
        panic!("the same question is still open");
    };
    assert_eq!(again, question);
    state.give_answer("best=0.5 challenger=0.1").unwrap();
    assert_eq!((state.round(), state.dialogue().len()), (1, 1));
}

#[test]
fn no_candidates_is_an_error_that_names_the_instruction() {
    let (universe, _, _) = world();
    let codec = FakeCodec::new(universe);
    let err = EpisodeState::new(
        FakeLanguage::new(vec![], vec![]),
        &codec,
        FakePlanner::default(),
        "fly to the moon",
        config(StopMode::Approval),
        None,
    )
    .err()
    .unwrap();
    assert!(err.to_string().contains("fly to the moon"));
}

/// An approval-mode episode whose planner reports `fails_on` infeasible.
fn episode_with_a_failing_planner(
    universe: Universe,
    initial: Vec<Candidate>,
    truth: &str,
    fails_on: &str,
    journal: Option<Journal>,
) -> EpisodeResult<FakePlan> {
    let codec = FakeCodec::new(universe.clone());
    let mut user = FakeUser::new(universe, truth);
    let mut planner = FakePlanner {
        fails_on: Some(fails_on.to_string()),
        ..FakePlanner::default()
    };
    run_episode(
        &mut FakeLanguage::new(initial, vec![]),
        &mut user,
        &codec,
        &mut planner,
        "go",
        &config(StopMode::Approval),
        journal,
    )
    .unwrap()
}

#[test]
fn an_unplannable_reading_is_passed_over_for_the_next_best_and_journaled() {
    let (universe, mut initial, truth) = world();
    // The prior's favourite is a near miss the robot cannot realise (say, its second goal is
    // behind a zone it must keep clear of).
    initial.insert(
        0,
        Candidate {
            spec: Spec::Ltl(f(Ltl::and(p(2), f(p(5))))),
            prior: 0.9,
        },
    );
    let first_best = canonical_formula(&initial[0].spec);
    let buf = SharedBuf::default();
    let r = episode_with_a_failing_planner(
        universe,
        initial,
        &truth,
        &first_best,
        Some(Journal::to_writer(buf.clone())),
    );
    let journal = parse_journal(&buf.text(), "test").unwrap();
    // The prior's favourite cannot be planned: round 0 falls back past it, says so, and still
    // shows the user a plan.
    let first = &journal.rounds[0];
    assert_eq!(first.unplannable.len(), 1, "{first:#?}");
    assert_eq!(first.unplannable[0].formula, first_best);
    assert_ne!(first.best.formula, first_best);
    assert!(first.plan.is_some() && first.plan_error.is_none());
    assert!(first.approved.is_some());
    // It is never φ_best again, and later rounds do not plan it again.
    assert!(
        journal
            .rounds
            .iter()
            .all(|round| round.best.formula != first_best)
    );
    assert!(
        journal.rounds[1..]
            .iter()
            .all(|round| round.unplannable.is_empty())
    );
    assert_eq!(r.reason, StopReason::Approved);
    assert_eq!(r.formula, truth);
}

#[test]
fn when_the_users_own_task_cannot_be_planned_the_loop_never_claims_approval() {
    let (universe, initial, truth) = world();
    let r = episode_with_a_failing_planner(universe, initial, &truth, &truth, None);
    assert_ne!(r.reason, StopReason::Approved);
    assert!(r.rounds <= 10);
}

#[test]
fn every_round_of_the_journal_records_what_the_issue_asks_for() {
    let (universe, initial, truth) = world();
    let codec = FakeCodec::new(universe.clone());
    let buf = SharedBuf::default();
    run_episode(
        &mut FakeLanguage::new(initial, vec![]),
        &mut FakeUser::new(universe, &truth),
        &codec,
        &mut FakePlanner::default(),
        "go",
        &config(StopMode::Approval),
        Some(Journal::to_writer(buf.clone())),
    )
    .unwrap();
    let text = buf.text();
    let lines: Vec<serde_json::Value> = text
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(lines[0]["kind"], "header");
    assert_eq!(lines.last().unwrap()["kind"], "end");
    let asked = &lines[1];
    assert_eq!(asked["kind"], "round");
    for key in [
        "candidates",
        "gp",
        "best",
        "entropy",
        "plan",
        "approved",
        "query",
        "question",
        "answer",
        "observations",
        "timings",
    ] {
        assert!(!asked[key].is_null(), "round record lacks {key}: {asked}");
    }
    assert!(
        asked["gp"]["hyperparameters"]["lengthscales"]
            .as_array()
            .unwrap()
            .len()
            == 16
    );
    assert!(asked["query"]["pool_size"].as_u64().unwrap() > 4);
    assert!(asked["query"]["alpha"].as_f64().is_some());
    assert_eq!(asked["observations"].as_array().unwrap().len(), 2);
    assert!(asked["candidates"][0]["prior"].as_f64().is_some());
}
