//! Running many episodes: the canonical episode list, bounded parallelism, one record file per
//! finished episode (so a stopped run resumes where it stopped), and a progress bar.

use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

use clarify_scene::task::Task;
use indicatif::{ProgressBar, ProgressStyle};
use serde::{Deserialize, Serialize};

use crate::BenchError;
use crate::record::{EpisodeRecord, Method, StopMode};
use crate::shard::Shard;

/// One episode to run: which task (domain, family, seed), which method, which stopping mode.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct EpisodeTask {
    /// Domain name (`panda`, `city`, `school`, `factory`).
    pub domain: String,
    /// Template family (`single`, `multi`, `sequential`, `partial`).
    pub family: String,
    /// Task seed.
    pub seed: u64,
    /// Method.
    pub method: Method,
    /// Stopping mode.
    pub stop: StopMode,
}

impl EpisodeTask {
    /// The record id this task produces.
    pub fn id(&self) -> String {
        EpisodeRecord::make_id(
            &self.domain,
            &self.family,
            self.seed,
            self.method,
            self.stop,
        )
    }

    /// The key of the task it runs on (`domain-family-seed`), shared by every method and
    /// stopping mode of that seed.
    pub fn task_key(&self) -> String {
        format!("{}-{}-{}", self.domain, self.family, self.seed)
    }
}

/// The four template families, in the order tasks cycle through them.
pub const FAMILIES: [&str; 4] = ["single", "multi", "sequential", "partial"];

/// The canonical episode list: for each domain, `episodes` tasks cycling through the families
/// with seeds `seed, seed+1, …`, each run by every method under every stopping mode. The same
/// task (and so the same instruction and simulated user) is given to every method.
pub fn episode_list(
    domains: &[String],
    methods: &[Method],
    stops: &[StopMode],
    episodes: usize,
    seed: u64,
) -> Vec<EpisodeTask> {
    let mut out = Vec::new();
    for domain in domains {
        for k in 0..episodes {
            for &stop in stops {
                for &method in methods {
                    out.push(EpisodeTask {
                        domain: domain.clone(),
                        family: FAMILIES[k % FAMILIES.len()].to_string(),
                        seed: seed + k as u64,
                        method,
                        stop,
                    });
                }
            }
        }
    }
    out
}

/// Where a run keeps its records and journals.
#[derive(Debug, Clone)]
pub struct RunDir {
    root: PathBuf,
}

impl RunDir {
    /// Uses (and creates) `root` with `episodes/`, `journals/` and `tasks/` inside.
    pub fn create(root: &Path) -> Result<Self, BenchError> {
        for sub in ["episodes", "journals", "tasks"] {
            let p = root.join(sub);
            std::fs::create_dir_all(&p).map_err(|e| BenchError::Io(p.display().to_string(), e))?;
        }
        Ok(RunDir {
            root: root.to_path_buf(),
        })
    }

    /// The folder itself.
    pub fn root(&self) -> &Path {
        &self.root
    }

    /// The journal file of an episode (JSON lines, written by the episode loop).
    pub fn journal_path(&self, id: &str) -> PathBuf {
        self.root.join("journals").join(format!("{id}.jsonl"))
    }

    fn record_path(&self, id: &str) -> PathBuf {
        self.root.join("episodes").join(format!("{id}.json"))
    }

    /// The finished record of an episode, if the run already produced it.
    pub fn finished(&self, id: &str) -> Option<EpisodeRecord> {
        let text = std::fs::read_to_string(self.record_path(id)).ok()?;
        serde_json::from_str(&text).ok()
    }

    /// Stores a finished record atomically (write then rename), so a crash never leaves half
    /// a record that would be mistaken for a finished episode.
    pub fn store(&self, rec: &EpisodeRecord) -> Result<(), BenchError> {
        let text = serde_json::to_string_pretty(rec)
            .map_err(|e| BenchError::Internal(format!("serialising {}: {e}", rec.id)))?;
        write_atomically(&self.record_path(&rec.id), &text)
    }

    fn task_path(&self, key: &str) -> PathBuf {
        self.root.join("tasks").join(format!("{key}.json"))
    }

    fn no_task_path(&self, key: &str) -> PathBuf {
        self.root.join("tasks").join(format!("{key}.none"))
    }

    /// What an earlier run's generation gave under `key` (`domain-family-seed`): the task, or
    /// why the seed has none. A rerun or a second process on the same folder reuses it instead
    /// of generating again, so every method and every restart sees the same task, and a site
    /// seed's planner filter (seconds, or many minutes for a seed with no task) runs once.
    /// A file that no longer parses counts as absent.
    pub fn stored_task(&self, key: &str) -> Option<Result<Task, String>> {
        if let Ok(why) = std::fs::read_to_string(self.no_task_path(key)) {
            return Some(Err(why));
        }
        let text = std::fs::read_to_string(self.task_path(key)).ok()?;
        serde_json::from_str(&text).ok().map(Ok)
    }

    /// Stores a generation's outcome atomically.
    pub fn store_task(&self, key: &str, outcome: &Result<Task, String>) -> Result<(), BenchError> {
        let (path, text) = match outcome {
            Ok(task) => (
                self.task_path(key),
                serde_json::to_string(task)
                    .map_err(|e| BenchError::Internal(format!("serialising task {key}: {e}")))?,
            ),
            Err(why) => (self.no_task_path(key), why.clone()),
        };
        write_atomically(&path, &text)
    }

    /// Every finished record in the folder.
    pub fn all_records(&self) -> Result<Vec<EpisodeRecord>, BenchError> {
        read_records(&self.root.join("episodes"))
    }
}

/// Writes `text` to `path` through a temporary file and a rename, so a crash never leaves half
/// a file that would be read as finished. The temporary name carries the process id: processes
/// sharing a run folder never write the same temporary file.
fn write_atomically(path: &Path, text: &str) -> Result<(), BenchError> {
    let tmp = path.with_extension(format!("tmp{}", std::process::id()));
    std::fs::write(&tmp, text).map_err(|e| BenchError::Io(tmp.display().to_string(), e))?;
    std::fs::rename(&tmp, path).map_err(|e| BenchError::Io(path.display().to_string(), e))
}

/// Reads every `*.json` record in `dir`, sorted by id.
pub fn read_records(dir: &Path) -> Result<Vec<EpisodeRecord>, BenchError> {
    let entries =
        std::fs::read_dir(dir).map_err(|e| BenchError::Io(dir.display().to_string(), e))?;
    let mut out = Vec::new();
    for entry in entries {
        let entry = entry.map_err(|e| BenchError::Io(dir.display().to_string(), e))?;
        let path = entry.path();
        if path.extension().and_then(|e| e.to_str()) != Some("json") {
            continue;
        }
        let text = std::fs::read_to_string(&path)
            .map_err(|e| BenchError::Io(path.display().to_string(), e))?;
        let rec: EpisodeRecord = serde_json::from_str(&text)
            .map_err(|e| BenchError::BadRecord(path.display().to_string(), e.to_string()))?;
        out.push(rec);
    }
    out.sort_by(|a, b| a.id.cmp(&b.id));
    Ok(out)
}

/// Runs the shard's share of `tasks` on `workers` threads, skipping episodes `dir` already holds,
/// storing each record as soon as it finishes; returns every record of the shard.
pub fn run_all<F>(
    tasks: &[EpisodeTask],
    shard: Shard,
    workers: usize,
    dir: Option<&RunDir>,
    show_progress: bool,
    run_one: F,
) -> Result<Vec<EpisodeRecord>, BenchError>
where
    F: Fn(&EpisodeTask, Option<PathBuf>) -> EpisodeRecord + Sync,
{
    let mine: Vec<&EpisodeTask> = tasks
        .iter()
        .enumerate()
        .filter(|(i, _)| shard.contains(*i))
        .map(|(_, t)| t)
        .collect();
    let bar = if show_progress {
        let b = ProgressBar::new(mine.len() as u64);
        if let Ok(style) = ProgressStyle::with_template(
            "{spinner} [{elapsed_precise}] {bar:40} {pos}/{len} episodes ({eta} left) {msg}",
        ) {
            b.set_style(style);
        }
        b
    } else {
        ProgressBar::hidden()
    };
    let order = interleaved(&mine);
    let results: Mutex<Vec<Option<EpisodeRecord>>> = Mutex::new(vec![None; mine.len()]);
    let next = AtomicUsize::new(0);
    let failure: Mutex<Option<BenchError>> = Mutex::new(None);
    std::thread::scope(|scope| {
        for _ in 0..workers.max(1) {
            scope.spawn(|| {
                while let Some(&i) = order.get(next.fetch_add(1, Ordering::SeqCst)) {
                    let task = mine[i];
                    let id = task.id();
                    let rec = match dir.and_then(|d| d.finished(&id)) {
                        Some(rec) => rec,
                        None => {
                            // Filed under the list's id even when the task moved to a derived
                            // seed (its record keeps that seed): a rerun finds it there, and
                            // the journal beside it has the same name.
                            let rec = EpisodeRecord {
                                id: id.clone(),
                                ..run_one(task, dir.map(|d| d.journal_path(&id)))
                            };
                            if let Some(d) = dir
                                && let Err(e) = d.store(&rec)
                                && let Ok(mut f) = failure.lock()
                            {
                                f.get_or_insert(e);
                            }
                            rec
                        }
                    };
                    bar.set_message(id);
                    bar.inc(1);
                    if let Ok(mut r) = results.lock() {
                        r[i] = Some(rec);
                    }
                }
            });
        }
    });
    bar.finish_and_clear();
    if let Some(e) = failure.into_inner().ok().flatten() {
        return Err(e);
    }
    let results = results
        .into_inner()
        .map_err(|_| BenchError::Internal("a worker thread panicked".into()))?;
    Ok(results.into_iter().flatten().collect())
}

/// The order the workers take episodes in: the first method of every task, then the second of
/// every task, and so on. Methods on one task share its generation (which can take seconds of
/// planner calls), so taking them side by side leaves all but one worker waiting for it;
/// neighbouring tasks generate in parallel. Results keep the list's own order.
fn interleaved(episodes: &[&EpisodeTask]) -> Vec<usize> {
    let mut seen: std::collections::HashMap<(&str, &str, u64), usize> =
        std::collections::HashMap::new();
    let mut keyed: Vec<(usize, usize)> = episodes
        .iter()
        .enumerate()
        .map(|(i, t)| {
            let rank = seen
                .entry((t.domain.as_str(), t.family.as_str(), t.seed))
                .or_insert(0);
            *rank += 1;
            (*rank, i)
        })
        .collect();
    keyed.sort_unstable();
    keyed.into_iter().map(|(_, i)| i).collect()
}

/// Combines the records of several result folders (shards) into `out`, rejecting two different
/// records under one id, and returns them all.
pub fn merge(inputs: &[PathBuf], out: &Path) -> Result<Vec<EpisodeRecord>, BenchError> {
    let dest = RunDir::create(out)?;
    let mut all: Vec<EpisodeRecord> = Vec::new();
    for input in inputs {
        for rec in read_records(&input.join("episodes"))? {
            match all.iter().find(|r| r.id == rec.id) {
                Some(existing) if existing != &rec => {
                    return Err(BenchError::BadRecord(
                        input.display().to_string(),
                        format!(
                            "episode {} differs from the one in an earlier folder",
                            rec.id
                        ),
                    ));
                }
                Some(_) => {}
                None => {
                    dest.store(&rec)?;
                    let journal = input.join("journals").join(format!("{}.jsonl", rec.id));
                    if journal.exists() {
                        let to = dest.journal_path(&rec.id);
                        std::fs::copy(&journal, &to)
                            .map_err(|e| BenchError::Io(to.display().to_string(), e))?;
                    }
                    all.push(rec);
                }
            }
        }
    }
    all.sort_by(|a, b| a.id.cmp(&b.id));
    Ok(all)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::record::{Exchange, StageTimes};
    use std::sync::atomic::AtomicUsize;

    #[test]
    fn a_stored_task_and_a_seed_without_one_both_come_back() {
        let tmp = tempfile::tempdir().unwrap();
        let dir = RunDir::create(tmp.path()).unwrap();
        let (task, _) = clarify_scene::task::generate(
            clarify_scene::Domain::Panda,
            Some(clarify_logic::templates::Family::Single),
            0,
            &mut clarify_scene::task::always_feasible,
        )
        .unwrap();
        assert!(dir.stored_task("panda-single-0").is_none());
        dir.store_task("panda-single-0", &Ok(task.clone())).unwrap();
        assert_eq!(dir.stored_task("panda-single-0"), Some(Ok(task)));
        // A seed whose generation found nothing is remembered too: finding that out again
        // costs the planner filter every one of its tries.
        let why = "no school task for seed 95 after 200 attempts".to_string();
        dir.store_task("school-partial-95", &Err(why.clone()))
            .unwrap();
        assert_eq!(dir.stored_task("school-partial-95"), Some(Err(why)));
        // A damaged file is as good as none: the run generates the task again.
        std::fs::write(tmp.path().join("tasks").join("panda-multi-1.json"), "{").unwrap();
        assert!(dir.stored_task("panda-multi-1").is_none());
    }

    fn fake_record(t: &EpisodeTask) -> EpisodeRecord {
        EpisodeRecord {
            id: t.id(),
            domain: t.domain.clone(),
            family: t.family.clone(),
            seed: t.seed,
            method: t.method,
            stop: t.stop,
            success: t.seed.is_multiple_of(2),
            rounds: (t.seed % 3) as usize,
            spec: "F[0,1] (x > 0)".into(),
            truth: "F[0,1] (x > 0)".into(),
            times: StageTimes::default(),
            overhead_ms_per_round: 1.0,
            dialogue: vec![Exchange {
                question: "q".into(),
                answer: "a".into(),
            }],
            error: None,
        }
    }

    fn tasks() -> Vec<EpisodeTask> {
        episode_list(
            &["panda".to_string(), "city".to_string()],
            &Method::ALL,
            &[StopMode::Approval],
            4,
            10,
        )
    }

    #[test]
    fn workers_take_one_method_of_every_task_before_the_next_method() {
        let t = tasks();
        let refs: Vec<&EpisodeTask> = t.iter().collect();
        let order = interleaved(&refs);
        let mut sorted = order.clone();
        sorted.sort_unstable();
        assert_eq!(sorted, (0..t.len()).collect::<Vec<_>>(), "a permutation");
        // The first eight picks are eight different tasks, all with the list's first method.
        let first: Vec<&EpisodeTask> = order[..8].iter().map(|&i| &t[i]).collect();
        assert!(first.iter().all(|x| x.method == Method::ALL[0]));
        let tasks: std::collections::HashSet<_> =
            first.iter().map(|x| (&x.domain, x.seed)).collect();
        assert_eq!(tasks.len(), 8);
    }

    #[test]
    fn episode_list_gives_every_method_the_same_tasks() {
        let t = tasks();
        assert_eq!(t.len(), 2 * 4 * 3);
        let bal: Vec<_> = t
            .iter()
            .filter(|x| x.method == Method::Bal)
            .map(|x| (&x.domain, x.seed, &x.family))
            .collect();
        let lm: Vec<_> = t
            .iter()
            .filter(|x| x.method == Method::Lm)
            .map(|x| (&x.domain, x.seed, &x.family))
            .collect();
        assert_eq!(bal, lm);
        assert_eq!(t.iter().filter(|x| x.family == "partial").count(), 2 * 3);
    }

    #[test]
    fn a_stopped_run_resumes_without_repeating_finished_episodes() {
        let dir = tempfile::tempdir().unwrap();
        let run = RunDir::create(dir.path()).unwrap();
        let t = tasks();
        let calls = AtomicUsize::new(0);
        let half = Shard { index: 0, count: 2 };
        run_all(&t, half, 2, Some(&run), false, |task, _| {
            calls.fetch_add(1, Ordering::SeqCst);
            fake_record(task)
        })
        .unwrap();
        assert_eq!(calls.load(Ordering::SeqCst), t.len() / 2);
        let all = run_all(&t, Shard::ALL, 2, Some(&run), false, |task, _| {
            calls.fetch_add(1, Ordering::SeqCst);
            fake_record(task)
        })
        .unwrap();
        assert_eq!(all.len(), t.len());
        assert_eq!(calls.load(Ordering::SeqCst), t.len());
    }

    #[test]
    fn an_episode_whose_task_moved_to_a_derived_seed_is_found_again_on_a_rerun() {
        let dir = tempfile::tempdir().unwrap();
        let run = RunDir::create(dir.path()).unwrap();
        let t = tasks();
        let calls = AtomicUsize::new(0);
        // The task generator gave up on every list seed and used seed + 1 000 003.
        let moved = |task: &EpisodeTask, _: Option<PathBuf>| {
            calls.fetch_add(1, Ordering::SeqCst);
            fake_record(&EpisodeTask {
                seed: task.seed + 1_000_003,
                ..task.clone()
            })
        };
        run_all(&t, Shard::ALL, 2, Some(&run), false, moved).unwrap();
        let again = run_all(&t, Shard::ALL, 2, Some(&run), false, moved).unwrap();
        assert_eq!(calls.load(Ordering::SeqCst), t.len(), "nothing ran twice");
        assert_eq!(run.all_records().unwrap().len(), t.len());
        assert!(
            again.iter().all(|r| r.seed > 1_000_000),
            "records keep the real seed"
        );
    }

    #[test]
    fn merging_shards_reproduces_the_unsharded_run() {
        let t = tasks();
        let a = tempfile::tempdir().unwrap();
        let b = tempfile::tempdir().unwrap();
        let out = tempfile::tempdir().unwrap();
        for (i, d) in [&a, &b].iter().enumerate() {
            let run = RunDir::create(d.path()).unwrap();
            run_all(
                &t,
                Shard { index: i, count: 2 },
                1,
                Some(&run),
                false,
                |task, _| fake_record(task),
            )
            .unwrap();
        }
        let merged = merge(
            &[a.path().to_path_buf(), b.path().to_path_buf()],
            out.path(),
        )
        .unwrap();
        let mut direct: Vec<EpisodeRecord> = t.iter().map(fake_record).collect();
        direct.sort_by(|x, y| x.id.cmp(&y.id));
        assert_eq!(merged, direct);
    }

    #[test]
    fn merging_conflicting_records_is_an_error() {
        let t = tasks();
        let a = tempfile::tempdir().unwrap();
        let b = tempfile::tempdir().unwrap();
        let out = tempfile::tempdir().unwrap();
        let ra = RunDir::create(a.path()).unwrap();
        let rb = RunDir::create(b.path()).unwrap();
        run_all(&t[..1], Shard::ALL, 1, Some(&ra), false, |task, _| {
            fake_record(task)
        })
        .unwrap();
        run_all(&t[..1], Shard::ALL, 1, Some(&rb), false, |task, _| {
            let mut r = fake_record(task);
            r.success = !r.success;
            r
        })
        .unwrap();
        assert!(
            merge(
                &[a.path().to_path_buf(), b.path().to_path_buf()],
                out.path()
            )
            .is_err()
        );
    }

    #[test]
    fn a_seed_without_a_task_counts_in_no_success_rate() {
        let mut recs: Vec<EpisodeRecord> = tasks().iter().map(fake_record).collect();
        let before = crate::report::summarise(&recs);
        // One more panda seed whose generation found nothing, for every method.
        for m in Method::ALL {
            recs.push(EpisodeRecord {
                error: Some("task generation: no panda task for seed 99".into()),
                ..EpisodeRecord::unfinished(
                    "panda",
                    "single",
                    99,
                    m,
                    StopMode::Approval,
                    String::new(),
                )
            });
        }
        let after = crate::report::summarise(&recs);
        let panda = |s: &[crate::report::DomainSummary]| {
            s.iter()
                .find(|d| d.domain == "panda")
                .unwrap()
                .results
                .clone()
        };
        for (a, b) in panda(&before).iter().zip(&panda(&after)) {
            assert_eq!(a.episodes, b.episodes);
            assert_eq!(a.success_rate, b.success_rate);
            assert_eq!(b.no_task, 1);
        }
        assert!(
            crate::report::markdown(&after)
                .contains("no feasible task (on the seed and its derived seeds): panda 1")
        );
    }

    #[test]
    fn report_has_table_rows_for_each_domain() {
        let recs: Vec<EpisodeRecord> = tasks().iter().map(fake_record).collect();
        let s = crate::report::summarise(&recs);
        assert_eq!(s.len(), 2);
        let md = crate::report::markdown(&s);
        assert!(md.contains("| panda | Success (%) ↑ |"));
        assert!(md.contains("| city | Rounds ↓ |"));
        let dir = tempfile::tempdir().unwrap();
        crate::report::write_report(dir.path(), &s).unwrap();
        for f in ["results.json", "report.md", "success.svg", "pareto.svg"] {
            assert!(dir.path().join(f).exists(), "{f}");
        }
    }
}
