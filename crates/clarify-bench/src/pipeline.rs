//! The assembled system for one scene: the shipped grammar VAE bound to the scene's
//! propositions, the domain's planner, the offline language module and the rule-based user,
//! each adapted to the Bayesian loop's traits.

use std::sync::{Arc, Mutex, OnceLock};

use clarify_bal::{BoxError, LatentCodec, PlanSummary, SpecPlanner};
use clarify_logic::Spec;
use clarify_plan::planner::{AutoPlanner, Plan, PlanOptions, Planner, Trajectory, verify};
use clarify_scene::{Domain, Scene};
use clarify_vae::{SceneCodec, Vae, VaeDomain};
use serde_json::json;

use crate::BenchError;

/// The grammar fragment (and so the shipped VAE) a domain uses.
pub fn vae_domain(domain: Domain) -> VaeDomain {
    match domain {
        Domain::Panda => VaeDomain::Panda,
        Domain::School | Domain::Factory => VaeDomain::Sites,
        Domain::City => VaeDomain::City,
    }
}

/// The shipped VAE of a fragment, loaded once per process and shared.
pub fn shipped_vae(domain: VaeDomain) -> Result<Arc<Vae>, BenchError> {
    type Loaded = Vec<(VaeDomain, Arc<Vae>)>;
    static CACHE: OnceLock<Mutex<Loaded>> = OnceLock::new();
    let cache = CACHE.get_or_init(|| Mutex::new(Vec::new()));
    let mut cache = cache
        .lock()
        .map_err(|_| BenchError::Internal("the VAE cache was poisoned".into()))?;
    if let Some((_, vae)) = cache.iter().find(|(d, _)| *d == domain) {
        return Ok(vae.clone());
    }
    let vae = Arc::new(
        Vae::builtin(domain)
            .map_err(|e| BenchError::Internal(format!("loading the shipped VAE: {e}")))?,
    );
    cache.push((domain, vae.clone()));
    Ok(vae)
}

/// The shipped VAE bound to `scene`'s proposition vocabulary.
pub fn scene_codec(scene: &Scene) -> Result<Codec, BenchError> {
    codec_with(scene, shipped_vae(vae_domain(scene.domain))?)
}

/// A given VAE bound to `scene`'s proposition vocabulary.
pub fn codec_with(scene: &Scene, vae: Arc<Vae>) -> Result<Codec, BenchError> {
    let codec = SceneCodec::new(vae, &scene.propositions()).map_err(|e| {
        BenchError::Internal(format!("binding the VAE to scene {}: {e}", scene.name))
    })?;
    Ok(Codec(codec))
}

/// The grammar VAE as the loop's [`LatentCodec`].
pub struct Codec(pub SceneCodec);

impl LatentCodec for Codec {
    fn dim(&self) -> usize {
        self.0.dim()
    }

    fn encode(&self, specs: &[Spec]) -> Result<Vec<Vec<f64>>, BoxError> {
        match self.0.encode(specs) {
            Ok(points) => Ok(points),
            // One formula the model cannot read (too long for its sequence length) must not
            // end the episode: encode each on its own, shortening the ones that do not fit.
            Err(_) => specs.iter().map(|s| self.encode_one(s)).collect(),
        }
    }

    fn decode(&self, points: &[Vec<f64>]) -> Result<Vec<Option<Spec>>, BoxError> {
        Ok(self.0.decode(points)?)
    }
}

impl Codec {
    /// Encodes one formula; one the model cannot read is encoded as its longest readable
    /// prefix of conjuncts (the safety terms at the end are the first to go), and one with no
    /// readable prefix as the latent prior's mean, where the GP knows least.
    fn encode_one(&self, spec: &Spec) -> Result<Vec<f64>, BoxError> {
        let mut current = spec.clone();
        loop {
            match self.0.encode(std::slice::from_ref(&current)) {
                Ok(mut p) if !p.is_empty() => return Ok(p.remove(0)),
                Ok(_) => return Err("the VAE returned no point".into()),
                Err(_) => match shorten(&current) {
                    Some(shorter) => current = shorter,
                    None => return Ok(vec![0.0; self.0.dim()]),
                },
            }
        }
    }
}

/// Drops the last conjunct of a top-level conjunction, if there is one to drop.
fn shorten(spec: &Spec) -> Option<Spec> {
    use clarify_logic::ltl::Ltl;
    use clarify_logic::stl::Formula;
    match spec {
        Spec::Stl(Formula::And(parts)) if parts.len() >= 2 => {
            Some(Spec::Stl(Formula::and(parts[..parts.len() - 1].to_vec())))
        }
        Spec::Ltl(Ltl::And(a, _)) => Some(Spec::Ltl((**a).clone())),
        _ => None,
    }
}

/// A verified plan, as the loop and the user see it.
#[derive(Debug, Clone)]
pub struct ScenePlan(pub Plan);

impl PlanSummary for ScenePlan {
    fn feasible(&self) -> bool {
        self.0.robustness >= 0.0
    }

    fn summary(&self) -> serde_json::Value {
        let p = &self.0;
        let length = match &p.trajectory {
            Trajectory::Metric(m) => m.times.len(),
            Trajectory::Graph(g) => g.nodes.len(),
        };
        json!({
            "planner": p.planner,
            "robustness": finite_or_label(p.robustness),
            "time_ms": p.wall_time.as_secs_f64() * 1e3,
            "length": length,
        })
    }
}

fn finite_or_label(x: f64) -> serde_json::Value {
    if x.is_finite() {
        json!(x)
    } else if x > 0.0 {
        json!("inf")
    } else {
        json!("-inf")
    }
}

/// The domain's planner bound to one scene, as the loop's [`SpecPlanner`].
pub struct ScenePlanner {
    scene: Arc<Scene>,
    planner: AutoPlanner,
    options: PlanOptions,
}

impl ScenePlanner {
    /// The automatic planner choice for `scene` with `options`.
    pub fn new(scene: Arc<Scene>, options: PlanOptions) -> Self {
        ScenePlanner {
            scene,
            planner: AutoPlanner::default(),
            options,
        }
    }
}

impl SpecPlanner for ScenePlanner {
    type Plan = ScenePlan;

    fn plan(&mut self, spec: &Spec) -> Result<ScenePlan, BoxError> {
        Ok(ScenePlan(self.planner.plan(
            &self.scene,
            spec,
            &self.options,
        )?))
    }
}

/// Whether `plan`'s trajectory satisfies `truth` under the exact semantics (the paper's
/// success test and the simulated user's approval).
pub fn satisfies(scene: &Scene, truth: &Spec, plan: &Plan) -> bool {
    matches!(verify(scene, truth, &plan.trajectory), Ok(r) if r >= 0.0)
}

/// Plan options for benchmark and demo episodes: seeded, with a time limit that keeps a
/// hard specification from stalling a whole run.
pub fn plan_options(seed: u64) -> PlanOptions {
    PlanOptions {
        seed,
        time_limit: std::time::Duration::from_secs(20),
        ..PlanOptions::default()
    }
}
