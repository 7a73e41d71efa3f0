//! Language modules for Clarify (DESIGN §8): the four language roles of the paper (propose
//! candidate specifications with priors, verbalise a contrast as a question, score an answer,
//! regenerate candidates), simulated users, and the LM / LM+P baselines.
//!
//! ```text
//!   text, vocab, grounding   words, the scene's referents, referring-expression grounding
//!   instruction              cue words → goals, order, windows, avoidances (an Analysis)
//!   sketch, aspects          task sketches compiled to formulas; aspects read back from any
//!                            formula, and their structural difference
//!   candidates               candidate construction from the template families, with priors
//!   question, answer         contrast → question text; free-text answer → facts
//!   constraints              what the dialogue has taught, checked against any formula
//!   offline                  the embedded default LanguageModule
//!   users                    rule-based simulated user conditioned on φ*
//!   baselines                LM and LM+P, driven by the offline module's own confidence
//!   llm                      chat-completion backends with structured output
//! ```

pub mod answer;
pub mod aspects;
pub mod candidates;
pub mod constraints;
pub mod error;
pub mod grounding;
pub mod instruction;
pub mod lexicon;
pub mod llm;
pub mod offline;
pub mod question;
pub mod sketch;
pub mod text;
pub mod timing;
pub mod vocab;

pub use error::LangError;
pub use offline::{OfflineConfig, OfflineLanguage};
pub mod baselines;
pub mod users;

use clarify_bal::LanguageModule;
use clarify_scene::Scene;

/// The language module a name selects for a scene: `offline` (the embedded default); other
/// names are LLM backends from the configuration (see [`llm`]).
pub fn language_for(scene: &Scene, name: &str) -> Result<Box<dyn LanguageModule>, LangError> {
    if name == "offline" {
        return Ok(Box::new(OfflineLanguage::new(
            scene,
            OfflineConfig::default(),
        )));
    }
    let backend = llm::LlmConfig::load()?.resolve(name)?;
    let client = llm::HttpLlm::new(backend)?;
    Ok(Box::new(llm::LlmLanguage::new(
        vocab::Vocabulary::from_scene(scene),
        Box::new(client),
    )))
}
