//! Machines described as an engineer measures them (docs/model.md §7): heights above the
//! ground for the unit standing level on undeflected tyres, distances along the unit.
//! [`TractorSpec::build`] and [`TrailerSpec::build`] turn them into body-frame models.

use super::measured::{check, check_all, check_body, check_body_at, Must, Size};
use super::steering::{Steer, Steering};
use super::wheel::Wheel;
use super::{Articulated, Chassis, Draft, Drive, HalfFrame, Tractor, Trailer, UnitModel};
use crate::error::{shown, ParamError};
use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};

/// A tyre and wheel.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TyreSpec {
    /// Free radius r0 [m].
    pub radius: f64,
    /// Vertical stiffness c [N/m].
    pub stiffness: f64,
    /// Vertical damping k [N·s/m].
    pub damping: f64,
    /// Rolling-resistance coefficient f [-].
    pub rolling_resistance: f64,
    /// Axial moment of inertia I_w [kg·m²].
    pub axial_inertia: f64,
    /// Transverse moment of inertia I_t [kg·m²]; I_w / 2 when absent.
    #[serde(default)]
    pub transverse_inertia: Option<f64>,
}

/// The tractor's governor.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DriveSpec {
    /// Engine power available at the wheels [W].
    pub max_power: f64,
    /// Torque limit on the driven axle [N·m].
    pub max_torque: f64,
    /// PI gains [N·s/m], [N/m].
    pub kp: f64,
    pub ki: f64,
}

/// A tractor with a steered front axle and a driven rear axle.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TractorSpec {
    /// Mass with wheels [kg].
    pub mass: f64,
    /// Principal moments Jx, Jy, Jz about the CM [kg·m²].
    pub inertia: [f64; 3],
    /// Wheelbase l [m].
    pub wheelbase: f64,
    /// CM ahead of the rear axle [m].
    pub cm_ahead_of_rear_axle: f64,
    /// CM height above the ground [m].
    pub cm_height: f64,
    /// Track b [m].
    pub track: f64,
    /// Drawbar hitch behind the rear axle [m] and its height [m].
    pub hitch_behind_rear_axle: f64,
    pub hitch_height: f64,
    pub front_tyre: TyreSpec,
    pub rear_tyre: TyreSpec,
    pub drive: DriveSpec,
    /// The axles the governor drives: the rear (default), or both with mechanical
    /// front-wheel drive engaged.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub driven: Option<Driven>,
}

/// One half-frame of an articulated tractor: its own body, wheels included.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HalfFrameSpec {
    /// Mass with its wheels [kg].
    pub mass: f64,
    /// Principal moments Jx, Jy, Jz about its CM, its own axes [kg·m²].
    pub inertia: [f64; 3],
    /// CM from the half-frame's axle toward the hinge [m] and its height [m].
    pub cm_toward_hinge: f64,
    pub cm_height: f64,
}

/// Which axles of a tractor the governor drives.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Driven {
    Rear,
    Front,
    Both,
}

impl Driven {
    /// Whether the front axle and the rear axle are driven.
    pub fn axles(self) -> (bool, bool) {
        match self {
            Driven::Rear => (false, true),
            Driven::Front => (true, false),
            Driven::Both => (true, true),
        }
    }
}

/// An articulated tractor: two half-frames on a vertical hinge, unsteered wheels
/// (docs/model.md §2).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ArticulatedSpec {
    /// Wheelbase l = l_r + l_f in the straight pose [m].
    pub wheelbase: f64,
    /// Hinge ahead of the rear axle, l_r [m] (0 < l_r < l).
    pub hinge_ahead_of_rear_axle: f64,
    /// Track b [m].
    pub track: f64,
    /// Drawbar hitch behind the rear axle [m] and its height [m].
    pub hitch_behind_rear_axle: f64,
    pub hitch_height: f64,
    pub rear_frame: HalfFrameSpec,
    pub front_frame: HalfFrameSpec,
    pub front_tyre: TyreSpec,
    pub rear_tyre: TyreSpec,
    pub drive: DriveSpec,
    pub driven: Driven,
}

/// A single-axle trailer.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrailerSpec {
    /// Mass with wheels [kg].
    pub mass: f64,
    /// Principal moments Jx, Jy, Jz about the CM [kg·m²].
    pub inertia: [f64; 3],
    /// Front hitch to axle, along the unit [m].
    pub hitch_to_axle: f64,
    /// CM ahead of the axle [m] and its height [m].
    pub cm_ahead_of_axle: f64,
    pub cm_height: f64,
    /// Lateral positions of the wheels on the axle [m] (left positive).
    pub wheel_y: Vec<f64>,
    pub tyre: TyreSpec,
    /// Rear hitch behind the axle [m] and its height [m], if the unit tows another.
    #[serde(default)]
    pub rear_hitch_behind_axle: Option<f64>,
    #[serde(default)]
    pub rear_hitch_height: Option<f64>,
    #[serde(default)]
    pub draft: Option<DraftSpec>,
}

/// An implement's draft.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DraftSpec {
    /// Working width w [m].
    pub width: f64,
    /// A_d [N/m] and B_d [N/m/(km/h)²].
    pub a: f64,
    pub b: f64,
    /// Tool line ahead of the axle [m] and its height [m].
    pub tool_ahead_of_axle: f64,
    pub tool_height: f64,
}

impl TyreSpec {
    /// What is wrong with this tyre, if anything; keys under `prefix` (`rear_tyre`).
    pub fn validate(&self, prefix: &str) -> Result<(), ParamError> {
        use {Must::*, Size::*};
        check_all(
            prefix,
            &[
                ("radius", self.radius, Positive, Length),
                ("stiffness", self.stiffness, Positive, Amount),
                ("damping", self.damping, NonNegative, Amount),
                (
                    "rolling_resistance",
                    self.rolling_resistance,
                    NonNegative,
                    Amount,
                ),
                ("axial_inertia", self.axial_inertia, NonNegative, Amount),
            ],
        )?;
        match self.transverse_inertia {
            Some(t) => check(prefix, "transverse_inertia", t, NonNegative, Amount),
            None => Ok(()),
        }
    }
}

impl DriveSpec {
    /// The smallest integral gain [N/m]: the governor's start integral is its force
    /// divided by K_i, which must stay a number.
    pub const MIN_KI: f64 = 1e-9;

    /// What is wrong with this governor, if anything; keys under `drive`.
    pub fn validate(&self) -> Result<(), ParamError> {
        use {Must::*, Size::*};
        check_all(
            "drive",
            &[
                ("max_power", self.max_power, Positive, Amount),
                ("max_torque", self.max_torque, Positive, Amount),
                ("kp", self.kp, NonNegative, Amount),
                ("ki", self.ki, Positive, Amount),
            ],
        )?;
        if self.ki < Self::MIN_KI {
            return Err(ParamError::new(
                "drive.ki",
                format!(
                    "{} N/m is below the smallest gain, {} N/m",
                    self.ki,
                    Self::MIN_KI
                ),
            ));
        }
        Ok(())
    }
}

impl DraftSpec {
    /// What is wrong with this draft, if anything; keys under `draft`.
    pub fn validate(&self) -> Result<(), ParamError> {
        use {Must::*, Size::*};
        check_all(
            "draft",
            &[
                ("width", self.width, NonNegative, Length),
                ("a", self.a, NonNegative, Amount),
                ("b", self.b, NonNegative, Amount),
                (
                    "tool_ahead_of_axle",
                    self.tool_ahead_of_axle,
                    Finite,
                    Length,
                ),
                ("tool_height", self.tool_height, Finite, Length),
            ],
        )
    }
}

/// A point on the unit's centre line, `x` ahead of the CM and `height` above the
/// ground, in body coordinates of a CM at `cm_height`.
fn centre_line(x: f64, height: f64, cm_height: f64) -> Vector3<f64> {
    Vector3::new(x, 0.0, height - cm_height)
}

fn inertia(j: [f64; 3]) -> Matrix3<f64> {
    Matrix3::from_diagonal(&Vector3::from(j))
}

fn wheel(name: String, centre: Vector3<f64>, t: &TyreSpec, steer: Steer, driven: bool) -> Wheel {
    Wheel {
        name,
        centre,
        radius: t.radius,
        stiffness: t.stiffness,
        damping: t.damping,
        rolling_resistance: t.rolling_resistance,
        axial_inertia: t.axial_inertia,
        transverse_inertia: t.transverse_inertia.unwrap_or(0.5 * t.axial_inertia),
        steer,
        driven,
        tyre: None,
    }
}

impl TractorSpec {
    /// What is wrong with this description, if anything; keys as a scenario writes them.
    pub fn validate(&self) -> Result<(), ParamError> {
        use {Must::*, Size::*};
        check_body(self.mass, &self.inertia)?;
        check_all(
            "",
            &[
                ("wheelbase", self.wheelbase, Positive, Length),
                (
                    "cm_ahead_of_rear_axle",
                    self.cm_ahead_of_rear_axle,
                    Finite,
                    Length,
                ),
                ("cm_height", self.cm_height, Finite, Length),
                ("track", self.track, Positive, Length),
                (
                    "hitch_behind_rear_axle",
                    self.hitch_behind_rear_axle,
                    Finite,
                    Length,
                ),
                ("hitch_height", self.hitch_height, Finite, Length),
            ],
        )?;
        self.front_tyre.validate("front_tyre")?;
        self.rear_tyre.validate("rear_tyre")?;
        self.drive.validate()
    }

    /// Body-frame model (origin at the CM). Wheels named as the paper: 11 front-left,
    /// 12 front-right, 21 rear-left, 22 rear-right.
    pub fn build(&self, steering: Steering, set_speed: f64) -> UnitModel {
        let h = self.cm_height;
        let rear = centre_line(-self.cm_ahead_of_rear_axle, self.rear_tyre.radius, h);
        let front = centre_line(
            self.wheelbase - self.cm_ahead_of_rear_axle,
            self.front_tyre.radius,
            h,
        );
        let half = Vector3::new(0.0, 0.5 * self.track, 0.0);
        let (f, r) = self.driven.unwrap_or(Driven::Rear).axles();
        let wheels = vec![
            wheel(
                "11".into(),
                front + half,
                &self.front_tyre,
                Steer::AckermannLeft,
                f,
            ),
            wheel(
                "12".into(),
                front - half,
                &self.front_tyre,
                Steer::AckermannRight,
                f,
            ),
            wheel("21".into(), rear + half, &self.rear_tyre, Steer::None, r),
            wheel("22".into(), rear - half, &self.rear_tyre, Steer::None, r),
        ];
        UnitModel::Tractor(Tractor {
            chassis: Chassis {
                mass: self.mass,
                inertia: inertia(self.inertia),
                wheels,
            },
            rear_axle: rear,
            front_axle: front,
            rear_hitch: Some(Vector3::new(
                rear.x - self.hitch_behind_rear_axle,
                0.0,
                self.hitch_height - self.cm_height,
            )),
            steering,
            drive: Drive {
                set_speed,
                kp: self.drive.kp,
                ki: self.drive.ki,
                max_power: self.drive.max_power,
                max_torque: self.drive.max_torque,
            },
        })
    }
}

impl HalfFrameSpec {
    /// What is wrong with this half-frame, if anything; keys under `prefix`.
    pub fn validate(&self, prefix: &str) -> Result<(), ParamError> {
        use {Must::*, Size::*};
        check_body_at(prefix, self.mass, &self.inertia)?;
        check_all(
            prefix,
            &[
                ("cm_toward_hinge", self.cm_toward_hinge, Finite, Length),
                ("cm_height", self.cm_height, Finite, Length),
            ],
        )
    }
}

impl ArticulatedSpec {
    /// What is wrong with this description, if anything; keys as a scenario writes them.
    pub fn validate(&self) -> Result<(), ParamError> {
        use {Must::*, Size::*};
        check_all(
            "",
            &[
                ("wheelbase", self.wheelbase, Positive, Length),
                (
                    "hinge_ahead_of_rear_axle",
                    self.hinge_ahead_of_rear_axle,
                    Finite,
                    Length,
                ),
                ("track", self.track, Positive, Length),
                (
                    "hitch_behind_rear_axle",
                    self.hitch_behind_rear_axle,
                    Finite,
                    Length,
                ),
                ("hitch_height", self.hitch_height, Finite, Length),
            ],
        )?;
        let l_r = self.hinge_ahead_of_rear_axle;
        if !(l_r > 0.0 && l_r < self.wheelbase) {
            return Err(ParamError::new(
                "hinge_ahead_of_rear_axle",
                format!(
                    "{} m puts the hinge outside the wheelbase: it must lie between the axles (0 to {} m)",
                    shown(l_r),
                    shown(self.wheelbase)
                ),
            ));
        }
        self.rear_frame.validate("rear_frame")?;
        self.front_frame.validate("front_frame")?;
        self.front_tyre.validate("front_tyre")?;
        self.rear_tyre.validate("rear_tyre")?;
        self.drive.validate()
    }

    /// Body-frame model, origin at the rear half-frame's CM; the front half-frame's
    /// points in the straight pose. Wheels named as the steered tractor's (11, 12 front;
    /// 21, 22 rear). The hinge sits at rear-axle height (its axis is vertical, so its
    /// height enters nothing).
    pub fn build(&self, steering: Steering, set_speed: f64) -> UnitModel {
        let (rf, ff) = (&self.rear_frame, &self.front_frame);
        let h = rf.cm_height;
        let x_b = -rf.cm_toward_hinge;
        let rear = centre_line(x_b, self.rear_tyre.radius, h);
        let front = centre_line(x_b + self.wheelbase, self.front_tyre.radius, h);
        let hinge = centre_line(
            x_b + self.hinge_ahead_of_rear_axle,
            self.rear_tyre.radius,
            h,
        );
        let front_cm = centre_line(x_b + self.wheelbase - ff.cm_toward_hinge, ff.cm_height, h);
        let half = Vector3::new(0.0, 0.5 * self.track, 0.0);
        let (f, r) = self.driven.axles();
        let wheels = vec![
            wheel("11".into(), front + half, &self.front_tyre, Steer::None, f),
            wheel("12".into(), front - half, &self.front_tyre, Steer::None, f),
            wheel("21".into(), rear + half, &self.rear_tyre, Steer::None, r),
            wheel("22".into(), rear - half, &self.rear_tyre, Steer::None, r),
        ];
        UnitModel::Articulated(Articulated {
            chassis: Chassis {
                mass: rf.mass,
                inertia: inertia(rf.inertia),
                wheels,
            },
            front: HalfFrame {
                mass: ff.mass,
                inertia: inertia(ff.inertia),
                cm: front_cm,
                wheels: vec![0, 1],
            },
            hinge,
            rear_axle: rear,
            front_axle: front,
            rear_hitch: Some(Vector3::new(
                rear.x - self.hitch_behind_rear_axle,
                0.0,
                self.hitch_height - h,
            )),
            steering,
            drive: Drive {
                set_speed,
                kp: self.drive.kp,
                ki: self.drive.ki,
                max_power: self.drive.max_power,
                max_torque: self.drive.max_torque,
            },
        })
    }
}

impl TrailerSpec {
    /// What is wrong with this description, if anything; keys as a scenario writes them.
    pub fn validate(&self) -> Result<(), ParamError> {
        use {Must::*, Size::*};
        check_body(self.mass, &self.inertia)?;
        check_all(
            "",
            &[
                ("hitch_to_axle", self.hitch_to_axle, Finite, Length),
                ("cm_ahead_of_axle", self.cm_ahead_of_axle, Finite, Length),
                ("cm_height", self.cm_height, Finite, Length),
            ],
        )?;
        if self.wheel_y.is_empty() {
            return Err(ParamError::new(
                "wheel_y",
                "a trailer needs at least one wheel",
            ));
        }
        for y in &self.wheel_y {
            check("", "wheel_y", *y, Finite, Length)?;
        }
        self.tyre.validate("tyre")?;
        for (k, v) in [
            ("rear_hitch_behind_axle", self.rear_hitch_behind_axle),
            ("rear_hitch_height", self.rear_hitch_height),
        ] {
            if let Some(v) = v {
                check("", k, v, Finite, Length)?;
            }
        }
        match &self.draft {
            Some(d) => d.validate(),
            None => Ok(()),
        }
    }

    /// Body-frame model. `hitch_height` is the height of the hitch of the unit ahead,
    /// where this unit's front hitch sits; `index` numbers the wheels (i1, i2, …).
    pub fn build(&self, hitch_height: f64, index: usize) -> UnitModel {
        let axle = centre_line(-self.cm_ahead_of_axle, self.tyre.radius, self.cm_height);
        let wheels = self
            .wheel_y
            .iter()
            .enumerate()
            .map(|(j, &y)| {
                let name = format!("{}{}", index + 2, j + 1);
                wheel(
                    name,
                    axle + Vector3::new(0.0, y, 0.0),
                    &self.tyre,
                    Steer::None,
                    false,
                )
            })
            .collect();
        let rear_hitch = match (self.rear_hitch_behind_axle, self.rear_hitch_height) {
            (Some(d), Some(h)) => Some(Vector3::new(axle.x - d, 0.0, h - self.cm_height)),
            _ => None,
        };
        UnitModel::Trailer(Trailer {
            chassis: Chassis {
                mass: self.mass,
                inertia: inertia(self.inertia),
                wheels,
            },
            front_hitch: Vector3::new(
                axle.x + self.hitch_to_axle,
                0.0,
                hitch_height - self.cm_height,
            ),
            axle,
            rear_hitch,
            draft: self.draft.as_ref().map(|d| Draft {
                width: d.width,
                a: d.a,
                b: d.b,
                tool: Vector3::new(
                    axle.x + d.tool_ahead_of_axle,
                    0.0,
                    d.tool_height - self.cm_height,
                ),
            }),
        })
    }
}
