//! Storage: one code path over SQLite and PostgreSQL through `sqlx::Any`, runtime queries only
//! (no build-time `DATABASE_URL`), and a versioned migration table applied at start.
//!
//! Portability rules the queries follow: `$1`-style bind parameters (both drivers accept them),
//! 64-bit integers everywhere (`BIGINT`; the Any driver decodes `i64` from both), timestamps as
//! RFC 3339 `TEXT` (they sort correctly as strings), JSON as `TEXT`, aggregates other than
//! `COUNT(*)` done in Rust (PostgreSQL's `AVG` is `NUMERIC`, which Any cannot decode).

use std::io::Read as _;
use std::path::{Path, PathBuf};
use std::str::FromStr;
use std::time::Duration;

use ferrobot_books::Book;
use serde::{Deserialize, Serialize};
use sqlx::any::{AnyPoolOptions, AnyRow};
use sqlx::sqlite::SqliteConnectOptions;
use sqlx::{AnyConnection, AnyPool, Connection as _, Executor as _, Row};

use crate::clock::now_rfc3339;
use crate::error::ServerError;

/// Which database engine a URL selects.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Backend {
    /// An SQLite file (`sqlite://path?mode=rwc`) or `sqlite::memory:`.
    Sqlite,
    /// A PostgreSQL server (`postgres://user:pass@host/db`).
    Postgres,
}

impl Backend {
    /// The backend a connection URL names.
    pub fn from_url(url: &str) -> Result<Backend, ServerError> {
        if url.starts_with("sqlite:") {
            Ok(Backend::Sqlite)
        } else if url.starts_with("postgres://") || url.starts_with("postgresql://") {
            Ok(Backend::Postgres)
        } else {
            Err(ServerError::Config {
                field: "--db",
                message: format!("`{url}` is neither `sqlite:…` nor `postgres://…`"),
            })
        }
    }

    /// `sqlite` or `postgres`.
    pub fn name(self) -> &'static str {
        match self {
            Backend::Sqlite => "sqlite",
            Backend::Postgres => "postgres",
        }
    }
}

/// A task's life: `queued → running → succeeded | failed | cancelled`; `queued → cancelled`;
/// `running → interrupted` when the server stopped while it ran.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TaskStatus {
    /// Stored, waiting for the worker.
    Queued,
    /// The worker is executing it.
    Running,
    /// Every step succeeded.
    Succeeded,
    /// It ran and failed (`failure_reason` says why).
    Failed,
    /// Cancelled before or while it ran.
    Cancelled,
    /// The server stopped while it ran; see the restart policy.
    Interrupted,
}

impl TaskStatus {
    /// Every status, in the order of a task's life.
    pub const ALL: [TaskStatus; 6] = [
        TaskStatus::Queued,
        TaskStatus::Running,
        TaskStatus::Succeeded,
        TaskStatus::Failed,
        TaskStatus::Cancelled,
        TaskStatus::Interrupted,
    ];

    /// The stored word.
    pub fn as_str(self) -> &'static str {
        match self {
            TaskStatus::Queued => "queued",
            TaskStatus::Running => "running",
            TaskStatus::Succeeded => "succeeded",
            TaskStatus::Failed => "failed",
            TaskStatus::Cancelled => "cancelled",
            TaskStatus::Interrupted => "interrupted",
        }
    }

    /// Whether the task will not change any more.
    pub fn is_finished(self) -> bool {
        !matches!(self, TaskStatus::Queued | TaskStatus::Running)
    }
}

impl FromStr for TaskStatus {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        TaskStatus::ALL.into_iter().find(|status| status.as_str() == s).ok_or_else(|| {
            format!("unknown status `{s}` (expected one of {})", TaskStatus::ALL.map(TaskStatus::as_str).join(", "))
        })
    }
}

/// A stored task, as the API returns it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Task {
    /// Database id.
    pub id: i64,
    /// The command as typed (empty when a spec was submitted).
    pub command: String,
    /// What it means (a `TaskSpec` as JSON), when known.
    pub spec: Option<serde_json::Value>,
    /// Where it is in its life.
    pub status: TaskStatus,
    /// Why it failed, was cancelled or interrupted.
    pub failure_reason: Option<String>,
    /// When it was stored (RFC 3339, UTC).
    pub created_at: String,
    /// When the worker took it.
    pub started_at: Option<String>,
    /// When it finished.
    pub finished_at: Option<String>,
    /// Simulated time it took (s).
    pub sim_time_s: Option<f64>,
    /// Recoveries and retries during the run.
    pub retries: Option<i64>,
    /// The task this one re-runs (`rerun`, or a restart's re-queue of an interrupted task).
    pub rerun_of: Option<i64>,
    /// The `TaskReport` (events, tree XML, metrics); only on `GET /api/v1/tasks/{id}`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub report: Option<serde_json::Value>,
}

/// What a restart does with tasks the previous process left `running`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum InterruptPolicy {
    /// Keep the old row as `interrupted` and queue a copy (`rerun_of` = the old id).
    #[default]
    Requeue,
    /// Keep the old row as `interrupted`; queue nothing.
    Fail,
}

/// How a finished run is written back.
#[derive(Clone, Debug)]
pub struct Outcome {
    /// `succeeded`, `failed` or `cancelled`.
    pub status: TaskStatus,
    /// Why not succeeded.
    pub failure_reason: Option<String>,
    /// Simulated time (s).
    pub sim_time_s: f64,
    /// Retries and recoveries.
    pub retries: i64,
    /// The report as JSON text.
    pub report: String,
}

/// Totals for `/api/v1/metrics/summary`.
#[derive(Clone, Debug, Serialize)]
pub struct FinishedTask {
    /// Task id.
    pub id: i64,
    /// Simulated time (s).
    pub sim_time_s: Option<f64>,
    /// Whether it succeeded.
    pub success: bool,
    /// When.
    pub finished_at: Option<String>,
}

/// Migrations: (version, SQLite DDL, PostgreSQL DDL). Append only; never edit a shipped one.
const MIGRATIONS: &[(i64, &str, &str)] = &[
    (
        1,
        "CREATE TABLE tasks (
        id INTEGER PRIMARY KEY AUTOINCREMENT,
        command TEXT NOT NULL,
        spec TEXT,
        status TEXT NOT NULL,
        failure_reason TEXT,
        created_at TEXT NOT NULL,
        started_at TEXT,
        finished_at TEXT,
        sim_time_s REAL,
        retries INTEGER,
        rerun_of INTEGER,
        report TEXT
    );
    CREATE INDEX tasks_status_id ON tasks (status, id);
    CREATE TABLE settings (key TEXT PRIMARY KEY, value TEXT NOT NULL);",
        "CREATE TABLE tasks (
        id BIGSERIAL PRIMARY KEY,
        command TEXT NOT NULL,
        spec TEXT,
        status TEXT NOT NULL,
        failure_reason TEXT,
        created_at TEXT NOT NULL,
        started_at TEXT,
        finished_at TEXT,
        sim_time_s DOUBLE PRECISION,
        retries BIGINT,
        rerun_of BIGINT,
        report TEXT
    );
    CREATE INDEX tasks_status_id ON tasks (status, id);
    CREATE TABLE settings (key TEXT PRIMARY KEY, value TEXT NOT NULL);",
    ),
    (
        2,
        // The library's catalogue; `embedding` is the book's sentence embedding (384 little-endian
        // f32), NULL until the model has embedded it or after the book was edited.
        "CREATE TABLE books (
        id TEXT PRIMARY KEY,
        title TEXT NOT NULL,
        author TEXT NOT NULL,
        year BIGINT NOT NULL,
        subject TEXT NOT NULL,
        description TEXT NOT NULL,
        embedding BLOB,
        updated_at TEXT NOT NULL
    )",
        "CREATE TABLE books (
        id TEXT PRIMARY KEY,
        title TEXT NOT NULL,
        author TEXT NOT NULL,
        year BIGINT NOT NULL,
        subject TEXT NOT NULL,
        description TEXT NOT NULL,
        embedding BYTEA,
        updated_at TEXT NOT NULL
    )",
    ),
];

const TASK_COLUMNS: &str =
    "id, command, spec, status, failure_reason, created_at, started_at, finished_at, sim_time_s, retries, rerun_of";

/// The task store.
#[derive(Clone, Debug)]
pub struct Db {
    pool: AnyPool,
    backend: Backend,
    /// The SQLite file this connect created (it did not exist before), so a start that fails
    /// later can remove it again.
    created: Option<PathBuf>,
}

/// The first 16 bytes of every SQLite 3 database file (https://www.sqlite.org/fileformat.html).
const SQLITE_HEADER: &[u8; 16] = b"SQLite format 3\0";

/// What an SQLite URL asks for, checked against the file system before anything is opened.
struct SqliteTarget {
    /// The URL to connect with (`mode=rwc` added when the URL named no mode).
    url: String,
    /// The file, when the database is not in memory.
    file: Option<PathBuf>,
    /// Whether the file does not exist yet and will be created.
    creates: bool,
}

fn db_config(message: String) -> ServerError {
    ServerError::Config { field: "--db", message }
}

/// Reads the URL's `mode` (sqlx and SQLite: `ro`, `rw`, `rwc`, `memory`) and looks at the file:
/// a missing file is created unless the URL asked for `ro` or `rw` (SQLite's words for "open an
/// existing database only"); an existing file must be empty (SQLite treats that as a new
/// database) or start with the SQLite header, because otherwise SQLite accepts the open and
/// fails every statement, which the pool would retry until its timeout.
fn sqlite_target(url: &str) -> Result<SqliteTarget, ServerError> {
    let options = SqliteConnectOptions::from_str(url).map_err(|e| db_config(format!("`{url}`: {e}")))?;
    let query = url.split_once('?').map_or("", |(_, query)| query);
    let mode = query.split('&').find_map(|pair| pair.strip_prefix("mode="));
    let path = options.get_filename();
    let in_memory = mode == Some("memory") || path.to_string_lossy().starts_with("file:sqlx-in-memory-");
    if in_memory {
        return Ok(SqliteTarget { url: url.to_owned(), file: None, creates: false });
    }
    let shown = path.display();
    if path.as_os_str().is_empty() {
        return Err(db_config(format!("`{url}` names no file (write `sqlite://FILE` or `sqlite::memory:`)")));
    }
    if path.is_dir() {
        return Err(db_config(format!("{shown} is a directory, not a SQLite database")));
    }
    if path.exists() {
        check_sqlite_header(path)?;
        return Ok(SqliteTarget { url: url.to_owned(), file: Some(path.to_path_buf()), creates: false });
    }
    match mode {
        Some("ro") => {
            return Err(db_config(format!(
                "{shown} does not exist (`mode=ro` opens an existing database and never creates one)"
            )));
        }
        Some("rw") => {
            return Err(db_config(format!(
                "{shown} does not exist (`mode=rw` opens an existing database; use `mode=rwc` or leave `mode` out to create it)"
            )));
        }
        _ => {}
    }
    let parent = path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    if !parent.is_dir() {
        return Err(db_config(format!("cannot create {shown}: the directory {} does not exist", parent.display())));
    }
    let url = match mode {
        Some(_) => url.to_owned(),
        None if url.contains('?') => format!("{url}&mode=rwc"),
        None => format!("{url}?mode=rwc"),
    };
    Ok(SqliteTarget { url, file: Some(path.to_path_buf()), creates: true })
}

fn check_sqlite_header(path: &Path) -> Result<(), ServerError> {
    let shown = path.display();
    let mut head = Vec::with_capacity(SQLITE_HEADER.len());
    std::fs::File::open(path)
        .and_then(|file| file.take(SQLITE_HEADER.len() as u64).read_to_end(&mut head))
        .map_err(|e| db_config(format!("cannot read {shown}: {e}")))?;
    if head.is_empty() || head == SQLITE_HEADER {
        Ok(())
    } else {
        Err(db_config(format!("{shown} is not a SQLite database (it does not start with the SQLite header)")))
    }
}

/// Removes a database file this process created, with the WAL and shared-memory files SQLite
/// keeps beside it.
fn remove_created(file: &Path) {
    for suffix in ["", "-wal", "-shm"] {
        let mut name = file.as_os_str().to_owned();
        name.push(suffix);
        let _ = std::fs::remove_file(PathBuf::from(name));
    }
}

/// The statements every SQLite connection starts with.
async fn sqlite_session_pragmas(conn: &mut AnyConnection) -> Result<(), sqlx::Error> {
    // WAL: readers never wait for the writer. synchronous=NORMAL keeps every committed
    // transaction across a process kill (the WAL is written before COMMIT returns); only a
    // power loss can lose the last ones.
    conn.execute("PRAGMA journal_mode = WAL").await?;
    conn.execute("PRAGMA synchronous = NORMAL").await?;
    conn.execute("PRAGMA busy_timeout = 5000").await?;
    conn.execute("PRAGMA foreign_keys = ON").await?;
    Ok(())
}

fn db_error(context: &'static str) -> impl Fn(sqlx::Error) -> ServerError {
    move |source| ServerError::Database { context, message: source.to_string() }
}

impl Db {
    /// Connects and applies migrations. An SQLite file that does not exist is created unless
    /// the URL says `mode=ro` or `mode=rw` ([`Db::created_file`] tells); a file that is not an
    /// SQLite database is refused at once. When creating, connecting or migrating fails, a file
    /// this call created is removed again.
    pub async fn connect(url: &str) -> Result<Db, ServerError> {
        sqlx::any::install_default_drivers();
        let backend = Backend::from_url(url)?;
        let target = match backend {
            Backend::Sqlite => sqlite_target(url)?,
            Backend::Postgres => SqliteTarget { url: url.to_owned(), file: None, creates: false },
        };
        let created = target.file.clone().filter(|_| target.creates);
        match Db::open(backend, &target.url, url, created.clone()).await {
            Ok(db) => Ok(db),
            Err(error) => {
                if let Some(file) = &created {
                    remove_created(file);
                }
                Err(error)
            }
        }
    }

    async fn open(backend: Backend, url: &str, shown: &str, created: Option<PathBuf>) -> Result<Db, ServerError> {
        let connecting =
            |e: sqlx::Error| ServerError::Database { context: "connecting", message: format!("{shown}: {e}") };
        // One plain connection first: the pool retries a failing connect until its acquire
        // timeout and then reports only "pool timed out"; this answers at once with the cause
        // (connection refused, permission denied, a locked or unreadable file).
        let mut probe = AnyConnection::connect(url).await.map_err(connecting)?;
        if backend == Backend::Sqlite {
            sqlite_session_pragmas(&mut probe).await.map_err(connecting)?;
        }
        probe.close().await.map_err(connecting)?;
        let options = match backend {
            // SQLite allows one writer at a time; a few connections let reads proceed in
            // parallel under WAL while the queue writes. More would only contend on the lock.
            Backend::Sqlite => AnyPoolOptions::new()
                .max_connections(if url.contains(":memory:") { 1 } else { 6 })
                .min_connections(1)
                .after_connect(|conn, _meta| Box::pin(async move { sqlite_session_pragmas(conn).await })),
            Backend::Postgres => AnyPoolOptions::new().max_connections(16),
        };
        let pool = options.acquire_timeout(Duration::from_secs(10)).connect(url).await.map_err(connecting)?;
        let db = Db { pool, backend, created };
        if let Err(error) = db.migrate().await {
            db.pool.close().await;
            return Err(error);
        }
        Ok(db)
    }

    /// The SQLite file this connect created, if it created one.
    pub fn created_file(&self) -> Option<&Path> {
        self.created.as_deref()
    }

    /// Closes every connection and, when this connect created the SQLite file, removes it: for
    /// a start that fails after the database was opened.
    pub(crate) async fn close_and_remove_created(&self) {
        self.pool.close().await;
        if let Some(file) = &self.created {
            remove_created(file);
        }
    }

    /// Which engine this is.
    pub fn backend(&self) -> Backend {
        self.backend
    }

    async fn migrate(&self) -> Result<(), ServerError> {
        self.pool
            .execute(
                "CREATE TABLE IF NOT EXISTS schema_migrations (version BIGINT PRIMARY KEY, applied_at TEXT NOT NULL)",
            )
            .await
            .map_err(db_error("creating schema_migrations"))?;
        for &(version, sqlite, postgres) in MIGRATIONS {
            let mut tx = self.pool.begin().await.map_err(db_error("starting a migration"))?;
            let applied: i64 = sqlx::query("SELECT COUNT(*) FROM schema_migrations WHERE version = $1")
                .bind(version)
                .fetch_one(&mut *tx)
                .await
                .map_err(db_error("reading schema_migrations"))?
                .try_get(0)
                .map_err(db_error("reading schema_migrations"))?;
            if applied > 0 {
                continue;
            }
            let ddl = match self.backend {
                Backend::Sqlite => sqlite,
                Backend::Postgres => postgres,
            };
            for statement in ddl.split(';').map(str::trim).filter(|s| !s.is_empty()) {
                sqlx::query(statement).execute(&mut *tx).await.map_err(db_error("applying a migration"))?;
            }
            sqlx::query("INSERT INTO schema_migrations (version, applied_at) VALUES ($1, $2)")
                .bind(version)
                .bind(now_rfc3339())
                .execute(&mut *tx)
                .await
                .map_err(db_error("recording a migration"))?;
            tx.commit().await.map_err(db_error("committing a migration"))?;
        }
        Ok(())
    }

    /// The highest applied migration.
    pub async fn schema_version(&self) -> Result<i64, ServerError> {
        let row = sqlx::query("SELECT COALESCE(MAX(version), 0) FROM schema_migrations")
            .fetch_one(&self.pool)
            .await
            .map_err(db_error("reading schema_migrations"))?;
        row.try_get(0).map_err(db_error("reading schema_migrations"))
    }

    /// A cheap round trip, for readiness.
    pub async fn ping(&self) -> Result<(), ServerError> {
        sqlx::query("SELECT 1").fetch_one(&self.pool).await.map_err(db_error("ping"))?;
        Ok(())
    }

    /// A stored setting.
    pub async fn setting(&self, key: &str) -> Result<Option<String>, ServerError> {
        let row = sqlx::query("SELECT value FROM settings WHERE key = $1")
            .bind(key)
            .fetch_optional(&self.pool)
            .await
            .map_err(db_error("reading settings"))?;
        row.map(|row| row.try_get(0)).transpose().map_err(db_error("reading settings"))
    }

    /// Stores `value` under `key` unless the key exists; returns the value that is stored
    /// afterwards (so two servers starting at once agree on one).
    pub async fn setting_or_insert(&self, key: &str, value: &str) -> Result<String, ServerError> {
        sqlx::query("INSERT INTO settings (key, value) VALUES ($1, $2) ON CONFLICT (key) DO NOTHING")
            .bind(key)
            .bind(value)
            .execute(&self.pool)
            .await
            .map_err(db_error("writing settings"))?;
        Ok(self.setting(key).await?.unwrap_or_else(|| value.to_owned()))
    }

    /// Every book, in id order, with its stored embedding.
    pub async fn books(&self) -> Result<Vec<(Book, Option<Vec<f32>>)>, ServerError> {
        let rows =
            sqlx::query("SELECT id, title, author, year, subject, description, embedding FROM books ORDER BY id")
                .fetch_all(&self.pool)
                .await
                .map_err(db_error("reading books"))?;
        rows.iter()
            .map(|row| {
                let book = Book {
                    id: row.try_get(0)?,
                    title: row.try_get(1)?,
                    author: row.try_get(2)?,
                    year: row.try_get::<i64, _>(3)? as i32,
                    subject: row.try_get(4)?,
                    description: row.try_get(5)?,
                };
                let blob: Option<Vec<u8>> = row.try_get(6)?;
                let embedding = blob
                    .filter(|b| b.len() == 4 * ferrobot_books::DIM)
                    .map(|b| b.chunks_exact(4).map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]])).collect());
                Ok((book, embedding))
            })
            .collect::<Result<_, sqlx::Error>>()
            .map_err(db_error("reading books"))
    }

    /// Stores books in one transaction: a new id is added; an id already stored is replaced
    /// (its embedding cleared) when `replace`, else the whole call fails and stores nothing.
    /// Returns (added, replaced).
    pub async fn put_books(&self, books: &[Book], replace: bool) -> Result<(usize, usize), ServerError> {
        let mut tx = self.pool.begin().await.map_err(db_error("storing books"))?;
        let (mut added, mut replaced) = (0, 0);
        for book in books {
            let exists: i64 = sqlx::query("SELECT COUNT(*) FROM books WHERE id = $1")
                .bind(&book.id)
                .fetch_one(&mut *tx)
                .await
                .and_then(|row| row.try_get(0))
                .map_err(db_error("storing books"))?;
            if exists > 0 && !replace {
                return Err(ServerError::Conflict(format!("a book `{}` is already stored", book.id)));
            }
            let sql = if exists > 0 {
                replaced += 1;
                "UPDATE books SET title = $2, author = $3, year = $4, subject = $5, description = $6, embedding = NULL, updated_at = $7 WHERE id = $1"
            } else {
                added += 1;
                "INSERT INTO books (id, title, author, year, subject, description, updated_at) VALUES ($1, $2, $3, $4, $5, $6, $7)"
            };
            sqlx::query(sql)
                .bind(&book.id)
                .bind(&book.title)
                .bind(&book.author)
                .bind(i64::from(book.year))
                .bind(&book.subject)
                .bind(&book.description)
                .bind(now_rfc3339())
                .execute(&mut *tx)
                .await
                .map_err(db_error("storing books"))?;
        }
        tx.commit().await.map_err(db_error("storing books"))?;
        Ok((added, replaced))
    }

    /// Removes a book; whether it was there.
    pub async fn delete_book(&self, id: &str) -> Result<bool, ServerError> {
        let done = sqlx::query("DELETE FROM books WHERE id = $1")
            .bind(id)
            .execute(&self.pool)
            .await
            .map_err(db_error("deleting a book"))?;
        Ok(done.rows_affected() > 0)
    }

    /// Stores books' embeddings (id, 384 values), for books not edited since they were read.
    pub async fn store_embeddings(&self, embeddings: &[(String, Vec<f32>)]) -> Result<(), ServerError> {
        let mut tx = self.pool.begin().await.map_err(db_error("storing embeddings"))?;
        for (id, embedding) in embeddings {
            let blob: Vec<u8> = embedding.iter().flat_map(|v| v.to_le_bytes()).collect();
            sqlx::query("UPDATE books SET embedding = $2 WHERE id = $1")
                .bind(id)
                .bind(blob)
                .execute(&mut *tx)
                .await
                .map_err(db_error("storing embeddings"))?;
        }
        tx.commit().await.map_err(db_error("storing embeddings"))
    }

    /// Stores a new queued task; it is committed when this returns.
    pub async fn insert_task(
        &self,
        command: &str,
        spec: Option<&serde_json::Value>,
        rerun_of: Option<i64>,
    ) -> Result<Task, ServerError> {
        let spec_text = spec.map(serde_json::Value::to_string);
        let sql = format!(
            "INSERT INTO tasks (command, spec, status, created_at, rerun_of) VALUES ($1, $2, 'queued', $3, $4) RETURNING {TASK_COLUMNS}"
        );
        let row = sqlx::query(&sql)
            .bind(command)
            .bind(spec_text)
            .bind(now_rfc3339())
            .bind(rerun_of)
            .fetch_one(&self.pool)
            .await
            .map_err(db_error("storing a task"))?;
        task_from_row(&row, false)
    }

    /// One task, with its report when `with_report`.
    pub async fn task(&self, id: i64, with_report: bool) -> Result<Option<Task>, ServerError> {
        let sql = format!("SELECT {TASK_COLUMNS}, report FROM tasks WHERE id = $1");
        let row = sqlx::query(&sql).bind(id).fetch_optional(&self.pool).await.map_err(db_error("reading a task"))?;
        row.map(|row| task_from_row(&row, with_report)).transpose()
    }

    /// A page of tasks, newest first, and how many match in all.
    pub async fn list_tasks(
        &self,
        status: Option<TaskStatus>,
        limit: i64,
        offset: i64,
    ) -> Result<(Vec<Task>, i64), ServerError> {
        let (rows, total) = match status {
            Some(status) => {
                let sql =
                    format!("SELECT {TASK_COLUMNS} FROM tasks WHERE status = $1 ORDER BY id DESC LIMIT $2 OFFSET $3");
                let rows = sqlx::query(&sql).bind(status.as_str()).bind(limit).bind(offset).fetch_all(&self.pool);
                let total = sqlx::query("SELECT COUNT(*) FROM tasks WHERE status = $1")
                    .bind(status.as_str())
                    .fetch_one(&self.pool);
                let rows = rows.await.map_err(db_error("listing tasks"))?;
                (rows, total.await.map_err(db_error("counting tasks"))?)
            }
            None => {
                let sql = format!("SELECT {TASK_COLUMNS} FROM tasks ORDER BY id DESC LIMIT $1 OFFSET $2");
                let rows = sqlx::query(&sql).bind(limit).bind(offset).fetch_all(&self.pool);
                let rows = rows.await.map_err(db_error("listing tasks"))?;
                let total = sqlx::query("SELECT COUNT(*) FROM tasks").fetch_one(&self.pool);
                (rows, total.await.map_err(db_error("counting tasks"))?)
            }
        };
        let total: i64 = total.try_get(0).map_err(db_error("counting tasks"))?;
        let tasks = rows.iter().map(|row| task_from_row(row, false)).collect::<Result<_, _>>()?;
        Ok((tasks, total))
    }

    /// How many tasks have each status (every status present, zeros included).
    pub async fn counts_by_status(&self) -> Result<Vec<(TaskStatus, i64)>, ServerError> {
        let rows = sqlx::query("SELECT status, COUNT(*) FROM tasks GROUP BY status")
            .fetch_all(&self.pool)
            .await
            .map_err(db_error("counting tasks"))?;
        let mut counts: Vec<(TaskStatus, i64)> = TaskStatus::ALL.iter().map(|&s| (s, 0)).collect();
        for row in rows {
            let status: String = row.try_get(0).map_err(db_error("counting tasks"))?;
            let count: i64 = row.try_get(1).map_err(db_error("counting tasks"))?;
            if let Some(slot) = counts.iter_mut().find(|(s, _)| s.as_str() == status) {
                slot.1 = count;
            }
        }
        Ok(counts)
    }

    /// The latest `limit` tasks that ran to an end (succeeded or failed), newest first.
    pub async fn recent_finished(&self, limit: i64) -> Result<Vec<FinishedTask>, ServerError> {
        let rows = sqlx::query(
            "SELECT id, sim_time_s, status, finished_at FROM tasks WHERE status IN ('succeeded', 'failed') ORDER BY id DESC LIMIT $1",
        )
        .bind(limit)
        .fetch_all(&self.pool)
        .await
        .map_err(db_error("reading finished tasks"))?;
        rows.iter()
            .map(|row| {
                let status: String = row.try_get(2)?;
                Ok(FinishedTask {
                    id: row.try_get(0)?,
                    sim_time_s: row.try_get(1)?,
                    success: status == "succeeded",
                    finished_at: row.try_get(3)?,
                })
            })
            .collect::<Result<_, sqlx::Error>>()
            .map_err(db_error("reading finished tasks"))
    }

    /// Takes the oldest queued task: marks it running and returns it. `None` when the queue is empty.
    pub async fn claim_next(&self) -> Result<Option<Task>, ServerError> {
        // One statement, so a concurrent cancel (`… WHERE status = 'queued'`) either wins before
        // the claim or finds the task running; a task is never both.
        let sql = format!(
            "UPDATE tasks SET status = 'running', started_at = $1 WHERE id = \
             (SELECT id FROM tasks WHERE status = 'queued' ORDER BY id LIMIT 1) AND status = 'queued' RETURNING {TASK_COLUMNS}"
        );
        let row = sqlx::query(&sql)
            .bind(now_rfc3339())
            .fetch_optional(&self.pool)
            .await
            .map_err(db_error("claiming a task"))?;
        row.map(|row| task_from_row(&row, false)).transpose()
    }

    /// The oldest queued tasks whose id is above `after`, at most `limit`, oldest first; nothing
    /// changes (a fleet's dispatcher looks at the head of the queue before it picks).
    pub async fn queued_after(&self, after: i64, limit: i64) -> Result<Vec<Task>, ServerError> {
        let sql = format!("SELECT {TASK_COLUMNS} FROM tasks WHERE status = 'queued' AND id > $1 ORDER BY id LIMIT $2");
        let rows = sqlx::query(&sql)
            .bind(after)
            .bind(limit)
            .fetch_all(&self.pool)
            .await
            .map_err(db_error("reading the queue"))?;
        rows.iter().map(|row| task_from_row(row, false)).collect()
    }

    /// Claims queued task `id` (it becomes `running`). `None` when it is not queued any more (a
    /// cancel won); as with [`Db::claim_next`], a task is never both.
    pub async fn claim(&self, id: i64) -> Result<Option<Task>, ServerError> {
        let sql = format!(
            "UPDATE tasks SET status = 'running', started_at = $1 WHERE id = $2 AND status = 'queued' RETURNING {TASK_COLUMNS}"
        );
        let row = sqlx::query(&sql)
            .bind(now_rfc3339())
            .bind(id)
            .fetch_optional(&self.pool)
            .await
            .map_err(db_error("claiming a task"))?;
        row.map(|row| task_from_row(&row, false)).transpose()
    }

    /// Writes a finished run back. Only a `running` row is updated.
    pub async fn finish(&self, id: i64, outcome: &Outcome) -> Result<Option<Task>, ServerError> {
        let sql = format!(
            "UPDATE tasks SET status = $1, failure_reason = $2, finished_at = $3, sim_time_s = $4, retries = $5, report = $6 \
             WHERE id = $7 AND status = 'running' RETURNING {TASK_COLUMNS}"
        );
        let row = sqlx::query(&sql)
            .bind(outcome.status.as_str())
            .bind(outcome.failure_reason.clone())
            .bind(now_rfc3339())
            .bind(outcome.sim_time_s)
            .bind(outcome.retries)
            .bind(outcome.report.clone())
            .bind(id)
            .fetch_optional(&self.pool)
            .await
            .map_err(db_error("storing a result"))?;
        row.map(|row| task_from_row(&row, false)).transpose()
    }

    /// Cancels a queued task at once. `None` when it was not queued (any more).
    pub async fn cancel_queued(&self, id: i64) -> Result<Option<Task>, ServerError> {
        let sql = format!(
            "UPDATE tasks SET status = 'cancelled', failure_reason = 'cancelled before it ran', finished_at = $1 \
             WHERE id = $2 AND status = 'queued' RETURNING {TASK_COLUMNS}"
        );
        let row = sqlx::query(&sql)
            .bind(now_rfc3339())
            .bind(id)
            .fetch_optional(&self.pool)
            .await
            .map_err(db_error("cancelling a task"))?;
        row.map(|row| task_from_row(&row, false)).transpose()
    }

    /// At start: every task left `running` by a previous process becomes `interrupted`; with
    /// [`InterruptPolicy::Requeue`] a queued copy of each is added in the same transaction.
    /// Returns (interrupted ids, requeued copies).
    pub async fn recover_interrupted(&self, policy: InterruptPolicy) -> Result<(Vec<i64>, Vec<Task>), ServerError> {
        self.mark_interrupted(None, policy, "interrupted: the server stopped while the task was running").await
    }

    /// At a graceful shutdown: the task this process was running (if it is still `running`)
    /// becomes `interrupted` at once, and is re-queued by `policy`, exactly as the next start
    /// would have done. Returns (interrupted ids, requeued copies).
    pub async fn interrupt_on_shutdown(
        &self,
        id: i64,
        policy: InterruptPolicy,
    ) -> Result<(Vec<i64>, Vec<Task>), ServerError> {
        self.mark_interrupted(Some(id), policy, "interrupted: the server was shut down while the task was running")
            .await
    }

    /// Marks `running` tasks (all, or the one `only` names) interrupted with `reason`, and
    /// queues a copy of each under [`InterruptPolicy::Requeue`], in one transaction.
    async fn mark_interrupted(
        &self,
        only: Option<i64>,
        policy: InterruptPolicy,
        reason: &str,
    ) -> Result<(Vec<i64>, Vec<Task>), ServerError> {
        let mut tx = self.pool.begin().await.map_err(db_error("starting recovery"))?;
        let now = now_rfc3339();
        let (first, last) = only.map_or((1, i64::MAX), |id| (id, id));
        let rows = sqlx::query(
            "UPDATE tasks SET status = 'interrupted', finished_at = $1, failure_reason = $2 \
             WHERE status = 'running' AND id BETWEEN $3 AND $4 RETURNING id, command, spec",
        )
        .bind(&now)
        .bind(reason)
        .bind(first)
        .bind(last)
        .fetch_all(&mut *tx)
        .await
        .map_err(db_error("marking interrupted tasks"))?;
        let mut interrupted = Vec::new();
        let mut copies = Vec::new();
        let mut old: Vec<(i64, String, Option<String>)> = rows
            .iter()
            .map(|row| Ok((row.try_get(0)?, row.try_get(1)?, row.try_get(2)?)))
            .collect::<Result<_, sqlx::Error>>()
            .map_err(db_error("marking interrupted tasks"))?;
        old.sort_by_key(|(id, _, _)| *id);
        for (id, command, spec) in old {
            interrupted.push(id);
            if policy == InterruptPolicy::Requeue {
                let sql = format!(
                    "INSERT INTO tasks (command, spec, status, created_at, rerun_of) VALUES ($1, $2, 'queued', $3, $4) RETURNING {TASK_COLUMNS}"
                );
                let row = sqlx::query(&sql)
                    .bind(command)
                    .bind(spec)
                    .bind(&now)
                    .bind(id)
                    .fetch_one(&mut *tx)
                    .await
                    .map_err(db_error("re-queueing an interrupted task"))?;
                copies.push(task_from_row(&row, false)?);
            }
        }
        tx.commit().await.map_err(db_error("committing recovery"))?;
        Ok((interrupted, copies))
    }
}

fn task_from_row(row: &AnyRow, with_report: bool) -> Result<Task, ServerError> {
    let read = || -> Result<Task, sqlx::Error> {
        let status: String = row.try_get("status")?;
        let spec: Option<String> = row.try_get("spec")?;
        let report: Option<String> = if with_report { row.try_get("report")? } else { None };
        Ok(Task {
            id: row.try_get("id")?,
            command: row.try_get("command")?,
            spec: spec.and_then(|text| serde_json::from_str(&text).ok()),
            status: status.parse().map_err(|e: String| sqlx::Error::Decode(e.into()))?,
            failure_reason: row.try_get("failure_reason")?,
            created_at: row.try_get("created_at")?,
            started_at: row.try_get("started_at")?,
            finished_at: row.try_get("finished_at")?,
            sim_time_s: row.try_get("sim_time_s")?,
            retries: row.try_get("retries")?,
            rerun_of: row.try_get("rerun_of")?,
            report: report.and_then(|text| serde_json::from_str(&text).ok()),
        })
    };
    read().map_err(db_error("decoding a task"))
}
