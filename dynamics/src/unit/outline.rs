//! What a viewer needs to draw a unit, in body coordinates (plain data, no drawing).
//!
//! The body is a box spanning the wheels lengthwise, between them sideways, and centred
//! on the CM in height from the lowest wheel centre up; a trailer's reaches 60 % of the
//! way from its axle to its hitch, the rest being drawn as a drawbar.

use super::chassis::Chassis;
use nalgebra::Vector3;

/// Drawn tyre width per tyre radius.
pub const TYRE_WIDTH_PER_RADIUS: f64 = 0.45;

/// The drawing geometry of one unit, body coordinates relative to the CM [m].
#[derive(Clone, Debug, PartialEq)]
pub struct Outline {
    /// Centre and half-size of the body box.
    pub body_centre: Vector3<f64>,
    pub body_half: Vector3<f64>,
    /// Each wheel, in chassis order.
    pub wheels: Vec<WheelOutline>,
    pub front_hitch: Option<Vector3<f64>>,
    pub rear_hitch: Option<Vector3<f64>>,
    /// The implement's tool line: centre and working width.
    pub tool: Option<(Vector3<f64>, f64)>,
    /// A half-frame hinged to this body (an articulated tractor's front), drawn turned
    /// by the steering input about the hinge; the body box above is then the rear one.
    pub hinged: Option<HingedOutline>,
}

/// A hinged half-frame as drawn, in the straight pose (body coordinates of the unit).
#[derive(Clone, Debug, PartialEq)]
pub struct HingedOutline {
    /// The hinge point; the half-frame turns about the body z through it.
    pub hinge: Vector3<f64>,
    /// Centre and half-size of its box.
    pub body_centre: Vector3<f64>,
    pub body_half: Vector3<f64>,
    /// The wheels it carries (indices into [`Outline::wheels`]).
    pub wheels: Vec<usize>,
}

/// One wheel as drawn.
#[derive(Clone, Debug, PartialEq)]
pub struct WheelOutline {
    pub centre: Vector3<f64>,
    pub radius: f64,
    /// Drawn tyre width, [`TYRE_WIDTH_PER_RADIUS`] times the radius.
    pub width: f64,
}

impl Outline {
    /// The outline of a chassis whose body box reaches forward or back to `reach`
    /// (body x) if given, with its hitches and tool line.
    pub(crate) fn new(
        chassis: &Chassis,
        reach: Option<f64>,
        front_hitch: Option<Vector3<f64>>,
        rear_hitch: Option<Vector3<f64>>,
        tool: Option<(Vector3<f64>, f64)>,
    ) -> Self {
        let wheels: Vec<WheelOutline> = chassis
            .wheels
            .iter()
            .map(|w| WheelOutline {
                centre: w.centre,
                radius: w.radius,
                width: TYRE_WIDTH_PER_RADIUS * w.radius,
            })
            .collect();
        let (mut x0, mut x1, mut y, mut z0) = (f64::MAX, f64::MIN, 0.0_f64, f64::MAX);
        for w in &wheels {
            x0 = x0.min(w.centre.x - w.radius);
            x1 = x1.max(w.centre.x + w.radius);
            y = y.max(w.centre.y.abs() - 0.5 * w.width);
            z0 = z0.min(w.centre.z);
        }
        if let Some(reach) = reach {
            x0 = x0.min(reach);
            x1 = x1.max(reach);
        }
        let z1 = (-z0).max(z0 + 0.3);
        let y = y.max(0.3);
        Self {
            body_centre: Vector3::new(0.5 * (x0 + x1), 0.0, 0.5 * (z0 + z1)),
            body_half: Vector3::new(0.5 * (x1 - x0), y, 0.5 * (z1 - z0)),
            wheels,
            front_hitch,
            rear_hitch,
            tool,
            hinged: None,
        }
    }

    /// This outline split at `hinge` (body x) into a rear box and a front half-frame
    /// carrying `wheels`, each box reaching from its wheels to the hinge.
    pub(crate) fn hinged(mut self, hinge: Vector3<f64>, wheels: &[usize]) -> Self {
        let span = |front: bool| {
            let (mut x0, mut x1) = (hinge.x, hinge.x);
            for (i, w) in self.wheels.iter().enumerate() {
                if wheels.contains(&i) == front {
                    x0 = x0.min(w.centre.x - w.radius);
                    x1 = x1.max(w.centre.x + w.radius);
                }
            }
            (x0, x1)
        };
        let (r0, r1) = span(false);
        let (f0, f1) = span(true);
        let (z, h) = (self.body_centre.z, self.body_half);
        self.body_centre.x = 0.5 * (r0 + r1);
        self.body_half.x = 0.5 * (r1 - r0);
        self.hinged = Some(HingedOutline {
            hinge,
            body_centre: Vector3::new(0.5 * (f0 + f1), 0.0, z),
            body_half: Vector3::new(0.5 * (f1 - f0), h.y, h.z),
            wheels: wheels.to_vec(),
        });
        self
    }
}
