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
/// travel-time check first, then the domain's planner within a work budget (CPU time on this
/// thread, and lazy rounds on the sites) rather than a wall-clock limit, so the machine's
/// load does not decide which task a seed gives. (A spec at the very edge of the budget can
/// still go either way: the MILP route guide starts from a CPU-capped CBC relaxation.)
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
            let before = ThreadClock::now();
            let planned = planner.plan(scene, spec, &options).is_ok();
            planned && before.elapsed() <= FEASIBILITY_CPU
        };
        match generate(domain, family, seed_k, &mut feasible) {
            Ok((t, _)) => return Ok(t),
            Err(e) => last = e.to_string(),
        }
    }
    Err(BenchError::Episode(last))
}

/// The feasibility filter's wall-clock limit: only a safety net for a badly overloaded
/// machine. What decides is the work budget below, so the load on the machine does not decide
/// which task a seed gives.
const FEASIBILITY_SECONDS: u64 = 60;

/// The filter's budget: the planner's CPU time on this thread (CBC runs on the calling thread).
/// Below the episodes' 20 s limit, so an accepted task is one the episode planner can plan.
const FEASIBILITY_CPU: std::time::Duration = std::time::Duration::from_secs(15);

/// The site filter's work budget in MILP lazy obstacle rounds per solve: a spec that needs
/// more is passed over whatever the clocks say.
const FEASIBILITY_LAZY_ROUNDS: usize = 4;

/// CPU time consumed by the calling thread since `now()`; unlike wall time it does not grow
/// while other processes hold the cores. Falls back to wall time where the OS has no
/// per-thread clock.
struct ThreadClock {
    cpu: Option<std::time::Duration>,
    wall: std::time::Instant,
}

impl ThreadClock {
    fn now() -> Self {
        ThreadClock {
            cpu: thread_cpu_time(),
            wall: std::time::Instant::now(),
        }
    }

    fn elapsed(&self) -> std::time::Duration {
        match (self.cpu, thread_cpu_time()) {
            (Some(a), Some(b)) => b.saturating_sub(a),
            _ => self.wall.elapsed(),
        }
    }
}

#[cfg(unix)]
fn thread_cpu_time() -> Option<std::time::Duration> {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: `ts` is a valid, writable timespec for the duration of the call, and
    // CLOCK_THREAD_CPUTIME_ID is a clock every supported unix provides.
    let rc = unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut ts) };
    (rc == 0).then(|| {
        std::time::Duration::new(
            u64::try_from(ts.tv_sec).unwrap_or(0),
            u32::try_from(ts.tv_nsec).unwrap_or(0),
        )
    })
}

#[cfg(not(unix))]
fn thread_cpu_time() -> Option<std::time::Duration> {
    None
}

/// Derived seeds tried when a seed yields no plannable task.
const SEED_RETRIES: u64 = 4;

/// Generated tasks by task key (`EpisodeTask::task_key`), shared by the methods that run on them.
type TaskCache = BTreeMap<String, Arc<OnceLock<Result<Task, String>>>>;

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
        let key = t.task_key();
        // One generation per key even when two workers ask at once: the planner filter has a
        // time limit, so two racing generations could disagree under load.
        let cell = match cache.lock() {
            Ok(mut c) => c.entry(key.clone()).or_default().clone(),
            Err(_) => return Err("the task cache was poisoned".into()),
        };
        cell.get_or_init(|| {
            if let Some(stored) = dir.as_ref().and_then(|d| d.stored_task(&key)) {
                return stored;
            }
            let domain = parse_domain(&t.domain).map_err(|e| e.to_string())?;
            let family: Family = t
                .family
                .parse()
                .map_err(|e: clarify_logic::templates::TemplateError| e.to_string())?;
            let outcome = feasible_task(domain, Some(family), t.seed).map_err(|e| e.to_string());
            if let Some(d) = &dir {
                d.store_task(&key, &outcome).map_err(|e| e.to_string())?;
            }
            outcome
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_filter_clock_counts_work_not_waiting() {
        let clock = ThreadClock::now();
        std::thread::sleep(std::time::Duration::from_millis(60));
        if thread_cpu_time().is_some() {
            assert!(
                clock.elapsed() < std::time::Duration::from_millis(30),
                "a sleeping thread spent {:?} of CPU",
                clock.elapsed()
            );
        }
        let busy = ThreadClock::now();
        let mut x = 0u64;
        while busy.wall.elapsed() < std::time::Duration::from_millis(30) {
            x = std::hint::black_box(x.wrapping_mul(6364136223846793005).wrapping_add(1));
        }
        assert!(busy.elapsed() > std::time::Duration::ZERO);
    }
}
