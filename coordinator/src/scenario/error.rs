//! What is wrong with a scenario file, as data: the file, the key (dotted, as written in
//! the file), the line where the file has one, and the reason.

use std::collections::BTreeMap;
use std::ops::Range;

/// A scenario error: which file, which key, which line, what is wrong.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{file}: {key}: {reason}{}", line.map(|n| format!(" (line {n})")).unwrap_or_default())]
pub struct ScenarioError {
    pub file: String,
    /// Dotted key, e.g. `run.duration` or `unit[1] (hopper).mass`; `-` where none applies.
    pub key: String,
    /// 1-based line of the key (or of the error) in the file, where it has one.
    pub line: Option<usize>,
    pub reason: String,
}

/// A check that failed with its own key (relative to where it was asked) and reason.
pub(super) trait Problem {
    /// The key below `at` (or `at` itself) and the reason.
    fn locate(self, at: &str) -> (String, String);
}

/// A reason alone: the key is where the check was asked.
impl Problem for String {
    fn locate(self, at: &str) -> (String, String) {
        (at.to_string(), self)
    }
}

/// A key below `at` and a reason.
impl<K: AsRef<str>> Problem for (K, String) {
    fn locate(self, at: &str) -> (String, String) {
        (join(at, self.0.as_ref()), self.1)
    }
}

/// A validator's key (below `at`, or already starting with it) and reason.
impl Problem for dynamics::ParamError {
    fn locate(self, at: &str) -> (String, String) {
        let key = if self.key == at || self.key.starts_with(&format!("{at}.")) {
            self.key
        } else {
            join(at, &self.key)
        };
        (key, self.reason)
    }
}

fn join(at: &str, key: &str) -> String {
    match (at, key) {
        ("", k) => k.to_string(),
        (a, "") => a.to_string(),
        (a, k) => format!("{a}.{k}"),
    }
}

/// Where each key of a scenario file is written: every table header and key with its
/// dotted path (`unit[1].mass`) and byte offset, in file order. Built from the file's
/// text, so errors can name a line for a key and a key for a byte offset.
pub(super) struct Places {
    file: String,
    text: String,
    keys: Vec<(String, usize)>,
}

impl Places {
    /// The places of a file's text (none if it does not parse: then toml's own error
    /// says where).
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

    /// The 1-based line of a byte offset.
    fn line_at(&self, at: usize) -> usize {
        let at = at.min(self.text.len());
        self.text.as_bytes()[..at]
            .iter()
            .filter(|b| **b == b'\n')
            .count()
            + 1
    }

    /// The line of a dotted key, if the file writes it.
    pub fn line_of(&self, key: &str) -> Option<usize> {
        self.keys
            .iter()
            .find(|(k, _)| k == key)
            .map(|(_, at)| self.line_at(*at))
    }

    /// The innermost key written at or before a byte offset.
    fn key_at(&self, at: usize) -> Option<&str> {
        self.keys
            .iter()
            .rev()
            .find(|(_, start)| *start <= at)
            .map(|(k, _)| k.as_str())
    }

    /// An error at a key of the file (`run.duration`), with its line if written there.
    pub fn error(&self, key: &str, reason: impl Into<String>) -> ScenarioError {
        ScenarioError {
            file: self.file.clone(),
            key: key.to_string(),
            line: self.line_of(key),
            reason: reason.into(),
        }
    }

    /// A failed check asked at `at`, located by the check itself.
    pub fn problem(&self, at: &str, p: impl Problem) -> ScenarioError {
        let (key, reason) = p.locate(at);
        self.error(&key, reason)
    }

    /// An error of unit `index` of the file, shown as `unit[i] (name).key`, with the
    /// line of the key in that unit's table, or else of the table itself.
    pub fn unit_error(&self, u: &UnitProblem) -> ScenarioError {
        let here = format!("unit[{}]", u.index);
        let shown = match &u.name {
            Some(n) => format!("{here} ({n})"),
            None => here.clone(),
        };
        let line = self
            .line_of(&join(&here, &u.key))
            .or_else(|| self.line_of(&here));
        ScenarioError {
            file: self.file.clone(),
            key: join(&shown, &u.key),
            line,
            reason: u.reason.clone(),
        }
    }

    /// A toml error: its line and key from its span where it has one; otherwise the key
    /// it names in backticks (`unknown field `mas``).
    fn toml_error(&self, e: &toml::de::Error) -> (String, Option<usize>) {
        let named = || e.message().split('`').nth(1).unwrap_or("-").to_string();
        match e.span() {
            Some(s) => {
                let key = match self.key_at(s.start) {
                    Some(k) => self.refine(k, e),
                    None => scan_key(&self.text, s.start).unwrap_or_else(named),
                };
                (key, Some(self.line_at(s.start)))
            }
            None => (named(), None),
        }
    }

    /// A key from a span, completed by the field a message names when the span is the
    /// table holding it (`unknown field `colour`` or `missing field `speed`` at `[start]`).
    fn refine(&self, key: &str, e: &toml::de::Error) -> String {
        let m = e.message();
        match m.split('`').nth(1) {
            Some(field)
                if (m.starts_with("unknown field") || m.starts_with("missing field"))
                    && !key.ends_with(&format!(".{field}"))
                    && key != field =>
            {
                join(key, field)
            }
            _ => key.to_string(),
        }
    }

    /// A toml error of the whole file.
    pub fn file_error(&self, e: &toml::de::Error) -> ScenarioError {
        let (key, line) = self.toml_error(e);
        ScenarioError {
            file: self.file.clone(),
            key,
            line,
            reason: e.message().trim().to_string(),
        }
    }
}

/// An error found while resolving a unit: its index, its name if known, the key in its
/// table and the reason.
#[derive(Debug, Clone)]
pub(super) struct UnitProblem {
    pub index: usize,
    pub name: Option<String>,
    pub key: String,
    pub reason: String,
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

/// The key at a byte offset of a file that does not parse, read from the text: the
/// last table header above (`[run]`, the n-th `[[unit]]`) and the key of the line.
fn scan_key(text: &str, at: usize) -> Option<String> {
    let at = at.min(text.len());
    let line_start = text[..at].rfind('\n').map_or(0, |i| i + 1);
    let line = text[line_start..].lines().next().unwrap_or_default();
    let key = line.split_once('=').map(|(k, _)| k.trim().to_string());
    let mut table = String::new();
    let mut arrays: BTreeMap<String, usize> = BTreeMap::new();
    for l in text[..line_start].lines().map(str::trim) {
        if let Some(name) = l.strip_prefix("[[").and_then(|l| l.split_once("]]")) {
            let n = arrays.entry(name.0.trim().to_string()).or_insert(0);
            table = format!("{}[{}]", name.0.trim(), *n);
            *n += 1;
        } else if let Some(name) = l.strip_prefix('[').and_then(|l| l.split_once(']')) {
            table = name.0.trim().to_string();
        }
    }
    match (table.is_empty(), key) {
        (true, None) => None,
        (_, Some(k)) => Some(join(&table, &k)),
        (false, None) => Some(table),
    }
}
