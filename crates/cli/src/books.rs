//! `ferrobot books …`: the catalogue and search by meaning (issue 23). `search` ranks the
//! catalogue for one query; `bench` (= `ferrobot bench book-search`) scores embedding, keyword
//! and hybrid search on the labelled query set.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::Context;
use ferrobot_books::eval::{self, Split};
use ferrobot_books::{BookIndex, Catalogue, Mode, SentenceModel};
use serde::Serialize;

use crate::output::{MachineInfo, emit};

/// `ferrobot books …`.
#[derive(clap::Subcommand, Debug)]
pub enum BooksCommand {
    /// Rank the catalogue's books for a query: by meaning (sentence embeddings), by keyword
    /// (BM25) or both fused (the default).
    Search {
        /// What to look for ("the book about robots that flock").
        query: String,
        /// `hybrid`, `embedding` or `keyword`.
        #[arg(long, default_value = "hybrid")]
        mode: String,
        /// How many books to list.
        #[arg(long, default_value_t = 5)]
        hits: usize,
        /// The catalogue (.csv or .json; the bundled one when left out).
        #[arg(long)]
        catalogue: Option<PathBuf>,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
    },
    /// Check a catalogue file (.csv or .json) and write it out as CSV or JSON.
    Export {
        /// The catalogue (.csv or .json; the bundled one when left out).
        #[arg(long)]
        catalogue: Option<PathBuf>,
        /// csv or json.
        #[arg(long, default_value = "csv")]
        format: String,
    },
    /// Embed a catalogue with the sentence model and write the embeddings file the library
    /// ships (`crates/books/data/catalogue.embeddings` for the bundled catalogue).
    Embed {
        /// The catalogue (.csv; the bundled one when left out).
        #[arg(long)]
        catalogue: Option<PathBuf>,
        /// Output: the embeddings file to write.
        #[arg(long)]
        out: PathBuf,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
    },
    /// Search quality on the labelled query set: recall@1, recall@5 and MRR for embedding,
    /// keyword and hybrid search (= `ferrobot bench book-search`).
    Bench {
        /// `dev` (four in five queries), `holdout` (every fifth, kept for the end) or `all`.
        #[arg(long, default_value = "dev")]
        split: String,
        /// A query file (`id,query,relevant,kind`) instead of the bundled one.
        #[arg(long)]
        queries: Option<PathBuf>,
        /// The catalogue (.csv or .json; the bundled one when left out).
        #[arg(long)]
        catalogue: Option<PathBuf>,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
    },
}

/// Runs a `books` command.
pub fn run(command: BooksCommand) -> anyhow::Result<()> {
    match command {
        BooksCommand::Search { query, mode, hits, catalogue, json } => {
            search(&query, &mode, hits, catalogue.as_deref(), json)
        }
        BooksCommand::Export { catalogue, format } => export(catalogue.as_deref(), &format),
        BooksCommand::Embed { catalogue, out, json } => embed(catalogue.as_deref(), &out, json),
        BooksCommand::Bench { split, queries, catalogue, json } => {
            bench(&split, queries.as_deref(), catalogue.as_deref(), json)
        }
    }
}

#[derive(Serialize)]
struct EmbedReport {
    books: usize,
    out: String,
    bytes: usize,
    seconds: f64,
    machine: MachineInfo,
}

fn embed(catalogue: Option<&Path>, out: &Path, json: bool) -> anyhow::Result<()> {
    let (text, catalogue) = match catalogue {
        Some(path) => {
            let text = std::fs::read_to_string(path)
                .with_context(|| format!("--catalogue: cannot read {}", path.display()))?;
            let catalogue = Catalogue::from_csv(&text, path)?;
            (text, catalogue)
        }
        None => (ferrobot_books::CATALOGUE_CSV.to_string(), Catalogue::bundled()?),
    };
    let model = SentenceModel::shared()?;
    let started = Instant::now();
    let texts: Vec<String> = catalogue.books().iter().map(ferrobot_books::Book::embedding_text).collect();
    let embeddings = model.embed_all(&texts);
    let seconds = started.elapsed().as_secs_f64();
    let bytes = ferrobot_books::embeddings_file(&text, &embeddings);
    std::fs::write(out, &bytes).with_context(|| format!("--out: cannot write {}", out.display()))?;
    let report = EmbedReport {
        books: catalogue.len(),
        out: out.display().to_string(),
        bytes: bytes.len(),
        seconds,
        machine: MachineInfo::read(),
    };
    emit(json, &report)
}

/// The index for a catalogue: the bundled one with its shipped embeddings, or one embedded now.
fn index_for(path: Option<&Path>, model: Option<&SentenceModel>) -> anyhow::Result<BookIndex> {
    Ok(match (path, model) {
        (None, _) => BookIndex::bundled(model)?,
        (Some(_), Some(model)) => BookIndex::build(load_catalogue(path)?, model),
        (Some(_), None) => BookIndex::keyword_only(load_catalogue(path)?),
    })
}

fn load_catalogue(path: Option<&Path>) -> anyhow::Result<Catalogue> {
    Ok(match path {
        Some(path) => Catalogue::load(path).context("--catalogue")?,
        None => Catalogue::bundled()?,
    })
}

#[derive(Serialize)]
struct SearchReport {
    query: String,
    mode: Mode,
    hits: Vec<ferrobot_books::Hit>,
    books: usize,
    index_s: f64,
    query_ms: f64,
}

fn search(query: &str, mode: &str, k: usize, catalogue: Option<&Path>, json: bool) -> anyhow::Result<()> {
    let mode: Mode = mode.parse().context("--mode")?;
    let started = Instant::now();
    let model = if mode == Mode::Keyword { None } else { Some(SentenceModel::shared()?) };
    let index = index_for(catalogue, model.as_deref())?;
    let books = index.catalogue().len();
    let index_s = started.elapsed().as_secs_f64();
    let started = Instant::now();
    let embedding = model.as_ref().map(|m| m.embed(query));
    let hits = index.search(query, embedding.as_deref(), mode, k)?;
    let query_ms = started.elapsed().as_secs_f64() * 1e3;
    if json {
        return emit(true, &SearchReport { query: query.into(), mode, hits, books, index_s, query_ms });
    }
    for (i, hit) in hits.iter().enumerate() {
        let b = &hit.book;
        outln!("{}. {} — {} ({}) [{}, {}]  score {:.4}", i + 1, b.title, b.author, b.year, b.subject, b.id, hit.score);
    }
    if hits.is_empty() {
        outln!("no book matches");
    }
    Ok(())
}

fn export(catalogue: Option<&Path>, format: &str) -> anyhow::Result<()> {
    let catalogue = load_catalogue(catalogue)?;
    match format {
        "csv" => outln!("{}", catalogue.to_csv().trim_end()),
        "json" => outln!("{}", serde_json::to_string_pretty(catalogue.books())?),
        other => anyhow::bail!("--format: unknown format `{other}` (known: csv, json)"),
    }
    Ok(())
}

#[derive(Serialize)]
struct BenchReport {
    benchmark: &'static str,
    books: usize,
    queries: usize,
    evaluation: eval::Evaluation,
    /// Seconds to build the index (the bundled catalogue's embeddings are shipped; another
    /// catalogue is embedded).
    index_s: f64,
    model: String,
    machine: MachineInfo,
}

fn bench(split: &str, queries: Option<&Path>, catalogue_path: Option<&Path>, json: bool) -> anyhow::Result<()> {
    let split = Split::parse(split).context("--split")?;
    let catalogue = load_catalogue(catalogue_path)?;
    let (text, path) = match queries {
        Some(path) => (
            std::fs::read_to_string(path).with_context(|| format!("--queries: cannot read {}", path.display()))?,
            path.to_path_buf(),
        ),
        None => (eval::QUERIES_CSV.to_string(), PathBuf::from("crates/books/data/queries.csv")),
    };
    let queries = eval::load_queries(&text, &path, &catalogue)?;
    let model = SentenceModel::shared()?;
    let books = catalogue.len();
    let started = Instant::now();
    let index = index_for(catalogue_path, Some(&model))?;
    let index_s = started.elapsed().as_secs_f64();
    let evaluation = eval::evaluate(&index, Some(&model), &queries, split)?;
    let report = BenchReport {
        benchmark: "book-search",
        books,
        queries: evaluation.modes.first().map_or(0, |m| m.queries),
        evaluation,
        index_s,
        model: model.dir().display().to_string(),
        machine: MachineInfo::read(),
    };
    if json {
        return emit(true, &report);
    }
    outln!("{} queries ({split:?}), {books} books indexed in {index_s:.1} s", report.queries);
    for m in &report.evaluation.modes {
        outln!(
            "{:9}  recall@1 {:.3}  recall@5 {:.3}  MRR {:.3}  {:.3} ms/query",
            m.mode.name(),
            m.recall_at_1,
            m.recall_at_5,
            m.mrr,
            m.rank_ms
        );
    }
    Ok(())
}

#[derive(Serialize)]
struct SpinesOutput {
    benchmark: &'static str,
    machine: MachineInfo,
    #[serde(flatten)]
    report: ferrobot_books::ReadingReport,
}

/// `ferrobot bench spines`: book spines photographed by the wrist camera, read by Tesseract
/// alone and by ferrobot's reader.
pub fn spines_bench(
    spines: usize,
    seed: u64,
    pixels: &str,
    distance: &str,
    noise: f64,
    json: bool,
) -> anyhow::Result<()> {
    let (width, height) = pixels
        .split_once('x')
        .and_then(|(w, h)| Some((w.trim().parse::<u32>().ok()?, h.trim().parse::<u32>().ok()?)))
        .with_context(|| format!("--pixels: expected WIDTHxHEIGHT such as 640x480, got `{pixels}`"))?;
    let distance_m = distance
        .split_once('-')
        .and_then(|(a, b)| Some((a.trim().parse::<f64>().ok()?, b.trim().parse::<f64>().ok()?)))
        .or_else(|| distance.trim().parse::<f64>().ok().map(|d| (d, d)))
        .with_context(|| format!("--distance: expected metres or NEAR-FAR such as 0.25-0.40, got `{distance}`"))?;
    let camera = ferrobot_books::WristCamera { width, height, distance_m, noise, ..Default::default() };
    let config = ferrobot_books::ReadingConfig { spines, seed, camera };
    let tesseract = ferrobot_books::ocr::Tesseract::locate()?;
    let catalogue = Catalogue::bundled()?;
    let dir = std::env::temp_dir().join(format!("ferrobot-spines-{}", std::process::id()));
    let report = ferrobot_books::run_reading_bench(&catalogue, &config, &tesseract, &dir);
    let _ = std::fs::remove_dir_all(&dir);
    emit(json, &SpinesOutput { benchmark: "spines", machine: MachineInfo::read(), report: report? })
}
