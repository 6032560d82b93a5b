//! The per-variant answers of [`Unit`] for the default machines.

use super::*;
use crate::presets;

fn train() -> Vec<UnitModel> {
    let steering = Steering::Harmonic {
        amplitude: 0.2,
        omega: 0.5,
        phase: 0.3,
        offset: 0.0,
    };
    presets::paper_train(steering, 3.0, 1)
}

#[test]
fn steer_angles_follow_the_tractors_law() {
    let units = train();
    let tractor = units[0].as_tractor().unwrap();
    for t in [0.0, 1.3, 4.7] {
        let psi = tractor.steering.angle(t);
        assert_eq!(units[0].steer_input(t), Some(psi));
        let mu = tractor.ackermann_ratio();
        for (i, w) in tractor.chassis.wheels.iter().enumerate() {
            assert_eq!(
                units[0].wheel_steer(i, t),
                w.steer.angle_rate(psi, 0.0, mu).0
            );
        }
        // Inner and outer front wheels differ; the rear wheels do not steer.
        assert_ne!(units[0].wheel_steer(0, t), units[0].wheel_steer(1, t));
        assert_eq!(units[0].wheel_steer(2, t), 0.0);
        for u in &units[1..] {
            assert_eq!(u.steer_input(t), None);
            assert!((0..u.chassis().wheels.len()).all(|i| u.wheel_steer(i, t) == 0.0));
        }
    }
}

#[test]
fn start_pose_and_free_coordinates_fit_the_unit() {
    for u in train() {
        let q = u.undeformed_coords(1.0, 2.0, 0.3);
        assert_eq!(q.len(), u.coords());
        assert_eq!(u.angles(&q).z, 0.3);
        assert!(u.free_coords().iter().all(|&j| j < u.coords()));
        let mut s = vec![0.0; u.speeds()];
        u.start_speeds(&q, 3.0, &mut s);
        // Level at the start: B moves horizontally at the start speed.
        let expect = if u.is_leader() { 3.0 } else { 0.0 };
        assert_eq!(s[0], expect);
    }
}

#[test]
fn outline_holds_the_wheels_and_reaches_towards_the_hitch() {
    for u in train() {
        let o = u.outline();
        assert_eq!(o.wheels.len(), u.chassis().wheels.len());
        for w in &o.wheels {
            assert!((w.centre.x - o.body_centre.x).abs() <= o.body_half.x + 1e-12);
        }
        assert_eq!(o.rear_hitch, u.rear_hitch());
        assert_eq!(o.front_hitch.is_some(), !u.is_leader());
        assert_eq!(o.tool.is_some(), u.draft().is_some());
        if let Some(t) = u.as_trailer() {
            let reach = t.axle.x + 0.6 * (t.front_hitch.x - t.axle.x);
            assert!(o.body_centre.x + o.body_half.x >= reach - 1e-12);
        }
    }
}

/// Each measured value is checked under the key a scenario writes it with.
#[test]
fn specs_name_the_key_of_a_bad_value() {
    let key = |spec: UnitSpec| spec.validate().expect_err("must be rejected").key;
    let tractor = presets::jd_8345r;
    let mut t = tractor();
    t.rear_tyre.radius = 0.0;
    assert_eq!(key(UnitSpec::Tractor(t)), "rear_tyre.radius");
    let mut t = tractor();
    t.front_tyre.stiffness = f64::NAN;
    assert_eq!(key(UnitSpec::Tractor(t)), "front_tyre.stiffness");
    let mut t = tractor();
    t.inertia[1] = -1.0;
    assert_eq!(key(UnitSpec::Tractor(t)), "inertia");
    let mut t = tractor();
    t.drive.ki = 1e-320;
    assert_eq!(key(UnitSpec::Tractor(t)), "drive.ki");
    let mut t = tractor();
    t.cm_height = f64::INFINITY;
    assert_eq!(key(UnitSpec::Tractor(t)), "cm_height");
    let mut s = presets::jd_1840();
    s.draft.as_mut().unwrap().width = -1.0;
    assert_eq!(key(UnitSpec::Trailer(s)), "draft.width");
    let mut s = presets::jd_1840();
    s.wheel_y.clear();
    assert_eq!(key(UnitSpec::Trailer(s)), "wheel_y");
    let mut h = presets::jd_1910();
    h.mass = -5.0;
    assert_eq!(key(UnitSpec::Trailer(h)), "mass");
    // Sizes beyond any machine: the arithmetic would overflow.
    let mut h = presets::jd_1910();
    h.inertia[2] = 1e300;
    let e = UnitSpec::Trailer(h).validate().unwrap_err();
    assert!(
        e.key == "inertia" && e.reason.starts_with("Jz: 1e300"),
        "{e}"
    );
    let mut h = presets::jd_1910();
    h.hitch_to_axle = 1e3;
    assert_eq!(key(UnitSpec::Trailer(h)), "hitch_to_axle");
    for ok in [
        UnitSpec::Tractor(tractor()),
        UnitSpec::Trailer(presets::jd_1910()),
    ] {
        assert_eq!(ok.validate(), Ok(()));
    }
}

/// `tyre_key` names the tyre each built wheel was made from.
#[test]
fn tyre_keys_follow_the_built_wheels() {
    let spec = UnitSpec::Tractor(presets::jd_8345r());
    let model = spec
        .build(&Placement {
            index: 0,
            steering: &Steering::STRAIGHT,
            set_speed: 3.0,
            front_hitch_height: None,
        })
        .unwrap();
    let t = presets::jd_8345r();
    for (i, w) in model.chassis().wheels.iter().enumerate() {
        let tyre = match spec.tyre_key(i) {
            "front_tyre" => &t.front_tyre,
            "rear_tyre" => &t.rear_tyre,
            k => panic!("{k}"),
        };
        assert_eq!(w.radius, tyre.radius, "wheel {}", w.name);
        assert_eq!(w.steer != Steer::None, spec.tyre_key(i) == "front_tyre");
    }
}

/// The articulated tractor reports θ as its input, turns its front wheels' headings by
/// θ (not by Ackermann), and steers the rest not at all.
#[test]
fn articulated_wheels_head_along_their_half_frame() {
    let units = presets::articulated_train(presets::HARMONIC, 3.0);
    let t = units[0].as_articulated().unwrap();
    assert_eq!(units[0].steered_by(), Some(SteerInput::Theta));
    assert_eq!(units[0].mass(), t.chassis.mass + t.front.mass);
    assert!(units[0].hinged().is_some() && units[0].steers_rear_hitch());
    for time in [0.7, 2.9] {
        let theta = t.steering.angle(time);
        assert_eq!(units[0].steer_input(time), Some(theta));
        assert_eq!(units[0].wheel_steer(0, time), theta);
        assert_eq!(units[0].wheel_steer(1, time), theta);
        assert_eq!(units[0].wheel_steer(2, time), 0.0);
    }
    assert!(t.chassis.wheels.iter().all(|w| w.steer == Steer::None));
}

/// Its outline is split at the hinge: a rear box holding the rear wheels, and a front
/// half-frame box holding the front ones, both reaching the hinge.
#[test]
fn articulated_outline_splits_at_the_hinge() {
    let u = &presets::articulated_train(Steering::STRAIGHT, 3.0)[0];
    let t = u.as_articulated().unwrap();
    let o = u.outline();
    let h = o.hinged.as_ref().expect("a hinged half-frame");
    assert_eq!(h.hinge, t.hinge);
    assert_eq!(h.wheels, t.front.wheels);
    let holds = |c: &Vector3<f64>, half: &Vector3<f64>, x: f64| (x - c.x).abs() <= half.x + 1e-12;
    for (i, w) in o.wheels.iter().enumerate() {
        let front = h.wheels.contains(&i);
        assert_eq!(holds(&h.body_centre, &h.body_half, w.centre.x), front);
        assert_eq!(holds(&o.body_centre, &o.body_half, w.centre.x), !front);
    }
    assert!((o.body_centre.x + o.body_half.x - t.hinge.x).abs() < 1e-12);
    assert!((h.body_centre.x - h.body_half.x - t.hinge.x).abs() < 1e-12);
}

/// Its description's bad values are named by their scenario keys.
#[test]
fn articulated_specs_name_the_key_of_a_bad_value() {
    let key = |s: ArticulatedSpec| UnitSpec::Articulated(s).validate().unwrap_err().key;
    let mut s = presets::jd_9r();
    s.front_frame.mass = 0.0;
    assert_eq!(key(s), "front_frame.mass");
    let mut s = presets::jd_9r();
    s.rear_frame.inertia[2] = -1.0;
    assert_eq!(key(s), "rear_frame.inertia");
    for l_r in [0.0, -1.0, 3.86, 5.0, f64::NAN] {
        let mut s = presets::jd_9r();
        s.hinge_ahead_of_rear_axle = l_r;
        assert_eq!(key(s), "hinge_ahead_of_rear_axle", "{l_r}");
    }
    assert!(UnitSpec::Articulated(presets::jd_9r()).validate().is_ok());
    // The model itself refuses θ at 45°, as a node receiving it would.
    let m = presets::jd_9r().build(
        Steering::Constant {
            angle: MAX_ARTICULATION,
        },
        3.0,
    );
    assert_eq!(m.validate().unwrap_err().key, "steering.angle");
}

/// The articulated tractor's velocities are the time derivatives of its positions along
/// its own q̇ (by a dual number in t and q): the rear and front CMs, every wheel centre
/// (the front ones swinging with θ) and the drawbar, at a tilted, turning state under a
/// moving θ. This ties the hand-written velocities to the positions they belong to.
#[test]
fn articulated_velocities_are_derivatives_of_positions() {
    use num_dual::Dual64;
    let u0 = &presets::articulated_train(presets::HARMONIC, 3.0)[0];
    let (t, q) = (1.1, [1.0, 2.0, 1.25, 0.02, -0.03, 0.4]);
    let u = [3.0, 0.05, 0.02, -0.03];
    let m = u0.motion(&MotionInput {
        t,
        q: &q,
        u: &u,
        front: None,
        ground: &crate::ground::Ground::Flat,
        contacts: None,
        spins: None,
    });
    let qd: Vec<Dual64> = q
        .iter()
        .zip(&m.qdot)
        .map(|(&x, &d)| Dual64::new(x, d))
        .collect();
    let ud: Vec<Dual64> = u.iter().map(|&x| Dual64::from(x)).collect();
    let md = u0.motion(&MotionInput {
        t: Dual64::new(t, 1.0),
        q: &qd,
        u: &ud,
        front: None,
        ground: &crate::ground::Ground::Flat,
        contacts: None,
        spins: None,
    });
    let rate = |p: &Vector3<Dual64>| p.map(|x| x.eps);
    let close = |a: Vector3<f64>, b: &Vector3<f64>, what: &str| {
        assert!(
            (a - b).norm() < 1e-12 * b.norm().max(1.0),
            "{what}: {a:?} vs {b:?}"
        );
    };
    close(rate(&md.cm), &m.v_cm, "rear CM");
    let (front, front_d) = (m.hinged.as_ref().unwrap(), md.hinged.as_ref().unwrap());
    close(rate(&front_d.cm), &front.v_cm, "front CM");
    for (i, (w, wd)) in m.wheels.iter().zip(&md.wheels).enumerate() {
        close(rate(&wd.centre), &w.velocity, &format!("wheel {i}"));
    }
    let (r, rd) = (m.rear_hitch.unwrap(), md.rear_hitch.unwrap());
    close(rate(&rd.position), &r.velocity, "drawbar");
    // ω_front = ω_rear + θ̇ e_z and R_front = R R_Z(θ): Ṙ_front = [ω_front]× R_front.
    let rd_f = front_d.rotation.map(|x| x.eps);
    let expect = front.omega.cross_matrix() * front.rotation;
    assert!((rd_f - expect).norm() < 1e-12, "front rotation rate");
}

/// 60° in every written form is at the steering limit (issue #26 item 11): Rust's
/// FRAC_PI_3 and `60.0.to_radians()` / Python's `math.pi / 3` are two doubles a unit in
/// the last place apart, and the limit is the lower, so neither passes.
#[test]
fn every_form_of_sixty_degrees_is_at_the_limit() {
    use super::steering::MAX_STEER;
    let forms = [
        std::f64::consts::FRAC_PI_3,
        60f64.to_radians(),
        std::f64::consts::PI / 3.0,
        "1.0471975511965976".parse::<f64>().unwrap(),
    ];
    for psi in forms {
        assert!(psi >= MAX_STEER, "{psi:e} passes the limit {MAX_STEER:e}");
        let law = Steering::Constant { angle: psi };
        assert!(SteerInput::Psi.validate(&law).is_err(), "{psi:e}");
    }
    let below = f64::from_bits(MAX_STEER.to_bits() - 1);
    assert!(SteerInput::Psi
        .validate(&Steering::Constant { angle: below })
        .is_ok());
    assert!((MAX_STEER - std::f64::consts::FRAC_PI_3).abs() <= f64::EPSILON);
}
