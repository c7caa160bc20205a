//! Per-task MCAP recordings: the worker records each task it runs to `task-<id>.mcap` in the
//! recordings folder (written as `.part` and renamed when finished, so a download never gets
//! half a file) and keeps the newest [`RecordingConfig::keep`]; the API links and serves them.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use ferrobot_core::robot::Robot;
use ferrobot_record::{Outcome, Recorder, RunInfo};
use ferrobot_task::TaskSpec;

/// Where and how many task recordings the server keeps.
#[derive(Clone, Debug, PartialEq)]
pub struct RecordingConfig {
    /// The folder (created on the first recording).
    pub dir: PathBuf,
    /// How many recordings to keep; the oldest tasks' go first.
    pub keep: usize,
    /// The world as the server was given it (a scenario path, or empty for the built-in one),
    /// for the recordings' metadata.
    pub world: String,
    /// The scenario's text, when it came from a file.
    pub world_yaml: Option<String>,
    /// The world's seed.
    pub seed: u64,
}

impl RecordingConfig {
    /// The default number of recordings kept.
    pub const DEFAULT_KEEP: usize = 100;

    /// The default folder for a database URL: `recordings/` beside an SQLite file, none for an
    /// in-memory database (nothing of the run outlives the process, so neither do recordings),
    /// `recordings/` in the working directory for PostgreSQL.
    pub fn default_dir(database_url: &str) -> Option<PathBuf> {
        use std::str::FromStr as _;
        if !database_url.starts_with("sqlite:") {
            return Some(PathBuf::from("recordings"));
        }
        let options = sqlx::sqlite::SqliteConnectOptions::from_str(database_url).ok()?;
        let query = database_url.split_once('?').map_or("", |(_, query)| query);
        let path = options.get_filename();
        // As `db.rs` tells an in-memory database: `mode=memory`, or sqlx's name for `:memory:`.
        if query.split('&').any(|pair| pair == "mode=memory")
            || path.to_string_lossy().starts_with("file:sqlx-in-memory-")
            || path.as_os_str().is_empty()
        {
            return None;
        }
        Some(path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new(".")).join("recordings"))
    }

    /// The file of task `id`'s recording.
    pub fn file(&self, id: i64) -> PathBuf {
        self.dir.join(format!("task-{id}.mcap"))
    }
}

/// A recording in progress.
pub(crate) type TaskRecorder = Recorder<BufWriter<File>>;

/// Starts recording task `id` on `robot`; `None` (after a line on stderr) when the file cannot
/// be made: a recording that fails never fails the task.
pub(crate) fn start(
    config: &RecordingConfig,
    id: i64,
    command: &str,
    spec: &TaskSpec,
    robot: &dyn Robot,
) -> Option<TaskRecorder> {
    let part = part_file(config, id);
    let opened = std::fs::create_dir_all(&config.dir).and_then(|()| File::create(&part));
    let file = match opened {
        Ok(file) => file,
        Err(error) => {
            eprintln!("ferrobot-server: recording task {id}: {}: {error}", part.display());
            return None;
        }
    };
    let info = RunInfo {
        source: "serve".into(),
        world: config.world.clone(),
        world_yaml: config.world_yaml.clone(),
        seed: config.seed,
        command: command.into(),
        spec: serde_json::to_value(spec).ok(),
        time_limit_s: ferrobot_task::RunOptions::default().time_limit_s,
        detector: "ground_truth".into(),
        faults: Vec::new(),
        task_id: Some(id),
    };
    match Recorder::new(BufWriter::with_capacity(ferrobot_record::WRITE_BUFFER_BYTES, file), &info, robot) {
        Ok(recorder) => Some(recorder),
        Err(error) => {
            eprintln!("ferrobot-server: recording task {id}: {error}");
            let _ = std::fs::remove_file(&part);
            None
        }
    }
}

/// Finishes task `id`'s recording, renames it into place and deletes the oldest beyond the limit.
pub(crate) fn finish(config: &RecordingConfig, id: i64, recorder: TaskRecorder, robot: &dyn Robot, outcome: &Outcome) {
    let part = part_file(config, id);
    let done = recorder.finish(robot, outcome).map_err(|e| e.to_string()).and_then(|mut writer| {
        writer.flush().map_err(|e| e.to_string())?;
        drop(writer);
        std::fs::rename(&part, config.file(id)).map_err(|e| e.to_string())
    });
    if let Err(error) = done {
        eprintln!("ferrobot-server: recording task {id}: {error}");
        let _ = std::fs::remove_file(&part);
        return;
    }
    prune(&config.dir, config.keep);
}

/// Drops an unfinished recording (the server stopped mid-task; the re-queued copy records anew).
pub(crate) fn abandon(config: &RecordingConfig, id: i64, recorder: TaskRecorder) {
    drop(recorder);
    let _ = std::fs::remove_file(part_file(config, id));
}

fn part_file(config: &RecordingConfig, id: i64) -> PathBuf {
    config.dir.join(format!("task-{id}.mcap.part"))
}

/// Deletes the recordings of the oldest tasks (lowest ids) until `keep` remain.
fn prune(dir: &Path, keep: usize) {
    let Ok(entries) = std::fs::read_dir(dir) else { return };
    let mut ids: Vec<i64> = entries
        .filter_map(|e| e.ok())
        .filter_map(|e| {
            let name = e.file_name();
            name.to_str()?.strip_prefix("task-")?.strip_suffix(".mcap")?.parse().ok()
        })
        .collect();
    ids.sort_unstable();
    let excess = ids.len().saturating_sub(keep);
    for id in &ids[..excess] {
        let file = dir.join(format!("task-{id}.mcap"));
        if let Err(error) = std::fs::remove_file(&file) {
            eprintln!("ferrobot-server: removing the old recording {}: {error}", file.display());
        }
    }
}
