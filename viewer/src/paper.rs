//! The paper panel: the peak-to-peak values the paper reports for its Figs. 6 and 7
//! beside this run's over the steady part so far (`[output] steady_from`), the same
//! values `summary.json` holds at the end (docs/model.md §10).

use crate::scene::Scene;
use rerun::RecordingStream;
use run::sinks::summary::{PAPER_VX, PAPER_VY, PAPER_WHEEL_RPM};
use run::{Col, Columns, Row};

/// One line of the table: a quantity, the columns it covers (several for the wheels: the
/// run's smallest and largest of them are shown), the paper's value.
pub(crate) struct Line {
    label: String,
    cols: Vec<Col>,
    paper: f64,
}

/// The table's lines for a train: each of the paper's three units' v_x and v_y, and the
/// tractor's wheel speeds.
pub(crate) fn lines(columns: &Columns) -> Vec<Line> {
    let mut lines = Vec::new();
    for (i, u) in columns.units.iter().enumerate().take(PAPER_VX.len()) {
        for (axis, k, paper) in [("v_x", 0, PAPER_VX[i]), ("v_y", 1, PAPER_VY[i])] {
            lines.push(Line {
                label: format!("{} CM {axis} [m/s] (Fig. 7)", u.name),
                cols: vec![u.velocity[k]],
                paper,
            });
        }
    }
    if let Some(u) = columns.units.first() {
        lines.push(Line {
            label: format!("{} wheel speeds ω [rpm] (Fig. 6)", u.name),
            cols: u.wheels.iter().map(|w| w.rpm).collect(),
            paper: PAPER_WHEEL_RPM,
        });
    }
    lines
}

/// How often the table is logged again [s of simulated time].
const EVERY: f64 = 1.0;

/// The run's extremes over the steady part so far, per line and column.
pub(crate) struct Paper {
    extremes: Vec<Vec<(f64, f64)>>,
    /// The steady part's first and latest time so far.
    window: Option<(f64, f64)>,
    /// When the table is due again.
    due: f64,
}

impl Paper {
    pub fn new(scene: &Scene) -> Self {
        let extremes = scene
            .paper
            .iter()
            .map(|l| vec![(f64::INFINITY, f64::NEG_INFINITY); l.cols.len()])
            .collect();
        Paper {
            extremes,
            window: None,
            due: f64::NEG_INFINITY,
        }
    }

    /// A row's values, if it is in the steady part.
    pub fn take(&mut self, scene: &Scene, row: &Row) {
        let t = row.t();
        if t < scene.steady_from {
            return;
        }
        self.window = Some(self.window.map_or((t, t), |(a, _)| (a, t)));
        for (line, ext) in scene.paper.iter().zip(&mut self.extremes) {
            for (c, e) in line.cols.iter().zip(ext) {
                let v = row[*c];
                if v.is_finite() {
                    *e = (e.0.min(v), e.1.max(v));
                }
            }
        }
    }

    /// The table at time `t`, if it is due (every [`EVERY`] s, and at the run's end).
    pub fn log(&mut self, rec: &RecordingStream, scene: &Scene, t: f64) -> anyhow::Result<()> {
        let last = t >= scene.duration - 0.5 * scene.output_interval;
        if t < self.due && !last {
            return Ok(());
        }
        self.due = (t / EVERY).floor() * EVERY + EVERY;
        rec.log(
            "paper",
            &rerun::TextDocument::from_markdown(self.table(scene)),
        )?;
        Ok(())
    }

    /// The markdown table.
    fn table(&self, scene: &Scene) -> String {
        let mut out = String::from("**Peak-to-peak against the paper**");
        match self.window {
            None => out.push_str(&format!(
                " — the steady part begins at t = {} s (`[output] steady_from`).\n\n",
                scene.steady_from
            )),
            Some((a, b)) => out.push_str(&format!(
                " — over the steady part so far, t = {a:.2} … {b:.2} s.\n\n"
            )),
        }
        out.push_str("| quantity | paper | this run |\n|---|---:|---:|\n");
        for (line, ext) in scene.paper.iter().zip(&self.extremes) {
            let p2p: Vec<f64> = ext
                .iter()
                .filter(|e| e.0 <= e.1)
                .map(|e| e.1 - e.0)
                .collect();
            let run = match (
                p2p.iter().copied().reduce(f64::min),
                p2p.iter().copied().reduce(f64::max),
            ) {
                (Some(lo), Some(hi)) if hi - lo > 5e-4 * hi.abs().max(1e-12) => {
                    format!("{lo:.3} … {hi:.3}")
                }
                (Some(lo), Some(_)) => format!("{lo:.3}"),
                _ => "—".into(),
            };
            out.push_str(&format!("| {} | {} | {run} |\n", line.label, line.paper));
        }
        out.push_str(
            "\nThe paper's parameters are unpublished: compare shapes and orders, not digits.",
        );
        out
    }
}
