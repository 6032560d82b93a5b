//! `coordinator sweep SWEEP.toml`: a base scenario run many times with parameters
//! varied ([`file`]), the runs in process on every core (rayon), one row per run in
//! `sweep.csv` with its figures of merit ([`merit`]: over the steady part, the start-up
//! apart) and a figure of each merit against the varied parameters ([`chart`], in the
//! units of [`units`]). A run that fails is a row with its error.

pub mod chart;
pub mod file;
pub mod merit;
pub mod units;

pub use file::{Case, Combine, Sweep, Varied};

use anyhow::Context;
use merit::Merit;
use rayon::prelude::*;
use run::sinks::csv::CsvSink;
use run::{Clock, Columns, InProcess, Sink, Summary};
use scenario::Limits;
use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Arc;
use std::time::Instant;

/// Options of `coordinator sweep`.
#[derive(Debug, Clone, Default)]
pub struct SweepOptions {
    pub sweep: PathBuf,
    /// Output folder (default: a new folder under runs/ named after the sweep).
    pub out: Option<PathBuf>,
    /// Keep each run's timeseries.csv, summary.json and scenario.toml (runs/<k>/).
    pub keep_runs: bool,
    /// Runs at a time (default: one per core).
    pub jobs: Option<usize>,
    pub quiet: bool,
    pub limits: Limits,
}

/// One run's result: its figures of merit, or why it failed; and its wall time [s].
#[derive(Debug, Clone)]
pub struct Outcome {
    pub merits: Result<Vec<f64>, String>,
    pub wall: f64,
}

/// What a sweep wrote.
#[derive(Debug)]
pub struct SweepOutcome {
    pub dir: PathBuf,
    pub merit_names: Vec<String>,
    pub outcomes: Vec<Outcome>,
    /// Runs per second over the whole sweep.
    pub rate: f64,
}

/// Run a sweep file and write `sweep.csv` and its figures (`coordinator sweep`).
pub fn sweep(opts: &SweepOptions) -> anyhow::Result<SweepOutcome> {
    let sweep = Sweep::load(&opts.sweep, &opts.limits)?;
    let dir = opts.out.clone().unwrap_or_else(|| default_dir(&sweep));
    std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
    std::fs::copy(&opts.sweep, dir.join("sweep.toml"))?;
    let how = Runs {
        jobs: opts.jobs,
        keep_runs: opts.keep_runs,
        bar: !opts.quiet && std::io::stderr().is_terminal(),
        ..Runs::default()
    };
    let began = Instant::now();
    let outcomes = run_cases(&sweep, &dir, &how)?;
    merge(
        &sweep,
        &dir,
        outcomes,
        began.elapsed().as_secs_f64(),
        opts.quiet,
    )
}

/// A new folder under runs/ named after the sweep.
pub fn default_dir(sweep: &Sweep) -> PathBuf {
    run::run_dir(&sweep.cases[0].scenario, None).with_file_name(format!(
        "sweep-{}-{}",
        sweep.name,
        std::process::id()
    ))
}

/// How the runs of a sweep go in this process.
#[derive(Debug, Default)]
pub struct Runs {
    /// Runs at a time (default: one per core).
    pub jobs: Option<usize>,
    /// Keep each run's timeseries.csv, summary.json and scenario.toml (`runs/<k>/`).
    pub keep_runs: bool,
    /// Draw a progress line on stderr.
    pub bar: bool,
    /// Counts the runs done (for a caller's own progress bar).
    pub done: Arc<AtomicUsize>,
    /// When set, the runs going stop at their next row (a row with the error
    /// "interrupted") and no further run starts (a row with the error [`NOT_RUN`]): an
    /// interrupted sweep keeps the runs it did.
    pub stop: Arc<AtomicBool>,
}

/// The error of a run that a stopped sweep did not start.
pub const NOT_RUN: &str = "not run: the sweep was interrupted";

/// The runs of a sweep, in parallel in process, in the order of its cases; their folders
/// go under `dir` with [`Runs::keep_runs`].
pub fn run_cases(sweep: &Sweep, dir: &Path, how: &Runs) -> anyhow::Result<Vec<Outcome>> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(how.jobs.unwrap_or(0))
        .build()?;
    let began = Instant::now();
    let total = sweep.cases.len();
    let outcomes: Vec<Outcome> = pool.install(|| {
        sweep
            .cases
            .par_iter()
            .enumerate()
            .map(|(k, case)| {
                if how.stop.load(Ordering::SeqCst) {
                    return Outcome {
                        merits: Err(NOT_RUN.into()),
                        wall: 0.0,
                    };
                }
                let keep = how.keep_runs.then(|| dir.join("runs").join(k.to_string()));
                let outcome = run_case_until(case, keep.as_deref(), &how.stop);
                let n = how.done.fetch_add(1, Ordering::SeqCst) + 1;
                if how.bar {
                    let rate = n as f64 / began.elapsed().as_secs_f64();
                    eprint!(
                        "\r{n}/{total} runs, {rate:.1} runs/s, {:.0} s left   ",
                        (total - n) as f64 / rate
                    );
                }
                outcome
            })
            .collect()
    });
    if how.bar {
        eprintln!();
    }
    Ok(outcomes)
}

/// Write `sweep.csv` and the figures of a sweep's outcomes (in the order of its cases),
/// wherever they were run: here ([`run_cases`]) or on other machines ([`run_case`] on
/// each case's scenario text). `seconds` is the sweep's wall time.
pub fn merge(
    sweep: &Sweep,
    dir: &Path,
    outcomes: Vec<Outcome>,
    seconds: f64,
    quiet: bool,
) -> anyhow::Result<SweepOutcome> {
    let total = sweep.cases.len();
    anyhow::ensure!(
        outcomes.len() == total,
        "{} outcomes for a sweep of {total} runs",
        outcomes.len()
    );
    let rate = total as f64 / seconds;
    let columns = Columns::new(&sweep.cases[0].scenario);
    let merit_names = names(&columns);
    for o in &outcomes {
        if let Ok(m) = &o.merits {
            anyhow::ensure!(
                m.len() == merit_names.len(),
                "an outcome of {} merits for a sweep of {} (a run of another sweep?)",
                m.len(),
                merit_names.len()
            );
        }
    }
    write_csv(&dir.join("sweep.csv"), sweep, &merit_names, &outcomes)?;
    chart::draw_all(dir, sweep, &merit_names, &outcomes)?;
    let failed = outcomes.iter().filter(|o| o.merits.is_err()).count();
    if !quiet {
        println!(
            "{}: {total} runs ({failed} failed) in {seconds:.1} s, {rate:.2} runs/s → {}",
            sweep.name,
            dir.join("sweep.csv").display()
        );
    }
    Ok(SweepOutcome {
        dir: dir.to_path_buf(),
        merit_names,
        outcomes,
        rate,
    })
}

/// The merits' names: each unit's peak-to-peak vx and vy over the steady part,
/// [`Merit::names`] over the steady part, the energy-balance gap, each driving unit in
/// slip contact's wheel slip and tractive efficiency over the steady part (docs/model.md
/// §12); then [`Merit::names`] over the start-up, prefixed [`merit::STARTUP`].
fn names(columns: &Columns) -> Vec<String> {
    let mut names = Vec::new();
    for u in &columns.units {
        names.push(format!("{}.vx_peak_to_peak", u.name));
        names.push(format!("{}.vy_peak_to_peak", u.name));
    }
    names.extend(Merit::names(columns));
    names.push(merit::WHOLE_RUN.into());
    for u in &columns.units {
        if u.slip.as_ref().is_some_and(|s| s.traction.is_some()) {
            names.push(format!("{}.wheel_slip", u.name));
            names.push(format!("{}.tractive_efficiency", u.name));
        }
    }
    let startup = Merit::names(columns).into_iter();
    names.extend(startup.map(|n| format!("{}{n}", merit::STARTUP)));
    names
}

/// The merits of a run, as [`names`] lists them, from its summary and its [`Merit`].
fn values(columns: &Columns, file: &run::SummaryFile, merit: &Merit) -> Vec<f64> {
    let mut values = Vec::new();
    for u in &file.units {
        for axis in [&u.vx, &u.vy] {
            values.push(axis.peak_to_peak.unwrap_or(f64::NAN));
        }
    }
    values.extend(merit.steady());
    values.push(merit.energy_balance_gap());
    for (u, s) in columns.units.iter().zip(&file.units) {
        if u.slip.as_ref().is_some_and(|s| s.traction.is_some()) {
            let t = s.slip.as_ref().and_then(|s| s.traction.as_ref());
            values.push(t.and_then(|t| t.wheel_slip_steady_mean).unwrap_or(f64::NAN));
            values.push(
                t.and_then(|t| t.tractive_efficiency_steady_mean)
                    .unwrap_or(f64::NAN),
            );
        }
    }
    values.extend(merit.startup());
    values
}

/// One run of a sweep in this thread; its outputs into `keep` if given. A panic is a
/// failed run.
pub fn run_case(case: &Case, keep: Option<&Path>) -> Outcome {
    run_case_until(case, keep, &AtomicBool::new(false))
}

/// [`run_case`], stopped at its next row once `stop` is set (an interrupted sweep).
fn run_case_until(case: &Case, keep: Option<&Path>, stop: &AtomicBool) -> Outcome {
    let began = Instant::now();
    let merits = std::panic::catch_unwind(|| run_merits(case, keep, stop))
        .unwrap_or_else(|p| Err(run::report::panicked(p)))
        .map_err(|e| format!("{e:#}"));
    Outcome {
        merits,
        wall: began.elapsed().as_secs_f64(),
    }
}

fn run_merits(case: &Case, keep: Option<&Path>, stop: &AtomicBool) -> anyhow::Result<Vec<f64>> {
    let s = &case.scenario;
    let columns = Arc::new(Columns::new(s));
    let summary_path =
        keep.map_or_else(|| PathBuf::from("summary.json"), |d| d.join("summary.json"));
    let mut summary = Summary::new(&summary_path, s, &columns);
    let mut merit = Merit::new(&columns, s.steady_from);
    let mut engine = InProcess::new(s)?;
    let mut csv = match keep {
        Some(d) => {
            std::fs::create_dir_all(d)?;
            std::fs::write(d.join("scenario.toml"), &s.text)?;
            Some(CsvSink::create(&d.join("timeseries.csv"), &columns)?)
        }
        None => None,
    };
    let mut stopper = Stopper(stop);
    let mut sinks: Vec<&mut dyn Sink> = vec![&mut summary, &mut merit, &mut stopper];
    if let Some(c) = &mut csv {
        sinks.push(c);
    }
    anyhow::ensure!(
        s.held.is_none() || run::steering::held_table(s).is_some(),
        "steering law `live` takes its input on the live session, which a sweep has not (a held table, law = \"table\" with hold = true, can replay a live run)"
    );
    let mut clock = Clock {
        steering: run::steering::held_table(s).map(|t| Box::new(t) as Box<dyn run::HeldSource>),
        pacer: None,
    };
    let result = run::drive(
        &mut engine,
        s.schedule,
        &columns,
        &mut sinks,
        s.limits.max_steps,
        &mut clock,
    );
    drop(sinks);
    if keep.is_some() {
        summary.save_file()?;
    }
    result?;
    Ok(values(&columns, &summary.file(), &merit))
}

/// Ends a run at its next row once the sweep is interrupted.
struct Stopper<'a>(&'a AtomicBool);

impl Sink for Stopper<'_> {
    fn write(&mut self, _: &run::Row) -> anyhow::Result<()> {
        anyhow::ensure!(!self.0.load(Ordering::SeqCst), "interrupted");
        Ok(())
    }

    fn finish(&mut self) -> anyhow::Result<()> {
        Ok(())
    }
}

/// `sweep.csv`: run, the varied values, status, the merits, wall time.
fn write_csv(
    path: &Path,
    sweep: &Sweep,
    merit_names: &[String],
    outcomes: &[Outcome],
) -> anyhow::Result<()> {
    let mut out = std::io::BufWriter::new(
        std::fs::File::create(path).with_context(|| format!("creating {}", path.display()))?,
    );
    let mut header = vec!["run".to_string()];
    header.extend(sweep.keys.iter().cloned());
    header.push("status".into());
    header.extend(merit_names.iter().cloned());
    header.push("wall_seconds".into());
    writeln!(out, "{}", header.join(","))?;
    for (k, (case, o)) in sweep.cases.iter().zip(outcomes).enumerate() {
        let mut row = vec![k.to_string()];
        row.extend(case.values.iter().map(|v| format!("{v:?}")));
        match &o.merits {
            Ok(m) => {
                row.push("ok".into());
                row.extend(m.iter().map(|v| format!("{v:?}")));
            }
            Err(e) => {
                // One field: the error, quoted; the merits empty.
                row.push(format!("\"error: {}\"", e.replace('"', "'")));
                row.extend(merit_names.iter().map(|_| String::new()));
            }
        }
        row.push(format!("{:.3}", o.wall));
        writeln!(out, "{}", row.join(","))?;
    }
    out.flush()?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every merit of a rolling train and of a slipping, driving one has its unit and
    /// resolution on the figures, and the start-up's are the steady part's, prefixed.
    #[test]
    fn every_merit_has_a_scale() {
        for name in ["harmonic-steer", "soft-soil-draft", "side-slope-slip"] {
            let path = Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("../scenarios")
                .join(format!("{name}.toml"));
            let s = scenario::Scenario::load_within(&path, &Limits::default()).unwrap();
            let names = names(&Columns::new(&s));
            for n in &names {
                assert!(units::merit_scale(n).is_some(), "{name}: {n}");
            }
            let steady = Merit::names(&Columns::new(&s));
            let startup: Vec<&String> = names
                .iter()
                .filter(|n| n.starts_with(merit::STARTUP))
                .collect();
            assert_eq!(startup.len(), steady.len(), "{name}");
            for (a, b) in startup.iter().zip(&steady) {
                assert_eq!(**a, format!("startup.{b}"));
                assert!(names.contains(b));
            }
        }
    }
}
