//! The catalogue: books with title, author, year, subject and a one-paragraph description,
//! read from CSV or JSON with every error located by file, line and field.

use std::collections::HashMap;
use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::csv;
use crate::error::{BooksError, Result};

/// The bundled catalogue (320 published books; see `data/SOURCE.txt`).
pub const CATALOGUE_CSV: &str = include_str!("../data/catalogue.csv");

/// The columns of a catalogue CSV, in the order [`Catalogue::to_csv`] writes them.
pub const COLUMNS: [&str; 6] = ["id", "title", "author", "year", "subject", "description"];

/// One book.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Book {
    /// Unique id (`b001`).
    pub id: String,
    /// Title as printed, subtitle after a colon.
    pub title: String,
    /// Author(s) as credited.
    pub author: String,
    /// Year of first publication.
    pub year: i32,
    /// Subject ("robotics", "science fiction").
    pub subject: String,
    /// One paragraph on what it is about.
    pub description: String,
}

impl Book {
    /// The text the sentence model embeds: everything a reader would search by.
    pub fn embedding_text(&self) -> String {
        format!("{} by {} ({}). {}. {}", self.title, self.author, self.year, self.subject, self.description)
    }

    /// The title before any subtitle ("Swarm Intelligence" of "Swarm Intelligence: From …").
    pub fn main_title(&self) -> &str {
        self.title.split(':').next().unwrap_or(&self.title).trim()
    }

    /// Checks one book's fields: what is wrong, naming the field.
    pub fn check(&self) -> std::result::Result<(), String> {
        let id_ok = !self.id.is_empty()
            && self.id.len() <= 64
            && self.id.chars().all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_');
        if !id_ok {
            return Err(format!("`id` `{}` must be 1–64 letters, digits, `-` or `_`", self.id));
        }
        for (field, value) in [
            ("title", &self.title),
            ("author", &self.author),
            ("subject", &self.subject),
            ("description", &self.description),
        ] {
            if value.trim().is_empty() {
                return Err(format!("`{field}` is empty"));
            }
        }
        if !(-3000..=2100).contains(&self.year) {
            return Err(format!("`year` {} is outside -3000..=2100", self.year));
        }
        Ok(())
    }
}

/// A checked list of books: ids unique, every field present.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Catalogue {
    books: Vec<Book>,
    by_id: HashMap<String, usize>,
}

fn parse_error(path: &Path, line: usize, message: String) -> BooksError {
    BooksError::Parse { path: path.to_path_buf(), line, message }
}

impl Catalogue {
    /// The bundled catalogue.
    pub fn bundled() -> Result<Catalogue> {
        Catalogue::from_csv(CATALOGUE_CSV, Path::new("crates/boo../data/catalogue.csv"))
    }

    /// Builds a catalogue from books, checking each and refusing a repeated id.
    pub fn new(books: Vec<Book>) -> Result<Catalogue> {
        let mut catalogue = Catalogue::default();
        for (i, book) in books.into_iter().enumerate() {
            book.check().map_err(|m| BooksError::Invalid(format!("book {} (`{}`): {m}", i + 1, book.id)))?;
            catalogue.push(book).map_err(|m| BooksError::Invalid(format!("book {}: {m}", i + 1)))?;
        }
        Ok(catalogue)
    }

    fn push(&mut self, book: Book) -> std::result::Result<(), String> {
        if self.by_id.contains_key(&book.id) {
            return Err(format!("`id` `{}` is already in the catalogue", book.id));
        }
        self.by_id.insert(book.id.clone(), self.books.len());
        self.books.push(book);
        Ok(())
    }

    /// Reads a catalogue CSV: a header naming the six [`COLUMNS`] in any order, one book per
    /// record. `path` names the text in errors.
    pub fn from_csv(text: &str, path: &Path) -> Result<Catalogue> {
        let records = csv::records(text).map_err(|(line, m)| parse_error(path, line, m))?;
        let Some((header, rows)) = records.split_first() else {
            return Err(parse_error(
                path,
                1,
                format!("empty: the first line names the columns ({})", COLUMNS.join(",")),
            ));
        };
        let mut column = [usize::MAX; 6];
        for (i, name) in header.fields.iter().enumerate() {
            let name = name.trim();
            let Some(k) = COLUMNS.iter().position(|c| *c == name) else {
                return Err(parse_error(
                    path,
                    header.line,
                    format!("unknown column `{name}` (the columns are {})", COLUMNS.join(", ")),
                ));
            };
            if column[k] != usize::MAX {
                return Err(parse_error(path, header.line, format!("column `{name}` is named twice")));
            }
            column[k] = i;
        }
        if let Some(k) = column.iter().position(|&c| c == usize::MAX) {
            return Err(parse_error(path, header.line, format!("the header has no `{}` column", COLUMNS[k])));
        }
        let mut catalogue = Catalogue::default();
        for row in rows {
            if row.fields.len() != header.fields.len() {
                return Err(parse_error(
                    path,
                    row.line,
                    format!("{} fields, the header has {}", row.fields.len(), header.fields.len()),
                ));
            }
            let get = |k: usize| row.fields[column[k]].trim().to_string();
            let year = get(3);
            let year = year
                .parse::<i32>()
                .map_err(|_| parse_error(path, row.line, format!("`year` `{year}` is not a whole number")))?;
            let book = Book { id: get(0), title: get(1), author: get(2), year, subject: get(4), description: get(5) };
            book.check().map_err(|m| parse_error(path, row.line, m))?;
            catalogue.push(book).map_err(|m| parse_error(path, row.line, m))?;
        }
        Ok(catalogue)
    }

    /// Reads a JSON array of books (the fields of [`Book`], nothing else).
    pub fn from_json(text: &str, path: &Path) -> Result<Catalogue> {
        let books: Vec<Book> = serde_json::from_str(text).map_err(|e| parse_error(path, e.line(), e.to_string()))?;
        let lines = object_lines(text);
        let mut catalogue = Catalogue::default();
        for (i, book) in books.into_iter().enumerate() {
            let line = lines.get(i).copied().unwrap_or(1);
            book.check().map_err(|m| parse_error(path, line, format!("book [{i}]: {m}")))?;
            catalogue.push(book).map_err(|m| parse_error(path, line, format!("book [{i}]: {m}")))?;
        }
        Ok(catalogue)
    }

    /// Reads a `.csv` or `.json` file.
    pub fn load(path: &Path) -> Result<Catalogue> {
        let text = std::fs::read_to_string(path).map_err(|source| BooksError::Io { path: path.into(), source })?;
        match path.extension().and_then(|e| e.to_str()) {
            Some("json") => Catalogue::from_json(&text, path),
            Some("csv") => Catalogue::from_csv(&text, path),
            _ => Err(parse_error(path, 1, "a catalogue is a `.csv` or a `.json` file".into())),
        }
    }

    /// The catalogue as CSV, with a header.
    pub fn to_csv(&self) -> String {
        let mut out = COLUMNS.join(",") + "\n";
        for b in &self.books {
            let year = b.year.to_string();
            let row = [&b.id, &b.title, &b.author, &year, &b.subject, &b.description];
            out += &row.iter().map(|f| csv::quote(f)).collect::<Vec<_>>().join(",");
            out.push('\n');
        }
        out
    }

    /// The books, in order.
    pub fn books(&self) -> &[Book] {
        &self.books
    }

    /// The book with this id.
    pub fn get(&self, id: &str) -> Option<&Book> {
        self.by_id.get(id).map(|&i| &self.books[i])
    }

    /// How many books.
    pub fn len(&self) -> usize {
        self.books.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.books.is_empty()
    }
}

/// The line each top-level array element's object opens on, so a JSON book's error can say
/// where it is.
fn object_lines(text: &str) -> Vec<usize> {
    let (mut line, mut depth, mut in_string, mut escaped) = (1, 0usize, false, false);
    let mut out = Vec::new();
    for c in text.chars() {
        if in_string {
            match (escaped, c) {
                (true, _) => escaped = false,
                (false, '\\') => escaped = true,
                (false, '"') => in_string = false,
                _ => {}
            }
        } else {
            match c {
                '"' => in_string = true,
                '[' | '{' => {
                    depth += 1;
                    if c == '{' && depth == 2 {
                        out.push(line);
                    }
                }
                ']' | '}' => depth = depth.saturating_sub(1),
                _ => {}
            }
        }
        if c == '\n' {
            line += 1;
        }
    }
    out
}
