//! Reading spines: Tesseract 5 (run as a program, the anchor we measure against) reads the
//! crops' lines, and the catalogue turns a misread line into the book it names.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use ferrobot_core::suggest::edit_distance;
use unicode_normalization::UnicodeNormalization as _;

use crate::spine::Crop;
use crate::{Book, BooksError, Catalogue, Result};

/// The Tesseract program to run instead of `tesseract` on the `PATH`.
pub const TESSERACT_VAR: &str = "FERROBOT_TESSERACT";

/// A Tesseract 5 found on this machine, with its English model.
#[derive(Clone, Debug)]
pub struct Tesseract {
    program: PathBuf,
    version: String,
}

impl Tesseract {
    /// `$FERROBOT_TESSERACT` or `tesseract`, when it runs, says it is version 5 and has the
    /// `eng` model; otherwise why not.
    pub fn locate() -> Result<Tesseract> {
        let program = std::env::var_os(TESSERACT_VAR).map_or_else(|| PathBuf::from("tesseract"), PathBuf::from);
        let run = |args: &[&str]| {
            Command::new(&program).args(args).output().map_err(|e| {
                BooksError::Ocr(format!(
                    "cannot run {}: {e} (Debian: apt-get install tesseract-ocr tesseract-ocr-eng)",
                    program.display()
                ))
            })
        };
        let out = run(&["--version"])?;
        let text = String::from_utf8_lossy(&out.stdout).into_owned() + &String::from_utf8_lossy(&out.stderr);
        let version = text.lines().next().unwrap_or("").trim().to_string();
        if !version.starts_with("tesseract 5") {
            return Err(BooksError::Ocr(format!("{} is `{version}`, not Tesseract 5", program.display())));
        }
        let langs = run(&["--list-langs"])?;
        let langs = String::from_utf8_lossy(&langs.stdout).into_owned();
        if !langs.lines().any(|l| l.trim() == "eng") {
            return Err(BooksError::Ocr(format!(
                "{} has no English model (Debian: apt-get install tesseract-ocr-eng)",
                program.display()
            )));
        }
        Ok(Tesseract { program, version })
    }

    /// Its version line ("tesseract 5.3.0").
    pub fn version(&self) -> &str {
        &self.version
    }

    /// One line of text per crop, read as single lines (`--psm 7`) in one run of Tesseract
    /// over a list of PGMs written to `dir`; one thread, so the same crops read the same.
    pub fn read_lines(&self, crops: &[Crop], dir: &Path) -> Result<Vec<String>> {
        if crops.is_empty() {
            return Ok(Vec::new());
        }
        let io = |path: &Path| {
            let path = path.to_path_buf();
            move |source| BooksError::Io { path, source }
        };
        std::fs::create_dir_all(dir).map_err(io(dir))?;
        let mut list = String::new();
        for (k, crop) in crops.iter().enumerate() {
            let path = dir.join(format!("spine-{k:04}.pgm"));
            std::fs::write(&path, crop.to_pgm()).map_err(io(&path))?;
            list.push_str(&path.to_string_lossy());
            list.push('\n');
        }
        let list_path = dir.join("spines.txt");
        std::fs::write(&list_path, list).map_err(io(&list_path))?;
        let child = Command::new(&self.program)
            .arg(&list_path)
            .args(["stdout", "--psm", "7", "-l", "eng"])
            .env("OMP_THREAD_LIMIT", "1")
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .map_err(|e| BooksError::Ocr(format!("cannot run {}: {e}", self.program.display())))?;
        let out = child.wait_with_output().map_err(|e| BooksError::Ocr(format!("tesseract: {e}")))?;
        if !out.status.success() {
            let err = String::from_utf8_lossy(&out.stderr);
            let last = err.lines().rev().find(|l| !l.trim().is_empty()).unwrap_or("");
            return Err(BooksError::Ocr(format!("tesseract failed ({}): {last}", out.status)));
        }
        // Tesseract ends each page but the last with a form feed.
        let text = String::from_utf8_lossy(&out.stdout);
        let pages: Vec<String> =
            text.split('\u{c}').map(|p| p.split_whitespace().collect::<Vec<_>>().join(" ")).collect();
        if pages.len() != crops.len() {
            return Err(BooksError::Ocr(format!("tesseract gave {} pages for {} crops", pages.len(), crops.len())));
        }
        Ok(pages)
    }
}

/// Text folded for comparing a reading with the truth: accents dropped, lower case, letters
/// and digits only, single spaces.
pub fn fold(text: &str) -> String {
    let plain: String = text
        .nfkd()
        .filter(|c| !unicode_normalization::char::is_combining_mark(*c))
        .flat_map(char::to_lowercase)
        .map(|c| if c.is_alphanumeric() { c } else { ' ' })
        .collect();
    plain.split_whitespace().collect::<Vec<_>>().join(" ")
}

/// `1 − d / n` of the folded reading and truth, where `d` is their edit distance (optimal
/// string alignment) and `n` the truth's length; 0 at worst.
pub fn character_accuracy(read: &str, truth: &str) -> f64 {
    let (read, truth) = (fold(read), fold(truth));
    let n = truth.chars().count();
    if n == 0 {
        return if read.is_empty() { 1.0 } else { 0.0 };
    }
    (1.0 - edit_distance(&read, &truth) as f64 / n as f64).max(0.0)
}

/// Snaps a Tesseract reading to the catalogue's nearest spine line.
#[derive(Clone, Debug)]
pub struct SpineReader {
    /// Per catalogue book, in catalogue order: its lines, folded.
    books: Vec<SpineLines>,
}

/// One book's spine, folded for comparing with readings.
#[derive(Clone, Debug)]
struct SpineLines {
    /// Main title and first author.
    full: String,
    /// The main title alone.
    title: String,
    /// The first author alone.
    author: String,
}

/// The largest normalized edit distance (edits over the longer line's length) at which a
/// reading still names a book: above it the reading is too far from every spine to trust.
pub const MAX_DISTANCE: f64 = 0.34;

/// A title or author found at the start or end of a reading names its book when it is at least
/// this long (shorter ones, "Dune", would be found in too many misreadings)…
const PARTIAL_MIN_CHARS: usize = 8;
/// …and no more than this share of its characters is edited.
const PARTIAL_MAX_DISTANCE: f64 = 0.2;

/// Levenshtein distance from `pattern` to the closest prefix of `text`.
fn prefix_distance(pattern: &str, text: &str) -> usize {
    let (p, t): (Vec<char>, Vec<char>) = (pattern.chars().collect(), text.chars().collect());
    let mut row: Vec<usize> = (0..=t.len()).collect();
    for (i, pc) in p.iter().enumerate() {
        let mut diagonal = row[0];
        row[0] = i + 1;
        for (j, tc) in t.iter().enumerate() {
            let next = (row[j + 1] + 1).min(row[j] + 1).min(diagonal + usize::from(pc != tc));
            diagonal = row[j + 1];
            row[j + 1] = next;
        }
    }
    row.into_iter().min().unwrap_or(p.len())
}

fn rev(s: &str) -> String {
    s.chars().rev().collect()
}

impl SpineReader {
    /// A reader for the spines of `catalogue`'s books: each book's full spine line, its main
    /// title and its first author.
    pub fn new(catalogue: &Catalogue) -> SpineReader {
        let books = catalogue
            .books()
            .iter()
            .map(|book| SpineLines {
                full: fold(&book.spine_text()),
                title: fold(book.main_title()),
                author: fold(&book.spine_author()),
            })
            .collect();
        SpineReader { books }
    }

    /// The book a reading names, with the normalized distance, when one book is nearest: its
    /// full line no farther than [`MAX_DISTANCE`], or its title (8 characters or more) at the
    /// reading's start or its author at the end within a fifth of their characters; `None` for
    /// a reading too far from all, or as near two books.
    pub fn resolve<'c>(&self, catalogue: &'c Catalogue, raw: &str) -> Option<(&'c Book, f64)> {
        let read = fold(raw);
        if read.is_empty() {
            return None;
        }
        let n = read.chars().count();
        let distance = |line: &str| edit_distance(&read, line) as f64 / n.max(line.chars().count()) as f64;
        // Per book: the nearest of its full line, its title at the reading's start and its
        // author at the reading's end (a reading that garbled the rest), then the full line's
        // distance to tell apart two books of one title by their authors.
        let keys: Vec<(f64, f64)> = self
            .books
            .iter()
            .map(|lines| {
                let full = distance(&lines.full);
                let partial = |line: &str, from_end: bool| {
                    let len = line.chars().count();
                    if len < PARTIAL_MIN_CHARS {
                        return f64::INFINITY;
                    }
                    let d =
                        if from_end { prefix_distance(&rev(line), &rev(&read)) } else { prefix_distance(line, &read) };
                    let d = d as f64 / len as f64;
                    if d <= PARTIAL_MAX_DISTANCE { d } else { f64::INFINITY }
                };
                (full.min(partial(&lines.title, false)).min(partial(&lines.author, true)), full)
            })
            .collect();
        let d = keys.iter().map(|k| k.0).fold(f64::INFINITY, f64::min);
        // Of the books that near, the one whose full line is nearest by a clear margin (0.05);
        // two within the margin are a tie.
        let mut near: Vec<(f64, usize)> =
            keys.iter().enumerate().filter(|(_, k)| k.0 <= d + 1e-12).map(|(i, k)| (k.1, i)).collect();
        near.sort_by(|a, b| a.0.total_cmp(&b.0));
        let k = near.first()?.1;
        let tied = near.get(1).is_some_and(|second| second.0 < near[0].0 + 0.05);
        if tied || d > MAX_DISTANCE { None } else { catalogue.books().get(k).map(|b| (b, d)) }
    }
}

impl SpineReader {
    /// The catalogue main title a reading of a title-only spine is (a world's book labelled
    /// with its title alone), with the normalized distance: the nearest title no farther than
    /// [`MAX_DISTANCE`]; `None` when none is that near or two different titles are as near.
    /// Books that share a main title share the answer.
    pub fn resolve_title(&self, catalogue: &Catalogue, raw: &str) -> Option<(String, f64)> {
        let read = fold(raw);
        if read.is_empty() {
            return None;
        }
        let n = read.chars().count();
        let mut scored: Vec<(f64, &str)> = catalogue
            .books()
            .iter()
            .zip(&self.books)
            .map(|(book, lines)| {
                let title = &lines.title;
                (edit_distance(&read, title) as f64 / n.max(title.chars().count()) as f64, book.main_title())
            })
            .collect();
        scored.sort_by(|a, b| a.0.total_cmp(&b.0));
        let (d, title) = *scored.first()?;
        let tied = scored.iter().skip(1).any(|(e, t)| (e - d).abs() < 1e-12 && fold(t) != fold(title));
        (!tied && d <= MAX_DISTANCE).then(|| (title.to_string(), d))
    }
}

/// A crop made ready for Tesseract: light text on a dark cover inverted to dark on light,
/// contrast stretched (2nd to 98th percentile to 0..255), scaled up (bilinear, 1–8 times) to
/// about 100 pixels tall, and framed by 12 pixels of the background.
pub fn prepare(crop: &Crop) -> Result<Crop> {
    if crop.width == 0 || crop.height == 0 || crop.grey.len() != crop.width as usize * crop.height as usize {
        return Err(BooksError::Invalid(format!(
            "a {}x{} crop needs {} grey levels, has {}",
            crop.width,
            crop.height,
            crop.width as usize * crop.height as usize,
            crop.grey.len()
        )));
    }
    let mut sorted = crop.grey.clone();
    sorted.sort_unstable();
    let at = |q: f64| sorted[((sorted.len() - 1) as f64 * q).round() as usize];
    let (median, lo, hi) = (at(0.5), at(0.02), at(0.98));
    let invert = median < 128;
    let span = f64::from(hi.saturating_sub(lo)).max(1.0);
    let level = |g: u8| {
        let v = ((f64::from(g) - f64::from(lo)) / span * 255.0).clamp(0.0, 255.0);
        if invert { 255.0 - v } else { v }
    };
    // Tesseract reads best with capitals some 30–40 pixels tall: a spine's line is about a
    // third of the crop's height.
    let scale = (100.0 / f64::from(crop.height)).round().clamp(1.0, 8.0);
    let (sw, sh) = ((f64::from(crop.width) * scale) as u32, (f64::from(crop.height) * scale) as u32);
    let margin = 12u32;
    let background = level(median).round() as u8;
    let (w, h) = (sw + 2 * margin, sh + 2 * margin);
    let mut grey = vec![background; (w * h) as usize];
    for y in 0..sh {
        for x in 0..sw {
            // Sample the source at this pixel's centre (pixel centres at integer + 0.5).
            let sx = ((f64::from(x) + 0.5) / scale - 0.5).clamp(0.0, f64::from(crop.width - 1));
            let sy = ((f64::from(y) + 0.5) / scale - 0.5).clamp(0.0, f64::from(crop.height - 1));
            let (x0, y0) = (sx.floor() as u32, sy.floor() as u32);
            let (x1, y1) = ((x0 + 1).min(crop.width - 1), (y0 + 1).min(crop.height - 1));
            let (fx, fy) = (sx - f64::from(x0), sy - f64::from(y0));
            let v = |x: u32, y: u32| level(crop.at(x, y));
            let top = v(x0, y0) * (1.0 - fx) + v(x1, y0) * fx;
            let bottom = v(x0, y1) * (1.0 - fx) + v(x1, y1) * fx;
            grey[((y + margin) * w + x + margin) as usize] = (top * (1.0 - fy) + bottom * fy).round() as u8;
        }
    }
    Ok(Crop { width: w, height: h, grey })
}
