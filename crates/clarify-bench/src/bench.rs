//! `clarify bench` end to end: generate the feasible tasks once, run every method on each,
//! store and summarise.

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::sync::{Arc, OnceLock};

use clarify_logic::templates::Family;
use clarify_plan::planner::{AutoPlanner, Planner};
use clarify_scene::Domain;
use clarify_scene::task::{Task, generate, reachable_in_time};

use crate::BenchError;
use crate::episode::{EpisodeSettings, run_method};
use crate::pipeline::plan_options;
use crate::record::{EpisodeRecord, Method, StopMode};
use crate::report::{DomainSummary, summarise, write_report};
use crate::runner::{RunDir, episode_list, run_all};
use crate::shard::Shard;

/// Everything a benchmark run needs to know.
#[derive(Debug, Clone)]
pub struct BenchConfig {
    /// Domains to run.
    pub domains: Vec<Domain>,
    /// Methods to compare.
    pub methods: Vec<Method>,
    /// Stopping modes (both give the auto-stop ablation).
    pub stops: Vec<StopMode>,
    /// Tasks per domain.
    pub episodes: usize,
    /// First task seed.
    pub seed: u64,
    /// Question budget B.
    pub budget: usize,
    /// Simulated-user answer noise.
    pub user_noise: f64,
    /// Results folder (records, journals, report); `None` keeps everything in memory.
    pub out: Option<PathBuf>,
    /// The slice of the episode list to run.
    pub shard: Shard,
    /// Parallel episodes.
    pub workers: usize,
    /// Show a progress bar.
    pub progress: bool,
}

/// Parses a domain name.
pub fn parse_domain(name: &str) -> Result<Domain, BenchError> {
    match name.trim().to_ascii_lowercase().as_str() {
        "panda" => Ok(Domain::Panda),
        "city" => Ok(Domain::City),
        "school" => Ok(Domain::School),
        "factory" => Ok(Domain::Factory),
        other => Err(BenchError::Episode(format!(
            "unknown domain '{other}': use panda, city, school, factory or all"
        ))),
    }
}

/// Planner calls one task's generation may spend on the feasibility filter before giving up.
const FEASIBILITY_TRIES: usize = 12;

/// A benchmark task with the planner's feasibility filter applied (paper §V-B): a cheap
/// travel-time check first, then the domain's planner with a short time limit.
pub fn feasible_task(
    domain: Domain,
    family: Option<Family>,
    seed: u64,
) -> Result<Task, BenchError> {
    let planner = AutoPlanner::default();
    let mut last = String::new();
    // A seed whose scene admits no plannable task of the family (a cramped site, say) moves
    // to a derived seed, deterministically, rather than leaving a hole in the table.
    for k in 0..SEED_RETRIES {
        let seed_k = seed.wrapping_add(k * 1_000_003);
        let options = clarify_plan::planner::PlanOptions {
            time_limit: std::time::Duration::from_secs(FEASIBILITY_SECONDS),
            max_iterations: domain.is_site().then_some(FEASIBILITY_LAZY_ROUNDS),
            ..plan_options(seed_k)
        };
        let mut tries = 0;
        let mut feasible = |scene: &clarify_scene::Scene, spec: &clarify_logic::Spec| {
            if tries >= FEASIBILITY_TRIES || !reachable_in_time(scene, spec) {
                return false;
            }
            tries += 1;
            planner.plan(scene, spec, &options).is_ok()
        };
        match generate(domain, family, seed_k, &mut feasible) {
            Ok((t, _)) => return Ok(t),
            Err(e) => last = e.to_string(),
        }
    }
    Err(BenchError::Episode(last))
}

/// The feasibility filter's planner time limit: only a safety net. What decides is the work
/// budget below, so load on the machine does not decide which task a seed gives.
const FEASIBILITY_SECONDS: u64 = 40;

/// The site filter's work budget: MILP lazy obstacle rounds per solve. A spec that needs more
/// is one the episode's planner could only meet near its time limit, so it is passed over the
/// same way on an idle and on a loaded machine.
const FEASIBILITY_LAZY_ROUNDS: usize = 4;

/// Derived seeds tried when a seed yields no plannable task.
const SEED_RETRIES: u64 = 4;

/// Generated tasks by (domain, family, seed), shared by the methods that run on them.
type TaskCache = BTreeMap<(String, String, u64), Arc<OnceLock<Result<Task, String>>>>;

/// Runs the benchmark and, with an output folder, writes the report there.
pub fn run_bench(
    config: &BenchConfig,
) -> Result<(Vec<EpisodeRecord>, Vec<DomainSummary>), BenchError> {
    let names: Vec<String> = config
        .domains
        .iter()
        .map(|d| d.name().to_string())
        .collect();
    let tasks = episode_list(
        &names,
        &config.methods,
        &config.stops,
        config.episodes,
        config.seed,
    );
    let dir = match &config.out {
        Some(p) => Some(RunDir::create(p)?),
        None => None,
    };
    let cache: std::sync::Mutex<TaskCache> = std::sync::Mutex::new(BTreeMap::new());
    let task_for = |t: &crate::runner::EpisodeTask| -> Result<Task, String> {
        let key = (t.domain.clone(), t.family.clone(), t.seed);
        // One generation per key even when two workers ask at once: the planner filter has a
        // time limit, so two racing generations could disagree under load.
        let cell = match cache.lock() {
            Ok(mut c) => c.entry(key).or_default().clone(),
            Err(_) => return Err("the task cache was poisoned".into()),
        };
        cell.get_or_init(|| {
            let key = format!("{}-{}-{}", t.domain, t.family, t.seed);
            if let Some(task) = dir.as_ref().and_then(|d| d.stored_task(&key)) {
                return Ok(task);
            }
            let domain = parse_domain(&t.domain).map_err(|e| e.to_string())?;
            let family: Family = t
                .family
                .parse()
                .map_err(|e: clarify_logic::templates::TemplateError| e.to_string())?;
            let task = feasible_task(domain, Some(family), t.seed).map_err(|e| e.to_string())?;
            if let Some(d) = &dir {
                d.store_task(&key, &task).map_err(|e| e.to_string())?;
            }
            Ok(task)
        })
        .clone()
    };
    let records = run_all(
        &tasks,
        config.shard,
        config.workers,
        dir.as_ref(),
        config.progress,
        |t, journal| {
            let settings = EpisodeSettings {
                budget: config.budget,
                stop: t.stop,
                user_noise: config.user_noise,
            };
            match task_for(t) {
                Ok(task) => run_method(&task, t.method, &settings, journal.as_deref()),
                Err(why) => EpisodeRecord {
                    error: Some(format!("task generation: {why}")),
                    ..EpisodeRecord::unfinished(
                        &t.domain,
                        &t.family,
                        t.seed,
                        t.method,
                        t.stop,
                        String::new(),
                    )
                },
            }
        },
    )?;
    let summaries = summarise(&records);
    if let Some(d) = &dir {
        write_report(d.root(), &summaries)?;
    }
    Ok((records, summaries))
}
