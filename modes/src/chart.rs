//! The figures of an analysis in its folder: `figures/root_locus.png`, every mode's λ over
//! the speeds (real part against frequency), and `figures/damping_ratio.png`, the
//! oscillatory modes' damping ratios against speed with the critical speeds marked.
//! Modes of one name share a colour; neutral ones (a symmetry's zero) are left out.

use dynamics::modes::Analysis;
use dynamics::CriticalSpeed;
use figures::{axes, decimals, plot_err, FONT, PALETTE};
use plotters::prelude::*;
use std::collections::BTreeMap;
use std::path::Path;

const WIDTH: u32 = 1200;
const HEIGHT: u32 = 800;

/// Points by mode name.
type Groups = BTreeMap<String, Vec<(f64, f64)>>;

/// Draw both figures.
pub fn draw_all(
    dir: &Path,
    analyses: &[Analysis],
    critical: &[CriticalSpeed],
) -> anyhow::Result<()> {
    let figures = dir.join("figures");
    std::fs::create_dir_all(&figures)?;
    let (mut locus, mut damping) = (Groups::new(), Groups::new());
    for a in analyses {
        for m in a.modes.iter().filter(|m| !m.neutral) {
            locus
                .entry(m.name.clone())
                .or_default()
                .push((m.re, m.frequency));
            if m.im > 0.0 {
                damping
                    .entry(m.name.clone())
                    .or_default()
                    .push((a.speed, m.damping));
            }
        }
    }
    draw(
        &figures.join("root_locus.png"),
        "Root locus over the speeds",
        ("real part of λ [1/s]", "frequency [Hz]"),
        &locus,
        &[],
        Some(0.0),
    )?;
    let marks: Vec<f64> = critical.iter().map(|c| c.speed).collect();
    draw(
        &figures.join("damping_ratio.png"),
        "Damping ratio of the oscillatory modes",
        ("speed [m/s]", "damping ratio ζ"),
        &damping,
        &marks,
        None,
    )
}

/// A scatter of `groups`, a dashed vertical line at each of `marks` (x) and, with
/// `zero_x`, one at that x; a dashed horizontal line at y = 0.
fn draw(
    path: &Path,
    title: &str,
    (x_desc, y_desc): (&str, &str),
    groups: &Groups,
    marks: &[f64],
    zero_x: Option<f64>,
) -> anyhow::Result<()> {
    let err = plot_err(path);
    let points = || groups.values().flatten();
    let range = |f: fn(&(f64, f64)) -> f64, with: &[f64]| {
        let (lo, hi) = (points().map(f).chain(with.iter().copied()))
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                (a.min(v), b.max(v))
            });
        if !lo.is_finite() {
            return (-1.0, 1.0);
        }
        let pad = ((hi - lo) * 0.05).max(1e-3 * lo.abs().max(1.0));
        (lo - pad, hi + pad)
    };
    let extra_x: Vec<f64> = marks.iter().copied().chain(zero_x).collect();
    let ((x0, x1), (y0, y1)) = (range(|p| p.0, &extra_x), range(|p| p.1, &[0.0]));
    let root = BitMapBackend::new(path, (WIDTH, HEIGHT)).into_drawing_area();
    let mut chart = axes(
        &root,
        path,
        title,
        (x_desc, y_desc),
        x0..x1,
        y0..y1,
        80,
        decimals(y0, y1),
    )?;
    let dashed = BLACK.mix(0.5).stroke_width(1);
    chart
        .draw_series(DashedLineSeries::new([(x0, 0.0), (x1, 0.0)], 6, 4, dashed))
        .map_err(&err)?;
    for &x in marks.iter().chain(zero_x.iter()) {
        chart
            .draw_series(DashedLineSeries::new([(x, y0), (x, y1)], 6, 4, dashed))
            .map_err(&err)?;
    }
    for (i, (name, pts)) in groups.iter().enumerate() {
        let colour = colour(i, groups.len());
        chart
            .draw_series(pts.iter().map(|&p| Circle::new(p, 4, colour.filled())))
            .map_err(&err)?
            .label(name.as_str())
            .legend(move |(x, y)| Circle::new((x + 10, y), 4, colour.filled()));
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::MiddleRight)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font((FONT, 14))
        .draw()
        .map_err(&err)?;
    root.present().map_err(&err)?;
    Ok(())
}

/// The `i`th of `n` colours: the run figures' palette while it lasts, else `n` hues
/// apart, so that no two names share a colour.
fn colour(i: usize, n: usize) -> RGBColor {
    if n <= PALETTE.len() {
        let [r, g, b] = PALETTE[i];
        return RGBColor(r, g, b);
    }
    let (r, g, b) = HSLColor(i as f64 / n as f64, 0.75, 0.42).rgb();
    RGBColor(r, g, b)
}
