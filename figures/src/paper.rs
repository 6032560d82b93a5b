//! `paper-comparison.png`: the run's peak-to-peak fluctuations over the steady part
//! beside the paper's, as grouped bars with their values: each unit's world-frame v_x
//! and v_y, and the tractor's wheel speeds.

use crate::colours::{series_colour, unit_colour};
use crate::draw::{rgb, text, ticks, Ticked};
use crate::plots::{plot_err, register_font, FONT, HEIGHT, WIDTH};
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, VPos};
use std::path::Path;

/// The paper's peak-to-peak v_x and v_y of the CM (tractor, hopper, seeder) and its
/// wheel-speed fluctuation, as `summary.json` reports them (docs/model.md §10).
pub use run::sinks::summary::{PAPER_VX, PAPER_VY, PAPER_WHEEL_RPM};

/// One unit's steady peak-to-peak v_x and v_y [m/s] (`None` without steady rows).
#[derive(Debug, Clone, PartialEq)]
pub struct UnitPeaks {
    pub name: String,
    pub vx: Option<f64>,
    pub vy: Option<f64>,
}

/// What `paper-comparison.png` shows of the run: over `from` ≤ t ≤ `until` (the
/// latest row's time; `None` before any row), each unit's peaks and each tractor
/// wheel's peak-to-peak speed [rpm], by label.
#[derive(Debug, Clone, PartialEq)]
pub struct Comparison {
    pub from: f64,
    pub until: Option<f64>,
    pub units: Vec<UnitPeaks>,
    pub wheels: Vec<(String, Option<f64>)>,
}

/// One group of bars: its label, colour, the run's value and the paper's.
struct Group {
    name: String,
    colour: [u8; 3],
    ours: Option<f64>,
    paper: Option<f64>,
}

/// `t` [s] as short as it reads exactly to the centisecond.
pub(crate) fn seconds(t: f64) -> String {
    let s = format!("{t:.2}");
    s.trim_end_matches('0').trim_end_matches('.').to_string()
}

/// A value short enough for its bar: three significant digits from 0.01 on, two in
/// scientific notation below (a run without fluctuation reads 4.4e-4, not 0.000441).
fn significant(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    if v.abs() < 0.01 {
        return format!("{v:.1e}");
    }
    let d = (2 - v.abs().log10().floor() as i32).clamp(0, 9) as usize;
    format!("{v:.d$}")
}

/// `colour` pale: a third of it on white.
fn pale([r, g, b]: [u8; 3]) -> [u8; 3] {
    [r, g, b].map(|c| (255.0 - (255.0 - c as f64) / 3.0).round() as u8)
}

/// Draws `paper-comparison.png` at `path`.
pub(crate) fn draw(path: &Path, c: &Comparison) -> anyhow::Result<()> {
    register_font()?;
    let err = plot_err(path);
    let root = BitMapBackend::new(path, (WIDTH, HEIGHT)).into_drawing_area();
    root.fill(&WHITE).map_err(&err)?;
    let window = match c.until {
        Some(u) if u >= c.from => format!("t = {} s to {} s", seconds(c.from), seconds(u)),
        _ => format!("t ≥ {} s (no row there yet)", seconds(c.from)),
    };
    let title = format!("agritrain beside the paper: peak-to-peak over the steady part, {window}");
    let root = root.titled(&title, (FONT, 28)).map_err(&err)?;
    let (head, body) = root.split_vertically(70);
    head.draw(&Text::new(
        "The paper's values are of its harmonic manoeuvre ψ = 0.1 sin 0.5t \
         (scenarios/harmonic-steer.toml); its parameters are unpublished: compare orders, \
         not digits (docs/model.md §10).",
        (20, 8),
        text(17, HPos::Left, VPos::Top),
    ))
    .map_err(&err)?;
    // The key: solid bars the run's, pale ones the paper's, in each unit's colour.
    let key = [
        (rgb([90, 90, 90]).filled(), "agritrain (this run)"),
        (rgb(pale([90, 90, 90])).filled(), "the paper"),
    ];
    for (k, (style, label)) in key.into_iter().enumerate() {
        let x = 20 + 300 * k as i32;
        head.draw(&Rectangle::new([(x, 38), (x + 28, 58)], style))
            .map_err(&err)?;
        head.draw(&Rectangle::new([(x, 38), (x + 28, 58)], rgb([90, 90, 90])))
            .map_err(&err)?;
        head.draw(&Text::new(
            label,
            (x + 38, 48),
            text(17, HPos::Left, VPos::Center),
        ))
        .map_err(&err)?;
    }
    let units = |f: fn(&UnitPeaks) -> Option<f64>, paper: &[f64]| -> Vec<Group> {
        (c.units.iter().enumerate())
            .map(|(i, u)| Group {
                name: u.name.clone(),
                colour: unit_colour(i),
                ours: f(u),
                paper: paper.get(i).copied(),
            })
            .collect()
    };
    let wheels = (c.wheels.iter().enumerate())
        .map(|(i, (name, v))| Group {
            name: format!("ω{name}"),
            colour: series_colour(i),
            ours: *v,
            paper: Some(PAPER_WHEEL_RPM),
        })
        .collect();
    let panels = [
        (
            "v_x of the CM, world frame",
            "peak-to-peak v_x [m/s]",
            units(|u| u.vx, &PAPER_VX),
            0.01,
        ),
        (
            "v_y of the CM, world frame",
            "peak-to-peak v_y [m/s]",
            units(|u| u.vy, &PAPER_VY),
            0.01,
        ),
        ("tractor wheel speeds", "peak-to-peak ω [rpm]", wheels, 0.1),
    ];
    let areas = body.split_evenly((1, panels.len()));
    for (area, (caption, y_label, groups, floor)) in areas.iter().zip(panels) {
        bars(area, caption, y_label, &groups, floor).map_err(&err)?;
    }
    root.present().map_err(&err)?;
    Ok(())
}

/// One panel of grouped bars, the y axis from 0 to past the largest value (at least
/// `floor`), each bar's value written above it.
fn bars<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    caption: &str,
    y_label: &str,
    groups: &[Group],
    floor: f64,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let top = (groups.iter())
        .flat_map(|g| [g.ours, g.paper])
        .flatten()
        .filter(|v| v.is_finite())
        .fold(floor, f64::max)
        * 1.15;
    let (yt, yd) = ticks(0.0, top, 4);
    let n = groups.len().max(1);
    let centres: Vec<f64> = (0..n).map(|i| i as f64).collect();
    let names: Vec<&str> = groups.iter().map(|g| g.name.as_str()).collect();
    let mut chart = ChartBuilder::on(area)
        .caption(caption, (FONT, 20))
        .margin(15)
        .margin_right(30)
        .x_label_area_size(45)
        .y_label_area_size(80)
        .build_cartesian_2d(
            Ticked::new(-0.5..n as f64 - 0.5, centres),
            Ticked::new(0.0..top, yt),
        )?;
    chart
        .configure_mesh()
        .disable_x_mesh()
        .y_desc(y_label)
        .label_style((FONT, 16))
        .axis_desc_style((FONT, 18))
        .x_label_formatter(&|x| {
            let i = x.round();
            (i >= 0.0)
                .then(|| names.get(i as usize))
                .flatten()
                .map_or(String::new(), |s| s.to_string())
        })
        .y_label_formatter(&|v| format!("{v:.yd$}"))
        .draw()?;
    for (i, g) in groups.iter().enumerate() {
        let x = i as f64;
        // The run's values to three digits, the paper's as it gives them.
        let sides = [
            (g.ours, -0.4, g.colour, significant as fn(f64) -> String),
            (g.paper, 0.02, pale(g.colour), |v: f64| v.to_string()),
        ];
        for (value, left, fill, write) in sides {
            let at = (x + left + 0.19, 0.0);
            let label = match value.filter(|v| v.is_finite()) {
                Some(v) => {
                    let corners = [(x + left, 0.0), (x + left + 0.38, v)];
                    chart.draw_series([Rectangle::new(corners, rgb(fill).filled())])?;
                    chart.draw_series([Rectangle::new(corners, rgb(g.colour))])?;
                    (write(v), (x + left + 0.19, v))
                }
                None => ("n/a".to_string(), at),
            };
            let style = text(15, HPos::Center, VPos::Bottom);
            let element = EmptyElement::at(label.1) + Text::new(label.0, (0, -4), style);
            chart.draw_series([element])?;
        }
    }
    Ok(())
}

#[cfg(test)]
#[path = "paper_tests.rs"]
mod tests;
