//! `coordinator modes SCENARIO`: the train linearised about its steady straight run at
//! each speed (docs/model.md §13), its modes in `modes.csv`, the speeds where a mode's
//! damping crosses zero in `critical_speeds.json`, the root locus and the damping ratios
//! against speed as PNG figures and in `modes.rrd`. [`analyse`] is the same analysis as a
//! library call, for sweeps and the Python package.

pub mod chart;
pub mod record;
pub mod speeds;
pub mod table;

use anyhow::Context;
use dynamics::modes::SpeedSweep;
use scenario::{Limits, Scenario};
use std::path::{Path, PathBuf};
use std::time::Instant;

pub use dynamics::modes::About;

/// `--about straight|turn`.
pub fn about(s: &str) -> anyhow::Result<About> {
    match s {
        "straight" => Ok(About::Straight),
        "turn" => Ok(About::Turn),
        _ => anyhow::bail!("--about takes `straight` or `turn`, not `{s}`"),
    }
}

/// The tolerance of a critical speed's bisection [m/s] unless asked otherwise.
pub const TOLERANCE: f64 = 1e-3;

/// Options of `coordinator modes`.
#[derive(Debug, Clone)]
pub struct ModesOptions {
    pub scenario: PathBuf,
    /// Output folder (default: a new folder under runs/ named after the scenario).
    pub out: Option<PathBuf>,
    /// Replace the analysis that `out` holds.
    pub force: bool,
    /// The speeds [m/s] (default: [`speeds::around`] the scenario's).
    pub speeds: Option<Vec<f64>>,
    pub about: About,
    /// The bisection's tolerance [m/s].
    pub tolerance: f64,
    pub quiet: bool,
    /// Draw the PNG figures and write `modes.rrd`.
    pub figures: bool,
    pub limits: Limits,
}

impl Default for ModesOptions {
    fn default() -> Self {
        ModesOptions {
            scenario: PathBuf::new(),
            out: None,
            force: false,
            speeds: None,
            about: About::Straight,
            tolerance: TOLERANCE,
            quiet: false,
            figures: true,
            limits: Limits::default(),
        }
    }
}

/// What an analysis found, and where it wrote it.
#[derive(Debug)]
pub struct ModesOutcome {
    pub dir: PathBuf,
    pub sweep: SpeedSweep,
}

/// The files of an analysis in its folder.
pub const FILES: [&str; 3] = ["modes.csv", "critical_speeds.json", "modes.rrd"];

/// The modes of `scenario`'s train at `speeds` [m/s] about `about`, and the critical
/// speeds between them to `tolerance` [m/s]: the library call.
pub fn analyse(
    scenario: &Scenario,
    speeds: &[f64],
    about: About,
    tolerance: f64,
) -> anyhow::Result<SpeedSweep> {
    anyhow::ensure!(
        tolerance.is_finite() && tolerance > 0.0,
        "the tolerance of a critical speed must be above 0 m/s, not {tolerance}"
    );
    let names: Vec<String> = scenario.units.iter().map(|u| u.name.clone()).collect();
    let units = scenario.models();
    Ok(dynamics::modes::sweep(
        &units,
        scenario.forces,
        &scenario.world,
        speeds,
        about,
        &names,
        tolerance,
    )?)
}

/// Analyse a scenario and write its folder: `modes.csv`, `critical_speeds.json`, the
/// figures and `modes.rrd`.
pub fn modes(opts: &ModesOptions) -> anyhow::Result<ModesOutcome> {
    let scenario = Scenario::load_within(&opts.scenario, &opts.limits)?;
    modes_of(&scenario, opts)
}

/// [`modes`] of a scenario already read (`opts.scenario` is not read again).
pub fn modes_of(scenario: &Scenario, opts: &ModesOptions) -> anyhow::Result<ModesOutcome> {
    let speeds = match &opts.speeds {
        Some(s) => s.clone(),
        None => speeds::around(scenario.start.speed),
    };
    let began = Instant::now();
    let sweep = analyse(scenario, &speeds, opts.about, opts.tolerance)?;
    let wall = began.elapsed().as_secs_f64();
    let dir = folder(scenario, opts)?;
    let (analyses, critical) = (&sweep.analyses, &sweep.critical);
    run::folder::write_file(&dir.join(FILES[0]), table::csv(analyses).as_bytes())?;
    let json = table::critical_json(&speeds, opts.tolerance, &sweep)?;
    run::folder::write_file(&dir.join(FILES[1]), json.as_bytes())?;
    if opts.figures {
        chart::draw_all(&dir, analyses, critical)?;
        record::save(&dir.join(FILES[2]), &scenario.name, analyses)?;
    }
    if !opts.quiet {
        let modes: usize = analyses.iter().map(|a| a.modes.len()).sum();
        println!(
            "{}: {} speeds, {modes} modes, {} critical speed(s) in {wall:.2} s → {}",
            scenario.name,
            analyses.len(),
            critical.len(),
            dir.join(FILES[0]).display()
        );
        for s in &sweep.skipped {
            println!("  skipped {} m/s: {}", s.speed, s.reason);
        }
        for c in critical {
            println!(
                "  {} {} at {:.3} ± {:.0e} m/s ({:.3} Hz)",
                c.mode,
                if c.onset { "turns unstable" } else { "settles" },
                c.speed,
                c.tolerance,
                c.frequency
            );
        }
    }
    Ok(ModesOutcome { dir, sweep })
}

/// The analysis's folder: `--out` (refused if it holds a run, or an analysis unless
/// `--force`, which removes that first), else a new one under runs/.
fn folder(scenario: &Scenario, opts: &ModesOptions) -> anyhow::Result<PathBuf> {
    if let Some(out) = opts.out.as_deref() {
        let run: Vec<&str> = (run::folder::RUN_FILES.iter().copied())
            .filter(|f| std::fs::symlink_metadata(out.join(f)).is_ok())
            .collect();
        anyhow::ensure!(
            run.is_empty(),
            "{} holds a run ({}): an analysis goes in a folder of its own, choose another --out",
            out.display(),
            run.join(", ")
        );
    }
    let dir = run::folder::create(
        &format!("modes-{}", scenario.name),
        opts.out.as_deref(),
        false,
    )?;
    let held: Vec<&str> = (FILES.iter().copied())
        .filter(|f| std::fs::symlink_metadata(dir.join(f)).is_ok())
        .collect();
    if !held.is_empty() {
        anyhow::ensure!(
            opts.force,
            "{} holds an analysis already ({}): choose another --out, or give --force to \
             replace it",
            dir.display(),
            held.join(", ")
        );
        for f in held {
            let path: &Path = &dir.join(f);
            std::fs::remove_file(path)
                .with_context(|| format!("removing {} (--force)", path.display()))?;
        }
    }
    Ok(dir)
}
