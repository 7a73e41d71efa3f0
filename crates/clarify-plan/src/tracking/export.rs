//! Export of a plan or an executed run as timestamped waypoints for a real robot (a ROS 2 or
//! Unitree SDK node): JSON and CSV, with the frame and the units stated in the file.
//!
//! Frame: the scene's world frame, a right-handed floor frame with x and y on the floor and z
//! up (REP 103 axes), origin at the scene's (0, 0); positions in metres, yaw in radians
//! counter-clockwise from +x, time in seconds from the start of the plan, speed in m/s.

use serde::{Deserialize, Serialize};

use super::Execution;
use crate::planner::MetricTrajectory;

/// One timestamped waypoint.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Waypoint {
    /// Seconds from the start of the plan.
    pub t: f64,
    /// x in metres (world frame).
    pub x: f64,
    /// y in metres (world frame).
    pub y: f64,
    /// z in metres (0 on a floor plan).
    pub z: f64,
    /// Heading in radians, counter-clockwise from +x.
    pub yaw: f64,
    /// Commanded forward speed towards the next waypoint in m/s (0 at the last one).
    pub speed: f64,
}

/// The file-level description that travels with the waypoints.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ExportHeader {
    /// Scene name the coordinates refer to.
    pub scene: String,
    /// The spec the plan satisfies, printed.
    pub spec: String,
    /// Frame description.
    pub frame: String,
    /// Units of every field.
    pub units: Units,
    /// Exact robustness of the exported path under the spec.
    pub robustness: f64,
    /// `plan` (planner waypoints) or `executed` (the simulated tracked run).
    pub source: String,
}

/// The units, field by field.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Units {
    /// Time unit.
    pub t: String,
    /// Position unit.
    pub position: String,
    /// Heading unit and sense.
    pub yaw: String,
    /// Speed unit.
    pub speed: String,
}

/// The frame description every export carries.
pub const FRAME: &str =
    "scene world frame: x, y on the floor, z up (REP 103 axes), origin at the scene origin";

impl ExportHeader {
    /// A header for `scene` and `spec` with the standard frame and units.
    pub fn new(scene: &str, spec: &str, robustness: f64, source: &str) -> Self {
        ExportHeader {
            scene: scene.to_string(),
            spec: spec.to_string(),
            frame: FRAME.to_string(),
            units: Units {
                t: "s since plan start".into(),
                position: "m".into(),
                yaw: "rad, counter-clockwise from +x".into(),
                speed: "m/s".into(),
            },
            robustness,
            source: source.to_string(),
        }
    }
}

/// Waypoints from a planned trajectory: yaw along each segment (held over pauses and at the
/// end), speed = segment length / duration.
pub fn plan_waypoints(plan: &MetricTrajectory) -> Vec<Waypoint> {
    let n = plan.positions.len();
    let mut out = Vec::with_capacity(n);
    let mut yaw = 0.0;
    for i in 0..n {
        let p = plan.positions[i];
        let mut speed = 0.0;
        if i + 1 < n {
            let q = plan.positions[i + 1];
            let (dx, dy) = (q[0] - p[0], q[1] - p[1]);
            let len = (dx * dx + dy * dy).sqrt();
            if len > 1e-6 {
                yaw = dy.atan2(dx);
            }
            speed = len / (plan.times[i + 1] - plan.times[i]);
        }
        out.push(Waypoint {
            t: plan.times[i] - plan.times[0],
            x: p[0],
            y: p[1],
            z: p[2],
            yaw,
            speed,
        });
    }
    if n > 1 {
        // The first waypoint faces the first move, not +x.
        let first_move = out.iter().find(|w| w.speed > 0.0).map(|w| w.yaw);
        if let Some(y0) = first_move {
            for w in out.iter_mut().take_while(|w| w.speed == 0.0) {
                w.yaw = y0;
            }
        }
    }
    out
}

/// Waypoints from a simulated execution: its states and the applied speeds.
pub fn executed_waypoints(run: &Execution) -> Vec<Waypoint> {
    let traj = &run.trajectory;
    (0..traj.positions.len())
        .map(|i| {
            let p = traj.positions[i];
            Waypoint {
                t: traj.times[i],
                x: p[0],
                y: p[1],
                z: p[2],
                yaw: run.headings[i],
                speed: run.inputs.get(i).map_or(0.0, |u| u[0]),
            }
        })
        .collect()
}

/// The export as one JSON document: `{"header": {...}, "waypoints": [{t, x, y, z, yaw, speed}]}`.
pub fn to_json(header: &ExportHeader, waypoints: &[Waypoint]) -> serde_json::Value {
    serde_json::json!({
        "header": header,
        "waypoints": waypoints,
    })
}

/// The export as CSV: `#` comment lines with scene, spec, frame, units and robustness, then
/// the header `t,x,y,z,yaw,speed` and one row per waypoint.
pub fn to_csv(header: &ExportHeader, waypoints: &[Waypoint]) -> String {
    let mut out = String::new();
    out.push_str(&format!("# scene: {}\n", header.scene));
    out.push_str(&format!("# spec: {}\n", header.spec.replace('\n', " ")));
    out.push_str(&format!("# source: {}\n", header.source));
    out.push_str(&format!("# frame: {}\n", header.frame));
    out.push_str(&format!(
        "# units: t [{}], x y z [{}], yaw [{}], speed [{}]\n",
        header.units.t, header.units.position, header.units.yaw, header.units.speed
    ));
    out.push_str(&format!("# robustness: {}\n", header.robustness));
    out.push_str("t,x,y,z,yaw,speed\n");
    for w in waypoints {
        out.push_str(&format!(
            "{:.3},{:.4},{:.4},{:.4},{:.4},{:.4}\n",
            w.t, w.x, w.y, w.z, w.yaw, w.speed
        ));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn l_path() -> MetricTrajectory {
        MetricTrajectory {
            times: vec![0.0, 1.0, 2.0, 3.0],
            positions: vec![
                [0.0, 0.0, 0.0],
                [1.0, 0.0, 0.0],
                [1.0, 1.0, 0.0],
                [1.0, 1.0, 0.0],
            ],
            configurations: vec![],
        }
    }

    #[test]
    fn plan_waypoints_face_along_each_segment_and_stop_at_the_end() {
        let w = plan_waypoints(&l_path());
        assert_eq!(w.len(), 4);
        assert!((w[0].yaw - 0.0).abs() < 1e-12 && (w[0].speed - 1.0).abs() < 1e-12);
        assert!((w[1].yaw - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
        assert_eq!(w[3].speed, 0.0);
        assert!((w[3].yaw - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
    }

    #[test]
    fn csv_states_frame_and_units_before_the_rows() {
        let h = ExportHeader::new("school", "F[0,10] at(lobby)", 0.3, "plan");
        let csv = to_csv(&h, &plan_waypoints(&l_path()));
        let lines: Vec<&str> = csv.lines().collect();
        assert!(
            lines
                .iter()
                .any(|l| l.starts_with("# frame: scene world frame"))
        );
        assert!(lines.iter().any(|l| l.starts_with("# units: t [s")));
        let header = lines
            .iter()
            .position(|l| *l == "t,x,y,z,yaw,speed")
            .expect("header row");
        assert_eq!(lines.len() - header - 1, 4);
        assert_eq!(
            lines[header + 2],
            "1.000,1.0000,0.0000,0.0000,1.5708,1.0000"
        );
    }

    #[test]
    fn json_round_trips_the_waypoints() {
        let h = ExportHeader::new("school", "true", f64::INFINITY, "plan");
        let w = plan_waypoints(&l_path());
        let v = to_json(&h, &w);
        let back: Vec<Waypoint> =
            serde_json::from_value(v["waypoints"].clone()).expect("waypoints parse");
        assert_eq!(back, w);
        assert_eq!(v["header"]["units"]["position"], "m");
    }
}
