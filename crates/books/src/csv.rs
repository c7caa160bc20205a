//! A small RFC 4180 reader: comma-separated fields, double-quoted fields that may hold commas,
//! line breaks and doubled quotes. Each record keeps the line it starts on, so the catalogue's
//! errors can say where. (Written by hand: the format is this small, and a reader that knows
//! its lines is what the errors need.)

/// One record: its 1-based first line and its fields.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Record {
    pub line: usize,
    pub fields: Vec<String>,
}

/// Splits `text` into records. Blank lines are skipped. The error is (line, message).
pub(crate) fn records(text: &str) -> Result<Vec<Record>, (usize, String)> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let mut out = Vec::new();
    let mut chars = text.chars().peekable();
    let mut line = 1;
    let mut field = String::new();
    let mut fields: Vec<String> = Vec::new();
    let mut start = 1;
    // Whether the current record has any content yet (a blank line is no record).
    let mut started = false;
    while let Some(c) = chars.next() {
        match c {
            '"' if field.is_empty() => {
                started = true;
                let opened = line;
                loop {
                    match chars.next() {
                        None => return Err((opened, "a quoted field is never closed".into())),
                        Some('"') if chars.peek() == Some(&'"') => {
                            chars.next();
                            field.push('"');
                        }
                        Some('"') => break,
                        Some(c) => {
                            if c == '\n' {
                                line += 1;
                            }
                            field.push(c);
                        }
                    }
                }
                match chars.peek() {
                    None | Some(',') | Some('\n') | Some('\r') => {}
                    Some(c) => {
                        return Err((line, format!("`{c}` after a closing quote (expected `,` or the line's end)")));
                    }
                }
                // A quoted empty field still counts as a field that was written.
                if field.is_empty() {
                    field.push('\u{0}');
                }
            }
            '"' => {
                return Err((
                    line,
                    "a quote inside an unquoted field (quote the whole field and double the quote)".into(),
                ));
            }
            ',' => {
                started = true;
                fields.push(std::mem::take(&mut field));
            }
            '\r' if chars.peek() == Some(&'\n') => {}
            '\n' | '\r' => {
                if started || !field.is_empty() {
                    fields.push(std::mem::take(&mut field));
                    out.push(Record {
                        line: start,
                        fields: std::mem::take(&mut fields).into_iter().map(unmark).collect(),
                    });
                }
                started = false;
                line += 1;
                start = line;
            }
            c => {
                started = true;
                field.push(c);
            }
        }
    }
    if started || !field.is_empty() {
        fields.push(field);
        out.push(Record { line: start, fields: fields.into_iter().map(unmark).collect() });
    }
    Ok(out)
}

fn unmark(field: String) -> String {
    if field == "\u{0}" { String::new() } else { field }
}

/// Quotes a field for writing.
pub(crate) fn quote(field: &str) -> String {
    format!("\"{}\"", field.replace('"', "\"\""))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fields(text: &str) -> Vec<(usize, Vec<String>)> {
        records(text).unwrap().into_iter().map(|r| (r.line, r.fields)).collect()
    }

    #[test]
    fn quoted_fields_keep_commas_quotes_and_line_breaks_and_records_keep_their_first_line() {
        let got = fields("a,b\r\n\"x, y\",\"say \"\"hi\"\"\"\n\n\"two\nlines\",\"\"\nlast,one");
        assert_eq!(
            got,
            vec![
                (1, vec!["a".into(), "b".into()]),
                (2, vec!["x, y".into(), "say \"hi\"".into()]),
                (4, vec!["two\nlines".into(), String::new()]),
                (6, vec!["last".into(), "one".into()]),
            ]
        );
    }

    #[test]
    fn malformed_quotes_are_located() {
        assert_eq!(records("a,b\n\"open,c\nd\n").unwrap_err(), (2, "a quoted field is never closed".into()));
        assert_eq!(
            records("a\n\"x\"y,z\n").unwrap_err(),
            (2, "`y` after a closing quote (expected `,` or the line's end)".into())
        );
        assert_eq!(
            records("a\nb\"c\n").unwrap_err().1,
            "a quote inside an unquoted field (quote the whole field and double the quote)"
        );
    }
}
