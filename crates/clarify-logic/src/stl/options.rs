//! Evaluation options (DESIGN §3) and the errors evaluation can report.

use super::ast::Formula;
use super::trace::Trace;
use super::window::TIME_TOL;

/// Which samples of φ an until `φ U ψ` requires.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum UntilSemantics {
    /// φ on `[i, j]`, including the sample where ψ holds (Donzé–Maler; mstlo, banquo, argus).
    #[default]
    Closed,
    /// φ on `[i, j)` only (RTAMT, LTL).
    Strict,
}

/// What happens when a window runs past the last sample.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum EndOfTrace {
    /// Windows are clipped to the trace (RTAMT, banquo).
    #[default]
    Truncate,
    /// The trace must cover the formula's horizon at every reported time; otherwise an error.
    Strict,
}

/// The value of `X φ` at the last sample.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum NextAtEnd {
    /// Satisfied, robustness +∞ (RTAMT `next`).
    #[default]
    Weak,
    /// Violated, robustness −∞ (RTAMT `s_next`, banquo).
    Strong,
}

/// How a formula is evaluated over a finite trace; the defaults are DESIGN §3's.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct EvalOptions {
    /// Until convention.
    pub until: UntilSemantics,
    /// End-of-trace convention.
    pub end: EndOfTrace,
    /// Next at the last sample.
    pub next: NextAtEnd,
}

/// Why a formula could not be evaluated on a trace.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum EvalError {
    /// The formula reads a signal or proposition the trace has no column for.
    #[error("the trace has no column `{name}` (columns: {available}); add it to the signal file")]
    MissingSignal {
        /// The missing column name.
        name: String,
        /// The columns the trace has, comma-separated.
        available: String,
    },
    /// With `EndOfTrace::Strict`, the trace is too short for the formula.
    #[error(
        "the formula looks {horizon} time units ahead but the trace covers only {covered} after time {at}; use a longer trace or the truncate end-of-trace option"
    )]
    HorizonNotCovered {
        /// The formula's horizon.
        horizon: f64,
        /// How far the trace reaches past `at`.
        covered: f64,
        /// The evaluation time.
        at: f64,
    },
    /// The requested time is not one of the trace's time stamps.
    #[error("time {at} is not a sample time of the trace (it spans {first} to {last})")]
    NotASampleTime {
        /// The requested time.
        at: f64,
        /// First time stamp.
        first: f64,
        /// Last time stamp.
        last: f64,
    },
}

impl EvalError {
    pub(crate) fn missing(name: &str, trace: &Trace) -> Self {
        EvalError::MissingSignal {
            name: name.to_string(),
            available: trace.names().join(", "),
        }
    }
}

/// The sample index of time `at`, or an error naming the trace's span.
pub(crate) fn sample_index(trace: &Trace, at: f64) -> Result<usize, EvalError> {
    trace.index_of_time(at).ok_or(EvalError::NotASampleTime {
        at,
        first: trace.times()[0],
        last: trace.times()[trace.len() - 1],
    })
}

/// How many leading samples a result covers: all of them under `Truncate`, under `Strict` those
/// whose horizon lies inside the trace (an error when not even the first does).
pub(crate) fn covered_len(
    f: &Formula,
    trace: &Trace,
    opts: &EvalOptions,
) -> Result<usize, EvalError> {
    let times = trace.times();
    match opts.end {
        EndOfTrace::Truncate => Ok(times.len()),
        EndOfTrace::Strict => {
            let horizon = f.horizon();
            let last = times[times.len() - 1];
            let k = times.partition_point(|&t| t + horizon <= last + TIME_TOL);
            if k == 0 {
                Err(EvalError::HorizonNotCovered {
                    horizon,
                    covered: last - times[0],
                    at: times[0],
                })
            } else {
                Ok(k)
            }
        }
    }
}

/// Checks that sample `i` is covered under `opts` (see [`covered_len`]).
pub(crate) fn check_covered(
    f: &Formula,
    trace: &Trace,
    opts: &EvalOptions,
    i: usize,
) -> Result<(), EvalError> {
    let k = covered_len(f, trace, opts)?;
    if i < k {
        Ok(())
    } else {
        let times = trace.times();
        Err(EvalError::HorizonNotCovered {
            horizon: f.horizon(),
            covered: times[times.len() - 1] - times[i],
            at: times[i],
        })
    }
}
