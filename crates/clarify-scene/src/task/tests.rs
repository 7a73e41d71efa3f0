use super::*;

fn task(domain: Domain, family: Option<Family>, seed: u64) -> Task {
    generate(domain, family, seed, &mut always_feasible)
        .expect("generation succeeds")
        .0
}

#[test]
fn same_seed_gives_the_same_task_bytes() {
    for domain in [Domain::Panda, Domain::City, Domain::School, Domain::Factory] {
        for seed in 0..5 {
            let a = serde_json::to_string(&task(domain, None, seed)).expect("json");
            let b = serde_json::to_string(&task(domain, None, seed)).expect("json");
            assert_eq!(a, b, "{domain:?} seed {seed}");
        }
    }
}

#[test]
fn every_task_hides_something_and_uses_scene_ids() {
    for domain in [Domain::Panda, Domain::City, Domain::School, Domain::Factory] {
        for family in Family::ALL {
            for seed in 0..15 {
                let t = task(domain, Some(family), seed);
                assert!(!t.hidden.is_empty(), "{}", t.instruction);
                assert!(!t.ambiguity.is_empty());
                for id in t.grounding.values() {
                    assert!(t.scene.object(id).is_some(), "{id} not in {}", t.scene.name);
                }
            }
        }
    }
}

#[test]
fn the_feasibility_callback_rejections_are_counted() {
    let mut calls = 0;
    let mut every_other = |_: &Scene, _: &Spec| {
        calls += 1;
        calls % 2 == 0
    };
    let (_, stats) =
        generate(Domain::Panda, Some(Family::Single), 1, &mut every_other).expect("succeeds");
    assert_eq!(stats.rejected_infeasible, 1);
    assert_eq!(stats.accepted, 1);
    assert!((stats.infeasible_rate() - 0.5).abs() < 1e-12);
}

#[test]
fn an_impossible_callback_exhausts_with_an_error() {
    let err = generate(Domain::School, None, 0, &mut |_: &Scene, _: &Spec| false).unwrap_err();
    assert!(matches!(
        err,
        TaskError::Exhausted {
            attempts: MAX_ATTEMPTS,
            ..
        }
    ));
}

#[test]
fn site_specs_use_at_and_avoid_only() {
    for seed in 0..20 {
        let t = task(Domain::Factory, None, seed);
        let Spec::Stl(f) = &t.spec else {
            panic!("sites are STL")
        };
        for p in f.props() {
            assert!(p.name == "at" || p.name == "avoid", "{}", p.key());
        }
    }
}

#[test]
fn instructions_vary_across_seeds() {
    let texts: std::collections::BTreeSet<String> = (0..40)
        .map(|s| task(Domain::School, Some(Family::Single), s).instruction)
        .collect();
    assert!(texts.len() > 30);
    let openings: std::collections::BTreeSet<String> = texts
        .iter()
        .map(|t| t.split_whitespace().take(2).collect::<Vec<_>>().join(" "))
        .collect();
    assert!(openings.len() > 8, "{openings:?}");
}

#[test]
fn every_ground_truth_parses_back_and_is_grounded_in_its_scene() {
    for domain in [Domain::Panda, Domain::City, Domain::School, Domain::Factory] {
        for seed in 0..60 {
            let t = task(domain, None, seed);
            let text = t.spec_text();
            match &t.spec {
                Spec::Stl(f) => {
                    let parsed = clarify_logic::stl::parse(&text).expect("φ* parses");
                    assert_eq!(&parsed, f, "{text}");
                    for p in f.props() {
                        t.scene
                            .proposition_robustness(&p, t.scene.start)
                            .unwrap_or_else(|e| panic!("{text}: {e}"));
                    }
                }
                Spec::Ltl(f) => {
                    let parsed = clarify_logic::ltl::parse(&text).expect("φ* parses");
                    assert_eq!(&parsed, f, "{text}");
                    let graph = t.scene.graph.as_ref().expect("city graph");
                    for p in f.props() {
                        assert!(graph.labels.iter().any(|l| l.contains(&p)), "{p}");
                    }
                }
            }
        }
    }
}

#[test]
fn stl_bounds_are_multiples_of_the_scene_time_step() {
    for domain in [Domain::Panda, Domain::School] {
        for seed in 0..30 {
            let t = task(domain, None, seed);
            let Spec::Stl(f) = &t.spec else {
                panic!("STL domain")
            };
            f.visit(&mut |g| {
                if let Formula::Eventually(i, _) | Formula::Always(i, _) | Formula::Until(i, _, _) =
                    g
                {
                    for x in [i.lo, i.hi] {
                        let k = x / t.scene.dt;
                        assert!((k - k.round()).abs() < 1e-6, "{x}");
                    }
                }
            });
        }
    }
}

#[test]
fn the_ambiguity_mix_covers_all_three_types() {
    let mut counts = std::collections::BTreeMap::new();
    for domain in [Domain::Panda, Domain::City, Domain::School, Domain::Factory] {
        for seed in 0..50 {
            for k in task(domain, None, seed).ambiguity {
                *counts.entry(k).or_insert(0usize) += 1;
            }
        }
    }
    for k in AmbiguityKind::ALL {
        let n = counts.get(&k).copied().unwrap_or(0);
        assert!(n > 40, "{k:?} appears only {n} times in 200 tasks");
    }
}
