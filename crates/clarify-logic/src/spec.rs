//! One type for a task specification, so the Bayesian loop, the language modules and the
//! planners can handle STL (tabletop, Go2 sites) and LTL (City) tasks alike.

use serde::{Deserialize, Serialize};

use crate::ltl::Ltl;
use crate::stl::Formula;

/// A task specification: an STL formula or an LTL formula.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Spec {
    /// Signal Temporal Logic (continuous-state domains).
    Stl(Formula),
    /// Linear Temporal Logic over landmark propositions (graph domains).
    Ltl(Ltl),
}
