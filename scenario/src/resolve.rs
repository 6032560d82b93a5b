//! From `[[unit]]` tables to checked units: presets (the docs/model.md §7 machines),
//! overrides merged over them, names, kinds and the node role of each unit.

use super::error::UnitProblem;
use super::file::File;
use super::places::{one_line, Places};
use super::UnitEntry;
use dynamics::{presets, Placement, Steering, Unit, UnitModel, UnitSpec};
use proto::Role;
use std::collections::BTreeMap;

/// The node that runs a unit unless the file names one (`node = …`): the tractor-node
/// for the leader, the seeder-node for a unit with a draft (an implement), the
/// hopper-node for any other trailer.
pub fn default_role(model: &UnitModel) -> Role {
    if model.is_leader() {
        Role::Tractor
    } else if model.draft().is_some() {
        Role::Seeder
    } else {
        Role::Hopper
    }
}

/// The default name of the unit at `index`: tractor, hopper, seeder, seeder2, …
fn default_name(index: usize) -> String {
    match index {
        0 => "tractor".into(),
        1 => "hopper".into(),
        2 => "seeder".into(),
        i => format!("seeder{}", i - 1),
    }
}

/// A preset's parameter table and kind (docs/model.md §7).
fn preset(name: &str) -> Option<(&'static str, toml::Table)> {
    let spec = presets::spec(name)?;
    let mut table = toml::Value::try_from(&spec).ok()?.as_table()?.clone();
    table.remove("kind");
    Some((spec.kind(), table))
}

/// The kind of the file's first unit as written (`kind`, or its preset's), if any.
pub(super) fn leader_kind(file: &File) -> Option<String> {
    let first = file.unit.first()?;
    match (first.get("kind"), first.get("preset")) {
        (Some(toml::Value::String(k)), _) => Some(k.clone()),
        (None, Some(toml::Value::String(p))) => presets::spec(p).map(|s| s.kind().to_string()),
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

/// One `[[unit]]` table being resolved: its place, and its name once known.
struct At {
    index: usize,
    name: Option<String>,
}

impl At {
    fn problem(&self, key: impl Into<String>, reason: impl Into<String>) -> UnitProblem {
        UnitProblem {
            index: self.index,
            name: self.name.clone(),
            key: key.into(),
            reason: reason.into(),
        }
    }

    /// A string value taken out of the table.
    fn take_str(&self, raw: &mut toml::Table, k: &str) -> Result<Option<String>, UnitProblem> {
        match raw.remove(k) {
            None => Ok(None),
            Some(toml::Value::String(s)) => Ok(Some(s)),
            Some(v) => Err(self.problem(k, format!("must be a string, not {v}"))),
        }
    }

    /// The unit's description from its merged parameters (preset and file). They are
    /// read from TOML text of their own so that an error has a span there, which names
    /// the key (`mass`, `front_tyre.radius`) that the file's places then locate.
    fn spec(&self, kind: &str, params: &toml::Table) -> Result<UnitSpec, UnitProblem> {
        let text = toml::to_string(params).map_err(|e| self.problem("", e.to_string()))?;
        UnitSpec::deserialize_kind(kind, toml::Deserializer::new(&text)).map_err(|e| {
            let key = Places::new(String::new(), &text).toml_key(&e);
            self.problem(key, one_line(e.message()))
        })
    }
}

/// The units of a file, in train order, checked, each with its description.
pub(super) fn resolve_units(
    file: &File,
    steering: &Steering,
    set_speed: f64,
) -> Result<Vec<(UnitEntry, UnitSpec)>, UnitProblem> {
    if file.unit.is_empty() {
        return Err(UnitProblem {
            index: 0,
            name: None,
            key: String::new(),
            reason: "a train needs at least a tractor".into(),
        });
    }
    let mut out: Vec<(UnitEntry, UnitSpec)> = Vec::new();
    let mut hitch_height: Option<f64> = None;
    for (index, raw) in file.unit.iter().enumerate() {
        let mut at = At { index, name: None };
        let mut raw = raw.clone();
        let kind = at.take_str(&mut raw, "kind")?;
        let preset_name = at.take_str(&mut raw, "preset")?;
        let name = at
            .take_str(&mut raw, "name")?
            .unwrap_or_else(|| default_name(index));
        if let Some(why) = crate::name::problem(&name) {
            return Err(at.problem("name", why));
        }
        at.name = Some(name.clone());
        let role = at.take_str(&mut raw, "node")?;
        let sources = match raw.remove("source") {
            None => BTreeMap::new(),
            Some(v) => v
                .try_into::<BTreeMap<String, String>>()
                .map_err(|e| at.problem("source", e.to_string()))?,
        };
        let kinds = UnitSpec::KINDS.join(" or ");
        if let Some(k) = kind.as_deref().filter(|k| !UnitSpec::KINDS.contains(k)) {
            return Err(at.problem("kind", format!("unknown kind `{k}` ({kinds})")));
        }
        let mut kind = kind;
        let mut params = toml::Table::new();
        if let Some(p) = &preset_name {
            let (pkind, table) = preset(p).ok_or_else(|| {
                at.problem(
                    "preset",
                    format!(
                        "unknown preset `{p}` (known: {})",
                        presets::NAMES.join(", ")
                    ),
                )
            })?;
            if kind.as_deref().is_some_and(|k| k != pkind) {
                return Err(at.problem("kind", format!("preset `{p}` is a {pkind}")));
            }
            kind = Some(pkind.to_string());
            params = table;
        }
        merge(&mut params, raw);
        let kind = kind.ok_or_else(|| at.problem("kind", format!("missing: {kinds}")))?;
        for key in sources.keys() {
            if !has_key(&params, key) {
                return Err(at.problem(format!("source.{key}"), "names no parameter of this unit"));
            }
        }
        let spec = at.spec(&kind, &params)?;
        if spec.leads() != (index == 0) {
            return Err(at.problem(
                "kind",
                if index == 0 {
                    format!(
                        "the first unit must lead the train, not be a `{}`",
                        spec.kind()
                    )
                } else {
                    format!("only the first unit may be a `{}`", spec.kind())
                },
            ));
        }
        let model = spec
            .build(&Placement {
                index,
                steering,
                set_speed,
                front_hitch_height: hitch_height,
            })
            .map_err(|e| at.problem(e.key, e.reason))?;
        let rear_height = spec.rear_hitch_height();
        model.validate().map_err(|e| at.problem(e.key, e.reason))?;
        let role = match role {
            None => default_role(&model),
            Some(r) => Role::parse(&r).ok_or_else(|| {
                at.problem(
                    "node",
                    format!("unknown node `{r}` (tractor, hopper or seeder)"),
                )
            })?,
        };
        if (index == 0) != (role == Role::Tractor) {
            return Err(at.problem("node", "the tractor-node runs the first unit and only it"));
        }
        if out.iter().any(|(u, _)| u.name == name) {
            return Err(at.problem("name", format!("two units are named `{name}`")));
        }
        hitch_height = rear_height;
        out.push((
            UnitEntry {
                name,
                role,
                model,
                sources,
            },
            spec,
        ));
    }
    Ok(out)
}
