//! SVG drawings of plans in their scenes (`clarify plan --svg`): the Panda TCP path in a top and
//! a side view, the 2-D path on a Go2 site's floor plan (with the executed path and the robot
//! disc when a tracking run is given), and the landmark path on the City graph. Plain SVG 1.1,
//! deterministic, no dependencies.

use std::fmt::Write;

use clarify_scene::{Domain, Geometry, Scene, SceneObject};

use super::{GraphPath, MetricTrajectory, Plan, Trajectory};

/// Pixel size of one panel.
const PANEL: f64 = 480.0;
/// Space around and between panels.
const MARGIN: f64 = 40.0;
/// The Go2 planning disc radius (m), drawn along executed paths.
const GO2_DISC: f64 = 0.40;

/// A world rectangle mapped onto a screen rectangle, first world axis right, second up.
struct Panel {
    left: f64,
    top: f64,
    scale: f64,
    extent: [f64; 4],
}

impl Panel {
    fn new(left: f64, top: f64, extent: [f64; 4]) -> Self {
        let (w, h) = (extent[2] - extent[0], extent[3] - extent[1]);
        Panel {
            left,
            top,
            scale: PANEL / w.max(h).max(1e-9),
            extent,
        }
    }

    fn px(&self, u: f64, v: f64) -> (f64, f64) {
        (
            self.left + (u - self.extent[0]) * self.scale,
            self.top + (self.extent[3] - v) * self.scale,
        )
    }

    fn len(&self, l: f64) -> f64 {
        l * self.scale
    }

    fn height(&self) -> f64 {
        (self.extent[3] - self.extent[1]) * self.scale
    }
}

/// The drawing of `scene` with the plan's trajectory (if any) and an executed path (if any).
pub fn svg(scene: &Scene, plan: Option<&Plan>, executed: Option<&MetricTrajectory>) -> String {
    let mut body = String::new();
    let (width, height) = match scene.domain {
        Domain::Panda => panda(&mut body, scene, plan),
        Domain::City => city(&mut body, scene, plan),
        Domain::School | Domain::Factory => site(&mut body, scene, plan, executed),
    };
    let title = match plan {
        Some(p) => format!(
            "{} — {} plan, robustness {:.4}, {:.0} ms",
            scene.name,
            p.planner,
            p.robustness,
            p.wall_time.as_secs_f64() * 1e3
        ),
        None => format!("{} — no plan", scene.name),
    };
    let mut out = String::new();
    let _ = writeln!(
        out,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{width:.0}" height="{height:.0}" viewBox="0 0 {width:.0} {height:.0}" font-family="sans-serif">"#
    );
    let _ = writeln!(
        out,
        r##"<rect width="100%" height="100%" fill="#ffffff"/>"##
    );
    let _ = writeln!(
        out,
        r#"<text x="{MARGIN}" y="24" font-size="16">{}</text>"#,
        escape(&title)
    );
    out.push_str(&body);
    out.push_str("</svg>\n");
    out
}

fn colour(object: &SceneObject) -> &str {
    match object.attributes.get("colour").map(String::as_str) {
        Some(
            c @ ("red" | "blue" | "green" | "yellow" | "orange" | "black" | "white" | "brown"),
        ) => c,
        Some("grey" | "gray") => "grey",
        _ if object.kind == "obstacle" => "grey",
        _ => "steelblue",
    }
}

/// Top view (x up, y to the left, as the robot sees the table) and side view (x right, z up).
fn panda(out: &mut String, scene: &Scene, plan: Option<&Plan>) -> (f64, f64) {
    let [lo, hi] = scene.bounds;
    let top = Panel::new(MARGIN, MARGIN, [-hi[1], -0.15, -lo[1], hi[0] + 0.1]);
    let side_left = 2.0 * MARGIN + PANEL;
    let side = Panel::new(
        side_left,
        MARGIN,
        [-0.15, lo[2] - 0.1, hi[0] + 0.1, hi[2] + 0.1],
    );
    // Table.
    let (tx, ty) = top.px(-hi[1], hi[0]);
    let _ = writeln!(
        out,
        r##"<rect x="{tx:.1}" y="{ty:.1}" width="{:.1}" height="{:.1}" fill="#f3e6cf" stroke="#b89a6a"/>"##,
        top.len(hi[1] - lo[1]),
        top.len(hi[0] - lo[0])
    );
    let (sx0, sz) = side.px(lo[0], lo[2]);
    let (sx1, _) = side.px(hi[0], lo[2]);
    let _ = writeln!(
        out,
        r##"<line x1="{sx0:.1}" y1="{sz:.1}" x2="{sx1:.1}" y2="{sz:.1}" stroke="#b89a6a" stroke-width="4"/>"##
    );
    for (panel, name) in [
        (&top, "top view (x up, y left)"),
        (&side, "side view (x right, z up)"),
    ] {
        let (x, y) = (panel.left, panel.top + panel.height() + 18.0);
        let _ = writeln!(
            out,
            r#"<text x="{x:.1}" y="{y:.1}" font-size="13">{name}</text>"#
        );
    }
    // Robot base.
    let (bx, by) = top.px(0.0, 0.0);
    let _ = writeln!(
        out,
        r##"<circle cx="{bx:.1}" cy="{by:.1}" r="8" fill="#555"/>"##
    );
    let (bx, bz) = side.px(0.0, 0.6);
    let _ = writeln!(
        out,
        r##"<rect x="{:.1}" y="{bz:.1}" width="16" height="{:.1}" fill="#555"/>"##,
        bx - 8.0,
        side.len(0.333)
    );
    for object in &scene.objects {
        let fill = colour(object);
        let opacity = if object.kind == "obstacle" {
            0.45
        } else {
            0.85
        };
        let (c, half) = match &object.geometry {
            Geometry::Sphere { center, radius } => (*center, [*radius; 3]),
            Geometry::Box {
                center,
                half_extents,
            } => (*center, *half_extents),
            _ => continue,
        };
        let round = matches!(object.geometry, Geometry::Sphere { .. });
        shape(
            out,
            &top,
            (-c[1], c[0]),
            (half[1], half[0]),
            round,
            fill,
            opacity,
        );
        shape(
            out,
            &side,
            (c[0], c[2]),
            (half[0], half[2]),
            round,
            fill,
            opacity,
        );
        let (lx, ly) = top.px(-c[1], c[0] + half[0]);
        let _ = writeln!(
            out,
            r#"<text x="{lx:.1}" y="{:.1}" font-size="10" text-anchor="middle">{}</text>"#,
            ly - 3.0,
            escape(&object.id)
        );
    }
    if let Some(Trajectory::Metric(m)) = plan.map(|p| &p.trajectory) {
        let top_pts: Vec<(f64, f64)> = m.positions.iter().map(|p| (-p[1], p[0])).collect();
        let side_pts: Vec<(f64, f64)> = m.positions.iter().map(|p| (p[0], p[2])).collect();
        path(out, &top, &top_pts, "#d62728", 2.5, false);
        path(out, &side, &side_pts, "#d62728", 2.5, false);
    }
    (
        3.0 * MARGIN + 2.0 * PANEL,
        2.0 * MARGIN + top.height().max(side.height()) + 30.0,
    )
}

fn shape(
    out: &mut String,
    panel: &Panel,
    (u, v): (f64, f64),
    (hu, hv): (f64, f64),
    round: bool,
    fill: &str,
    opacity: f64,
) {
    let (x, y) = panel.px(u, v);
    if round {
        let _ = writeln!(
            out,
            r##"<circle cx="{x:.1}" cy="{y:.1}" r="{:.1}" fill="{fill}" fill-opacity="{opacity}" stroke="#333" stroke-width="0.5"/>"##,
            panel.len(hu)
        );
    } else {
        let _ = writeln!(
            out,
            r##"<rect x="{:.1}" y="{:.1}" width="{:.1}" height="{:.1}" fill="{fill}" fill-opacity="{opacity}" stroke="#333" stroke-width="0.5"/>"##,
            x - panel.len(hu),
            y - panel.len(hv),
            panel.len(2.0 * hu),
            panel.len(2.0 * hv)
        );
    }
}

/// A polyline with a start dot (green) and an end dot (black).
fn path(
    out: &mut String,
    panel: &Panel,
    points: &[(f64, f64)],
    stroke: &str,
    width: f64,
    dashed: bool,
) {
    if points.is_empty() {
        return;
    }
    let coords: Vec<String> = points
        .iter()
        .map(|&(u, v)| {
            let (x, y) = panel.px(u, v);
            format!("{x:.1},{y:.1}")
        })
        .collect();
    let dash = if dashed {
        r#" stroke-dasharray="6,4""#
    } else {
        ""
    };
    let _ = writeln!(
        out,
        r#"<polyline points="{}" fill="none" stroke="{stroke}" stroke-width="{width}"{dash}/>"#,
        coords.join(" ")
    );
    let (sx, sy) = panel.px(points[0].0, points[0].1);
    let last = points[points.len() - 1];
    let (ex, ey) = panel.px(last.0, last.1);
    let _ = writeln!(
        out,
        r##"<circle cx="{sx:.1}" cy="{sy:.1}" r="5" fill="#2ca02c"/>"##
    );
    let _ = writeln!(
        out,
        r##"<circle cx="{ex:.1}" cy="{ey:.1}" r="5" fill="#000"/>"##
    );
}

/// Floor plan: regions as polygons, the planned path, and the executed path with the robot disc.
fn site(
    out: &mut String,
    scene: &Scene,
    plan: Option<&Plan>,
    executed: Option<&MetricTrajectory>,
) -> (f64, f64) {
    let [lo, hi] = scene.bounds;
    let panel = Panel::new(MARGIN, MARGIN, [lo[0], lo[1], hi[0], hi[1]]);
    for object in &scene.objects {
        let keep_out = clarify_scene::model::KEEP_OUT_KINDS.contains(&object.kind.as_str());
        let wall = clarify_scene::model::STRUCTURE_KINDS.contains(&object.kind.as_str());
        let fill = if wall {
            "#333333"
        } else if keep_out {
            "#f4a6a6"
        } else {
            "#dfe9f5"
        };
        match &object.geometry {
            Geometry::Polygon { vertices } => {
                let pts: Vec<String> = vertices
                    .iter()
                    .map(|v| {
                        let (x, y) = panel.px(v[0], v[1]);
                        format!("{x:.1},{y:.1}")
                    })
                    .collect();
                let _ = writeln!(
                    out,
                    r##"<polygon points="{}" fill="{fill}" fill-opacity="0.8" stroke="#666" stroke-width="0.7"/>"##,
                    pts.join(" ")
                );
            }
            Geometry::Box {
                center,
                half_extents,
            } => shape(
                out,
                &panel,
                (center[0], center[1]),
                (half_extents[0], half_extents[1]),
                false,
                fill,
                0.8,
            ),
            Geometry::Sphere { center, radius } => shape(
                out,
                &panel,
                (center[0], center[1]),
                (*radius, *radius),
                true,
                fill,
                0.8,
            ),
            Geometry::Node { .. } => {}
        }
        if !wall {
            let c = clarify_scene::geometry::centroid(&object.geometry);
            let (x, y) = panel.px(c[0], c[1]);
            let _ = writeln!(
                out,
                r#"<text x="{x:.1}" y="{y:.1}" font-size="10" text-anchor="middle">{}</text>"#,
                escape(&object.id)
            );
        }
    }
    if let Some(Trajectory::Metric(m)) = plan.map(|p| &p.trajectory) {
        let pts: Vec<(f64, f64)> = m.positions.iter().map(|p| (p[0], p[1])).collect();
        path(out, &panel, &pts, "#d62728", 2.5, false);
    }
    if let Some(run) = executed {
        let every = (run.positions.len() / 25).max(1);
        for p in run.positions.iter().step_by(every) {
            let (x, y) = panel.px(p[0], p[1]);
            let _ = writeln!(
                out,
                r##"<circle cx="{x:.1}" cy="{y:.1}" r="{:.1}" fill="none" stroke="#1f77b4" stroke-opacity="0.35"/>"##,
                panel.len(GO2_DISC)
            );
        }
        let pts: Vec<(f64, f64)> = run.positions.iter().map(|p| (p[0], p[1])).collect();
        path(out, &panel, &pts, "#1f77b4", 2.0, true);
    }
    (2.0 * MARGIN + PANEL, 2.0 * MARGIN + panel.height() + 20.0)
}

/// The City graph: edges, landmark nodes, and the plan's path (prefix red, cycle purple).
fn city(out: &mut String, scene: &Scene, plan: Option<&Plan>) -> (f64, f64) {
    let Some(graph) = &scene.graph else {
        return (2.0 * MARGIN + PANEL, 2.0 * MARGIN + PANEL);
    };
    let (mut ext, mut any) = (
        [
            f64::INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NEG_INFINITY,
        ],
        false,
    );
    for p in &graph.positions {
        ext = [
            ext[0].min(p[0]),
            ext[1].min(p[1]),
            ext[2].max(p[0]),
            ext[3].max(p[1]),
        ];
        any = true;
    }
    if !any {
        ext = [0.0, 0.0, 1.0, 1.0];
    }
    let pad = 0.05 * (ext[2] - ext[0]).max(ext[3] - ext[1]).max(1.0);
    let panel = Panel::new(
        MARGIN,
        MARGIN,
        [ext[0] - pad, ext[1] - pad, ext[2] + pad, ext[3] + pad],
    );
    for &(a, b, _) in &graph.edges {
        let (Some(pa), Some(pb)) = (graph.positions.get(a), graph.positions.get(b)) else {
            continue;
        };
        let (x1, y1) = panel.px(pa[0], pa[1]);
        let (x2, y2) = panel.px(pb[0], pb[1]);
        let _ = writeln!(
            out,
            r##"<line x1="{x1:.1}" y1="{y1:.1}" x2="{x2:.1}" y2="{y2:.1}" stroke="#cccccc"/>"##
        );
    }
    for (i, p) in graph.positions.iter().enumerate() {
        let (x, y) = panel.px(p[0], p[1]);
        let labelled = graph.labels.get(i).is_some_and(|l| !l.is_empty());
        let r = if labelled { 4.0 } else { 2.0 };
        let _ = writeln!(
            out,
            r##"<circle cx="{x:.1}" cy="{y:.1}" r="{r}" fill="#444"/>"##
        );
        if labelled {
            let _ = writeln!(
                out,
                r#"<text x="{:.1}" y="{:.1}" font-size="9">{}</text>"#,
                x + 5.0,
                y - 4.0,
                escape(&graph.nodes[i])
            );
        }
    }
    if let Some(Trajectory::Graph(g)) = plan.map(|p| &p.trajectory) {
        graph_path(out, &panel, scene, g);
    }
    (2.0 * MARGIN + PANEL, 2.0 * MARGIN + panel.height() + 20.0)
}

fn graph_path(out: &mut String, panel: &Panel, scene: &Scene, g: &GraphPath) {
    let Some(graph) = &scene.graph else {
        return;
    };
    let pts: Vec<(f64, f64)> = g
        .nodes
        .iter()
        .filter_map(|&n| graph.positions.get(n).map(|p| (p[0], p[1])))
        .collect();
    let split = g.cycle_start.unwrap_or(pts.len()).min(pts.len());
    path(
        out,
        panel,
        &pts[..(split + 1).min(pts.len())],
        "#d62728",
        3.0,
        false,
    );
    if split < pts.len() {
        let mut cycle = pts[split..].to_vec();
        cycle.push(pts[split]);
        path(out, panel, &cycle, "#9467bd", 3.0, true);
    }
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

#[cfg(test)]
mod tests {
    use std::time::Duration;

    use super::*;
    use crate::planner::SolverStats;

    #[test]
    fn a_panda_drawing_has_both_views_and_the_path() {
        let scene = clarify_scene::panda::generate(2).expect("scene");
        let plan = Plan {
            planner: "gradient".into(),
            trajectory: Trajectory::Metric(MetricTrajectory {
                times: vec![0.0, 0.05],
                positions: vec![[0.3, 0.0, 1.0], [0.4, 0.1, 0.8]],
                configurations: vec![],
            }),
            robustness: 0.02,
            stats: SolverStats::default(),
            wall_time: Duration::from_millis(12),
        };
        let svg = svg(&scene, Some(&plan), None);
        assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"));
        assert!(svg.contains("top view") && svg.contains("side view"));
        assert_eq!(svg.matches("<polyline").count(), 2);
    }
}
