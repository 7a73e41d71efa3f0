//! Reading a template formula back into the parts a person talks about: goals with their
//! windows and stays, how goals combine, precedences and avoidances.

use clarify_logic::ltl::Ltl;
use clarify_logic::stl::Formula;

/// One goal visit as the instruction would mention it.
#[derive(Debug, Clone, PartialEq)]
pub struct Visit {
    /// The goal slot (`g0`, …).
    pub slot: String,
    /// Time window in seconds (relative to the previous goal inside a sequence); `None` when
    /// the window is the whole horizon or the logic has no time (LTL).
    pub window: Option<(f64, f64)>,
    /// Seconds to stay once there.
    pub stay: Option<f64>,
    /// Visit again and again (LTL `G F`).
    pub repeat: bool,
}

/// How goals combine.
#[derive(Debug, Clone, PartialEq)]
pub enum Core {
    /// One goal.
    Visit(Visit),
    /// All (`and`) or any (`or`) of the parts.
    Tree {
        /// `true` for a conjunction.
        all: bool,
        /// The parts.
        parts: Vec<Core>,
    },
    /// Goals in this order.
    Sequence(Vec<Visit>),
}

/// A formula read back into its spoken parts.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Reading {
    /// Conjoined goal structures.
    pub core: Vec<Core>,
    /// Precedences `(earlier, later)`: `later` must not be reached before `earlier`.
    pub befores: Vec<(String, String)>,
    /// Obstacle slots to keep clear of all the time.
    pub avoids: Vec<String>,
}

impl Reading {
    /// Every goal slot mentioned, in slot order.
    pub fn goal_slots(&self) -> Vec<String> {
        let mut out: Vec<String> = Vec::new();
        fn walk(c: &Core, out: &mut Vec<String>) {
            match c {
                Core::Visit(v) => out.push(v.slot.clone()),
                Core::Tree { parts, .. } => parts.iter().for_each(|p| walk(p, out)),
                Core::Sequence(vs) => out.extend(vs.iter().map(|v| v.slot.clone())),
            }
        }
        self.core.iter().for_each(|c| walk(c, &mut out));
        for (a, b) in &self.befores {
            out.push(a.clone());
            out.push(b.clone());
        }
        out.sort_by_key(|s| {
            s.trim_start_matches('g')
                .parse::<usize>()
                .unwrap_or(usize::MAX)
        });
        out.dedup();
        out
    }
}

/// Reads an abstract STL template formula; `whole` is the horizon's last second, so a window
/// `[0, whole]` reads as "no timing".
pub fn read_stl(formula: &Formula, whole: f64) -> Reading {
    let mut reading = Reading::default();
    let conjuncts: Vec<&Formula> = match formula {
        Formula::And(v) => v.iter().collect(),
        other => vec![other],
    };
    for c in conjuncts {
        match c {
            Formula::Always(_, inner) if slot_of(inner, "avoid").is_some() => {
                reading.avoids.extend(slot_of(inner, "avoid"));
            }
            Formula::Until(_, lhs, rhs) => {
                if let (Formula::Not(x), Some(y)) = (&**lhs, slot_of(rhs, "reach"))
                    && let Some(x) = slot_of(x, "reach")
                {
                    reading.befores.push((y, x));
                }
            }
            other => reading.core.extend(stl_core(other, whole)),
        }
    }
    reading
}

fn slot_of(f: &Formula, predicate: &str) -> Option<String> {
    match f {
        Formula::Prop(p) if p.name == predicate => p.args.first().cloned(),
        _ => None,
    }
}

fn stl_core(f: &Formula, whole: f64) -> Option<Core> {
    match f {
        Formula::And(v) | Formula::Or(v) => Some(Core::Tree {
            all: matches!(f, Formula::And(_)),
            parts: v.iter().filter_map(|c| stl_core(c, whole)).collect(),
        }),
        Formula::Eventually(..) => {
            let chain = stl_chain(f, whole);
            match chain.len() {
                0 => None,
                1 => chain.into_iter().next().map(Core::Visit),
                _ => Some(Core::Sequence(chain)),
            }
        }
        _ => None,
    }
}

/// `F[a,b] (G[0,d])? reach(g)`, or the nested `F[a,b] (here ∧ F …)` of a sequence.
fn stl_chain(f: &Formula, whole: f64) -> Vec<Visit> {
    let Formula::Eventually(i, body) = f else {
        return Vec::new();
    };
    let window = if i.lo <= 1e-9 && i.hi >= whole - 1e-9 {
        None
    } else {
        Some((i.lo, i.hi))
    };
    let visit = |here: &Formula| -> Option<Visit> {
        let (slot, stay) = match here {
            Formula::Always(j, inner) => (slot_of(inner, "reach")?, Some(j.hi)),
            other => (slot_of(other, "reach")?, None),
        };
        Some(Visit {
            slot,
            window,
            stay,
            repeat: false,
        })
    };
    match &**body {
        Formula::And(parts) if parts.len() == 2 => {
            let mut out: Vec<Visit> = visit(&parts[0]).into_iter().collect();
            out.extend(stl_chain(&parts[1], whole));
            out
        }
        other => visit(other).into_iter().collect(),
    }
}

/// Reads an abstract LTL template formula.
pub fn read_ltl(formula: &Ltl) -> Reading {
    let mut reading = Reading::default();
    let mut conjuncts = Vec::new();
    flatten(formula, true, &mut conjuncts);
    for c in conjuncts {
        match c {
            Ltl::Globally(inner) if matches!(&**inner, Ltl::Not(p) if matches!(**p, Ltl::Prop(_))) => {
                if let Ltl::Not(p) = &**inner
                    && let Ltl::Prop(o) = &**p
                {
                    reading.avoids.push(o.clone());
                }
            }
            Ltl::Until(lhs, rhs) => {
                if let (Ltl::Not(x), Ltl::Prop(y)) = (&**lhs, &**rhs)
                    && let Ltl::Prop(x) = &**x
                {
                    reading.befores.push((y.clone(), x.clone()));
                }
            }
            other => reading.core.extend(ltl_core(other)),
        }
    }
    reading
}

fn flatten<'a>(f: &'a Ltl, conj: bool, out: &mut Vec<&'a Ltl>) {
    match (f, conj) {
        (Ltl::And(a, b), true) | (Ltl::Or(a, b), false) => {
            flatten(a, conj, out);
            flatten(b, conj, out);
        }
        _ => out.push(f),
    }
}

fn ltl_core(f: &Ltl) -> Option<Core> {
    match f {
        Ltl::And(..) | Ltl::Or(..) => {
            let all = matches!(f, Ltl::And(..));
            let mut parts = Vec::new();
            flatten(f, all, &mut parts);
            Some(Core::Tree {
                all,
                parts: parts.into_iter().filter_map(ltl_core).collect(),
            })
        }
        Ltl::Globally(inner) => match &**inner {
            Ltl::Finally(p) => match &**p {
                Ltl::Prop(g) => Some(Core::Visit(Visit {
                    slot: g.clone(),
                    window: None,
                    stay: None,
                    repeat: true,
                })),
                _ => None,
            },
            _ => None,
        },
        Ltl::Finally(_) => {
            let chain = ltl_chain(f);
            match chain.len() {
                0 => None,
                1 => chain.into_iter().next().map(Core::Visit),
                _ => Some(Core::Sequence(chain)),
            }
        }
        _ => None,
    }
}

fn ltl_chain(f: &Ltl) -> Vec<Visit> {
    let visit = |g: &str| Visit {
        slot: g.to_string(),
        window: None,
        stay: None,
        repeat: false,
    };
    match f {
        Ltl::Finally(body) => match &**body {
            Ltl::Prop(g) => vec![visit(g)],
            Ltl::And(a, rest) => match &**a {
                Ltl::Prop(g) => {
                    let mut out = vec![visit(g)];
                    out.extend(ltl_chain(rest));
                    out
                }
                _ => Vec::new(),
            },
            _ => Vec::new(),
        },
        _ => Vec::new(),
    }
}
