//! A figure of each merit against the sweep's first varied parameter, one curve per
//! combination of the others: `figures/<merit>.png` in the sweep's folder. Failed runs
//! leave a gap.

use crate::file::{label, Sweep};
use crate::Outcome;
use figures::{axes, decimals, plot_err, FONT, PALETTE};
use plotters::prelude::*;
use std::collections::BTreeMap;
use std::path::Path;

const WIDTH: u32 = 1200;
const HEIGHT: u32 = 800;

/// Draw every merit's figure.
pub fn draw_all(
    dir: &Path,
    sweep: &Sweep,
    names: &[String],
    outcomes: &[Outcome],
) -> anyhow::Result<()> {
    let figures = dir.join("figures");
    std::fs::create_dir_all(&figures)?;
    for (m, name) in names.iter().enumerate() {
        // Curves by the values of the keys after the first.
        let mut curves: BTreeMap<String, Vec<(f64, f64)>> = BTreeMap::new();
        for (case, o) in sweep.cases.iter().zip(outcomes) {
            let key = label(&sweep.keys[1..], &case.values[1..]);
            let entry = curves.entry(key).or_default();
            if let Ok(v) = &o.merits {
                if v[m].is_finite() {
                    entry.push((case.values[0], v[m]));
                }
            }
        }
        draw(
            &figures.join(format!("{name}.png")),
            name,
            &sweep.keys[0],
            &curves,
        )?;
    }
    Ok(())
}

fn draw(
    path: &Path,
    title: &str,
    x_label: &str,
    curves: &BTreeMap<String, Vec<(f64, f64)>>,
) -> anyhow::Result<()> {
    let err = plot_err(path);
    let points = || curves.values().flatten();
    let range = |f: fn(&(f64, f64)) -> f64| {
        let (lo, hi) = points()
            .map(f)
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                (a.min(v), b.max(v))
            });
        if !lo.is_finite() {
            return (0.0, 1.0);
        }
        let pad = ((hi - lo) * 0.05).max(1e-9 * lo.abs().max(1.0));
        (lo - pad, hi + pad)
    };
    let ((x0, x1), (y0, y1)) = (range(|p| p.0), range(|p| p.1));
    let root = BitMapBackend::new(path, (WIDTH, HEIGHT)).into_drawing_area();
    let mut chart = axes(
        &root,
        path,
        title,
        (x_label, title),
        x0..x1,
        y0..y1,
        100,
        decimals(y0, y1),
    )?;
    for (i, (name, pts)) in curves.iter().enumerate() {
        let [r, g, b] = PALETTE[i % PALETTE.len()];
        let colour = RGBColor(r, g, b);
        let style = colour.stroke_width(2);
        let series = chart
            .draw_series(LineSeries::new(pts.iter().copied(), style))
            .map_err(&err)?;
        if !name.is_empty() {
            series
                .label(name.as_str())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], style));
        }
        chart
            .draw_series(pts.iter().map(|&p| Circle::new(p, 4, colour.filled())))
            .map_err(&err)?;
    }
    if curves.len() > 1 {
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font((FONT, 16))
            .draw()
            .map_err(&err)?;
    }
    root.present().map_err(&err)?;
    Ok(())
}
