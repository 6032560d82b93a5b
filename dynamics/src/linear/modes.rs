//! The modes of the train about its steady straight run (docs/model.md §13): the
//! eigenvalues of the exact Jacobian restricted to the states the equations read, each
//! with its right and left eigenvector and a name from its dominant motions.

use super::names::{self, Part};
use super::steady::{self, About, Steady};
use super::tangent::Tangent;
use super::turn;
use crate::error::DynamicsError;
use crate::forces::ForceSwitches;
use crate::ground::World;
use crate::unit::{Dof, UnitModel};
use nalgebra::{Complex, DMatrix, DVector};
use serde::{Deserialize, Serialize};

/// An eigenvalue this small against the Jacobian's largest entry is a symmetry's (turning
/// the whole train, coasting on): neutral, not a mode that decays or grows.
const NEUTRAL: f64 = 1e-9;

/// The Schur decomposition's iterations at most, and the balancing's sweeps.
const SCHUR_ITERATIONS: usize = 10_000;
const BALANCE_SWEEPS: usize = 100;

/// One mode: an eigenvalue λ of the linearised train and its shape.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Mode {
    /// λ = re + i im [1/s]; of a complex pair, the one with im > 0.
    pub re: f64,
    pub im: f64,
    /// The damped frequency im / 2π and the undamped |λ| / 2π [Hz].
    pub frequency: f64,
    pub natural: f64,
    /// The damping ratio ζ = −re / |λ| (1 or −1 for a real λ).
    pub damping: f64,
    /// The name from the dominant motion ("pitch of hopper"), `neutral` for a symmetry's.
    pub name: String,
    /// The dominant motion: which unit, and how it moves (`None` where that is not a
    /// rigid-body motion: a governor, a wheel's spin, a tyre's lag).
    pub unit: Option<usize>,
    pub dof: Option<Dof>,
    /// Whether λ is a symmetry's zero.
    pub neutral: bool,
    /// The right eigenvector over the train's state (zero off the states read), scaled so
    /// that its largest displacement amplitude is 1 m.
    #[serde(skip)]
    pub shape: Vec<Complex<f64>>,
    /// The left eigenvector w, w^H J = λ w^H, scaled so that w^H shape = 1: the mode's
    /// coordinate in a small motion δy is η = w^H δy, which evolves as e^{λt}.
    #[serde(skip)]
    pub left: Vec<Complex<f64>>,
}

impl Mode {
    /// λ as a complex number.
    pub fn eigenvalue(&self) -> Complex<f64> {
        Complex::new(self.re, self.im)
    }

    /// Whether the mode grows (a positive real part beyond roundoff).
    pub fn unstable(&self) -> bool {
        !self.neutral && self.re > NEUTRAL * self.eigenvalue().norm().max(1.0)
    }
}

/// The modes of a train at one speed, about its steady straight run.
#[derive(Clone, Debug)]
pub struct Analysis {
    pub speed: f64,
    pub steady: Steady,
    /// The Jacobian over the states read (`steady.read`), rows and columns in that order.
    pub jacobian: DMatrix<f64>,
    /// Ordered by undamped frequency, then by real part.
    pub modes: Vec<Mode>,
}

impl Analysis {
    /// The mode closest to instability: the largest real part of a mode not neutral.
    pub fn least_stable(&self) -> Option<&Mode> {
        (self.modes.iter().filter(|m| !m.neutral)).max_by(|a, b| a.re.total_cmp(&b.re))
    }
}

/// The modes of `units` (named by `names`) at `speed` [m/s] under `forces` in `world`,
/// about the steady straight run or turn there (docs/model.md §13).
pub fn analyse(
    units: &[UnitModel],
    forces: ForceSwitches,
    world: &World,
    speed: f64,
    about: About,
    names: &[String],
) -> Result<Analysis, DynamicsError> {
    if names.len() != units.len() {
        return Err(DynamicsError::Modes(format!(
            "{} names for {} units: the modes are named after the units, one name each",
            names.len(),
            units.len()
        )));
    }
    let (steady, a) = match about {
        About::Straight => {
            let steady = steady::straight(units, forces, world, speed)?;
            let mut eq = Tangent::new(&steady.units, forces, world)?;
            let read = &steady.read;
            let full = eq.jacobian(0.0, &steady.y, read)?;
            let a = DMatrix::from_fn(read.len(), read.len(), |i, j| full[(read[i], j)]);
            (steady, a)
        }
        About::Turn => {
            let steady = turn::turn(units, forces, world, speed)?;
            let a = turn::linearised(&steady, forces, world)?;
            (steady, a)
        }
    };
    let read = &steady.read;
    if let Some(k) = a.iter().position(|x| !x.is_finite()) {
        return Err(DynamicsError::Modes(format!(
            "the Jacobian at the steady run at {speed} m/s has a value that is not finite \
             (entry {k})"
        )));
    }
    let labels = names::labels(&steady.units);
    let scale = a.amax();
    let (balanced, d) = balance(&a);
    let schur = nalgebra::linalg::Schur::try_new(balanced.clone(), 1e-15, SCHUR_ITERATIONS)
        .ok_or_else(|| {
            DynamicsError::Modes(format!("at {speed} m/s the eigenvalues did not converge"))
        })?;
    let mut modes = Vec::new();
    for lambda in schur.complex_eigenvalues().iter() {
        if lambda.im < 0.0 {
            continue;
        }
        let (v, w) = vectors(&balanced, &d, *lambda);
        let mut shape = vec![Complex::new(0.0, 0.0); steady.y.len()];
        let mut left = shape.clone();
        for (k, &i) in read.iter().enumerate() {
            shape[i] = v[k];
            left[i] = w[k];
        }
        modes.push(mode(*lambda, shape, left, &labels, names, scale));
    }
    modes.sort_by(|a, b| (a.natural.total_cmp(&b.natural)).then(a.re.total_cmp(&b.re)));
    Ok(Analysis {
        speed,
        steady,
        jacobian: a,
        modes,
    })
}

/// The mode of eigenvalue λ with right and left vectors `shape`, `left` (w^H v = 1): its
/// shape scaled to a largest displacement of 1 m, its name from its parts.
fn mode(
    lambda: Complex<f64>,
    mut shape: Vec<Complex<f64>>,
    mut left: Vec<Complex<f64>>,
    labels: &[Option<names::Label>],
    names: &[String],
    scale: f64,
) -> Mode {
    let norm = lambda.norm();
    let neutral = norm <= NEUTRAL * scale;
    let parts = names::amplitudes(labels, &shape, lambda);
    let biggest = parts.first().map_or(1.0, |p| p.1).max(f64::MIN_POSITIVE);
    for x in &mut shape {
        *x /= biggest;
    }
    for x in &mut left {
        *x *= biggest;
    }
    let (unit, dof) = match names::dominant(&parts) {
        Some((Part::Body(i, d), _)) if !neutral => (Some(i), Some(d)),
        _ => (None, None),
    };
    let name = if neutral {
        "neutral".into()
    } else {
        names::name(&parts, names)
    };
    Mode {
        re: lambda.re,
        im: lambda.im,
        frequency: lambda.im / std::f64::consts::TAU,
        natural: norm / std::f64::consts::TAU,
        damping: if norm > 0.0 { -lambda.re / norm } else { 0.0 },
        name,
        unit,
        dof,
        neutral,
        shape,
        left,
    }
}

/// B = D⁻¹ A D with D diagonal of powers of two, rows and columns of like norms (Parlett
/// and Reinsch's balancing, as LAPACK's gebal): the eigenvalues of the train's Jacobian,
/// whose entries span from tyre stiffnesses to slips, then come to roundoff of B's norm.
fn balance(a: &DMatrix<f64>) -> (DMatrix<f64>, DVector<f64>) {
    let n = a.nrows();
    let mut b = a.clone();
    let mut d = DVector::from_element(n, 1.0);
    let mut changed = true;
    // LAPACK's sweeps end in a few; the bound only guards against a pathological matrix.
    for _ in 0..BALANCE_SWEEPS {
        if !changed {
            break;
        }
        changed = false;
        for i in 0..n {
            let c: f64 = (0..n).filter(|&j| j != i).map(|j| b[(j, i)].abs()).sum();
            let r: f64 = (0..n).filter(|&j| j != i).map(|j| b[(i, j)].abs()).sum();
            if c == 0.0 || r == 0.0 {
                continue;
            }
            let mut f = 1.0;
            let (mut c2, mut r2) = (c, r);
            while c2 < r2 / 2.0 {
                c2 *= 2.0;
                r2 /= 2.0;
                f *= 2.0;
            }
            while c2 >= r2 * 2.0 {
                c2 /= 2.0;
                r2 *= 2.0;
                f /= 2.0;
            }
            if (c2 + r2) < 0.95 * (c + r) {
                changed = true;
                d[i] *= f;
                for j in 0..n {
                    b[(i, j)] /= f;
                    b[(j, i)] *= f;
                }
            }
        }
    }
    (b, d)
}

/// The right and left eigenvectors of A = D B D⁻¹ at λ, by inverse iteration on B (and
/// Bᵀ) shifted just off λ; the left one scaled so that w^H v = 1.
fn vectors(
    b: &DMatrix<f64>,
    d: &DVector<f64>,
    lambda: Complex<f64>,
) -> (Vec<Complex<f64>>, Vec<Complex<f64>>) {
    let n = b.nrows();
    let shift = lambda + Complex::new(1e-10, 1e-10) * (1.0 + lambda.norm());
    let iterate = |m: &DMatrix<f64>, s: Complex<f64>| {
        let c = DMatrix::from_fn(n, n, |i, j| {
            Complex::new(m[(i, j)], 0.0) - if i == j { s } else { Complex::new(0.0, 0.0) }
        });
        let lu = c.lu();
        let mut x = DVector::from_fn(n, |i, _| Complex::new(1.0 + (i as f64).sqrt(), 0.3));
        for _ in 0..3 {
            if let Some(y) = lu.solve(&x) {
                let norm = y.norm();
                if norm.is_finite() && norm > 0.0 {
                    x = y / Complex::new(norm, 0.0);
                }
            }
        }
        x
    };
    // B v = λ v gives A (D v) = λ (D v); Bᵀ u = λ u gives Aᵀ (D⁻¹ u) = λ (D⁻¹ u).
    let vb = iterate(b, shift);
    let ub = iterate(&b.transpose(), shift);
    let v: Vec<Complex<f64>> = (0..n).map(|i| vb[i] * d[i]).collect();
    // w^H A = λ w^H ⇔ Aᵀ conj(w) = λ conj(w): conj(w) = D⁻¹ u.
    let wc: Vec<Complex<f64>> = (0..n).map(|i| ub[i] / d[i]).collect();
    let dot: Complex<f64> = wc.iter().zip(&v).map(|(a, b)| a * b).sum();
    let w = wc.iter().map(|x| (x / dot).conj()).collect();
    (v, w)
}
