//! End-to-end jobs behind `clarify vae train` and `clarify vae eval`: corpus, training,
//! checkpoint, learning curve, evaluation.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::codec::{Vae, VaeError};
use crate::corpus::{self, VaeDomain};
use crate::eval::{EvalReport, evaluate};
use crate::model::ModelConfig;
use crate::train::{TrainOptions, TrainReport, train_with};

/// Seed offset of the held-out corpus, so it never overlaps a training corpus seed.
pub const HELDOUT_SEED: u64 = 0x5eed_0000_0000;

/// A training job.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct TrainJob {
    /// Which fragment.
    pub domain: VaeDomain,
    /// `paper`, `small`, `wide` or `tiny`.
    pub config: String,
    /// Training formulas.
    pub corpus: usize,
    /// Held-out formulas.
    pub heldout: usize,
    /// Optimiser settings.
    pub options: TrainOptions,
    /// Continue from this checkpoint's weights (same grammar and configuration) instead of a
    /// fresh initialisation; Adam starts afresh.
    #[serde(default)]
    pub init: Option<PathBuf>,
}

/// What a training job wrote.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct TrainOutcome {
    /// The checkpoint.
    pub model: PathBuf,
    /// The learning-curve SVG.
    pub curve_svg: PathBuf,
    /// The training report.
    pub report: TrainReport,
    /// Parameters of the model.
    pub parameters: usize,
}

fn bad(place: &str, reason: impl Into<String>) -> VaeError {
    VaeError::Checkpoint {
        place: place.to_string(),
        reason: reason.into(),
    }
}

/// The held-out derivations of a domain (seeded independently of any training corpus).
pub fn heldout(domain: VaeDomain, n: usize, seed: u64) -> Result<Vec<Vec<usize>>, VaeError> {
    corpus::derivations(domain, n, HELDOUT_SEED ^ seed).map_err(|e| bad("held-out corpus", e))
}

/// Runs a job: draws the corpus, trains, saves the best checkpoint to `out` with the job and
/// `command` in its metadata, and draws the learning curve next to it (`<out>.svg`).
pub fn run_training(job: &TrainJob, out: &Path, command: &str) -> Result<TrainOutcome, VaeError> {
    let domain = job.domain;
    let config = ModelConfig::named(&job.config, domain.max_len()).ok_or_else(|| {
        bad(
            "--config",
            format!("`{}` is not paper, small, wide or tiny", job.config),
        )
    })?;
    let data =
        corpus::derivations(domain, job.corpus, job.options.seed).map_err(|e| bad("corpus", e))?;
    let held = heldout(domain, job.heldout, job.options.seed)?;
    let mut vae = match &job.init {
        None => Vae::new(config, domain.grammar(), job.options.seed),
        Some(path) => {
            let mut v = Vae::load(path, domain.grammar())?;
            // A model trained before the pooled read-out continues with it added (at zero
            // weight, so training starts from the same function).
            if config.pooled && !v.config().pooled {
                v.widen_to_pooled();
            }
            // Likewise a narrower decoder continues widened, computing what it did
            // (`widen_decoder` leaves a decoder at least that wide alone).
            if config.hidden == v.config().hidden {
                v.widen_decoder(config.decoder_hidden(), job.options.seed);
            }
            if v.config() != &config {
                return Err(bad(
                    &path.display().to_string(),
                    format!(
                        "was trained with {:?}, not the `{}` configuration",
                        v.config(),
                        job.config
                    ),
                ));
            }
            v
        }
    };
    let title = format!("{} ({})", domain.name(), job.config);
    let curve_svg = out.with_extension("svg");
    let mut save_error = None;
    let report = train_with(&mut vae, &data, &held, &job.options, &mut |model, curve| {
        let extra = [
            ("domain".to_string(), domain.name().to_string()),
            ("command".to_string(), command.to_string()),
            ("status".to_string(), "in progress".to_string()),
        ];
        if let Err(e) = model.save(out, &extra) {
            save_error = Some(e);
        }
        // A failed interim plot is not fatal; the final one reports its error.
        let _ = crate::plot::learning_curve(curve, &title, &curve_svg);
    });
    if let Some(e) = save_error {
        return Err(e);
    }
    let summary = serde_json::json!({
        "best_step": report.best_step,
        "best_token_exact": report.best_token_exact,
        "best_formula_exact": report.best_formula_exact,
        "wall_s": report.wall_s,
        "step_s": report.step_s,
    });
    let extra = vec![
        ("domain".to_string(), domain.name().to_string()),
        ("command".to_string(), command.to_string()),
        (
            "job".to_string(),
            serde_json::to_string(job).unwrap_or_default(),
        ),
        ("training".to_string(), summary.to_string()),
    ];
    vae.save(out, &extra)?;
    crate::plot::learning_curve(&report.curve, &title, &curve_svg)
        .map_err(|e| bad("learning curve", e))?;
    let curve_json = out.with_extension("curve.json");
    let text = serde_json::to_string_pretty(&report).unwrap_or_default();
    std::fs::write(&curve_json, text)
        .map_err(|e| bad(&curve_json.display().to_string(), e.to_string()))?;
    Ok(TrainOutcome {
        model: out.to_path_buf(),
        curve_svg,
        parameters: vae.weights().parameter_count(),
        report,
    })
}

/// Evaluates a model (a file, or the built-in one) on `n` prior samples and `n` held-out formulas.
pub fn run_eval(
    domain: VaeDomain,
    model: Option<&Path>,
    n: usize,
    seed: u64,
) -> Result<EvalReport, VaeError> {
    let vae = match model {
        Some(p) => Vae::load(p, domain.grammar())?,
        None => Vae::builtin(domain)?,
    };
    let held = heldout(domain, n, seed)?;
    Ok(evaluate(&vae, &held, n, seed))
}
