//! Planner selection: by name (`gradient`, `milp`, `automaton`) or automatically from the scene's
//! domain and the spec's logic (`auto`): Panda STL → gradient, Go2 sites STL → milp, City LTL →
//! automaton. The automatic choice falls back to the MILP planner (the Panda TCP as a point) when
//! the gradient planner reports the spec unsupported.

use std::str::FromStr;

use clarify_logic::Spec;
use clarify_scene::{Domain, Scene};

use super::{Plan, PlanError, PlanOptions, Planner};
use crate::automaton::AutomatonPlanner;
use crate::gradient::GradientPlanner;
use crate::milp::MilpPlanner;

/// Which planner to run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum PlannerKind {
    /// Pick by domain and spec fragment.
    Auto,
    /// Smooth-robustness optimisation (Panda).
    Gradient,
    /// Big-M MILP over linear dynamics (Go2 sites; Panda TCP as a point).
    Milp,
    /// Automaton × transition-system product search (City).
    Automaton,
}

impl PlannerKind {
    /// The name the CLI and the journal use.
    pub fn name(self) -> &'static str {
        match self {
            PlannerKind::Auto => "auto",
            PlannerKind::Gradient => "gradient",
            PlannerKind::Milp => "milp",
            PlannerKind::Automaton => "automaton",
        }
    }

    /// The planner `auto` picks for this scene and spec.
    pub fn select(scene: &Scene, spec: &Spec) -> PlannerKind {
        match (spec, scene.domain) {
            (Spec::Ltl(_), _) | (_, Domain::City) => PlannerKind::Automaton,
            (Spec::Stl(_), Domain::Panda) => PlannerKind::Gradient,
            (Spec::Stl(_), Domain::School | Domain::Factory) => PlannerKind::Milp,
        }
    }
}

impl FromStr for PlannerKind {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.trim().to_ascii_lowercase().as_str() {
            "auto" => Ok(PlannerKind::Auto),
            "gradient" => Ok(PlannerKind::Gradient),
            "milp" => Ok(PlannerKind::Milp),
            "automaton" => Ok(PlannerKind::Automaton),
            other => Err(format!(
                "unknown planner `{other}`; use auto, gradient, milp or automaton"
            )),
        }
    }
}

/// Every planner behind one [`Planner`], dispatching on a [`PlannerKind`].
#[derive(Debug, Clone)]
pub struct AutoPlanner {
    /// Which planner to run (`Auto` picks per call).
    pub kind: PlannerKind,
    /// The Panda planner.
    pub gradient: GradientPlanner,
    /// The linear-dynamics planner.
    pub milp: MilpPlanner,
    /// The graph planner (its translation cache is shared by clones).
    pub automaton: AutomatonPlanner,
}

impl AutoPlanner {
    /// A dispatcher for `kind` with every planner at its defaults.
    pub fn new(kind: PlannerKind) -> Self {
        AutoPlanner {
            kind,
            gradient: GradientPlanner::default(),
            milp: MilpPlanner::new(),
            automaton: AutomatonPlanner::new(),
        }
    }

    fn run(
        &self,
        kind: PlannerKind,
        scene: &Scene,
        spec: &Spec,
        options: &PlanOptions,
    ) -> Result<Plan, PlanError> {
        match kind {
            PlannerKind::Gradient => self.gradient.plan(scene, spec, options),
            PlannerKind::Milp => self.milp.plan(scene, spec, options),
            PlannerKind::Automaton => self.automaton.plan(scene, spec, options),
            PlannerKind::Auto => {
                let chosen = PlannerKind::select(scene, spec);
                match self.run(chosen, scene, spec, options) {
                    Err(PlanError::Unsupported(why)) if chosen == PlannerKind::Gradient => self
                        .run(PlannerKind::Milp, scene, spec, options)
                        .map_err(|e| match e {
                            PlanError::Unsupported(also) => {
                                PlanError::Unsupported(format!("gradient: {why}; milp: {also}"))
                            }
                            other => other,
                        }),
                    result => result,
                }
            }
        }
    }
}

impl Default for AutoPlanner {
    fn default() -> Self {
        AutoPlanner::new(PlannerKind::Auto)
    }
}

impl Planner for AutoPlanner {
    fn name(&self) -> &'static str {
        self.kind.name()
    }

    fn plan(&self, scene: &Scene, spec: &Spec, options: &PlanOptions) -> Result<Plan, PlanError> {
        self.run(self.kind, scene, spec, options)
    }
}

#[cfg(test)]
mod tests {
    use clarify_logic::ltl::Ltl;
    use clarify_logic::stl::Formula;

    use super::*;

    #[test]
    fn auto_picks_the_planner_by_domain_and_logic() {
        let stl = Spec::Stl(Formula::prop("reach", "x"));
        let ltl = Spec::Ltl(Ltl::prop("x"));
        let mut scene = clarify_scene::panda::generate(0).expect("scene");
        assert_eq!(PlannerKind::select(&scene, &stl), PlannerKind::Gradient);
        assert_eq!(PlannerKind::select(&scene, &ltl), PlannerKind::Automaton);
        scene.domain = Domain::School;
        assert_eq!(PlannerKind::select(&scene, &stl), PlannerKind::Milp);
        scene.domain = Domain::City;
        assert_eq!(PlannerKind::select(&scene, &ltl), PlannerKind::Automaton);
    }

    #[test]
    fn planner_names_parse_and_unknown_names_are_rejected() {
        for kind in [
            PlannerKind::Auto,
            PlannerKind::Gradient,
            PlannerKind::Milp,
            PlannerKind::Automaton,
        ] {
            assert_eq!(kind.name().parse::<PlannerKind>(), Ok(kind));
        }
        assert!("simplex".parse::<PlannerKind>().is_err());
    }

    #[test]
    fn auto_plans_a_panda_task_with_the_gradient_planner() {
        let scene = clarify_scene::panda::generate(1).expect("scene");
        let goal = scene.goal_ids()[0].to_string();
        let spec = Spec::Stl(Formula::eventually(0.0, 3.0, Formula::prop("reach", &goal)));
        let plan = AutoPlanner::default()
            .plan(&scene, &spec, &PlanOptions::default())
            .expect("plans");
        assert_eq!(plan.planner, "gradient");
        assert!(plan.robustness >= 0.0);
    }

    #[test]
    fn auto_plans_a_city_visit_with_the_automaton_planner() {
        let scene = clarify_scene::load("city:boston").expect("city map loads");
        let landmark = scene.goal_ids()[0].to_string();
        let spec = Spec::Ltl(Ltl::finally(Ltl::prop(landmark)));
        let plan = AutoPlanner::default()
            .plan(&scene, &spec, &PlanOptions::default())
            .expect("plans");
        assert_eq!(plan.planner, "automaton");
        assert_eq!(plan.robustness, f64::INFINITY);
    }
}
