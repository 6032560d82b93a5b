//! Bad schedules and starts give errors naming what is wrong, and a train driven
//! into the ground stops with an error: nothing here may panic.

use super::*;
use crate::error::DynamicsError;
use crate::forces::ForceSwitches;
use crate::presets;
use crate::unit::{Steering, Unit, UnitModel};
use crate::Train;

fn schedule() -> Schedule {
    Schedule {
        method: Method::Rk4,
        duration: 1.0,
        step: 0.01,
        output_interval: 0.05,
        tolerance: Tolerance::default(),
        max_step: 0.05,
        coupling: Coupling::Exact,
    }
}

fn key_of(s: Schedule) -> String {
    s.validate().expect_err("must be rejected").key
}

#[test]
fn schedule_floors_name_their_key() {
    assert!(schedule().validate().is_ok());
    assert_eq!(
        key_of(Schedule {
            step: 1e-300,
            output_interval: 1e-300,
            ..schedule()
        }),
        "step"
    );
    let adaptive = Schedule {
        method: Method::Dopri5,
        ..schedule()
    };
    assert_eq!(
        key_of(Schedule {
            max_step: 1e-12,
            ..adaptive
        }),
        "max_step"
    );
    assert_eq!(
        key_of(Schedule {
            output_interval: 0.005,
            ..adaptive
        }),
        "output_interval"
    );
    assert_eq!(
        key_of(Schedule {
            step: -0.01,
            ..schedule()
        }),
        "step"
    );
    assert_eq!(
        key_of(Schedule {
            tolerance: Tolerance {
                rtol: 1e-6,
                atol: 1e-300
            },
            ..adaptive
        }),
        "atol"
    );
}

/// A step whose end rounds onto the output time lands there: the next attempt is a
/// step forward, never one of zero length or less.
#[test]
fn a_step_rounding_onto_an_output_lands_there() {
    let mut p = Planner::new(Schedule {
        method: Method::Dopri5,
        duration: 1.0,
        step: 0.04,
        output_interval: 0.1,
        ..schedule()
    });
    let accept = |h_next| Decision {
        accept: true,
        h_next,
    };
    assert_eq!(p.next_step(), Some(0.04));
    // Just short of the output time, yet 0.04 + h rounds onto it.
    let h = f64::from_bits((0.1f64 - 0.04).to_bits() - 1);
    assert!(!p.record(accept(h)).output);
    assert!(h < 0.1 - p.time() && p.time() + h >= 0.1, "{h}");
    assert_eq!(p.next_step(), Some(h));
    let landed = p.record(accept(0.05));
    assert!(landed.output && landed.t == 0.1, "{landed:?}");
    assert_eq!(p.next_step(), Some(0.05));
}

#[test]
fn schedule_counts_its_steps_and_rows() {
    let s = schedule();
    assert_eq!(s.min_steps(), 100.0);
    assert_eq!(s.rows(), 21.0);
    let adaptive = Schedule {
        method: Method::Dopri5,
        max_step: 0.03,
        coupling: Coupling::Exact,
        output_interval: 0.3,
        ..s
    };
    assert_eq!(adaptive.min_steps(), 34.0);
    // 0, 0.3, 0.6, 0.9 and the end.
    assert_eq!(adaptive.rows(), 5.0);
}

/// The controller neither panics nor stalls on a NaN error or bounds the wrong way.
#[test]
fn controller_survives_nan_and_crossed_bounds() {
    let tab = Method::Dopri5.tableau();
    let c = Controller {
        h_min: 1e-9,
        h_max: 0.05,
    };
    let d = c.decide(tab, f64::NAN, 0.01);
    assert!(!d.accept && d.h_next < 0.01, "{d:?}");
    let crossed = Controller {
        h_min: 1e-3,
        h_max: 1e-6,
    };
    assert!(crossed.decide(tab, 0.5, 0.01).h_next.is_finite());
}

fn start(equilibrium: bool) -> Start {
    Start {
        x: 0.0,
        y: 0.0,
        heading: 0.0,
        speed: 3.0,
        equilibrium,
    }
}

/// A tyre too soft for its load sinks its wheel centre below the ground at the static
/// equilibrium: refused, naming the unit and the wheel.
#[test]
fn a_tyre_compressed_past_its_radius_is_refused() {
    let mut units = presets::paper_train(Steering::STRAIGHT, 3.0, 0);
    let UnitModel::Trailer(hopper) = &mut units[1] else {
        panic!("the second unit is the hopper")
    };
    for w in &mut hopper.chassis.wheels {
        w.stiffness = 1e4;
    }
    let e = start_states(&units, &start(true), &ForceSwitches::default()).unwrap_err();
    match e {
        DynamicsError::Compressed {
            unit,
            wheel,
            deflection,
            radius,
            ..
        } => {
            assert_eq!((unit, wheel), (1, 0));
            assert!(deflection >= radius, "{deflection} {radius}");
        }
        e => panic!("{e}"),
    }
    assert!(start_states(&units, &start(false), &ForceSwitches::default()).is_ok());
}

/// A state with the tractor's wheels under the ground stops the run with an error
/// naming the wheel (it used to panic in the drive's clamp).
#[test]
fn a_wheel_below_the_ground_stops_the_run() {
    let units = presets::paper_train(Steering::STRAIGHT, 3.0, 0);
    let forces = ForceSwitches::default();
    let mut y = start_states(&units, &start(true), &forces).unwrap();
    // Tractor CM height: every wheel centre goes below the ground.
    y[0][2] = -2.0;
    let mut train = Train::new(units.clone(), forces, y, Method::Rk4, 0.0).unwrap();
    match train.samples() {
        Err(DynamicsError::Grounded { wheel, height, .. }) => {
            assert_eq!(wheel, units[0].chassis().wheels[0].name);
            assert!(height <= 0.0);
        }
        other => panic!("{other:?}"),
    }
}

/// The drive's force limit stays a non-negative number whatever its lever.
#[test]
fn drive_force_never_panics() {
    let units = presets::paper_train(Steering::STRAIGHT, 3.0, 0);
    let drive = units[0].drive().unwrap();
    for radius in [-1.0, 0.0, f64::NAN, 1.0] {
        let (force, _) = drive.force(3.0, 1e3, radius);
        assert!(force.abs() <= drive.max_power / 3.0, "{radius}: {force}");
    }
}

/// Adaptive steps pinned at `max_step`: 40 000 additions of 5e-4 fall short of 20 s by
/// rounding (19.99999999999874), and the run must still land on the end and write its
/// row there: the rows are exactly duration / output_interval (+ the start), the last
/// at t = 20 s exactly.
#[test]
fn steps_pinned_at_max_step_land_on_the_end() {
    for (duration, max_step) in [(20.0, 5e-4), (7.3, 3e-4), (60.0, 1e-3)] {
        let schedule = Schedule {
            method: Method::Dopri5,
            duration,
            step: max_step,
            output_interval: 0.05,
            max_step,
            ..schedule()
        };
        let mut planner = Planner::new(schedule);
        let (mut rows, mut last) = (0u64, None);
        let mut attempts = 0u64;
        while let Some(h) = planner.next_step() {
            attempts += 1;
            assert!(attempts < 10_000_000, "the planner never ends");
            assert!(h > 0.0 && h <= max_step * (1.0 + 1e-6), "step {h}");
            let p = planner.record(Decision {
                accept: true,
                h_next: max_step,
            });
            rows += (p.passed.end - p.passed.start) + u64::from(p.output);
            if p.output {
                last = Some(p.t);
            }
        }
        assert_eq!(planner.time(), duration);
        assert_eq!(last, Some(duration), "the last row is at the end");
        assert_eq!(rows, (duration / 0.05_f64).round() as u64);
    }
}
