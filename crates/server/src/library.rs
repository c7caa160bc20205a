//! The server's library: the catalogue in its database (seeded once from the bundled 320 books
//! with their shipped embeddings) and the index searches run on. The routes are `books_api.rs`.
//!
//! The sentence model loads on a thread of its own after the server starts; books it has not
//! embedded yet are embedded there and stored, so a restart reads them back. Until it is ready
//! (or where it is not installed) searches answer by keyword and say so.

use std::collections::HashMap;
use std::sync::{Arc, Mutex, OnceLock, RwLock};

use ferrobot_books::{Book, BookIndex, Catalogue, SentenceModel};

use crate::db::Db;
use crate::error::ServerError;

/// The setting that records that the bundled catalogue was stored once (a library emptied on
/// purpose stays empty).
const SEEDED_KEY: &str = "books_seeded";
/// Query embeddings kept (load tests and dashboards repeat queries).
const QUERY_CACHE: usize = 1024;

/// The server's library: the index searched now and the model once it has loaded.
pub(crate) struct Library {
    index: RwLock<Arc<BookIndex>>,
    model: OnceLock<Arc<SentenceModel>>,
    /// Why searches are by keyword only, while they are (empty once the model serves).
    model_status: Mutex<String>,
    queries: Mutex<HashMap<String, Arc<Vec<f32>>>>,
}

fn index_of(rows: Vec<(Book, Option<Vec<f32>>)>) -> Result<(Arc<BookIndex>, Vec<Book>), ServerError> {
    let missing: Vec<Book> = rows.iter().filter(|(_, e)| e.is_none()).map(|(b, _)| b.clone()).collect();
    let all_embedded = missing.is_empty() && !rows.is_empty();
    let (books, embeddings): (Vec<Book>, Vec<Option<Vec<f32>>>) = rows.into_iter().unzip();
    let catalogue = Catalogue::new(books).map_err(|e| ServerError::World(format!("stored books: {e}")))?;
    let index = if all_embedded {
        BookIndex::with_embeddings(catalogue, embeddings.into_iter().flatten().collect())
            .map_err(|e| ServerError::World(format!("stored embeddings: {e}")))?
    } else {
        BookIndex::keyword_only(catalogue)
    };
    Ok((Arc::new(index), missing))
}

impl Library {
    /// Seeds the database with the bundled catalogue the first time, and reads the books.
    pub(crate) async fn open(db: &Db) -> Result<Library, ServerError> {
        if db.setting(SEEDED_KEY).await?.is_none() {
            let bundled = Catalogue::bundled().map_err(|e| ServerError::World(e.to_string()))?;
            if db.books().await?.is_empty() {
                db.put_books(bundled.books(), false).await?;
                // The shipped embeddings of the bundled books, so nothing waits for the model.
                if let Some(embeddings) = ferrobot_books::read_embeddings_file(
                    ferrobot_books::CATALOGUE_EMBEDDINGS,
                    ferrobot_books::CATALOGUE_CSV,
                ) {
                    let ids = bundled.books().iter().map(|b| b.id.clone());
                    db.store_embeddings(&ids.zip(embeddings).collect::<Vec<_>>()).await?;
                }
            }
            db.setting_or_insert(SEEDED_KEY, "bundled").await?;
        }
        let (index, _) = index_of(db.books().await?)?;
        Ok(Library {
            index: RwLock::new(index),
            model: OnceLock::new(),
            model_status: Mutex::new("the sentence model is loading".into()),
            queries: Mutex::new(HashMap::new()),
        })
    }

    /// The index searches run on now.
    pub(crate) fn index(&self) -> Arc<BookIndex> {
        self.index.read().unwrap_or_else(|e| e.into_inner()).clone()
    }

    /// Reads the books again after a change, embedding the new ones when the model is loaded.
    pub(crate) async fn reload(&self, db: &Db) -> Result<(), ServerError> {
        let mut rows = db.books().await?;
        if let Some(model) = self.model.get().cloned() {
            let missing: Vec<(usize, String)> = rows
                .iter()
                .enumerate()
                .filter(|(_, (_, e))| e.is_none())
                .map(|(i, (b, _))| (i, b.embedding_text()))
                .collect();
            if !missing.is_empty() {
                let texts: Vec<String> = missing.iter().map(|(_, t)| t.clone()).collect();
                let embedded = tokio::task::spawn_blocking(move || model.embed_all(&texts))
                    .await
                    .map_err(|e| ServerError::Worker(format!("embedding books: {e}")))?;
                let stored: Vec<(String, Vec<f32>)> =
                    missing.iter().zip(&embedded).map(|((i, _), e)| (rows[*i].0.id.clone(), e.clone())).collect();
                db.store_embeddings(&stored).await?;
                for ((i, _), e) in missing.iter().zip(embedded) {
                    rows[*i].1 = Some(e);
                }
            }
        }
        let (index, _) = index_of(rows)?;
        *self.index.write().unwrap_or_else(|e| e.into_inner()) = index;
        Ok(())
    }

    /// Loads the model on a thread of its own, embeds what is not embedded, and switches
    /// searches to meaning and keyword. Weak: a server shut down meanwhile is not kept alive.
    pub(crate) fn load_model_in_background(library: &Arc<Library>, db: Db) {
        let runtime = tokio::runtime::Handle::current();
        let weak = Arc::downgrade(library);
        let started = std::thread::Builder::new().name("ferrobot-books".into()).spawn(move || {
            let loaded = SentenceModel::shared();
            let Some(library) = weak.upgrade() else { return };
            let status = match loaded {
                Ok(model) => {
                    let _ = library.model.set(model);
                    match runtime.block_on(library.reload(&db)) {
                        Ok(()) => String::new(),
                        Err(e) => format!("embedding the catalogue failed: {e}"),
                    }
                }
                Err(e) => format!("{e}; searching by keyword only"),
            };
            if !status.is_empty() {
                eprintln!("ferrobot-server: books: {status}");
            }
            *library.model_status.lock().unwrap_or_else(|e| e.into_inner()) = status;
        });
        if let Err(e) = started {
            eprintln!("ferrobot-server: books: the OS refused the model's thread: {e}; searching by keyword only");
        }
    }

    /// The model, once it serves (the index has every book's embedding).
    pub(crate) fn model(&self) -> Option<Arc<SentenceModel>> {
        self.model.get().cloned()
    }

    /// Why searches are by keyword only now.
    pub(crate) fn keyword_only_because(&self) -> String {
        self.model_status.lock().unwrap_or_else(|e| e.into_inner()).clone()
    }

    /// The query's embedding, from a small cache.
    pub(crate) fn query_embedding(&self, model: &SentenceModel, q: &str) -> Arc<Vec<f32>> {
        if let Some(e) = self.queries.lock().unwrap_or_else(|e| e.into_inner()).get(q) {
            return e.clone();
        }
        let e = Arc::new(model.embed(q));
        let mut cache = self.queries.lock().unwrap_or_else(|e| e.into_inner());
        if cache.len() >= QUERY_CACHE {
            cache.clear();
        }
        cache.insert(q.to_owned(), e.clone());
        e
    }
}
