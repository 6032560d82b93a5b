//! The run's figures as PNG files in its folder, drawn when the run ends:
//! `fig6-wheel-speeds.png` (the tractor's wheel speeds, by axle), `fig7-cm-velocities.png`
//! (every unit's CM velocity, world frame, as the paper's Fig. 7), `body-velocities.png`
//! (the same in each body's frame, and the yaw rates), `hitch-forces.png` (on each
//! trailer, in its drawbar's frame) and `paper-comparison.png` (the steady part's
//! peak-to-peak values beside the paper's).
//!
//! Every unit's curves are drawn in its colour ([`unit_colour`]), a panel's wheels in
//! [`PALETTE`]; a curve that may lie on another is dashed.
//!
//! Text is set in DejaVu Sans, shipped inside the `dejavu` crate, so the figures build
//! and render without any system font.
//!
//! The curves are kept decimated as the rows come ([`Decimated`]: at most
//! [`POINTS`](run::sinks::decimate::POINTS) points each, min/max per bucket), so the sink's
//! memory is bounded whatever the run's length, and a run of up to that many rows is
//! drawn from every row. Their state is what a checkpoint holds ([`PlotSink::state`],
//! [`PlotSink::restore`]). The steady part's peak-to-peak values are curves there too,
//! NaN before `steady_from`: a bucket's min/max passes over NaN, so the extremes of such
//! a curve are those of its steady rows, exactly, at any length.

use crate::colours::{series_colour, unit_colour};
use crate::draw::{self, Curve, Figure, Panel};
use crate::paper::{self, Comparison, UnitPeaks};
use dynamics::Unit;
use plotters::prelude::*;
use run::codec::{decode_part, encode_part};
use run::sinks::columns::UnitCols;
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
pub const BODY: &str = "body-velocities.png";
pub const HITCH: &str = "hitch-forces.png";
pub const PAPER: &str = "paper-comparison.png";

pub use crate::colours::PALETTE;
pub use crate::draw::{LEGEND, STEADY_BAND};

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

/// A curve kept: a column's value per row, or (`steady_only`) NaN before the steady part.
#[derive(Debug, Clone, Copy)]
struct Source {
    col: Col,
    steady_only: bool,
}

/// Where the comparison's values are among the curves kept: per unit its steady v_x and
/// v_y, per tractor wheel its label and steady speed.
struct Steady {
    units: Vec<(String, [usize; 2])>,
    wheels: Vec<(String, usize)>,
}

/// Collects the series of the figures; draws them at the end.
pub struct PlotSink {
    dir: PathBuf,
    steady_from: f64,
    figures: Vec<Figure>,
    steady: Steady,
    /// The curves kept, and their points so far (in the same order).
    series: Vec<Source>,
    curves: Decimated,
}

/// Collects the curves' sources and makes the figures' curves of them.
#[derive(Default)]
struct Sources(Vec<Source>);

impl Sources {
    fn add(&mut self, col: Col, steady_only: bool) -> usize {
        self.0.push(Source { col, steady_only });
        self.0.len() - 1
    }

    /// A curve named `name` in `colour` and stroke `dash` of column `col` × `scale`.
    fn curve(
        &mut self,
        name: &str,
        (colour, dash): ([u8; 3], usize),
        col: Col,
        scale: f64,
    ) -> Curve {
        Curve {
            name: name.to_string(),
            colour,
            dash,
            series: self.add(col, false),
            scale,
            points: Vec::new(),
        }
    }

    /// A panel of a curve per unit of `units` (index, name, column), each in its colour.
    fn per_unit(
        &mut self,
        (title, y_label, floor): (String, String, f64),
        units: &[(usize, &str, Col)],
        scale: f64,
    ) -> Panel {
        Panel {
            title,
            y_label,
            floor,
            curves: (units.iter())
                .map(|&(i, name, col)| self.curve(name, (unit_colour(i), i), col, scale))
                .collect(),
        }
    }
}

impl PlotSink {
    pub fn new(scenario: &Scenario, columns: &Columns, run_dir: &Path) -> PlotSink {
        let mut s = Sources::default();
        let steady = Some(scenario.steady_from);
        let mut figures = vec![
            Figure {
                file: FIG6,
                title: "Fig. 6: tractor wheel speeds ω = v·h / Z (eq. 15)".into(),
                steady,
                panels: fig6(scenario, columns, &mut s),
            },
            Figure {
                file: FIG7,
                title: "Fig. 7: velocities of the units' centres of mass, world frame".into(),
                steady,
                panels: fig7(columns, &mut s),
            },
            Figure {
                file: BODY,
                title: "Body frame: v_x forward, v_y to the left, and the yaw rate ω_z".into(),
                steady: None,
                panels: body(columns, &mut s),
            },
        ];
        let panels = hitch(columns, &mut s);
        if panels.iter().any(|p| !p.curves.is_empty()) {
            figures.push(Figure {
                file: HITCH,
                title: "Hitch forces on each trailer, in its drawbar's frame \
                        (world frame in timeseries.csv)"
                    .into(),
                steady: None,
                panels,
            });
        }
        let steady = Steady {
            units: (columns.units.iter())
                .map(|u| {
                    let [x, y, _] = u.velocity;
                    (u.name.clone(), [s.add(x, true), s.add(y, true)])
                })
                .collect(),
            wheels: (columns.units[0].wheels.iter())
                .map(|w| (w.name.clone(), s.add(w.rpm, true)))
                .collect(),
        };
        // Which run: exact and macro-coupled runs would look alike without it.
        let run = format!(
            "{} · coupling {}",
            scenario.name, scenario.schedule.coupling
        );
        for f in &mut figures {
            f.title = format!("{} — {run}", f.title);
        }
        PlotSink {
            dir: run_dir.to_path_buf(),
            steady_from: scenario.steady_from,
            figures,
            steady,
            curves: Decimated::new(s.0.len()),
            series: s.0,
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

    /// Peak-to-peak of kept curve `i`: over its numbers, NaN (rows before the steady
    /// part) left out; `None` without any.
    fn peak_to_peak(&self, i: usize) -> Option<f64> {
        let (lo, hi) = (self.curves.points(i).iter())
            .map(|p| p.v)
            .filter(|v| !v.is_nan())
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
                (lo.min(v), hi.max(v))
            });
        Some(hi - lo).filter(|d| d.is_finite())
    }

    /// What `paper-comparison.png` shows: the steady part's peak-to-peak values so far.
    pub fn comparison(&self) -> Comparison {
        Comparison {
            from: self.steady_from,
            until: self.curves.span().map(|s| s.1),
            units: (self.steady.units.iter())
                .map(|(name, [x, y])| UnitPeaks {
                    name: name.clone(),
                    vx: self.peak_to_peak(*x),
                    vy: self.peak_to_peak(*y),
                })
                .collect(),
            wheels: (self.steady.wheels.iter())
                .map(|(name, i)| (name.clone(), self.peak_to_peak(*i)))
                .collect(),
        }
    }
}

/// The units that have a column `f`: their index, name and that column.
fn of(columns: &Columns, f: impl Fn(&UnitCols) -> Option<Col>) -> Vec<(usize, &str, Col)> {
    (columns.units.iter().enumerate())
        .filter_map(|(i, u)| Some((i, u.name.as_str(), f(u)?)))
        .collect()
}

/// Fig. 7: a panel per world axis, a curve per unit [m/s].
fn fig7(columns: &Columns, s: &mut Sources) -> Vec<Panel> {
    (["x", "y", "z"].iter().enumerate())
        .map(|(k, q)| {
            let panel = (
                format!("v_{q} of the CM, world frame"),
                format!("v_{q} [m/s]"),
                0.01,
            );
            s.per_unit(panel, &of(columns, |u| Some(u.velocity[k])), 1.0)
        })
        .collect()
}

/// The body frame: each unit's forward and leftward velocity [m/s] and its yaw rate
/// [rad/s], steady in a steady turn where the world components swing.
fn body(columns: &Columns, s: &mut Sources) -> Vec<Panel> {
    let panels = [
        ("v_x of the CM, forward (body frame)", "v_x [m/s]", 0.01),
        ("v_y of the CM, to the left (body frame)", "v_y [m/s]", 0.01),
        ("yaw rate ω_z of the body", "ω_z [rad/s]", 0.001),
    ];
    (panels.iter().enumerate())
        .map(|(k, &(title, y, floor))| {
            let cols = of(columns, |u| match k {
                0 | 1 => Some(u.velocity_body[k]),
                _ => Some(u.yaw_rate),
            });
            s.per_unit((title.into(), y.into(), floor), &cols, 1.0)
        })
        .collect()
}

/// The hitch force on each trailer in its drawbar's frame [kN]: draft, side force and
/// F_z; the force on the trailer, so F_z on it is −`hitch.fz` (the force on the unit
/// ahead).
fn hitch(columns: &Columns, s: &mut Sources) -> Vec<Panel> {
    let panels = [
        (
            "draft: the pull on the trailer along its heading",
            "draft [kN]",
        ),
        ("side force on the trailer, to its left", "side [kN]"),
        ("F_z on the trailer at its hitch, up", "F_z [kN]"),
    ];
    (panels.iter().enumerate())
        .map(|(k, &(title, y))| {
            let (cols, scale) = match k {
                0 | 1 => (of(columns, |u| Some(u.drawbar?[k])), 1e-3),
                _ => (of(columns, |u| Some(u.hitch?[2])), -1e-3),
            };
            s.per_unit((title.into(), y.into(), 0.1), &cols, scale)
        })
        .collect()
}

/// Fig. 6: a panel per axle of the tractor (front first), a curve per wheel [rpm], the
/// second of an axle dashed (left and right lie on each other in a straight run).
fn fig6(scenario: &Scenario, columns: &Columns, s: &mut Sources) -> Vec<Panel> {
    let axles = scenario.units[0].model.chassis().axles();
    let n = axles.len();
    let wheels = &columns.units[0].wheels;
    axles
        .iter()
        .enumerate()
        .map(|(k, axle)| Panel {
            title: match (k, n) {
                (0, 2) => "front axle".to_string(),
                (1, 2) => "rear axle".to_string(),
                _ => format!("axle {}", k + 1),
            },
            y_label: "ω [rpm]".into(),
            floor: 0.1,
            curves: (axle.iter().enumerate())
                .map(|(j, &i)| {
                    let name = format!("ω{}", wheels[i].name);
                    s.curve(&name, (series_colour(i), j), wheels[i].rpm, 1.0)
                })
                .collect(),
        })
        .collect()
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

impl Sink for PlotSink {
    fn write(&mut self, row: &Row) -> anyhow::Result<()> {
        let t = row.t();
        let steady = t >= self.steady_from;
        let values = (self.series.iter()).map(|s| {
            if s.steady_only && !steady {
                f64::NAN
            } else {
                row[s.col]
            }
        });
        self.curves.push(t, values);
        Ok(())
    }

    /// Draws the figures of what was computed (the whole run, or up to where it stopped).
    fn finish(&mut self) -> anyhow::Result<()> {
        let (span, whole) = (self.curves.span(), self.curves.is_whole());
        for f in &mut self.figures {
            for c in f.panels.iter_mut().flat_map(|p| &mut p.curves) {
                let points = self.curves.points(c.series);
                c.points = points.iter().map(|p| (p.t, p.v * c.scale)).collect();
            }
            draw::figure(&self.dir.join(f.file), f, span, whole)?;
        }
        paper::draw(&self.dir.join(PAPER), &self.comparison())
    }

    fn save(&self, out: &mut dyn std::io::Write) -> anyhow::Result<()> {
        encode_part(&self.curves, out)
    }

    fn rewind(&mut self, part: &[u8], _rows: u64) -> anyhow::Result<()> {
        self.restore(decode_part(part, "the figures")?)
    }
}
