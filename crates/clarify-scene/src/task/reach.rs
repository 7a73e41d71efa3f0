//! A cheap necessary condition for feasibility: every top-level deadline `F[a,b] reach(o)`
//! must leave time to cover the straight-line distance from the start to o at the robot's
//! top speed. It never rejects a feasible task; compose it before a planner check to skip
//! hopeless candidates: `|s, f| reachable_in_time(s, f) && planner_ok(s, f)`.

use clarify_logic::Spec;
use clarify_logic::stl::Formula;

use crate::geometry::signed_distance;
use crate::model::{Domain, Scene};

/// Top speed used for the bound (m/s): Panda's Cartesian limit 1.7 m/s (libfranka), the
/// Go2's 1.0 m/s research limit (DESIGN §4).
pub fn top_speed(domain: Domain) -> f64 {
    match domain {
        Domain::Panda => 1.7,
        _ => 1.0,
    }
}

/// Whether no top-level deadline is provably too short (LTL specs always pass).
pub fn reachable_in_time(scene: &Scene, spec: &Spec) -> bool {
    let Spec::Stl(f) = spec else {
        return true;
    };
    let conjuncts: Vec<&Formula> = match f {
        Formula::And(v) => v.iter().collect(),
        other => vec![other],
    };
    conjuncts.into_iter().all(|c| deadline_ok(scene, c))
}

fn deadline_ok(scene: &Scene, f: &Formula) -> bool {
    match f {
        Formula::Or(v) => v.iter().any(|c| deadline_ok(scene, c)),
        Formula::And(v) => v.iter().all(|c| deadline_ok(scene, c)),
        Formula::Eventually(i, body) => match first_goal(scene, body) {
            Some(distance) => distance / top_speed(scene.domain) <= i.hi + 1e-9,
            None => true,
        },
        _ => true,
    }
}

/// Distance from the start to the first goal the body asks for.
fn first_goal(scene: &Scene, body: &Formula) -> Option<f64> {
    match body {
        Formula::Prop(p) if p.name == scene.goal_predicate() => {
            let object = scene.object(p.args.first()?)?;
            let d = signed_distance(scene.start, &object.geometry, scene.domain.is_site());
            Some(d.max(0.0))
        }
        Formula::Always(_, inner) => first_goal(scene, inner),
        Formula::And(parts) => parts.first().and_then(|p| first_goal(scene, p)),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_far_room_with_an_early_deadline_is_rejected_and_a_late_one_kept() {
        let scene = crate::sites::school().expect("school");
        let far = |hi: f64| Spec::Stl(Formula::eventually(0.0, hi, Formula::prop("at", "lobby")));
        // The start is about 36 m from the lobby.
        assert!(!reachable_in_time(&scene, &far(10.0)));
        assert!(reachable_in_time(&scene, &far(60.0)));
    }

    #[test]
    fn a_disjunction_passes_if_one_branch_is_reachable() {
        let scene = crate::sites::school().expect("school");
        let spec = Spec::Stl(Formula::Or(vec![
            Formula::eventually(0.0, 5.0, Formula::prop("at", "lobby")),
            Formula::eventually(0.0, 5.0, Formula::prop("at", "main_corridor")),
        ]));
        assert!(reachable_in_time(&scene, &spec));
    }
}
