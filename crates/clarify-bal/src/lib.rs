//! The Bayesian core of Clarify (paper §III-C to §III-E, Algorithm 1): a Gaussian process over
//! utility in the grammar VAE's latent space, the information-gain acquisition, the latent
//! candidate pool, posterior entropy and stopping, and the episode loop with its journal.
//!
//! ```text
//!   traits       the seams: LanguageModule, User, LatentCodec, SpecPlanner
//!   linalg       Cholesky with jitter retry, triangular solves, inverse (f64, SIMD inner loops)
//!   gp/          the utility model: kernels, marginal likelihood + gradient, bounded L-BFGS
//!   acquisition  eq. 3 (information gain + λ μ), φ_best, posterior entropy
//!   pool         Z_t = encoded candidates ∪ decoded, grounded, deduplicated latent samples
//!   stopping     approval, budget, entropy plateau
//!   episode/     Algorithm 1: run_episode (with a User) and EpisodeState (step by step)
//!   journal      JSON-lines record of every round, for inspection, replay and resume
//!   fakes        small deterministic stand-ins for the traits (tests, benches, demos)
//!   synthetic    reproducible regression data shared with the BoTorch comparison script
//! ```
//!
//! It talks to the language module, the user, the VAE and the planner only through the traits
//! in [`traits`], so it runs with any backend and is tested with fakes.

pub mod acquisition;
pub mod episode;
pub mod error;
pub mod fakes;
pub mod gp;
pub mod journal;
pub mod linalg;
pub mod pool;
pub mod stopping;
pub mod synthetic;
pub mod traits;

pub use episode::{
    EpisodeConfig, EpisodeResult, EpisodeState, Prompt, StageTimings, drive, resume_episode,
    run_episode,
};
pub use error::BalError;
pub use gp::{GaussianProcess, GpConfig, GpError, Hyperparameters, Observation, Prediction};
pub use journal::{Journal, JournalContents, Record, parse_journal, read_journal};
pub use pool::{PoolConfig, canonical_formula};
pub use stopping::{EntropyScope, StopMode, StopReason};
pub use traits::{
    BoxError, Candidate, LanguageModule, LatentCodec, PlanSummary, Question, SpecPlanner, Turn,
    User,
};
