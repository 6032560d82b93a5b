//! The sweep file (TOML): a base scenario and the parameters to vary, expanded into one
//! checked scenario per run before any run starts.
//!
//! ```toml
//! name = "hopper-load"
//! base = "harmonic-steer.toml"        # relative to this file
//! combine = "grid"                    # every combination ("grid", default) or "zip"
//! [[vary]]
//! key = "unit.hopper.mass"            # unit.<name or index>.<key>[.<key>…], or a section key
//! values = [4536.0, 10070.0, 15604.0]
//! [[vary]]
//! key = "start.speed"
//! range = { from = 2.0, to = 4.0, count = 3 }
//! ```

use anyhow::Context;
use scenario::{Limits, Scenario};
use serde::Deserialize;
use std::path::{Path, PathBuf};

/// The most runs a sweep may expand to.
pub const MAX_RUNS: usize = 100_000;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct File {
    name: Option<String>,
    base: PathBuf,
    #[serde(default)]
    combine: Combine,
    vary: Vec<Vary>,
}

/// How the varied parameters combine.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Combine {
    /// Every combination of the values (a full grid).
    #[default]
    Grid,
    /// The i-th values together (lists of equal length).
    Zip,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Vary {
    key: String,
    values: Option<Vec<f64>>,
    range: Option<Range>,
}

/// `count` evenly spaced values from `from` to `to`, both included.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Range {
    from: f64,
    to: f64,
    count: usize,
}

/// One run of a sweep: its parameter values (in the order of `[[vary]]`) and scenario.
#[derive(Debug, Clone)]
pub struct Case {
    pub values: Vec<f64>,
    pub scenario: Scenario,
}

/// A sweep, expanded and checked.
#[derive(Debug, Clone)]
pub struct Sweep {
    pub name: String,
    pub path: PathBuf,
    /// The varied keys, in order.
    pub keys: Vec<String>,
    pub cases: Vec<Case>,
}

/// One varied parameter: its key and its values, in order.
#[derive(Debug, Clone, PartialEq)]
pub struct Varied {
    pub key: String,
    pub values: Vec<f64>,
}

impl Sweep {
    /// Read a sweep file, expand it and check every run's scenario; any error names the
    /// sweep file, the parameter and the reason, before anything runs.
    pub fn load(path: &Path, limits: &Limits) -> anyhow::Result<Sweep> {
        let at = |what: String| format!("{}: {what}", path.display());
        // As untrusting as a scenario file: a small regular file (--max-scenario-bytes).
        let text = scenario::read_file(path, limits.max_scenario_bytes)?;
        let file: File = toml::from_str(&text).map_err(|e| anyhow::anyhow!(at(e.to_string())))?;
        let base_path = path.parent().unwrap_or(Path::new(".")).join(&file.base);
        let base = Scenario::load_within(&base_path, limits)
            .with_context(|| at(format!("base = {:?}", file.base)))?;
        let mut varied = Vec::new();
        for (i, v) in file.vary.iter().enumerate() {
            let here = |what: String| at(format!("vary[{i}] ({}): {what}", v.key));
            let values = match (&v.values, &v.range) {
                (Some(values), None) => values.clone(),
                (None, Some(r)) => {
                    anyhow::ensure!(
                        r.count >= 1 && r.count <= MAX_RUNS,
                        here(format!("range.count = {} must be 1 to {MAX_RUNS}", r.count))
                    );
                    anyhow::ensure!(
                        r.from.is_finite() && r.to.is_finite(),
                        here("range.from and range.to must be finite".into())
                    );
                    let n = r.count;
                    (0..n)
                        .map(|k| match n {
                            1 => r.from,
                            _ => r.from + (r.to - r.from) * k as f64 / (n - 1) as f64,
                        })
                        .collect()
                }
                _ => anyhow::bail!(here(
                    "give either values = [...] or range = {{ from, to, count }}".into()
                )),
            };
            varied.push(Varied {
                key: v.key.clone(),
                values,
            });
        }
        let name = match file.name {
            Some(n) => n,
            None => path.file_stem().map_or("sweep".into(), |s| {
                scenario::name::from_stem(&s.to_string_lossy(), "sweep")
            }),
        };
        Self::expand(&name, path, &base, &varied, file.combine, limits)
            .map_err(|e| anyhow::anyhow!(at(e)))
    }

    /// The runs of `base` with the parameters `varied`, combined `how`, each checked; an
    /// error names the parameter and the reason (`at` names where the sweep came from).
    pub fn expand(
        name: &str,
        at: &Path,
        base: &Scenario,
        varied: &[Varied],
        how: Combine,
        limits: &Limits,
    ) -> Result<Sweep, String> {
        if let Some(why) = scenario::name::problem(name) {
            return Err(format!("name: {why}"));
        }
        if varied.is_empty() {
            return Err("no [[vary]]: nothing to sweep".into());
        }
        let doc: toml_edit::DocumentMut = base.text.parse().map_err(|e| format!("{e}"))?;
        let mut keys: Vec<String> = Vec::new();
        for (i, v) in varied.iter().enumerate() {
            let here = |what: String| format!("vary[{i}] ({}): {what}", v.key);
            if keys.contains(&v.key) {
                return Err(here("varied twice".into()));
            }
            if v.values.is_empty() {
                return Err(here("no values".into()));
            }
            if !v.values.iter().all(|x| x.is_finite()) {
                return Err(here("every value must be a finite number".into()));
            }
            // The key must be a number in the base scenario: a typo is an error, not a no-op.
            scenario::set_number(&mut doc.clone(), &v.key, v.values[0]).map_err(here)?;
            keys.push(v.key.clone());
        }
        let lists: Vec<Vec<f64>> = varied.iter().map(|v| v.values.clone()).collect();
        let combos = combine(how, &lists)?;
        let mut cases = Vec::with_capacity(combos.len());
        for values in combos {
            let mut d = doc.clone();
            for (k, &x) in keys.iter().zip(&values) {
                scenario::set_number(&mut d, k, x)?;
            }
            let label = label(&keys, &values);
            let mut scenario = Scenario::parse_within(&d.to_string(), &base.path, limits)
                .map_err(|e| format!("the run with {label}: {e}"))?;
            scenario.name = format!("{}-{}", base.name, cases.len());
            cases.push(Case { values, scenario });
        }
        Ok(Sweep {
            name: name.to_string(),
            path: at.to_path_buf(),
            keys,
            cases,
        })
    }
}

/// "key = value, …" for messages (legends name units too: [`crate::units::key_value`]).
pub fn label(keys: &[String], values: &[f64]) -> String {
    let parts: Vec<String> = keys
        .iter()
        .zip(values)
        .map(|(k, v)| format!("{k} = {v}"))
        .collect();
    parts.join(", ")
}

/// Every combination (grid: the first key varies slowest), or the i-th values together.
fn combine(how: Combine, lists: &[Vec<f64>]) -> Result<Vec<Vec<f64>>, String> {
    match how {
        Combine::Zip => {
            let n = lists[0].len();
            if lists.iter().any(|l| l.len() != n) {
                return Err("combine = \"zip\" needs lists of one length".into());
            }
            if n > MAX_RUNS {
                return Err(format!("{n} runs, more than {MAX_RUNS}"));
            }
            Ok((0..n)
                .map(|i| lists.iter().map(|l| l[i]).collect())
                .collect())
        }
        Combine::Grid => {
            let total = lists
                .iter()
                .try_fold(1usize, |n, l| n.checked_mul(l.len()))
                .filter(|&n| n <= MAX_RUNS)
                .ok_or(format!("more than {MAX_RUNS} runs"))?;
            Ok((0..total)
                .map(|mut i| {
                    let mut v = vec![0.0; lists.len()];
                    for (j, l) in lists.iter().enumerate().rev() {
                        v[j] = l[i % l.len()];
                        i /= l.len();
                    }
                    v
                })
                .collect())
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_grid_varies_the_last_key_fastest_and_zip_pairs() {
        let lists = vec![vec![1.0, 2.0], vec![10.0, 20.0, 30.0]];
        let g = combine(Combine::Grid, &lists).unwrap();
        assert_eq!(g.len(), 6);
        assert_eq!(g[0], [1.0, 10.0]);
        assert_eq!(g[1], [1.0, 20.0]);
        assert_eq!(g[5], [2.0, 30.0]);
        assert!(combine(Combine::Zip, &lists).is_err());
        let z = combine(Combine::Zip, &[vec![1.0, 2.0], vec![3.0, 4.0]]).unwrap();
        assert_eq!(z, [[1.0, 3.0], [2.0, 4.0]]);
    }

    /// Issue #26 item 8: zip is held to the same run limit as the grid, and a sweep file
    /// to the size of a scenario file, before anything is expanded.
    #[test]
    fn zip_and_the_file_size_are_bounded() {
        let long = vec![vec![0.5; MAX_RUNS + 1], vec![1.5; MAX_RUNS + 1]];
        let e = combine(Combine::Zip, &long).unwrap_err();
        assert!(e.contains("100001 runs") && e.contains("100000"), "{e}");
        assert_eq!(
            combine(Combine::Zip, &[vec![0.0; MAX_RUNS]]).unwrap().len(),
            MAX_RUNS
        );
        let dir = std::env::temp_dir().join(format!("agritrain-sweep-size-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("big.toml");
        let limits = Limits::default();
        let pad = "#".repeat(limits.max_scenario_bytes as usize + 1);
        std::fs::write(&path, format!("base = \"x.toml\"\n{pad}\n")).unwrap();
        let e = format!("{:#}", Sweep::load(&path, &limits).unwrap_err());
        assert!(
            e.contains("--max-scenario-bytes") && e.contains("big.toml"),
            "{e}"
        );
    }
}
