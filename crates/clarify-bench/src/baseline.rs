//! The LM and LM+P baselines on a benchmark task (paper §V-C). Their dialogue is the offline
//! module's own slot policy (clarify-lang); LM+P hands its final specification to the same
//! planner BAL uses, while LM turns its waypoints straight into a trajectory, with no
//! specification and so no formal guarantee — which is what the baseline measures.

use std::collections::BinaryHeap;
use std::sync::Arc;
use std::time::{Duration, Instant};

use clarify_bal::{BoxError, SpecPlanner};
use clarify_lang::baselines::{BaselineConfig, PlanRequest, StopRule, Waypoint, run_lm, run_lmp};
use clarify_plan::planner::{GraphPath, MetricTrajectory, Plan, SolverStats, Trajectory};
use clarify_scene::task::{Task, spec_text};
use clarify_scene::{Geometry, Scene};

use crate::BenchError;
use crate::episode::{EpisodeSettings, Outcome, simulated_user};
use crate::pipeline::{ScenePlan, ScenePlanner, plan_options, satisfies};
use crate::record::{Exchange, Method, StageTimes, StopMode};

/// Runs a baseline method on `task`.
pub fn run_baseline(
    task: &Task,
    method: Method,
    settings: &EpisodeSettings,
) -> Result<Outcome, BenchError> {
    let start = Instant::now();
    let scene = Arc::new(task.scene.clone());
    let mut user = simulated_user(task, task.seed, settings.user_noise);
    let config = BaselineConfig {
        budget: settings.budget,
        stop: match settings.stop {
            StopMode::Approval => StopRule::Approval,
            StopMode::Auto => StopRule::Auto,
        },
        seed: task.seed,
        ..BaselineConfig::default()
    };
    let mut planner = ScenePlanner::new(scene.clone(), plan_options(task.seed));
    let mut plan_s = 0.0;
    let mut plan = |request: &PlanRequest| -> Result<ScenePlan, BoxError> {
        let t = Instant::now();
        let out = match request {
            PlanRequest::Spec { spec } => planner.plan(spec),
            PlanRequest::Waypoints { stops, .. } => direct_plan(&scene, stops).map(ScenePlan),
        };
        plan_s += t.elapsed().as_secs_f64();
        out
    };
    let outcome = match method {
        Method::Lm => run_lm(&scene, &task.instruction, &mut user, &mut plan, &config),
        Method::Lmp => run_lmp(&scene, &task.instruction, &mut user, &mut plan, &config),
        Method::Bal => return Err(BenchError::Internal("BAL is not a baseline".into())),
    }
    .map_err(|e| BenchError::Episode(format!("{} baseline: {e}", method.title())))?;
    let success = outcome
        .plan
        .as_ref()
        .is_some_and(|p| satisfies(&task.scene, &task.spec, &p.0));
    let total_s = start.elapsed().as_secs_f64();
    Ok(Outcome {
        success,
        rounds: outcome.rounds,
        spec: if method == Method::Lmp {
            spec_text(&outcome.spec)
        } else {
            String::new()
        },
        dialogue: outcome
            .dialogue
            .iter()
            .map(|t| Exchange {
                question: t.question.text.clone(),
                answer: t.answer.clone(),
            })
            .collect(),
        times: StageTimes {
            language_s: (total_s - plan_s).max(0.0),
            plan_s,
            total_s,
            ..StageTimes::default()
        },
        overhead_ms_per_round: 0.0,
        plan: outcome.plan,
        reason: if outcome.approved {
            "approved".into()
        } else {
            "stopped".into()
        },
    })
}

/// The LM baseline's "plan directly": a trajectory through the waypoints, built without a
/// specification (straight segments on metric maps, shortest paths on the City graph).
pub fn direct_plan(scene: &Scene, stops: &[Waypoint]) -> Result<Plan, BoxError> {
    let t = Instant::now();
    let trajectory = match &scene.graph {
        Some(_) => Trajectory::Graph(graph_route(scene, stops)?),
        None => Trajectory::Metric(metric_route(scene, stops)?),
    };
    Ok(Plan {
        planner: "direct".into(),
        trajectory,
        // No specification: nothing to measure robustness against.
        robustness: f64::INFINITY,
        stats: SolverStats {
            status: "waypoints".into(),
            ..SolverStats::default()
        },
        wall_time: Duration::from_secs_f64(t.elapsed().as_secs_f64()),
    })
}

fn centre(scene: &Scene, id: &str) -> Result<[f64; 3], BoxError> {
    let obj = scene
        .object(id)
        .ok_or_else(|| format!("waypoint '{id}' is not in scene {}", scene.name))?;
    Ok(match &obj.geometry {
        Geometry::Sphere { center, .. } | Geometry::Box { center, .. } => *center,
        Geometry::Polygon { vertices } => {
            let n = vertices.len().max(1) as f64;
            let (x, y) = vertices
                .iter()
                .fold((0.0, 0.0), |(x, y), v| (x + v[0], y + v[1]));
            [x / n, y / n, 0.0]
        }
        Geometry::Node { position, .. } => [position[0], position[1], 0.0],
    })
}

/// Key times: each stop's stated time, or evenly spaced over the horizon where unstated; the
/// robot moves in straight lines between stops and holds where asked.
fn metric_route(scene: &Scene, stops: &[Waypoint]) -> Result<MetricTrajectory, BoxError> {
    let n = scene.horizon_steps.max(2);
    let horizon = scene.dt * (n - 1) as f64;
    let mut keys: Vec<(f64, [f64; 3])> = vec![(0.0, scene.start)];
    let k = stops.len().max(1) as f64;
    for (i, stop) in stops.iter().enumerate() {
        let p = centre(scene, &stop.target)?;
        let last_t = keys.last().map(|k| k.0).unwrap_or(0.0);
        let arrive = stop
            .time
            .unwrap_or(horizon * (i as f64 + 1.0) / (k + 1.0))
            .clamp(last_t, horizon);
        keys.push((arrive, p));
        let leave = (arrive + stop.hold.unwrap_or(0.0)).min(horizon);
        keys.push((leave, p));
    }
    let times: Vec<f64> = (0..n).map(|i| i as f64 * scene.dt).collect();
    let positions = times
        .iter()
        .map(|&t| {
            let j = keys.iter().rposition(|k| k.0 <= t).unwrap_or(0);
            match keys.get(j + 1) {
                Some(&(t1, p1)) if t1 > keys[j].0 => {
                    let (t0, p0) = keys[j];
                    let s = (t - t0) / (t1 - t0);
                    [
                        p0[0] + s * (p1[0] - p0[0]),
                        p0[1] + s * (p1[1] - p0[1]),
                        p0[2] + s * (p1[2] - p0[2]),
                    ]
                }
                _ => keys[j].1,
            }
        })
        .collect();
    Ok(MetricTrajectory {
        times,
        positions,
        configurations: Vec::new(),
    })
}

#[derive(PartialEq)]
struct Entry(f64, usize);

impl Eq for Entry {}

impl PartialOrd for Entry {
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for Entry {
    fn cmp(&self, other: &Self) -> std::cmp::Ordering {
        other.0.total_cmp(&self.0).then(other.1.cmp(&self.1))
    }
}

/// Shortest path from `from` to `to` (Dijkstra on edge lengths), `from` excluded.
fn shortest(adj: &[Vec<(usize, f64)>], from: usize, to: usize) -> Option<(Vec<usize>, f64)> {
    let mut dist = vec![f64::INFINITY; adj.len()];
    let mut prev = vec![usize::MAX; adj.len()];
    let mut heap = BinaryHeap::new();
    dist[from] = 0.0;
    heap.push(Entry(0.0, from));
    while let Some(Entry(d, u)) = heap.pop() {
        if u == to {
            break;
        }
        if d > dist[u] {
            continue;
        }
        for &(v, w) in &adj[u] {
            if d + w < dist[v] {
                dist[v] = d + w;
                prev[v] = u;
                heap.push(Entry(d + w, v));
            }
        }
    }
    if !dist[to].is_finite() {
        return None;
    }
    let mut path = vec![to];
    while let Some(&last) = path.last() {
        let p = prev[last];
        if p == usize::MAX || p == from {
            break;
        }
        path.push(p);
    }
    path.reverse();
    if from == to {
        path.clear();
    }
    Some((path, dist[to]))
}

/// Visits the stops in order along shortest paths, then stays at the last one forever.
fn graph_route(scene: &Scene, stops: &[Waypoint]) -> Result<GraphPath, BoxError> {
    let graph = scene
        .graph
        .as_ref()
        .ok_or("the City scene has no transition system")?;
    let adj = graph.adjacency();
    let mut nodes = vec![graph.start];
    let mut length = 0.0;
    for stop in stops {
        let target = graph
            .labels
            .iter()
            .position(|l| l.iter().any(|p| p == &stop.target))
            .ok_or_else(|| {
                format!(
                    "landmark '{}' is not on the map of {}",
                    stop.target, scene.name
                )
            })?;
        let here = nodes.last().copied().unwrap_or(graph.start);
        let (path, d) = shortest(&adj, here, target)
            .ok_or_else(|| format!("no route to '{}' on {}", stop.target, scene.name))?;
        nodes.extend(path);
        length += d;
    }
    let names = nodes.iter().map(|&i| graph.nodes[i].clone()).collect();
    let word = nodes.iter().map(|&i| graph.labels[i].clone()).collect();
    let cycle_start = Some(nodes.len() - 1);
    Ok(GraphPath {
        nodes,
        names,
        word,
        cycle_start,
        length,
    })
}
