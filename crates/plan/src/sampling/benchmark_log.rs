//! OMPL's benchmark log format (`.log`), so our runs load into OMPL's own tools
//! (`ompl_benchmark_statistics.py` → SQLite → Planner Arena).
//!
//! The layout follows OMPL 1.5's `Benchmark::saveResultsToStream` line for line: a header
//! (version, experiment, host, start time, setup and CPU blocks, seed, limits, run count, total
//! time, the `status` enum), then per planner its name, common properties, the typed run
//! property names sorted as OMPL's `std::map` sorts them, one `; `-terminated line per run and a
//! closing `.`. A property a run lacks is left empty, as OMPL does, which the statistics script
//! stores as NULL.

use super::PlanError;
use std::collections::{BTreeMap, BTreeSet};
use std::fmt::Write as _;
use std::sync::Arc;

/// The names OMPL 1.5.2 writes for `PlannerStatus` 0..TYPE_COUNT, in order. `ABORT` really
/// prints as "Unknown status" there (its `asString` has no case for it); kept so the enum table
/// the statistics script builds matches one from OMPL itself.
const STATUS_NAMES: [&str; 9] = [
    "Unknown status",
    "Invalid start",
    "Invalid goal",
    "Unrecognized goal type",
    "Timeout",
    "Approximate solution",
    "Exact solution",
    "Crash",
    "Unknown status",
];

/// A planner run's outcome, as OMPL's `status ENUM` property numbers it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum RunStatus {
    /// No path within the time or iteration limit (OMPL's `TIMEOUT`, 4).
    Timeout,
    /// A path that reaches the goal exactly (OMPL's `EXACT_SOLUTION`, 6).
    ExactSolution,
}

impl RunStatus {
    /// OMPL's numeric value of this status.
    pub fn ompl_value(self) -> u32 {
        match self {
            RunStatus::Timeout => 4,
            RunStatus::ExactSolution => 6,
        }
    }
}

/// One run's properties, keyed by OMPL's typed names (`"time REAL"`, `"solved BOOLEAN"`, …).
///
/// Values are kept as the text that goes into the log; the setters format them the way the
/// statistics script reads them (booleans as `0`/`1`, reals in Rust's shortest round-trip form).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct LogRun {
    properties: BTreeMap<String, String>,
}

impl LogRun {
    /// An empty run.
    pub fn new() -> LogRun {
        LogRun::default()
    }

    /// Sets `<name> REAL`. A non-finite value is written as `nan`/`inf`, which the statistics
    /// script stores as NULL.
    pub fn real(mut self, name: &str, value: f64) -> LogRun {
        let text = if value.is_nan() {
            "nan".to_string()
        } else if value.is_infinite() {
            "inf".to_string()
        } else {
            format!("{value}")
        };
        self.properties.insert(format!("{name} REAL"), text);
        self
    }

    /// Sets `<name> INTEGER`.
    pub fn integer(mut self, name: &str, value: u64) -> LogRun {
        self.properties.insert(format!("{name} INTEGER"), value.to_string());
        self
    }

    /// Sets `<name> BOOLEAN` (`1` or `0`, as OMPL's `std::to_string(bool)`).
    pub fn boolean(mut self, name: &str, value: bool) -> LogRun {
        self.properties.insert(format!("{name} BOOLEAN"), u8::from(value).to_string());
        self
    }

    /// Sets `status ENUM` (the log declares OMPL's `status` enum for it).
    pub fn status(mut self, status: RunStatus) -> LogRun {
        self.properties.insert("status ENUM".to_string(), status.ompl_value().to_string());
        self
    }

    /// The typed property names and their values, in OMPL's (byte-wise) order.
    pub fn properties(&self) -> impl Iterator<Item = (&str, &str)> {
        self.properties.iter().map(|(k, v)| (k.as_str(), v.as_str()))
    }
}

/// One planner's runs (OMPL names geometric planners `geometric_<Name>`).
#[derive(Debug, Clone, PartialEq)]
pub struct LogPlanner {
    /// The planner's name, one line (e.g. `geometric_RRTConnect`).
    pub name: String,
    /// Settings shared by every run (`name = value`), written as OMPL's common properties.
    pub common: BTreeMap<String, String>,
    /// The runs, in order.
    pub runs: Vec<LogRun>,
}

/// A whole experiment in OMPL's benchmark log format.
///
/// Host, date and total time are fields, not read from the machine, so the same input always
/// gives the same bytes.
#[derive(Debug, Clone, PartialEq)]
pub struct BenchmarkLog {
    /// `OMPL version …`: the format version emulated (`1.5.2`).
    pub version: String,
    /// Experiment name, one word (the script keeps the last whitespace-separated token).
    pub experiment: String,
    /// Host name, one word.
    pub host: String,
    /// Start time (OMPL 1.5.2 writes e.g. `2026-12-13 13:10:36`; see [`ompl_timestamp_utc`]).
    pub start_time: String,
    /// Free-text description of the problem and settings (the `<<<| … |>>>` setup block).
    pub setup: String,
    /// CPU description (the second `<<<| … |>>>` block); none leaves the optional block out.
    pub cpu_info: Option<String>,
    /// The random seed.
    pub seed: u64,
    /// Time limit per run (s).
    pub time_limit_s: f64,
    /// Memory limit per run (MB; we set none, OMPL's default is 4096).
    pub memory_limit_mb: f64,
    /// Runs requested per planner.
    pub run_count: usize,
    /// Wall time the whole experiment took (s).
    pub total_time_s: f64,
    /// The planners and their runs.
    pub planners: Vec<LogPlanner>,
}

/// A field that must fit on one line (and, where the script splits it, be one word).
fn check_line(field: &'static str, value: &str, one_word: bool) -> Result<(), PlanError> {
    let bad = value.is_empty()
        || value.contains(['\n', '\r'])
        || (one_word && value.split_whitespace().count() != 1)
        || value.contains("; ");
    if bad {
        return Err(PlanError::InvalidParameter {
            field,
            reason: format!(
                "`{value}` must be a non-empty single line{} without `; `",
                if one_word { " of one word" } else { "" }
            ),
        });
    }
    Ok(())
}

/// A `<<<| … |>>>` block's text: no line may start the closing marker.
fn check_block(field: &'static str, text: &str) -> Result<(), PlanError> {
    if text.lines().any(|l| l.starts_with("|>>>")) {
        return Err(PlanError::InvalidParameter {
            field,
            reason: "no line may start with `|>>>` (it ends the block)".into(),
        });
    }
    Ok(())
}

impl BenchmarkLog {
    /// The log's text, or an error naming a field that would break the format (a newline in a
    /// name, a multi-word host, a block line starting `|>>>`, no planners).
    pub fn to_log_string(&self) -> Result<String, PlanError> {
        check_line("version", &self.version, true)?;
        check_line("experiment", &self.experiment, true)?;
        check_line("host", &self.host, true)?;
        check_line("start_time", &self.start_time, false)?;
        check_block("setup", &self.setup)?;
        if let Some(cpu) = &self.cpu_info {
            check_block("cpu_info", cpu)?;
        }
        if self.planners.is_empty() {
            // OMPL refuses to save an experiment without planners, too.
            return Err(PlanError::InvalidParameter {
                field: "planners",
                reason: "there is no experimental data to save".into(),
            });
        }
        for (label, v) in [
            ("time_limit_s", self.time_limit_s),
            ("memory_limit_mb", self.memory_limit_mb),
            ("total_time_s", self.total_time_s),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(PlanError::InvalidParameter {
                    field: label,
                    reason: format!("must be finite and ≥ 0, got {v}"),
                });
            }
        }
        let mut out = String::new();
        // Writing to a String cannot fail; `let _` keeps the happy path readable.
        let _ = writeln!(out, "OMPL version {}", self.version);
        let _ = writeln!(out, "Experiment {}", self.experiment);
        let _ = writeln!(out, "0 experiment properties");
        let _ = writeln!(out, "Running on {}", self.host);
        let _ = writeln!(out, "Starting at {}", self.start_time);
        let _ = writeln!(out, "<<<|\n{}|>>>", block(&self.setup));
        if let Some(cpu) = &self.cpu_info {
            let _ = writeln!(out, "<<<|\n{}|>>>", block(cpu));
        }
        let _ = writeln!(out, "{} is the random seed", self.seed);
        let _ = writeln!(out, "{} seconds per run", self.time_limit_s);
        let _ = writeln!(out, "{} MB per run", self.memory_limit_mb);
        let _ = writeln!(out, "{} runs per planner", self.run_count);
        let _ = writeln!(out, "{} seconds spent to collect the data", self.total_time_s);
        let _ = writeln!(out, "1 enum type");
        let _ = writeln!(out, "status|{}", STATUS_NAMES.join("|"));
        let _ = writeln!(out, "{} planners", self.planners.len());
        for planner in &self.planners {
            check_line("planner name", &planner.name, false)?;
            let _ = writeln!(out, "{}", planner.name);
            let _ = writeln!(out, "{} common properties", planner.common.len());
            for (k, v) in &planner.common {
                check_line("common property", k, false)?;
                check_line("common property", v, false)?;
                let _ = writeln!(out, "{k} = {v}");
            }
            // Every property any run has, sorted; a run without one leaves its slot empty.
            let names: BTreeSet<&str> =
                planner.runs.iter().flat_map(|r| r.properties.keys()).map(String::as_str).collect();
            let _ = writeln!(out, "{} properties for each run", names.len());
            for name in &names {
                let _ = writeln!(out, "{name}");
            }
            let _ = writeln!(out, "{} runs", planner.runs.len());
            for run in &planner.runs {
                for name in &names {
                    if let Some(v) = run.properties.get(*name) {
                        out.push_str(v);
                    }
                    out.push_str("; ");
                }
                out.push('\n');
            }
            out.push_str(".\n");
        }
        Ok(out)
    }

    /// Writes the log to `path`.
    pub fn save(&self, path: &std::path::Path) -> Result<(), PlanError> {
        let text = self.to_log_string()?;
        std::fs::write(path, text)
            .map_err(|source| PlanError::Io { path: path.to_path_buf(), source: Arc::new(source) })
    }
}

/// A block's text ending in a newline, so `|>>>` starts its own line as the script expects.
fn block(text: &str) -> String {
    if text.is_empty() || text.ends_with('\n') { text.to_string() } else { format!("{text}\n") }
}

/// UTC time as OMPL 1.5's `time::as_string` writes it (`YYYY-MM-DD HH:MM:SS`, whole seconds),
/// from seconds since the Unix epoch.
///
/// Kept here rather than pulling in a date crate for one line of the header.
pub fn ompl_timestamp_utc(unix_seconds: u64) -> String {
    let secs = i64::try_from(unix_seconds).unwrap_or(i64::MAX / 2);
    let (days, sod) = (secs.div_euclid(86_400), secs.rem_euclid(86_400));
    // Howard Hinnant's civil_from_days.
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + i64::from(month <= 2);
    format!("{year:04}-{month:02}-{day:02} {:02}:{:02}:{:02}", sod / 3600, (sod / 60) % 60, sod % 60)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn timestamps_of_known_instants() {
        assert_eq!(ompl_timestamp_utc(0), "1970-01-01 00:00:00");
        // 2000-02-29 (a leap day) 12:34:56 UTC, and 2026-12-13 13:10:36 UTC.
        assert_eq!(ompl_timestamp_utc(951_827_696), "2000-02-29 12:34:56");
        assert_eq!(ompl_timestamp_utc(1_797_167_436), "2026-12-13 13:10:36");
    }
}
