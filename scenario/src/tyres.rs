//! The `[tyres]` section: how the wheels meet the ground (docs/model.md §12). Absent, or
//! `contact = "rolling"`, every wheel rolls without slip. `contact = "slip"` gives every
//! tyre a law, set for the whole train and overridden per unit (`[tyres.unit.<name>]`)
//! and per axle of a two-axle unit (`[tyres.unit.<name>.front]`, `.rear`).

use dynamics::tyre::{LinearTyre, MagicCurve, MagicFormula, SlipTyre, TyreLaw, TyreSize};
use dynamics::{Unit, UnitModel, Wheel};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// What is wrong, as (key, reason).
pub type Problem = (String, String);

/// How the wheels meet the ground.
#[derive(Debug, Default, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Contact {
    /// Rolling without slip: the paper's constraints, exactly (the default).
    #[default]
    Rolling,
    /// Tyres that slip, by their laws.
    Slip,
}

/// The tyre laws a scenario names.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Law {
    /// Linear stiffnesses saturated on the friction ellipse.
    Linear,
    /// Pacejka's Magic Formula with combined slip.
    Magic,
}

/// One Magic Formula curve as written: B, C, μ (D = μ N), E.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Curve {
    pub b: f64,
    pub c: f64,
    pub mu: f64,
    #[serde(default)]
    pub e: f64,
}

/// A tyre's size for traction on soil [m].
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Size {
    pub width: f64,
    pub diameter: f64,
    pub section_height: f64,
}

/// The settings of one level: the whole train (with `contact` and `unit`), a unit (with
/// `front` and `rear`), or an axle. A key left out takes the level's above.
#[derive(Debug, Default, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Settings {
    pub contact: Option<Contact>,
    pub law: Option<Law>,
    /// Relaxation length σ [m] of both slips (0: no lag).
    pub relaxation_length: Option<f64>,
    /// Linear: C_α [N/rad], C_κ [N], and μ for both directions or μ_x, μ_y.
    pub cornering_stiffness: Option<f64>,
    pub longitudinal_stiffness: Option<f64>,
    pub mu: Option<f64>,
    pub mu_x: Option<f64>,
    pub mu_y: Option<f64>,
    /// Magic Formula: the curve along the heading (in κ) and across it (in α).
    pub x: Option<Curve>,
    pub y: Option<Curve>,
    /// The tyre's size, for a driven wheel on soil (`ground.cone_index`).
    pub size: Option<Size>,
    /// Per unit, by its name (the whole train's level only).
    pub unit: Option<BTreeMap<String, Settings>>,
    /// Per axle of a unit with two (a unit's level only).
    pub front: Option<Box<Settings>>,
    pub rear: Option<Box<Settings>>,
    /// Where each value of this level comes from, by key ("(a)" for assumed).
    pub source: Option<BTreeMap<String, String>>,
}

fn problem(key: &str, reason: impl Into<String>) -> Problem {
    (key.to_string(), reason.into())
}

impl Settings {
    /// These settings over `below`: each key given here wins (μ for both directions and
    /// μ_x, μ_y each replace the other).
    fn over(&self, below: &Settings) -> Settings {
        let below = &Settings {
            mu: below
                .mu
                .filter(|_| self.mu_x.is_none() && self.mu_y.is_none()),
            mu_x: below.mu_x.filter(|_| self.mu.is_none()),
            mu_y: below.mu_y.filter(|_| self.mu.is_none()),
            ..below.clone()
        };
        Settings {
            contact: None,
            law: self.law.or(below.law),
            relaxation_length: self.relaxation_length.or(below.relaxation_length),
            cornering_stiffness: self.cornering_stiffness.or(below.cornering_stiffness),
            longitudinal_stiffness: self.longitudinal_stiffness.or(below.longitudinal_stiffness),
            mu: self.mu.or(below.mu),
            mu_x: self.mu_x.or(below.mu_x),
            mu_y: self.mu_y.or(below.mu_y),
            x: self.x.or(below.x),
            y: self.y.or(below.y),
            size: self.size.or(below.size),
            unit: None,
            front: None,
            rear: None,
            source: None,
        }
    }

    /// The values of a tyre this level may give, by key, and whether it gives each: the
    /// law's own (the linear law's first, then the Magic Formula's two curves), then the
    /// law, the relaxation length and the size.
    fn given(&self) -> [(&'static str, bool); 10] {
        [
            ("cornering_stiffness", self.cornering_stiffness.is_some()),
            (
                "longitudinal_stiffness",
                self.longitudinal_stiffness.is_some(),
            ),
            ("mu", self.mu.is_some()),
            ("mu_x", self.mu_x.is_some()),
            ("mu_y", self.mu_y.is_some()),
            ("x", self.x.is_some()),
            ("y", self.y.is_some()),
            ("law", self.law.is_some()),
            ("relaxation_length", self.relaxation_length.is_some()),
            ("size", self.size.is_some()),
        ]
    }

    /// Each key of `source` names a value given at this level.
    fn sourced(&self, at: &str) -> Result<(), Problem> {
        let given = self.given();
        for key in self.source.iter().flat_map(|s| s.keys()) {
            if !given.iter().any(|(k, set)| k == key && *set) {
                return Err(problem(
                    &format!("{at}.source.{key}"),
                    "names no value given in this table",
                ));
            }
        }
        Ok(())
    }

    /// The keys of a level that another level owns, given here: an error at `at`.
    fn misplaced(&self, at: &str, top: bool, unit: bool) -> Result<(), Problem> {
        let given = [
            ("contact", self.contact.is_some(), top),
            ("unit", self.unit.is_some(), top),
            ("front", self.front.is_some(), unit),
            ("rear", self.rear.is_some(), unit),
        ];
        match given.iter().find(|(_, set, ok)| *set && !ok) {
            Some((k, _, _)) => Err(problem(
                &format!("{at}.{k}"),
                match *k {
                    "contact" | "unit" => "belongs to [tyres] itself",
                    _ => "belongs to a unit's table, [tyres.unit.<name>]",
                },
            )),
            None => Ok(()),
        }
    }

    /// The tyre these settings describe, its keys named under `at`.
    fn tyre(&self, at: &str) -> Result<SlipTyre, Problem> {
        let missing = |k: &str, why: &str| problem(&format!("{at}.{k}"), format!("missing: {why}"));
        let law = self.law.ok_or_else(|| {
            missing(
                "law",
                "a tyre that slips needs its law, \"linear\" or \"magic\"",
            )
        })?;
        let given = self.given();
        let (foreign, name) = match law {
            Law::Linear => (&given[5..7], "linear"),
            Law::Magic => (&given[..5], "magic"),
        };
        if let Some((k, _)) = foreign.iter().find(|(_, set)| *set) {
            return Err(problem(
                &format!("{at}.{k}"),
                format!("not a key of law = \"{name}\""),
            ));
        }
        let law = match law {
            Law::Linear => {
                let need = |v: Option<f64>, k: &str| {
                    v.ok_or_else(|| missing(k, "law = \"linear\" needs it"))
                };
                let (mu_x, mu_y) = match (self.mu, self.mu_x, self.mu_y) {
                    (Some(m), None, None) => (m, m),
                    (None, Some(x), Some(y)) => (x, y),
                    (Some(_), _, _) => {
                        return Err(problem(
                            &format!("{at}.mu"),
                            "give mu, or mu_x and mu_y, not both",
                        ))
                    }
                    _ => {
                        return Err(missing(
                            "mu",
                            "law = \"linear\" needs mu (or mu_x and mu_y)",
                        ))
                    }
                };
                TyreLaw::Linear(LinearTyre {
                    longitudinal_stiffness: need(
                        self.longitudinal_stiffness,
                        "longitudinal_stiffness",
                    )?,
                    cornering_stiffness: need(self.cornering_stiffness, "cornering_stiffness")?,
                    mu_x,
                    mu_y,
                })
            }
            Law::Magic => {
                let curve = |c: Option<Curve>, k: &str| {
                    c.map(|c| MagicCurve {
                        b: c.b,
                        c: c.c,
                        mu: c.mu,
                        e: c.e,
                    })
                    .ok_or_else(|| missing(k, "law = \"magic\" needs both curves, x and y"))
                };
                TyreLaw::Magic(MagicFormula {
                    x: curve(self.x, "x")?,
                    y: curve(self.y, "y")?,
                })
            }
        };
        let tyre = SlipTyre {
            law,
            relaxation_length: self.relaxation_length.ok_or_else(|| {
                missing(
                    "relaxation_length",
                    "a tyre that slips needs its relaxation length [m]",
                )
            })?,
            size: self.size.map(|s| TyreSize {
                width: s.width,
                diameter: s.diameter,
                section_height: s.section_height,
            }),
        };
        tyre.check(at).map_err(|p| {
            // μ given once for both directions is named as written.
            let both = [format!("{at}.mu_x"), format!("{at}.mu_y")];
            let key = match self.mu {
                Some(_) if both.contains(&p.key) => format!("{at}.mu"),
                _ => p.key,
            };
            (key, p.reason)
        })?;
        Ok(tyre)
    }
}

/// Which axle of its unit a wheel is on: `Some(true)` the front, `Some(false)` the rear,
/// `None` for a unit with one axle line (its wheels' centres all at one x).
fn axle(unit: &UnitModel, wheel: &Wheel) -> Option<bool> {
    let xs = unit.chassis().wheels.iter().map(|w| w.centre.x);
    let (lo, hi) = xs.fold((f64::MAX, f64::MIN), |(lo, hi), x| (lo.min(x), hi.max(x)));
    (hi - lo > 1e-2).then(|| wheel.centre.x > 0.5 * (lo + hi))
}

/// Each unit `(name, model)` with its tyres as `[tyres]` sets them; `soil` whether the
/// field has a cone index (its driven wheels then need their size).
pub fn apply(
    section: &Settings,
    units: &mut [(&str, &mut UnitModel)],
    soil: bool,
) -> Result<(), Problem> {
    section.misplaced("tyres", true, false)?;
    section.sourced("tyres")?;
    let per_unit = section.unit.clone().unwrap_or_default();
    if let Some(name) = per_unit.keys().find(|n| !units.iter().any(|(u, _)| u == n)) {
        return Err(problem(
            &format!("tyres.unit.{name}"),
            format!("no unit of the train is named {name:?}"),
        ));
    }
    if section.contact.unwrap_or_default() == Contact::Rolling {
        let given = section.law.is_some() || !per_unit.is_empty();
        if given || soil {
            return Err(problem(
                if soil {
                    "ground.cone_index"
                } else {
                    "tyres.contact"
                },
                "tyre laws and soil act on tyres that slip: give [tyres] contact = \"slip\"",
            ));
        }
        return Ok(());
    }
    for (name, model) in units.iter_mut() {
        let own = per_unit.get(*name).cloned().unwrap_or_default();
        let at = format!("tyres.unit.{name}");
        own.misplaced(&at, false, true)?;
        own.sourced(&at)?;
        for (axle, s) in [("front", &own.front), ("rear", &own.rear)] {
            if let Some(s) = s {
                let at = format!("{at}.{axle}");
                s.misplaced(&at, false, false)?;
                s.sourced(&at)?;
            }
        }
        let base = own.over(section);
        let mut tyres = Vec::new();
        for wheel in &model.chassis().wheels {
            let (settings, key) = match (axle(model, wheel), &own.front, &own.rear) {
                (None, Some(_), _) | (None, _, Some(_)) => {
                    return Err(problem(
                        &format!(
                            "{at}.{}",
                            if own.front.is_some() { "front" } else { "rear" }
                        ),
                        "this unit has one axle: set its tyres in its own table",
                    ))
                }
                (Some(true), Some(f), _) => (f.over(&base), format!("{at}.front")),
                (Some(false), _, Some(r)) => (r.over(&base), format!("{at}.rear")),
                _ => (
                    base.clone(),
                    if per_unit.contains_key(*name) {
                        at.clone()
                    } else {
                        "tyres".into()
                    },
                ),
            };
            let tyre = settings.tyre(&key)?;
            if soil && wheel.driven && tyre.size.is_none() {
                return Err(problem(
                    &format!("{key}.size"),
                    format!(
                        "missing: wheel {} is driven on soil (ground.cone_index), and ASABE D497 needs its tyre's size",
                        wheel.name
                    ),
                ));
            }
            tyres.push(tyre);
        }
        let mut next = tyres.into_iter();
        **model = model.clone().with_tyres(|_| next.next());
    }
    Ok(())
}
