//! The time-series panels of the recording, derived once from the scenario: which
//! columns of the [`Columns`] table each shows, in which tab, how it is drawn.

use crate::scene::UnitGeom;
use dynamics::{Powers, SteerInput};
use run::{Col, Columns};

/// Where a plotted value comes from: columns of the [`Columns`] table.
pub(crate) enum Value {
    Column(Col),
    /// Total energy change E − E(0).
    EnergyChange(Col),
    /// A column divided by E(0) (the energy balance relative to the energy at the start).
    PerE0(Col),
    Sum(Vec<Col>),
    /// A column's opposite (the hitch force on the trailer, where the CSV has the force
    /// on the unit ahead).
    Opposite(Col),
    /// A wheel's steer angle.
    Steer {
        unit: usize,
        wheel: usize,
    },
}

/// One time series: an entity with one scalar per output row, the value times `scale`
/// (e.g. 1e-3 for kN from N).
pub(crate) struct Series {
    pub path: String,
    pub name: String,
    pub colour: [u8; 3],
    pub value: Value,
    pub scale: f64,
    pub stroke: Stroke,
}

/// How a series is drawn. Series of a panel that can lie on each other (a left and a
/// right wheel running straight, E − E(0) and Σ work) alternate between lines of two
/// widths and markers of two shapes, so that each shows where they coincide.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Stroke {
    /// A line this many UI points wide.
    Line(f32),
    /// A marker at every row.
    Points(rerun::components::MarkerShape),
}

impl Stroke {
    /// The stroke of the `k`-th series of a panel whose series may coincide.
    fn distinct(k: usize) -> Stroke {
        use rerun::components::MarkerShape;
        match k % 4 {
            0 => Stroke::Line(3.5),
            1 => Stroke::Points(MarkerShape::Circle),
            2 => Stroke::Line(1.0),
            _ => Stroke::Points(MarkerShape::Cross),
        }
    }
}

/// The tabs of plot panels, in order (each a grid; docs/viewer.md).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub(crate) enum Tab {
    /// The paper's Fig. 7 and the comparison with its values.
    Paper,
    /// The paper's Fig. 6, a panel per axle, and the steering input.
    Wheels,
    /// Body-frame velocities and yaw rates.
    Body,
    /// Each trailer's hitch force in its drawbar's frame.
    Hitches,
    /// Tyre loads.
    Tyres,
    /// Slip angles, traction and drift.
    Slip,
    /// The energy audit.
    Energy,
}

impl Tab {
    pub fn title(self) -> &'static str {
        match self {
            Tab::Paper => "Fig. 7, paper",
            Tab::Wheels => "Fig. 6, steering",
            Tab::Body => "Body frame",
            Tab::Hitches => "Hitches",
            Tab::Tyres => "Tyres",
            Tab::Slip => "Slip",
            Tab::Energy => "Energy",
        }
    }
}

/// A time-series panel of the layout.
pub(crate) struct Panel {
    pub title: String,
    pub origin: String,
    /// The tab it is shown in.
    pub tab: Tab,
    pub series: Vec<Series>,
    /// The smallest y-range shown [plotted unit]: values that vary by less draw flat.
    pub resolution: f64,
    /// Where its legend goes; `None` hides it (the series are named by the title or
    /// coloured as the units' bodies).
    pub legend: Option<Corner>,
}

/// A top corner of a plot, for its legend (above the data: [`Panel::y_range`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Corner {
    LeftTop,
    RightTop,
}

impl Panel {
    /// The y-range to show for data between `lo` and `hi`: at least the resolution
    /// wide, with a band on top for the legend (a sixth of the plot per entry, at most
    /// half of it) so that the legend covers no data.
    pub fn y_range(&self, lo: f64, hi: f64) -> (f64, f64) {
        let span = (hi - lo).max(self.resolution);
        let mid = 0.5 * (lo + hi);
        let band = match self.legend {
            Some(_) => (self.series.len() as f64 / 6.0).min(0.5),
            None => 0.0,
        };
        (
            mid - 0.5 * span,
            mid + 0.5 * span + span * band / (1.0 - band),
        )
    }

    /// The entity of the invisible points that hold the panel's y-range open: at least
    /// [`Panel::resolution`] wide, with room above the data for the legend.
    pub fn range_path(&self) -> String {
        format!("{}/range", self.origin.trim_start_matches('/'))
    }
}

/// A panel's series as (entity leaf, name, value).
type Entries = Vec<(String, String, Value)>;

/// How a panel is drawn: title, tab, resolution, legend, the scale of its values, and
/// whether its series may coincide (then drawn as [`Stroke::distinct`]).
struct Style {
    title: String,
    tab: Tab,
    resolution: f64,
    legend: Option<Corner>,
    scale: f64,
    distinct: bool,
}

impl Style {
    fn new(title: &str, tab: Tab, resolution: f64, legend: Option<Corner>) -> Self {
        Self {
            title: title.to_string(),
            tab,
            resolution,
            legend,
            scale: 1.0,
            distinct: false,
        }
    }

    /// Values times 1e-3 (kN from N, kJ from J).
    fn kilo(mut self) -> Self {
        self.scale = 1e-3;
        self
    }

    /// Series that may lie on each other, drawn so that each shows.
    fn distinct(mut self) -> Self {
        self.distinct = true;
        self
    }
}

/// A panel of series under `/plots/<origin>`, coloured in palette order, or by the
/// given colours.
fn panel(style: Style, origin: &str, series: Entries, colours: Option<Vec<[u8; 3]>>) -> Panel {
    Panel {
        title: style.title,
        origin: format!("/plots/{origin}"),
        tab: style.tab,
        resolution: style.resolution,
        legend: style.legend,
        series: series
            .into_iter()
            .enumerate()
            .map(|(i, (leaf, name, value))| Series {
                path: format!("plots/{origin}/{leaf}"),
                name,
                colour: colours
                    .as_ref()
                    .and_then(|c| c.get(i).copied())
                    .unwrap_or(figures::series_colour(i)),
                value,
                scale: style.scale,
                stroke: if style.distinct {
                    Stroke::distinct(i)
                } else {
                    Stroke::Line(1.5)
                },
            })
            .collect(),
    }
}

/// Where a wheel sits on its unit, e.g. "front-left": front or rear by its centre
/// against the mean of the unit's wheels (nothing for a single axle), left for +y.
pub(crate) fn wheel_place(unit: &UnitGeom, w: usize) -> String {
    let n = unit.wheels.len() as f64;
    let mean = unit.wheels.iter().map(|w| w.centre.x).sum::<f64>() / n;
    let c = unit.wheels[w].centre;
    let side = if c.y >= 0.0 { "left" } else { "right" };
    if c.x > mean + 0.05 {
        format!("front-{side}")
    } else if c.x < mean - 0.05 {
        format!("rear-{side}")
    } else {
        side.to_string()
    }
}

/// The panel headers' room [characters] in a grid of two columns on a 1600-pixel screen.
const HEADER: usize = 60;

/// The key of panels that draw each unit in its colour: "tractor blue, hopper orange".
fn key<'a>(units: impl Iterator<Item = (usize, &'a UnitGeom)>) -> String {
    units
        .map(|(i, u)| format!("{} {}", u.name, figures::colours::unit_colour_name(i)))
        .collect::<Vec<_>>()
        .join(", ")
}

/// A panel of one series per unit: its title followed by the colours' key when both fit
/// the header (no legend, whose band would take height, and ticks, from the data), else
/// the title and a legend.
fn keyed(title: &str, tab: Tab, resolution: f64, key: &str) -> Style {
    let both = format!("{title}: {key}");
    if both.chars().count() <= HEADER {
        Style::new(&both, tab, resolution, None)
    } else {
        Style::new(title, tab, resolution, Some(Corner::RightTop))
    }
}

/// The time-series panels by tab (docs/viewer.md): the paper's Figs. 6 (a panel per
/// axle) and 7; the body-frame velocities, yaw rates and steering; each trailer's hitch
/// force in its drawbar's frame; the tyre loads; slip; and the energy audit. The values
/// are those of the CSV columns of the same names (forces in kN, energy in kJ).
pub(crate) fn panels(columns: &Columns, units: &[UnitGeom]) -> Vec<Panel> {
    use Corner::*;
    let leader = &columns.units[0];
    let mut out = Vec::new();
    let axles = units[0].axles();
    for (k, axle) in axles.iter().enumerate() {
        let which = match (k, axles.len()) {
            (0, 2) => "front axle".to_string(),
            (1, 2) => "rear axle".to_string(),
            _ => format!("axle {}", k + 1),
        };
        let series = axle.iter().map(|&i| {
            let w = &leader.wheels[i];
            let name = format!("ω{} {}", w.name, wheel_place(&units[0], i));
            (format!("omega{}", w.name), name, Value::Column(w.rpm))
        });
        out.push(panel(
            Style::new(
                &format!("Fig. 6: ω, {which} [rpm]"),
                Tab::Wheels,
                0.1,
                Some(RightTop),
            )
            .distinct(),
            &format!("fig6_wheel_speeds/axle{}", k + 1),
            series.collect(),
            Some(axle.iter().map(|&i| figures::series_colour(i)).collect()),
        ));
    }
    // Each unit in its body's colour, the colours named in the title: a legend would
    // take a band of the plot's height from the data (and its ticks).
    let unit_colours: Vec<[u8; 3]> = units.iter().map(|u| u.colour).collect();
    let every = key(units.iter().enumerate());
    let per_unit = |f: &dyn Fn(&run::sinks::columns::UnitCols) -> Col| -> Entries {
        (columns.units.iter())
            .map(|u| (u.name.clone(), u.name.clone(), Value::Column(f(u))))
            .collect()
    };
    for (k, sub) in ["x", "y", "z"].iter().enumerate() {
        out.push(panel(
            keyed(&format!("Fig. 7 v_{sub} [m/s]"), Tab::Paper, 0.01, &every),
            &format!("fig7_v{sub}"),
            per_unit(&|u| u.velocity[k]),
            Some(unit_colours.clone()),
        ));
    }
    for (k, what) in ["v_x", "v_y"].iter().enumerate() {
        out.push(panel(
            keyed(&format!("body {what} [m/s]"), Tab::Body, 0.01, &every),
            &format!("body_v{}", ["x", "y"][k]),
            per_unit(&|u| u.velocity_body[k]),
            Some(unit_colours.clone()),
        ));
    }
    out.push(panel(
        keyed("ω_z yaw [rad/s]", Tab::Body, 0.001, &every),
        "yaw_rate",
        per_unit(&|u| u.yaw_rate),
        Some(unit_colours.clone()),
    ));
    // ψ of a steered tractor, θ of an articulated one, where ψ is.
    let input = units[0].steer_input;
    let mut steering: Entries = vec![(
        input.name().into(),
        input.symbol().to_string(),
        Value::Column(columns.psi),
    )];
    for (w, g) in units[0].wheels.iter().enumerate() {
        if g.steered {
            let n = &g.name;
            let name = format!("ψ{n} {}", wheel_place(&units[0], w));
            steering.push((format!("psi{n}"), name, Value::Steer { unit: 0, wheel: w }));
        }
    }
    let title = match input {
        SteerInput::Psi => "Steering ψ [rad]",
        SteerInput::Theta => "Articulation θ [rad]",
    };
    out.push(panel(
        Style::new(title, Tab::Wheels, 0.01, Some(RightTop)),
        "steering",
        steering,
        None,
    ));
    for u in &columns.units {
        let (Some(f), Some([draft, side])) = (u.hitch, u.drawbar) else {
            continue;
        };
        let hitch = vec![
            (
                "draft".into(),
                "draft (pull along the heading)".into(),
                Value::Column(draft),
            ),
            (
                "side".into(),
                "side force (to the left)".into(),
                Value::Column(side),
            ),
            ("fz".into(), "F_z (up)".into(), Value::Opposite(f[2])),
        ];
        out.push(panel(
            Style::new(
                &format!("Hitch force on the {}, drawbar frame [kN]", u.name),
                Tab::Hitches,
                0.1,
                Some(RightTop),
            )
            .kilo(),
            &format!("hitch_forces/{}", u.name),
            hitch,
            None,
        ));
    }
    for (i, u) in columns.units.iter().enumerate() {
        let loads = u.wheels.iter().enumerate().map(|(w, c)| {
            let n = &c.name;
            let name = format!("N{n} {}", wheel_place(&units[i], w));
            (format!("wheel{n}"), name, Value::Column(c.load))
        });
        out.push(panel(
            Style::new(
                &format!("Tyre loads, {} [kN]", u.name),
                Tab::Tyres,
                0.1,
                Some(RightTop),
            )
            .kilo()
            .distinct(),
            &format!("tyre_loads/{}", u.name),
            loads.collect(),
            None,
        ));
    }
    slip_panels(columns, units, &unit_colours, &mut out);
    let total = columns.energy.total;
    debug_assert!(columns.work.len() <= Powers::NAMES.len());
    out.push(panel(
        Style::new("Energy [kJ]", Tab::Energy, 1.0, Some(LeftTop))
            .kilo()
            .distinct(),
        "energy",
        vec![
            (
                "change".into(),
                "E − E(0)".into(),
                Value::EnergyChange(total),
            ),
            (
                "work".into(),
                "Σ work".into(),
                Value::Sum(columns.work.clone()),
            ),
        ],
        None,
    ));
    let balance = Value::PerE0(columns.energy.balance);
    out.push(panel(
        Style::new("Balance / E(0)", Tab::Energy, 1e-6, None),
        "energy_balance",
        vec![(
            "balance".into(),
            "(E − E(0) − Σ work) / E(0)".into(),
            balance,
        )],
        None,
    ));
    out
}

/// Off flat ground or in slip contact, each trailer's drift from the tractor's path; in
/// slip contact, each unit's slip angles and a driving unit's slip and efficiency.
fn slip_panels(
    columns: &Columns,
    units: &[UnitGeom],
    unit_colours: &[[u8; 3]],
    out: &mut Vec<Panel>,
) {
    use Corner::RightTop;
    let drift: Entries = (columns.units.iter())
        .filter_map(|u| {
            Some((
                u.name.clone(),
                u.name.clone(),
                Value::Column(u.lateral_offset?),
            ))
        })
        .collect();
    if !drift.is_empty() {
        let colours = (columns.units.iter().zip(unit_colours))
            .filter(|(u, _)| u.lateral_offset.is_some())
            .map(|(_, c)| *c)
            .collect();
        let trailers =
            (units.iter().enumerate()).filter(|(i, _)| columns.units[*i].lateral_offset.is_some());
        out.push(panel(
            keyed("drift [m]", Tab::Slip, 0.01, &key(trailers)),
            "lateral_offset",
            drift,
            Some(colours),
        ));
    }
    for (i, u) in columns.units.iter().enumerate() {
        let Some(slip) = &u.slip else { continue };
        let mut angles: Entries = vec![("crab".into(), "crab".into(), Value::Column(slip.crab))];
        angles.extend(
            u.wheels
                .iter()
                .zip(&slip.alpha)
                .enumerate()
                .map(|(w, (c, &a))| {
                    let n = &c.name;
                    (
                        format!("alpha{n}"),
                        format!("α{n} {}", wheel_place(&units[i], w)),
                        Value::Column(a),
                    )
                }),
        );
        out.push(panel(
            Style::new(
                &format!("α {} [rad]", u.name),
                Tab::Slip,
                0.001,
                Some(RightTop),
            )
            .distinct(),
            &format!("slip_angles/{}", u.name),
            angles,
            None,
        ));
        if let Some([wheel_slip, efficiency]) = slip.traction {
            let mut series: Entries = vec![
                (
                    "wheel_slip".into(),
                    "wheel slip s".into(),
                    Value::Column(wheel_slip),
                ),
                (
                    "efficiency".into(),
                    "tractive efficiency".into(),
                    Value::Column(efficiency),
                ),
            ];
            series.extend(
                u.wheels
                    .iter()
                    .zip(&slip.kappa)
                    .enumerate()
                    .map(|(w, (c, &k))| {
                        let n = &c.name;
                        (
                            format!("kappa{n}"),
                            format!("κ{n} {}", wheel_place(&units[i], w)),
                            Value::Column(k),
                        )
                    }),
            );
            out.push(panel(
                Style::new(
                    &format!("Slip {} [-]", u.name),
                    Tab::Slip,
                    0.001,
                    Some(RightTop),
                )
                .distinct(),
                &format!("traction/{}", u.name),
                series,
                None,
            ));
        }
    }
}
