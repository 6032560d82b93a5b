//! The scenario checks: presets, errors naming file, key, line and reason, and the
//! shipped scenarios.

use super::*;
use dynamics::presets;

const BASE: &str = r#"
[run]
duration = 1.0
step = 0.01
integrator = "rk4"
[start]
speed = 3.0
[steering]
law = "constant"
angle = 0.0
[[unit]]
preset = "jd-8345r"
[[unit]]
preset = "jd-1910"
[[unit]]
preset = "jd-1840"
"#;

fn parse(text: &str) -> Result<Scenario, ScenarioError> {
    Scenario::parse(text, Path::new("test.toml"))
}

#[test]
fn presets_resolve_to_the_paper_train() {
    let s = parse(BASE).unwrap();
    let names: Vec<_> = s
        .units
        .iter()
        .map(|u| (u.name.as_str(), u.role.as_str()))
        .collect();
    assert_eq!(
        names,
        [
            ("tractor", "tractor"),
            ("hopper", "hopper"),
            ("seeder", "seeder")
        ]
    );
    assert_eq!(s.models(), presets::paper_train(Steering::STRAIGHT, 3.0, 0));
}

/// The error of the base scenario with `extra` lines added to the seeder's table.
fn seeder_error(extra: &str) -> ScenarioError {
    let seeder = "[[unit]]\npreset = \"jd-1840\"";
    error_of(&BASE.replace(seeder, &format!("{seeder}\n{extra}")))
}

fn error_of(text: &str) -> ScenarioError {
    parse(text).expect_err("must be rejected")
}

/// The 1-based line of the first line of `text` that starts with `start`.
fn line_of(text: &str, start: &str) -> Option<usize> {
    text.lines()
        .position(|l| l.starts_with(start))
        .map(|i| i + 1)
}

#[test]
fn bad_input_names_file_key_and_reason() {
    let e = error_of(&BASE.replace(
        "[[unit]]\npreset = \"jd-1910\"",
        "[[unit]]\npreset = \"jd-1910\"\nmass = -5.0",
    ));
    assert_eq!(e.file, "test.toml");
    assert_eq!(e.key, "unit[1] (hopper).mass", "{e}");
    assert!(e.reason.contains("positive"), "{e}");
    let text = BASE.replace("preset = \"jd-1910\"", "preset = \"jd-1910\"\nmass = -5.0");
    assert_eq!(e.line, line_of(&text, "mass = -5.0"), "{e}");
    assert!(
        e.to_string()
            .ends_with(&format!("(line {})", e.line.unwrap())),
        "{e}"
    );

    let e = seeder_error("mas = 5.0");
    assert!(
        e.key.ends_with("mas") && e.reason.contains("unknown field"),
        "{e}"
    );

    let e = error_of(&BASE.replace("duration = 1.0", "duration = nan"));
    assert_eq!(e.key, "run.duration", "{e}");
    assert_eq!(e.line, line_of(BASE, "duration"), "{e}");

    let e = error_of(&BASE.replace("angle = 0.0", "angle = 1.2"));
    assert_eq!(e.key, "steering.angle", "{e}");
    assert!(e.reason.contains("60"), "{e}");

    let text = BASE.replace("speed = 3.0", "speed = 3.0\ncolour = 1");
    let e = error_of(&text);
    assert!(
        e.key == "start.colour" && e.reason.contains("unknown field"),
        "{e}"
    );
    assert_eq!(e.line, line_of(&text, "colour"), "{e}");

    // A syntax error: toml's span gives the line, the key before it the key path.
    let text = BASE.replace("speed = 3.0", "speed = 3.0.1");
    let e = error_of(&text);
    assert_eq!(e.line, line_of(&text, "speed"), "{e}");
    assert_eq!(e.key, "start.speed", "{e}");

    let e = seeder_error("hitch_to_axle = 0.0");
    assert!(e.reason.contains("axle sits at the hitch"), "{e}");

    let e = error_of(&BASE.replace(
        "[[unit]]\npreset = \"jd-1840\"",
        "[[unit]]\nkind = \"trailer\"\nmass = 100.0",
    ));
    assert!(e.reason.contains("missing field"), "{e}");

    let e = error_of(&BASE.replace("step = 0.01", "step = 0.03"));
    assert_eq!(e.key, "run.duration", "{e}");

    let e = seeder_error("source.colour = \"x\"");
    assert!(e.key.ends_with("source.colour"), "{e}");

    let e = seeder_error("node = \"planter\"");
    assert_eq!(e.key, "unit[2] (seeder).node", "{e}");
    let e = error_of(&BASE.replace(
        "[[unit]]\npreset = \"jd-1910\"",
        "[[unit]]\npreset = \"jd-1910\"\nnode = \"tractor\"",
    ));
    assert!(e.reason.contains("first unit and only it"), "{e}");
}

/// The default role follows the unit's capabilities; `node = …` overrides it.
#[test]
fn roles_are_typed_and_default_by_capability() {
    let s = parse(&BASE.replace(
        "[[unit]]\npreset = \"jd-1910\"",
        "[[unit]]\npreset = \"jd-1910\"\nnode = \"seeder\"",
    ))
    .unwrap();
    let roles: Vec<Role> = s.units.iter().map(|u| u.role).collect();
    assert_eq!(roles, [Role::Tractor, Role::Seeder, Role::Seeder]);
    let defaults: Vec<Role> = s.units.iter().map(|u| default_role(&u.model)).collect();
    assert_eq!(defaults, [Role::Tractor, Role::Hopper, Role::Seeder]);
}

/// The shipped scenarios read, and their trains are the docs/model.md §7 machines.
#[test]
fn shipped_scenarios_use_the_default_machines() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios");
    for name in ["straight", "constant-steer", "harmonic-steer"] {
        let s = Scenario::load(&dir.join(format!("{name}.toml"))).unwrap();
        let tractor = s.units[0]
            .model
            .as_tractor()
            .expect("the first unit is a tractor");
        let steering = tractor.steering.clone();
        assert_eq!(s.models(), presets::paper_train(steering, 3.0, 0), "{name}");
        assert!(s.units.iter().all(|u| !u.sources.is_empty()));
    }
}
