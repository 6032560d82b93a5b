//! The steady turn (docs/model.md §13). The Krylov angles tilt a body about world axes
//! (R = R_Y(β) R_X(α) R_Z(γ)): in a turn a unit's roll and pitch about its own heading
//! hold while its α and β go round with the heading, so a steady turn is no fixed point
//! in them. In heading-outermost angles, R = R_Z(ψ) R_Y(θ) R_X(φ), it is one but for the
//! headings, which all turn at the yaw rate Ω; and as the equations on level ground do
//! not change when every heading turns by one angle, the headings relative to the
//! leader's make the steady turn a fixed point. The rates in these angles follow from
//! the Krylov ones through the body's angular velocity, exactly, in any scalar.

use super::steady::{self, About, Steady, MAX_ITERATIONS, TOLERANCE};
use super::tangent::{passes, Tangent};
use crate::error::DynamicsError;
use crate::forces::ForceSwitches;
use crate::ground::World;
use crate::krylov;
use crate::scalar::{Outer, Scalar};
use crate::unit::{Steering, Unit, UnitModel};
use nalgebra::{DMatrix, DVector, Matrix3, Vector3};
use num_dual::Dual64;

/// Steps from straight running to the turn's steering, each solved by Newton's method
/// from the last: continuation, so that each starts close to its answer.
const CONTINUATION: usize = 8;

/// R = R_Z(ψ) R_Y(θ) R_X(φ) of z = (φ, θ, ψ).
fn rotation<T: Scalar>(z: &Vector3<T>) -> Matrix3<T> {
    let (sf, cf) = z.x.sin_cos();
    let (st, ct) = z.y.sin_cos();
    let (sp, cp) = z.z.sin_cos();
    let (o, n) = (T::one(), T::zero());
    let rz = Matrix3::new(cp, -sp, n, sp, cp, n, n, n, o);
    let ry = Matrix3::new(ct, n, st, n, o, n, -st, n, ct);
    let rx = Matrix3::new(o, n, n, n, cf, -sf, n, sf, cf);
    rz * ry * rx
}

/// The Krylov angles (α, β, γ) of a rotation: R₂₃ = −sin α, (R₂₁, R₂₂) = cos α (sin γ,
/// cos γ), (R₁₃, R₃₃) = cos α (sin β, cos β).
fn krylov_of<T: Scalar>(r: &Matrix3<T>) -> Vector3<T> {
    Vector3::new(
        (-r[(1, 2)]).asin(),
        r[(0, 2)].atan2(r[(2, 2)]),
        r[(1, 0)].atan2(r[(1, 1)]),
    )
}

/// The heading-outermost angles (φ, θ, ψ) of a rotation.
fn outer_of(r: &Matrix3<f64>) -> Vector3<f64> {
    Vector3::new(
        r[(2, 1)].atan2(r[(2, 2)]),
        (-r[(2, 0)]).asin(),
        r[(1, 0)].atan2(r[(0, 0)]),
    )
}

/// ż of heading-outermost angles z from the body's angular velocity ω (body axes).
fn outer_rates<T: Scalar>(z: &Vector3<T>, w: &Vector3<T>) -> Vector3<T> {
    let (sf, cf) = z.x.sin_cos();
    let (st, ct) = z.y.sin_cos();
    let turn = w.y * sf + w.z * cf;
    Vector3::new(w.x + turn * st / ct, w.y * cf - w.z * sf, turn / ct)
}

/// Where each unit's angle triple starts in the train's state.
pub(crate) fn angle_starts(eq: &Tangent) -> Vec<usize> {
    (eq.links().iter().enumerate())
        .map(|(i, l)| eq.offset(i) + l.unit().heading_coord() - 2)
        .collect()
}

/// The train's state in Krylov angles from one in heading-outermost angles (and back,
/// [`to_outer`]): the angle triples converted, everything else as it is.
fn to_krylov<T: Scalar>(starts: &[usize], z: &[T]) -> Vec<T> {
    let mut y = z.to_vec();
    for &k in starts {
        let a = krylov_of(&rotation(&Vector3::new(z[k], z[k + 1], z[k + 2])));
        y[k..k + 3].copy_from_slice(a.as_slice());
    }
    y
}

/// [`to_krylov`]'s inverse.
pub(crate) fn to_outer(starts: &[usize], y: &[f64]) -> Vec<f64> {
    let mut z = y.to_vec();
    for &k in starts {
        let r = krylov::rotation(&Vector3::new(y[k], y[k + 1], y[k + 2]));
        z[k..k + 3].copy_from_slice(outer_of(&r).as_slice());
    }
    z
}

/// The train's rates in heading-outermost angles: the Krylov state's rates, each angle
/// triple's through the body's angular velocity.
pub(crate) fn rates<T: Outer>(
    links: &mut [crate::chain::Link<T>],
    offsets: &[usize],
    starts: &[usize],
    z: &[T],
) -> Result<Vec<T>, DynamicsError> {
    let y = to_krylov(starts, z);
    let mut dy = vec![T::zero(); y.len()];
    passes(links, offsets, 0.0, &y, &mut dy)?;
    for &k in starts {
        let a = Vector3::new(y[k], y[k + 1], y[k + 2]);
        let w = krylov::body_rate(&a, &Vector3::new(dy[k], dy[k + 1], dy[k + 2]));
        let dz = outer_rates(&Vector3::new(z[k], z[k + 1], z[k + 2]), &w);
        dy[k..k + 3].copy_from_slice(dz.as_slice());
    }
    Ok(dy)
}

/// The steady turn of `units` at `speed` [m/s] and the leader's constant steering, under
/// `forces` in `world` (docs/model.md §13): from the straight run, the steering raised in
/// [`CONTINUATION`] steps, each a Newton solve of every read rate in heading-outermost
/// angles, the headings' relative to the leader's, the leader's heading held.
pub fn turn(
    units: &[UnitModel],
    forces: ForceSwitches,
    world: &World,
    speed: f64,
) -> Result<Steady, DynamicsError> {
    let angle = match units[0].steering() {
        Some(Steering::Constant { angle }) => *angle,
        other => {
            return Err(DynamicsError::Modes(format!(
                "a steady turn needs the leader's steering constant (law = \"constant\"), \
                 not {other:?}"
            )))
        }
    };
    let straight = steady::straight(units, forces, world, speed)?;
    let mut units = straight.units.clone();
    let mut eq = Tangent::new(&units, forces, world)?;
    let starts = angle_starts(&eq);
    let heads = headings(&eq);
    let read: Vec<usize> = straight
        .read
        .iter()
        .copied()
        .filter(|&i| i != heads[0])
        .collect();
    let mut z = to_outer(&starts, &straight.y);
    let mut iterations = 0;
    let mut residual = 0.0;
    for k in 1..=CONTINUATION {
        let at = angle * k as f64 / CONTINUATION as f64;
        if let Some(s) = units[0].steering_mut() {
            *s = Steering::Constant { angle: at };
        }
        eq = Tangent::new(&units, forces, world)?;
        let mut f = reduced(
            &rates(&mut eq.values, &eq.offsets, &starts, &z)?,
            &read,
            &heads,
        );
        let scale = f.amax().max(1.0);
        let mut n = 0;
        while f.amax() > TOLERANCE * scale {
            if n == MAX_ITERATIONS {
                return Err(DynamicsError::Modes(format!(
                    "no steady turn at {speed} m/s and steering {at} rad: after \
                     {MAX_ITERATIONS} Newton steps a rate is still {:.3e}",
                    f.amax()
                )));
            }
            let j = jacobian(&mut eq, &starts, &z, &read, &heads)?;
            let step = j.lu().solve(&f).ok_or_else(|| {
                DynamicsError::Modes(format!(
                    "the steady turn at {speed} m/s and steering {at} rad: a singular Jacobian"
                ))
            })?;
            for (c, &i) in read.iter().enumerate() {
                z[i] -= step[c];
            }
            f = reduced(
                &rates(&mut eq.values, &eq.offsets, &starts, &z)?,
                &read,
                &heads,
            );
            n += 1;
        }
        iterations += n;
        residual = f.amax();
    }
    let y = to_krylov(&starts, &z);
    let yaw_rate = rates(&mut eq.values, &eq.offsets, &starts, &z)?[heads[0]];
    steady::held_speed(&units, forces, y[units[0].coords()], speed, "turn")?;
    Ok(Steady {
        about: About::Turn,
        units,
        y,
        read,
        yaw_rate,
        residual,
        iterations,
    })
}

/// Each unit's heading in the train's state.
fn headings(eq: &Tangent) -> Vec<usize> {
    (eq.links().iter().enumerate())
        .map(|(i, l)| eq.offset(i) + l.unit().heading_coord())
        .collect()
}

/// The rates `rows` keeps, a unit's heading rate less the leader's.
fn reduced(g: &[f64], rows: &[usize], heads: &[usize]) -> DVector<f64> {
    DVector::from_iterator(
        rows.len(),
        (rows.iter()).map(|&i| {
            if heads.contains(&i) {
                g[i] - g[heads[0]]
            } else {
                g[i]
            }
        }),
    )
}

/// The reduced equations' Jacobian at z over `keep` (rows and columns, headings' rows
/// relative to the leader's), exactly: one dual evaluation per column.
pub(crate) fn jacobian(
    eq: &mut Tangent,
    starts: &[usize],
    z: &[f64],
    keep: &[usize],
    heads: &[usize],
) -> Result<DMatrix<f64>, DynamicsError> {
    let mut out = DMatrix::zeros(keep.len(), keep.len());
    let mut zd: Vec<Dual64> = z.iter().map(|&x| Dual64::from(x)).collect();
    for (c, &j) in keep.iter().enumerate() {
        zd[j].eps = 1.0;
        let g = rates(&mut eq.slopes, &eq.offsets, starts, &zd)?;
        zd[j].eps = 0.0;
        let lead = g[heads[0]].eps;
        for (r, &i) in keep.iter().enumerate() {
            out[(r, c)] = if heads.contains(&i) {
                g[i].eps - lead
            } else {
                g[i].eps
            };
        }
    }
    Ok(out)
}

/// The steady turn's Jacobian and the train's state in its angles.
pub(crate) fn linearised(
    steady: &Steady,
    forces: ForceSwitches,
    world: &World,
) -> Result<DMatrix<f64>, DynamicsError> {
    let mut eq = Tangent::new(&steady.units, forces, world)?;
    let starts = angle_starts(&eq);
    let heads = headings(&eq);
    let z = to_outer(&starts, &steady.y);
    jacobian(&mut eq, &starts, &z, &steady.read, &heads)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The two angle sets describe one rotation, and the rates one angular velocity.
    #[test]
    fn the_angles_and_their_rates_convert_both_ways() {
        let a = Vector3::new(0.03, -0.05, 2.4);
        let r = krylov::rotation(&a);
        let z = outer_of(&r);
        assert!((rotation(&z) - r).amax() < 1e-15);
        assert!((krylov_of(&r) - a).amax() < 1e-15);
        let rates = Vector3::new(0.2, -0.1, 0.35);
        let w = krylov::body_rate(&a, &rates);
        let dz = outer_rates(&z, &w);
        // The same rotation a moment later, by either set of rates.
        let h = 1e-7;
        let later = krylov::rotation(&(a + rates * h));
        let by_z = rotation(&(z + dz * h));
        assert!((later - by_z).amax() < 1e-13, "{}", (later - by_z).amax());
    }
}
