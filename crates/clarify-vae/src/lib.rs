//! The grammar VAE over task specifications (paper §III-C, §IV; Kusner et al. 2017).
//!
//! ```text
//!   formula ──grammar──▶ production sequence ──encoder (BiLSTM)──▶ μ, log σ² ∈ R^16
//!   z ──decoder (GRU, masked by a non-terminal stack)──▶ production sequence ──▶ formula
//! ```
//!
//! Every kernel is hand-written on the `gemm` crate with manual backpropagation and checked
//! against finite differences. Modules: `model` (config, weights), `lstm`, `gru`, `encoder`,
//! `decoder` (teacher forcing and masked decoding), `objective` (ELBO, free bits, batch split
//! over threads), `adam`, `train`, `checkpoint` (safetensors), `codec` (the public API).

pub mod adam;
pub mod checkpoint;
pub mod codec;
pub mod corpus;
pub mod decoder;
pub mod encoder;
pub mod eval;
pub mod gru;
pub mod linalg;
pub mod lstm;
pub mod model;
pub mod objective;
pub mod pipeline;
pub mod plot;
pub mod train;

pub use codec::{SceneCodec, Vae, VaeError};
pub use corpus::VaeDomain;
pub use model::ModelConfig;
pub use train::{TrainOptions, TrainReport, train};

#[cfg(test)]
mod gradcheck;
