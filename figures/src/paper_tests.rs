//! The comparison's peak-to-peak values, read from the decimated curves, are those of the
//! rows themselves over the steady part, to the bit.

use super::*;
use crate::PlotSink;
use run::sinks::decimate::{Decimated, POINTS};
use run::{Columns, InProcess, Row, Scenario, Sink, Summary};
use std::sync::Arc;

/// max − min of `col` over the rows from `from` on, by a plain loop.
fn direct(rows: &[Row], col: run::Col, from: f64) -> Option<f64> {
    let mut range: Option<(f64, f64)> = None;
    for r in rows.iter().filter(|r| r.t() >= from) {
        let v = r[col];
        range = Some(match range {
            None => (v, v),
            Some((lo, hi)) => (lo.min(v), hi.max(v)),
        });
    }
    range.map(|(lo, hi)| hi - lo)
}

#[test]
fn steady_peak_to_peak_is_that_of_the_rows() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios/harmonic-steer.toml");
    let mut scenario = Scenario::load(&path).unwrap();
    // A row every step over 45 s, more than a curve keeps undecimated; the steady part
    // begins inside a bucket of rows, in the start-up, where a bucket that straddles it
    // often has its extremes before it.
    scenario.schedule.duration = 45.0;
    scenario.schedule.output_interval = scenario.schedule.step;
    scenario.steady_from = 1.845;
    let columns = Arc::new(Columns::new(&scenario));
    let dir = std::env::temp_dir().join(format!("figures-paper-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut plots = PlotSink::new(&scenario, &columns, &dir);
    let mut summary = Summary::new(&dir.join("summary.json"), &scenario, &columns);
    let mut keep = run::sinks::Collect::all();
    let mut engine = InProcess::new(&scenario).unwrap();
    run::drive(
        &mut engine,
        scenario.schedule,
        &columns,
        &mut [&mut keep, &mut plots, &mut summary],
        u64::MAX,
        &mut run::Clock::default(),
    )
    .unwrap();
    let rows = keep.rows;
    assert!(rows.len() > POINTS, "{} rows", rows.len());
    assert!(!plots.state().is_whole(), "the curves are decimated");

    let c = plots.comparison();
    let file = summary.file();
    assert_eq!(c.from, scenario.steady_from);
    assert_eq!(c.until, Some(rows.last().unwrap().t()));
    assert_eq!(c.units.len(), 3);
    for ((u, cols), s) in c.units.iter().zip(&columns.units).zip(&file.units) {
        let [x, y, _] = cols.velocity;
        let from = scenario.steady_from;
        assert_eq!(u.vx, direct(&rows, x, from), "{} v_x", u.name);
        assert_eq!(u.vy, direct(&rows, y, from), "{} v_y", u.name);
        // And so the same as summary.json's, whose paper values are these here.
        assert_eq!((u.vx, u.vy), (s.vx.peak_to_peak, s.vy.peak_to_peak));
    }
    for (i, s) in file.units.iter().enumerate() {
        let paper = (s.vx.paper_peak_to_peak, s.vy.paper_peak_to_peak);
        assert_eq!(paper, (PAPER_VX.get(i).copied(), PAPER_VY.get(i).copied()));
    }
    let wheel = file.units[0].wheels.values().map(|w| w.paper_peak_to_peak);
    assert!(wheel.into_iter().all(|p| p == Some(PAPER_WHEEL_RPM)));
    assert_eq!(c.wheels.len(), columns.units[0].wheels.len());
    for ((name, v), w) in c.wheels.iter().zip(&columns.units[0].wheels) {
        assert_eq!(*name, w.name);
        assert_eq!(*v, direct(&rows, w.rpm, scenario.steady_from), "ω{name}");
        assert_eq!(
            *v,
            file.units[0].wheels[&format!("wheel{name}_rpm")].peak_to_peak
        );
    }
    // The steady part begins at an odd row: inside a bucket, every bucket holding two
    // rows or more.
    let first = rows
        .iter()
        .position(|r| r.t() >= scenario.steady_from)
        .unwrap();
    assert!(first % 2 == 1, "row {first}");

    // Teeth: the plain decimated curves' points from `steady_from` on, which miss the
    // steady rows of a straddling bucket that are not its extremes, read otherwise here.
    let cols: Vec<run::Col> = (columns.units.iter())
        .flat_map(|u| [u.velocity[0], u.velocity[1]])
        .collect();
    let mut plain = Decimated::new(cols.len());
    for r in &rows {
        plain.push(r.t(), cols.iter().map(|c| r[*c]));
    }
    let misread = (cols.iter().enumerate()).any(|(i, c)| {
        let v = plain.points(i);
        let v = v
            .iter()
            .filter(|p| p.t >= scenario.steady_from)
            .map(|p| p.v);
        let (lo, hi) = v.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
        Some(hi - lo) != direct(&rows, *c, scenario.steady_from)
    });
    assert!(
        misread,
        "the plain points would do here: choose another steady_from"
    );

    plots.finish().unwrap();
    assert!(dir.join(crate::PAPER).exists());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn values_read_to_three_digits() {
    assert_eq!(significant(0.2371), "0.237");
    assert_eq!(significant(1.1781), "1.18");
    assert_eq!(significant(30.44), "30.4");
    assert_eq!(significant(0.0), "0");
    assert_eq!(significant(0.000441), "4.4e-4");
    assert_eq!(significant(0.0039), "3.9e-3");
    assert_eq!(significant(0.02481), "0.0248");
    assert_eq!(seconds(20.0), "20");
    assert_eq!(seconds(12.5), "12.5");
}
