//! The library behind "the book about swarms": the bundled catalogue searched by meaning and by
//! keyword (ferrobot-books), so a request names a book by its subject, author or title and the
//! resolver picks the book in the world whose title is that catalogue book's.
//!
//! The catalogue's embeddings are the ones ferrobot-books ships; the request is embedded with
//! all-MiniLM-L6-v2 when the model is installed, and searched by keyword alone when it is not.

use std::sync::OnceLock;

use ferrobot_books::{BookIndex, Catalogue, Mode, SentenceModel, terms};

/// How far down the catalogue's ranking a book may be and still answer the request: past this,
/// other books fit the words better, and a book in the world that ranks lower is not what was
/// meant.
const TOP: usize = 10;
/// Two books whose scores differ by less than this share are equally good answers: the robot
/// asks which one.
const TIE_SHARE: f64 = 0.05;

pub(crate) struct Library {
    index: BookIndex,
    model: Option<std::sync::Arc<SentenceModel>>,
}

static LIBRARY: OnceLock<Library> = OnceLock::new();

/// The process's library, loaded on first use.
pub(crate) fn shared() -> &'static Library {
    LIBRARY.get_or_init(|| {
        let model = SentenceModel::shared().ok();
        let index =
            BookIndex::bundled(model.as_deref()).unwrap_or_else(|_| BookIndex::keyword_only(Catalogue::default()));
        // Without the books' embeddings the query's is of no use.
        let model = model.filter(|_| index.has_embeddings());
        Library { index, model }
    })
}

/// A book in the world that answers the request, with its score (higher is better).
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Ranked {
    /// Index into the titles given.
    pub index: usize,
    /// Its score.
    pub score: f64,
}

/// The catalogue book a spine's title is: the same words, else the same main title (before a
/// subtitle), else the first catalogue title that starts with the spine's words (a spine
/// shortens "Behavior Trees in Robotics and AI").
fn catalogue_book(catalogue: &Catalogue, title: &str) -> Option<String> {
    let key = |s: &str| terms(s).join(" ");
    let main = |s: &str| key(s.split(':').next().unwrap_or(s));
    let (spine, spine_main) = (key(title), main(title));
    if spine.is_empty() {
        return None;
    }
    let books = catalogue.books();
    books
        .iter()
        .find(|b| key(&b.title) == spine)
        .or_else(|| books.iter().find(|b| main(&b.title) == spine_main))
        .or_else(|| books.iter().find(|b| key(&b.title).starts_with(&format!("{spine} "))))
        .map(|b| b.id.clone())
}

impl Library {
    /// The titles that answer `about`, best first. A title counts when its catalogue book is in
    /// the catalogue's first [`TOP`] for the request, or, for a title the catalogue lacks, when it
    /// shares a word with the request.
    pub(crate) fn rank(&self, about: &str, titles: &[&str]) -> Vec<Ranked> {
        let embedding = self.model.as_ref().map(|m| m.embed(about));
        let mode = if embedding.is_some() { Mode::Hybrid } else { Mode::Keyword };
        let hits =
            self.index.search(about, embedding.as_deref(), mode, self.index.catalogue().len()).unwrap_or_default();
        let wanted: Vec<String> = terms(about);
        let mut out: Vec<Ranked> = Vec::new();
        for (index, title) in titles.iter().enumerate() {
            match catalogue_book(self.index.catalogue(), title) {
                Some(id) => {
                    if let Some(rank) = hits.iter().position(|h| h.book.id == id).filter(|&r| r < TOP) {
                        out.push(Ranked { index, score: hits[rank].score });
                    }
                }
                None => {
                    let have = terms(title);
                    let shared = wanted.iter().filter(|w| have.contains(w)).count();
                    if shared > 0 {
                        // Below every catalogue hit: a bare word match is the weakest evidence.
                        out.push(Ranked { index, score: 1e-3 * shared as f64 / wanted.len() as f64 });
                    }
                }
            }
        }
        out.sort_by(|a, b| b.score.total_cmp(&a.score).then(a.index.cmp(&b.index)));
        out
    }

    /// The catalogue's own best answer for `about`, for "there is no such book here; the
    /// catalogue's best is …".
    pub(crate) fn best(&self, about: &str) -> Option<String> {
        let embedding = self.model.as_ref().map(|m| m.embed(about));
        let mode = if embedding.is_some() { Mode::Hybrid } else { Mode::Keyword };
        let hits = self.index.search(about, embedding.as_deref(), mode, 1).ok()?;
        hits.first().map(|h| format!("{} by {}", h.book.title, h.book.author))
    }
}

/// Which of `titles` (the titles of books in a world) answer "the book about `about`", by the
/// same rule the resolver uses: indices best first, and how many of them tie for first (their
/// scores within 5 % of the best: the robot should ask which).
#[derive(Clone, Debug, PartialEq)]
pub struct TitlesAbout {
    /// Indices into the titles given, best first.
    pub ranked: Vec<usize>,
    /// How many of the first entries answer equally well (1 when one is best, 0 when none answers).
    pub tied: usize,
    /// The catalogue's own best answer ("Swarm Intelligence by …"), for saying what is not here.
    pub catalogue_best: Option<String>,
}

/// Ranks `titles` for "the book about `about`" with the bundled catalogue (see [`TitlesAbout`]).
pub fn titles_about(about: &str, titles: &[&str]) -> TitlesAbout {
    let library = shared();
    let ranked = library.rank(about, titles);
    let tied = ranked
        .first()
        .map_or(0, |first| ranked.iter().take_while(|r| r.score >= first.score * (1.0 - TIE_SHARE)).count());
    let catalogue_best = if ranked.is_empty() { library.best(about) } else { None };
    TitlesAbout { ranked: ranked.iter().map(|r| r.index).collect(), tied, catalogue_best }
}
