//! The Bayesian core of Clarify (paper §III-C to §III-E, Algorithm 1): a Gaussian process over
//! utility in the grammar VAE's latent space, the information-gain acquisition, the latent
//! candidate pool, posterior entropy and stopping, and the episode loop with its journal.
//!
//! It talks to the language module, the user, the VAE and the planner only through the traits
//! in [`traits`], so it runs with any backend and is tested with fakes.

pub mod traits;

pub use traits::{
    BoxError, Candidate, LanguageModule, LatentCodec, PlanSummary, Question, SpecPlanner, Turn,
    User,
};
