//! Grounding and answer parsing on hand-written phrasings (tests/data/grounding.tsv,
//! tests/data/answers.tsv), question generation for every difference type, and the recovery
//! rate of the parser on the rule-based user's own answers.

use std::collections::BTreeMap;

use clarify_bal::User;
use clarify_lang::answer::{interpret, parse};
use clarify_lang::aspects::{Aspects, Difference, differences};
use clarify_lang::constraints::Constraint;
use clarify_lang::grounding::ground_expression;
use clarify_lang::question::Contrast;
use clarify_lang::sketch::{Combine, Goal, Sketch};
use clarify_lang::text::tokens;
use clarify_lang::users::{RuleUser, UserConfig};
use clarify_lang::vocab::Vocabulary;
use clarify_lang::{OfflineConfig, OfflineLanguage};
use clarify_logic::Spec;
use clarify_logic::stl::Interval;
use clarify_scene::Scene;

fn rows(text: &str) -> Vec<Vec<&str>> {
    text.lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
        .map(|l| l.split('\t').collect())
        .collect()
}

#[test]
fn hand_written_referring_expressions_ground_to_the_referent_meant() {
    let mut scenes: BTreeMap<String, Vocabulary> = BTreeMap::new();
    let (mut ok, mut total) = (0, 0);
    let mut misses = Vec::new();
    for r in rows(include_str!("data/grounding.tsv")) {
        let v = scenes.entry(r[0].to_string()).or_insert_with(|| {
            Vocabulary::from_scene(&clarify_scene::load(r[0]).expect("built-in scene"))
        });
        let m = ground_expression(v, &tokens(r[1]));
        let best = m.first().map_or(0.0, |x| x.score);
        let hit = m.iter().any(|x| x.id == r[2] && x.score >= best - 1e-9);
        total += 1;
        if hit {
            ok += 1;
        } else {
            misses.push(format!(
                "{} | {} → {:?}",
                r[0],
                r[1],
                m.iter().take(3).map(|x| &x.id).collect::<Vec<_>>()
            ));
        }
    }
    println!("grounding: {ok}/{total}");
    for m in &misses {
        println!("  missed: {m}");
    }
    assert!(total >= 150);
    assert!(ok as f64 >= 0.9 * total as f64, "{ok}/{total}");
}

fn panda() -> (Scene, Vocabulary) {
    let scene = clarify_scene::load("panda:3").expect("panda:3");
    let v = Vocabulary::from_scene(&scene);
    (scene, v)
}

fn spec(
    v: &Vocabulary,
    goals: &[(&str, Option<Interval>, Option<f64>)],
    combine: Combine,
    avoid: &[&str],
) -> Spec {
    let goals = goals
        .iter()
        .map(|(id, w, s)| Goal {
            id: id.to_string(),
            window: *w,
            stay: *s,
        })
        .collect();
    let mut s = Sketch::new(goals, combine);
    s.avoid = avoid.iter().map(|a| a.to_string()).collect();
    s.compile(v)
}

/// The contrast asked for each attribute of the answers data.
fn contrasts(scene: &Scene, v: &Vocabulary) -> BTreeMap<&'static str, (Contrast, Spec, Spec)> {
    let one = |id| vec![(id, None, None)];
    let pairs: Vec<(&str, Spec, Spec)> = vec![
        (
            "object",
            spec(v, &one("blue_cube"), Combine::All, &[]),
            spec(v, &one("green_cube"), Combine::All, &[]),
        ),
        (
            "avoid",
            spec(v, &one("blue_cube"), Combine::All, &["brown_box"]),
            spec(v, &one("blue_cube"), Combine::All, &[]),
        ),
        (
            "order",
            spec(
                v,
                &[("orange_cube", None, None), ("blue_ball", None, None)],
                Combine::Sequence,
                &[],
            ),
            spec(
                v,
                &[("orange_cube", None, None), ("blue_ball", None, None)],
                Combine::All,
                &[],
            ),
        ),
        (
            "time_window",
            spec(
                v,
                &[("yellow_cylinder", Some(Interval::new(0.0, 2.0)), None)],
                Combine::All,
                &[],
            ),
            spec(v, &one("yellow_cylinder"), Combine::All, &[]),
        ),
        (
            "stay",
            spec(
                v,
                &[("orange_cylinder", None, Some(0.5))],
                Combine::All,
                &[],
            ),
            spec(v, &one("orange_cylinder"), Combine::All, &[]),
        ),
        (
            "choice",
            spec(
                v,
                &[("blue_cube", None, None), ("green_cube", None, None)],
                Combine::All,
                &[],
            ),
            spec(
                v,
                &[("blue_cube", None, None), ("green_cube", None, None)],
                Combine::Any,
                &[],
            ),
        ),
    ];
    // Every kind of question, keep-clear ones included.
    let config = OfflineConfig {
        keep_clear_questions: usize::MAX,
        ..OfflineConfig::default()
    };
    let mut lang = OfflineLanguage::new(scene, config);
    pairs
        .into_iter()
        .enumerate()
        .map(|(i, (k, a, b))| {
            let c = lang.contrast(&a, &b, i);
            assert_eq!(
                c.question.attribute, k,
                "the {k} pair differs by {k}: {}",
                c.question.text
            );
            (k, (c, a, b))
        })
        .collect()
}

fn expected(label: &str, c: &Contrast, v: &Vocabulary) -> Option<Vec<Constraint>> {
    let goal = c.goal.clone().unwrap_or_default();
    Some(match label {
        "opt1" => c.options[0].1.clone(),
        "opt2" => c.options[1].1.clone(),
        "yes" => c.yes.clone(),
        "no" => c.no.clone(),
        "neither" => c.neither.clone(),
        "both" => c.both.clone(),
        "indifferent" => c.indifferent.clone(),
        "none" => vec![],
        "stay:none" => vec![Constraint::Stay { goal, stay: None }],
        other => {
            let (kind, value) = other.split_once(':')?;
            match kind {
                "window" => {
                    let (lo, hi) = value.split_once(',')?;
                    let window = Interval::new(v.snap(lo.parse().ok()?), v.snap(hi.parse().ok()?));
                    vec![Constraint::Window { goal, window }]
                }
                "stay" => vec![Constraint::Stay {
                    goal,
                    stay: Some(v.snap(value.parse().ok()?)),
                }],
                "other" => return None,
                _ => panic!("unknown label {other}"),
            }
        }
    })
}

#[test]
fn hand_written_answers_teach_what_they_say() {
    let (scene, v) = panda();
    let cs = contrasts(&scene, &v);
    let (mut ok, mut total) = (0, 0);
    let mut misses = Vec::new();
    for r in rows(include_str!("data/answers.tsv")) {
        let (c, _, _) = &cs[r[0]];
        let got = interpret(&v, c, &parse(&v, r[1]));
        let hit = match expected(r[2], c, &v) {
            Some(want) => got == want,
            None => {
                let id = r[2].trim_start_matches("other:");
                got.contains(&Constraint::Goal {
                    id: id.into(),
                    wanted: true,
                })
            }
        };
        total += 1;
        if hit {
            ok += 1;
        } else {
            misses.push(format!("{} | {} → {got:?}", r[0], r[1]));
        }
    }
    println!("answers: {ok}/{total}");
    for m in &misses {
        println!("  missed: {m}");
    }
    assert!(total >= 170);
    assert!(ok as f64 >= 0.9 * total as f64, "{ok}/{total}");
}

#[test]
fn each_difference_type_gets_a_question_about_it() {
    let (scene, v) = panda();
    let cs = contrasts(&scene, &v);
    for (k, (c, a, b)) in &cs {
        assert!(
            !c.question.text.contains('('),
            "no formula syntax in {}",
            c.question.text
        );
        assert!(c.question.text.ends_with('?'), "{}", c.question.text);
        let d = differences(&Aspects::of(a, &v), &Aspects::of(b, &v));
        assert_eq!(d[0].attribute(), *k);
    }
    let same = cs["object"].1.clone();
    let mut lang = OfflineLanguage::new(&scene, OfflineConfig::default());
    assert_eq!(lang.contrast(&same, &same, 0).difference, Difference::Same);
}

#[test]
fn questions_vary_in_phrasing_across_rounds() {
    let (scene, v) = panda();
    let a = spec(&v, &[("blue_cube", None, None)], Combine::All, &[]);
    let b = spec(&v, &[("green_cube", None, None)], Combine::All, &[]);
    let mut lang = OfflineLanguage::new(&scene, OfflineConfig::default());
    let texts: std::collections::BTreeSet<String> = (0..12)
        .map(|r| lang.contrast(&a, &b, r).question.text)
        .collect();
    assert!(texts.len() >= 3, "{texts:?}");
}

/// The rule-based user's answers to every kind of question, parsed back: how often the parser
/// recovers the attribute value the user meant (reported in the closing note).
#[test]
fn the_parser_recovers_the_rule_users_intended_answers() {
    let (scene, v) = panda();
    let cs = contrasts(&scene, &v);
    let (mut ok, mut total) = (0, 0);
    for seed in 0..40u64 {
        for (k, (c, a, b)) in &cs {
            // the user means the best candidate on even seeds, the challenger on odd ones
            let truth = if seed % 2 == 0 { a } else { b };
            let judge = Box::new(|_: &Spec| Ok(false));
            let mut user = RuleUser::new(&scene, truth, "", UserConfig { seed, noise: 0.0 }, judge);
            let answer = user.answer(&c.question, &[]).expect("rule user answers");
            let taught = interpret(&v, c, &parse(&v, &answer));
            let ta = Aspects::of(truth, &v);
            let right = !taught.is_empty() && taught.iter().all(|t| t.check(&ta) != Some(false));
            total += 1;
            if right {
                ok += 1;
            } else {
                println!("  {k}: {:?} → {answer:?} → {taught:?}", c.question.text);
            }
        }
    }
    println!("answer-parser recovery on the rule user's answers: {ok}/{total}");
    assert!(ok as f64 >= 0.95 * total as f64);
}
