//! ferrobot-books' integration tests: the encoder against sentence-transformers' own outputs,
//! the catalogue's files and errors, and search.

use std::path::Path;

use ferrobot_books::eval::{self, Split};
use ferrobot_books::{BookIndex, BooksError, Catalogue, Mode, SentenceModel, model_or_skip};

#[derive(serde::Deserialize)]
struct Golden {
    max_seq_length: usize,
    cases: Vec<Case>,
}

#[derive(serde::Deserialize)]
struct Case {
    text: String,
    ids: Vec<u32>,
    embedding: Vec<f32>,
}

fn golden() -> Golden {
    serde_json::from_str(include_str!("data/minilm_golden.json")).unwrap()
}

fn model() -> Option<std::sync::Arc<SentenceModel>> {
    model_or_skip().unwrap()
}

#[test]
fn tokens_match_the_reference_tokenizer_on_every_sentence() {
    let Some(model) = model() else { return };
    let golden = golden();
    assert_eq!(golden.max_seq_length, ferrobot_books::MAX_TOKENS);
    for case in &golden.cases {
        assert_eq!(model.token_ids(&case.text), case.ids, "{:?}", case.text);
    }
}

#[test]
fn embeddings_match_sentence_transformers_to_cosine_0_9999() {
    let Some(model) = model() else { return };
    let mut worst = 1.0f64;
    for case in golden().cases {
        let ours = model.embed(&case.text);
        let dot: f64 = ours.iter().zip(&case.embedding).map(|(a, b)| (a * b) as f64).sum();
        let norm: f64 = case.embedding.iter().map(|v| (v * v) as f64).sum::<f64>().sqrt();
        let cosine = dot / norm;
        assert!(cosine >= 0.9999, "{:?}: cosine {cosine}", case.text);
        worst = worst.min(cosine);
    }
    eprintln!("worst cosine {worst:.7}");
}

#[test]
fn same_text_gives_the_same_bytes_and_the_batch_matches_one_at_a_time() {
    let Some(model) = model() else { return };
    let texts: Vec<String> = ["Dune", "the book about swarms", "a cookbook"].map(String::from).to_vec();
    let batch = model.embed_all(&texts);
    for (t, e) in texts.iter().zip(&batch) {
        assert_eq!(&model.embed(t), e);
    }
}

/// The shipped embeddings are the bundled catalogue's (its hash) and this encoder's: a sample
/// of books embedded again agrees to 1e-5 in cosine (matrix kernels differ between CPUs in the
/// last bits, so not byte for byte).
#[test]
fn the_shipped_embeddings_are_this_encoders_on_the_bundled_catalogue() {
    let shipped = ferrobot_books::read_embeddings_file(ferrobot_books::CATALOGUE_EMBEDDINGS, ferrobot_books::CATALOGUE_CSV)
        .expect("crates/books/data/catalogue.embeddings is stale: run `ferrobot books embed --out crates/books/data/catalogue.embeddings`");
    let catalogue = Catalogue::bundled().unwrap();
    assert_eq!(shipped.len(), catalogue.len());
    assert!(ferrobot_books::read_embeddings_file(ferrobot_books::CATALOGUE_EMBEDDINGS, "id,title\n").is_none());
    let Some(model) = model() else { return };
    for i in (0..catalogue.len()).step_by(40) {
        let again = model.embed(&catalogue.books()[i].embedding_text());
        let cosine: f32 = again.iter().zip(&shipped[i]).map(|(a, b)| a * b).sum();
        assert!(cosine > 0.99999, "book {i}: cosine {cosine}");
    }
}

#[test]
fn the_bundled_catalogue_has_300_books_and_survives_csv_and_json_round_trips() {
    let catalogue = Catalogue::bundled().unwrap();
    assert!(catalogue.len() >= 300, "{} books", catalogue.len());
    let again = Catalogue::from_csv(&catalogue.to_csv(), Path::new("again.csv")).unwrap();
    assert_eq!(again, catalogue);
    let json = serde_json::to_string_pretty(catalogue.books()).unwrap();
    assert_eq!(Catalogue::from_json(&json, Path::new("again.json")).unwrap(), catalogue);
    for title in ["Swarm Intelligence", "Probabilistic Robotics", "Planning Algorithms", "Modern Robotics", "Dune"] {
        assert!(catalogue.books().iter().any(|b| b.main_title() == title), "{title}");
    }
}

fn error(result: ferrobot_books::Result<Catalogue>) -> String {
    result.unwrap_err().to_string()
}

#[test]
fn catalogue_errors_name_the_file_line_and_field() {
    let p = Path::new("shelf.csv");
    let header = "id,title,author,year,subject,description\n";
    assert_eq!(
        error(Catalogue::from_csv(&format!("{header}b1,A,B,1999,s,d\nb1,C,D,2000,s,d\n"), p)),
        "shelf.csv:3: `id` `b1` is already in the catalogue"
    );
    assert_eq!(
        error(Catalogue::from_csv(&format!("{header}b1,A,B,nineteen,s,d\n"), p)),
        "shelf.csv:2: `year` `nineteen` is not a whole number"
    );
    assert_eq!(
        error(Catalogue::from_csv(&format!("{header}b1,\"A\nlong\",B,1999,s,\n"), p)),
        "shelf.csv:2: `description` is empty"
    );
    assert_eq!(
        error(Catalogue::from_csv("id,title,writer\n", p)),
        "shelf.csv:1: unknown column `writer` (the columns are id, title, author, year, subject, description)"
    );
    assert_eq!(error(Catalogue::from_csv(&format!("{header}b1,A,B\n"), p)), "shelf.csv:2: 3 fields, the header has 6");
    let json = "[\n  {\"id\": \"b1\", \"title\": \"A\", \"author\": \"B\", \"year\": 1, \"subject\": \"s\", \"description\": \"d\"},\n  {\"id\": \"b 2\", \"title\": \"A\", \"author\": \"B\", \"year\": 1, \"subject\": \"s\", \"description\": \"d\"}\n]";
    assert_eq!(
        error(Catalogue::from_json(json, Path::new("shelf.json"))),
        "shelf.json:3: book [1]: `id` `b 2` must be 1–64 letters, digits, `-` or `_`"
    );
    let unknown = "[{\"id\": \"b1\", \"name\": \"A\"}]";
    assert!(error(Catalogue::from_json(unknown, Path::new("shelf.json"))).starts_with("shelf.json:1: unknown field `name`"));
    assert!(matches!(Catalogue::load(Path::new("/nonexistent/shelf.csv")), Err(BooksError::Io { .. })));
}

#[test]
fn keyword_search_finds_an_author_and_lists_only_books_that_match() {
    let index = BookIndex::keyword_only(Catalogue::bundled().unwrap());
    let hits = index.search("Asimov", None, Mode::Keyword, 50).unwrap();
    assert!(hits.len() >= 3);
    assert!(hits.iter().all(|h| h.book.author.contains("Asimov") && h.bm25 > 0.0));
    assert!(index.search("zzzqqq", None, Mode::Keyword, 5).unwrap().is_empty());
    assert_eq!(
        index.search("swarms", None, Mode::Hybrid, 5).unwrap_err().to_string(),
        "hybrid search needs the books' embeddings (the sentence model has not run)"
    );
}

#[test]
fn the_query_set_is_labelled_with_books_of_the_catalogue_and_splits_four_to_one() {
    let catalogue = Catalogue::bundled().unwrap();
    let queries = eval::load_queries(eval::QUERIES_CSV, Path::new("queries.csv"), &catalogue).unwrap();
    assert!(queries.len() >= 150, "{} queries", queries.len());
    let holdout = queries.iter().filter(|q| Split::Holdout.holds(q)).count();
    assert_eq!(holdout, queries.len() / 5);
    let bad = "id,query,relevant,kind\nq1,swarms,b999,subject\n";
    assert_eq!(
        eval::load_queries(bad, Path::new("q.csv"), &catalogue).unwrap_err().to_string(),
        "q.csv:2: `relevant`: no book `b999` in the catalogue"
    );
}

/// The development split only: the held-out fifth is scored by `ferrobot bench book-search
/// --split holdout`, looked at once at the end.
#[test]
fn hybrid_search_finds_the_development_queries_books() {
    let Some(model) = model() else { return };
    let catalogue = Catalogue::bundled().unwrap();
    let queries = eval::load_queries(eval::QUERIES_CSV, Path::new("queries.csv"), &catalogue).unwrap();
    let index = BookIndex::bundled(Some(&model)).unwrap();
    assert_eq!(index.catalogue(), &catalogue);
    let report = eval::evaluate(&index, Some(&model), &queries, Split::Dev).unwrap();
    let score = |m: Mode| report.modes.iter().find(|s| s.mode == m).unwrap();
    let (hybrid, keyword) = (score(Mode::Hybrid), score(Mode::Keyword));
    eprintln!(
        "dev recall@1: embedding {:.3}, keyword {:.3}, hybrid {:.3}",
        score(Mode::Embedding).recall_at_1,
        keyword.recall_at_1,
        hybrid.recall_at_1
    );
    let index_again = BookIndex::bundled(Some(&model)).unwrap();
    assert!(index_again.has_embeddings());
    // Measured on this split when the search was built: embedding 0.750, keyword 0.919, hybrid
    // 0.912 at rank 1; 0.938, 0.963, 0.975 in the first five.
    assert!(hybrid.recall_at_1 >= 0.9, "hybrid recall@1 {}", hybrid.recall_at_1);
    assert!(hybrid.recall_at_5 >= 0.95, "hybrid recall@5 {}", hybrid.recall_at_5);
    let embedding = score(Mode::Embedding);
    assert!(hybrid.mrr > keyword.mrr && hybrid.mrr > embedding.mrr, "fusion must beat each ranking alone (MRR)");
}
