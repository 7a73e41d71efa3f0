//! Turning episode records into the paper's tables and figures: Table I (success and rounds per
//! domain and method), the auto-stop ablation (Fig. 3a/b), the cost breakdown (Fig. 3c).

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

use plotters::prelude::*;
use serde::{Deserialize, Serialize};

use crate::BenchError;
use crate::metrics::{MeanSe, median};
use crate::record::{EpisodeRecord, Method, StopMode};

/// Aggregate results of one method on one domain under one stopping mode.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MethodSummary {
    /// Method name (`bal`, `lm`, `lmp`).
    pub method: Method,
    /// Stopping mode.
    pub stop: StopMode,
    /// Number of episodes.
    pub episodes: usize,
    /// Share of episodes whose final trajectory satisfies φ*.
    pub success_rate: f64,
    /// Its standard error.
    pub success_se: f64,
    /// Mean rounds of clarification.
    pub rounds_mean: f64,
    /// Its standard error.
    pub rounds_se: f64,
    /// Mean wall time per episode in seconds.
    pub time_mean_s: f64,
    /// Median Bayesian-core overhead per round in milliseconds (0 for the baselines).
    pub overhead_ms_per_round: f64,
    /// Mean seconds per episode in the language module.
    pub language_s: f64,
    /// Mean seconds per episode in the VAE.
    pub vae_s: f64,
    /// Mean seconds per episode in the GP and acquisition.
    pub gp_s: f64,
    /// Mean seconds per episode planning.
    pub plan_s: f64,
    /// Seeds of the list left out because their generation found no feasible task.
    #[serde(default)]
    pub no_task: usize,
}

/// All summaries of one domain.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DomainSummary {
    /// Domain name.
    pub domain: String,
    /// One entry per (method, stopping mode) that was run.
    pub results: Vec<MethodSummary>,
}

/// Groups records by domain, then by (method, stop), and summarises each group.
pub fn summarise(records: &[EpisodeRecord]) -> Vec<DomainSummary> {
    let mut by_domain: BTreeMap<&str, BTreeMap<(Method, String), Vec<&EpisodeRecord>>> =
        BTreeMap::new();
    for r in records {
        by_domain
            .entry(r.domain.as_str())
            .or_default()
            .entry((r.method, r.stop.to_string()))
            .or_default()
            .push(r);
    }
    by_domain
        .into_iter()
        .map(|(domain, groups)| DomainSummary {
            domain: domain.to_string(),
            results: groups.into_values().map(|g| summarise_group(&g)).collect(),
        })
        .collect()
}

fn summarise_group(all: &[&EpisodeRecord]) -> MethodSummary {
    let group: Vec<&EpisodeRecord> = all.iter().copied().filter(|r| r.had_task()).collect();
    let no_task = all.len() - group.len();
    // A group always has a record; if none had a task, the shape of the summary stays.
    let first = all[0];
    let col = |f: &dyn Fn(&EpisodeRecord) -> f64| group.iter().map(|r| f(r)).collect::<Vec<_>>();
    let success = MeanSe::of(&col(&|r| if r.success { 1.0 } else { 0.0 }));
    let rounds = MeanSe::of(&col(&|r| r.rounds as f64));
    let mean = |xs: Vec<f64>| MeanSe::of(&xs).mean;
    let overheads: Vec<f64> = group
        .iter()
        .filter(|r| r.overhead_ms_per_round > 0.0)
        .map(|r| r.overhead_ms_per_round)
        .collect();
    MethodSummary {
        method: first.method,
        stop: first.stop,
        episodes: group.len(),
        success_rate: success.mean,
        success_se: success.se,
        rounds_mean: rounds.mean,
        rounds_se: rounds.se,
        time_mean_s: mean(col(&|r| r.times.total_s)),
        overhead_ms_per_round: median(&overheads),
        language_s: mean(col(&|r| r.times.language_s)),
        vae_s: mean(col(&|r| r.times.vae_s)),
        gp_s: mean(col(&|r| r.times.gp_s)),
        plan_s: mean(col(&|r| r.times.plan_s)),
        no_task,
    }
}

fn find(d: &DomainSummary, m: Method, stop: StopMode) -> Option<&MethodSummary> {
    d.results.iter().find(|s| s.method == m && s.stop == stop)
}

/// The Markdown report: Table I per stopping mode, the auto-stop ablation, the cost breakdown.
pub fn markdown(summaries: &[DomainSummary]) -> String {
    let mut md = String::new();
    let _ = writeln!(
        md,
        "# Clarify benchmark\n\nSimulated rule-based user, offline language module; mean ± standard error.\n"
    );
    for stop in [StopMode::Approval, StopMode::Auto] {
        if !summaries
            .iter()
            .any(|d| d.results.iter().any(|s| s.stop == stop))
        {
            continue;
        }
        let _ = writeln!(md, "## Success rate (%) and rounds, {stop} stopping\n");
        let _ = writeln!(
            md,
            "| Domain | Metric | BAL | LM | LM+P |\n|---|---|---|---|---|"
        );
        for d in summaries {
            let cell = |m: Method, f: &dyn Fn(&MethodSummary) -> String| {
                find(d, m, stop).map(f).unwrap_or_else(|| "—".into())
            };
            let succ = |s: &MethodSummary| {
                MeanSe {
                    mean: s.success_rate,
                    se: s.success_se,
                    n: s.episodes,
                }
                .format(100.0, 1)
            };
            let rounds = |s: &MethodSummary| {
                MeanSe {
                    mean: s.rounds_mean,
                    se: s.rounds_se,
                    n: s.episodes,
                }
                .format(1.0, 2)
            };
            let _ = writeln!(
                md,
                "| {} | Success (%) ↑ | {} | {} | {} |",
                d.domain,
                cell(Method::Bal, &succ),
                cell(Method::Lm, &succ),
                cell(Method::Lmp, &succ)
            );
            let _ = writeln!(
                md,
                "| {} | Rounds ↓ | {} | {} | {} |",
                d.domain,
                cell(Method::Bal, &rounds),
                cell(Method::Lm, &rounds),
                cell(Method::Lmp, &rounds)
            );
        }
        md.push('\n');
    }
    let without: Vec<String> = summaries
        .iter()
        .filter_map(|d| {
            let n = d.results.iter().map(|s| s.no_task).max().unwrap_or(0);
            (n > 0).then(|| format!("{} {n}", d.domain))
        })
        .collect();
    if !without.is_empty() {
        let _ = writeln!(
            md,
            "Seeds left out because their generation found no feasible task (on the seed and its \
             derived seeds): {}.\n",
            without.join(", ")
        );
    }
    ablation_markdown(summaries, &mut md);
    cost_markdown(summaries, &mut md);
    md
}

fn ablation_markdown(summaries: &[DomainSummary], md: &mut String) {
    let rows: Vec<String> = summaries
        .iter()
        .flat_map(|d| {
            Method::ALL.iter().filter_map(move |&m| {
                let a = find(d, m, StopMode::Approval)?;
                let b = find(d, m, StopMode::Auto)?;
                let kept = if a.success_rate > 0.0 {
                    b.success_rate / a.success_rate
                } else {
                    0.0
                };
                Some(format!(
                    "| {} | {} | {:.1} | {:.1} | {:.0}% | {:.2} | {:.2} |",
                    d.domain,
                    m.title(),
                    a.success_rate * 100.0,
                    b.success_rate * 100.0,
                    kept * 100.0,
                    a.rounds_mean,
                    b.rounds_mean
                ))
            })
        })
        .collect();
    if rows.is_empty() {
        return;
    }
    let _ = writeln!(
        md,
        "## Auto-stop ablation (Fig. 3a/b)\n\n| Domain | Method | Success approval (%) | Success auto (%) | Kept | Rounds approval | Rounds auto |\n|---|---|---|---|---|---|---|"
    );
    for r in rows {
        let _ = writeln!(md, "{r}");
    }
    md.push('\n');
}

fn cost_markdown(summaries: &[DomainSummary], md: &mut String) {
    let _ = writeln!(
        md,
        "## Cost breakdown per episode (Fig. 3c)\n\n| Domain | Method | Stop | Language (s) | VAE (s) | GP+acq. (s) | Planning (s) | Total (s) | Overhead/round (ms, median) |\n|---|---|---|---|---|---|---|---|---|"
    );
    for d in summaries {
        for s in &d.results {
            let _ = writeln!(
                md,
                "| {} | {} | {} | {:.3} | {:.3} | {:.3} | {:.3} | {:.3} | {:.1} |",
                d.domain,
                s.method.title(),
                s.stop,
                s.language_s,
                s.vae_s,
                s.gp_s,
                s.plan_s,
                s.time_mean_s,
                s.overhead_ms_per_round
            );
        }
    }
}

/// Writes `results.json`, `report.md`, `success.svg` and `pareto.svg` into `dir`.
pub fn write_report(dir: &Path, summaries: &[DomainSummary]) -> Result<(), BenchError> {
    let io = |e: std::io::Error| BenchError::Io(dir.display().to_string(), e);
    std::fs::create_dir_all(dir).map_err(io)?;
    let json = serde_json::to_string_pretty(summaries)
        .map_err(|e| BenchError::Internal(format!("serialising results: {e}")))?;
    std::fs::write(dir.join("results.json"), json).map_err(io)?;
    std::fs::write(dir.join("report.md"), markdown(summaries)).map_err(io)?;
    success_plot(&dir.join("success.svg"), summaries)?;
    pareto_plot(&dir.join("pareto.svg"), summaries)?;
    Ok(())
}

fn plot_err(e: impl std::fmt::Display) -> BenchError {
    BenchError::Internal(format!("drawing a plot: {e}"))
}

const METHOD_COLOURS: [RGBColor; 3] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
];

fn method_colour(m: Method) -> RGBColor {
    METHOD_COLOURS[Method::ALL.iter().position(|&x| x == m).unwrap_or(0)]
}

/// Grouped bars: success rate per domain (x) and method (colour), approval stopping, with SE
/// whiskers.
fn success_plot(path: &Path, summaries: &[DomainSummary]) -> Result<(), BenchError> {
    let root = SVGBackend::new(path, (720, 420)).into_drawing_area();
    root.fill(&WHITE).map_err(plot_err)?;
    let n = summaries.len().max(1) as f64;
    let mut chart = ChartBuilder::on(&root)
        .caption("Success rate by domain and method", ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(36)
        .y_label_area_size(48)
        .build_cartesian_2d(0.0..n, 0.0..100.0)
        .map_err(plot_err)?;
    let labels: Vec<String> = summaries.iter().map(|d| d.domain.clone()).collect();
    chart
        .configure_mesh()
        .disable_x_mesh()
        .x_labels(summaries.len().max(1) * 2 + 1)
        .x_label_formatter(&|x| {
            let i = x.floor() as usize;
            if (x - x.floor() - 0.5).abs() < 0.26 {
                labels.get(i).cloned().unwrap_or_default()
            } else {
                String::new()
            }
        })
        .y_desc("success (%)")
        .draw()
        .map_err(plot_err)?;
    for (k, &m) in Method::ALL.iter().enumerate() {
        let colour = method_colour(m);
        let bars: Vec<(f64, f64, f64)> = summaries
            .iter()
            .enumerate()
            .filter_map(|(i, d)| {
                let s = find(d, m, StopMode::Approval).or_else(|| find(d, m, StopMode::Auto))?;
                Some((
                    i as f64 + 0.15 + 0.23 * k as f64,
                    s.success_rate * 100.0,
                    s.success_se * 100.0,
                ))
            })
            .collect();
        chart
            .draw_series(
                bars.iter()
                    .map(|&(x, y, _)| Rectangle::new([(x, 0.0), (x + 0.2, y)], colour.filled())),
            )
            .map_err(plot_err)?
            .label(m.title())
            .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 10, y + 5)], colour.filled()));
        chart
            .draw_series(bars.iter().map(|&(x, y, e)| {
                PathElement::new(
                    vec![(x + 0.1, (y - e).max(0.0)), (x + 0.1, (y + e).min(100.0))],
                    BLACK,
                )
            }))
            .map_err(plot_err)?;
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()
        .map_err(plot_err)?;
    root.present().map_err(plot_err)
}

/// Time per episode against success, one point per (domain, method, stop) (Fig. 3c).
fn pareto_plot(path: &Path, summaries: &[DomainSummary]) -> Result<(), BenchError> {
    let root = SVGBackend::new(path, (640, 420)).into_drawing_area();
    root.fill(&WHITE).map_err(plot_err)?;
    let tmax = summaries
        .iter()
        .flat_map(|d| d.results.iter().map(|s| s.time_mean_s))
        .fold(0.0f64, f64::max)
        .max(1e-3)
        * 1.15;
    let mut chart = ChartBuilder::on(&root)
        .caption("Cost and performance", ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(36)
        .y_label_area_size(48)
        .build_cartesian_2d(0.0..tmax, 0.0..100.0)
        .map_err(plot_err)?;
    chart
        .configure_mesh()
        .x_desc("wall time per task (s)")
        .y_desc("success (%)")
        .draw()
        .map_err(plot_err)?;
    for &m in &Method::ALL {
        let colour = method_colour(m);
        let pts: Vec<(f64, f64, String)> = summaries
            .iter()
            .flat_map(|d| {
                d.results.iter().filter(|s| s.method == m).map(|s| {
                    (
                        s.time_mean_s,
                        s.success_rate * 100.0,
                        format!("{} {}", d.domain, s.stop),
                    )
                })
            })
            .collect();
        chart
            .draw_series(
                pts.iter()
                    .map(|(x, y, _)| Circle::new((*x, *y), 5, colour.filled())),
            )
            .map_err(plot_err)?
            .label(m.title())
            .legend(move |(x, y)| Circle::new((x + 5, y), 5, colour.filled()));
        chart
            .draw_series(
                pts.iter().map(|(x, y, l)| {
                    Text::new(l.clone(), (*x, *y), ("sans-serif", 11).into_font())
                }),
            )
            .map_err(plot_err)?;
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()
        .map_err(plot_err)?;
    root.present().map_err(plot_err)
}
