//! ISO 8608 roughness: a random surface from a class and a seed (docs/model.md §11).
//!
//! The standard gives the displacement PSD of a profile, G_d(n) = G_d(n0) (n/n0)⁻²,
//! n0 = 0.1 cycles/m, G_d(n0) = 16 · 4^k × 10⁻⁶ m³ for class k = A (0) … H (7). The
//! surface is isotropic: its two-sided 2-D PSD is S(κ) = G_d(n0) n0² / (4 κ³) in the
//! radial frequency κ, whose profile along every direction has exactly the one-sided PSD
//! G_d(n) (∫ S(√(n² + m²)) dm = 2C/n² for S = C κ⁻³, and G = 2 × the two-sided). It is a
//! sum of [`HARMONICS`] cosines, one per radial band of 1/8 octave from [`BAND_LOW`]
//! (eight octaves, 0.011–2.816 cycles/m: ISO 8608's range, wavelengths 91 m to 0.36 m,
//! no shorter than a tyre's contact patch), each with the band's variance
//! V = 2π ∫ S κ dκ = (π/2) G_d(n0) n0² (1/κ_lo − 1/κ_hi), a random frequency in the band,
//! a random direction and a random phase.
//!
//! Determinism: the generator is [`SplitMix64`]; bands, amplitudes and directions use
//! only +, −, ×, / and √ (IEEE 754 rounds them the same everywhere), and so does the
//! evaluation's sine and cosine (`trig.rs`, not the platform's libm): every node agrees to
//! the bit.

use super::prng::SplitMix64;
use super::{trig, Surface};
use crate::scalar::Scalar;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;
use std::sync::Arc;

/// ISO 8608's reference spatial frequency n0 [cycles/m].
pub const N0: f64 = 0.1;
/// Lowest radial frequency of the sum [cycles/m].
pub const BAND_LOW: f64 = 0.011;
/// Ratio of one band's edges: 2^(1/8), an eighth of an octave.
pub const BAND_RATIO: f64 = 1.090_507_732_665_257_7;
/// Number of harmonics (bands): eight octaves of eight bands.
pub const HARMONICS: usize = 64;

/// An ISO 8608 road class, A (very good) to H (very poor).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum IsoClass {
    A,
    B,
    C,
    D,
    E,
    F,
    G,
    H,
}

impl IsoClass {
    pub const ALL: [IsoClass; 8] = [
        IsoClass::A,
        IsoClass::B,
        IsoClass::C,
        IsoClass::D,
        IsoClass::E,
        IsoClass::F,
        IsoClass::G,
        IsoClass::H,
    ];

    /// The class's geometric mean G_d(n0) [m³]: 16 · 4^k × 10⁻⁶.
    pub fn reference_psd(self) -> f64 {
        16e-6 * f64::from(1u32 << (2 * self as u32))
    }

    /// The class from its letter (either case).
    pub fn from_letter(s: &str) -> Option<IsoClass> {
        let up = s.trim().to_ascii_uppercase();
        IsoClass::ALL.into_iter().find(|c| format!("{c:?}") == up)
    }
}

/// One cosine of the sum: A cos(k·x + φ), k in rad/m.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Harmonic {
    pub kx: f64,
    pub ky: f64,
    pub phase: f64,
    pub amplitude: f64,
}

/// A rough surface of an ISO class from a seed.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(from = "RoughSpec", into = "RoughSpec")]
pub struct Rough {
    spec: RoughSpec,
    harmonics: Arc<[Harmonic]>,
    /// The same, by component in blocks of [`BLOCK`], for the f64 evaluation.
    blocks: Arc<[Block]>,
}

/// Harmonics evaluated together (their sines and cosines vectorise).
const BLOCK: usize = 8;
const _: () = assert!(HARMONICS.is_multiple_of(BLOCK));

/// [`BLOCK`] harmonics by component.
#[derive(Clone, Copy, Debug)]
struct Block {
    kx: [f64; BLOCK],
    ky: [f64; BLOCK],
    phase: [f64; BLOCK],
    amplitude: [f64; BLOCK],
}

impl PartialEq for Rough {
    fn eq(&self, other: &Self) -> bool {
        self.spec == other.spec
    }
}

/// A rough surface as configured.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RoughSpec {
    pub class: IsoClass,
    pub seed: u64,
}

impl From<RoughSpec> for Rough {
    fn from(s: RoughSpec) -> Self {
        Rough::new(s.class, s.seed)
    }
}

impl From<Rough> for RoughSpec {
    fn from(r: Rough) -> Self {
        r.spec
    }
}

impl Rough {
    /// The surface of `class` drawn from `seed`.
    pub fn new(class: IsoClass, seed: u64) -> Self {
        let mut rng = SplitMix64::new(seed);
        let g0 = class.reference_psd();
        let mut lo = BAND_LOW;
        let harmonics = (0..HARMONICS)
            .map(|_| {
                let hi = lo * BAND_RATIO;
                let variance = 0.5 * PI * g0 * N0 * N0 * (1.0 / lo - 1.0 / hi);
                let kappa = lo + rng.unit() * (hi - lo);
                // A direction uniform on the circle: a point uniform in the unit disc.
                let (ex, ey) = loop {
                    let x = 2.0 * rng.unit() - 1.0;
                    let y = 2.0 * rng.unit() - 1.0;
                    let r2 = x * x + y * y;
                    if r2 > 1e-6 && r2 <= 1.0 {
                        let r = r2.sqrt();
                        break (x / r, y / r);
                    }
                };
                let k = 2.0 * PI * kappa;
                let h = Harmonic {
                    kx: k * ex,
                    ky: k * ey,
                    phase: 2.0 * PI * rng.unit(),
                    amplitude: (2.0 * variance).sqrt(),
                };
                lo = hi;
                h
            })
            .collect::<Vec<Harmonic>>();
        let blocks = harmonics
            .chunks(BLOCK)
            .map(|c| Block {
                kx: std::array::from_fn(|i| c[i].kx),
                ky: std::array::from_fn(|i| c[i].ky),
                phase: std::array::from_fn(|i| c[i].phase),
                amplitude: std::array::from_fn(|i| c[i].amplitude),
            })
            .collect();
        Self {
            spec: RoughSpec { class, seed },
            harmonics: harmonics.into(),
            blocks,
        }
    }

    pub fn spec(&self) -> RoughSpec {
        self.spec
    }

    /// Highest radial frequency of the sum [cycles/m] (the top band's upper edge).
    pub fn band_high() -> f64 {
        (0..HARMONICS).fold(BAND_LOW, |f, _| f * BAND_RATIO)
    }

    /// The surface's variance over its band, (π/2) G_d(n0) n0² (1/κ_lo − 1/κ_hi) [m²]:
    /// the closed form of ∫∫ S d²κ.
    pub fn band_variance(class: IsoClass) -> f64 {
        0.5 * PI * class.reference_psd() * N0 * N0 * (1.0 / BAND_LOW - 1.0 / Self::band_high())
    }

    /// Bounds of the roughness's slope and curvature, Σ A |k| and Σ A |k|² (triangle
    /// inequality over the harmonics): what the contact's error bound takes.
    pub fn slope_curvature_bounds(&self) -> (f64, f64) {
        self.harmonics.iter().fold((0.0, 0.0), |(s, c), h| {
            let k2 = h.kx * h.kx + h.ky * h.ky;
            (s + h.amplitude * k2.sqrt(), c + h.amplitude * k2)
        })
    }
}

impl Surface for Rough {
    /// Height and gradient of the roughness at (x, y).
    #[inline]
    fn surface<T: Scalar>(&self, x: T, y: T) -> [T; 3] {
        let mut out = [T::zero(); 3];
        for h in self.harmonics.iter() {
            let (s, c) = trig::sin_cos_of(x * T::c(h.kx) + y * T::c(h.ky) + T::c(h.phase));
            out[0] += c * T::c(h.amplitude);
            let s = s * T::c(h.amplitude);
            out[1] -= s * T::c(h.kx);
            out[2] -= s * T::c(h.ky);
        }
        out
    }

    /// Height, gradient and Hessian (H, H_X, H_Y, H_XX, H_XY, H_YY) at (x, y): one sine
    /// and cosine per harmonic.
    #[inline]
    fn surface2(&self, x: f64, y: f64) -> [f64; 6] {
        let mut o = [0.0; 6];
        for b in self.blocks.iter() {
            let arg: [f64; BLOCK] = std::array::from_fn(|i| x * b.kx[i] + y * b.ky[i] + b.phase[i]);
            let (s, c) = trig::sin_cos_many(&arg);
            for i in 0..BLOCK {
                let (s, c) = (s[i] * b.amplitude[i], c[i] * b.amplitude[i]);
                let (kx, ky) = (b.kx[i], b.ky[i]);
                o[0] += c;
                o[1] -= s * kx;
                o[2] -= s * ky;
                o[3] -= c * kx * kx;
                o[4] -= c * kx * ky;
                o[5] -= c * ky * ky;
            }
        }
        o
    }
}
