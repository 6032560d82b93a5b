//! Shared helpers of the integration tests.

pub mod netns;
pub mod relay;

use std::path::{Path, PathBuf};

/// The workspace root.
pub fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// A shipped scenario file.
pub fn scenario(name: &str) -> PathBuf {
    root().join("scenarios").join(format!("{name}.toml"))
}

/// A fresh, empty folder for one test's outputs.
pub fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("agritrain-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A CSV file as its header and rows of numbers.
pub fn read_csv(path: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap().split(',').map(String::from).collect();
    let rows = lines
        .map(|l| l.split(',').map(|v| v.parse::<f64>().unwrap()).collect())
        .collect();
    (header, rows)
}

/// A scenario file with a shorter duration, written into `dir` (a ground grid's file
/// named by its absolute path, so that it is found from there).
pub fn shortened(name: &str, duration: f64, dir: &Path) -> PathBuf {
    let text = std::fs::read_to_string(scenario(name)).unwrap();
    let folder = scenario(name).parent().unwrap().to_path_buf();
    let mut out = String::new();
    for line in text.lines() {
        if let Some(file) = line
            .trim_start()
            .strip_prefix("file = \"")
            .and_then(|rest| rest.split('"').next())
        {
            let absolute = folder.join(file);
            out.push_str(&format!("file = {:?}\n", absolute.display().to_string()));
        } else if line.trim_start().starts_with("duration =") {
            out.push_str(&format!("duration = {duration}\n"));
        } else if line.trim_start().starts_with("steady_from =") {
            out.push_str(&format!("steady_from = {}\n", duration / 2.0));
        } else {
            out.push_str(line);
            out.push('\n');
        }
    }
    let path = dir.join(format!("{name}.toml"));
    std::fs::write(&path, out).unwrap();
    path
}

/// Build the real binaries once per test process (cargo test builds only test harnesses
/// of other packages' binaries) and return the folder holding them.
pub fn binaries() -> PathBuf {
    static BUILT: std::sync::OnceLock<PathBuf> = std::sync::OnceLock::new();
    BUILT
        .get_or_init(|| {
            let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
            let mut build = std::process::Command::new(cargo);
            // Binaries and tests of the whole workspace: the same profile and feature
            // set as `cargo test --workspace`, so only the binaries themselves are
            // linked here. Without the variables cargo sets for this test process:
            // some build scripts (ring's) rerun when CARGO_MANIFEST_DIR changes, which
            // would rebuild half the dependency tree twice per test run.
            for (k, _) in std::env::vars_os() {
                let k = k.to_string_lossy().into_owned();
                if k.starts_with("CARGO_")
                    && !matches!(k.as_str(), "CARGO_HOME" | "CARGO_TARGET_DIR")
                {
                    build.env_remove(k);
                }
            }
            let status = build
                .current_dir(root())
                .args(["build", "--workspace", "--bins", "--tests"])
                .status()
                .expect("running cargo build");
            assert!(status.success(), "building the binaries failed");
            let exe = std::env::current_exe().unwrap();
            exe.parent().unwrap().parent().unwrap().to_path_buf()
        })
        .clone()
}

/// Text of a file.
pub fn text(path: &Path) -> String {
    std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// Largest difference between two CSVs of equal shape, relative to each column's range.
pub fn max_relative_difference(a: &Path, b: &Path) -> f64 {
    let ((ha, ra), (hb, rb)) = (read_csv(a), read_csv(b));
    assert_eq!(ha, hb, "headers differ");
    assert_eq!(ra.len(), rb.len(), "row counts differ");
    let mut worst: f64 = 0.0;
    for c in 0..ha.len() {
        let col: Vec<f64> = ra.iter().map(|r| r[c]).collect();
        let range = col.iter().cloned().fold(f64::MIN, f64::max)
            - col.iter().cloned().fold(f64::MAX, f64::min);
        for (x, y) in ra.iter().zip(&rb) {
            let d = (x[c] - y[c]).abs();
            worst = worst.max(if range > 0.0 { d / range } else { d });
        }
    }
    worst
}
