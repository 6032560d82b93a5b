//! The `[tyres]` section: the levels a tyre's law is set at.

use super::*;

/// `[tyres]` sets each tyre from the train's level, over it the unit's, over that the
/// axle's (the front axle: the wheels ahead of the unit's mid-wheelbase); without it, or
/// with `contact = "rolling"`, every wheel rolls.
#[test]
fn tyres_are_set_per_train_unit_and_axle() {
    let text = format!(
        "{BASE}
[tyres]
contact = \"slip\"
law = \"linear\"
relaxation_length = 0.5
cornering_stiffness = 1e5
longitudinal_stiffness = 2e5
mu = 0.8
[tyres.unit.tractor]
mu_x = 0.7
mu_y = 0.6
[tyres.unit.tractor.front]
cornering_stiffness = 3e5
[tyres.unit.seeder]
relaxation_length = 0.0
"
    );
    let s = parse(&text).unwrap();
    let linear = |u: usize, w: usize| match s.units[u].model.chassis().wheels[w].tyre {
        Some(dynamics::tyre::SlipTyre {
            law: dynamics::tyre::TyreLaw::Linear(l),
            relaxation_length,
            ..
        }) => (l.cornering_stiffness, l.mu_x, l.mu_y, relaxation_length),
        ref t => panic!("not a linear tyre: {t:?}"),
    };
    // Tractor: wheels 11 and 12 in front, 21 and 22 behind.
    assert_eq!(linear(0, 0), (3e5, 0.7, 0.6, 0.5));
    assert_eq!(linear(0, 2), (1e5, 0.7, 0.6, 0.5));
    assert_eq!(linear(1, 0), (1e5, 0.8, 0.8, 0.5));
    assert_eq!(linear(2, 3), (1e5, 0.8, 0.8, 0.0));
    assert!(parse(BASE)
        .unwrap()
        .models()
        .iter()
        .all(|u| !u.chassis().slips()));
    let rolling = text.replace("contact = \"slip\"", "contact = \"rolling\"");
    let e = parse(&rolling).unwrap_err();
    assert_eq!(e.key, "tyres.contact", "{e}");
    // A single-axle unit has no front or rear.
    let axle = text.replace("[tyres.unit.seeder]", "[tyres.unit.seeder.front]");
    let e = parse(&axle).unwrap_err();
    assert_eq!(e.key, "tyres.unit.seeder.front", "{e}");
    assert!(e.reason.contains("one axle"), "{e}");
}
