//! Reading BT.CPP XML (format 4, and format-3 files BT.CPP 4 still accepts) and writing it back.

use crate::model::escape;
use crate::{BtError, NodeModel};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// One element of a `<BehaviorTree>`, as written in the file.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct XmlElement {
    pub tag: String,
    pub attributes: Vec<(String, String)>,
    pub children: Vec<XmlElement>,
    pub line: usize,
}

impl XmlElement {
    pub(crate) fn attribute(&self, name: &str) -> Option<&str> {
        self.attributes.iter().find(|(k, _)| k == name).map(|(_, v)| v.as_str())
    }
}

/// A `<BehaviorTree ID="…">` and where it came from.
#[derive(Clone, Debug)]
pub(crate) struct TreeDefinition {
    pub id: String,
    pub root: XmlElement,
    pub file: Arc<PathBuf>,
    pub line: usize,
}

pub(crate) struct ParsedDocument {
    pub main_tree: Option<String>,
    pub includes: Vec<(String, usize)>,
    pub trees: Vec<TreeDefinition>,
    pub models: Vec<NodeModel>,
    pub warnings: Vec<String>,
}

fn is_entity(rest: &str) -> bool {
    // An entity name is short: stop at the first character that cannot be part of one.
    let Some(end) = rest[1..].find(|c: char| !(c.is_ascii_alphanumeric() || c == '#')).map(|i| i + 1) else {
        return false;
    };
    if !rest[end..].starts_with(';') {
        return false;
    }
    let name = &rest[1..end];
    match name {
        "amp" | "lt" | "gt" | "quot" | "apos" => true,
        _ => {
            if let Some(hex) = name.strip_prefix("#x").or_else(|| name.strip_prefix("#X")) {
                !hex.is_empty() && hex.chars().all(|c| c.is_ascii_hexdigit())
            } else if let Some(dec) = name.strip_prefix('#') {
                !dec.is_empty() && dec.chars().all(|c| c.is_ascii_digit())
            } else {
                false
            }
        }
    }
}

/// Escapes what tinyxml2 (BT.CPP's parser) tolerates and strict XML does not: a bare `&`
/// anywhere and `<` inside attribute values (`_skipIf="a < b"`). Only characters are
/// inserted, never newlines, so line numbers stay those of the original file.
/// Returns the repaired text and the 1-based lines that needed it.
pub(crate) fn repair(text: &str) -> (String, Vec<usize>) {
    #[derive(PartialEq)]
    enum State {
        Text,
        Tag,
        Value(char),
    }
    let mut out = String::with_capacity(text.len() + 16);
    let mut lines = Vec::new();
    let mut line = 1;
    let mut state = State::Text;
    let mut i = 0;
    let note = |line: usize, lines: &mut Vec<usize>| {
        if lines.last() != Some(&line) {
            lines.push(line);
        }
    };
    while i < text.len() {
        let rest = &text[i..];
        if state == State::Text {
            let mut skipped = false;
            for (open, close) in [("<!--", "-->"), ("<![CDATA[", "]]>"), ("<?", "?>"), ("<!", ">")] {
                if rest.starts_with(open) {
                    let end = rest.find(close).map_or(rest.len(), |e| e + close.len());
                    let chunk = &rest[..end];
                    line += chunk.matches('\n').count();
                    out.push_str(chunk);
                    i += end;
                    skipped = true;
                    break;
                }
            }
            if skipped {
                continue;
            }
        }
        let c = rest.chars().next().unwrap_or('\0');
        match (&state, c) {
            (_, '\n') => line += 1,
            (State::Text, '<') => state = State::Tag,
            (State::Tag, '"' | '\'') => state = State::Value(c),
            (State::Tag, '>') => state = State::Text,
            (State::Value(q), _) if c == *q => state = State::Tag,
            (State::Value(_), '<') => {
                out.push_str("&lt;");
                note(line, &mut lines);
                i += 1;
                continue;
            }
            (State::Text | State::Value(_), '&') if !is_entity(rest) => {
                out.push_str("&amp;");
                note(line, &mut lines);
                i += 1;
                continue;
            }
            _ => {}
        }
        out.push(c);
        i += c.len_utf8();
    }
    (out, lines)
}

/// The elements still open at the end of `text` (outermost first) with their 1-based lines: a
/// tag scan that skips comments, CDATA, declarations and quoted attribute values. Only used to
/// explain a file that ends too early, so it need not validate anything.
fn open_elements(text: &str) -> Vec<(String, usize)> {
    let bytes = text.as_bytes();
    let mut open: Vec<(String, usize)> = Vec::new();
    let (mut i, mut line) = (0, 1);
    let name_end = |from: usize| {
        bytes[from..]
            .iter()
            .position(|b| b.is_ascii_whitespace() || matches!(b, b'>' | b'/'))
            .map_or(bytes.len(), |p| from + p)
    };
    while i < bytes.len() {
        if bytes[i] == b'\n' {
            line += 1;
        }
        if bytes[i] != b'<' {
            i += 1;
            continue;
        }
        let rest = &text[i..];
        let skip = [("<!--", "-->"), ("<![CDATA[", "]]>"), ("<?", "?>"), ("<!", ">")]
            .iter()
            .find(|(open, _)| rest.starts_with(open))
            .map(|(_, close)| rest.find(close).map_or(rest.len(), |e| e + close.len()));
        if let Some(length) = skip {
            line += rest[..length].matches('\n').count();
            i += length;
            continue;
        }
        if rest.starts_with("</") {
            open.pop();
            i += 2;
            continue;
        }
        let end = name_end(i + 1);
        let (tag, tag_line) = (text[i + 1..end].to_string(), line);
        // To the tag's `>`, outside quotes, counting lines.
        let (mut j, mut quote) = (end, None);
        while j < bytes.len() {
            match (quote, bytes[j]) {
                (_, b'\n') => line += 1,
                (None, b'"' | b'\'') => quote = Some(bytes[j]),
                (Some(q), b) if b == q => quote = None,
                (None, b'>') => break,
                _ => {}
            }
            j += 1;
        }
        if j >= bytes.len() || bytes[j - 1] != b'/' {
            open.push((tag, tag_line));
        }
        i = j + 1;
    }
    open
}

fn convert(node: roxmltree::Node<'_, '_>, doc: &roxmltree::Document<'_>) -> XmlElement {
    XmlElement {
        tag: node.tag_name().name().to_string(),
        attributes: node.attributes().map(|a| (a.name().to_string(), a.value().to_string())).collect(),
        children: node.children().filter(|c| c.is_element()).map(|c| convert(c, doc)).collect(),
        line: doc.text_pos_at(node.range().start).row as usize,
    }
}

pub(crate) fn parse_document(text: &str, file: &Path) -> Result<ParsedDocument, BtError> {
    let (repaired, repaired_lines) = repair(text);
    let mut warnings: Vec<String> = repaired_lines
        .iter()
        .map(|l| {
            format!(
                "{}:{l}: bare `&` or `<` in XML escaped (BT.CPP's tinyxml2 accepts it; strict XML does not, write `&amp;&amp;` or `&lt;`)",
                file.display()
            )
        })
        .collect();
    let options = roxmltree::ParsingOptions { allow_dtd: true, ..Default::default() };
    let doc = roxmltree::Document::parse_with_options(&repaired, options).map_err(|e| match e {
        // roxmltree puts this at 1:1; the file breaks where it ends, inside the open elements.
        roxmltree::Error::UnclosedRootNode => {
            let last_line = repaired.lines().count().max(1);
            let open: Vec<String> = open_elements(&repaired)
                .iter()
                .rev()
                .take(3)
                .map(|(tag, line)| format!("<{tag}> (line {line})"))
                .collect();
            BtError::Xml {
                file: file.to_path_buf(),
                line: last_line,
                message: format!("the file ends with {} still open; is it truncated?", open.join(" inside ")),
            }
        }
        e => BtError::Xml { file: file.to_path_buf(), line: e.pos().row as usize, message: e.to_string() },
    })?;
    let root = doc.root_element();
    let line_of = |n: roxmltree::Node<'_, '_>| doc.text_pos_at(n.range().start).row as usize;
    if root.tag_name().name() != "root" {
        return Err(BtError::Format {
            file: file.to_path_buf(),
            line: line_of(root),
            message: format!("the first element must be <root>, found <{}>", root.tag_name().name()),
        });
    }
    match root.attribute("BTCPP_format") {
        None => warnings.push(format!(
            "{}:{}: <root> has no BTCPP_format attribute; read as format 4 (BT.CPP 4 warns the same)",
            file.display(),
            line_of(root)
        )),
        Some("4") => {}
        Some(other) => warnings.push(format!(
            "{}:{}: BTCPP_format=\"{other}\"; read with format-4 rules",
            file.display(),
            line_of(root)
        )),
    }
    let file_arc = Arc::new(file.to_path_buf());
    let mut parsed = ParsedDocument {
        main_tree: root.attribute("main_tree_to_execute").map(|s| s.trim().to_string()),
        includes: Vec::new(),
        trees: Vec::new(),
        models: Vec::new(),
        warnings: Vec::new(),
    };
    let mut anonymous = 0;
    for child in root.children().filter(|c| c.is_element()) {
        let line = line_of(child);
        match child.tag_name().name() {
            "include" => {
                if child.attribute("ros_pkg").is_some() {
                    return Err(BtError::Format {
                        file: file.to_path_buf(),
                        line,
                        message: "<include ros_pkg=…> needs ROS package lookup, which ferrobot does not do; use a relative path".into(),
                    });
                }
                let path = child.attribute("path").ok_or_else(|| BtError::Format {
                    file: file.to_path_buf(),
                    line,
                    message: "<include> needs a path attribute".into(),
                })?;
                parsed.includes.push((path.to_string(), line));
            }
            "BehaviorTree" => {
                let id = match child.attribute("ID") {
                    Some(id) => id.to_string(),
                    None => {
                        anonymous += 1;
                        if anonymous == 1 { "MainTree".to_string() } else { format!("MainTree{anonymous}") }
                    }
                };
                let elements: Vec<_> =
                    child.children().filter(|c| c.is_element() && c.tag_name().name() != "Metadata").collect();
                if elements.len() != 1 {
                    return Err(BtError::Format {
                        file: file.to_path_buf(),
                        line,
                        message: format!(
                            "<BehaviorTree ID=\"{id}\"> must have exactly 1 child, found {}",
                            elements.len()
                        ),
                    });
                }
                if parsed.trees.iter().any(|t| t.id == id) {
                    return Err(BtError::Format {
                        file: file.to_path_buf(),
                        line,
                        message: format!("BehaviorTree ID `{id}` is defined twice"),
                    });
                }
                parsed.trees.push(TreeDefinition {
                    id,
                    root: convert(elements[0], &doc),
                    file: file_arc.clone(),
                    line,
                });
            }
            "TreeNodesModel" => {
                for m in child.children().filter(|c| c.is_element()) {
                    match NodeModel::from_xml(m) {
                        Some(model) => parsed.models.push(model),
                        None => parsed.warnings.push(format!(
                            "{}:{}: <{}> in <TreeNodesModel> ignored (needs a kind tag and an ID)",
                            file.display(),
                            line_of(m),
                            m.tag_name().name()
                        )),
                    }
                }
            }
            other => parsed.warnings.push(format!("{}:{line}: <{other}> under <root> ignored", file.display())),
        }
    }
    warnings.append(&mut parsed.warnings);
    parsed.warnings = warnings;
    Ok(parsed)
}

fn write_element(out: &mut String, element: &XmlElement, depth: usize) {
    let indent = "  ".repeat(depth);
    let _ = write!(out, "{indent}<{}", element.tag);
    for (k, v) in &element.attributes {
        let _ = write!(out, " {k}=\"{}\"", escape(v));
    }
    if element.children.is_empty() {
        out.push_str("/>\n");
        return;
    }
    out.push_str(">\n");
    for child in &element.children {
        write_element(out, child, depth + 1);
    }
    let _ = writeln!(out, "{indent}</{}>", element.tag);
}

/// Writes trees (and the models of non-built-in nodes) as one BT.CPP format-4 document.
pub(crate) fn write_document(trees: &[&TreeDefinition], main_tree: Option<&str>, models: &[&NodeModel]) -> String {
    let mut out = String::from("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<root BTCPP_format=\"4\"");
    if let Some(main) = main_tree {
        let _ = write!(out, " main_tree_to_execute=\"{}\"", escape(main));
    }
    out.push_str(">\n");
    for tree in trees {
        let _ = writeln!(out, "  <BehaviorTree ID=\"{}\">", escape(&tree.id));
        write_element(&mut out, &tree.root, 2);
        out.push_str("  </BehaviorTree>\n");
    }
    if !models.is_empty() {
        out.push_str("  <TreeNodesModel>\n");
        for model in models {
            out.push_str(&model.to_xml("    "));
        }
        out.push_str("  </TreeNodesModel>\n");
    }
    out.push_str("</root>\n");
    out
}
