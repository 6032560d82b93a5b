//! The summary and the figures of a run resumed from their accumulators' state, as a
//! checkpoint holds it (through JSON), are those of the uninterrupted run, byte for byte.

use agritrain_tests::*;
use coordinator::{Columns, InProcess, Row, Scenario, Sink};
use figures::PlotSink;
use figures::{BODY, FIG6, FIG7, HITCH, PAPER};
use run::sinks::decimate::Decimated;
use run::sinks::decimate::POINTS;
use run::sinks::summary::SummaryState;
use run::Summary;
use std::path::Path;
use std::sync::Arc;

/// A summary and the figures, writing into `dir`.
fn sinks(scenario: &Scenario, columns: &Arc<Columns>, dir: &Path) -> (Summary, PlotSink) {
    std::fs::create_dir_all(dir).unwrap();
    let summary = Summary::new(&dir.join("summary.json"), scenario, columns);
    (summary, PlotSink::new(scenario, columns, dir))
}

fn feed(sinks: &mut (Summary, PlotSink), rows: &[Row]) {
    for r in rows {
        sinks.0.write(r).unwrap();
        sinks.1.write(r).unwrap();
    }
}

fn finish(mut sinks: (Summary, PlotSink)) {
    sinks.1.finish().unwrap();
    sinks.0.finish().unwrap();
    sinks.0.save_file().unwrap();
}

#[test]
fn summary_and_figures_resume_from_their_state() {
    let dir = scratch("resume");
    // 50 s of the harmonic scenario with a row every step: 5001 rows, more than a
    // figure draws undecimated, so the curves resumed are decimated ones.
    let mut harmonic = Scenario::load(&shortened("harmonic-steer", 50.0, &dir)).unwrap();
    harmonic.schedule.output_interval = harmonic.schedule.step;
    let columns = Arc::new(Columns::new(&harmonic));
    let mut keep = run::sinks::Collect::all();
    let mut engine = InProcess::new(&harmonic).unwrap();
    run::drive(
        &mut engine,
        harmonic.schedule,
        &columns,
        &mut [&mut keep],
        u64::MAX,
        &mut run::Clock::default(),
    )
    .unwrap();
    let rows = keep.rows;
    assert!(rows.len() > POINTS, "{} rows", rows.len());

    let mut whole = sinks(&harmonic, &columns, &dir.join("whole"));
    feed(&mut whole, &rows);
    finish(whole);

    // Halfway and just past the figures' first merge of buckets.
    for cut in [rows.len() / 2, POINTS + 1] {
        let mut first = sinks(&harmonic, &columns, &dir.join("first"));
        feed(&mut first, &rows[..cut]);
        let checkpoint = serde_json::to_string(&(first.0.state(), first.1.state())).unwrap();
        drop(first);
        let out = dir.join(format!("resumed-{cut}"));
        let mut resumed = sinks(&harmonic, &columns, &out);
        let (summary, curves): (SummaryState, Decimated) =
            serde_json::from_str(&checkpoint).unwrap();
        resumed.0.restore(summary).unwrap();
        resumed.1.restore(curves).unwrap();
        feed(&mut resumed, &rows[cut..]);
        finish(resumed);
        for file in ["summary.json", FIG6, FIG7, HITCH, BODY, PAPER] {
            let (a, b) = (dir.join("whole").join(file), out.join(file));
            assert!(
                std::fs::read(&a).unwrap() == std::fs::read(&b).unwrap(),
                "{} differs from {} (resumed at row {cut})",
                b.display(),
                a.display()
            );
        }
    }

    // A state of another train is refused.
    let other = Scenario::load(&scenario("straight")).unwrap();
    let (mut summary, mut plots) = sinks(&other, &Arc::new(Columns::new(&other)), &dir.join("x"));
    let mut small = Decimated::new(1);
    small.push(0.0, [1.0]);
    assert!(plots.restore(small).is_err());
    let five = Scenario::load(&root().join("tests/golden/five-units.toml")).unwrap();
    let state = Summary::new(&dir.join("s.json"), &five, &Arc::new(Columns::new(&five)));
    assert!(summary.restore(state.state().clone()).is_err());
}
