//! The paper's figures as PNG files in the run folder, drawn when the run ends:
//! `fig6-wheel-speeds.png` (tractor wheel speeds, by axle), `fig7-cm-velocities.png`
//! (every unit's CM velocity) and `hitch-forces.png`.
//!
//! Text is set in DejaVu Sans, shipped inside the `dejavu` crate, so the figures build
//! and render without any system font.
//!
//! The curves are kept decimated as the rows come ([`Decimated`]: at most
//! [`POINTS`](run::sinks::decimate::POINTS) points each, min/max per bucket), so the sink's
//! memory is bounded whatever the run's length, and a run of up to that many rows is
//! drawn from every row. Their state is what a checkpoint holds ([`PlotSink::state`],
//! [`PlotSink::restore`]).

use dynamics::Unit;
use plotters::prelude::*;
use run::codec::{decode_part, encode_part};
use run::sinks::decimate::Decimated;
use run::{Col, Columns, Resumed, Row, Sink, SinkContext, SinkEntry};
use scenario::Scenario;
use std::path::{Path, PathBuf};

/// Size of every figure [px].
pub const WIDTH: u32 = 1600;
pub const HEIGHT: u32 = 1000;
/// File names in the run folder.
pub const FIG6: &str = "fig6-wheel-speeds.png";
pub const FIG7: &str = "fig7-cm-velocities.png";
pub const HITCH: &str = "hitch-forces.png";

pub use crate::colours::PALETTE;

pub const FONT: &str = "sans-serif";

/// Registers the shipped font with plotters (once per process).
pub fn register_font() -> anyhow::Result<()> {
    static DONE: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    let ok = *DONE.get_or_init(|| {
        plotters::style::register_font(FONT, FontStyle::Normal, dejavu::sans::regular()).is_ok()
    });
    anyhow::ensure!(ok, "the shipped DejaVu Sans font did not load");
    Ok(())
}

/// One curve of a panel: the points (t, value) of a column divided by `divisor` (1 for
/// SI units), filled in when the figure is drawn.
struct Curve {
    name: String,
    colour: [u8; 3],
    series: usize,
    divisor: f64,
    points: Vec<(f64, f64)>,
}

/// One chart of a figure.
struct Panel {
    title: String,
    y_label: String,
    curves: Vec<Curve>,
}

/// One PNG file: stacked panels sharing the time axis.
struct Figure {
    file: &'static str,
    title: &'static str,
    panels: Vec<Panel>,
}

/// Collects the series of Figs. 6 and 7 and the hitch forces; draws them at the end.
pub struct PlotSink {
    dir: PathBuf,
    figures: Vec<Figure>,
    /// The columns drawn, and their curves so far (in the same order).
    series: Vec<Col>,
    curves: Decimated,
}

impl PlotSink {
    pub fn new(scenario: &Scenario, columns: &Columns, run_dir: &Path) -> PlotSink {
        let mut series = Vec::new();
        let mut curve = |name: String, colour: usize, col: Col, divisor: f64| {
            series.push(col);
            Curve {
                name,
                colour: PALETTE[colour % PALETTE.len()],
                series: series.len() - 1,
                divisor,
                points: Vec::new(),
            }
        };
        let mut figures = vec![Figure {
            file: FIG6,
            title: "Fig. 6: tractor wheel speeds ω = v·h / Z (eq. 15)",
            panels: fig6(scenario, columns, &mut curve),
        }];
        let velocities: Vec<_> = columns
            .units
            .iter()
            .map(|u| (&u.name, u.velocity))
            .collect();
        let hitches: Vec<_> = columns
            .units
            .iter()
            .filter_map(|u| Some((&u.name, u.hitch?)))
            .collect();
        type Label = fn(&str) -> String;
        let by_axis: [(&'static str, &'static str, Label, Label, _, f64); 2] = [
            (
                FIG7,
                "Fig. 7: velocities of the units' centres of mass",
                |q| format!("v_{q} of the CM (world frame)"),
                |q| format!("v_{q} [m/s]"),
                velocities,
                1.0,
            ),
            (
                HITCH,
                "Hitch forces, world frame",
                |q| format!("F_{q} at each unit's front hitch (on the unit ahead)"),
                |q| format!("F_{q} [kN]"),
                hitches,
                1000.0,
            ),
        ];
        for (file, title, panel, y_label, vectors, divisor) in by_axis {
            if !vectors.is_empty() {
                let panels = per_axis(panel, y_label, &vectors, divisor, &mut curve);
                figures.push(Figure {
                    file,
                    title,
                    panels,
                });
            }
        }
        PlotSink {
            dir: run_dir.to_path_buf(),
            figures,
            curves: Decimated::new(series.len()),
            series,
        }
    }

    /// The curves gathered so far.
    pub fn state(&self) -> &Decimated {
        &self.curves
    }

    /// Its registration with a run: fresh, or continued from its part of a checkpoint
    /// (none if the run that wrote it drew no figures: then it draws none either).
    pub fn entry() -> SinkEntry {
        SinkEntry::new("figures", |ctx: &SinkContext, resumed: Option<Resumed>| {
            let mut sink = PlotSink::new(ctx.scenario, ctx.columns, ctx.dir);
            match resumed {
                None => {}
                Some(Resumed { part: None, .. }) => return Ok(None),
                Some(Resumed {
                    part: Some(p),
                    rows,
                }) => sink.rewind(p, rows)?,
            }
            Ok(Some(Box::new(sink) as Box<dyn Sink>))
        })
    }

    /// Continue from a checkpoint's curves, which must be of this scenario's figures.
    pub fn restore(&mut self, curves: Decimated) -> anyhow::Result<()> {
        anyhow::ensure!(
            curves.curves() == self.series.len(),
            "the plot state has {} curves, the figures {}",
            curves.curves(),
            self.series.len()
        );
        self.curves = curves;
        Ok(())
    }
}

/// Fig. 6: a panel per axle of the tractor (front first), a curve per wheel [rpm].
fn fig6(
    scenario: &Scenario,
    columns: &Columns,
    curve: &mut impl FnMut(String, usize, Col, f64) -> Curve,
) -> Vec<Panel> {
    let mut axles: Vec<(f64, Vec<usize>)> = Vec::new();
    for (i, w) in scenario.units[0].model.chassis().wheels.iter().enumerate() {
        match axles
            .iter_mut()
            .find(|(x, _)| (x - w.centre.x).abs() < 0.01)
        {
            Some((_, a)) => a.push(i),
            None => axles.push((w.centre.x, vec![i])),
        }
    }
    // Front axle first.
    axles.sort_by(|a, b| b.0.total_cmp(&a.0));
    let n = axles.len();
    let wheels = &columns.units[0].wheels;
    axles
        .iter()
        .enumerate()
        .map(|(k, (_, axle))| Panel {
            title: match (k, n) {
                (0, 2) => "front axle".to_string(),
                (1, 2) => "rear axle".to_string(),
                _ => format!("axle {}", k + 1),
            },
            y_label: "ω [rpm]".into(),
            curves: axle
                .iter()
                .map(|&i| curve(format!("ω{}", wheels[i].name), i, wheels[i].rpm, 1.0))
                .collect(),
        })
        .collect()
}

/// A panel per axis x, y, z, a curve per named vector of columns.
fn per_axis(
    title: impl Fn(&str) -> String,
    y_label: impl Fn(&str) -> String,
    vectors: &[(&String, [Col; 3])],
    divisor: f64,
    curve: &mut impl FnMut(String, usize, Col, f64) -> Curve,
) -> Vec<Panel> {
    ["x", "y", "z"]
        .iter()
        .enumerate()
        .map(|(k, q)| Panel {
            title: title(q),
            y_label: y_label(q),
            curves: vectors
                .iter()
                .enumerate()
                .map(|(i, (name, cols))| curve((*name).clone(), i, cols[k], divisor))
                .collect(),
        })
        .collect()
}

/// Value range of the curves with a margin; a flat or empty series gets a unit span.
fn y_range(curves: &[Curve]) -> (f64, f64) {
    let (lo, hi) = curves
        .iter()
        .flat_map(|c| c.points.iter().map(|p| p.1))
        .filter(|v| v.is_finite())
        .fold((f64::MAX, f64::MIN), |(lo, hi), v| (lo.min(v), hi.max(v)));
    if lo > hi {
        return (-1.0, 1.0);
    }
    let span = hi - lo;
    let pad = if span > 1e-9 * hi.abs().max(lo.abs()).max(1e-12) {
        0.06 * span
    } else {
        0.5 * hi.abs().max(1.0) * 1e-3
    };
    (lo - pad, hi + pad)
}

/// Decimals for tick labels about a tenth of the range apart.
pub fn decimals(y0: f64, y1: f64) -> usize {
    let step = (y1 - y0).abs() / 10.0;
    if step > 0.0 && step.is_finite() {
        (-step.log10().floor()).clamp(0.0, 9.0) as usize
    } else {
        0
    }
}

pub fn plot_err<E: std::fmt::Display>(path: &Path) -> impl Fn(E) -> anyhow::Error + '_ {
    move |e| anyhow::anyhow!("drawing {}: {e}", path.display())
}

/// Draws a figure of stacked panels sharing the time axis, which spans `span` (the
/// times of the first and the latest row, if any).
///
/// Curves of every row (`whole`) are each one joined line. Decimated curves alternate
/// between the extremes of neighbouring buckets, nearly vertical zigzags whose joins
/// plotters' polygon for a line 2 px wide turns into spikes reaching far past the points
/// (out of the panel), so they are drawn segment by segment, without joins.
fn draw(
    path: &Path,
    title: &str,
    span: Option<(f64, f64)>,
    whole: bool,
    panels: &[Panel],
) -> anyhow::Result<()> {
    register_font()?;
    let err = plot_err(path);
    let root = BitMapBackend::new(path, (WIDTH, HEIGHT)).into_drawing_area();
    root.fill(&WHITE).map_err(&err)?;
    let root = root.titled(title, (FONT, 30)).map_err(&err)?;
    let (t0, t1) = span.unwrap_or((0.0, 1.0));
    let t1 = t1.max(t0 + 1e-6);
    for (area, p) in root.split_evenly((panels.len(), 1)).iter().zip(panels) {
        let (y0, y1) = y_range(&p.curves);
        let mut chart = ChartBuilder::on(area)
            .caption(&p.title, (FONT, 20))
            .margin(10)
            .margin_right(30)
            .x_label_area_size(45)
            .y_label_area_size(95)
            .build_cartesian_2d(t0..t1, y0..y1)
            .map_err(&err)?;
        chart
            .configure_mesh()
            .x_desc("t [s]")
            .y_desc(p.y_label.as_str())
            .label_style((FONT, 16))
            .axis_desc_style((FONT, 18))
            .y_label_formatter(&|v| format!("{v:.*}", decimals(y0, y1)))
            .draw()
            .map_err(&err)?;
        for c in &p.curves {
            let [r, g, b] = c.colour;
            let style = RGBColor(r, g, b).stroke_width(2);
            let points = c.points.iter().copied();
            if whole {
                chart.draw_series(LineSeries::new(points, style))
            } else {
                let segments = c.points.windows(2);
                chart.draw_series(segments.map(|w| PathElement::new(vec![w[0], w[1]], style)))
            }
            .map_err(&err)?
            .label(c.name.as_str())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], style));
        }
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

impl Sink for PlotSink {
    fn write(&mut self, row: &Row) -> anyhow::Result<()> {
        self.curves
            .push(row.t(), self.series.iter().map(|col| row[*col]));
        Ok(())
    }

    /// Draws the figures of what was computed (the whole run, or up to where it stopped).
    fn finish(&mut self) -> anyhow::Result<()> {
        let (span, whole) = (self.curves.span(), self.curves.is_whole());
        for f in &mut self.figures {
            for c in f.panels.iter_mut().flat_map(|p| &mut p.curves) {
                let points = self.curves.points(c.series);
                c.points = points.iter().map(|p| (p.t, p.v / c.divisor)).collect();
            }
            draw(&self.dir.join(f.file), f.title, span, whole, &f.panels)?;
        }
        Ok(())
    }

    fn save(&self, out: &mut dyn std::io::Write) -> anyhow::Result<()> {
        encode_part(&self.curves, out)
    }

    fn rewind(&mut self, part: &[u8], _rows: u64) -> anyhow::Result<()> {
        self.restore(decode_part(part, "the figures")?)
    }
}
