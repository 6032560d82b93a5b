//! Where each key of a scenario file is written, so that an error can name the line
//! and column of a key, and the key of a byte offset (a toml error's span, the first
//! byte that is not UTF-8).

use super::error::{join, ScenarioError, UnitProblem};
use std::collections::BTreeMap;
use std::ops::Range;

/// Every table header and key of a text with its dotted path (`unit[1].mass`) and byte
/// offset, in file order.
pub(super) struct Places {
    file: String,
    text: String,
    keys: Vec<(String, usize)>,
}

impl Places {
    /// The places of a file's text (none if it does not parse: then toml's own error
    /// says where, and [`scan_key`] reads the key from the text).
    pub fn new(file: String, text: &str) -> Places {
        let mut keys = Vec::new();
        if let Ok(doc) = toml_edit::ImDocument::parse(text) {
            collect(doc.as_table(), "", &mut keys);
        }
        keys.sort_by_key(|(_, at)| *at);
        Places {
            file,
            text: text.to_string(),
            keys,
        }
    }

    /// The 1-based line and column (in characters) of a byte offset.
    pub fn position(&self, at: usize) -> (usize, usize) {
        position(&self.text, at)
    }

    /// Where a dotted key is written, or else the nearest table above it that is
    /// (`run.output_interval` left out: the `[run]` header).
    fn offset_of(&self, key: &str) -> Option<usize> {
        let mut key = key;
        loop {
            if let Some((_, at)) = self.keys.iter().find(|(k, _)| k == key) {
                return Some(*at);
            }
            key = &key[..key.rfind(['.', '['])?];
        }
    }

    /// The innermost key written at or before a byte offset.
    fn key_at(&self, at: usize) -> Option<&str> {
        self.keys
            .iter()
            .rev()
            .find(|(_, start)| *start <= at)
            .map(|(k, _)| k.as_str())
    }

    /// An error at a byte offset of the file, about `key`.
    pub fn error_at(&self, at: usize, key: &str, reason: impl Into<String>) -> ScenarioError {
        let (line, column) = self.position(at);
        ScenarioError {
            file: self.file.clone(),
            key: key.to_string(),
            line: Some(line),
            column: Some(column),
            reason: reason.into(),
        }
    }

    /// An error at a key of the file (`run.duration`), placed where the key (or the
    /// table above it) is written.
    pub fn error(&self, key: &str, reason: impl Into<String>) -> ScenarioError {
        match self.offset_of(key) {
            Some(at) => self.error_at(at, key, reason),
            None => ScenarioError {
                key: key.to_string(),
                ..ScenarioError::of_file(&self.file, reason)
            },
        }
    }

    /// A failed check asked at `at`, located by the check itself.
    pub fn problem(&self, at: &str, p: impl super::error::Problem) -> ScenarioError {
        let (key, reason) = p.locate(at);
        self.error(&key, reason)
    }

    /// An error of unit `index` of the file, shown as `unit[i] (name).key`, placed at
    /// the key in that unit's table, or else at the table itself.
    pub fn unit_error(&self, u: &UnitProblem) -> ScenarioError {
        let here = format!("unit[{}]", u.index);
        let shown = match &u.name {
            Some(n) => format!("{here} ({n})"),
            None => here.clone(),
        };
        let mut e = self.error(&join(&here, &u.key), u.reason.clone());
        e.key = join(&shown, &u.key);
        e
    }

    /// The dotted key a toml error of this text is about: the key whose value holds its
    /// span (at a table's start, the table), completed by the field the message names
    /// (`unknown field`, `missing field`); without a span, that field; else empty.
    pub fn toml_key(&self, e: &toml::de::Error) -> String {
        let m = e.message();
        let field = m.split('`').nth(1).filter(|_| {
            ["unknown field", "missing field", "duplicate field"]
                .iter()
                .any(|p| m.starts_with(p))
        });
        let Some(span) = e.span() else {
            return field.unwrap_or_default().to_string();
        };
        let key = if self.starts_table(span.start) {
            scan_table(&self.text, span.start).unwrap_or_default()
        } else {
            self.key_at(span.start)
                .map(String::from)
                .or_else(|| scan_key(&self.text, span.start))
                .unwrap_or_default()
        };
        match field {
            Some(f) if key != f && !key.ends_with(&format!(".{f}")) => join(&key, f),
            _ => key,
        }
    }

    /// Whether the document or a table header (`[run]`, `[[unit]]`, not an array value)
    /// begins at this offset.
    fn starts_table(&self, at: usize) -> bool {
        let Some(rest) = self.text.get(at..) else {
            return false;
        };
        let line_start = self.text[..at].rfind('\n').map_or(0, |i| i + 1);
        at == 0 || rest.starts_with('[') && self.text[line_start..at].trim().is_empty()
    }

    /// A toml error of the whole file, placed at its span; a field missing from the
    /// document itself has no place.
    pub fn file_error(&self, e: &toml::de::Error) -> ScenarioError {
        let key = self.toml_key(e);
        let reason = one_line(e.message());
        let at_document = |s: &Range<usize>| {
            s.start == 0 && !key.contains(['.', '[']) && e.message().starts_with("missing field")
        };
        match e.span() {
            Some(s) if !at_document(&s) => self.error_at(s.start, &key, reason),
            _ => self.error(&key, reason),
        }
    }
}

/// A toml message on one line (its parser adds lines of what it expected).
pub(super) fn one_line(message: &str) -> String {
    let lines: Vec<&str> = message.trim().lines().map(str::trim).collect();
    lines.join("; ")
}

/// The 1-based line and column (in characters) of a byte offset of a text.
pub(super) fn position(text: &str, at: usize) -> (usize, usize) {
    let mut at = at.min(text.len());
    while !text.is_char_boundary(at) {
        at -= 1;
    }
    let before = &text[..at];
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    (
        before.matches('\n').count() + 1,
        before[line_start..].chars().count() + 1,
    )
}

/// Every header and key below `table`, with its dotted path and where it is written.
fn collect(table: &toml_edit::Table, prefix: &str, out: &mut Vec<(String, usize)>) {
    for (k, item) in table.iter() {
        let path = join(prefix, k);
        let start = table
            .key(k)
            .and_then(toml_edit::Key::span)
            .or_else(|| item.span())
            .map(|s: Range<usize>| s.start);
        match item {
            toml_edit::Item::Table(t) => {
                if let Some(s) = t.span().or_else(|| start.map(|s| s..s)) {
                    out.push((path.clone(), s.start));
                }
                collect(t, &path, out);
            }
            toml_edit::Item::ArrayOfTables(a) => {
                for (i, t) in a.iter().enumerate() {
                    let path = format!("{path}[{i}]");
                    if let Some(s) = t.span() {
                        out.push((path.clone(), s.start));
                    }
                    collect(t, &path, out);
                }
            }
            toml_edit::Item::Value(toml_edit::Value::InlineTable(t)) => {
                if let Some(s) = start {
                    out.push((path.clone(), s));
                }
                for (k, v) in t.iter() {
                    let at = t.key(k).and_then(toml_edit::Key::span).or_else(|| v.span());
                    if let Some(s) = at {
                        out.push((join(&path, k), s.start));
                    }
                }
            }
            _ => {
                if let Some(s) = start {
                    out.push((path, s));
                }
            }
        }
    }
}

/// The last table header at or before a byte offset, read from the text (`run`, the
/// n-th `[[unit]]` as `unit[n]`); works on text that does not parse.
fn scan_table(text: &str, at: usize) -> Option<String> {
    let mut at = at.min(text.len());
    while !text.is_char_boundary(at) {
        at -= 1;
    }
    let end = text[at..].find('\n').map_or(text.len(), |i| at + i);
    let mut table = None;
    let mut arrays: BTreeMap<String, usize> = BTreeMap::new();
    for l in text[..end].lines().map(str::trim) {
        if let Some(name) = l.strip_prefix("[[").and_then(|l| l.split_once("]]")) {
            let n = arrays.entry(name.0.trim().to_string()).or_insert(0);
            table = Some(format!("{}[{}]", name.0.trim(), *n));
            *n += 1;
        } else if let Some(name) = l.strip_prefix('[').and_then(|l| l.split_once(']')) {
            table = Some(name.0.trim().to_string());
        }
    }
    table
}

/// The key at a byte offset of a text that does not parse, read from the text: the
/// last table header above and the key of the line.
pub(super) fn scan_key(text: &str, at: usize) -> Option<String> {
    let mut at = at.min(text.len());
    while !text.is_char_boundary(at) {
        at -= 1;
    }
    let line_start = text[..at].rfind('\n').map_or(0, |i| i + 1);
    let line = text[line_start..].lines().next().unwrap_or_default();
    let key = line
        .split_once('=')
        .map(|(k, _)| k.trim().trim_matches('"').to_string())
        .filter(|k| !k.is_empty() && !k.starts_with('['));
    let table = if line.trim_start().starts_with('[') {
        scan_table(text, at)
    } else {
        scan_table(text, line_start.saturating_sub(1)).filter(|_| line_start > 0)
    };
    match (table, key) {
        (None, None) => None,
        (t, Some(k)) => Some(join(t.as_deref().unwrap_or(""), &k)),
        (Some(t), None) => Some(t),
    }
}
