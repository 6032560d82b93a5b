//! The units of the sweep's keys and merits, for the figures' axes and legends: a key's
//! from the scenario's key documentation (the `[unit]` keys of `dynamics/src/unit/spec.rs`,
//! the sections of `scenario/src/file.rs`, `tyres.rs`, `ground.rs`), a merit's from
//! docs/sweeps.md, with the resolution below which a merit draws flat.

/// The unit of a varied key (`unit.hopper.mass` → `kg`); `None` if unknown or unitless
/// without a meaning of its own (a tolerance on mixed states, a count, a seed).
pub fn key_unit(key: &str) -> Option<&'static str> {
    let parts: Vec<&str> = key.split('.').collect();
    let leaf = *parts.last()?;
    let parent = parts.len().checked_sub(2).map(|i| parts[i]);
    let length = "m";
    Some(match (parts[0], parent, leaf) {
        ("unit", Some("drive"), "max_power") => "W",
        ("unit", Some("drive"), "max_torque") => "N·m",
        ("unit", Some("drive"), "kp") => "N·s/m",
        ("unit", Some("drive"), "ki") => "N/m",
        ("unit", Some("draft"), "a") => "N/m",
        ("unit", Some("draft"), "b") => "N/m/(km/h)²",
        ("unit", Some("draft"), "width" | "tool_ahead_of_axle" | "tool_height") => length,
        ("unit", Some(tyre), _) if tyre.ends_with("tyre") => match leaf {
            "radius" => length,
            "stiffness" => "N/m",
            "damping" => "N·s/m",
            "rolling_resistance" => "-",
            "axial_inertia" | "transverse_inertia" => "kg·m²",
            _ => return None,
        },
        ("unit", _, "mass") => "kg",
        ("unit", _, "inertia") => "kg·m²",
        (
            "unit",
            _,
            "wheelbase"
            | "cm_ahead_of_rear_axle"
            | "cm_height"
            | "track"
            | "hitch_behind_rear_axle"
            | "hitch_height"
            | "hitch_to_axle"
            | "cm_ahead_of_axle"
            | "rear_hitch_behind_axle"
            | "rear_hitch_height"
            | "hinge_ahead_of_rear_axle"
            | "cm_toward_hinge",
        ) => length,
        ("run", _, "duration" | "step" | "output_interval" | "max_step" | "macro_step") => "s",
        ("run", _, "rtol") => "-",
        ("start", _, "x" | "y") => length,
        ("start", _, "heading") => "rad",
        ("start", _, "speed" | "set_speed") => "m/s",
        ("steering", _, "angle" | "amplitude" | "phase" | "offset" | "safe") => "rad",
        ("steering", _, "omega") => "rad/s",
        ("steering", _, "timeout") => "s",
        ("output", _, "steady_from") => "s",
        ("ground", _, "grade" | "cross" | "fall_direction" | "fall_angle") => "°",
        ("ground", _, "cone_index") => "Pa",
        ("tyres", Some("size"), "width" | "diameter" | "section_height") => length,
        ("tyres", Some("x" | "y"), "b" | "c" | "mu" | "e") => "-",
        ("tyres", _, "relaxation_length") => length,
        ("tyres", _, "cornering_stiffness") => "N/rad",
        ("tyres", _, "longitudinal_stiffness") => "N",
        ("tyres", _, "mu" | "mu_x" | "mu_y") => "-",
        _ => return None,
    })
}

/// A key as an axis names it: `unit.hopper.mass [kg]`.
pub fn key_label(key: &str) -> String {
    match key_unit(key) {
        Some(u) => format!("{key} [{u}]"),
        None => key.to_string(),
    }
}

/// A key's value with its unit, for a legend: `start.speed = 3 m/s`.
pub fn key_value(key: &str, value: f64) -> String {
    match key_unit(key) {
        Some("-") | None => format!("{key} = {value}"),
        Some("°") => format!("{key} = {value}°"),
        Some(u) => format!("{key} = {value} {u}"),
    }
}

/// How a merit is drawn: the unit on its axis, the factor from its value in sweep.csv
/// (which stays SI) to that unit, and the smallest y-range shown [that unit], so that
/// what varies less than the model resolves draws flat with distinct ticks.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Scale {
    pub unit: &'static str,
    pub factor: f64,
    pub resolution: f64,
    /// A flag (0 or 1): drawn on a 0-to-1 axis.
    pub flag: bool,
}

impl Scale {
    const fn si(unit: &'static str, resolution: f64) -> Scale {
        Scale {
            unit,
            factor: 1.0,
            resolution,
            flag: false,
        }
    }
}

/// The scale of a merit of sweep.csv by its name (its `startup.` prefix and unit
/// name aside); `None` for a name that is no merit.
pub fn merit_scale(name: &str) -> Option<Scale> {
    let name = name.strip_prefix(crate::merit::STARTUP).unwrap_or(name);
    let kind = name.rsplit('.').next().unwrap_or(name);
    Some(match kind {
        "vx_peak_to_peak" | "vy_peak_to_peak" => Scale::si("m/s", 0.01),
        "lateral_offset_max" => Scale::si("m", 0.01),
        "hitch_force_max" | "hitch_draft_max" | "tyre_load_min" => Scale {
            factor: 1e-3,
            ..Scale::si("kN", 0.1)
        },
        "lift_off" => Scale {
            flag: true,
            ..Scale::si("-", 1.0)
        },
        // In millionths of the kinetic energy, below one of which the gap is nil.
        "energy_balance_gap" => Scale {
            factor: 1e6,
            ..Scale::si("10⁻⁶", 1.0)
        },
        "ltr_max" | "wheel_slip" | "tractive_efficiency" => Scale::si("-", 0.001),
        "first_lift_off_time" => Scale::si("s", 0.01),
        "crab_max" | "slip_angle_max" => Scale::si("rad", 0.001),
        _ => return None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_name_their_units() {
        assert_eq!(key_label("unit.hopper.mass"), "unit.hopper.mass [kg]");
        assert_eq!(key_label("start.speed"), "start.speed [m/s]");
        assert_eq!(key_unit("unit.0.front_tyre.stiffness"), Some("N/m"));
        assert_eq!(key_unit("unit.seeder.draft.width"), Some("m"));
        assert_eq!(key_unit("unit.seeder.draft.b"), Some("N/m/(km/h)²"));
        assert_eq!(key_unit("unit.tractor.drive.kp"), Some("N·s/m"));
        assert_eq!(key_unit("unit.tractor.rear_frame.mass"), Some("kg"));
        assert_eq!(key_unit("tyres.unit.tractor.rear.size.width"), Some("m"));
        assert_eq!(key_unit("tyres.x.b"), Some("-"));
        assert_eq!(key_unit("ground.cross"), Some("°"));
        assert_eq!(key_label("run.atol"), "run.atol");
        assert_eq!(key_value("start.speed", 3.0), "start.speed = 3 m/s");
        assert_eq!(key_value("tyres.mu", 0.8), "tyres.mu = 0.8");
        assert_eq!(key_value("ground.cross", 10.0), "ground.cross = 10°");
    }

    /// Every number of the shipped scenarios that a sweep may vary has a unit, but for
    /// those without one of their own.
    #[test]
    fn every_number_of_the_shipped_scenarios_has_a_unit() {
        fn walk(at: &str, v: &toml::Value, out: &mut Vec<String>) {
            match v {
                toml::Value::Table(t) => {
                    for (k, v) in t.iter().filter(|(k, _)| *k != "source") {
                        walk(&format!("{at}.{k}"), v, out);
                    }
                }
                toml::Value::Float(_) | toml::Value::Integer(_) => out.push(at.to_string()),
                _ => {}
            }
        }
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios");
        let mut keys = Vec::new();
        for entry in std::fs::read_dir(&dir).unwrap() {
            let path = entry.unwrap().path();
            if path.extension().is_none_or(|e| e != "toml") {
                continue;
            }
            let table: toml::Table = toml::from_str(&std::fs::read_to_string(&path).unwrap())
                .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
            if !table.contains_key("unit") {
                continue; // a sweep or modes file
            }
            for (k, v) in &table {
                match (k.as_str(), v) {
                    ("unit", toml::Value::Array(units)) => {
                        for (i, u) in units.iter().enumerate() {
                            walk(&format!("unit.{i}"), u, &mut keys);
                        }
                    }
                    _ => walk(k, v, &mut keys),
                }
            }
        }
        assert!(keys.len() > 100, "{keys:?}");
        let without: Vec<&String> = (keys.iter())
            .filter(|k| key_unit(k).is_none())
            .filter(|k| !["run.atol", "run.checkpoint_every", "ground.seed"].contains(&k.as_str()))
            .filter(|k| !k.ends_with("roughness.seed"))
            .collect();
        assert!(without.is_empty(), "keys without a unit: {without:?}");
    }
}
