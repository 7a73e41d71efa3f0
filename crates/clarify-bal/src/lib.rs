//! The Bayesian core of Clarify (paper §III-C to §III-E, Algorithm 1): a Gaussian process over
//! utility in the grammar VAE's latent space, the information-gain acquisition, the latent
//! candidate pool, posterior entropy and stopping, and the episode loop with its journal.
//!
//! ```text
//!   traits       the seams: LanguageModule, User, LatentCodec, SpecPlanner
//!   linalg       Cholesky with jitter retry, triangular solves, inverse (f64, SIMD inner loops)
//!   gp/          the utility model: kernels, marginal likelihood + gradient, bounded L-BFGS
//!   synthetic    reproducible regression data shared with the BoTorch comparison script
//! ```
//!
//! It talks to the language module, the user, the VAE and the planner only through the traits
//! in [`traits`], so it runs with any backend and is tested with fakes.

pub mod gp;
pub mod linalg;
pub mod synthetic;
pub mod traits;

pub use gp::{GaussianProcess, GpConfig, GpError, Hyperparameters, Observation, Prediction};
pub use traits::{
    BoxError, Candidate, LanguageModule, LatentCodec, PlanSummary, Question, SpecPlanner, Turn,
    User,
};
