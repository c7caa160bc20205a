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
    assert!(
        error(Catalogue::from_json(unknown, Path::new("shelf.json"))).starts_with("shelf.json:1: unknown field `name`")
    );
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

// Reading spines (Tesseract 5 is the anchor: skipped without it unless FERROBOT_REQUIRE_TESSERACT=1).

use ferrobot_books::ocr::{SpineReader, Tesseract, character_accuracy, fold, prepare};
use ferrobot_books::spine::{BookSize, Crop, SpineLook, WristCamera, load_faces, photograph};
use ferrobot_books::{ReadingConfig, run_reading_bench};

fn tesseract() -> Option<Tesseract> {
    match Tesseract::locate() {
        Ok(t) => Some(t),
        Err(e) if std::env::var("FERROBOT_REQUIRE_TESSERACT").as_deref() != Ok("1") => {
            eprintln!("skipped: {e}");
            None
        }
        Err(e) => panic!("{e}"),
    }
}

#[test]
fn a_spine_prints_the_main_title_and_the_first_author() {
    let catalogue = Catalogue::bundled().unwrap();
    let b001 = catalogue.get("b001").unwrap();
    assert_eq!(b001.spine_author(), "Sebastian Thrun");
    assert_eq!(b001.spine_text(), "Probabilistic Robotics Sebastian Thrun");
    let b004 = catalogue.get("b004").unwrap();
    assert_eq!(b004.spine_author(), "Bruno Siciliano");
    assert_eq!(b004.spine_text(), "Robotics Bruno Siciliano");
}

#[test]
fn character_accuracy_counts_edits_on_folded_text() {
    assert_eq!(fold("  Ögren's  ROBOTS!"), "ogren s robots");
    assert_eq!(character_accuracy("Modern Robotics", "modern robotics"), 1.0);
    // One substitution in 15 characters.
    assert!((character_accuracy("Modern R0botics", "Modern Robotics") - (1.0 - 1.0 / 15.0)).abs() < 1e-12);
    assert_eq!(character_accuracy("", "Modern Robotics"), 0.0);
    assert_eq!(character_accuracy("a much longer reading than the truth", "ab"), 0.0);
}

#[test]
fn the_reader_snaps_a_misread_spine_to_its_book_and_refuses_garbage() {
    let catalogue = Catalogue::bundled().unwrap();
    let reader = SpineReader::new(&catalogue);
    let (book, d) = reader.resolve(&catalogue, "PROBABI1ISTIC R0BOTICS Sebastan Thrun").unwrap();
    assert_eq!(book.id, "b001");
    assert!(d > 0.0 && d < 0.2, "{d}");
    // The title alone still names it.
    assert_eq!(reader.resolve(&catalogue, "Probabilistic Robotics").unwrap().0.id, "b001");
    assert!(reader.resolve(&catalogue, "xq zzkv 3#").is_none());
    assert!(reader.resolve(&catalogue, "").is_none());
}

#[test]
fn prepare_inverts_light_on_dark_scales_to_100_pixels_and_frames() {
    let mut grey = vec![30u8; 100 * 20];
    for x in 40..60 {
        for y in 5..15 {
            grey[y * 100 + x] = 230;
        }
    }
    let ready = prepare(&Crop { width: 100, height: 20, grey }).unwrap();
    assert_eq!((ready.width, ready.height), (524, 124));
    // The dark cover became light paper, the light print dark ink.
    assert!(ready.at(2, 2) > 200, "{}", ready.at(2, 2));
    assert!(ready.at(12 + 250, 12 + 50) < 50);
    let bad = prepare(&Crop { width: 3, height: 3, grey: vec![0; 4] }).unwrap_err().to_string();
    assert!(bad.contains("3x3") && bad.contains("has 4"), "{bad}");
}

#[test]
fn the_wrist_camera_sees_the_spine_upright_and_the_same_seed_gives_the_same_bytes() {
    let catalogue = Catalogue::bundled().unwrap();
    let (faces, _) = load_faces();
    let book = catalogue.get("b002").unwrap();
    let look = SpineLook {
        face: 0,
        cover: [20, 40, 120],
        ink: [250, 250, 240],
        size: BookSize { thickness: 0.04, height: 0.24, depth: 0.18 },
    };
    let camera = WristCamera { distance_m: (0.3, 0.3), angle_deg: 0.0, noise: 0.0, ..Default::default() };
    let shoot = || photograph(book, &look, &faces, &camera, &mut ferrobot_core::seeded_rng(4)).unwrap().unwrap();
    let crop = shoot();
    // fx = 320 / tan 35° = 457 px: 24 cm at 0.3 m is 366 px long, 4 cm is 61 px across
    // (less the cut's two pixels and a pixel of each anti-aliased edge).
    assert!((355..=368).contains(&crop.width), "{}", crop.width);
    assert!((55..=62).contains(&crop.height), "{}", crop.height);
    assert_eq!(crop, shoot());
    // Turned to read left to right (upright, not mirrored): the widest gap in the print, between
    // the title (the spine's upper 68 %) and the author, lies about two thirds along.
    let (lo, hi) = (*crop.grey.iter().min().unwrap(), *crop.grey.iter().max().unwrap());
    let inked: Vec<bool> = (0..crop.width).map(|x| (0..crop.height).any(|y| crop.at(x, y) > lo / 2 + hi / 2)).collect();
    let (first, last) = (inked.iter().position(|&i| i).unwrap(), inked.iter().rposition(|&i| i).unwrap());
    assert!(first > 4 && last < crop.width as usize - 2, "the print keeps off the ends: {first}..{last}");
    let (mut widest, mut at, mut run) = (0, 0, 0);
    for (x, &ink) in inked.iter().enumerate().take(last + 1).skip(first) {
        run = if ink { 0 } else { run + 1 };
        if run > widest {
            (widest, at) = (run, x + 1 - run / 2);
        }
    }
    let share = at as f64 / f64::from(crop.width);
    assert!((0.6..0.8).contains(&share), "the title/author gap is at {share:.2} of the crop");
    let other =
        photograph(book, &look, &faces, &WristCamera { noise: 2.0, ..camera }, &mut ferrobot_core::seeded_rng(4));
    assert_ne!(other.unwrap().unwrap(), crop);
    let bad = photograph(
        book,
        &look,
        &faces,
        &WristCamera { distance_m: (0.5, 0.3), ..camera },
        &mut ferrobot_core::seeded_rng(4),
    );
    assert!(bad.unwrap_err().to_string().contains("distance"));
}

#[test]
fn tesseract_reads_four_spines_and_the_reader_names_their_books() {
    let Some(tesseract) = tesseract() else { return };
    let catalogue = Catalogue::bundled().unwrap();
    let config =
        ReadingConfig { spines: 4, seed: 3, camera: WristCamera { distance_m: (0.25, 0.25), ..Default::default() } };
    let dir = std::env::temp_dir().join(format!("ferrobot-books-ocr-{}", std::process::id()));
    let report = run_reading_bench(&catalogue, &config, &tesseract, &dir).unwrap();
    let _ = std::fs::remove_dir_all(&dir);
    assert_eq!(report.crops, 4);
    let ours = report.readers.iter().find(|r| r.reader == "ferrobot").unwrap();
    assert!(ours.title_exact >= 0.75, "{report:#?}");
    assert!(ours.wrong == 0.0, "{report:#?}");
}

#[test]
fn the_reading_bench_rejects_bad_settings() {
    let catalogue = Catalogue::bundled().unwrap();
    let Some(tesseract) = tesseract() else { return };
    let dir = std::env::temp_dir();
    let run = |config: ReadingConfig| run_reading_bench(&catalogue, &config, &tesseract, &dir).unwrap_err().to_string();
    assert!(run(ReadingConfig { spines: 0, ..Default::default() }).contains("spines 0"));
    assert!(run(ReadingConfig { spines: 10_000, ..Default::default() }).contains("spines 10000"));
    let camera = WristCamera { noise: -1.0, ..Default::default() };
    assert!(run(ReadingConfig { camera, ..Default::default() }).contains("noise"));
}
