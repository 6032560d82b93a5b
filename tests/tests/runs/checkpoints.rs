//! Checkpoints in process: a run stopped by a fault (here its step limit) and continued
//! with `resume` writes the files of the run that never stopped, byte for byte; a
//! checkpoint of another scenario, of another format or damaged is refused by name.

use super::in_process;
use agritrain_tests::*;
use coordinator::{Engine, InProcess, RerunTarget, RunConfig, Scenario};
use dynamics::{Decision, MemberState, Planner, UnitSample};
use figures::{BODY, FIG6, FIG7, HITCH, PAPER};
use run::checkpoint::{Checkpoint, FILE, MAGIC};
use std::path::{Path, PathBuf};

/// A copy of a scenario with `[run]` lines added (e.g. a checkpoint interval).
fn with_run_keys(path: &Path, keys: &str, out: &Path) -> PathBuf {
    let text = text(path).replacen("[run]\n", &format!("[run]\n{keys}\n"), 1);
    assert!(text.contains(keys), "no [run] in {}", path.display());
    std::fs::write(out, text).unwrap();
    out.to_path_buf()
}

fn how(max_steps: u64) -> RunConfig {
    let mut how = in_process(PathBuf::new(), PathBuf::new()).config;
    how.limits.max_steps = max_steps;
    how.rerun = RerunTarget::Off;
    how
}

/// summary.json without what differs between any two runs (wall time) and what says
/// that a run was resumed.
fn summary_of(dir: &Path) -> serde_json::Value {
    let mut s: serde_json::Value = serde_json::from_str(&text(&dir.join("summary.json"))).unwrap();
    for k in ["wall_seconds", "real_time_factor", "resumes"] {
        s["run"].as_object_mut().unwrap().remove(k);
    }
    s
}

/// The files of `dir` that a resumed run must reproduce, against `reference`'s.
fn assert_same_files(reference: &Path, dir: &Path) {
    for file in ["timeseries.csv", FIG6, FIG7, HITCH, BODY, PAPER] {
        assert!(
            std::fs::read(reference.join(file)).unwrap() == std::fs::read(dir.join(file)).unwrap(),
            "{} differs from {}",
            dir.join(file).display(),
            reference.join(file).display()
        );
    }
    assert_eq!(summary_of(reference), summary_of(dir));
}

/// An engine that fails at one step, as a lost node would make a distributed one.
struct FailsAt {
    inner: InProcess,
    step: u64,
    steps: u64,
}

impl Engine for FailsAt {
    fn step(&mut self, h: f64, planner: &Planner) -> anyhow::Result<Decision> {
        self.steps += 1;
        anyhow::ensure!(
            self.steps != self.step,
            "injected fault at step {}",
            self.step
        );
        self.inner.step(h, planner)
    }
    fn set_time(&mut self, t: f64) -> anyhow::Result<()> {
        self.inner.set_time(t)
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

/// The length of timeseries.csv a checkpoint holds.
pub fn csv_bytes(ck: &Checkpoint) -> u64 {
    run::sinks::csv::CsvPart::decode(ck.part(run::sinks::CSV).unwrap())
        .unwrap()
        .bytes
}

/// How a case's first run is stopped mid-run.
enum Fault {
    /// An engine error at this attempted step.
    EngineAt(u64),
    /// The step limit (`--max-steps`), which the adaptive method reaches mid-run.
    MaxSteps(u64),
}

#[test]
fn a_run_stopped_by_a_fault_resumes_to_the_same_files() {
    let dir = scratch("checkpoints");
    // RK4 (every output evaluation's rate is carried over), the adaptive method (FSAL
    // rate, controller's next step, output position), and a run on tyres that slip.
    let cases = [
        (
            shortened("harmonic-steer", 12.0, &dir),
            130,
            Fault::EngineAt(777),
        ),
        (
            root().join("tests/golden/harmonic-dopri5.toml"),
            7,
            Fault::MaxSteps(41),
        ),
        // Tyres that slip (spins, relaxed slips, the slip work, the summary's slip part),
        // stopped in the middle of the U-turn.
        (
            shortened("headland-turn", 8.0, &dir),
            150,
            Fault::EngineAt(1111),
        ),
    ];
    for (i, (original, every, fault)) in cases.into_iter().enumerate() {
        let path = with_run_keys(
            &original,
            &format!("checkpoint_every = {every}"),
            &dir.join(format!("case{i}.toml")),
        );
        let reference = dir.join(format!("reference{i}"));
        coordinator::run(&coordinator::RunOptions {
            config: how(u64::MAX),
            ..in_process(path.clone(), reference.clone())
        })
        .unwrap();
        let out = dir.join(format!("stopped{i}"));
        let err = match fault {
            Fault::MaxSteps(n) => coordinator::run(&coordinator::RunOptions {
                config: how(n),
                ..in_process(path.clone(), out.clone())
            })
            .unwrap_err(),
            Fault::EngineAt(n) => {
                let s = Scenario::load(&path).unwrap();
                std::fs::create_dir_all(&out).unwrap();
                std::fs::write(out.join("scenario.toml"), &s.text).unwrap();
                let mut engine = FailsAt {
                    inner: InProcess::new(&s).unwrap(),
                    step: n,
                    steps: 0,
                };
                let cfg = RunConfig {
                    figures: true,
                    ..RunConfig::quiet()
                };
                coordinator::run_engine(&s, &out, &mut engine, &cfg).unwrap_err()
            }
        };
        let ck = Checkpoint::read(&out).unwrap();
        // The checkpoint at the fault is of the state reached, not the latest periodic one.
        assert!(
            !ck.planner.steps.is_multiple_of(every),
            "{err:#}: {:?}",
            ck.planner
        );
        let csv = std::fs::metadata(out.join("timeseries.csv")).unwrap().len();
        assert_eq!(csv_bytes(&ck), csv);
        let resumed = coordinator::resume(&out, &how(u64::MAX)).unwrap();
        assert_eq!(resumed.dir, out);
        assert_same_files(&reference, &out);
        // A completed run's checkpoint is at its end: resuming it again changes nothing.
        coordinator::resume(&out, &how(u64::MAX)).unwrap();
        assert_same_files(&reference, &out);
        let summary: serde_json::Value =
            serde_json::from_str(&text(&out.join("summary.json"))).unwrap();
        assert_eq!(summary["run"]["resumes"], 2, "{summary}");
    }
}

#[test]
fn foreign_or_damaged_checkpoints_are_refused_by_name() {
    let dir = scratch("checkpoints-refused");
    let run = |name: &str, scenario: &str| {
        let out = dir.join(name);
        let path = shortened(scenario, 0.5, &dir);
        coordinator::run(&in_process(path, out.clone())).unwrap();
        out
    };
    let (straight, harmonic) = (
        run("straight", "straight"),
        run("harmonic", "harmonic-steer"),
    );
    let refused = |dir: &Path| {
        format!(
            "{:#}",
            coordinator::resume(dir, &how(u64::MAX)).unwrap_err()
        )
    };

    // Another scenario's checkpoint.
    std::fs::copy(harmonic.join(FILE), straight.join(FILE)).unwrap();
    let e = refused(&straight);
    assert!(
        e.contains("another scenario") && e.contains("harmonic-steer"),
        "{e}"
    );
    // A scenario changed after its run.
    let changed = text(&harmonic.join("scenario.toml")).replace("speed = 3.0", "speed = 3.5");
    std::fs::write(dir.join("changed.toml"), &changed).unwrap();
    let copy = dir.join("changed");
    std::fs::create_dir_all(&copy).unwrap();
    for f in [FILE, "timeseries.csv"] {
        std::fs::copy(harmonic.join(f), copy.join(f)).unwrap();
    }
    std::fs::write(copy.join("scenario.toml"), &changed).unwrap();
    let e = refused(&copy);
    assert!(e.contains("another scenario"), "{e}");
    // Another format, a damaged file, not a checkpoint, none at all.
    let good = std::fs::read(harmonic.join(FILE)).unwrap();
    let mut other = good.clone();
    other[MAGIC.len()] ^= 2;
    std::fs::write(harmonic.join(FILE), &other).unwrap();
    let e = refused(&harmonic);
    assert!(
        e.contains("checkpoint of format") && e.contains(FILE),
        "{e}"
    );
    let mut damaged = good.clone();
    let mid = damaged.len() / 2;
    damaged[mid] ^= 0x10;
    std::fs::write(harmonic.join(FILE), &damaged).unwrap();
    assert!(refused(&harmonic).contains("damaged"));
    std::fs::write(harmonic.join(FILE), "[run]\n").unwrap();
    assert!(refused(&harmonic).contains("not an agritrain checkpoint"));
    std::fs::remove_file(harmonic.join(FILE)).unwrap();
    assert!(refused(&harmonic).contains("no checkpoint"));
    // A CSV shorter than its checkpoint says was cut after the run.
    std::fs::write(harmonic.join(FILE), &good).unwrap();
    let csv = harmonic.join("timeseries.csv");
    let t = text(&csv);
    std::fs::write(&csv, &t[..t.len() / 2]).unwrap();
    let e = refused(&harmonic);
    assert!(
        e.contains("timeseries.csv") && e.contains("changed after the run"),
        "{e}"
    );
}
