//! Starting on an SQLite file: a new file is created (unless the URL asks for an existing one),
//! a file that is not a database is refused at once, and a failed start leaves no file behind.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use ferrobot_server::{Server, ServerConfig, SessionExecutor, SessionParser};

use crate::common::{config, session_server};

/// A fresh, empty directory for one test.
fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("ferrobot-server-startup-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// The files in `dir`, sorted.
fn listing(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> =
        std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    names.sort();
    names
}

/// The error a start fails with (`Server` is not `Debug`, so no `expect_err`).
async fn start_error(config: ServerConfig) -> String {
    let factory = SessionExecutor::factory(crate::common::home_robot());
    match Server::start(config, factory, Arc::new(SessionParser::new())).await {
        Ok(server) => {
            server.shutdown().await;
            panic!("the start should have failed");
        }
        Err(error) => error.to_string(),
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_new_sqlite_file_is_created_without_mode_rwc_and_reused_after() {
    let dir = scratch("create");
    let file = dir.join("new.db");
    // As the README writes it: no `?mode=rwc`.
    let url = format!("sqlite://{}", file.display());
    let server = session_server(config(&url, 1e6)).await;
    assert_eq!(server.database_created(), Some(file.as_path()));
    assert!(file.is_file());
    server.shutdown().await;
    let again = session_server(config(&url, 1e6)).await;
    assert_eq!(again.database_created(), None, "the second start opens the file the first made");
    again.shutdown().await;
    let _ = std::fs::remove_dir_all(&dir);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_missing_file_is_not_created_when_the_url_asks_for_an_existing_one() {
    let dir = scratch("modes");
    let file = dir.join("absent.db");
    let shown = file.display();
    let message = start_error(config(&format!("sqlite://{shown}?mode=ro"), 1e6)).await;
    assert_eq!(
        message,
        format!("--db: {shown} does not exist (`mode=ro` opens an existing database and never creates one)")
    );
    let message = start_error(config(&format!("sqlite://{shown}?mode=rw"), 1e6)).await;
    assert_eq!(
        message,
        format!(
            "--db: {shown} does not exist (`mode=rw` opens an existing database; use `mode=rwc` or leave `mode` out to create it)"
        )
    );
    let nested = dir.join("no-such-dir").join("x.db");
    let message = start_error(config(&format!("sqlite://{}", nested.display()), 1e6)).await;
    assert_eq!(
        message,
        format!(
            "--db: cannot create {}: the directory {} does not exist",
            nested.display(),
            dir.join("no-such-dir").display()
        )
    );
    assert!(listing(&dir).is_empty(), "nothing was created: {:?}", listing(&dir));
    let _ = std::fs::remove_dir_all(&dir);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_file_that_is_not_a_database_fails_at_once_and_is_left_as_it_was() {
    let dir = scratch("corrupt");
    // 4 KiB of deterministic noise (xorshift64), and a text file.
    let mut state = 0x9E37_79B9_7F4A_7C15_u64;
    let noise: Vec<u8> = (0..4096)
        .map(|_| {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 24) as u8
        })
        .collect();
    let text = b"# my notes\nthis is not a database\n".to_vec();
    for (name, bytes) in [("noise.db", noise), ("notes.txt", text)] {
        let file = dir.join(name);
        std::fs::write(&file, &bytes).unwrap();
        for url in [format!("sqlite://{}", file.display()), format!("sqlite://{}?mode=rwc", file.display())] {
            // Before the header check this hung for the pool's 10 s timeout, then said "pool timed out".
            let message = start_error(config(&url, 1e6)).await;
            assert_eq!(
                message,
                format!("--db: {} is not a SQLite database (it does not start with the SQLite header)", file.display())
            );
            assert_eq!(std::fs::read(&file).unwrap(), bytes, "{name} is untouched");
        }
    }
    assert_eq!(listing(&dir), ["noise.db", "notes.txt"], "no -wal or -shm files appeared");
    let _ = std::fs::remove_dir_all(&dir);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_failed_start_removes_the_database_file_it_created() {
    let dir = scratch("failed");
    let file = dir.join("tasks.db");
    let url = format!("sqlite://{}", file.display());
    // The database is created and migrated, then the world cannot be built.
    let broken = SessionExecutor::factory(Box::new(|| Err("the scenario has no robot".to_owned())));
    let result = Server::start(config(&url, 1e6), broken, Arc::new(SessionParser::new())).await;
    let message = result.err().map(|e| e.to_string());
    assert_eq!(message.as_deref(), Some("world: the scenario has no robot"));
    assert!(listing(&dir).is_empty(), "no database file is left: {:?}", listing(&dir));
    // A bad setting after the database opened (an empty token) cleans up the same way.
    let mut empty_token = config(&url, 1e6);
    empty_token.token = Some("  ".to_owned());
    assert_eq!(start_error(empty_token).await, "--token: the token is empty");
    assert!(listing(&dir).is_empty(), "{:?}", listing(&dir));
    // A file that existed before the failed start stays.
    session_server(config(&url, 1e6)).await.shutdown().await;
    let broken = SessionExecutor::factory(Box::new(|| Err("the scenario has no robot".to_owned())));
    assert!(Server::start(config(&url, 1e6), broken, Arc::new(SessionParser::new())).await.is_err());
    assert!(file.is_file(), "an existing database is never removed");
    let _ = std::fs::remove_dir_all(&dir);
}
