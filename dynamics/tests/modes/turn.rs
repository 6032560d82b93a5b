//! The steady turn (docs/model.md §13) against a settled run, and against straight
//! running as the turn vanishes.

use super::*;

/// The steady turn of the paper's train at ψ = 0.1 rad and 3 m/s against a time-domain
/// run of the same train from its equilibrium start, settled for 90 s (its slowest modes
/// decay by e^{-15} and more): the speeds of every unit (body axes), the yaw rate and the
/// trailers' headings about the vertical relative to the tractor's agree to 10⁻⁶ of their
/// size.
#[test]
fn the_steady_turn_is_where_the_run_settles() {
    let forces = ForceSwitches::default();
    let steer = Steering::Constant { angle: 0.1 };
    let units = presets::paper_train(steer.clone(), 3.0, 0);
    let steady = modes::turn(&units, forces, &World::default(), 3.0).unwrap();
    let (_, t, y) = running(units, &START, 90.0);
    let eq = Tangent::new(&steady.units, forces, &World::default()).unwrap();
    let gap = |i: usize| (y[i] - steady.y[i]).abs();
    for (u, link) in eq.links().iter().enumerate() {
        let l = link.layout();
        for k in l.u() {
            let i = eq.offset(u) + k;
            assert!(
                gap(i) < 1e-6 * 3.0,
                "unit {u} speed {k}: run {} steady {}",
                y[i],
                steady.y[i]
            );
        }
    }
    // The heading about the vertical, ψ of R = R_Z(ψ) R_Y(θ) R_X(φ), from the Krylov
    // angles (R = R_Y(β) R_X(α) R_Z(γ)): γ itself mixes with the tilts as the train turns.
    let heading = |y: &[f64], u: usize| {
        let k = eq.offset(u) + eq.links()[u].unit().heading_coord() - 2;
        let r = nalgebra::Rotation3::from_axis_angle(&nalgebra::Vector3::y_axis(), y[k + 1])
            * nalgebra::Rotation3::from_axis_angle(&nalgebra::Vector3::x_axis(), y[k])
            * nalgebra::Rotation3::from_axis_angle(&nalgebra::Vector3::z_axis(), y[k + 2]);
        let m = r.matrix();
        m[(1, 0)].atan2(m[(0, 0)])
    };
    let wrap = |a: f64| {
        (a + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI
    };
    for u in 1..3 {
        let (run, st) = (
            wrap(heading(&y, u) - heading(&y, 0)),
            wrap(heading(&steady.y, u) - heading(&steady.y, 0)),
        );
        assert!(
            (run - st).abs() < 1e-6,
            "unit {u}: relative heading {run} against {st}"
        );
    }
    // The run's heading rate ψ̇ = (ω_y sin φ + ω_z cos φ) / cos θ, ω the body's angular
    // velocity from the Krylov rates (docs/model.md §1).
    let f = Tangent::new(&steady.units, forces, &World::default())
        .unwrap()
        .rates(t, &y)
        .unwrap();
    let k = eq.links()[0].unit().heading_coord() - 2;
    let (a, b, g) = (y[k], y[k + 1], y[k + 2]);
    let (da, db, dg) = (f[k], f[k + 1], f[k + 2]);
    let w = nalgebra::Vector3::new(
        da * g.cos() + db * a.cos() * g.sin(),
        -da * g.sin() + db * a.cos() * g.cos(),
        dg - db * a.sin(),
    );
    let r = nalgebra::Rotation3::from_axis_angle(&nalgebra::Vector3::y_axis(), b)
        * nalgebra::Rotation3::from_axis_angle(&nalgebra::Vector3::x_axis(), a)
        * nalgebra::Rotation3::from_axis_angle(&nalgebra::Vector3::z_axis(), g);
    let m = r.matrix();
    let (phi, theta) = (m[(2, 1)].atan2(m[(2, 2)]), (-m[(2, 0)]).asin());
    let rate = (w.y * phi.sin() + w.z * phi.cos()) / theta.cos();
    assert!(
        (rate - steady.yaw_rate).abs() < 1e-6 * steady.yaw_rate.abs(),
        "the run turns at {rate} rad/s, the steady turn at {}",
        steady.yaw_rate
    );
    eprintln!(
        "yaw rate {} rad/s, {} Newton steps",
        steady.yaw_rate, steady.iterations
    );
}

/// At a steering of a milliradian the turn's modes are the straight run's (less its
/// neutral one, which the turn's relative headings leave out) to 10⁻⁴: the two
/// linearisations, in different angles, agree as the turn vanishes.
#[test]
fn a_gentle_turn_has_the_modes_of_straight_running() {
    let forces = ForceSwitches::default();
    for units in [
        presets::paper_train(Steering::Constant { angle: 1e-3 }, 3.0, 0),
        presets::on_slipping_tyres(
            presets::paper_train(Steering::Constant { angle: 1e-3 }, 3.0, 0),
            &START,
            &forces,
        ),
    ] {
        let w = World::default();
        let straight =
            modes::analyse(&units, forces, &w, 3.0, modes::About::Straight, &names(3)).unwrap();
        let turn = modes::analyse(&units, forces, &w, 3.0, modes::About::Turn, &names(3)).unwrap();
        let moving: Vec<_> = straight.modes.iter().filter(|m| !m.neutral).collect();
        assert_eq!(moving.len(), turn.modes.len());
        for m in moving {
            let (near, gap) = nearest(&turn, m.re, m.im);
            assert!(
                gap < 1e-4,
                "{}: straight {:?}, turn {:?}",
                m.name,
                m.eigenvalue(),
                near.eigenvalue()
            );
        }
    }
}
