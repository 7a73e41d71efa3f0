//! Hand-written SVG drawings of scenes: the tabletop from above, the city graph, the floor
//! plans. Plain SVG 1.1, no dependencies, deterministic output.

use std::fmt::Write;

use crate::city::ATTRIBUTION;
use crate::geometry::centroid;
use crate::model::{Domain, Geometry, Scene, SceneObject};

/// Width of the drawing area in pixels (height follows the scene's aspect ratio).
pub const WIDTH_PX: f64 = 1000.0;

/// World (x, y) → screen pixels.
struct View {
    scale: f64,
    margin: f64,
    /// World extent: (min x, min y, max x, max y).
    extent: [f64; 4],
    /// Panda: world +x points up the page and +y to the left.
    tabletop: bool,
}

impl View {
    fn new(scene: &Scene) -> Self {
        let [lo, hi] = scene.bounds;
        let tabletop = scene.domain == Domain::Panda;
        let (w, h) = if tabletop {
            (hi[1] - lo[1], hi[0] - lo[0])
        } else {
            (hi[0] - lo[0], hi[1] - lo[1])
        };
        let margin = 30.0;
        // Very tall scenes are scaled down so the page stays at most 1.5 widths high.
        let scale = ((WIDTH_PX - 2.0 * margin) / w.max(1e-9))
            .min(1.5 * (WIDTH_PX - 2.0 * margin) / h.max(1e-9));
        View {
            scale,
            margin,
            extent: [lo[0], lo[1], hi[0], hi[1]],
            tabletop,
        }
    }

    fn height_px(&self) -> f64 {
        let [x0, y0, x1, y1] = self.extent;
        let h = if self.tabletop { x1 - x0 } else { y1 - y0 };
        h * self.scale + 2.0 * self.margin + 40.0
    }

    fn px(&self, x: f64, y: f64) -> (f64, f64) {
        let [x0, _, x1, y1] = self.extent;
        if self.tabletop {
            (
                self.margin + (y1 - y) * self.scale,
                self.margin + (x1 - x) * self.scale,
            )
        } else {
            (
                self.margin + (x - x0) * self.scale,
                self.margin + (y1 - y) * self.scale,
            )
        }
    }

    fn len(&self, l: f64) -> f64 {
        l * self.scale
    }
}

/// The SVG drawing of a scene.
pub fn svg(scene: &Scene) -> String {
    let view = View::new(scene);
    let mut out = String::new();
    let h = view.height_px();
    let _ = writeln!(
        out,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{WIDTH_PX}" height="{h:.0}" viewBox="0 0 {WIDTH_PX} {h:.0}" font-family="sans-serif">"#
    );
    let _ = writeln!(
        out,
        r##"<rect width="100%" height="100%" fill="#ffffff"/>"##
    );
    match scene.domain {
        Domain::Panda => tabletop(&mut out, scene, &view),
        Domain::City => city(&mut out, scene, &view),
        Domain::School | Domain::Factory => floor_plan(&mut out, scene, &view),
    }
    let (sx, sy) = view.px(scene.start[0], scene.start[1]);
    let _ = writeln!(
        out,
        r##"<g stroke="#d00000" stroke-width="3"><line x1="{:.1}" y1="{:.1}" x2="{:.1}" y2="{:.1}"/><line x1="{:.1}" y1="{:.1}" x2="{:.1}" y2="{:.1}"/></g><text x="{:.1}" y="{:.1}" font-size="13" fill="#d00000">start</text>"##,
        sx - 8.0,
        sy - 8.0,
        sx + 8.0,
        sy + 8.0,
        sx - 8.0,
        sy + 8.0,
        sx + 8.0,
        sy - 8.0,
        sx + 10.0,
        sy - 10.0
    );
    let caption = match scene.domain {
        Domain::City => format!("{} — {}", scene.name, ATTRIBUTION),
        _ => format!("{} ({} objects)", scene.name, scene.objects.len()),
    };
    let _ = writeln!(
        out,
        r##"<text x="10" y="{:.0}" font-size="12" fill="#333">{}</text>"##,
        h - 12.0,
        escape(&caption)
    );
    out.push_str("</svg>\n");
    out
}

fn colour_hex(name: &str) -> &'static str {
    match name {
        "red" => "#d62728",
        "blue" => "#1f77b4",
        "green" => "#2ca02c",
        "yellow" => "#e6c700",
        "orange" => "#ff7f0e",
        "purple" => "#9467bd",
        "grey" => "#8c8c8c",
        "black" => "#222222",
        "white" => "#f4f4f4",
        "brown" => "#8c564b",
        _ => "#bbbbbb",
    }
}

fn tabletop(out: &mut String, scene: &Scene, view: &View) {
    let (x0, y0) = view.px(0.9, 0.75);
    let (x1, y1) = view.px(0.0, -0.75);
    let _ = writeln!(
        out,
        r##"<rect x="{x0:.1}" y="{y0:.1}" width="{:.1}" height="{:.1}" fill="#e9dcc3" stroke="#8a6d3b" stroke-width="2"/>"##,
        x1 - x0,
        y1 - y0
    );
    let (bx, by) = view.px(0.0, 0.0);
    let _ = writeln!(
        out,
        r##"<circle cx="{bx:.1}" cy="{by:.1}" r="{:.1}" fill="#555" /><text x="{:.1}" y="{:.1}" font-size="13" text-anchor="middle" fill="#fff">base</text>"##,
        view.len(0.08),
        bx,
        by + 4.0
    );
    // Floating obstacles last, translucent, so objects underneath stay visible.
    let mut order: Vec<&SceneObject> = scene.objects.iter().collect();
    order.sort_by_key(|o| o.attr("placement") == Some("floating"));
    for o in order {
        let fill = colour_hex(o.attr("colour").unwrap_or(""));
        let floating = o.attr("placement") == Some("floating");
        let style = if floating {
            r#"fill-opacity="0.45" stroke-dasharray="6 4""#
        } else {
            r#"fill-opacity="0.95""#
        };
        let stroke = if o.kind == "obstacle" { "#000" } else { "#333" };
        match &o.geometry {
            Geometry::Sphere { center, radius } => {
                let (cx, cy) = view.px(center[0], center[1]);
                let _ = writeln!(
                    out,
                    r#"<circle cx="{cx:.1}" cy="{cy:.1}" r="{:.1}" fill="{fill}" stroke="{stroke}" stroke-width="1.5" {style}/>"#,
                    view.len(*radius)
                );
            }
            Geometry::Box {
                center,
                half_extents,
            } => {
                let (ax, ay) = view.px(center[0] + half_extents[0], center[1] + half_extents[1]);
                let (w, h) = (
                    view.len(2.0 * half_extents[1]),
                    view.len(2.0 * half_extents[0]),
                );
                if o.attr("shape") == Some("cylinder") {
                    let _ = writeln!(
                        out,
                        r#"<circle cx="{:.1}" cy="{:.1}" r="{:.1}" fill="{fill}" stroke="{stroke}" stroke-width="3" {style}/>"#,
                        ax + w / 2.0,
                        ay + h / 2.0,
                        w / 2.0
                    );
                } else {
                    let _ = writeln!(
                        out,
                        r#"<rect x="{ax:.1}" y="{ay:.1}" width="{w:.1}" height="{h:.1}" fill="{fill}" stroke="{stroke}" stroke-width="1.5" {style}/>"#
                    );
                }
            }
            _ => {}
        }
        let c = centroid(&o.geometry);
        let (lx, ly) = view.px(c[0], c[1]);
        let label = if floating {
            format!("{} (z {:.2})", o.id, c[2])
        } else {
            o.id.clone()
        };
        let _ = writeln!(
            out,
            r##"<text x="{lx:.1}" y="{:.1}" font-size="12" text-anchor="middle" fill="#000">{}</text>"##,
            ly + view.len(0.06) + 10.0,
            escape(&label)
        );
    }
}

fn city(out: &mut String, scene: &Scene, view: &View) {
    let Some(graph) = &scene.graph else {
        return;
    };
    for &(a, b, _) in graph.edges.iter().filter(|(a, b, _)| a != b) {
        let (x1, y1) = view.px(graph.positions[a][0], graph.positions[a][1]);
        let (x2, y2) = view.px(graph.positions[b][0], graph.positions[b][1]);
        let landmark_spur = !graph.labels[a].is_empty() || !graph.labels[b].is_empty();
        let (colour, width) = if landmark_spur {
            ("#9ecae1", 1.5)
        } else {
            ("#888888", 2.5)
        };
        let _ = writeln!(
            out,
            r#"<line x1="{x1:.1}" y1="{y1:.1}" x2="{x2:.1}" y2="{y2:.1}" stroke="{colour}" stroke-width="{width}"/>"#
        );
    }
    for (i, p) in graph.positions.iter().enumerate() {
        if graph.labels[i].is_empty() {
            let (x, y) = view.px(p[0], p[1]);
            let _ = writeln!(
                out,
                r##"<circle cx="{x:.1}" cy="{y:.1}" r="2.5" fill="#666"/>"##
            );
        }
    }
    for o in &scene.objects {
        let Geometry::Node { position, .. } = &o.geometry else {
            continue;
        };
        let (x, y) = view.px(position[0], position[1]);
        let _ = writeln!(
            out,
            r##"<circle cx="{x:.1}" cy="{y:.1}" r="6" fill="#3182bd" stroke="#08306b"/><text x="{:.1}" y="{:.1}" font-size="11" fill="#08306b">{}</text>"##,
            x + 8.0,
            y - 6.0,
            escape(&truncate(&o.name, 28))
        );
    }
}

fn kind_style(kind: &str) -> (&'static str, &'static str) {
    match kind {
        "corridor" => ("#f2f2f2", "#bbbbbb"),
        "door" => ("#c49a6c", "#7a5230"),
        "hazard" => ("#f4a3a3", "#c00000"),
        "people_zone" => ("#ffd59a", "#d98200"),
        "restricted" => ("#d8c3f0", "#6a3d9a"),
        "charger" => ("#7fd67f", "#1a7f1a"),
        "station" | "area" => ("#cfe9cf", "#4a8f4a"),
        "machine" => ("#9aa4b1", "#39424e"),
        "conveyor" => ("#ffe680", "#a68a00"),
        "wall" | "pillar" => ("#333333", "#111111"),
        _ => ("#e3eef9", "#5b7fa6"),
    }
}

/// Big areas first so smaller ones stay on top; walls last.
fn layer(o: &SceneObject) -> u8 {
    match o.kind.as_str() {
        "room" | "office" | "lab" | "classroom" | "cafeteria" | "library" | "restroom"
        | "storage" | "dock" => 0,
        "corridor" => 1,
        "wall" | "pillar" => 5,
        "door" => 4,
        "hazard" | "people_zone" | "restricted" => 3,
        _ => 2,
    }
}

fn floor_plan(out: &mut String, scene: &Scene, view: &View) {
    let mut order: Vec<&SceneObject> = scene.objects.iter().collect();
    order.sort_by_key(|o| layer(o));
    for o in &order {
        let (fill, stroke) = kind_style(&o.kind);
        let opacity = if matches!(o.kind.as_str(), "hazard" | "people_zone" | "restricted") {
            0.7
        } else {
            1.0
        };
        match &o.geometry {
            Geometry::Polygon { vertices } => {
                let points: Vec<String> = vertices
                    .iter()
                    .map(|v| {
                        let (x, y) = view.px(v[0], v[1]);
                        format!("{x:.1},{y:.1}")
                    })
                    .collect();
                let _ = writeln!(
                    out,
                    r#"<polygon points="{}" fill="{fill}" fill-opacity="{opacity}" stroke="{stroke}" stroke-width="1"/>"#,
                    points.join(" ")
                );
            }
            Geometry::Box {
                center,
                half_extents,
            } => {
                let (x, y) = view.px(center[0] - half_extents[0], center[1] + half_extents[1]);
                let _ = writeln!(
                    out,
                    r#"<rect x="{x:.1}" y="{y:.1}" width="{:.1}" height="{:.1}" fill="{fill}" stroke="{stroke}" stroke-width="1"/>"#,
                    view.len(2.0 * half_extents[0]),
                    view.len(2.0 * half_extents[1])
                );
            }
            Geometry::Sphere { center, radius } => {
                let (x, y) = view.px(center[0], center[1]);
                let _ = writeln!(
                    out,
                    r#"<circle cx="{x:.1}" cy="{y:.1}" r="{:.1}" fill="{fill}" stroke="{stroke}"/>"#,
                    view.len(*radius)
                );
            }
            Geometry::Node { .. } => {}
        }
    }
    for o in order
        .iter()
        .filter(|o| !matches!(o.kind.as_str(), "wall" | "pillar" | "door"))
    {
        label(out, o, view);
    }
}

/// A label inside an object's footprint: rooms at the top, wrapped to the room's width;
/// everything else centred.
fn label(out: &mut String, o: &SceneObject, view: &View) {
    let (lo, hi) = footprint(&o.geometry);
    let width_px = view.len(hi[0] - lo[0]).max(30.0);
    let room = layer(o) == 0;
    let mut size = if room { 13.0 } else { 10.0 };
    let mut lines = wrap(&o.name, width_px, size);
    // Shrink until the longest line fits, down to 8 px.
    while size > 8.0 && lines.iter().any(|l| text_px(l, size) > width_px - 4.0) {
        size -= 1.0;
        lines = wrap(&o.name, width_px, size);
    }
    let c = centroid(&o.geometry);
    let (x, top) = if room {
        let (x, y) = view.px(c[0], hi[1]);
        (x, y + size + 4.0)
    } else {
        let (x, y) = view.px(c[0], c[1]);
        (x, y - (lines.len() as f64 - 1.0) * size / 2.0 + size / 3.0)
    };
    let _ = write!(
        out,
        r##"<text x="{x:.1}" y="{top:.1}" font-size="{size}" text-anchor="middle" fill="#111">"##
    );
    for (i, line) in lines.iter().enumerate() {
        let dy = if i == 0 { 0.0 } else { size * 1.1 };
        let _ = write!(
            out,
            r#"<tspan x="{x:.1}" dy="{dy:.1}">{}</tspan>"#,
            escape(line)
        );
    }
    out.push_str("</text>\n");
}

fn footprint(geometry: &Geometry) -> ([f64; 2], [f64; 2]) {
    match geometry {
        Geometry::Polygon { vertices } => vertices.iter().fold(
            ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]),
            |(lo, hi), v| {
                (
                    [lo[0].min(v[0]), lo[1].min(v[1])],
                    [hi[0].max(v[0]), hi[1].max(v[1])],
                )
            },
        ),
        Geometry::Box {
            center,
            half_extents,
        } => (
            [center[0] - half_extents[0], center[1] - half_extents[1]],
            [center[0] + half_extents[0], center[1] + half_extents[1]],
        ),
        Geometry::Sphere { center, radius } => (
            [center[0] - radius, center[1] - radius],
            [center[0] + radius, center[1] + radius],
        ),
        Geometry::Node { position, .. } => (*position, *position),
    }
}

/// Approximate rendered width of a sans-serif line.
fn text_px(line: &str, size: f64) -> f64 {
    line.chars().count() as f64 * size * 0.55
}

/// Greedy word wrap to a pixel width.
fn wrap(text: &str, width_px: f64, size: f64) -> Vec<String> {
    let mut lines: Vec<String> = Vec::new();
    for word in text.split_whitespace() {
        match lines.last_mut() {
            Some(line) if text_px(&format!("{line} {word}"), size) <= width_px - 4.0 => {
                line.push(' ');
                line.push_str(word);
            }
            _ => lines.push(word.to_string()),
        }
    }
    lines
}

fn truncate(s: &str, n: usize) -> String {
    if s.chars().count() <= n {
        s.to_string()
    } else {
        let mut t: String = s.chars().take(n - 1).collect();
        t.push('…');
        t
    }
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_domain_draws_a_complete_svg() {
        for name in ["panda:1", "city:boston", "school", "factory"] {
            let scene = crate::load(name).expect("loads");
            let s = svg(&scene);
            assert!(s.starts_with("<svg") && s.trim_end().ends_with("</svg>"));
            assert!(s.contains("start"));
        }
        let city = svg(&crate::load("city:auckland").expect("loads"));
        assert!(city.contains("OpenStreetMap contributors"));
    }

    #[test]
    fn names_are_escaped() {
        assert_eq!(escape("Mask & Wig <3"), "Mask &amp; Wig &lt;3");
    }
}
