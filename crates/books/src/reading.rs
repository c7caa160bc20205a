//! `bench spines`: how well the wrist camera's pictures of spines read, by Tesseract alone and
//! by ferrobot's reader (the crop made ready, then snapped to the catalogue).

use std::collections::BTreeMap;
use std::path::Path;
use std::time::Instant;

use rand::Rng as _;
use serde::Serialize;

use crate::ocr::{SpineReader, Tesseract, character_accuracy, fold, prepare};
use crate::spine::{Crop, WristCamera, load_faces, photograph, random_look};
use crate::{BooksError, Catalogue, Result};

/// What `bench spines` photographs and reads.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct ReadingConfig {
    /// How many spines (distinct books of the catalogue, drawn with the seed).
    pub spines: usize,
    /// Seeds the books drawn, their looks, neighbours, the camera's pose and the noise.
    pub seed: u64,
    /// The camera.
    pub camera: WristCamera,
}

impl Default for ReadingConfig {
    /// 100 spines, seed 1, the default [`WristCamera`].
    fn default() -> Self {
        Self { spines: 100, seed: 1, camera: WristCamera::default() }
    }
}

/// How one way of reading did over all spines.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ReaderScore {
    /// `tesseract` (the raw crop), `tesseract_prepared` (the crop made ready) or `ferrobot`
    /// (made ready, then snapped to the catalogue).
    pub reader: &'static str,
    /// Mean character accuracy of the line read against the spine's print (folded text).
    pub char_accuracy: f64,
    /// Share of spines whose book was named right: for Tesseract alone, the folded line starts
    /// with the folded main title; for ferrobot, the book it resolved to is the spine's.
    pub title_exact: f64,
    /// Share named as another book (ferrobot) or read with a wrong title (Tesseract).
    pub wrong: f64,
    /// Share ferrobot declined to name (too far from every spine, or a tie); 0 for Tesseract.
    pub unread: f64,
    /// Tesseract's time per crop, milliseconds (one run over all crops).
    pub ms_per_crop: f64,
}

/// One spine ferrobot did not name right.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ReadingMiss {
    /// The book photographed.
    pub book: String,
    /// Its print.
    pub truth: String,
    /// What Tesseract read of the prepared crop.
    pub read: String,
    /// The book ferrobot named instead, if any.
    pub named: Option<String>,
    /// The typeface.
    pub face: &'static str,
}

/// `bench spines`' figures.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ReadingReport {
    /// What was run.
    pub config: ReadingConfig,
    /// Tesseract's version line.
    pub tesseract: String,
    /// Typefaces used, and those not found on this machine.
    pub faces: Vec<&'static str>,
    /// Typefaces of [`FACES`](crate::spine::FACES) missing here.
    pub faces_missing: Vec<&'static str>,
    /// Spines photographed whose crop could be cut.
    pub crops: usize,
    /// Median crop size, pixels (width × height after the quarter turn).
    pub median_crop: (u32, u32),
    /// The three readers.
    pub readers: Vec<ReaderScore>,
    /// ferrobot's share named right, per typeface.
    pub by_face: BTreeMap<&'static str, f64>,
    /// Up to 20 spines ferrobot did not name right.
    pub misses: Vec<ReadingMiss>,
    /// Seconds spent rendering the pictures.
    pub render_s: f64,
}

/// Photographs `config.spines` books of `catalogue` with the wrist camera and reads each
/// three ways (see [`ReaderScore::reader`]); `work_dir` holds the crops Tesseract reads.
pub fn run_reading_bench(
    catalogue: &Catalogue,
    config: &ReadingConfig,
    tesseract: &Tesseract,
    work_dir: &Path,
) -> Result<ReadingReport> {
    config.camera.check()?;
    if config.spines == 0 || config.spines > catalogue.len() {
        return Err(BooksError::Invalid(format!(
            "spines {}: must be 1..={} (the catalogue's books, each photographed once)",
            config.spines,
            catalogue.len()
        )));
    }
    let (faces, faces_missing) = load_faces();
    let mut rng = ferrobot_core::seeded_rng(config.seed);
    // Distinct books: a partial Fisher–Yates shuffle of the catalogue's indices.
    let mut order: Vec<usize> = (0..catalogue.len()).collect();
    for k in 0..config.spines {
        let j = rng.random_range(k..order.len());
        order.swap(k, j);
    }
    let started = Instant::now();
    let mut shots = Vec::new();
    for &index in &order[..config.spines] {
        let book = &catalogue.books()[index];
        let look = random_look(&mut rng, faces.len());
        if let Some(crop) = photograph(book, &look, &faces, &config.camera, &mut rng)? {
            shots.push((index, look.face, crop));
        }
    }
    let render_s = started.elapsed().as_secs_f64();
    let raw: Vec<Crop> = shots.iter().map(|(_, _, c)| c.clone()).collect();
    let prepared = raw.iter().map(prepare).collect::<Result<Vec<Crop>>>()?;
    let timed = |crops: &[Crop], dir: &str| -> Result<(Vec<String>, f64)> {
        let t = Instant::now();
        let lines = tesseract.read_lines(crops, &work_dir.join(dir))?;
        Ok((lines, t.elapsed().as_secs_f64() * 1000.0 / crops.len().max(1) as f64))
    };
    let (raw_lines, raw_ms) = timed(&raw, "raw")?;
    let (prepared_lines, prepared_ms) = timed(&prepared, "prepared")?;
    let reader = SpineReader::new(catalogue);
    let n = shots.len().max(1) as f64;
    let plain_score = |name: &'static str, lines: &[String], ms: f64| {
        let (mut acc, mut exact) = (0.0, 0usize);
        for ((index, _, _), line) in shots.iter().zip(lines) {
            let book = &catalogue.books()[*index];
            acc += character_accuracy(line, &book.spine_text());
            exact += usize::from(fold(line).starts_with(&fold(book.main_title())));
        }
        ReaderScore {
            reader: name,
            char_accuracy: acc / n,
            title_exact: exact as f64 / n,
            wrong: (shots.len() - exact) as f64 / n,
            unread: 0.0,
            ms_per_crop: ms,
        }
    };
    let mut readers = vec![
        plain_score("tesseract", &raw_lines, raw_ms),
        plain_score("tesseract_prepared", &prepared_lines, prepared_ms),
    ];
    let (mut right, mut wrong, mut unread, mut acc) = (0usize, 0usize, 0usize, 0.0);
    let mut per_face: BTreeMap<&'static str, (usize, usize)> = BTreeMap::new();
    let mut misses = Vec::new();
    for ((index, face, _), line) in shots.iter().zip(&prepared_lines) {
        let book = &catalogue.books()[*index];
        let named = reader.resolve(catalogue, line).map(|(b, _)| b);
        let name = faces[*face].name;
        let tally = per_face.entry(name).or_default();
        tally.1 += 1;
        match named {
            Some(b) if b.id == book.id => {
                right += 1;
                tally.0 += 1;
                acc += 1.0;
            }
            other => {
                match other {
                    Some(_) => wrong += 1,
                    None => unread += 1,
                }
                acc += character_accuracy(line, &book.spine_text());
                if misses.len() < 20 {
                    misses.push(ReadingMiss {
                        book: book.id.clone(),
                        truth: book.spine_text(),
                        read: line.clone(),
                        named: other.map(|b| b.id.clone()),
                        face: name,
                    });
                }
            }
        }
    }
    readers.push(ReaderScore {
        reader: "ferrobot",
        char_accuracy: acc / n,
        title_exact: right as f64 / n,
        wrong: wrong as f64 / n,
        unread: unread as f64 / n,
        ms_per_crop: prepared_ms,
    });
    let median = |mut v: Vec<u32>| {
        v.sort_unstable();
        v.get(v.len() / 2).copied().unwrap_or(0)
    };
    Ok(ReadingReport {
        config: *config,
        tesseract: tesseract.version().to_string(),
        faces: faces.iter().map(|f| f.name).collect(),
        faces_missing,
        crops: shots.len(),
        median_crop: (median(raw.iter().map(|c| c.width).collect()), median(raw.iter().map(|c| c.height).collect())),
        readers,
        by_face: per_face.into_iter().map(|(k, (r, t))| (k, r as f64 / t.max(1) as f64)).collect(),
        misses,
        render_s,
    })
}
