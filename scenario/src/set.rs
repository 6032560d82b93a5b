//! Setting one number of a scenario by its key, the way sweep files and the Python
//! package name parameters: `unit.<name or index>.<key>[.<key>…]` or
//! `<section>.<key>[.<key>…]`. The text is edited in place (its comments and layout
//! kept), and the key must hold a number already, so that a typo is an error, not a
//! parameter that silently does nothing.

use toml_edit::{DocumentMut, Item, Value};

/// Set the number at `key` in a scenario document to `x`.
pub fn set_number(doc: &mut DocumentMut, key: &str, x: f64) -> Result<(), String> {
    // Found first without changing anything (toml_edit's mutable indexing inserts what it
    // does not find), then changed.
    let path = locate(doc, key)?;
    let (first, rest) = path.split_first().ok_or("an empty key")?;
    let mut here = doc.get_mut(first.as_key()).ok_or("vanished")?;
    for step in rest {
        here = match step {
            Step::Key(k) => here.get_mut(k.as_str()),
            Step::Index(i) => here.get_mut(*i),
        }
        .ok_or("vanished")?;
    }
    match here {
        Item::Value(v @ (Value::Float(_) | Value::Integer(_))) => {
            let decor = v.decor().clone();
            *v = Value::from(x);
            *v.decor_mut() = decor;
            Ok(())
        }
        other => Err(format!(
            "{key} is {} in the base scenario, not a number",
            type_name(other)
        )),
    }
}

/// One step from a table to what it holds.
enum Step {
    Key(String),
    Index(usize),
}

impl Step {
    fn as_key(&self) -> &str {
        match self {
            Step::Key(k) => k,
            Step::Index(_) => "",
        }
    }
}

/// The steps to `key` in `doc`, each one there, or what is missing.
fn locate(doc: &DocumentMut, key: &str) -> Result<Vec<Step>, String> {
    let mut parts = key.split('.');
    let first = parts.next().unwrap_or_default();
    let mut steps = vec![Step::Key(first.to_string())];
    let mut here: &Item = if first == "unit" {
        let which = parts
            .next()
            .ok_or("unit.<name or index>.<key> names no unit")?;
        let units = doc
            .get("unit")
            .filter(|u| u.is_array_of_tables() || u.is_array())
            .ok_or("the base scenario has no [[unit]]")?;
        let i = match which.parse::<usize>() {
            Ok(i) => i,
            Err(_) => (0..count(units))
                .position(|i| {
                    let name = units.get(i).and_then(|u| u.get("name"));
                    name.and_then(Item::as_str) == Some(which)
                })
                .ok_or(format!("no unit named {which:?} in the base scenario"))?,
        };
        steps.push(Step::Index(i));
        units
            .get(i)
            .ok_or(format!("no unit {i} in the base scenario"))?
    } else {
        doc.get(first)
            .ok_or(format!("no [{first}] in the base scenario"))?
    };
    for p in parts {
        here = here
            .get(p)
            .filter(|i| !i.is_none())
            .ok_or(format!("no key {p:?} at {key} in the base scenario"))?;
        steps.push(Step::Key(p.to_string()));
    }
    Ok(steps)
}

/// The number of units in `[[unit]]` or `unit = [...]`.
fn count(units: &Item) -> usize {
    match units {
        Item::ArrayOfTables(a) => a.len(),
        Item::Value(Value::Array(a)) => a.len(),
        _ => 0,
    }
}

/// What a value is, as TOML names it.
fn type_name(item: &Item) -> &'static str {
    match item {
        Item::None => "nothing",
        Item::Table(_) | Item::Value(Value::InlineTable(_)) => "a table",
        Item::ArrayOfTables(_) | Item::Value(Value::Array(_)) => "an array",
        Item::Value(Value::String(_)) => "a string",
        Item::Value(Value::Boolean(_)) => "a boolean",
        Item::Value(Value::Datetime(_)) => "a date",
        Item::Value(Value::Float(_) | Value::Integer(_)) => "a number",
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_are_found_by_unit_name_or_index_and_typos_refused() {
        let text = "# the start\n[start]\nspeed = 3 # m/s\n[[unit]]\nname = \"hopper\"\nmass = 1.0\ntyre = { radius = 0.8 }\n";
        let mut doc: DocumentMut = text.parse().unwrap();
        set_number(&mut doc, "unit.hopper.mass", 2.0).unwrap();
        set_number(&mut doc, "unit.0.tyre.radius", 0.9).unwrap();
        set_number(&mut doc, "start.speed", 2.5).unwrap();
        let t: toml::Table = toml::from_str(&doc.to_string()).unwrap();
        assert_eq!(t["unit"][0]["mass"].as_float(), Some(2.0));
        assert_eq!(t["unit"][0]["tyre"]["radius"].as_float(), Some(0.9));
        assert_eq!(t["start"]["speed"].as_float(), Some(2.5));
        // Comments stay where they were.
        assert!(doc.to_string().contains("speed = 2.5 # m/s\n"), "{doc}");
        assert!(doc.to_string().starts_with("# the start\n"), "{doc}");
        let before = doc.to_string();
        let err = |k: &str| {
            let mut d = doc.clone();
            let e = set_number(&mut d, k, 1.0).unwrap_err();
            // A key refused changes nothing.
            assert_eq!(d.to_string(), before, "{k}");
            e
        };
        assert!(err("unit.seeder.mass").contains("seeder"));
        assert!(err("unit.7.mass").contains("no unit 7"));
        assert!(err("unit.hopper.mas").contains("\"mas\""));
        assert_eq!(
            err("unit.hopper.name"),
            "unit.hopper.name is a string in the base scenario, not a number"
        );
        assert!(err("run.step").contains("[run]"));
        assert!(err("unit").contains("names no unit"));
    }
}
