//! Drawing the run's time figures: stacked panels over one time axis, a legend strip
//! right of each panel (off the data), ticks chosen here (at least four on y, labels
//! told apart), a resolution floor per panel and dashes for curves that may hide others.

use crate::plots::{plot_err, register_font, FONT, HEIGHT, WIDTH};
use plotters::coord::ranged1d::{DefaultFormatting, KeyPointHint, Ranged};
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::ops::Range;
use std::path::Path;

/// The colour of the steady part's band (light grey, no curve's).
pub const STEADY_BAND: [u8; 3] = [232, 232, 232];

/// Width of the legend strip right of each panel [px].
pub const LEGEND: u32 = 190;

/// Stroke patterns by a curve's `dash`: on, off, on, … [px]; the first is solid. A pair
/// of curves that may lie on each other gets two of them, so both show.
const DASHES: [&[f64]; 4] = [&[], &[14.0, 7.0], &[3.0, 5.0], &[14.0, 5.0, 3.0, 5.0]];

/// One curve of a panel: the points (t, value × `scale`) of a series, filled in when the
/// figure is drawn.
pub(crate) struct Curve {
    pub name: String,
    pub colour: [u8; 3],
    /// Its stroke, an index into [`DASHES`] (modulo their number).
    pub dash: usize,
    pub series: usize,
    pub scale: f64,
    pub points: Vec<(f64, f64)>,
}

/// One chart of a figure; its y range is at least `floor` wide, so that a curve varying
/// by roundoff draws flat rather than as noise blown up to the panel's height.
pub(crate) struct Panel {
    pub title: String,
    pub y_label: String,
    pub floor: f64,
    pub curves: Vec<Curve>,
}

/// One PNG file: stacked panels sharing the time axis, the steady part (from `steady`
/// on) shaded if given.
pub(crate) struct Figure {
    pub file: &'static str,
    pub title: String,
    pub steady: Option<f64>,
    pub panels: Vec<Panel>,
}

/// Ticks over `lo..=hi`: multiples of the widest step 1, 2 or 5 × 10^e giving at least
/// `least` of them, and the decimals of that step (so no two labels read alike).
pub fn ticks(lo: f64, hi: f64, least: usize) -> (Vec<f64>, usize) {
    if !(lo.is_finite() && hi.is_finite() && hi > lo) {
        return (vec![lo], 0);
    }
    let top = (hi - lo).log10().floor() as i32 + 1;
    for e in (top - 40..=top).rev() {
        for m in [5_i64, 2, 1] {
            // step = m · 10^e, dividing by 10^−e for e < 0 so that ticks are the nearest
            // doubles to their decimals.
            let tick = |i: i64| {
                let n = (i * m) as f64;
                if e < 0 {
                    n / 10f64.powi(-e)
                } else {
                    n * 10f64.powi(e)
                }
            };
            let step = tick(1);
            let (first, last) = ((lo / step).ceil() as i64, (hi / step).floor() as i64);
            if last - first + 1 >= least as i64 {
                return ((first..=last).map(tick).collect(), (-e).max(0) as usize);
            }
        }
    }
    (vec![lo, hi], 9)
}

/// An axis over `range` with ticks (and grid lines) exactly at `ticks`.
pub(crate) struct Ticked {
    range: RangedCoordf64,
    ticks: Vec<f64>,
}

impl Ticked {
    pub fn new(range: Range<f64>, ticks: Vec<f64>) -> Ticked {
        Ticked {
            range: range.into(),
            ticks,
        }
    }
}

impl Ranged for Ticked {
    type FormatOption = DefaultFormatting;
    type ValueType = f64;

    fn map(&self, value: &f64, limit: (i32, i32)) -> i32 {
        self.range.map(value, limit)
    }

    /// The ticks as the bold grid lines, no light ones.
    fn key_points<H: KeyPointHint>(&self, hint: H) -> Vec<f64> {
        if hint.weight().allow_light_points() {
            Vec::new()
        } else {
            self.ticks.clone()
        }
    }

    fn range(&self) -> Range<f64> {
        self.range.range()
    }
}

/// The y range of a panel: the curves' values, at least `floor` wide, with room below
/// and more above (for the steady part's label).
fn y_range(curves: &[Curve], floor: f64) -> (f64, f64) {
    let (mut lo, mut hi) = curves
        .iter()
        .flat_map(|c| c.points.iter().map(|p| p.1))
        .filter(|v| v.is_finite())
        .fold((f64::MAX, f64::MIN), |(lo, hi), v| (lo.min(v), hi.max(v)));
    if lo > hi {
        (lo, hi) = (0.0, 0.0);
    }
    let floor = floor.max(1e-12 * hi.abs().max(lo.abs()));
    if hi - lo < floor {
        let mid = 0.5 * (lo + hi);
        (lo, hi) = (mid - 0.5 * floor, mid + 0.5 * floor);
    }
    let span = hi - lo;
    (lo - 0.05 * span, hi + 0.14 * span)
}

/// The stretches of a polyline to stroke: the on-parts of `pattern` [px] laid along its
/// length on screen (`px`, the points in pixels), the whole polyline if `pattern` is
/// empty; broken at non-finite points and, unless `joined`, at every point.
fn pieces(
    data: &[(f64, f64)],
    px: &[(f64, f64)],
    pattern: &[f64],
    joined: bool,
) -> Vec<Vec<(f64, f64)>> {
    let mut out = Vec::new();
    let mut piece: Vec<(f64, f64)> = Vec::new();
    let flush = |piece: &mut Vec<(f64, f64)>, out: &mut Vec<Vec<(f64, f64)>>| {
        if piece.len() >= 2 {
            out.push(std::mem::take(piece));
        }
        piece.clear();
    };
    let (mut k, mut left) = (0, pattern.first().copied().unwrap_or(f64::INFINITY));
    let finite = |p: (f64, f64)| p.0.is_finite() && p.1.is_finite();
    for i in 1..data.len() {
        let (a, b) = (data[i - 1], data[i]);
        if !(finite(a) && finite(b)) {
            flush(&mut piece, &mut out);
            continue;
        }
        let len = (px[i].0 - px[i - 1].0).hypot(px[i].1 - px[i - 1].1);
        let at = |s: f64| {
            let u = if len > 0.0 { s / len } else { 0.0 };
            (a.0 + (b.0 - a.0) * u, a.1 + (b.1 - a.1) * u)
        };
        if k % 2 == 0 && piece.is_empty() {
            piece.push(a);
        }
        let mut s = 0.0;
        while len - s > left {
            s += left;
            piece.push(at(s));
            if k % 2 == 0 {
                flush(&mut piece, &mut out);
            }
            k = (k + 1) % pattern.len();
            left = pattern[k];
        }
        left -= len - s;
        if k % 2 == 0 {
            piece.push(b);
            if !joined {
                flush(&mut piece, &mut out);
            }
        }
    }
    flush(&mut piece, &mut out);
    out
}

/// `[r, g, b]` as a plotters colour.
pub(crate) fn rgb([r, g, b]: [u8; 3]) -> RGBColor {
    RGBColor(r, g, b)
}

/// Text of `size` px anchored at `pos`.
pub(crate) fn text(size: u32, h: HPos, v: VPos) -> TextStyle<'static> {
    TextStyle::from((FONT, size).into_font()).pos(Pos::new(h, v))
}

/// Draws a figure; the time axis spans `span` (the times of the first and the latest
/// row, if any).
///
/// Curves of every row (`whole`) are joined lines. Decimated curves alternate between
/// the extremes of neighbouring buckets, nearly vertical zigzags whose joins plotters'
/// polygon for a line 2 px wide turns into spikes reaching far past the points (out of
/// the panel), so they are drawn segment by segment, without joins.
pub(crate) fn figure(
    path: &Path,
    f: &Figure,
    span: Option<(f64, f64)>,
    whole: bool,
) -> anyhow::Result<()> {
    register_font()?;
    let err = plot_err(path);
    let root = BitMapBackend::new(path, (WIDTH, HEIGHT)).into_drawing_area();
    root.fill(&WHITE).map_err(&err)?;
    let root = root.titled(&f.title, (FONT, 28)).map_err(&err)?;
    let (t0, t1) = span.unwrap_or((0.0, 1.0));
    let t1 = t1.max(t0 + 1e-6);
    for (area, p) in root.split_evenly((f.panels.len(), 1)).iter().zip(&f.panels) {
        let (plot, legend) = area.split_horizontally(area.dim_in_pixel().0 - LEGEND);
        let (y0, y1) = y_range(&p.curves, p.floor);
        let (yt, yd) = ticks(y0, y1, 4);
        let (xt, xd) = ticks(t0, t1, 6);
        let mut chart = ChartBuilder::on(&plot)
            .caption(&p.title, (FONT, 20))
            .margin(10)
            .margin_right(20)
            .x_label_area_size(45)
            .y_label_area_size(95)
            .build_cartesian_2d(Ticked::new(t0..t1, xt), Ticked::new(y0..y1, yt))
            .map_err(&err)?;
        let steady = f.steady.filter(|s| *s < t1).map(|s| s.max(t0));
        if let Some(s) = steady {
            let band = rgb(STEADY_BAND).filled();
            chart
                .draw_series([Rectangle::new([(s, y0), (t1, y1)], band)])
                .map_err(&err)?;
        }
        chart
            .configure_mesh()
            .x_desc("t [s]")
            .y_desc(p.y_label.as_str())
            .label_style((FONT, 16))
            .axis_desc_style((FONT, 18))
            .x_label_formatter(&|v| format!("{v:.xd$}"))
            .y_label_formatter(&|v| format!("{v:.yd$}"))
            .draw()
            .map_err(&err)?;
        if let Some(s) = steady {
            let label = format!("steady part, t ≥ {} s", crate::paper::seconds(s));
            let label = EmptyElement::at((s, y1))
                + Text::new(label, (6, 4), text(15, HPos::Left, VPos::Top));
            chart.draw_series([label]).map_err(&err)?;
        }
        for c in &p.curves {
            let style = rgb(c.colour).stroke_width(2);
            let px: Vec<(f64, f64)> = (c.points.iter())
                .map(|q| {
                    let (x, y) = chart.backend_coord(q);
                    (x as f64, y as f64)
                })
                .collect();
            let dash = DASHES[c.dash % DASHES.len()];
            let lines = pieces(&c.points, &px, dash, whole);
            chart
                .draw_series(lines.into_iter().map(|l| PathElement::new(l, style)))
                .map_err(&err)?;
        }
        draw_legend(&legend, &p.curves).map_err(&err)?;
    }
    root.present().map_err(&err)?;
    Ok(())
}

/// A panel's legend in its strip: each curve's stroke and name, from the top down.
fn draw_legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    curves: &[Curve],
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    for (k, c) in curves.iter().enumerate() {
        let y = 45.0 + 24.0 * k as f64;
        let swatch = [(4.0, y), (48.0, y)];
        let style = rgb(c.colour).stroke_width(2);
        for l in pieces(&swatch, &swatch, DASHES[c.dash % DASHES.len()], true) {
            let l: Vec<(i32, i32)> = l.iter().map(|p| (p.0 as i32, p.1 as i32)).collect();
            area.draw(&PathElement::new(l, style))?;
        }
        let at = (56, y as i32);
        area.draw(&Text::new(
            c.name.clone(),
            at,
            text(16, HPos::Left, VPos::Center),
        ))?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_are_at_least_four_and_read_apart() {
        for (lo, hi) in [
            (0.0, 1.0),
            (-0.005, 0.0051),
            (29.3, 29.4),
            (1e-4, 3e-4),
            (-52.0, 51.0),
        ] {
            let (t, d) = ticks(lo, hi, 4);
            assert!(t.len() >= 4 && t.len() <= 11, "{lo}..{hi}: {t:?}");
            assert!(t.iter().all(|v| (lo..=hi).contains(v)), "{t:?}");
            let labels: Vec<String> = t.iter().map(|v| format!("{v:.d$}")).collect();
            let mut distinct = labels.clone();
            distinct.dedup();
            assert_eq!(labels, distinct, "{lo}..{hi}");
        }
    }

    #[test]
    fn a_flat_curve_spans_the_floor() {
        let curve = Curve {
            name: String::new(),
            colour: [0; 3],
            dash: 0,
            series: 0,
            scale: 1.0,
            points: vec![(0.0, 3.0), (1.0, 3.0 + 1e-13)],
        };
        let (lo, hi) = y_range(&[curve], 0.01);
        assert!(hi - lo >= 0.01 && lo < 3.0 && hi > 3.0, "{lo}..{hi}");
    }

    #[test]
    fn dashes_alternate_along_the_length() {
        let line = [(0.0, 0.0), (100.0, 0.0)];
        let on = pieces(&line, &line, &[10.0, 5.0], true);
        // 0–10, 15–25, …, 90–100: seven dashes.
        assert_eq!(on.len(), 7, "{on:?}");
        assert_eq!(on[1], vec![(15.0, 0.0), (25.0, 0.0)]);
        let gap = [
            (0.0, 0.0),
            (1.0, 1.0),
            (2.0, f64::NAN),
            (3.0, 0.0),
            (4.0, 1.0),
        ];
        let solid = pieces(&gap, &gap, &[], true);
        assert_eq!(solid.len(), 2);
    }
}
