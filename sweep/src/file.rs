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

impl Sweep {
    /// Read a sweep file, expand it and check every run's scenario; any error names the
    /// sweep file, the parameter and the reason, before anything runs.
    pub fn load(path: &Path, limits: &Limits) -> anyhow::Result<Sweep> {
        let at = |what: String| format!("{}: {what}", path.display());
        // As untrusting as a scenario file: a small regular file (--max-scenario-bytes).
        let text = scenario::read_file(path, limits.max_scenario_bytes)?;
        let file: File = toml::from_str(&text).map_err(|e| anyhow::anyhow!(at(e.to_string())))?;
        anyhow::ensure!(
            !file.vary.is_empty(),
            at("no [[vary]]: nothing to sweep".into())
        );
        let base_path = path.parent().unwrap_or(Path::new(".")).join(&file.base);
        let base = Scenario::load_within(&base_path, limits)
            .with_context(|| at(format!("base = {:?}", file.base)))?;
        let table: toml::Table = toml::from_str(&base.text)?;
        let mut keys = Vec::new();
        let mut lists = Vec::new();
        for (i, v) in file.vary.iter().enumerate() {
            let here = |what: String| at(format!("vary[{i}] ({}): {what}", v.key));
            anyhow::ensure!(!keys.contains(&v.key), here("varied twice".into()));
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
            anyhow::ensure!(!values.is_empty(), here("no values".into()));
            anyhow::ensure!(
                values.iter().all(|x| x.is_finite()),
                here("every value must be a finite number".into())
            );
            // The key must be a number in the base scenario: a typo is an error, not a no-op.
            let mut probe = table.clone();
            set(&mut probe, &v.key, values[0]).map_err(|e| anyhow::anyhow!(here(e)))?;
            keys.push(v.key.clone());
            lists.push(values);
        }
        let combos = combine(file.combine, &lists).map_err(|e| anyhow::anyhow!(at(e)))?;
        let mut cases = Vec::with_capacity(combos.len());
        for values in combos {
            let mut t = table.clone();
            for (k, &x) in keys.iter().zip(&values) {
                set(&mut t, k, x).map_err(|e| anyhow::anyhow!(at(e)))?;
            }
            let label = label(&keys, &values);
            let mut scenario = Scenario::parse_within(&toml::to_string(&t)?, &base_path, limits)
                .map_err(|e| anyhow::anyhow!(at(format!("the run with {label}: {e}"))))?;
            scenario.name = format!("{}-{}", base.name, cases.len());
            cases.push(Case { values, scenario });
        }
        Ok(Sweep {
            name: match file.name {
                Some(n) => match scenario::name::problem(&n) {
                    Some(why) => anyhow::bail!(at(format!("name: {why}"))),
                    None => n,
                },
                None => path.file_stem().map_or("sweep".into(), |s| {
                    scenario::name::from_stem(&s.to_string_lossy(), "sweep")
                }),
            },
            path: path.to_path_buf(),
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

/// Set the number at `key` in a scenario table: `unit.<name or index>.<key>…` or
/// `<section>.<key>…`. The key must hold a number already.
fn set(table: &mut toml::Table, key: &str, x: f64) -> Result<(), String> {
    let mut parts = key.split('.');
    let first = parts.next().unwrap_or_default();
    let mut here: &mut toml::Value = if first == "unit" {
        let which = parts
            .next()
            .ok_or("unit.<name or index>.<key> names no unit")?;
        let units = table
            .get_mut("unit")
            .and_then(|u| u.as_array_mut())
            .ok_or("the base scenario has no [[unit]]")?;
        let i = match which.parse::<usize>() {
            Ok(i) => i,
            Err(_) => units
                .iter()
                .position(|u| u.get("name").and_then(|n| n.as_str()) == Some(which))
                .ok_or(format!("no unit named {which:?} in the base scenario"))?,
        };
        units
            .get_mut(i)
            .ok_or(format!("no unit {i} in the base scenario"))?
    } else {
        table
            .get_mut(first)
            .ok_or(format!("no [{first}] in the base scenario"))?
    };
    for p in parts {
        here = here
            .get_mut(p)
            .ok_or(format!("no key {p:?} at {key} in the base scenario"))?;
    }
    match here {
        toml::Value::Float(_) | toml::Value::Integer(_) => {
            *here = toml::Value::Float(x);
            Ok(())
        }
        other => Err(format!(
            "{key} is {} in the base scenario, not a number",
            other.type_str()
        )),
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

    #[test]
    fn keys_are_found_by_unit_name_or_index_and_typos_refused() {
        let mut t: toml::Table = toml::from_str(
            "[start]\nspeed = 3\n[[unit]]\nname = \"hopper\"\nmass = 1.0\ntyre = { radius = 0.8 }\n",
        )
        .unwrap();
        set(&mut t, "unit.hopper.mass", 2.0).unwrap();
        set(&mut t, "unit.0.tyre.radius", 0.9).unwrap();
        set(&mut t, "start.speed", 2.5).unwrap();
        assert_eq!(t["unit"][0]["mass"].as_float(), Some(2.0));
        assert_eq!(t["unit"][0]["tyre"]["radius"].as_float(), Some(0.9));
        assert_eq!(t["start"]["speed"].as_float(), Some(2.5));
        assert!(set(&mut t, "unit.seeder.mass", 1.0)
            .unwrap_err()
            .contains("seeder"));
        assert!(set(&mut t, "unit.hopper.mas", 1.0)
            .unwrap_err()
            .contains("mas"));
        assert!(set(&mut t, "unit.hopper.name", 1.0)
            .unwrap_err()
            .contains("not a number"));
        assert!(set(&mut t, "run.step", 1.0).unwrap_err().contains("[run]"));
    }
}
