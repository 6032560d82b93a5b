//! Scenario files (TOML): the train, the steering law, the start, the schedule and the
//! outputs. Every value is checked on reading; an error names the file, the key and
//! the reason.

use dynamics::Start;
use dynamics::Steering;
use dynamics::{presets, TractorSpec, TrailerSpec};
use dynamics::{ForceSwitches, Schedule, UnitModel};
use dynamics::{Method, Tolerance};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// A scenario error: which file, which key, what is wrong.
#[derive(Debug, thiserror::Error)]
#[error("{file}: {key}: {reason}")]
pub struct ScenarioError {
    pub file: String,
    pub key: String,
    pub reason: String,
}

/// The top level of a scenario file, as written.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
struct File {
    name: Option<String>,
    description: Option<String>,
    run: RunSection,
    start: StartSection,
    steering: SteeringSection,
    #[serde(default)]
    forces: ForceSwitches,
    #[serde(default)]
    output: OutputSection,
    unit: Vec<toml::Table>,
}

#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
struct RunSection {
    duration: f64,
    step: f64,
    integrator: Method,
    output_interval: Option<f64>,
    rtol: Option<f64>,
    atol: Option<f64>,
    max_step: Option<f64>,
}

#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
struct StartSection {
    #[serde(default)]
    x: f64,
    #[serde(default)]
    y: f64,
    #[serde(default)]
    heading: f64,
    speed: f64,
    set_speed: Option<f64>,
    #[serde(default = "yes")]
    equilibrium: bool,
}

fn yes() -> bool {
    true
}

/// The steering law as written: `law = "constant" | "harmonic" | "table"`.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(tag = "law", rename_all = "kebab-case", deny_unknown_fields)]
enum SteeringSection {
    /// ψ = angle [rad].
    Constant { angle: f64 },
    /// ψ = offset + amplitude · sin(omega · t + phase) [rad, rad/s].
    Harmonic {
        amplitude: f64,
        omega: f64,
        #[serde(default)]
        phase: f64,
        #[serde(default)]
        offset: f64,
    },
    /// Piecewise-linear through `points = [[t, ψ], …]` [s, rad].
    Table { points: Vec<[f64; 2]> },
}

impl From<SteeringSection> for Steering {
    fn from(s: SteeringSection) -> Steering {
        match s {
            SteeringSection::Constant { angle } => Steering::Constant { angle },
            SteeringSection::Harmonic {
                amplitude,
                omega,
                phase,
                offset,
            } => Steering::Harmonic {
                amplitude,
                omega,
                phase,
                offset,
            },
            SteeringSection::Table { points } => Steering::Table { points },
        }
    }
}

/// Output options.
#[derive(Debug, Clone, Deserialize, Serialize, Default)]
#[serde(deny_unknown_fields)]
pub struct OutputSection {
    /// Start of the steady part analysed in summary.json [s]; half the duration by default.
    pub steady_from: Option<f64>,
}

/// One unit of the train, resolved.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct UnitEntry {
    /// Name used in outputs and on the wire ("tractor", "hopper", "seeder", …).
    pub name: String,
    /// Which node binary runs it: "tractor", "hopper" or "seeder".
    pub role: String,
    pub model: UnitModel,
    /// Source of each parameter, by key.
    pub sources: BTreeMap<String, String>,
}

/// A checked scenario.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Scenario {
    pub name: String,
    pub description: String,
    pub path: PathBuf,
    pub units: Vec<UnitEntry>,
    pub forces: ForceSwitches,
    pub start: Start,
    pub schedule: Schedule,
    pub steady_from: f64,
    /// The file as read, kept with the outputs.
    pub text: String,
}

impl Scenario {
    /// Read and check a scenario file.
    pub fn load(path: &Path) -> Result<Scenario, ScenarioError> {
        let text = std::fs::read_to_string(path).map_err(|e| ScenarioError {
            file: path.display().to_string(),
            key: "-".into(),
            reason: format!("cannot read: {e}"),
        })?;
        Self::parse(&text, path)
    }

    /// Check a scenario given as text; `path` names it in errors.
    pub fn parse(text: &str, path: &Path) -> Result<Scenario, ScenarioError> {
        let file_name = path.display().to_string();
        let err = |key: &str, reason: String| ScenarioError {
            file: file_name.clone(),
            key: key.to_string(),
            reason,
        };
        let file: File = toml::from_str(text).map_err(|e| {
            let key = e.message().split('`').nth(1).unwrap_or("-").to_string();
            let line = e
                .span()
                .map(|s| format!(" (line {})", text[..s.start].lines().count().max(1)))
                .unwrap_or_default();
            err(&key, format!("{}{line}", e.message().trim()))
        })?;
        let steering: Steering = file.steering.clone().into();
        steering.validate().map_err(|r| err("steering", r))?;
        let run = &file.run;
        let schedule = Schedule {
            method: run.integrator,
            duration: run.duration,
            step: run.step,
            output_interval: run.output_interval.unwrap_or(run.step),
            tolerance: Tolerance {
                rtol: run.rtol.unwrap_or(Tolerance::default().rtol),
                atol: run.atol.unwrap_or(Tolerance::default().atol),
            },
            max_step: run.max_step.unwrap_or(0.05),
        };
        schedule
            .validate()
            .map_err(|(k, r)| err(&format!("run.{k}"), r))?;
        let s = &file.start;
        for (k, v) in [
            ("start.x", s.x),
            ("start.y", s.y),
            ("start.heading", s.heading),
        ] {
            if !v.is_finite() {
                return Err(err(k, format!("{v} is not a finite number")));
            }
        }
        if !(s.speed.is_finite() && s.speed >= 0.0) {
            return Err(err(
                "start.speed",
                format!("{} must be a finite speed ≥ 0 m/s", s.speed),
            ));
        }
        let set_speed = s.set_speed.unwrap_or(s.speed);
        if !(set_speed.is_finite() && set_speed >= 0.0) {
            return Err(err(
                "start.set_speed",
                format!("{set_speed} must be a finite speed ≥ 0 m/s"),
            ));
        }
        let start = Start {
            x: s.x,
            y: s.y,
            heading: s.heading,
            speed: s.speed,
            equilibrium: s.equilibrium,
        };
        let units = resolve_units(&file, &steering, set_speed).map_err(|(k, r)| err(&k, r))?;
        let steady_from = file.output.steady_from.unwrap_or(0.5 * run.duration);
        if !(steady_from.is_finite() && (0.0..run.duration).contains(&steady_from)) {
            return Err(err(
                "output.steady_from",
                format!(
                    "{steady_from} s must lie within the run (0 to {} s)",
                    run.duration
                ),
            ));
        }
        let name = file.name.clone().unwrap_or_else(|| {
            path.file_stem()
                .map_or("scenario".into(), |s| s.to_string_lossy().into_owned())
        });
        Ok(Scenario {
            name,
            description: file.description.clone().unwrap_or_default(),
            path: path.to_path_buf(),
            units,
            forces: file.forces,
            start,
            schedule,
            steady_from,
            text: text.to_string(),
        })
    }

    /// The unit models in train order.
    pub fn models(&self) -> Vec<UnitModel> {
        self.units.iter().map(|u| u.model.clone()).collect()
    }
}

/// Preset parameter tables by name (MODEL.md §7).
fn preset(name: &str) -> Option<(&'static str, toml::Table)> {
    let table = |v: toml::Value| v.as_table().cloned().expect("preset is a table");
    match name {
        "jd-8345r" => Some((
            "tractor",
            table(toml::Value::try_from(presets::jd_8345r()).ok()?),
        )),
        "jd-1910" => Some((
            "trailer",
            table(toml::Value::try_from(presets::jd_1910()).ok()?),
        )),
        "jd-1840" => Some((
            "trailer",
            table(toml::Value::try_from(presets::jd_1840()).ok()?),
        )),
        _ => None,
    }
}

/// Overlay `over` on `base`, table by table.
fn merge(base: &mut toml::Table, over: toml::Table) {
    for (k, v) in over {
        match (base.get_mut(&k), v) {
            (Some(toml::Value::Table(b)), toml::Value::Table(o)) => merge(b, o),
            (_, v) => {
                base.insert(k, v);
            }
        }
    }
}

/// Whether a dotted key names a value in the table.
fn has_key(t: &toml::Table, key: &str) -> bool {
    let mut parts = key.splitn(2, '.');
    let head = parts.next().unwrap_or_default();
    match (t.get(head), parts.next()) {
        (Some(_), None) => true,
        (Some(toml::Value::Table(sub)), Some(rest)) => has_key(sub, rest),
        _ => false,
    }
}

fn resolve_units(
    file: &File,
    steering: &Steering,
    set_speed: f64,
) -> Result<Vec<UnitEntry>, (String, String)> {
    if file.unit.is_empty() {
        return Err(("unit".into(), "a train needs at least a tractor".into()));
    }
    let mut out = Vec::new();
    let mut hitch_height: Option<f64> = None;
    for (i, raw) in file.unit.iter().enumerate() {
        let mut raw = raw.clone();
        let take_str =
            |raw: &mut toml::Table, k: &str| -> Result<Option<String>, (String, String)> {
                match raw.remove(k) {
                    None => Ok(None),
                    Some(toml::Value::String(s)) => Ok(Some(s)),
                    Some(v) => Err((
                        format!("unit[{i}].{k}"),
                        format!("must be a string, not {v}"),
                    )),
                }
            };
        let kind = take_str(&mut raw, "kind")?;
        let preset_name = take_str(&mut raw, "preset")?;
        let name = take_str(&mut raw, "name")?;
        let role = take_str(&mut raw, "node")?;
        let sources = match raw.remove("source") {
            None => BTreeMap::new(),
            Some(v) => v
                .try_into::<BTreeMap<String, String>>()
                .map_err(|e| (format!("unit[{i}].source"), e.to_string()))?,
        };
        let mut params = toml::Table::new();
        let mut kind = kind;
        if let Some(p) = &preset_name {
            let (pkind, table) = preset(p).ok_or_else(|| {
                (
                    format!("unit[{i}].preset"),
                    format!("unknown preset `{p}` (known: jd-8345r, jd-1910, jd-1840)"),
                )
            })?;
            if kind.as_deref().is_some_and(|k| k != pkind) {
                return Err((
                    format!("unit[{i}].kind"),
                    format!("preset `{p}` is a {pkind}"),
                ));
            }
            kind = Some(pkind.to_string());
            params = table;
        }
        merge(&mut params, raw);
        let kind = kind.ok_or_else(|| {
            (
                format!("unit[{i}].kind"),
                "missing: `tractor` or `trailer`".into(),
            )
        })?;
        let name = name.unwrap_or_else(|| match (i, kind.as_str()) {
            (0, _) => "tractor".into(),
            (1, _) => "hopper".into(),
            _ => format!(
                "seeder{}",
                if i == 2 {
                    String::new()
                } else {
                    (i - 1).to_string()
                }
            ),
        });
        let at = format!("unit[{i}] ({name})");
        for key in sources.keys() {
            if !has_key(&params, key) {
                return Err((
                    format!("{at}.source.{key}"),
                    "names no parameter of this unit".into(),
                ));
            }
        }
        let de = |e: toml::de::Error| {
            let key = e.message().split('`').nth(1).unwrap_or("-").to_string();
            (format!("{at}.{key}"), e.message().trim().to_string())
        };
        let (model, role_default, rear_height) = match (i, kind.as_str()) {
            (0, "tractor") => {
                let spec: TractorSpec = toml::Value::Table(params).try_into().map_err(de)?;
                let h = spec.hitch_height;
                (spec.build(steering.clone(), set_speed), "tractor", Some(h))
            }
            (0, k) => {
                return Err((
                    format!("{at}.kind"),
                    format!("the first unit must be a tractor, not `{k}`"),
                ))
            }
            (_, "trailer") => {
                let spec: TrailerSpec = toml::Value::Table(params).try_into().map_err(de)?;
                let front = hitch_height
                    .ok_or_else(|| (at.clone(), "the unit ahead has no rear hitch".into()))?;
                let role = if spec.draft.is_some() {
                    "seeder"
                } else {
                    "hopper"
                };
                let rear = spec.rear_hitch_height;
                if spec.rear_hitch_behind_axle.is_some() != rear.is_some() {
                    return Err((
                        format!("{at}.rear_hitch_height"),
                        "rear_hitch_behind_axle and rear_hitch_height go together".into(),
                    ));
                }
                (spec.build(front, i), role, rear)
            }
            (_, "tractor") => {
                return Err((
                    format!("{at}.kind"),
                    "only the first unit may be a tractor".into(),
                ))
            }
            (_, k) => {
                return Err((
                    format!("{at}.kind"),
                    format!("unknown kind `{k}` (tractor or trailer)"),
                ))
            }
        };
        model
            .validate()
            .map_err(|e| (format!("{at}.{}", e.key), e.reason))?;
        let role = role.unwrap_or_else(|| role_default.to_string());
        if !matches!(role.as_str(), "tractor" | "hopper" | "seeder") {
            return Err((
                format!("{at}.node"),
                format!("unknown node `{role}` (tractor, hopper or seeder)"),
            ));
        }
        if (i == 0) != (role == "tractor") {
            return Err((
                format!("{at}.node"),
                "the tractor-node runs the first unit and only it".into(),
            ));
        }
        if out.iter().any(|u: &UnitEntry| u.name == name) {
            return Err((
                format!("{at}.name"),
                format!("two units are named `{name}`"),
            ));
        }
        hitch_height = rear_height;
        out.push(UnitEntry {
            name,
            role,
            model,
            sources,
        });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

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

    fn error_of(text: &str) -> ScenarioError {
        parse(text).expect_err("must be rejected")
    }

    #[test]
    fn bad_input_names_file_key_and_reason() {
        let e = error_of(&BASE.replace(
            "[[unit]]\npreset = \"jd-1910\"",
            "[[unit]]\npreset = \"jd-1910\"\nmass = -5.0",
        ));
        assert_eq!(e.file, "test.toml");
        assert!(e.key.contains("hopper") && e.key.ends_with("mass"), "{e}");
        assert!(e.reason.contains("positive"), "{e}");

        let e = error_of(&BASE.replace(
            "[[unit]]\npreset = \"jd-1840\"",
            "[[unit]]\npreset = \"jd-1840\"\nmas = 5.0",
        ));
        assert!(
            e.key.ends_with("mas") && e.reason.contains("unknown field"),
            "{e}"
        );

        let e = error_of(&BASE.replace("duration = 1.0", "duration = nan"));
        assert_eq!(e.key, "run.duration", "{e}");

        let e = error_of(&BASE.replace("angle = 0.0", "angle = 1.2"));
        assert_eq!(e.key, "steering", "{e}");
        assert!(e.reason.contains("60"), "{e}");

        let e = error_of(&BASE.replace("speed = 3.0", "speed = 3.0\ncolour = 1"));
        assert!(
            e.key == "colour" && e.reason.contains("unknown field"),
            "{e}"
        );

        let e = error_of(&BASE.replace(
            "[[unit]]\npreset = \"jd-1840\"",
            "[[unit]]\npreset = \"jd-1840\"\nhitch_to_axle = 0.0",
        ));
        assert!(e.reason.contains("axle sits at the hitch"), "{e}");

        let e = error_of(&BASE.replace(
            "[[unit]]\npreset = \"jd-1840\"",
            "[[unit]]\nkind = \"trailer\"\nmass = 100.0",
        ));
        assert!(e.reason.contains("missing field"), "{e}");

        let e = error_of(&BASE.replace("step = 0.01", "step = 0.03"));
        assert_eq!(e.key, "run.duration", "{e}");

        let e = error_of(&BASE.replace(
            "[[unit]]\npreset = \"jd-1840\"",
            "[[unit]]\npreset = \"jd-1840\"\nsource.colour = \"x\"",
        ));
        assert!(e.key.ends_with("source.colour"), "{e}");
    }
}

#[cfg(test)]
mod shipped {
    use super::*;

    /// The shipped scenarios read, and their trains are the MODEL.md §7 machines.
    #[test]
    fn shipped_scenarios_use_the_default_machines() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios");
        for name in ["straight", "constant-steer", "harmonic-steer"] {
            let s = Scenario::load(&dir.join(format!("{name}.toml"))).unwrap();
            let steering = match &s.units[0].model {
                UnitModel::Tractor(t) => t.steering.clone(),
                _ => unreachable!(),
            };
            assert_eq!(s.models(), presets::paper_train(steering, 3.0, 0), "{name}");
            assert!(s.units.iter().all(|u| !u.sources.is_empty()));
        }
    }
}
