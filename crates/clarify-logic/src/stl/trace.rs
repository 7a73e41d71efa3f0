//! A sampled multi-signal trace: strictly increasing time stamps (uniform or not) and named
//! `f64` columns of the same length, built in memory by planners or read from CSV.
//!
//! A grounded proposition `reach(o)` is read from the column named by [`Prop::key`], whose values
//! are the proposition's robustness at each sample.
//!
//! [`Prop::key`]: super::ast::Prop::key

use std::fmt::Write as _;

/// Why a trace could not be built or read; CSV variants name the 1-based line and column.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TraceError {
    /// The trace has no samples.
    #[error("the trace has no samples; give at least one row")]
    Empty,
    /// A column has a different length from the time stamps.
    #[error("signal `{name}` has {len} samples but there are {expected} time stamps")]
    LengthMismatch {
        /// The column.
        name: String,
        /// Its length.
        len: usize,
        /// The number of time stamps.
        expected: usize,
    },
    /// Two columns share a name.
    #[error("signal `{name}` appears twice; give each column a distinct name")]
    DuplicateSignal {
        /// The repeated name.
        name: String,
    },
    /// Time stamps must be finite and strictly increasing.
    #[error(
        "time must be finite and strictly increasing: sample {index} has time {time} after {previous}"
    )]
    NonIncreasingTime {
        /// 0-based sample index.
        index: usize,
        /// Its time stamp.
        time: f64,
        /// The previous time stamp.
        previous: f64,
    },
    /// A CSV problem at a given place.
    #[error("CSV line {line}, column {column}: {message}")]
    Csv {
        /// 1-based line.
        line: usize,
        /// 1-based column (field number).
        column: usize,
        /// What is wrong and how to fix it.
        message: String,
    },
}

/// Time stamps and named signal columns of equal length.
#[derive(Debug, Clone, PartialEq)]
pub struct Trace {
    times: Vec<f64>,
    names: Vec<String>,
    columns: Vec<Vec<f64>>,
}

impl Trace {
    /// Builds a trace, checking that time is finite and strictly increasing, that every column
    /// has one value per time stamp, and that names are distinct.
    pub fn new(times: Vec<f64>, columns: Vec<(String, Vec<f64>)>) -> Result<Self, TraceError> {
        if times.is_empty() {
            return Err(TraceError::Empty);
        }
        for (index, w) in times.windows(2).enumerate() {
            if w[1] <= w[0] || !w[1].is_finite() {
                return Err(TraceError::NonIncreasingTime {
                    index: index + 1,
                    time: w[1],
                    previous: w[0],
                });
            }
        }
        if !times[0].is_finite() {
            return Err(TraceError::NonIncreasingTime {
                index: 0,
                time: times[0],
                previous: f64::NEG_INFINITY,
            });
        }
        let mut names = Vec::with_capacity(columns.len());
        let mut values = Vec::with_capacity(columns.len());
        for (name, column) in columns {
            if column.len() != times.len() {
                return Err(TraceError::LengthMismatch {
                    name,
                    len: column.len(),
                    expected: times.len(),
                });
            }
            if names.contains(&name) {
                return Err(TraceError::DuplicateSignal { name });
            }
            names.push(name);
            values.push(column);
        }
        Ok(Trace {
            times,
            names,
            columns: values,
        })
    }

    /// Builds a trace sampled every `dt` time units from time 0.
    pub fn uniform(dt: f64, columns: Vec<(String, Vec<f64>)>) -> Result<Self, TraceError> {
        let n = columns.first().map_or(0, |(_, c)| c.len());
        Trace::new((0..n).map(|k| k as f64 * dt).collect(), columns)
    }

    /// Reads CSV text with header `time,<signal>,...` (DESIGN §9); blank lines are skipped.
    pub fn from_csv_str(text: &str) -> Result<Self, TraceError> {
        let mut rows = text
            .lines()
            .enumerate()
            .map(|(k, l)| (k + 1, l.trim()))
            .filter(|(_, l)| !l.is_empty());
        let Some((header_line, header)) = rows.next() else {
            return Err(TraceError::Empty);
        };
        let names = header_names(header);
        if names[0] != "time" {
            return Err(csv_error(
                header_line,
                1,
                format!(
                    "the first header field must be `time`, found `{}`",
                    names[0]
                ),
            ));
        }
        for (k, name) in names.iter().enumerate().skip(1) {
            if name.is_empty() {
                return Err(csv_error(
                    header_line,
                    k + 1,
                    "empty signal name in the header".into(),
                ));
            }
        }
        let mut columns: Vec<Vec<f64>> = vec![Vec::new(); names.len()];
        for (line, row) in rows {
            let fields: Vec<&str> = row.split(',').collect();
            if fields.len() != names.len() {
                return Err(csv_error(
                    line,
                    fields.len().min(names.len()) + 1,
                    format!(
                        "expected {} fields like the header, found {}",
                        names.len(),
                        fields.len()
                    ),
                ));
            }
            for (k, field) in fields.iter().enumerate() {
                columns[k].push(parse_cell(field).ok_or_else(|| {
                    csv_error(
                        line,
                        k + 1,
                        format!("`{}` is not a number (for `{}`)", field.trim(), names[k]),
                    )
                })?);
            }
        }
        let times = columns.remove(0);
        check_csv_times(text, &times)?;
        Trace::new(times, names.into_iter().skip(1).zip(columns).collect())
    }

    /// Writes the trace as CSV with header `time,<signal>,...`.
    pub fn to_csv_string(&self) -> String {
        let mut s = String::from("time");
        for n in &self.names {
            s.push(',');
            s.push_str(n);
        }
        s.push('\n');
        for (i, t) in self.times.iter().enumerate() {
            let _ = write!(s, "{t}");
            for c in &self.columns {
                let _ = write!(s, ",{}", c[i]);
            }
            s.push('\n');
        }
        s
    }

    /// Number of samples (at least one).
    pub fn len(&self) -> usize {
        self.times.len()
    }

    /// Always false: a trace has at least one sample; present for the `len` convention.
    pub fn is_empty(&self) -> bool {
        self.times.is_empty()
    }

    /// The time stamps.
    pub fn times(&self) -> &[f64] {
        &self.times
    }

    /// The signal names, in column order.
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// The samples of the column `name`, if present.
    pub fn column(&self, name: &str) -> Option<&[f64]> {
        self.names
            .iter()
            .position(|n| n == name)
            .map(|k| self.columns[k].as_slice())
    }

    /// Mutable samples of the column `name` (planners overwrite samples between iterations).
    pub fn column_mut(&mut self, name: &str) -> Option<&mut [f64]> {
        self.names
            .iter()
            .position(|n| n == name)
            .map(|k| self.columns[k].as_mut_slice())
    }

    /// The index of the sample at time `t` (within 1e-9), if there is one.
    pub fn index_of_time(&self, t: f64) -> Option<usize> {
        let k = self
            .times
            .partition_point(|&s| s < t - super::window::TIME_TOL);
        (k < self.times.len() && (self.times[k] - t).abs() <= super::window::TIME_TOL).then_some(k)
    }
}

fn csv_error(line: usize, column: usize, message: String) -> TraceError {
    TraceError::Csv {
        line,
        column,
        message,
    }
}

/// Header fields, splitting on commas outside parentheses so that a proposition column such as
/// `at(a,b)` stays one name.
fn header_names(header: &str) -> Vec<String> {
    let mut names = vec![String::new()];
    let mut depth = 0usize;
    for c in header.chars() {
        match c {
            '(' => depth += 1,
            ')' => depth = depth.saturating_sub(1),
            _ => {}
        }
        if c == ',' && depth == 0 {
            names.push(String::new());
        } else if !c.is_whitespace() {
            names.last_mut().expect("names starts non-empty").push(c);
        }
    }
    names
}

/// A CSV cell: a number, or `inf`/`-inf`/`+inf` for infinite robustness values.
fn parse_cell(field: &str) -> Option<f64> {
    let f = field.trim();
    match f {
        "inf" | "+inf" | "Infinity" => Some(f64::INFINITY),
        "-inf" | "-Infinity" => Some(f64::NEG_INFINITY),
        _ if f.eq_ignore_ascii_case("nan") => None,
        _ => f.parse::<f64>().ok(),
    }
}

/// Names the CSV line of the first time stamp that does not increase.
fn check_csv_times(text: &str, times: &[f64]) -> Result<(), TraceError> {
    let data_lines: Vec<usize> = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty())
        .map(|(k, _)| k + 1)
        .skip(1)
        .collect();
    for (k, t) in times.iter().enumerate() {
        let bad = !t.is_finite() || (k > 0 && *t <= times[k - 1]);
        if bad {
            return Err(csv_error(
                data_lines[k],
                1,
                format!(
                    "time must be finite and strictly increasing, found {t}{}",
                    if k > 0 {
                        format!(" after {}", times[k - 1])
                    } else {
                        String::new()
                    }
                ),
            ));
        }
    }
    if times.is_empty() {
        return Err(TraceError::Empty);
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_with_header_and_rows_reads_into_columns() {
        let t = Trace::from_csv_str("time, x ,y,at(a, b)\n0,1,2,3\n\n1.5,-1,inf,4\n").unwrap();
        assert_eq!(t.column("at(a,b)"), Some(&[3.0, 4.0][..]));
        assert_eq!(t.times(), &[0.0, 1.5]);
        assert_eq!(t.column("x"), Some(&[1.0, -1.0][..]));
        assert_eq!(t.column("y"), Some(&[2.0, f64::INFINITY][..]));
        assert_eq!(t.column("z"), None);
    }

    #[test]
    fn csv_errors_name_the_line_and_column() {
        let e = Trace::from_csv_str("time,x\n0,1\n1,abc\n").unwrap_err();
        assert!(
            matches!(
                e,
                TraceError::Csv {
                    line: 3,
                    column: 2,
                    ..
                }
            ),
            "{e}"
        );
        let e = Trace::from_csv_str("time,x\n0,1\n0,2\n").unwrap_err();
        assert!(
            matches!(
                e,
                TraceError::Csv {
                    line: 3,
                    column: 1,
                    ..
                }
            ),
            "{e}"
        );
        let e = Trace::from_csv_str("t,x\n0,1\n").unwrap_err();
        assert!(
            matches!(
                e,
                TraceError::Csv {
                    line: 1,
                    column: 1,
                    ..
                }
            ),
            "{e}"
        );
        let e = Trace::from_csv_str("time,x\n0,1,2\n").unwrap_err();
        assert!(matches!(e, TraceError::Csv { line: 2, .. }), "{e}");
        assert_eq!(Trace::from_csv_str("time,x\n"), Err(TraceError::Empty));
    }

    #[test]
    fn new_rejects_bad_time_and_lengths() {
        let e = Trace::new(vec![0.0, 0.0], vec![]).unwrap_err();
        assert!(matches!(e, TraceError::NonIncreasingTime { index: 1, .. }));
        let e = Trace::new(vec![0.0, 1.0], vec![("x".into(), vec![1.0])]).unwrap_err();
        assert!(matches!(e, TraceError::LengthMismatch { .. }));
        let e = Trace::new(
            vec![0.0],
            vec![("x".into(), vec![1.0]), ("x".into(), vec![2.0])],
        )
        .unwrap_err();
        assert!(matches!(e, TraceError::DuplicateSignal { .. }));
    }

    #[test]
    fn csv_round_trips_and_times_are_found_within_tolerance() {
        let t = Trace::uniform(0.5, vec![("x".into(), vec![1.0, 2.0, 3.0])]).unwrap();
        assert_eq!(Trace::from_csv_str(&t.to_csv_string()).unwrap(), t);
        assert_eq!(t.index_of_time(1.0 + 1e-12), Some(2));
        assert_eq!(t.index_of_time(0.7), None);
    }
}
