//! # figures
//!
//! agritrain's PNG figures, drawn with plotters: the run's plots as a sink ([`plots`]:
//! the paper's Figs. 6 and 7, the body-frame velocities and yaw rates, the hitch forces
//! in each drawbar's frame and the paper comparison), and the drawing helpers the
//! sweep's and the modes' charts share with them ([`axes`]).

pub mod axes;
pub mod colours;
mod draw;
pub mod paper;
pub mod plots;

pub use axes::{axes, Chart};
pub use colours::{series_colour, unit_colour, UNIT_COLOURS};
pub use draw::ticks;
pub use paper::{Comparison, UnitPeaks};
pub use plots::{
    decimals, plot_err, register_font, PlotSink, BODY, FIG6, FIG7, FONT, HITCH, PALETTE, PAPER,
};
