//! The library at the API (the books and their index are `library.rs`):
//!
//! - `GET /api/v1/books?q=…&mode=hybrid|embedding|keyword&k=…`: the best books for a query
//!   (without `q`: every book).
//! - `GET /api/v1/books/{id}`; `POST /api/v1/books` (JSON books or a CSV catalogue; `replace`
//!   overwrites ids already stored); `PUT /api/v1/books/{id}`; `DELETE /api/v1/books/{id}`.

use std::path::Path;

use axum::extract::{Path as UrlPath, Query, State};
use axum::http::StatusCode;
use axum::response::{IntoResponse, Response};
use axum::routing::{self, MethodRouter};
use ferrobot_books::{Book, Catalogue, Mode};
use serde::Deserialize;
use serde_json::{Value, json};

use crate::body::{BodyShape, JsonBody};
use crate::error::ApiError;
use crate::route::{Access, Reply, Route, Verb};
use crate::state::AppState;

/// Most books one search lists.
const MAX_K: usize = 100;

/// The routes of this module, for the API's table.
pub(crate) fn routes() -> Vec<Route<MethodRouter<AppState>>> {
    let book = json!({"type": "object", "additionalProperties": false,
        "required": ["id", "title", "author", "year", "subject", "description"], "properties": {
        "id": {"type": "string", "description": "1–64 of A-Z a-z 0-9 - _"}, "title": {"type": "string"},
        "author": {"type": "string"}, "year": {"type": "integer"}, "subject": {"type": "string"},
        "description": {"type": "string"}}});
    let id = json!({"name": "id", "in": "path", "required": true, "schema": {"type": "string"}});
    vec![
        Route::new(
            Verb::Get,
            "/api/v1/books",
            Access::Read,
            "The library: with `q`, the best books for it by meaning and keyword (hybrid), by embedding or by keyword; without, every book",
            routing::get(search),
        )
        .parameters(vec![
            json!({"name": "q", "in": "query", "schema": {"type": "string"}, "description": "what to look for (\"the book about robots that flock\")"}),
            json!({"name": "mode", "in": "query", "schema": {"enum": ["hybrid", "embedding", "keyword"], "default": "hybrid"}}),
            json!({"name": "k", "in": "query", "schema": {"type": "integer", "minimum": 1, "maximum": MAX_K, "default": 10}}),
        ])
        .reply(200, Reply::Json("the hits, best first (score, cosine, bm25), and the mode used", json!({"type": "object"})))
        .reply(400, Reply::BAD_REQUEST),
        Route::new(
            Verb::Post,
            "/api/v1/books",
            Access::Write,
            "Add books: JSON `books` or a `csv` catalogue (id,title,author,year,subject,description); `replace` overwrites stored ids; all or nothing",
            routing::post(add),
        )
        .body(json!({"type": "object", "additionalProperties": false, "properties": {
            "books": {"type": "array", "items": book}, "csv": {"type": "string"}, "replace": {"type": "boolean"}}}))
        .reply(200, Reply::Json("how many were added and replaced", json!({"type": "object"})))
        .reply(409, Reply::Error("a book id is already stored (and `replace` was not set)"))
        .reply(422, Reply::Error("a book is malformed: the error names the book, line and field")),
        Route::new(Verb::Get, "/api/v1/books/{id}", Access::Read, "One book", routing::get(one))
            .parameters(vec![id.clone()])
            .reply(200, Reply::Json("the book", book.clone()))
            .reply(404, Reply::Error("no such book")),
        Route::new(Verb::Put, "/api/v1/books/{id}", Access::Write, "Replace one book", routing::put(replace))
            .parameters(vec![id.clone()])
            .body(book.clone())
            .reply(200, Reply::Json("the stored book", book))
            .reply(422, Reply::Error("the book is malformed, or its id is not the path's")),
        Route::new(Verb::Delete, "/api/v1/books/{id}", Access::Write, "Remove one book", routing::delete(remove))
            .parameters(vec![id])
            .reply(204, Reply::Empty("removed"))
            .reply(404, Reply::Error("no such book")),
    ]
}

#[derive(Deserialize)]
struct SearchQuery {
    q: Option<String>,
    mode: Option<String>,
    k: Option<usize>,
}

async fn search(State(shared): State<AppState>, Query(query): Query<SearchQuery>) -> Response {
    let library = &shared.library;
    let index = library.index();
    let Some(q) = query.q.filter(|q| !q.trim().is_empty()) else {
        return (StatusCode::OK, axum::Json(json!({"books": index.catalogue().books()}))).into_response();
    };
    if q.chars().count() > crate::body::MAX_COMMAND_CHARS {
        return ApiError::BadRequest(format!("`q` is longer than {} characters", crate::body::MAX_COMMAND_CHARS))
            .into_response();
    }
    let asked: Mode = match query.mode.as_deref().unwrap_or("hybrid").parse() {
        Ok(mode) => mode,
        Err(e) => return ApiError::BadRequest(format!("`mode`: {e}")).into_response(),
    };
    let k = query.k.unwrap_or(10);
    if !(1..=MAX_K).contains(&k) {
        return ApiError::BadRequest(format!("`k` {k} is outside 1–{MAX_K}")).into_response();
    }
    let model = library.model().filter(|_| index.has_embeddings());
    let (mode, note) = match (&model, asked) {
        (None, Mode::Embedding | Mode::Hybrid) => (Mode::Keyword, Some(library.keyword_only_because())),
        _ => (asked, None),
    };
    let hits = tokio::task::spawn_blocking(move || {
        let embedding = match (&model, mode) {
            (Some(m), Mode::Embedding | Mode::Hybrid) => Some(shared.library.query_embedding(m, &q)),
            _ => None,
        };
        index.search(&q, embedding.as_deref().map(Vec::as_slice), mode, k)
    })
    .await;
    match hits {
        Ok(Ok(hits)) => (StatusCode::OK, axum::Json(json!({"mode": mode, "note": note, "hits": hits}))).into_response(),
        Ok(Err(e)) => ApiError::BadRequest(e.to_string()).into_response(),
        Err(e) => ApiError::Internal(format!("search: {e}")).into_response(),
    }
}

async fn one(State(shared): State<AppState>, UrlPath(id): UrlPath<String>) -> Response {
    match shared.library.index().catalogue().get(&id) {
        Some(book) => (StatusCode::OK, axum::Json(book.clone())).into_response(),
        None => ApiError::NotFound(format!("no book `{id}`")).into_response(),
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct AddBody {
    #[serde(default)]
    books: Option<Vec<Value>>,
    #[serde(default)]
    csv: Option<String>,
    #[serde(default)]
    replace: bool,
}

impl BodyShape for AddBody {
    const SHAPE: &'static str = "a JSON object with `books` (an array of books) or `csv` (a catalogue)";
}

impl BodyShape for Book {
    const SHAPE: &'static str = "a book: a JSON object with id, title, author, year, subject and description";
}

fn unprocessable(message: String) -> Response {
    (StatusCode::UNPROCESSABLE_ENTITY, axum::Json(crate::error::error_body("invalid_book", &message))).into_response()
}

async fn add(State(shared): State<AppState>, JsonBody(body): JsonBody<AddBody>) -> Response {
    let catalogue = match (body.books, body.csv) {
        (Some(books), None) => {
            Catalogue::from_json(&Value::Array(books).to_string(), Path::new("books")).map_err(|e| e.to_string())
        }
        (None, Some(csv)) => Catalogue::from_csv(&csv, Path::new("csv")).map_err(|e| e.to_string()),
        _ => Err("give exactly one of `books` and `csv`".to_owned()),
    };
    let catalogue = match catalogue {
        Ok(c) => c,
        Err(message) => return unprocessable(message),
    };
    let (added, replaced) = match shared.db.put_books(catalogue.books(), body.replace).await {
        Ok(counts) => counts,
        Err(e) => return ApiError::from(e).into_response(),
    };
    if let Err(e) = shared.library.reload(&shared.db).await {
        return ApiError::from(e).into_response();
    }
    (StatusCode::OK, axum::Json(json!({"added": added, "replaced": replaced}))).into_response()
}

async fn replace(
    State(shared): State<AppState>,
    UrlPath(id): UrlPath<String>,
    JsonBody(book): JsonBody<Book>,
) -> Response {
    if book.id != id {
        return unprocessable(format!("the body's `id` `{}` is not the path's `{id}`", book.id));
    }
    if let Err(message) = book.check() {
        return unprocessable(message);
    }
    if let Err(e) = shared.db.put_books(std::slice::from_ref(&book), true).await {
        return ApiError::from(e).into_response();
    }
    if let Err(e) = shared.library.reload(&shared.db).await {
        return ApiError::from(e).into_response();
    }
    (StatusCode::OK, axum::Json(book)).into_response()
}

async fn remove(State(shared): State<AppState>, UrlPath(id): UrlPath<String>) -> Response {
    match shared.db.delete_book(&id).await {
        Ok(true) => {}
        Ok(false) => return ApiError::NotFound(format!("no book `{id}`")).into_response(),
        Err(e) => return ApiError::from(e).into_response(),
    }
    if let Err(e) = shared.library.reload(&shared.db).await {
        return ApiError::from(e).into_response();
    }
    StatusCode::NO_CONTENT.into_response()
}
