//! Leaf signals of a formula on the Panda, with their gradients: scene propositions on the TCP
//! (`reach(o)` = −signed distance, `avoid(o)` = +signed distance, as clarify-scene defines them)
//! and linear predicates over the TCP coordinates `x`, `y`, `z`, the joint angles `q1`…`q7` and
//! the time `t`.

use clarify_logic::stl::{CmpOp, Expr, Predicate, Prop};
use clarify_scene::{Geometry, Scene};

use super::smooth::Leaf;
use crate::kinematics::DOF;
use crate::planner::PlanError;

/// Number of named signals: x, y, z, q1..q7, t.
pub(crate) const SIGNALS: usize = 3 + DOF + 1;

/// A leaf ready to evaluate at a sample: value and gradient over the signal vector.
#[derive(Debug, Clone)]
pub(crate) enum LeafModel {
    /// `sign · signed_distance(tcp, geometry)`: sign −1 for reach, +1 for avoid.
    Region {
        /// −1 (reach: inside is good) or +1 (avoid: outside is good).
        sign: f64,
        /// The object's geometry.
        geometry: Geometry,
    },
    /// A predicate `lhs op rhs` over named signals.
    Pred(Predicate),
}

impl LeafModel {
    /// Grounds a compiled leaf in the scene; errors name the proposition or signal at fault.
    pub(crate) fn ground(scene: &Scene, leaf: &Leaf) -> Result<Self, PlanError> {
        match leaf {
            Leaf::Prop(prop) => ground_prop(scene, prop),
            Leaf::Pred(pred) => {
                for e in [&pred.lhs, &pred.rhs] {
                    check_vars(e)?;
                }
                Ok(LeafModel::Pred(pred.clone()))
            }
        }
    }

    /// Value and gradient with respect to the signal vector `[x, y, z, q1..q7, t]`.
    pub(crate) fn eval(&self, signals: &[f64; SIGNALS]) -> (f64, [f64; SIGNALS]) {
        match self {
            LeafModel::Region { sign, geometry } => {
                let (d, g) =
                    signed_distance_gradient(geometry, [signals[0], signals[1], signals[2]]);
                let mut grad = [0.0; SIGNALS];
                for k in 0..3 {
                    grad[k] = sign * g[k];
                }
                (sign * d, grad)
            }
            LeafModel::Pred(p) => {
                let (a, ga) = expr(&p.lhs, signals);
                let (b, gb) = expr(&p.rhs, signals);
                let (value, s) = match p.op {
                    CmpOp::Gt | CmpOp::Ge => (a - b, 1.0),
                    CmpOp::Lt | CmpOp::Le => (b - a, -1.0),
                    CmpOp::Eq => (-(a - b).abs(), -(a - b).signum()),
                    CmpOp::Ne => ((a - b).abs(), (a - b).signum()),
                };
                let mut grad = [0.0; SIGNALS];
                for k in 0..SIGNALS {
                    grad[k] = s * (ga[k] - gb[k]);
                }
                (value, grad)
            }
        }
    }
}

fn ground_prop(scene: &Scene, prop: &Prop) -> Result<LeafModel, PlanError> {
    // The scene decides which propositions exist; asking it once validates the name and id.
    scene
        .proposition_robustness(prop, scene.start)
        .map_err(|e| PlanError::BadSpec(e.to_string()))?;
    let object = prop
        .args
        .first()
        .and_then(|id| scene.object(id))
        .ok_or_else(|| PlanError::BadSpec(format!("{}: no such object", prop.key())))?;
    let sign = if prop.name == "avoid" { 1.0 } else { -1.0 };
    match object.geometry {
        Geometry::Sphere { .. } | Geometry::Box { .. } => Ok(LeafModel::Region {
            sign,
            geometry: object.geometry.clone(),
        }),
        _ => Err(PlanError::Unsupported(format!(
            "{}: the gradient planner handles balls and boxes; `{}` is a floor-plan region",
            prop.key(),
            object.id
        ))),
    }
}

fn signal_index(name: &str) -> Option<usize> {
    match name {
        "x" => Some(0),
        "y" => Some(1),
        "z" => Some(2),
        "t" | "time" => Some(SIGNALS - 1),
        _ => {
            let k: usize = name.strip_prefix('q')?.parse().ok()?;
            (1..=DOF).contains(&k).then_some(2 + k)
        }
    }
}

fn check_vars(e: &Expr) -> Result<(), PlanError> {
    match e {
        Expr::Num(_) => Ok(()),
        Expr::Var(name) => signal_index(name).map(|_| ()).ok_or_else(|| {
            PlanError::BadSpec(format!(
                "signal `{name}` is not part of a Panda trajectory (use x, y, z, q1..q7 or t)"
            ))
        }),
        Expr::Neg(a) => check_vars(a),
        Expr::Add(a, b) | Expr::Sub(a, b) | Expr::Mul(a, b) | Expr::Div(a, b) => {
            check_vars(a)?;
            check_vars(b)
        }
    }
}

/// Forward-mode value and gradient of an arithmetic expression over the signal vector.
fn expr(e: &Expr, s: &[f64; SIGNALS]) -> (f64, [f64; SIGNALS]) {
    let zero = [0.0; SIGNALS];
    match e {
        Expr::Num(v) => (*v, zero),
        Expr::Var(name) => match signal_index(name) {
            Some(k) => {
                let mut g = zero;
                g[k] = 1.0;
                (s[k], g)
            }
            None => (f64::NAN, zero),
        },
        Expr::Neg(a) => {
            let (v, g) = expr(a, s);
            (-v, g.map(|x| -x))
        }
        Expr::Add(a, b) | Expr::Sub(a, b) | Expr::Mul(a, b) | Expr::Div(a, b) => {
            let ((va, ga), (vb, gb)) = (expr(a, s), expr(b, s));
            let mut g = zero;
            let v = match e {
                Expr::Add(..) => {
                    (0..SIGNALS).for_each(|k| g[k] = ga[k] + gb[k]);
                    va + vb
                }
                Expr::Sub(..) => {
                    (0..SIGNALS).for_each(|k| g[k] = ga[k] - gb[k]);
                    va - vb
                }
                Expr::Mul(..) => {
                    (0..SIGNALS).for_each(|k| g[k] = ga[k] * vb + va * gb[k]);
                    va * vb
                }
                _ => {
                    (0..SIGNALS).for_each(|k| g[k] = (ga[k] * vb - va * gb[k]) / (vb * vb));
                    va / vb
                }
            };
            (v, g)
        }
    }
}

/// Signed distance from `p` to a ball or box (negative inside) and its gradient in `p`; other
/// geometries are rejected when grounding, so they read as infinitely far.
pub(crate) fn signed_distance_gradient(geometry: &Geometry, p: [f64; 3]) -> (f64, [f64; 3]) {
    match geometry {
        Geometry::Sphere { center, radius } => {
            let v = [p[0] - center[0], p[1] - center[1], p[2] - center[2]];
            let n = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
            let g = if n > 0.0 {
                v.map(|x| x / n)
            } else {
                [0.0, 0.0, 1.0]
            };
            (n - radius, g)
        }
        Geometry::Box {
            center,
            half_extents,
        } => {
            let side: [f64; 3] =
                std::array::from_fn(|k| if p[k] >= center[k] { 1.0 } else { -1.0 });
            let q: [f64; 3] = std::array::from_fn(|k| (p[k] - center[k]).abs() - half_extents[k]);
            let out = q.map(|v| v.max(0.0));
            let outside = (out[0] * out[0] + out[1] * out[1] + out[2] * out[2]).sqrt();
            if outside > 0.0 {
                (outside, std::array::from_fn(|k| side[k] * out[k] / outside))
            } else {
                let k = (0..3).max_by(|&a, &b| q[a].total_cmp(&q[b])).unwrap_or(0);
                let mut g = [0.0; 3];
                g[k] = side[k];
                (q[k], g)
            }
        }
        Geometry::Polygon { .. } | Geometry::Node { .. } => (f64::INFINITY, [0.0; 3]),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn signed_distance_gradients_match_finite_differences() {
        let shapes = [
            Geometry::Sphere {
                center: [0.4, 0.1, 0.7],
                radius: 0.05,
            },
            Geometry::Box {
                center: [0.4, 0.1, 0.7],
                half_extents: [0.03, 0.05, 0.04],
            },
        ];
        let points = [
            [0.5, 0.2, 0.9],
            [0.41, 0.09, 0.71],
            [0.4, 0.3, 0.69],
            [0.3, 0.12, 0.72],
        ];
        let h = 1e-7;
        for g in &shapes {
            for p in points {
                let (_, grad) = signed_distance_gradient(g, p);
                for k in 0..3 {
                    let (mut up, mut down) = (p, p);
                    up[k] += h;
                    down[k] -= h;
                    let fd = (signed_distance_gradient(g, up).0
                        - signed_distance_gradient(g, down).0)
                        / (2.0 * h);
                    assert!((fd - grad[k]).abs() < 1e-5, "{g:?} {p:?} axis {k}");
                }
            }
        }
    }

    #[test]
    fn predicate_gradient_follows_the_expression() {
        let var = |n: &str| Box::new(Expr::Var(n.into()));
        let pred = Predicate {
            lhs: Expr::Sub(
                Box::new(Expr::Mul(Box::new(Expr::Num(2.0)), var("x"))),
                Box::new(Expr::Div(var("q4"), Box::new(Expr::Num(2.0)))),
            ),
            op: CmpOp::Gt,
            rhs: Expr::Num(0.1),
        };
        let model = LeafModel::Pred(pred);
        let mut s = [0.0; SIGNALS];
        s[0] = 0.3;
        s[6] = -1.0;
        let (v, g) = model.eval(&s);
        assert!((v - (0.6 + 0.5 - 0.1)).abs() < 1e-12);
        assert_eq!(g[0], 2.0);
        assert_eq!(g[6], -0.5);
    }
}
