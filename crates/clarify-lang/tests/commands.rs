//! Hand-written commands (tests/data/commands.tsv): the offline module's initial candidate
//! set should contain the intended specification for most of them, usually as the best one.
//! The rates printed here are the ones reported in the closing note of issue 11.

use std::collections::BTreeMap;

use clarify_bal::LanguageModule;
use clarify_lang::aspects::same_task;
use clarify_lang::{OfflineConfig, OfflineLanguage};
use clarify_logic::Spec;
use clarify_scene::Scene;

fn expected(scene: &Scene, text: &str) -> Spec {
    if scene.domain == clarify_scene::Domain::City {
        Spec::Ltl(clarify_logic::ltl::parse(text).expect("commands.tsv holds valid LTL"))
    } else {
        Spec::Stl(clarify_logic::stl::parse(text).expect("commands.tsv holds valid STL"))
    }
}

#[test]
fn hand_written_commands_are_mostly_understood() {
    let data = include_str!("data/commands.tsv");
    let mut scenes: BTreeMap<String, Scene> = BTreeMap::new();
    let (mut total, mut contained, mut top) = (0usize, 0usize, 0usize);
    let mut misses = Vec::new();
    for line in data
        .lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
    {
        let fields: Vec<&str> = line.split('\t').collect();
        assert_eq!(fields.len(), 3, "three tab-separated fields: {line}");
        let scene = scenes
            .entry(fields[0].to_string())
            .or_insert_with(|| clarify_scene::load(fields[0]).expect("built-in scene"))
            .clone();
        let want = expected(&scene, fields[2]);
        let mut lang = OfflineLanguage::new(&scene, OfflineConfig::default());
        let cands = lang
            .propose(fields[1])
            .expect("every command grounds something");
        total += 1;
        if cands.iter().any(|c| same_task(&c.spec, &want)) {
            contained += 1;
        } else {
            misses.push(format!("{} | {}", fields[0], fields[1]));
        }
        top += usize::from(same_task(&cands[0].spec, &want));
    }
    let rate = contained as f64 / total as f64;
    println!(
        "hand-written commands: {total}, intended spec in initial set {:.1}%, best candidate {:.1}%",
        100.0 * rate,
        100.0 * top as f64 / total as f64
    );
    for m in &misses {
        println!("  missed: {m}");
    }
    assert!(total >= 100);
    assert!(rate >= 0.7, "only {contained}/{total} contained");
}

#[test]
fn a_reading_that_puts_the_robot_at_a_place_before_it_moves_does_not_ground() {
    let scene = clarify_scene::load("city:boston").expect("built-in scene");
    let mut lang = OfflineLanguage::new(&scene, OfflineConfig::default());
    lang.propose("go to Panera Bread and then the supermarket")
        .expect("grounds");
    let ltl = |text: &str| Spec::Ltl(clarify_logic::ltl::parse(text).expect("valid LTL"));
    let plain = ltl("F (panera_bread & F jiaho_supermarket)");
    assert!(lang.ground(&plain).is_some());
    // What a far-off latent sample decodes to: the same task with a bare conjunct, which
    // would require starting at Panera Bread (the robot never does).
    for run_on in [
        "F (panera_bread & F jiaho_supermarket) & panera_bread",
        "(F jiaho_supermarket | panera_bread) & F panera_bread",
        "panera_bread U F jiaho_supermarket",
    ] {
        assert!(lang.ground(&ltl(run_on)).is_none(), "{run_on} grounded");
    }
    // A place under a temporal operator, or only negated at the start, is fine.
    for fine in [
        "(!jiaho_supermarket U panera_bread) & F jiaho_supermarket",
        "G F panera_bread & F jiaho_supermarket",
    ] {
        assert!(lang.ground(&ltl(fine)).is_some(), "{fine} did not ground");
    }
}
