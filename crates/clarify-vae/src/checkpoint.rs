//! Checkpoints: one safetensors file of f32 weights with PyTorch-style names; the metadata holds
//! the format version, the model configuration and the grammar's name and hash, so a model is
//! never run against a grammar it was not trained on.

use std::collections::HashMap;
use std::path::Path;

use clarify_logic::grammar::Grammar;
use safetensors::tensor::{Dtype, SafeTensors, TensorView};

use crate::codec::{Vae, VaeError};
use crate::model::{ModelConfig, Tables, Weights};

/// The metadata `format` value this version writes and reads.
pub const FORMAT: &str = "clarify-vae/1";

impl Vae {
    /// Serialises the model; `extra` metadata (e.g. the training command and scores) is kept.
    pub fn to_bytes(&self, extra: &[(String, String)]) -> Result<Vec<u8>, VaeError> {
        let fail = |reason: String| VaeError::Checkpoint {
            place: "serialise".into(),
            reason,
        };
        let named = self.weights.named();
        let bytes: Vec<Vec<u8>> = named
            .iter()
            .map(|(_, m)| m.data.iter().flat_map(|x| x.to_le_bytes()).collect())
            .collect();
        let mut views = Vec::with_capacity(named.len());
        for ((name, m), b) in named.iter().zip(&bytes) {
            let view = TensorView::new(Dtype::F32, vec![m.rows, m.cols], b)
                .map_err(|e| fail(format!("tensor {name}: {e}")))?;
            views.push((name.clone(), view));
        }
        let mut meta: HashMap<String, String> = extra.iter().cloned().collect();
        meta.insert("format".into(), FORMAT.into());
        meta.insert(
            "config".into(),
            serde_json::to_string(&self.config).map_err(|e| fail(e.to_string()))?,
        );
        meta.insert("grammar".into(), self.grammar.name().to_string());
        meta.insert("grammar_hash".into(), self.grammar.hash());
        safetensors::serialize(views, &Some(meta)).map_err(|e| fail(e.to_string()))
    }

    /// Writes the model to a file.
    pub fn save(&self, path: &Path, extra: &[(String, String)]) -> Result<(), VaeError> {
        let bytes = self.to_bytes(extra)?;
        std::fs::write(path, bytes).map_err(|e| VaeError::Checkpoint {
            place: path.display().to_string(),
            reason: format!("cannot write: {e}"),
        })
    }

    /// Reads a model from a file, checking it was trained on `grammar`.
    pub fn load(path: &Path, grammar: Grammar) -> Result<Self, VaeError> {
        let bytes = std::fs::read(path).map_err(|e| VaeError::Checkpoint {
            place: path.display().to_string(),
            reason: format!("cannot read: {e}"),
        })?;
        Vae::from_bytes(&bytes, grammar, &path.display().to_string())
    }

    /// Reads a model from bytes; `place` names the source in errors.
    pub fn from_bytes(bytes: &[u8], grammar: Grammar, place: &str) -> Result<Self, VaeError> {
        let fail = |reason: String| VaeError::Checkpoint {
            place: place.to_string(),
            reason,
        };
        let meta = metadata(bytes).map_err(&fail)?;
        let get = |k: &str| {
            meta.get(k).cloned().ok_or_else(|| {
                fail(format!(
                    "metadata has no `{k}`; not a clarify-vae checkpoint"
                ))
            })
        };
        let format = get("format")?;
        if format != FORMAT {
            return Err(fail(format!(
                "format `{format}` is not `{FORMAT}`; retrain with `clarify vae train`"
            )));
        }
        let hash = get("grammar_hash")?;
        if hash != grammar.hash() {
            return Err(fail(format!(
                "trained on grammar `{}` (hash {hash}) but loaded for grammar `{}` (hash {}); \
                 use the checkpoint of this domain or retrain it with `clarify vae train`",
                get("grammar")?,
                grammar.name(),
                grammar.hash()
            )));
        }
        let config: ModelConfig = serde_json::from_str(&get("config")?).map_err(|e| {
            fail(format!(
                "metadata `config` is not a model configuration: {e}"
            ))
        })?;
        let tensors = SafeTensors::deserialize(bytes).map_err(|e| fail(e.to_string()))?;
        let tables = Tables::new(&grammar);
        let mut weights = Weights::init(&config, tables.vocab, 0);
        let names: Vec<String> = weights.named().into_iter().map(|(n, _)| n).collect();
        for (name, m) in names.iter().zip(weights.mats_mut()) {
            let t = tensors
                .tensor(name)
                .map_err(|e| fail(format!("tensor `{name}`: {e}")))?;
            if t.dtype() != Dtype::F32 || t.shape() != [m.rows, m.cols] {
                return Err(fail(format!(
                    "tensor `{name}` is {:?} {:?}, expected F32 [{}, {}]",
                    t.dtype(),
                    t.shape(),
                    m.rows,
                    m.cols
                )));
            }
            for (x, b) in m.data.iter_mut().zip(t.data().chunks_exact(4)) {
                *x = f32::from_le_bytes([b[0], b[1], b[2], b[3]]);
            }
        }
        Ok(Vae {
            config,
            grammar,
            tables,
            weights,
        })
    }
}

/// The string metadata of a safetensors checkpoint.
pub fn metadata(bytes: &[u8]) -> Result<HashMap<String, String>, String> {
    let (_, meta) =
        SafeTensors::read_metadata(bytes).map_err(|e| format!("not a safetensors file: {e}"))?;
    Ok(meta.metadata().clone().unwrap_or_default())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_checkpoint_round_trips_exactly_and_refuses_another_grammar() {
        let vae = Vae::new(ModelConfig::tiny(20), Grammar::ltl_city(), 3);
        let bytes = vae.to_bytes(&[("note".into(), "test".into())]).unwrap();
        let back = Vae::from_bytes(&bytes, Grammar::ltl_city(), "mem").unwrap();
        assert_eq!(back.weights, vae.weights);
        assert_eq!(metadata(&bytes).unwrap()["note"], "test");
        let err = Vae::from_bytes(&bytes, Grammar::stl_panda(), "mem").unwrap_err();
        assert!(err.to_string().contains("hash"), "{err}");
    }
}
