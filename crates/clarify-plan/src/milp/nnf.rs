//! STL in negation normal form over linear atoms: the shape the big-M encoder unrolls.
//!
//! Negations are pushed to the leaves, where they flip a linear atom or swap a region's
//! "inside" for "outside"; `→` and `↔` are expanded; the negation of an until is the dual
//! release. Grounded propositions become polytope tests built from the scene geometry:
//! `at`, `in`, `reach` mean inside (inner approximation), `avoid` means outside the shape
//! inflated by the robot radius (outer approximation). Time windows stay in time units here;
//! the encoder turns them into sample windows exactly as the verifier does.

use clarify_logic::stl::{CmpOp, Expr, Formula, Interval, Prop};
use clarify_scene::Scene;

use super::MilpError;
use super::geometry::{Approx, HalfSpace, Region, region_of};

/// A linear function of the robot point and time: `coef · p + time_coef · t + constant`.
/// An atom holds with margin ρ when its value is ≥ ρ.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinAtom {
    /// Coefficients on x, y, z.
    pub coef: [f64; 3],
    /// Coefficient on the sample time.
    pub time_coef: f64,
    /// Constant term.
    pub constant: f64,
}

impl LinAtom {
    fn negated(self) -> LinAtom {
        LinAtom {
            coef: self.coef.map(|c| -c),
            time_coef: -self.time_coef,
            constant: -self.constant,
        }
    }

    fn depth_of(face: &HalfSpace) -> LinAtom {
        LinAtom {
            coef: face.normal.map(|c| -c),
            time_coef: 0.0,
            constant: face.offset,
        }
    }
}

/// One node of the normal-form formula; children are indices into [`Nnf::nodes`].
#[derive(Debug, Clone, PartialEq)]
pub enum Node {
    /// A constant verdict.
    Const(bool),
    /// A linear atom.
    Atom(LinAtom),
    /// Conjunction.
    And(Vec<usize>),
    /// Disjunction.
    Or(Vec<usize>),
    /// Next sample; `weak` decides the verdict past the last sample.
    Next {
        /// True at the last sample when weak, false when strong.
        weak: bool,
        /// The operand.
        arg: usize,
    },
    /// `F[a,b]`.
    Eventually(Interval, usize),
    /// `G[a,b]`.
    Always(Interval, usize),
    /// Closed until `φ U[a,b] ψ`.
    Until(Interval, usize, usize),
    /// Its dual: `¬(¬φ U[a,b] ¬ψ)`, holds when at every switch time in the window ψ holds or φ
    /// held at some point from now up to it.
    Release(Interval, usize, usize),
}

/// A formula in negation normal form, stored as an arena with the root last.
#[derive(Debug, Clone, PartialEq)]
pub struct Nnf {
    /// Nodes; children always precede their parents.
    pub nodes: Vec<Node>,
}

impl Nnf {
    /// The root node's index.
    pub fn root(&self) -> usize {
        self.nodes.len() - 1
    }
}

/// How propositions are turned into geometry.
#[derive(Debug, Clone, Copy)]
pub struct Grounding {
    /// Spatial dimension of the robot point (2 or 3).
    pub dim: usize,
    /// Radius of the robot's footprint; `avoid` keeps the whole disc/ball out.
    pub robot_radius: f64,
}

/// Converts `formula` to negation normal form, grounding its propositions in `scene`.
pub fn normal_form(
    scene: &Scene,
    formula: &Formula,
    grounding: Grounding,
) -> Result<Nnf, MilpError> {
    let mut builder = Builder {
        scene,
        grounding,
        nodes: Vec::new(),
    };
    builder.visit(formula, true)?;
    Ok(Nnf {
        nodes: builder.nodes,
    })
}

struct Builder<'a> {
    scene: &'a Scene,
    grounding: Grounding,
    nodes: Vec<Node>,
}

impl Builder<'_> {
    fn push(&mut self, node: Node) -> usize {
        self.nodes.push(node);
        self.nodes.len() - 1
    }

    fn visit(&mut self, f: &Formula, positive: bool) -> Result<usize, MilpError> {
        let node = match f {
            Formula::True => Node::Const(positive),
            Formula::False => Node::Const(!positive),
            Formula::Pred(p) => {
                let lhs = linear(&p.lhs)?;
                let rhs = linear(&p.rhs)?;
                let diff = sub(lhs, rhs);
                match (p.op, positive) {
                    (CmpOp::Gt | CmpOp::Ge, true) | (CmpOp::Lt | CmpOp::Le, false) => {
                        Node::Atom(diff)
                    }
                    (CmpOp::Lt | CmpOp::Le, true) | (CmpOp::Gt | CmpOp::Ge, false) => {
                        Node::Atom(diff.negated())
                    }
                    // ρ(==) = −|d| = min(d, −d), and ρ(!=) = |d| = max(d, −d).
                    (CmpOp::Eq, true) | (CmpOp::Ne, false) => {
                        let a = self.push(Node::Atom(diff));
                        let b = self.push(Node::Atom(diff.negated()));
                        Node::And(vec![a, b])
                    }
                    (CmpOp::Ne, true) | (CmpOp::Eq, false) => {
                        let a = self.push(Node::Atom(diff));
                        let b = self.push(Node::Atom(diff.negated()));
                        Node::Or(vec![a, b])
                    }
                }
            }
            Formula::Prop(p) => return self.proposition(p, positive),
            Formula::Not(a) => return self.visit(a, !positive),
            Formula::And(v) | Formula::Or(v) => {
                let kids = v
                    .iter()
                    .map(|c| self.visit(c, positive))
                    .collect::<Result<Vec<_>, _>>()?;
                if matches!(f, Formula::And(_)) == positive {
                    Node::And(kids)
                } else {
                    Node::Or(kids)
                }
            }
            Formula::Implies(a, b) => {
                let na = self.visit(a, !positive)?;
                let pb = self.visit(b, positive)?;
                if positive {
                    Node::Or(vec![na, pb])
                } else {
                    Node::And(vec![na, pb])
                }
            }
            Formula::Iff(a, b) => {
                let ab = Formula::Implies(a.clone(), b.clone());
                let ba = Formula::Implies(b.clone(), a.clone());
                return self.visit(&Formula::And(vec![ab, ba]), positive);
            }
            Formula::Next(a) => {
                let arg = self.visit(a, positive)?;
                Node::Next {
                    weak: positive,
                    arg,
                }
            }
            Formula::Eventually(i, a) => {
                let arg = self.visit(a, positive)?;
                if positive {
                    Node::Eventually(*i, arg)
                } else {
                    Node::Always(*i, arg)
                }
            }
            Formula::Always(i, a) => {
                let arg = self.visit(a, positive)?;
                if positive {
                    Node::Always(*i, arg)
                } else {
                    Node::Eventually(*i, arg)
                }
            }
            Formula::Until(i, a, b) => {
                let pa = self.visit(a, positive)?;
                let pb = self.visit(b, positive)?;
                if positive {
                    Node::Until(*i, pa, pb)
                } else {
                    Node::Release(*i, pa, pb)
                }
            }
        };
        Ok(self.push(node))
    }

    fn proposition(&mut self, p: &Prop, positive: bool) -> Result<usize, MilpError> {
        let [id] = p.args.as_slice() else {
            return Err(MilpError::BadSpec(format!(
                "{}: a metric proposition takes exactly one object id",
                p.key()
            )));
        };
        let object = self
            .scene
            .objects
            .iter()
            .find(|o| &o.id == id)
            .ok_or_else(|| {
                MilpError::BadSpec(format!(
                    "{}: scene `{}` has no object `{id}`",
                    p.key(),
                    self.scene.name
                ))
            })?;
        let dim = self.grounding.dim;
        // (want inside?, inflation): `avoid` positive = outside the inflated shape.
        let (inside, inflate) = match (p.name.as_str(), positive) {
            ("reach" | "in" | "at", true) => (true, 0.0),
            ("reach" | "in" | "at", false) => (false, 0.0),
            ("avoid", true) => (false, self.grounding.robot_radius),
            ("avoid", false) => (true, 0.0),
            (other, _) => {
                return Err(MilpError::BadSpec(format!(
                    "{}: unknown proposition `{other}` (expected reach, in, at or avoid)",
                    p.key()
                )));
            }
        };
        let approx = if inside { Approx::Inner } else { Approx::Outer };
        let region = region_of(&object.geometry, dim, approx)
            .map_err(|e| MilpError::BadSpec(format!("{}: {e}", p.key())))?
            .inflated(inflate);
        Ok(self.region_test(&region, inside))
    }

    /// Inside a union = some piece has every face depth ≥ ρ; outside = every piece has some
    /// face with negative depth ≤ −ρ.
    fn region_test(&mut self, region: &Region, inside: bool) -> usize {
        let mut pieces = Vec::with_capacity(region.pieces.len());
        for piece in &region.pieces {
            let faces: Vec<usize> = piece
                .faces
                .iter()
                .map(|h| {
                    let a = LinAtom::depth_of(h);
                    self.push(Node::Atom(if inside { a } else { a.negated() }))
                })
                .collect();
            let node = if inside {
                Node::And(faces)
            } else {
                Node::Or(faces)
            };
            pieces.push(self.push(node));
        }
        if pieces.len() == 1 {
            return pieces[0];
        }
        self.push(if inside {
            Node::Or(pieces)
        } else {
            Node::And(pieces)
        })
    }
}

fn sub(a: LinAtom, b: LinAtom) -> LinAtom {
    LinAtom {
        coef: [
            a.coef[0] - b.coef[0],
            a.coef[1] - b.coef[1],
            a.coef[2] - b.coef[2],
        ],
        time_coef: a.time_coef - b.time_coef,
        constant: a.constant - b.constant,
    }
}

fn scale(a: LinAtom, k: f64) -> LinAtom {
    LinAtom {
        coef: a.coef.map(|c| c * k),
        time_coef: a.time_coef * k,
        constant: a.constant * k,
    }
}

fn constant_of(a: &LinAtom) -> Option<f64> {
    (a.coef == [0.0; 3] && a.time_coef == 0.0).then_some(a.constant)
}

/// Reads a linear expression over the signals `x`, `y`, `z`, `t`.
fn linear(e: &Expr) -> Result<LinAtom, MilpError> {
    let zero = LinAtom {
        coef: [0.0; 3],
        time_coef: 0.0,
        constant: 0.0,
    };
    Ok(match e {
        Expr::Num(v) => LinAtom {
            constant: *v,
            ..zero
        },
        Expr::Var(name) => {
            let mut a = zero;
            match name.as_str() {
                "x" => a.coef[0] = 1.0,
                "y" => a.coef[1] = 1.0,
                "z" => a.coef[2] = 1.0,
                "t" | "time" => a.time_coef = 1.0,
                other => {
                    return Err(MilpError::Unsupported(format!(
                        "signal `{other}`: the MILP planner plans the robot point (x, y, z) and \
                         time t only"
                    )));
                }
            }
            a
        }
        Expr::Neg(a) => linear(a)?.negated(),
        Expr::Add(a, b) => {
            let (a, b) = (linear(a)?, linear(b)?);
            sub(a, b.negated())
        }
        Expr::Sub(a, b) => sub(linear(a)?, linear(b)?),
        Expr::Mul(a, b) => {
            let (a, b) = (linear(a)?, linear(b)?);
            match (constant_of(&a), constant_of(&b)) {
                (Some(k), _) => scale(b, k),
                (_, Some(k)) => scale(a, k),
                _ => return Err(nonlinear(e)),
            }
        }
        Expr::Div(a, b) => {
            let (a, b) = (linear(a)?, linear(b)?);
            match constant_of(&b) {
                Some(k) if k != 0.0 => scale(a, 1.0 / k),
                _ => return Err(nonlinear(e)),
            }
        }
    })
}

fn nonlinear(e: &Expr) -> MilpError {
    MilpError::Unsupported(format!(
        "predicate term {e:?} is not linear in x, y, z, t; the MILP planner needs linear predicates"
    ))
}
