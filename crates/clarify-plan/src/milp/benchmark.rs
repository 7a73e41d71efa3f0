//! stlpy's reach-avoid benchmark as a scene, spec and configuration, so the criterion bench and
//! `bench/stlpy/` solve the same problem.

use std::collections::BTreeMap;

use clarify_logic::stl::Formula;
use clarify_scene::{Domain, Geometry, Scene, SceneObject};

use super::{Backend, Dynamics, DynamicsKind, MilpConfig, Objective, SpeedNorm};

fn rectangle(id: &str, kind: &str, x0: f64, x1: f64, y0: f64, y1: f64) -> SceneObject {
    SceneObject {
        id: id.into(),
        name: id.into(),
        kind: kind.into(),
        attributes: BTreeMap::new(),
        geometry: Geometry::Polygon {
            vertices: vec![[x0, y0], [x1, y0], [x1, y1], [x0, y1]],
        },
    }
}

/// stlpy's `ReachAvoid(goal=(7,8,8,9), obstacle=(3,5,4,6), T)`: `G[0,T] ¬O ∧ F[0,T] G` for
/// `DoubleIntegrator(2)` (forward Euler, dt = 1), x₀ = (1, 2) at rest, |u| ≤ 0.5, |v| ≤ 1 per
/// axis, positions in [0, 10]² (the bounds of stlpy's `examples/reach_avoid.py`).
pub fn stlpy_reach_avoid(t: usize) -> (Scene, Formula, MilpConfig) {
    let scene = Scene {
        name: "stlpy_reach_avoid".into(),
        domain: Domain::School,
        bounds: [[0.0, 0.0, 0.0], [10.0, 10.0, 0.0]],
        start: [1.0, 2.0, 0.0],
        dt: 1.0,
        horizon_steps: t,
        objects: vec![
            rectangle("goal", "room", 7.0, 8.0, 8.0, 9.0),
            rectangle("obstacle", "hazard", 3.0, 5.0, 4.0, 6.0),
        ],
        graph: None,
    };
    let horizon = t as f64;
    let spec = Formula::and(vec![
        Formula::always(0.0, horizon, Formula::prop("avoid", "obstacle")),
        Formula::eventually(0.0, horizon, Formula::prop("at", "goal")),
    ]);
    let config = MilpConfig {
        dynamics: Dynamics {
            kind: DynamicsKind::DoubleIntegrator {
                forward_euler: true,
            },
            dim: 2,
            max_speed: 1.0,
            max_accel: 0.5,
            speed_norm: SpeedNorm::Box,
        },
        robot_radius: 0.0,
        backend: Backend::default(),
        horizon_steps: Some(t),
        objective: Objective::Feasibility,
        max_steps: None,
        deadline_slack: 0.0,
        hard_avoid_kinds: vec![],
        bisection_tolerance: 0.01,
        route_guide: false,
        max_lazy_rounds: None,
    };
    (scene, spec, config)
}
