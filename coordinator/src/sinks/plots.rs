//! The paper's figures as PNG files in the run folder, drawn when the run ends:
//! `fig6-wheel-speeds.png` (tractor wheel speeds, by axle), `fig7-cm-velocities.png`
//! (every unit's CM velocity) and `hitch-forces.png`.
//!
//! Text is set in DejaVu Sans, shipped inside the `dejavu` crate, so the figures build
//! and render without any system font.

use crate::output::Sink;
use crate::scenario::Scenario;
use dynamics::{Unit, UnitSample};
use plotters::prelude::*;
use std::path::{Path, PathBuf};

/// Size of every figure [px].
pub const WIDTH: u32 = 1600;
pub const HEIGHT: u32 = 1000;
/// File names in the run folder.
pub const FIG6: &str = "fig6-wheel-speeds.png";
pub const FIG7: &str = "fig7-cm-velocities.png";
pub const HITCH: &str = "hitch-forces.png";

/// Series colours, in order (also used by the viewer): the first wheel or unit of a
/// figure is drawn in the first colour, and so on.
pub const PALETTE: [[u8; 3]; 8] = [
    [31, 119, 180],
    [214, 39, 40],
    [44, 160, 44],
    [255, 127, 14],
    [148, 103, 189],
    [140, 86, 75],
    [227, 119, 194],
    [23, 190, 207],
];

const FONT: &str = "sans-serif";

/// Registers the shipped font with plotters (once per process).
fn register_font() -> anyhow::Result<()> {
    static DONE: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    let ok = *DONE.get_or_init(|| {
        plotters::style::register_font(FONT, FontStyle::Normal, dejavu::sans::regular()).is_ok()
    });
    anyhow::ensure!(ok, "the shipped DejaVu Sans font did not load");
    Ok(())
}

/// One curve of a panel.
struct Curve {
    name: String,
    colour: [u8; 3],
    values: Vec<f64>,
}

/// One chart of a figure.
struct Panel {
    title: String,
    y_label: String,
    curves: Vec<Curve>,
}

/// Collects the series of Figs. 6 and 7 and the hitch forces; draws them at the end.
pub struct PlotSink {
    dir: PathBuf,
    t: Vec<f64>,
    /// Fig. 6: the tractor's wheels grouped by axle, as (wheel index, name).
    axles: Vec<Vec<(usize, String)>>,
    /// Per tractor wheel: speed [rpm].
    wheels: Vec<Vec<f64>>,
    units: Vec<String>,
    /// Per unit: v_x, v_y, v_z [m/s].
    velocity: Vec<[Vec<f64>; 3]>,
    /// Per unit (`None` for the tractor): hitch force F_x, F_y, F_z [N].
    hitch: Vec<Option<[Vec<f64>; 3]>>,
}

impl PlotSink {
    pub fn new(scenario: &Scenario, run_dir: &Path) -> PlotSink {
        let mut axles: Vec<(f64, Vec<(usize, String)>)> = Vec::new();
        let tractor = &scenario.units[0].model;
        for (i, w) in tractor.chassis().wheels.iter().enumerate() {
            let wheel = (i, w.name.clone());
            match axles
                .iter_mut()
                .find(|(x, _)| (x - w.centre.x).abs() < 0.01)
            {
                Some((_, a)) => a.push(wheel),
                None => axles.push((w.centre.x, vec![wheel])),
            }
        }
        // Front axle first.
        axles.sort_by(|a, b| b.0.total_cmp(&a.0));
        PlotSink {
            dir: run_dir.to_path_buf(),
            t: Vec::new(),
            wheels: vec![Vec::new(); tractor.chassis().wheels.len()],
            axles: axles.into_iter().map(|(_, a)| a).collect(),
            units: scenario.units.iter().map(|u| u.name.clone()).collect(),
            velocity: scenario.units.iter().map(|_| Default::default()).collect(),
            hitch: scenario
                .units
                .iter()
                .map(|u| (!u.model.is_leader()).then(Default::default))
                .collect(),
        }
    }

    fn fig6(&self) -> Vec<Panel> {
        let n = self.axles.len();
        self.axles
            .iter()
            .enumerate()
            .map(|(k, axle)| Panel {
                title: match (k, n) {
                    (0, 2) => "front axle".to_string(),
                    (1, 2) => "rear axle".to_string(),
                    _ => format!("axle {}", k + 1),
                },
                y_label: "ω [rpm]".into(),
                curves: axle
                    .iter()
                    .map(|(i, name)| Curve {
                        name: format!("ω{name}"),
                        colour: PALETTE[i % PALETTE.len()],
                        values: self.wheels[*i].clone(),
                    })
                    .collect(),
            })
            .collect()
    }

    fn fig7(&self) -> Vec<Panel> {
        (0..3)
            .map(|k| {
                let q = ["x", "y", "z"][k];
                Panel {
                    title: format!("v_{q} of the CM (world frame)"),
                    y_label: format!("v_{q} [m/s]"),
                    curves: self
                        .units
                        .iter()
                        .zip(&self.velocity)
                        .enumerate()
                        .map(|(u, (name, v))| Curve {
                            name: name.clone(),
                            colour: PALETTE[u % PALETTE.len()],
                            values: v[k].clone(),
                        })
                        .collect(),
                }
            })
            .collect()
    }

    fn hitch_forces(&self) -> Vec<Panel> {
        (0..3)
            .map(|k| {
                let q = ["x", "y", "z"][k];
                Panel {
                    title: format!("F_{q} at each unit's front hitch (on the unit ahead)"),
                    y_label: format!("F_{q} [kN]"),
                    curves: self
                        .units
                        .iter()
                        .zip(&self.hitch)
                        .filter_map(|(name, f)| Some((name, f.as_ref()?)))
                        .enumerate()
                        .map(|(i, (name, f))| Curve {
                            name: name.clone(),
                            colour: PALETTE[i % PALETTE.len()],
                            values: f[k].iter().map(|v| v / 1000.0).collect(),
                        })
                        .collect(),
                }
            })
            .collect()
    }
}

/// Value range of the curves with a margin; a flat or empty series gets a unit span.
fn y_range(curves: &[Curve]) -> (f64, f64) {
    let (lo, hi) = curves
        .iter()
        .flat_map(|c| c.values.iter().copied())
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
fn decimals(y0: f64, y1: f64) -> usize {
    let step = (y1 - y0).abs() / 10.0;
    if step > 0.0 && step.is_finite() {
        (-step.log10().floor()).clamp(0.0, 9.0) as usize
    } else {
        0
    }
}

fn plot_err<E: std::fmt::Display>(path: &Path) -> impl Fn(E) -> anyhow::Error + '_ {
    move |e| anyhow::anyhow!("drawing {}: {e}", path.display())
}

/// Draws a figure of stacked panels sharing the time axis.
fn draw(path: &Path, title: &str, t: &[f64], panels: &[Panel]) -> anyhow::Result<()> {
    register_font()?;
    let err = plot_err(path);
    let root = BitMapBackend::new(path, (WIDTH, HEIGHT)).into_drawing_area();
    root.fill(&WHITE).map_err(&err)?;
    let root = root.titled(title, (FONT, 30)).map_err(&err)?;
    let t0 = t.first().copied().unwrap_or(0.0);
    let t1 = t.last().copied().unwrap_or(1.0).max(t0 + 1e-6);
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
            chart
                .draw_series(LineSeries::new(
                    t.iter().copied().zip(c.values.iter().copied()),
                    style,
                ))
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
    fn write(&mut self, samples: &[UnitSample]) -> anyhow::Result<()> {
        self.t.push(samples[0].t);
        for (series, w) in self.wheels.iter_mut().zip(&samples[0].wheels) {
            series.push(w.speed * 60.0 / std::f64::consts::TAU);
        }
        for (s, (v, f)) in samples
            .iter()
            .zip(self.velocity.iter_mut().zip(&mut self.hitch))
        {
            for (series, x) in v.iter_mut().zip(s.velocity.iter()) {
                series.push(*x);
            }
            if let (Some(f), Some(force)) = (f, &s.hitch_force) {
                for (series, x) in f.iter_mut().zip(force.iter()) {
                    series.push(*x);
                }
            }
        }
        Ok(())
    }

    /// Draws the figures of what was computed (the whole run, or up to where it stopped).
    fn finish(&mut self) -> anyhow::Result<()> {
        draw(
            &self.dir.join(FIG6),
            "Fig. 6: tractor wheel speeds ω = v·h / Z (eq. 15)",
            &self.t,
            &self.fig6(),
        )?;
        draw(
            &self.dir.join(FIG7),
            "Fig. 7: velocities of the units' centres of mass",
            &self.t,
            &self.fig7(),
        )?;
        if self.hitch.iter().any(Option::is_some) {
            draw(
                &self.dir.join(HITCH),
                "Hitch forces, world frame",
                &self.t,
                &self.hitch_forces(),
            )?;
        }
        Ok(())
    }
}
