//! Names of scenarios, sweeps and units are identifiers. They become folder and file
//! names (the run folder, a node's log) and the prefixes of CSV columns, so a name holds
//! letters, digits, `-`, `_` and `.` only: no path separator, no `..`, no control
//! character, nothing a CSV header splits on.

/// The longest name [characters].
pub const MAX_LEN: usize = 64;

/// Why `name` is not an identifier, or `None` if it is one.
pub fn problem(name: &str) -> Option<String> {
    if name.is_empty() {
        return Some("is empty: a name is an identifier".into());
    }
    if name.chars().count() > MAX_LEN {
        return Some(format!(
            "is {} characters long, more than the {MAX_LEN} a name may have",
            name.chars().count()
        ));
    }
    if let Some(c) = name.chars().find(|&c| !allowed(c)) {
        return Some(format!(
            "{name:?} holds {c:?}: a name holds only letters, digits, `-`, `_` and `.` (it becomes folder, file and column names)"
        ));
    }
    if name.starts_with('.') || name.contains("..") {
        return Some(format!(
            "{name:?} starts with a dot or holds `..`: a name may not lead out of its folder or hide in it"
        ));
    }
    None
}

/// A name from a file's stem: every character a name may not hold becomes `-`, a
/// leading dot goes, and what is left is cut to [`MAX_LEN`] (`fallback` if nothing is).
pub fn from_stem(stem: &str, fallback: &str) -> String {
    let mut name: String = stem
        .chars()
        .map(|c| if allowed(c) { c } else { '-' })
        .take(MAX_LEN)
        .collect();
    while name.contains("..") {
        name = name.replace("..", ".");
    }
    let name = name.trim_start_matches('.');
    if name.is_empty() {
        fallback.into()
    } else {
        name.into()
    }
}

fn allowed(c: char) -> bool {
    c.is_alphanumeric() || matches!(c, '-' | '_' | '.')
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_that_leave_their_folder_or_split_a_csv_are_refused() {
        for bad in [
            "",
            "../../x",
            "/etc/x",
            "a/b",
            "a\\b",
            "..",
            ".hidden",
            "a..b",
            "a,b",
            "a\nb",
            "a\u{7}b",
            "a b",
            "tab\tname",
            "a\"b",
            "\u{202e}evil",
        ] {
            assert!(problem(bad).is_some(), "{bad:?} was taken for a name");
        }
        assert!(problem(&"x".repeat(MAX_LEN + 1)).is_some());
        for good in [
            "tractor",
            "seeder2",
            "harmonic-steer",
            "jd_8345r",
            "v1.2",
            "Sämaschine",
        ] {
            assert_eq!(problem(good), None, "{good:?}");
        }
    }

    #[test]
    fn a_stem_becomes_a_name() {
        assert_eq!(from_stem("my run, 2", "s"), "my-run--2");
        assert_eq!(from_stem("..x..y", "s"), "x.y");
        assert_eq!(from_stem("...", "s"), "s");
        for stem in ["a/../b", "..", "\u{0}", "a,b\n"] {
            assert_eq!(problem(&from_stem(stem, "s")), None, "{stem:?}");
        }
    }
}
