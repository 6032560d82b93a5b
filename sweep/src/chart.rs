//! A figure of each merit against the sweep's first varied parameter, one curve per
//! combination of the others: `figures/<merit>.png` in the sweep's folder, the start-up's
//! in `figures/startup/`. Axes name their units ([`crate::units`]); a merit that varies
//! less than its resolution draws flat; the legend sits right of the plot, off the data.
//! A failed run (or a NaN merit) leaves a gap.

use crate::file::Sweep;
use crate::merit::{STARTUP, WHOLE_RUN};
use crate::units::{key_label, key_value, merit_scale, Scale};
use crate::Outcome;
use figures::{decimals, plot_err, register_font, FONT, PALETTE};
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::collections::BTreeMap;
use std::path::Path;

const WIDTH: u32 = 1200;
const HEIGHT: u32 = 800;

/// One curve: (x, merit) by the run, the merit NaN where the run failed.
type Curve = Vec<(f64, f64)>;

/// Draw every merit's figure.
pub fn draw_all(
    dir: &Path,
    sweep: &Sweep,
    names: &[String],
    outcomes: &[Outcome],
) -> anyhow::Result<()> {
    let figures = dir.join("figures");
    std::fs::create_dir_all(figures.join("startup"))?;
    let steady_from = sweep.cases[0].scenario.steady_from;
    let same = (sweep.cases.iter()).all(|c| c.scenario.steady_from == steady_from);
    let when = if same {
        format!("{steady_from} s")
    } else {
        "steady_from".into()
    };
    for (m, name) in names.iter().enumerate() {
        // Curves by the values of the keys after the first, labelled with their units.
        let mut curves: BTreeMap<String, Curve> = BTreeMap::new();
        for (case, o) in sweep.cases.iter().zip(outcomes) {
            let parts: Vec<String> = (sweep.keys[1..].iter().zip(&case.values[1..]))
                .map(|(k, &v)| key_value(k, v))
                .collect();
            let y = o.merits.as_ref().map_or(f64::NAN, |v| v[m]);
            (curves.entry(parts.join(", ")).or_default()).push((case.values[0], y));
        }
        let (path, title) = match name.strip_prefix(STARTUP) {
            Some(bare) => (
                figures.join("startup").join(format!("{bare}.png")),
                format!("{name}: the start-up, t < {when}"),
            ),
            None if name == WHOLE_RUN => (
                figures.join(format!("{name}.png")),
                format!("{name}: the whole run"),
            ),
            None => (
                figures.join(format!("{name}.png")),
                format!("{name}: the steady part, t ≥ {when}"),
            ),
        };
        let scale = merit_scale(name).unwrap_or(Scale {
            unit: "",
            factor: 1.0,
            resolution: 0.0,
            flag: false,
        });
        let y_label = match (scale.flag, scale.unit) {
            (true, _) => format!("{name} (1: a wheel lifted off)"),
            (false, "") => name.clone(),
            (false, u) => format!("{name} [{u}]"),
        };
        let labels = (title.as_str(), key_label(&sweep.keys[0]), y_label);
        draw(&path, labels, &scale, &curves)?;
    }
    Ok(())
}

/// The range shown of values from `lo` to `hi`: at least `resolution` wide about their
/// middle (so that what varies less draws flat, and ticks stay distinct), padded 5 %.
pub fn range(lo: f64, hi: f64, resolution: f64) -> (f64, f64) {
    if !(lo.is_finite() && hi.is_finite()) {
        return (0.0, 1.0);
    }
    let mid = 0.5 * (lo + hi);
    // Never narrower than the doubles resolve about the values.
    let floor = resolution.max(1e-9 * mid.abs()).max(1e-12);
    let half = 0.5 * (hi - lo).max(floor) * 1.1;
    (mid - half, mid + half)
}

/// The fewest decimals that write the `n` ticks plotters puts on `lo..hi` exactly and
/// each apart (plotters steps by 1, 2 or 5 times a power of ten).
pub fn tick_decimals(lo: f64, hi: f64, n: usize) -> usize {
    let ticks = RangedCoordf64::from(lo..hi).key_points(n);
    let step = ticks
        .windows(2)
        .map(|w| w[1] - w[0])
        .fold(hi - lo, f64::min);
    let fits = |d: usize| {
        let labels: Vec<String> = ticks.iter().map(|v| format!("{v:.d$}")).collect();
        let exact = (labels.iter().zip(&ticks))
            .all(|(l, v)| l.parse::<f64>().is_ok_and(|x| (x - v).abs() <= 1e-6 * step));
        exact && labels.windows(2).all(|w| w[0] != w[1])
    };
    (0..=12)
        .find(|&d| fits(d))
        .unwrap_or_else(|| decimals(lo, hi))
}

/// The extremes of finite values, (∞, −∞) if none.
fn extremes(values: impl Iterator<Item = f64>) -> (f64, f64) {
    (values.filter(|v| v.is_finite())).fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
        (a.min(v), b.max(v))
    })
}

/// Width of the legend's column right of the plot for these labels [px]: none for a
/// single unnamed curve.
fn legend_width(curves: &[(&String, Curve)]) -> u32 {
    let longest = curves
        .iter()
        .map(|(k, _)| k.chars().count())
        .max()
        .unwrap_or(0);
    if curves.len() > 1 || longest > 0 {
        (70 + 9 * longest as u32).clamp(180, WIDTH / 2)
    } else {
        0
    }
}

/// One figure: `title`, its axes' labels, the merit's scale and the curves (values as in
/// sweep.csv).
fn draw(
    path: &Path,
    (title, x_label, y_label): (&str, String, String),
    scale: &Scale,
    curves: &BTreeMap<String, Curve>,
) -> anyhow::Result<()> {
    register_font()?;
    let err = plot_err(path);
    let mut curves: Vec<(&String, Curve)> = curves
        .iter()
        .map(|(k, c)| {
            let mut c: Curve = c.iter().map(|&(x, y)| (x, y * scale.factor)).collect();
            c.sort_by(|a, b| a.0.total_cmp(&b.0));
            (k, c)
        })
        .collect();
    curves.retain(|(_, c)| !c.is_empty());
    let points = || curves.iter().flat_map(|(_, c)| c.iter());
    let (x0, x1) = extremes(points().map(|p| p.0));
    // The x values are the sweep's own, shown whole; a single one gets a tenth of itself.
    let single = if x1 > x0 {
        0.0
    } else {
        0.1 * x0.abs().max(1.0)
    };
    let (x0, x1) = range(x0, x1, single);
    let (y0, y1) = if scale.flag {
        (-0.1, 1.1)
    } else {
        let (lo, hi) = extremes(points().map(|p| p.1));
        range(lo, hi, scale.resolution)
    };
    let root = BitMapBackend::new(path, (WIDTH, HEIGHT)).into_drawing_area();
    root.fill(&WHITE).map_err(&err)?;
    let root = root.titled(title, (FONT, 26)).map_err(&err)?;
    let legend = legend_width(&curves);
    let (plot, side) = root.split_horizontally(WIDTH - legend);
    let mut chart = ChartBuilder::on(&plot)
        .margin(15)
        .margin_right(25)
        .x_label_area_size(55)
        .y_label_area_size(100)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(&err)?;
    let y_ticks = if scale.flag { 3 } else { 11 };
    let (xd, yd) = (tick_decimals(x0, x1, 11), tick_decimals(y0, y1, y_ticks));
    chart
        .configure_mesh()
        .x_desc(x_label)
        .y_desc(y_label)
        .label_style((FONT, 16))
        .axis_desc_style((FONT, 18))
        .x_label_formatter(&|v| format!("{v:.xd$}"))
        .y_label_formatter(&|v| format!("{v:.yd$}"))
        .x_labels(11)
        .y_labels(y_ticks)
        .draw()
        .map_err(&err)?;
    if points().all(|p| !p.1.is_finite()) {
        let at = chart.plotting_area().get_pixel_range();
        let middle = (
            (at.0.start + at.0.end) / 2 - 120,
            (at.1.start + at.1.end) / 2,
        );
        let note = Text::new("NaN in every run", middle, (FONT, 22));
        plot.draw(&note).map_err(&err)?;
    }
    for (i, (_, pts)) in curves.iter().enumerate() {
        let [r, g, b] = PALETTE[i % PALETTE.len()];
        let colour = RGBColor(r, g, b);
        let style = colour.stroke_width(2);
        // Lines between neighbouring runs with values: a failed run leaves a gap.
        for pair in pts.windows(2) {
            if pair.iter().all(|p| p.1.is_finite()) {
                let line = PathElement::new(vec![pair[0], pair[1]], style);
                chart.draw_series([line]).map_err(&err)?;
            }
        }
        let size = marker(i, curves.len());
        let finite = pts.iter().filter(|p| p.1.is_finite());
        chart
            .draw_series(finite.map(|&p| Circle::new(p, size, colour.filled())))
            .map_err(&err)?;
    }
    if legend > 0 {
        draw_legend(path, &side, &curves)?;
    }
    root.present().map_err(&err)?;
    Ok(())
}

/// The radius of curve `i` of `n`'s markers [px]: earlier curves' larger, so that where
/// curves coincide rings show each.
fn marker(i: usize, n: usize) -> u32 {
    4 + 2 * (n - 1 - i).min(4) as u32
}

/// The legend in its column: a marked line and the label of each curve, top down.
fn draw_legend(
    path: &Path,
    side: &DrawingArea<BitMapBackend, Shift>,
    curves: &[(&String, Curve)],
) -> anyhow::Result<()> {
    let err = plot_err(path);
    for (i, (name, _)) in curves.iter().enumerate() {
        let [r, g, b] = PALETTE[i % PALETTE.len()];
        let colour = RGBColor(r, g, b);
        let y = 30 + 30 * i as i32;
        let line = PathElement::new(vec![(5, y), (45, y)], colour.stroke_width(2));
        side.draw(&line).map_err(&err)?;
        side.draw(&Circle::new(
            (25, y),
            marker(i, curves.len()),
            colour.filled(),
        ))
        .map_err(&err)?;
        side.draw(&Text::new(name.as_str(), (55, y - 9), (FONT, 16)))
            .map_err(&err)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A merit that varies less than its resolution spans the resolution, whose ticks
    /// at `decimals` are distinct; one that varies more spans its data.
    #[test]
    fn ranges_hold_the_resolution() {
        let (lo, hi) = range(51.6, 51.6 + 1e-9, 0.1);
        assert!(
            (hi - lo - 0.11).abs() < 1e-9 && lo < 51.6 && hi > 51.6,
            "{lo} {hi}"
        );
        assert_eq!(decimals(lo, hi), 2);
        let (lo, hi) = range(40.0, 70.0, 0.1);
        assert!((lo - 38.5).abs() < 1e-9 && (hi - 71.5).abs() < 1e-9);
        assert_eq!(range(f64::INFINITY, f64::NEG_INFINITY, 0.1), (0.0, 1.0));
        let (lo, hi) = range(1e9, 1e9, 0.0);
        assert!(hi > lo && hi - lo >= 1.0);
    }

    /// Tick labels are distinct and exact with no more decimals than they need.
    #[test]
    fn ticks_take_the_decimals_they_need() {
        assert_eq!(tick_decimals(0.0007, 0.0077, 11), 3);
        assert_eq!(tick_decimals(38.5, 71.5, 11), 0);
        assert_eq!(tick_decimals(-0.1, 1.1, 3), 1);
        assert_eq!(tick_decimals(3500.0, 16500.0, 11), 0);
        let (lo, hi) = range(51.6, 51.6, 0.1);
        let d = tick_decimals(lo, hi, 11);
        assert_eq!(d, 2, "{lo} {hi}");
    }
}
