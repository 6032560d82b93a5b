//! Soak run: the in-process engine for a long simulated time with every sink a real run
//! opens (CSV, summary, figures, and the rerun file unless `--rerun off`), printing the
//! process's memory as the run passes given simulated times. It is how BENCHMARKS.md's
//! "Bounded memory (issue #14)" table is measured; it asserts nothing, because a memory
//! figure depends on the allocator and the machine and belongs in a report, not a test.
//!
//! ```sh
//! cargo run --workspace --example soak -- scenarios/harmonic-steer.toml \
//!     --duration 3600 --at 60,600,1800,3600 --rerun off --out /tmp/soak
//! ```
//!
//! Each line: simulated time, wall time, the resident set now (`VmRSS`) and its peak so
//! far (`VmHWM`), both from `/proc/self/status` (Linux). The last line is taken after the
//! sinks finished (figures drawn, summary written).

use coordinator::{run_engine, Engine, InProcess, RerunTarget, RunConfig, Scenario};
use dynamics::{Decision, MemberState, Planner, UnitSample};
use std::path::PathBuf;
use std::time::Instant;

/// The command line: `SCENARIO [--duration S] [--at S,S,…] [--rerun off|file] [--out DIR]`.
struct Args {
    scenario: PathBuf,
    duration: Option<f64>,
    at: Vec<f64>,
    rerun: RerunTarget,
    out: PathBuf,
}

fn parse() -> anyhow::Result<Args> {
    let mut it = std::env::args().skip(1);
    let mut args = Args {
        scenario: PathBuf::new(),
        duration: None,
        at: Vec::new(),
        rerun: RerunTarget::Off,
        out: std::env::temp_dir().join("agritrain-soak"),
    };
    let value = |flag: &str, it: &mut dyn Iterator<Item = String>| {
        it.next()
            .ok_or_else(|| anyhow::anyhow!("{flag} needs a value"))
    };
    while let Some(a) = it.next() {
        match a.as_str() {
            "--duration" => args.duration = Some(value(&a, &mut it)?.parse()?),
            "--at" => {
                args.at = value(&a, &mut it)?
                    .split(',')
                    .map(str::parse)
                    .collect::<Result<_, _>>()?
            }
            "--rerun" => {
                args.rerun = match value(&a, &mut it)?.as_str() {
                    "file" => RerunTarget::File,
                    mode => RerunTarget::parse(mode, None)?,
                }
            }
            "--out" => args.out = value(&a, &mut it)?.into(),
            s if s.starts_with("--") => anyhow::bail!("unknown option {s}"),
            s => args.scenario = s.into(),
        }
    }
    anyhow::ensure!(
        !args.scenario.as_os_str().is_empty(),
        "usage: soak SCENARIO [--duration S] [--at S,S,…] [--rerun off|file] [--out DIR]"
    );
    args.at.sort_by(f64::total_cmp);
    Ok(args)
}

/// `VmRSS` and `VmHWM` of this process [MB].
fn memory() -> (f64, f64) {
    let status = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
    let kb = |key: &str| {
        status
            .lines()
            .find_map(|l| l.strip_prefix(key))
            .and_then(|v| v.trim().trim_end_matches("kB").trim().parse::<f64>().ok())
            .unwrap_or(f64::NAN)
    };
    (kb("VmRSS:") / 1024.0, kb("VmHWM:") / 1024.0)
}

fn report(label: &str, began: Instant) {
    let (rss, hwm) = memory();
    println!(
        "{label:>14}  wall {:>8.1} s  VmRSS {rss:>7.1} MB  VmHWM {hwm:>7.1} MB",
        began.elapsed().as_secs_f64()
    );
}

/// The in-process engine, reporting memory as the committed time passes `at`.
struct Probed {
    inner: InProcess,
    at: Vec<f64>,
    next: usize,
    began: Instant,
}

impl Engine for Probed {
    fn step(&mut self, h: f64, planner: &Planner) -> anyhow::Result<Decision> {
        self.inner.step(h, planner)
    }

    fn set_time(&mut self, t: f64) -> anyhow::Result<()> {
        self.inner.set_time(t)?;
        while self.at.get(self.next).is_some_and(|&a| t >= a) {
            report(&format!("t = {} s", self.at[self.next]), self.began);
            self.next += 1;
        }
        Ok(())
    }

    fn samples(&mut self) -> anyhow::Result<Vec<UnitSample>> {
        self.inner.samples()
    }

    fn samples_at(&mut self, t: f64) -> anyhow::Result<Vec<UnitSample>> {
        self.inner.samples_at(t)
    }

    fn snapshot(&mut self) -> anyhow::Result<Vec<MemberState>> {
        self.inner.snapshot()
    }
}

fn main() -> anyhow::Result<()> {
    let args = parse()?;
    let mut scenario = Scenario::load(&args.scenario)?;
    if let Some(d) = args.duration {
        scenario.schedule.duration = d;
    }
    std::fs::create_dir_all(&args.out)?;
    let cfg = RunConfig {
        rerun: args.rerun.clone(),
        figures: true,
        ..RunConfig::quiet()
    };
    println!(
        "{}: {} s simulated, rerun {:?}, into {}",
        scenario.name,
        scenario.schedule.duration,
        args.rerun,
        args.out.display()
    );
    let began = Instant::now();
    report("start", began);
    let mut engine = Probed {
        inner: InProcess::new(&scenario)?,
        at: args.at,
        next: 0,
        began,
    };
    let outcome = run_engine(&scenario, &args.out, &mut engine, &cfg)?;
    report("sinks finished", began);
    println!(
        "{} steps, {} rows, t = {} s",
        outcome.report.steps, outcome.report.rows, outcome.report.last_time
    );
    Ok(())
}
