//! The grammar VAE over task specifications (paper §III-C, §IV; Kusner et al. 2017).
//!
//! ```text
//!   formula ──grammar──▶ production sequence ──encoder (BiLSTM)──▶ μ, log σ² ∈ R^16
//!   z ──decoder (GRU, masked by a non-terminal stack)──▶ production sequence ──▶ formula
//! ```
//!
//! Every kernel is hand-written on the `gemm` crate with manual backpropagation and checked
//! against finite differences. Modules: `model` (config, weights), `lstm`, `gru`, `encoder`,
//! `decoder` (teacher forcing and the reference masked decoder), `inference` (the batched
//! encoder and decoder the public API runs, checked against `encoder` and `decoder`),
//! `activation` (vectorisable exp, sigmoid, tanh), `objective` (ELBO, free bits, batch split
//! over threads), `adam`, `train`, `checkpoint` (safetensors), `codec` (the public API),
//! `corpus` (template training data), `eval` (validity, reconstruction, latent vs tree-edit
//! distance), `plot` (learning curve), `pipeline` (the `clarify vae` jobs).
//!
//! Using a shipped model in a scene (what a `LatentCodec` implementation wraps):
//!
//! ```no_run
//! use std::sync::Arc;
//! use clarify_vae::{SceneCodec, Vae, VaeDomain};
//!
//! let vae = Arc::new(Vae::builtin(VaeDomain::Panda)?);
//! // Slots bind to the scene's ordered proposition list, `Scene::propositions()`.
//! let props = vec!["reach(red_cube)".to_string(), "avoid(red_cube)".to_string()];
//! let codec = SceneCodec::new(vae, &props)?;
//! let spec = clarify_logic::Spec::Stl(clarify_logic::stl::parse("F[0,3] reach(red_cube)")?);
//! let z = codec.encode(&[spec])?; // latent means, 16 numbers each
//! let back = codec.decode(&z)?; // Some(spec) per point, grounded in `props`
//! let explore = codec.sample_prior(8, 7)?; // (point, spec) pairs from N(0, I)
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub mod activation;
pub mod adam;
pub mod checkpoint;
pub mod codec;
pub mod corpus;
pub mod decoder;
pub mod encoder;
pub mod eval;
pub mod gru;
pub mod inference;
pub mod linalg;
pub mod lstm;
pub mod model;
pub mod objective;
pub mod pipeline;
pub mod plot;
pub mod refine;
pub mod train;

pub use codec::{SceneCodec, Vae, VaeError};
pub use corpus::VaeDomain;
pub use model::ModelConfig;
pub use train::{TrainOptions, TrainReport, train};

#[cfg(test)]
mod gradcheck;
