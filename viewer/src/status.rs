//! The status text under the 3D views: the state of the train at the row shown, how the
//! run is coupled, how fast it goes and, in a live viewer, how far the view is behind.

use crate::scene::{Scene, HITCH_FORCE_SCALE, TYRE_LOAD_SCALE};
use nalgebra::Vector3;
use run::Row;

/// What a live viewer's frame stands for: the rows it adds to the plots, how far the run
/// had gone past it when it was drawn [s of simulated time], and the frames a second.
#[derive(Clone, Copy, Debug)]
pub(crate) struct View {
    pub rows: usize,
    pub ahead: f64,
    pub rate: f64,
}

/// The status: time, speed, steering input, drawbar pull, coupling, the run's real-time
/// factor (and a live view's lag), and the scales of the arrows and the ground grid.
pub(crate) fn status(
    scene: &Scene,
    row: &Row,
    wall: f64,
    first: (f64, f64),
    view: Option<View>,
) -> String {
    let s = &row.samples;
    let t = s[0].t;
    let speed = s[0].velocity.xy().norm();
    let input = scene.units[0].steer_input;
    let angle = s[0].steer.unwrap_or(0.0);
    // The pull on the tractor's drawbar: the first trailer's hitch force along the
    // tractor's heading, reversed (positive when the train is pulled).
    let forward = s[0].rotation() * Vector3::x();
    let pull = s
        .get(1)
        .and_then(|u| u.hitch_force)
        .map(|f| format!("{:.2} kN", -f.dot(&forward) * 1e-3))
        .unwrap_or_else(|| "—".into());
    let elapsed = wall - first.1;
    let rtf = if elapsed > 0.05 {
        format!("{:.1}× real time", (t - first.0) / elapsed)
    } else {
        "starting".into()
    };
    let live = match view {
        None => String::new(),
        Some(v) if v.ahead < 0.5 * scene.output_interval => format!(
            " · **view** up to date ({} row{} in this frame, at most {:.0} frames/s)",
            v.rows,
            if v.rows == 1 { "" } else { "s" },
            v.rate
        ),
        Some(v) => format!(
            " · **view** {:.2} s behind the run ({} rows in this frame, at most {:.0} frames/s)",
            v.ahead, v.rows, v.rate
        ),
    };
    let lifted: usize = s
        .iter()
        .map(|u| u.wheels.iter().filter(|w| w.load == 0.0).count())
        .sum();
    let lifted = match lifted {
        0 => String::new(),
        n => format!(
            " · **{n} wheel{} lifted off**",
            if n == 1 { "" } else { "s" }
        ),
    };
    format!(
        "**t** {t:.2} s · **speed** {speed:.3} m/s · **{}** {angle:.4} rad ({:.2}°) · \
         **drawbar pull** {pull}{lifted}\n\n\
         **coupling** {} · **run** {rtf}{live}\n\n\
         Arrows: hitch force 1 m = {:.0} kN (red), tyre load 1 m = {:.0} kN (white); a lifted \
         wheel is ringed in red. Grid: {} m squares.",
        input.symbol(),
        angle.to_degrees(),
        scene.coupling,
        1e-3 / HITCH_FORCE_SCALE,
        1e-3 / TYRE_LOAD_SCALE,
        scene.ground.2,
    )
}
