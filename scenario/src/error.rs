//! What is wrong with a scenario file, as data: the file, the key (dotted, as written in
//! the file), the line and column where the file has them, and the reason.

/// A scenario error: which file, which key, where, what is wrong.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{file}{}: {}{reason}", place(*line, *column), if key.is_empty() { String::new() } else { format!("{key}: ") })]
pub struct ScenarioError {
    pub file: String,
    /// Dotted key, e.g. `run.duration` or `unit[1] (hopper).mass`; empty where none
    /// applies (a file that cannot be read).
    pub key: String,
    /// 1-based line of the key (or of the error) in the file, where it has one.
    pub line: Option<usize>,
    /// 1-based column (in characters) on that line.
    pub column: Option<usize>,
    pub reason: String,
}

/// `:line:column`, `:line` or nothing, as compilers write a place in a file.
fn place(line: Option<usize>, column: Option<usize>) -> String {
    match (line, column) {
        (Some(l), Some(c)) => format!(":{l}:{c}"),
        (Some(l), None) => format!(":{l}"),
        _ => String::new(),
    }
}

impl ScenarioError {
    /// An error of the file as a whole (it cannot be read, or is too large).
    pub fn of_file(file: &str, reason: impl Into<String>) -> ScenarioError {
        ScenarioError {
            file: file.to_string(),
            key: String::new(),
            line: None,
            column: None,
            reason: reason.into(),
        }
    }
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

/// `a.k`, or either alone when the other is empty.
pub(super) fn join(at: &str, key: &str) -> String {
    match (at, key) {
        ("", k) => k.to_string(),
        (a, "") => a.to_string(),
        (a, k) => format!("{a}.{k}"),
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
