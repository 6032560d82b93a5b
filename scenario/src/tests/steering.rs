//! The leader's kinds and their steering laws: the articulated tractor's scenarios and
//! errors, the angle a law prescribes, the live law and held tables.

use super::*;

/// The shipped articulated scenarios read, and their trains are the 9R preset with the
/// docs/model.md §7 hopper and seeder, steered by θ.
#[test]
fn shipped_articulated_scenarios_use_the_9r() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios");
    for (name, speed) in [("articulated-harmonic", 3.0), ("articulated-turn", 2.0)] {
        let s = Scenario::load(&dir.join(format!("{name}.toml"))).unwrap();
        let tractor = s.units[0]
            .model
            .as_articulated()
            .expect("the first unit is articulated");
        let steering = tractor.steering.clone();
        assert_eq!(
            s.models(),
            presets::articulated_train(steering, speed),
            "{name}"
        );
        assert_eq!(s.steer_input(), SteerInput::Theta);
        assert!(s.units.iter().all(|u| !u.sources.is_empty()));
    }
    // The preset names the same machine.
    let s = parse(&BASE.replace("jd-8345r", "jd-9r")).unwrap();
    assert_eq!(
        s.models(),
        presets::articulated_train(Steering::STRAIGHT, 3.0)
    );
}

/// The steering law must name the angle of the tractor it steers, within that angle's
/// limit: ψ below 60°, θ below 45°; the error is at `steering.…`.
#[test]
fn steering_input_matches_the_tractor() {
    let artic = BASE.replace("jd-8345r", "jd-9r");
    let e = error_of(&artic.replace("law = ", "input = \"psi\"\nlaw = "));
    assert_eq!(e.key, "steering.input", "{e}");
    assert!(
        e.reason.contains("articulated") && e.reason.contains("θ"),
        "{e}"
    );
    assert_eq!(
        e.line,
        line_of(&artic.replace("law = ", "input = \"psi\"\nlaw = "), "input")
    );
    let e = error_of(&BASE.replace("law = ", "input = \"theta\"\nlaw = "));
    assert_eq!(e.key, "steering.input", "{e}");
    assert!(
        e.reason.contains("steered tractor") && e.reason.contains("ψ"),
        "{e}"
    );
    // 50° steers a steered tractor, not an articulated one.
    let wide = "angle = 0.8727";
    assert!(parse(&BASE.replace("angle = 0.0", wide)).is_ok());
    let e = error_of(&artic.replace("angle = 0.0", wide));
    assert_eq!(e.key, "steering.angle", "{e}");
    assert!(
        e.reason.contains("|θ| reaches 50.0°") && e.reason.contains("45°"),
        "{e}"
    );
    // Exactly 45° is out; the named input agrees with the tractor.
    let edge = artic.replace(
        "angle = 0.0",
        "input = \"theta\"\nangle = 0.7853981633974483",
    );
    assert_eq!(error_of(&edge).key, "steering.angle");
    assert!(parse(&artic.replace("law = ", "input = \"theta\"\nlaw = ")).is_ok());
}

/// An articulated tractor's own bad values: a hinge outside the wheelbase, a half-frame
/// without mass.
#[test]
fn articulated_errors_name_their_key() {
    let artic = BASE.replace("jd-8345r", "jd-9r");
    let with = |extra: &str| {
        error_of(&artic.replace(
            "preset = \"jd-9r\"",
            &format!("preset = \"jd-9r\"\n{extra}"),
        ))
    };
    for (extra, key, reason) in [
        (
            "hinge_ahead_of_rear_axle = 4.0",
            "hinge_ahead_of_rear_axle",
            "outside the wheelbase",
        ),
        (
            "hinge_ahead_of_rear_axle = -0.1",
            "hinge_ahead_of_rear_axle",
            "outside the wheelbase",
        ),
        (
            "hinge_ahead_of_rear_axle = 0.0",
            "hinge_ahead_of_rear_axle",
            "outside the wheelbase",
        ),
        ("rear_frame = { mass = 0.0 }", "rear_frame.mass", "positive"),
        (
            "front_frame = { mass = -1.0 }",
            "front_frame.mass",
            "positive",
        ),
        ("driven = \"middle\"", "driven", "unknown variant"),
    ] {
        let e = with(extra);
        assert_eq!(e.key, format!("unit[0] (tractor).{key}"), "{extra}: {e}");
        assert!(e.reason.contains(reason), "{extra}: {e}");
        assert!(e.line.is_some(), "{extra}: {e}");
    }
}

/// The `live` law and held tables: the model holds a value the coordinator sets; its
/// keys are checked and named.
#[test]
fn live_and_held_laws_are_checked() {
    let live = |keys: &str| BASE.replace("law = \"constant\"\nangle = 0.0", keys);
    let s = parse(&live("law = \"live\"\nsafe = 0.05\ntimeout = 0.3")).unwrap();
    assert_eq!(
        s.held,
        Some(HeldSteering::Input {
            safe: 0.05,
            timeout: 0.3
        })
    );
    assert_eq!(
        s.units[0].model.as_tractor().unwrap().steering,
        Steering::Live { angle: 0.05 }
    );
    let s = parse(&live(
        "law = \"table\"\nhold = true\npoints = [[0.0, 0.1], [0.5, -0.2]]",
    ))
    .unwrap();
    let held = s.held.clone().unwrap();
    assert_eq!(
        [0.0, 0.49, 0.5, 9.0].map(|t| held.table_value(t).unwrap()),
        [0.1, 0.1, -0.2, -0.2]
    );
    let e = parse(&live("law = \"live\"\nsafe = 1.2")).unwrap_err();
    assert_eq!(e.key, "steering.safe", "{e}");
    let e = parse(&live("law = \"live\"\ntimeout = -1.0")).unwrap_err();
    assert_eq!(e.key, "steering.timeout", "{e}");
    let e = parse(&live("law = \"live\"\nangle = 0.1")).unwrap_err();
    assert_eq!(e.key, "steering.angle", "{e}");
    let e = parse(&live("law = \"table\"\nhold = true\npoints = [[0.0, 1.2]]")).unwrap_err();
    assert_eq!(e.key, "steering.points", "{e}");
    // A live value is recorded in the row of every step, so the run can be replayed.
    let sparse =
        live("law = \"live\"").replace("step = 0.01", "step = 0.01\noutput_interval = 0.05");
    let e = parse(&sparse).unwrap_err();
    assert_eq!(e.key, "steering.law", "{e}");
    assert!(e.reason.contains("output_interval"), "{e}");
    let adaptive = live("law = \"live\"").replace("\"rk4\"", "\"dopri5\"");
    assert_eq!(parse(&adaptive).unwrap_err().key, "steering.law");
}
