//! The scenario checks: presets, errors naming file, key, line and reason (whatever
//! part of the file they come from: toml's parser, serde, a validator, the start, the
//! limits, the reader), and the shipped scenarios.

use super::*;
use dynamics::presets;
use dynamics::Unit;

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
    assert_eq!(e.column, Some(1), "{e}");
    assert!(
        e.to_string().starts_with(&format!(
            "test.toml:{}:1: unit[1] (hopper).mass: ",
            e.line.unwrap()
        )),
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
    for name in ["straight", "constant-steer", "harmonic-steer", "live-steer"] {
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

/// Where an error is placed: its key and the line (1-based) and column it names.
fn place(e: &ScenarioError) -> (&str, Option<usize>, Option<usize>) {
    (e.key.as_str(), e.line, e.column)
}

/// The 1-based line and column where `needle` first occurs in `text`.
fn at(text: &str, needle: &str) -> (Option<usize>, Option<usize>) {
    let i = text.find(needle).expect("the needle is in the text");
    let line = text[..i].matches('\n').count() + 1;
    let col = text[..i].rsplit('\n').next().unwrap().chars().count() + 1;
    (Some(line), Some(col))
}

/// serde and toml errors: the key is the one whose value holds toml's span (or the
/// table a field is missing from), the line and column are the span's.
#[test]
fn toml_errors_name_the_key_holding_their_span() {
    // (replace, with, key, where the error is placed)
    let cases: &[(&str, &str, &str, &str)] = &[
        (
            "duration = 1.0",
            "duration = \"20\"",
            "run.duration",
            "\"20\"",
        ),
        (
            "integrator = \"rk4\"",
            "integrator = \"euler\"",
            "run.integrator",
            "\"euler\"",
        ),
        (
            "speed = 3.0",
            "speed = 3.0\ncolour = 1",
            "start.colour",
            "colour",
        ),
        ("[run]", "colour = 1\n[run]", "colour", "colour"),
        (
            "speed = 3.0",
            "speed = 3.0.1",
            "start.speed",
            ".1\n[steering]",
        ),
        (
            "speed = 3.0",
            "speed = 3.0\nspeed = 4.0",
            "start.speed",
            "speed = 4.0",
        ),
        ("speed = 3.0", "set_speed = 3.0", "start.speed", "[start]"),
        ("angle = 0.0", "angle = [0.0]", "steering.angle", "[0.0]"),
        (
            "angle = 0.0",
            "angle = 0.0\nomega = 1.0",
            "steering.omega",
            "omega",
        ),
        (
            "law = \"constant\"",
            "law = \"spiral\"",
            "steering.law",
            "\"spiral\"",
        ),
        (
            "angle = 0.0",
            "amplitude = 0.1",
            "steering.amplitude",
            "amplitude",
        ),
        (
            "[steering]",
            "[forces]\ndrive = \"yes\"\n[steering]",
            "forces.drive",
            "\"yes\"",
        ),
        (
            "[start]",
            "[output]\nsteady = 1\n[start]",
            "output.steady",
            "steady",
        ),
    ];
    for (from, to, key, placed) in cases {
        let text = BASE.replacen(from, to, 1);
        let e = error_of(&text);
        let (line, column) = at(&text, placed);
        assert_eq!(place(&e), (*key, line, column), "{to}: {e}");
        assert!(!e.reason.contains('\n'), "{e}");
    }
}

/// Errors inside a `[[unit]]` table: the key below the unit, with the line and column
/// of that key in the file (of the unit's table where the file does not write it).
#[test]
fn unit_errors_name_their_key_below_the_unit() {
    let tractor = "[[unit]]\npreset = \"jd-8345r\"";
    // (added to the tractor's table, key, needle placing it)
    let cases: &[(&str, &str, &str)] = &[
        ("mass = [1, 2]", "unit[0] (tractor).mass", "mass = [1, 2]"),
        ("mass = nan", "unit[0] (tractor).mass", "mass = nan"),
        ("mas = 5.0", "unit[0] (tractor).mas", "mas = 5.0"),
        ("inertia = [1.0, 2.0]", "unit[0] (tractor).inertia", "inertia = [1.0"),
        (
            "rear_tyre = { radius = 0.0, stiffness = 1e5, damping = 0.0, rolling_resistance = 0.0, axial_inertia = 1.0 }",
            "unit[0] (tractor).rear_tyre.radius",
            "radius = 0.0",
        ),
        (
            "front_tyre = { radius = \"big\", stiffness = 1e5, damping = 0.0, rolling_resistance = 0.0, axial_inertia = 1.0 }",
            "unit[0] (tractor).front_tyre.radius",
            "radius = \"big\"",
        ),
        (
            "front_tyre = { radius = 0.8, colour = 1, stiffness = 1e5, damping = 0.0, rolling_resistance = 0.0, axial_inertia = 1.0 }",
            "unit[0] (tractor).front_tyre.colour",
            "colour = 1",
        ),
        ("drive.ki = 0.0", "unit[0] (tractor).drive.ki", "ki = 0.0"),
        ("wheelbase = -3.0", "unit[0] (tractor).wheelbase", "wheelbase"),
    ];
    for (extra, key, placed) in cases {
        let text = BASE.replacen(tractor, &format!("{tractor}\n{extra}"), 1);
        let e = error_of(&text);
        let (line, column) = at(&text, placed);
        assert_eq!(place(&e), (*key, line, column), "{extra}: {e}");
    }
    // A field missing from a unit without a preset: placed at its table.
    let text = BASE.replacen(tractor, "[[unit]]\nkind = \"tractor\"\nmass = 1.0", 1);
    let e = error_of(&text);
    assert!(e.key.starts_with("unit[0] (tractor).") && e.reason.contains("missing field"));
    assert_eq!((e.line, e.column), at(&text, "[[unit]]\nkind"), "{e}");
}

/// The start is computed while checking: a tyre too soft for its load is named by its
/// stiffness, placed at the unit (whose tyre comes from its preset).
#[test]
fn a_start_the_physics_cannot_take_is_bad_input() {
    let hopper = "[[unit]]\npreset = \"jd-1910\"";
    let soft = "tyre = { radius = 0.83, stiffness = 1e4, damping = 6e3, rolling_resistance = 0.08, axial_inertia = 90.0 }";
    let text = BASE.replacen(hopper, &format!("{hopper}\n{soft}"), 1);
    let e = error_of(&text);
    assert_eq!(e.key, "unit[1] (hopper).tyre.stiffness", "{e}");
    assert!(e.reason.contains("compressed"), "{e}");
    assert_eq!((e.line, e.column), at(&text, "stiffness = 1e4"), "{e}");
    // Undeformed tyres: nothing compressed at the start.
    let undeformed = text.replace("speed = 3.0", "speed = 3.0\nequilibrium = false");
    assert!(parse(&undeformed).is_ok());

    let e = error_of(&BASE.replace("speed = 3.0", "speed = 100"));
    assert_eq!(
        (e.key.as_str(), e.line),
        ("start.speed", line_of(BASE, "speed")),
        "{e}"
    );
    assert!(e.reason.contains("50 m/s"), "{e}");
}

/// Steps and rows beyond the limits, and steps below the floor, name the key to change.
#[test]
fn limits_name_the_key_to_change() {
    let cases: &[(&str, &str, &str)] = &[
        ("duration = 1.0", "duration = 1e12", "run.duration"),
        ("step = 0.01", "step = 1e-300", "run.step"),
        ("step = 0.01", "step = -0.01", "run.step"),
        (
            "step = 0.01",
            "step = 0.01\noutput_interval = 0.001",
            "run.output_interval",
        ),
        (
            "integrator = \"rk4\"",
            "integrator = \"dopri5\"\nmax_step = 1e-12",
            "run.max_step",
        ),
    ];
    for (from, to, key) in cases {
        let text = BASE.replacen(from, to, 1);
        let e = error_of(&text);
        let last = to.lines().last().unwrap();
        assert_eq!(
            (e.key.as_str(), e.line),
            (*key, line_of(&text, last)),
            "{to}: {e}"
        );
    }
    let limits = Limits {
        max_steps: 50,
        ..Limits::default()
    };
    let e = Scenario::parse_within(BASE, Path::new("test.toml"), &limits).unwrap_err();
    assert_eq!(e.key, "run.duration", "{e}");
    assert!(
        e.reason.contains("--max-steps") && e.reason.contains("100 steps"),
        "{e}"
    );
    let limits = Limits {
        max_rows: 50,
        ..Limits::default()
    };
    // No output_interval: a row every step, 101 rows; placed at the [run] table.
    let e = Scenario::parse_within(BASE, Path::new("test.toml"), &limits).unwrap_err();
    assert_eq!(
        (e.key.as_str(), e.line),
        ("run.output_interval", line_of(BASE, "[run]"))
    );
    assert!(
        e.reason.contains("101 rows") && e.reason.contains("--max-rows"),
        "{e}"
    );
    let s = Scenario::parse_within(BASE, Path::new("test.toml"), &Limits::default()).unwrap();
    assert_eq!(s.limits, Limits::default());
    // More units than --max-units (issue #26 item 5): refused before any is read.
    let few = Limits {
        max_units: s.units.len() as u32 - 1,
        ..Limits::default()
    };
    let e = Scenario::parse_within(BASE, Path::new("test.toml"), &few).unwrap_err();
    assert_eq!(e.key, "unit", "{e}");
    assert!(
        e.reason.contains(&format!("{} units", s.units.len())) && e.reason.contains("--max-units"),
        "{e}"
    );
}

/// A scratch file for the reader's checks.
fn scratch_file(name: &str, bytes: &[u8]) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("agritrain-scenario-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(name);
    std::fs::write(&path, bytes).unwrap();
    path
}

/// The reader refuses what is not a small regular UTF-8 file, and says where the first
/// bad byte is.
#[test]
fn the_reader_refuses_files_it_cannot_trust() {
    let mut bytes = BASE.as_bytes().to_vec();
    let i = BASE.find("speed = 3.0").unwrap() + "speed = ".len();
    bytes[i] = 0xff;
    let e = Scenario::load(&scratch_file("bad-utf8.toml", &bytes)).unwrap_err();
    assert_eq!(e.key, "start.speed", "{e}");
    assert_eq!((e.line, e.column), at(BASE, "3.0\n[steering]"), "{e}");
    assert!(
        e.reason.contains("0xff") && e.reason.contains(&format!("offset {i}")),
        "{e}"
    );

    let small = Limits {
        max_scenario_bytes: 100,
        ..Limits::default()
    };
    let e = Scenario::load_within(&scratch_file("base.toml", BASE.as_bytes()), &small).unwrap_err();
    assert!(
        e.reason.contains("--max-scenario-bytes") && e.line.is_none(),
        "{e}"
    );
    for (path, what) in [("/dev/zero", "character device"), ("/", "directory")] {
        let e = Scenario::load(Path::new(path)).unwrap_err();
        assert!(e.reason.contains(what), "{e}");
    }
    let e = Scenario::load(Path::new("/nonexistent/agritrain.toml")).unwrap_err();
    assert!(e.reason.starts_with("cannot read"), "{e}");
    assert_eq!(
        e.to_string(),
        format!("/nonexistent/agritrain.toml: {}", e.reason)
    );
}

/// Columns count characters, not bytes.
#[test]
fn columns_count_characters() {
    assert_eq!(places::position("a = 1\nψ = 2", 8), (2, 2));
    assert_eq!(places::position("a = 1\nψ = 2", 11), (2, 5));
    assert_eq!(places::position("", 5), (1, 1));
}

mod steering;
mod tyres;
