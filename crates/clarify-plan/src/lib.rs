//! Planners for Clarify: turn an inferred specification into a trajectory that provably satisfies
//! it (paper eq. 4). Every planner sits behind [`planner::Planner`], and every returned plan has
//! been re-verified with the exact semantics of clarify-logic.
//!
//! ```text
//!   planner     the trait, Plan, PlanError, options
//!   kinematics  Franka Panda forward kinematics and Jacobian (modified DH)
//!   gradient    smooth-robustness trajectory optimisation for the Panda (Adam, multi-start)
//!   milp        big-M MILP encoding of STL for linear dynamics (good_lp)
//!   tracking    Go2 unicycle MPC with a CBF-QP safety filter (Clarabel)
//!   automaton   Büchi/DFA × transition-system product search (City)
//! ```

pub mod automaton;
pub mod gradient;
pub mod kinematics;
pub mod milp;
pub mod planner;
pub mod tracking;
