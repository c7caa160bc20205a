//! The library at the API (issue 23): the bundled catalogue seeded into the database with its
//! embeddings, searched by meaning and keyword, edited over HTTP, on SQLite and PostgreSQL.

use std::time::{Duration, Instant};

use axum::http::StatusCode;
use serde_json::Value;

use crate::common::{TOKEN, backends, call, config, get, post, session_server};

/// Searches until the model serves (it loads on its own thread after the start); `None` when it
/// is not installed here (then the answer says keyword only, and why).
async fn hybrid_search(app: &axum::Router, q: &str) -> Option<Value> {
    let uri = format!("/api/v1/books?q={}&k=5", q.replace(' ', "%20"));
    let start = Instant::now();
    loop {
        let (status, body) = get(app, &uri).await;
        assert_eq!(status, StatusCode::OK, "{body}");
        if body["mode"] == "hybrid" {
            return Some(body);
        }
        let note = body["note"].as_str().unwrap_or_default().to_owned();
        if note.contains("not installed") {
            assert!(ferrobot_books::model_or_skip().unwrap().is_none(), "the model is installed, yet: {note}");
            return None;
        }
        assert!(start.elapsed() < Duration::from_secs(60), "the model never served: {note}");
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
}

fn ids(body: &Value) -> Vec<String> {
    body["hits"].as_array().unwrap().iter().map(|h| h["book"]["id"].as_str().unwrap().to_owned()).collect()
}

#[tokio::test]
async fn the_library_is_seeded_searched_by_meaning_and_edited_over_http() {
    for url in backends().await {
        let server = session_server(config(&url, 50.0)).await;
        let app = server.router();
        let (status, all) = get(&app, "/api/v1/books").await;
        assert_eq!(status, StatusCode::OK);
        assert_eq!(all["books"].as_array().unwrap().len(), 320, "{url}: the bundled catalogue, seeded");
        // Keyword search needs no model.
        let (_, by_author) = get(&app, "/api/v1/books?q=asimov&mode=keyword&k=10").await;
        let hits = by_author["hits"].as_array().unwrap();
        assert!(hits.len() >= 3 && hits.iter().all(|h| h["book"]["author"] == "Isaac Asimov"), "{by_author}");
        if let Some(flock) = hybrid_search(&app, "the book about robots that flock").await {
            let found = ids(&flock);
            assert!(found.iter().any(|id| ["b100", "b102", "b111", "b112"].contains(&id.as_str())), "{url}: {found:?}");
        }
        // Add one, read it, refuse it twice, replace it, remove it.
        let book = r#"{"id": "x1", "title": "The Hitchhiker's Guide to the Galaxy", "author": "Douglas Adams", "year": 1979, "subject": "science fiction", "description": "A comic novel: Earth is demolished for a bypass and a hapless Englishman hitchhikes across the galaxy."}"#;
        let (status, added) = post(&app, "/api/v1/books", &format!(r#"{{"books": [{book}]}}"#)).await;
        assert_eq!((status, added["added"].as_u64()), (StatusCode::OK, Some(1)), "{added}");
        let (status, again) = post(&app, "/api/v1/books", &format!(r#"{{"books": [{book}]}}"#)).await;
        assert_eq!(status, StatusCode::CONFLICT, "{again}");
        assert_eq!(again["error"]["message"], "a book `x1` is already stored");
        let (_, found) = get(&app, "/api/v1/books?q=hitchhiker%20galaxy&mode=keyword&k=1").await;
        assert_eq!(ids(&found), ["x1"], "{found}");
        let (status, one) = get(&app, "/api/v1/books/x1").await;
        assert_eq!((status, one["author"].as_str()), (StatusCode::OK, Some("Douglas Adams")));
        let (status, wrong) = call(&app, "PUT", "/api/v1/books/x2", Some(TOKEN), Some(book)).await;
        assert_eq!(status, StatusCode::UNPROCESSABLE_ENTITY, "{wrong}");
        assert_eq!(wrong["error"]["message"], "the body's `id` `x1` is not the path's `x2`");
        let edited = book.replace("1979", "1980");
        let (status, _) = call(&app, "PUT", "/api/v1/books/x1", Some(TOKEN), Some(&edited)).await;
        assert_eq!(status, StatusCode::OK);
        assert_eq!(get(&app, "/api/v1/books/x1").await.1["year"], 1980);
        // A CSV import is checked whole: a bad line stores nothing, and says where.
        let csv = "id,title,author,year,subject,description\\nx2,A,B,1999,s,d\\nx3,C,D,later,s,d\\n";
        let (status, bad) = post(&app, "/api/v1/books", &format!(r#"{{"csv": "{csv}"}}"#)).await;
        assert_eq!(status, StatusCode::UNPROCESSABLE_ENTITY, "{bad}");
        assert_eq!(bad["error"]["message"], "csv:3: `year` `later` is not a whole number");
        assert_eq!(get(&app, "/api/v1/books/x2").await.0, StatusCode::NOT_FOUND);
        // Writes need the token; removing is a write.
        assert_eq!(call(&app, "DELETE", "/api/v1/books/x1", None, None).await.0, StatusCode::UNAUTHORIZED);
        assert_eq!(call(&app, "DELETE", "/api/v1/books/x1", Some(TOKEN), None).await.0, StatusCode::NO_CONTENT);
        assert_eq!(get(&app, "/api/v1/books/x1").await.0, StatusCode::NOT_FOUND);
        assert_eq!(call(&app, "DELETE", "/api/v1/books/x1", Some(TOKEN), None).await.0, StatusCode::NOT_FOUND);
        let (status, bad) = get(&app, "/api/v1/books?q=x&mode=fuzzy").await;
        assert_eq!(status, StatusCode::BAD_REQUEST, "{bad}");
        server.shutdown().await;
        // A restart reads the books back and does not seed them again.
        let server = session_server(config(&url, 50.0)).await;
        let (_, all) = get(&server.router(), "/api/v1/books").await;
        assert_eq!(all["books"].as_array().unwrap().len(), 320, "{url}: x1 stays removed, nothing seeded twice");
        server.shutdown().await;
    }
}
