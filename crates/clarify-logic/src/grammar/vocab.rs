//! A scene's ordered proposition list, which binds the grammar's slots `p_k` to propositions.

use std::collections::HashMap;

use super::{GrammarError, Logic};
use crate::stl::Prop;

/// The propositions slot k stands for in one scene: `Scene::propositions()` in order.
#[derive(Debug, Clone, PartialEq)]
pub struct Vocabulary {
    logic: Logic,
    keys: Vec<String>,
    props: Vec<Prop>,
    index: HashMap<String, usize>,
}

impl Vocabulary {
    /// Binds slots to a scene's proposition strings, e.g. `["reach(cube_1)", "avoid(cube_1)"]`
    /// (STL) or `["at(cafe_2)", ...]` / `["cafe_2", ...]` (LTL, where `at(l)` means landmark l).
    pub fn new(logic: Logic, propositions: &[String]) -> Result<Self, GrammarError> {
        let mut keys = Vec::with_capacity(propositions.len());
        let mut props = Vec::with_capacity(propositions.len());
        for raw in propositions {
            let parsed = parse_prop(raw.trim());
            match logic {
                Logic::Stl => {
                    let prop =
                        parsed.ok_or_else(|| GrammarError::UnknownProposition(raw.clone()))?;
                    keys.push(prop.key());
                    props.push(prop);
                }
                Logic::Ltl => {
                    let id = match parsed {
                        Some(p) if p.name == "at" && p.args.len() == 1 => p.args[0].clone(),
                        _ => raw.trim().to_string(),
                    };
                    props.push(Prop::unary("at", id.clone()));
                    keys.push(id);
                }
            }
        }
        let index = keys
            .iter()
            .enumerate()
            .map(|(i, k)| (k.clone(), i))
            .collect();
        Ok(Vocabulary {
            logic,
            keys,
            props,
            index,
        })
    }

    /// A scene-free vocabulary of `n` abstract slots: STL `slot(sK)`, LTL `slot_K`; template
    /// formulas over slots and training data use it.
    pub fn synthetic(logic: Logic, n: usize) -> Self {
        let names: Vec<String> = (0..n)
            .map(|k| match logic {
                Logic::Stl => format!("slot(s{k})"),
                Logic::Ltl => format!("slot_{k}"),
            })
            .collect();
        // Both spellings parse by construction, so this cannot fail.
        Vocabulary::new(logic, &names).unwrap_or(Vocabulary {
            logic,
            keys: Vec::new(),
            props: Vec::new(),
            index: HashMap::new(),
        })
    }

    /// Which logic the vocabulary is written for.
    pub fn logic(&self) -> Logic {
        self.logic
    }

    /// Number of propositions.
    pub fn len(&self) -> usize {
        self.keys.len()
    }

    /// Whether the scene has no propositions.
    pub fn is_empty(&self) -> bool {
        self.keys.is_empty()
    }

    /// The slot of an STL proposition.
    pub fn slot_of_prop(&self, p: &Prop) -> Result<usize, GrammarError> {
        self.slot_of_key(&p.key())
    }

    /// The slot of a proposition key (`reach(cube_1)` for STL, a landmark id for LTL).
    pub fn slot_of_key(&self, key: &str) -> Result<usize, GrammarError> {
        self.index
            .get(key)
            .copied()
            .ok_or_else(|| GrammarError::UnknownProposition(key.to_string()))
    }

    /// The STL proposition of slot k.
    pub fn prop(&self, slot: usize) -> Result<&Prop, GrammarError> {
        self.props.get(slot).ok_or(GrammarError::UnboundSlot {
            slot,
            len: self.len(),
        })
    }

    /// The key (LTL: landmark id) of slot k.
    pub fn key(&self, slot: usize) -> Result<&str, GrammarError> {
        self.keys
            .get(slot)
            .map(String::as_str)
            .ok_or(GrammarError::UnboundSlot {
                slot,
                len: self.len(),
            })
    }
}

/// Parses `name(a,b)` into a proposition; `None` if it is not of that shape.
fn parse_prop(s: &str) -> Option<Prop> {
    let open = s.find('(')?;
    let inner = s.strip_suffix(')')?.get(open + 1..)?;
    let name = s[..open].trim();
    let args: Vec<String> = inner.split(',').map(|a| a.trim().to_string()).collect();
    if name.is_empty() || args.iter().any(String::is_empty) {
        return None;
    }
    Some(Prop {
        name: name.to_string(),
        args,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stl_vocabulary_maps_keys_to_slots_in_scene_order() {
        let v = Vocabulary::new(
            Logic::Stl,
            &[
                "reach(cube_1)".into(),
                "avoid(cube_1)".into(),
                "in(a, b)".into(),
            ],
        )
        .unwrap();
        assert_eq!(v.slot_of_prop(&Prop::unary("avoid", "cube_1")).unwrap(), 1);
        assert_eq!(
            v.prop(2).unwrap().args,
            vec!["a".to_string(), "b".to_string()]
        );
        assert!(v.prop(3).is_err());
    }

    #[test]
    fn ltl_vocabulary_accepts_at_propositions_and_bare_ids() {
        let v = Vocabulary::new(Logic::Ltl, &["at(cafe_2)".into(), "bank".into()]).unwrap();
        assert_eq!(v.slot_of_key("cafe_2").unwrap(), 0);
        assert_eq!(v.key(1).unwrap(), "bank");
    }

    #[test]
    fn malformed_stl_proposition_is_rejected() {
        assert!(Vocabulary::new(Logic::Stl, &["reach(".into()]).is_err());
    }
}
