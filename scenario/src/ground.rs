//! The `[ground]` section: the surface the train runs on (docs/model.md §11). Flat when
//! the section is absent; a plane by its grade and cross slope or its fall line; a grid
//! from an ESRI ASCII file beside the scenario; ISO 8608 roughness alone or on either.

use dynamics::tyre::Soil;
use dynamics::{Ground, IsoClass, World};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The largest `.asc` file read [bytes].
pub const MAX_ASC_BYTES: u64 = 16 << 20;

/// The kinds of ground a scenario names.
#[derive(Debug, Default, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Kind {
    #[default]
    Flat,
    Plane,
    Grid,
    Rough,
}

/// Roughness on top of a plane or a grid.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Roughness {
    /// ISO 8608 class, `A` to `H`.
    pub class: String,
    /// The seed of its phases: the same surface in every run and on every node.
    #[serde(default)]
    pub seed: u64,
}

/// `[ground]` as written.
#[derive(Debug, Default, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct GroundSection {
    #[serde(default)]
    pub kind: Kind,
    /// Plane: the grade along X and the cross slope along Y [°].
    pub grade: Option<f64>,
    pub cross: Option<f64>,
    /// Plane: the fall line's azimuth (from +X towards +Y) and its angle [°].
    pub fall_direction: Option<f64>,
    pub fall_angle: Option<f64>,
    /// Grid: the `.asc` file, relative to the scenario's folder.
    pub file: Option<String>,
    /// Rough: the class and seed of the surface itself.
    pub class: Option<String>,
    pub seed: Option<u64>,
    /// Plane or grid: roughness on top.
    pub roughness: Option<Roughness>,
    /// The soil's cone index [Pa], on any kind: driven wheels in slip contact pull by
    /// ASABE D497 (docs/model.md §12).
    pub cone_index: Option<f64>,
}

/// What is wrong, as (key under `ground.`, reason).
pub type Problem = (String, String);

fn problem(key: &str, reason: impl Into<String>) -> Problem {
    (format!("ground.{key}"), reason.into())
}

fn class(key: &str, letter: &str) -> Result<IsoClass, Problem> {
    IsoClass::from_letter(letter)
        .ok_or_else(|| problem(key, format!("ISO 8608 classes are A to H, not {letter:?}")))
}

/// Keys that belong to other kinds: given, they are an error (a typo, or the wrong kind).
fn only(g: &GroundSection, allowed: &[&str]) -> Result<(), Problem> {
    let given = [
        ("grade", g.grade.is_some()),
        ("cross", g.cross.is_some()),
        ("fall_direction", g.fall_direction.is_some()),
        ("fall_angle", g.fall_angle.is_some()),
        ("file", g.file.is_some()),
        ("class", g.class.is_some()),
        ("seed", g.seed.is_some()),
        ("roughness", g.roughness.is_some()),
    ];
    match given.iter().find(|(k, set)| *set && !allowed.contains(k)) {
        Some((k, _)) => Err(problem(
            k,
            format!("is not a key of ground kind {:?}", g.kind),
        )),
        None => Ok(()),
    }
}

/// The world of a scenario at `path` with this `[ground]` section.
pub fn world(g: &GroundSection, path: &Path) -> Result<World, Problem> {
    let ground = match g.kind {
        Kind::Flat => {
            only(g, &[])?;
            Ground::Flat
        }
        Kind::Plane => {
            only(
                g,
                &[
                    "grade",
                    "cross",
                    "fall_direction",
                    "fall_angle",
                    "roughness",
                ],
            )?;
            let plane =
                match (g.grade, g.cross, g.fall_direction, g.fall_angle) {
                    (grade, cross, None, None) => {
                        Ground::plane(grade.unwrap_or(0.0), cross.unwrap_or(0.0)).map_err(|e| {
                            problem(
                                if grade.is_some() { "grade" } else { "cross" },
                                e.to_string(),
                            )
                        })?
                    }
                    (None, None, Some(d), Some(a)) => {
                        Ground::fall_line(d, a).map_err(|e| problem("fall_angle", e.to_string()))?
                    }
                    _ => return Err(problem(
                        "kind",
                        "a plane is given by grade and cross, or by fall_direction and fall_angle",
                    )),
                };
            rough_on(plane, g)?
        }
        Kind::Grid => {
            only(g, &["file", "roughness"])?;
            let file = g
                .file
                .as_ref()
                .ok_or_else(|| problem("file", "a grid needs its .asc file"))?;
            let at = path.parent().unwrap_or(Path::new(".")).join(file);
            let text = crate::read::read(&at, MAX_ASC_BYTES)
                .map_err(|e| problem("file", format!("{}: {}", at.display(), e.reason)))?;
            let grid = Ground::from_asc(&text)
                .map_err(|e| problem("file", format!("{}: {e}", at.display())))?;
            rough_on(grid, g)?
        }
        Kind::Rough => {
            only(g, &["class", "seed"])?;
            let letter = g
                .class
                .as_ref()
                .ok_or_else(|| problem("class", "rough ground needs its ISO 8608 class"))?;
            Ground::rough(class("class", letter)?, g.seed.unwrap_or(0))
        }
    };
    let mut world = World::on(ground);
    if let Some(ci) = g.cone_index {
        let soil = Soil { cone_index: ci };
        soil.check("ground.cone_index")
            .map_err(|p| (p.key, p.reason))?;
        world.soil = Some(soil);
    }
    Ok(world)
}

fn rough_on(ground: Ground, g: &GroundSection) -> Result<Ground, Problem> {
    Ok(match &g.roughness {
        None => ground,
        Some(r) => ground.with_roughness(class("roughness.class", &r.class)?, r.seed),
    })
}
