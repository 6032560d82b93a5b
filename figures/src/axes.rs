//! One chart of the sweep's and the modes' figures: a white image of `WIDTH` × `HEIGHT`
//! with a title and labelled axes over the given ranges, in the shipped font.

use crate::plots::{plot_err, register_font, FONT};
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use std::ops::Range;
use std::path::Path;

/// A chart on a drawing area borrowed for `'b` of a bitmap of lifetime `'a`.
pub type Chart<'b, 'a> =
    ChartContext<'b, BitMapBackend<'a>, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// A chart of `size` px at `path` titled `title`, its axes `x_desc` over `x` and `y_desc`
/// over `y`, the y labels with `y_decimals` decimals; the caller draws into it and then
/// presents `root`.
#[allow(clippy::too_many_arguments)]
pub fn axes<'b, 'a>(
    root: &'b DrawingArea<BitMapBackend<'a>, plotters::coord::Shift>,
    path: &Path,
    title: &str,
    (x_desc, y_desc): (&str, &str),
    x: Range<f64>,
    y: Range<f64>,
    y_label_area: u32,
    y_decimals: usize,
) -> anyhow::Result<Chart<'b, 'a>> {
    register_font()?;
    let err = plot_err(path);
    root.fill(&WHITE).map_err(&err)?;
    let mut chart = ChartBuilder::on(root)
        .caption(title, (FONT, 26))
        .margin(15)
        .margin_right(30)
        .x_label_area_size(50)
        .y_label_area_size(y_label_area)
        .build_cartesian_2d(x, y)
        .map_err(&err)?;
    chart
        .configure_mesh()
        .x_desc(x_desc)
        .y_desc(y_desc)
        .label_style((FONT, 16))
        .axis_desc_style((FONT, 18))
        .y_label_formatter(&|v| format!("{v:.y_decimals$}"))
        .draw()
        .map_err(&err)?;
    Ok(chart)
}
