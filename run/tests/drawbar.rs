//! The hitch force in the drawbar's frame against a closed form: in steady straight
//! running on flat ground a trailer is not accelerated, so the draft on it balances the
//! resistances behind its hitch, each from the scenario's own numbers and the run's tyre
//! loads: rolling resistance f N at every wheel and the implement's draft
//! w (A_d + B_d s²), both with the sign smoothed as tanh(v / 0.05 m/s) (docs/model.md §4).

use dynamics::Unit;
use nalgebra::Vector3;
use run::{Clock, Columns, InProcess, Row, Scenario, Sink};
use std::path::Path;
use std::sync::Arc;

/// Over the steady part of `straight` (t ≥ 20 s, 3 m/s), the mean draft on each trailer
/// equals the mean of its own resistances plus the draft on the trailer behind it. Means,
/// because the train still rocks on its tyres (accelerations of 1e-4 m/s²).
#[test]
fn draft_balances_the_resistances_behind_the_hitch_in_steady_straight_running() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios/straight.toml");
    let s = Scenario::load(&path).unwrap();
    let columns = Arc::new(Columns::new(&s));
    let mut engine = InProcess::new(&s).unwrap();
    let mut steady = run::sinks::Collect::since(s.steady_from);
    let mut clock = Clock {
        pacer: None,
        steering: None,
    };
    let mut sinks: Vec<&mut dyn Sink> = vec![&mut steady];
    run::drive(
        &mut engine,
        s.schedule,
        &columns,
        &mut sinks,
        s.limits.max_steps,
        &mut clock,
    )
    .unwrap();
    let rows = steady.rows;
    assert!(rows.len() > 100, "{} steady rows", rows.len());
    let mean = |f: &dyn Fn(&Row) -> f64| rows.iter().map(f).sum::<f64>() / rows.len() as f64;
    let smooth = |v: f64| (v / 0.05).tanh();
    // Each unit's own resistance at its speed v: (Σ f_i N_i + w (A_d + B_d s²)) tanh(v/0.05).
    let own = |k: usize, row: &Row| {
        let (entry, cols) = (&s.units[k], &columns.units[k]);
        let rolling: f64 = (entry.model.chassis().wheels.iter().zip(&cols.wheels))
            .map(|(w, c)| w.rolling_resistance * row[c.load])
            .sum();
        // f N acts along the wheel's heading h, the body's x (trailers do not steer),
        // which the hitch pitches (7 mrad for the seeder): its horizontal part is the
        // cosine of the pitch.
        let along = |row: &Row| {
            let x = row.samples[k].rotation() * Vector3::x();
            x.xy().norm()
        };
        let rolling = rolling * along(row);
        // The draft at the tool line, at the tool line's speed along the heading laid
        // horizontal: the body rocks in pitch, and the tool at the ground moves by
        // ω × r besides the CM (its square's mean is a few 0.1 N of B_d's term).
        let sample = &row.samples[k];
        let r = sample.rotation();
        let x = r * Vector3::x();
        let heading = Vector3::new(x.x, x.y, 0.0).normalize();
        let draft = entry.model.draft().map_or(0.0, |d| {
            let (tool, _) = entry.model.outline().tool.expect("a draft has a tool line");
            let v = (sample.velocity + r * sample.omega_body.cross(&tool)).dot(&heading);
            let kmh = 3.6 * v;
            d.width * (d.a + d.b * kmh * kmh) * smooth(v)
        });
        let v = sample.velocity.xy().norm();
        rolling * smooth(v) + draft
    };
    // From the back: the draft on a trailer is its own resistance plus the draft on the
    // trailer behind it.
    let mut behind = 0.0;
    for (k, cols) in columns.units.iter().enumerate().skip(1).rev() {
        let [draft, side] = cols.drawbar.expect("a trailer has a drawbar");
        let got = mean(&|r| r[draft]);
        let want = mean(&|r| own(k, r)) + behind;
        // 2e-6: the train still rocks on its tyres, m a ≈ 1.5 N at a row for the hopper,
        // and its mean over 200 rows sampled at 20 Hz is zero only to about 0.1 N
        // (measured: 5e-7 for the seeder, 1.3e-6 for the hopper). Leaving the pitch's
        // cosine out of the rolling resistance puts the seeder 3.3e-6 off.
        assert!(
            (got - want).abs() <= 2e-6 * want,
            "{}: mean draft {got} N, mean resistances behind the hitch {want} N",
            cols.name
        );
        // Straight: no side force but roundoff.
        let side = mean(&|r| r[side].abs());
        assert!(side < 1e-6 * want, "{}: side force {side} N", cols.name);
        // What the trailer passes back is what its drawbar carries.
        behind = got;
    }
}
