//! The ground the train runs on (docs/model.md §11): one surface z = H(X, Y) that the
//! physics, the equilibrium start and the viewer all read.
//!
//! [`Ground`] answers the height and the unit normal n = (−H_X, −H_Y, 1)/√(1 + H_X² +
//! H_Y²) at a plan point, generic over the scalar so that dual numbers differentiate
//! through it exactly. Flat is the default, and on flat ground the engine computes what
//! it computed before the ground existed, bit for bit: every law keeps its flat
//! expressions behind a match on [`Ground::Flat`].
//!
//! - `plane.rs`: a grade and a cross slope; `grid.rs`: a bicubic height field, read from
//!   .asc text by `asc.rs`; `rough.rs`: ISO 8608 roughness from a seed (`prng.rs`),
//!   alone or on a plane or a grid.
//! - `surface.rs`: the [`Surface`] trait that each kind and the ground itself implement.
//! - `contact.rs`: the contact of a wheel centre with the surface.
//! - `world.rs`: the ground and the direction of gravity, what a train runs in.
//! - `bytes.rs`: the canonical bytes a caller hashes to name a ground.

mod asc;
mod bytes;
mod contact;
mod error;
mod grid;
mod plane;
mod prng;
mod rough;
mod surface;
mod trig;
mod world;

pub use asc::parse_asc;
pub(crate) use contact::{contact, foot};
pub use contact::{Contact, CONTACT_EVALUATIONS};
pub use error::GroundError;
pub use grid::{Grid, GridData, MAX_GRID_SAMPLES};
pub use plane::{Plane, PlaneSpec, MAX_SLOPE_DEG};
pub use rough::{IsoClass, Rough, RoughSpec, BAND_LOW, BAND_RATIO, HARMONICS, N0};
pub use surface::Surface;
pub use world::World;

use crate::scalar::Scalar;
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

/// Flat ground, for a reference that outlives any train.
pub(crate) static FLAT: Ground = Ground::Flat;

/// The ground surface.
///
/// A caller builds one from configuration values or .asc text, puts it in a [`World`]
/// and gives that to the start and the train:
///
/// ```
/// use dynamics::{presets, start_states_in, ForceSwitches, Ground, IsoClass, Method};
/// use dynamics::{Start, Train, World};
/// let ground = Ground::plane(2.0, 5.0)?.with_roughness(IsoClass::C, 7);
/// let world = World::on(ground);
/// let units = presets::paper_train(presets::HARMONIC, 3.0, 0);
/// let start = Start { x: 0.0, y: 0.0, heading: 0.0, speed: 3.0, equilibrium: true };
/// let forces = ForceSwitches::default();
/// let y = start_states_in(&units, &start, &forces, &world)?;
/// let mut train = Train::new(units, forces, y, Method::Rk4, 0.0)?.in_world(world);
/// let s = train.samples()?;
/// // The ground under the tractor, and its wheels' loads (for a load transfer ratio).
/// let (x, y) = (s[0].position.x, s[0].position.y);
/// let under: f64 = train.world().ground.height(x, y)?;
/// assert!(s[0].position.z > under);
/// let loads: Vec<f64> = s[0].wheels.iter().map(|w| w.load).collect();
/// assert!(loads.iter().all(|&n| n > 0.0));
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Ground {
    /// The plane Z = 0 (the model before the ground existed).
    #[default]
    Flat,
    /// An inclined plane through the origin, optionally with roughness on top.
    Plane {
        plane: Plane,
        roughness: Option<Rough>,
    },
    /// A height field, optionally with roughness on top.
    Grid {
        grid: Grid,
        roughness: Option<Rough>,
    },
    /// ISO 8608 roughness on the plane Z = 0.
    Rough(Rough),
}

impl Ground {
    /// A plane of grade σ_g along X and cross slope σ_c along Y [°] (|σ| < 45°).
    pub fn plane(grade: f64, cross: f64) -> Result<Ground, GroundError> {
        Ok(Ground::Plane {
            plane: Plane::new(grade, cross)?,
            roughness: None,
        })
    }

    /// A plane by its fall line: descending at azimuth `direction` [°] by `angle` [°].
    pub fn fall_line(direction: f64, angle: f64) -> Result<Ground, GroundError> {
        Ok(Ground::Plane {
            plane: Plane::fall_line(direction, angle)?,
            roughness: None,
        })
    }

    /// A height field from the text of an ESRI ASCII grid (.asc).
    pub fn from_asc(text: &str) -> Result<Ground, GroundError> {
        Ground::grid(parse_asc(text)?)
    }

    /// A height field from its samples.
    pub fn grid(data: GridData) -> Result<Ground, GroundError> {
        Ok(Ground::Grid {
            grid: Grid::new(data)?,
            roughness: None,
        })
    }

    /// ISO 8608 roughness of `class` from `seed` on flat ground.
    pub fn rough(class: IsoClass, seed: u64) -> Ground {
        Ground::Rough(Rough::new(class, seed))
    }

    /// This ground with roughness of `class` from `seed` on top (replacing any).
    pub fn with_roughness(self, class: IsoClass, seed: u64) -> Ground {
        let r = Rough::new(class, seed);
        match self {
            Ground::Flat | Ground::Rough(_) => Ground::Rough(r),
            Ground::Plane { plane, .. } => Ground::Plane {
                plane,
                roughness: Some(r),
            },
            Ground::Grid { grid, .. } => Ground::Grid {
                grid,
                roughness: Some(r),
            },
        }
    }

    pub fn is_flat(&self) -> bool {
        matches!(self, Ground::Flat)
    }

    /// Whether the ground gives a height at (x, y): everywhere but off a grid or next
    /// to its NODATA samples.
    pub fn covers(&self, x: f64, y: f64) -> Result<(), GroundError> {
        if !(x.is_finite() && y.is_finite()) {
            return Err(GroundError::Uncovered {
                x,
                y,
                reason: "not a finite point".into(),
            });
        }
        match self {
            Ground::Grid { grid, .. } => grid.covers(x, y),
            _ => Ok(()),
        }
    }

    /// [`Ground::surface`] from one f64 evaluation with the Hessian, expanded in the
    /// dual part: exact for f64 and first-order dual numbers (not for hyper-duals, whose
    /// gradient would need third derivatives): the fast path of a run's evaluations.
    #[inline]
    pub(crate) fn surface_expanded<T: Scalar>(&self, x: T, y: T) -> [T; 3] {
        let (xr, yr) = (x.re(), y.re());
        let s = self.surface2(xr, yr);
        let (dx, dy) = (x - T::c(xr), y - T::c(yr));
        let c = |i: usize| T::c(s[i]);
        let quad = (c(3) * dx * dx + c(4) * dx * dy * T::c(2.0) + c(5) * dy * dy) * T::c(0.5);
        [
            c(0) + c(1) * dx + c(2) * dy + quad,
            c(1) + c(3) * dx + c(4) * dy,
            c(2) + c(4) * dx + c(5) * dy,
        ]
    }

    /// Height H(x, y) [m].
    pub fn height<T: Scalar>(&self, x: T, y: T) -> Result<T, GroundError> {
        self.covers(x.re(), y.re())?;
        Ok(self.surface(x, y)[0])
    }

    /// Gradient (H_X, H_Y) at (x, y).
    pub fn gradient<T: Scalar>(&self, x: T, y: T) -> Result<(T, T), GroundError> {
        self.covers(x.re(), y.re())?;
        let s = self.surface(x, y);
        Ok((s[1], s[2]))
    }

    /// Unit normal n = (−H_X, −H_Y, 1)/√(1 + H_X² + H_Y²) at (x, y).
    pub fn normal<T: Scalar>(&self, x: T, y: T) -> Result<Vector3<T>, GroundError> {
        self.covers(x.re(), y.re())?;
        Ok(contact::normal_of(&self.surface(x, y)))
    }

    /// Where a wheel centred at `centre` meets the ground: point, normal, distance, and
    /// the direction of its tyre force.
    pub fn contact(&self, centre: &Vector3<f64>) -> Result<Contact, GroundError> {
        contact(self, centre)
    }

    /// A canonical little-endian byte form of this ground (kind tag, then every
    /// parameter's bits), the same on every platform: what a caller hashes to name it.
    pub fn canonical_bytes(&self) -> Vec<u8> {
        bytes::encode(self)
    }
}

impl Surface for Ground {
    fn covers(&self, x: f64, y: f64) -> Result<(), GroundError> {
        Self::covers(self, x, y)
    }

    /// Height H and its gradient (H_X, H_Y) at (x, y), unchecked (see [`Ground::covers`]).
    #[inline]
    fn surface<T: Scalar>(&self, x: T, y: T) -> [T; 3] {
        let add = |a: [T; 3], r: &Option<Rough>| match r {
            None => a,
            Some(r) => {
                let b = r.surface(x, y);
                [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
            }
        };
        match self {
            Ground::Flat => [T::zero(); 3],
            Ground::Plane { plane, roughness } => add(plane.surface(x, y), roughness),
            Ground::Grid { grid, roughness } => add(grid.surface(x, y), roughness),
            Ground::Rough(r) => r.surface(x, y),
        }
    }

    /// Height, gradient and Hessian (H, H_X, H_Y, H_XX, H_XY, H_YY) at (x, y), f64,
    /// unchecked.
    #[inline]
    fn surface2(&self, x: f64, y: f64) -> [f64; 6] {
        let add = |a: [f64; 6], r: &Option<Rough>| match r {
            None => a,
            Some(r) => {
                let b = r.surface2(x, y);
                std::array::from_fn(|i| a[i] + b[i])
            }
        };
        match self {
            Ground::Flat => [0.0; 6],
            Ground::Plane { plane, roughness } => add(plane.surface2(x, y), roughness),
            Ground::Grid { grid, roughness } => add(grid.surface2(x, y), roughness),
            Ground::Rough(r) => r.surface2(x, y),
        }
    }
}

#[cfg(test)]
mod tests;
