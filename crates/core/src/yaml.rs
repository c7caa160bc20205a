//! YAML errors that say where: the field path of a parse error split from its message, and the
//! line and column of a dotted field path (`robots[1].lidar.beams`) in the text, so a checker that
//! finds a bad value after parsing can still point at its line.
//!
//! ```
//! let text = "robots:\n  - name: a\n    lidar:\n      beams: 0\n";
//! assert_eq!(ferrobot_core::yaml::locate(text, "robots[0].lidar.beams"), (4, 7));
//! ```

/// A parse error split into where and what.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LocatedError {
    /// 1-based line (0 when the parser gave none).
    pub line: usize,
    /// 1-based column (0 when unknown).
    pub column: usize,
    /// Dotted field path (`robots[0].pose`), or `root` when the parser named none.
    pub field: String,
    /// What is wrong, without the location.
    pub message: String,
}

/// Splits serde_norway's `robots[0].pose: invalid length 2, … at line 3 column 11` into its
/// parts; `root` names the field when the message carries no path.
pub fn split_error(e: &serde_norway::Error, root: &str) -> LocatedError {
    let (line, column) = e.location().map_or((0, 0), |l| (l.line(), l.column()));
    let mut message = e.to_string();
    if let Some(cut) = message.rfind(" at line ") {
        message.truncate(cut);
    }
    let (field, message) = match message.split_once(": ") {
        Some((f, m)) if !f.contains(' ') => (f.to_string(), m.to_string()),
        _ => (root.to_string(), message),
    };
    LocatedError { line, column, field, message }
}

/// Finds the line and column of a dotted field path (`robots[1].lidar.beams`) in YAML text by
/// following block indentation; flow collections (`{…}`, `[…]`) resolve to their line. Falls
/// back to the deepest part of the path that was found.
pub fn locate(text: &str, field: &str) -> (usize, usize) {
    let lines: Vec<&str> = text.lines().collect();
    let indent = |l: &str| l.len() - l.trim_start().len();
    let blank = |l: &str| {
        let t = l.trim();
        t.is_empty() || t.starts_with('#')
    };
    let mut segments = Vec::new();
    for part in field.split('.') {
        let (key, rest) = part.split_once('[').map_or((part, ""), |(k, r)| (k, r));
        if !key.is_empty() {
            segments.push((Some(key.to_string()), None));
        }
        for idx in rest.split('[') {
            if let Ok(i) = idx.trim_end_matches(']').parse::<usize>() {
                segments.push((None, Some(i)));
            }
        }
    }
    let (mut start, mut end) = (0usize, lines.len());
    let mut found = (0usize, 0usize);
    // Column where the current block's content starts (keys after a "- " sit past the dash).
    let mut min_col = 0usize;
    for (key, index) in segments {
        if let Some(key) = key {
            let mut hit = None;
            for (n, l) in lines.iter().enumerate().take(end).skip(start) {
                if blank(l) {
                    continue;
                }
                // Keys of this block: at the first content column, possibly after "- ".
                let body = &l[indent(l).min(l.len())..];
                let (col, body) = match body.strip_prefix("- ") {
                    Some(b) => (indent(l) + 2, b),
                    None => (indent(l), body),
                };
                if col >= min_col && body.starts_with(&format!("{key}:")) {
                    hit = Some((n, col));
                    break;
                }
                if let Some(pos) = l.find(&format!("{key}:"))
                    && l[..pos].ends_with(['{', ' ', ','])
                    && l[..pos].contains('{')
                {
                    hit = Some((n, pos));
                    break;
                }
            }
            let Some((n, col)) = hit else { break };
            found = (n + 1, col + 1);
            let block_end = (n + 1..end).find(|&m| !blank(lines[m]) && indent(lines[m]) <= col).unwrap_or(end);
            start = n;
            end = block_end;
            min_col = col + 1;
            // Content of the key begins on the next lines (or is inline on this one).
            if lines[n].trim_end().ends_with(':') {
                start = n + 1;
            }
        } else if let Some(i) = index {
            let items: Vec<(usize, usize)> = (start..end)
                .filter(|&m| lines[m].trim_start().starts_with("- ") || lines[m].trim() == "-")
                .map(|m| (m, indent(lines[m])))
                .collect();
            let Some(&(_, col)) = items.iter().min_by_key(|(_, c)| *c) else { break };
            let items: Vec<usize> = items.iter().filter(|(_, c)| *c == col).map(|(m, _)| *m).collect();
            let Some(&m) = items.get(i) else { break };
            found = (m + 1, col + 1);
            start = m;
            end = items.get(i + 1).copied().unwrap_or(end);
            min_col = col;
        }
    }
    found
}
