//! Machines described as an engineer measures them (MODEL.md §7): heights above the
//! ground for the unit standing level on undeflected tyres, distances along the unit.
//! [`TractorSpec::build`] and [`TrailerSpec::build`] turn them into body-frame models.

use crate::steering::{Steer, Steering};
use crate::unit::{Chassis, Draft, Drive, Tractor, Trailer, UnitModel};
use crate::wheel::Wheel;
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
    }
}

impl TractorSpec {
    /// Body-frame model (origin at the CM). Wheels named as the paper: 11 front-left,
    /// 12 front-right, 21 rear-left, 22 rear-right.
    pub fn build(&self, steering: Steering, set_speed: f64) -> UnitModel {
        let rear = Vector3::new(
            -self.cm_ahead_of_rear_axle,
            0.0,
            self.rear_tyre.radius - self.cm_height,
        );
        let front = Vector3::new(
            self.wheelbase - self.cm_ahead_of_rear_axle,
            0.0,
            self.front_tyre.radius - self.cm_height,
        );
        let half = Vector3::new(0.0, 0.5 * self.track, 0.0);
        let wheels = vec![
            wheel(
                "11".into(),
                front + half,
                &self.front_tyre,
                Steer::AckermannLeft,
                false,
            ),
            wheel(
                "12".into(),
                front - half,
                &self.front_tyre,
                Steer::AckermannRight,
                false,
            ),
            wheel("21".into(), rear + half, &self.rear_tyre, Steer::None, true),
            wheel("22".into(), rear - half, &self.rear_tyre, Steer::None, true),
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

impl TrailerSpec {
    /// Body-frame model. `hitch_height` is the height of the hitch of the unit ahead,
    /// where this unit's front hitch sits; `index` numbers the wheels (i1, i2, …).
    pub fn build(&self, hitch_height: f64, index: usize) -> UnitModel {
        let axle = Vector3::new(
            -self.cm_ahead_of_axle,
            0.0,
            self.tyre.radius - self.cm_height,
        );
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

/// The machines of MODEL.md §7. Values marked (a) there are assumptions.
pub mod presets {
    use super::*;

    /// Tyre of the given values, I_t = I_w / 2.
    const fn tyre(radius: f64, stiffness: f64, damping: f64, f: f64, iw: f64) -> TyreSpec {
        TyreSpec {
            radius,
            stiffness,
            damping,
            rolling_resistance: f,
            axial_inertia: iw,
            transverse_inertia: None,
        }
    }

    /// John Deere 8345R. Mass assumed from the sibling 8245R (Deere OMAR276030);
    /// inertia, geometry, tyres and governor assumed (a); 257 kW (345 hp).
    pub fn jd_8345r() -> TractorSpec {
        TractorSpec {
            mass: 13_500.0,
            inertia: [12_000.0, 35_000.0, 35_000.0],
            wheelbase: 3.05,
            cm_ahead_of_rear_axle: 1.24,
            cm_height: 1.25,
            track: 1.93,
            hitch_behind_rear_axle: 1.2,
            hitch_height: 0.5,
            front_tyre: tyre(0.80, 600e3, 4e3, 0.08, 40.0),
            rear_tyre: tyre(1.00, 800e3, 4e3, 0.08, 120.0),
            drive: DriveSpec {
                max_power: 257e3,
                max_torque: 100e3,
                kp: 2e4,
                ki: 5e3,
            },
        }
    }

    /// John Deere 1910 air cart, 350 bu, loaded (Deere OMA98462: 15 604 kg loaded,
    /// 4536 kg empty); inertia, geometry and tyres (30.5L-32) assumed (a).
    pub fn jd_1910() -> TrailerSpec {
        TrailerSpec {
            mass: 15_604.0,
            inertia: [30_000.0, 60_000.0, 60_000.0],
            hitch_to_axle: 4.5,
            cm_ahead_of_axle: 0.3,
            cm_height: 2.0,
            wheel_y: vec![1.5, -1.5],
            tyre: tyre(0.83, 1000e3, 6e3, 0.08, 90.0),
            rear_hitch_behind_axle: Some(1.5),
            rear_hitch_height: Some(0.6),
            draft: None,
        }
    }

    /// John Deere 1840 air drill, 12.2 m; everything assumed (a).
    pub fn jd_1840() -> TrailerSpec {
        TrailerSpec {
            mass: 9_000.0,
            inertia: [100_000.0, 20_000.0, 110_000.0],
            hitch_to_axle: 4.0,
            cm_ahead_of_axle: 0.5,
            cm_height: 0.9,
            wheel_y: vec![3.5, 1.2, -1.2, -3.5],
            tyre: tyre(0.50, 300e3, 3e3, 0.08, 10.0),
            rear_hitch_behind_axle: None,
            rear_hitch_height: None,
            draft: Some(DraftSpec {
                width: 12.2,
                a: 1500.0,
                b: 10.0,
                tool_ahead_of_axle: 1.5,
                tool_height: 0.0,
            }),
        }
    }

    /// The paper's train: 8345R → 1910 → 1840, with `extra` more seeders behind
    /// (each given a rear hitch as the hopper's so that the chain continues).
    pub fn paper_train(steering: Steering, speed: f64, extra: usize) -> Vec<UnitModel> {
        let tractor = jd_8345r();
        let mut units = vec![tractor.build(steering, speed)];
        let mut hitch = tractor.hitch_height;
        let mut specs = vec![jd_1910(), jd_1840()];
        for _ in 0..extra {
            specs.push(jd_1840());
        }
        let n = specs.len();
        for (i, mut s) in specs.into_iter().enumerate() {
            if i + 1 < n && s.rear_hitch_height.is_none() {
                s.rear_hitch_behind_axle = Some(1.0);
                s.rear_hitch_height = Some(0.6);
            }
            units.push(s.build(hitch, i + 1));
            hitch = s.rear_hitch_height.unwrap_or(hitch);
        }
        units
    }
}
