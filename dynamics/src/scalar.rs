//! The scalar type the kinematics is written over, and the small products of it.
//!
//! Every kinematic function is generic over [`Scalar`], so the same code runs on `f64`
//! for values and on `num_dual::Dual64` for exact partial velocities (docs/model.md §5).
//!
//! [`mul`], [`tr_mul`] and [`mat_mul`] are nalgebra's 3 × 3 products (`m * v`,
//! `m.transpose() * v`, `a * b`) written out: the same operations in the same order, so
//! the same bits, without the generic path's products by one (`1 · m_ij · v_j + 1 · y_i`,
//! exact but not free: on dual numbers they were the largest cost of an evaluation).

use nalgebra::{Matrix3, RealField, SMatrix, SVector, Vector3};
use num_dual::{Derivative, Dual64, DualSVec64, HyperDualSVec64};

/// A real field usable by value: `f64` or a dual number.
pub trait Scalar: RealField + Copy {
    /// Lift a constant into the scalar type (derivative part zero).
    #[inline]
    fn c(x: f64) -> Self {
        Self::from_subset(&x)
    }

    /// The real part (the value itself for `f64`): where a cell of a height grid is
    /// chosen, a decision that carries no derivative.
    #[inline]
    fn re(&self) -> f64 {
        nalgebra::convert_ref_unchecked::<Self, f64>(self)
    }
}

impl<T: RealField + Copy> Scalar for T {}

/// The scalar a unit's evaluation runs in, with the dual number of its partial velocities:
/// `f64` for values (partial velocities in [`DualSVec64`]), [`Dual64`] for one directional
/// derivative of the whole evaluation (the partial velocities then in a hyper-dual number,
/// whose second dual part is their derivative along that direction: docs/model.md §13).
pub trait Outer: Scalar {
    /// A dual number of N partial-velocity directions over this scalar.
    type Dirs<const N: usize>: Scalar;

    /// `re` with the directions `dirs` (index, slope) seeded, the others zero.
    fn seed<const N: usize>(re: Self, dirs: &[(usize, Self)]) -> Self::Dirs<N>;

    /// `re` along no direction (a value the partial velocities do not vary).
    fn held<const N: usize>(re: Self) -> Self::Dirs<N>;

    /// The value part of `x`.
    fn value<const N: usize>(x: &Self::Dirs<N>) -> Self;

    /// The partial derivatives of `x` along the N directions.
    fn slopes<const N: usize>(x: &Self::Dirs<N>) -> SVector<Self, N>;
}

impl Outer for f64 {
    type Dirs<const N: usize> = DualSVec64<N>;

    #[inline]
    fn seed<const N: usize>(re: f64, dirs: &[(usize, f64)]) -> DualSVec64<N> {
        let mut e = SVector::<f64, N>::zeros();
        for &(k, v) in dirs {
            e[k] = v;
        }
        DualSVec64::new(re, Derivative::some(e))
    }

    #[inline]
    fn held<const N: usize>(re: f64) -> DualSVec64<N> {
        <DualSVec64<N> as Scalar>::c(re)
    }

    #[inline]
    fn value<const N: usize>(x: &DualSVec64<N>) -> f64 {
        x.re
    }

    #[inline]
    fn slopes<const N: usize>(x: &DualSVec64<N>) -> SVector<f64, N> {
        x.eps.0.unwrap_or_else(SVector::zeros)
    }
}

impl Outer for Dual64 {
    type Dirs<const N: usize> = HyperDualSVec64<N, 1>;

    fn seed<const N: usize>(re: Dual64, dirs: &[(usize, Dual64)]) -> HyperDualSVec64<N, 1> {
        let mut e1 = SVector::<f64, N>::zeros();
        let mut e12 = SMatrix::<f64, N, 1>::zeros();
        for &(k, v) in dirs {
            e1[k] = v.re;
            e12[k] = v.eps;
        }
        HyperDualSVec64::new(
            re.re,
            Derivative::some(e1),
            Derivative::some(SMatrix::<f64, 1, 1>::new(re.eps)),
            Derivative::some(e12),
        )
    }

    fn held<const N: usize>(re: Dual64) -> HyperDualSVec64<N, 1> {
        HyperDualSVec64::new(
            re.re,
            Derivative::none(),
            Derivative::some(SMatrix::<f64, 1, 1>::new(re.eps)),
            Derivative::none(),
        )
    }

    fn value<const N: usize>(x: &HyperDualSVec64<N, 1>) -> Dual64 {
        let eps2: SMatrix<f64, 1, 1> = x.eps2.0.unwrap_or_else(SMatrix::zeros);
        Dual64::new(x.re, eps2[0])
    }

    fn slopes<const N: usize>(x: &HyperDualSVec64<N, 1>) -> SVector<Dual64, N> {
        let e1: SVector<f64, N> = x.eps1.0.unwrap_or_else(SVector::zeros);
        let e12: SMatrix<f64, N, 1> = x.eps1eps2.0.unwrap_or_else(SMatrix::zeros);
        SVector::from_fn(|k, _| Dual64::new(e1[k], e12[k]))
    }
}

/// m v, always inlined (see [`cross`]). nalgebra sums column by column: y_i = m_i0 v_0, then y_i = m_ij v_j + y_i.
#[inline(always)]
pub fn mul<T: Scalar>(m: &Matrix3<T>, v: &Vector3<T>) -> Vector3<T> {
    Vector3::new(
        m[(0, 2)] * v[2] + (m[(0, 1)] * v[1] + m[(0, 0)] * v[0]),
        m[(1, 2)] * v[2] + (m[(1, 1)] * v[1] + m[(1, 0)] * v[0]),
        m[(2, 2)] * v[2] + (m[(2, 1)] * v[1] + m[(2, 0)] * v[0]),
    )
}

/// mᵀ v, as nalgebra's `m.transpose() * v` (the transposed matrix, then [`mul`]).
#[inline(always)]
pub fn tr_mul<T: Scalar>(m: &Matrix3<T>, v: &Vector3<T>) -> Vector3<T> {
    Vector3::new(
        m[(2, 0)] * v[2] + (m[(1, 0)] * v[1] + m[(0, 0)] * v[0]),
        m[(2, 1)] * v[2] + (m[(1, 1)] * v[1] + m[(0, 1)] * v[0]),
        m[(2, 2)] * v[2] + (m[(1, 2)] * v[1] + m[(0, 2)] * v[0]),
    )
}

/// a b, as nalgebra's `a * b`: column j is a times column j of b.
#[inline(always)]
pub fn mat_mul<T: Scalar>(a: &Matrix3<T>, b: &Matrix3<T>) -> Matrix3<T> {
    let c0 = mul(a, &b.column(0).into_owned());
    let c1 = mul(a, &b.column(1).into_owned());
    let c2 = mul(a, &b.column(2).into_owned());
    Matrix3::from_columns(&[c0, c1, c2])
}

/// a × b, as nalgebra's `a.cross(&b)` (same products in the same order), always inlined:
/// where a factor is a constant the compiler drops its zero derivative part.
#[inline(always)]
pub fn cross<T: Scalar>(a: &Vector3<T>, b: &Vector3<T>) -> Vector3<T> {
    Vector3::new(
        a.y * b.z - a.z * b.y,
        a.z * b.x - a.x * b.z,
        a.x * b.y - a.y * b.x,
    )
}

/// v s, as nalgebra's `v * s` (each component times s), always inlined (see [`cross`]).
#[inline(always)]
pub fn scale<T: Scalar>(v: &Vector3<T>, s: T) -> Vector3<T> {
    Vector3::new(v.x * s, v.y * s, v.z * s)
}

/// a b for matrices of any fixed size, as nalgebra's `a * b` (column j of the result
/// is y = a₀ b_0j, then y = a_k b_kj + y, k in order): the same bits, unrolled by the
/// compiler for the sizes of a unit's evaluation.
#[inline]
pub fn gemm<T: Scalar, const R: usize, const K: usize, const C: usize>(
    a: &SMatrix<T, R, K>,
    b: &SMatrix<T, K, C>,
) -> SMatrix<T, R, C> {
    let mut y = SMatrix::<T, R, C>::zeros();
    for j in 0..C {
        for i in 0..R {
            let mut s = a[(i, 0)] * b[(0, j)];
            for k in 1..K {
                s += a[(i, k)] * b[(k, j)]; // = a_ik b_kj + s: addition commutes
            }
            y[(i, j)] = s;
        }
    }
    y
}

/// aᵀ b, as nalgebra's `a.transpose() * b` (the transposed copy, then [`gemm`]).
#[inline]
pub fn gemm_tn<T: Scalar, const R: usize, const K: usize, const C: usize>(
    a: &SMatrix<T, K, R>,
    b: &SMatrix<T, K, C>,
) -> SMatrix<T, R, C> {
    let mut y = SMatrix::<T, R, C>::zeros();
    for j in 0..C {
        for i in 0..R {
            let mut s = a[(0, i)] * b[(0, j)];
            for k in 1..K {
                s += a[(k, i)] * b[(k, j)];
            }
            y[(i, j)] = s;
        }
    }
    y
}

#[cfg(test)]
mod tests {
    use super::*;
    use num_dual::{Derivative, DualSVec64};

    type D = DualSVec64<3>;

    fn d(re: f64, e: [f64; 3]) -> D {
        D::new(re, Derivative::some(nalgebra::SVector::from(e)))
    }

    /// Bit for bit nalgebra's products, on f64 and on dual numbers, signed zeros
    /// and constants (no derivative part) included.
    #[test]
    fn products_equal_nalgebras_to_the_bit() {
        let vals = [0.3, -1.7, 0.0, -0.0, 2.5e-3, 1.0, -4.25, 7.0e5, 1.0 / 3.0];
        let f = |k: usize| vals[k % vals.len()] * (1.0 + 0.1 * k as f64);
        let m = Matrix3::from_fn(|i, j| f(3 * i + j));
        let b = Matrix3::from_fn(|i, j| f(3 * i + j + 5));
        let v = Vector3::new(f(2), f(7), f(4));
        let same = |x: &Matrix3<f64>, y: &Matrix3<f64>| {
            x.iter()
                .zip(y.iter())
                .all(|(a, b)| a.to_bits() == b.to_bits())
        };
        let samev = |x: Vector3<f64>, y: Vector3<f64>| {
            same(
                &Matrix3::from_columns(&[x, x, x]),
                &Matrix3::from_columns(&[y, y, y]),
            )
        };
        assert!(samev(mul(&m, &v), m * v));
        assert!(samev(tr_mul(&m, &v), m.transpose() * v));
        assert!(same(&mat_mul(&m, &b), &(m * b)));
        // Dual numbers: every other entry a constant.
        let dm = Matrix3::from_fn(|i, j| {
            if (i + j) % 2 == 0 {
                D::from(f(3 * i + j))
            } else {
                d(f(3 * i + j), [f(i), -f(j), f(i + j + 1)])
            }
        });
        let dv = Vector3::new(
            d(f(1), [1.0, 0.0, -0.0]),
            D::from(f(3)),
            d(-0.0, [f(5), f(6), 0.0]),
        );
        let bits = |x: &D| {
            let e = x
                .eps
                .0
                .map(|e| e.iter().map(|y| y.to_bits()).collect::<Vec<_>>());
            (x.re.to_bits(), e)
        };
        let samed = |x: &[D], y: &[D]| x.iter().zip(y).all(|(a, b)| bits(a) == bits(b));
        assert!(samed(mul(&dm, &dv).as_slice(), (dm * dv).as_slice()));
        assert!(samed(
            tr_mul(&dm, &dv).as_slice(),
            (dm.transpose() * dv).as_slice()
        ));
        let db = dm.map(|x| x * D::from(0.7) - D::from(0.2));
        assert!(samed(mat_mul(&dm, &db).as_slice(), (dm * db).as_slice()));
        let dw = Vector3::new(
            D::from(f(8)),
            d(f(2), [0.0, f(3), -0.0]),
            d(f(4), [f(1), f(5), f(7)]),
        );
        assert!(samed(cross(&dv, &dw).as_slice(), dv.cross(&dw).as_slice()));
        for k in [dw.y, D::from(-0.0), D::from(f(6))] {
            assert!(samed(scale(&dv, k).as_slice(), (dv * k).as_slice()));
        }
        assert!(samev(
            cross(&v, &Vector3::new(f(3), f(6), f(1))),
            v.cross(&Vector3::new(f(3), f(6), f(1)))
        ));
        // f64 products of the sizes the chain uses (3 × 6 by 6, 6 × 3 by 3 × 3, ...).
        let g = |r: usize, c: usize, o: usize| {
            nalgebra::DMatrix::from_fn(r, c, |i, j| f(i * c + j + o))
        };
        let a: SMatrix<f64, 3, 6> = g(3, 6, 1).fixed_view::<3, 6>(0, 0).into_owned();
        let x: SMatrix<f64, 6, 1> = g(6, 1, 4).fixed_view::<6, 1>(0, 0).into_owned();
        let k: SMatrix<f64, 3, 3> = g(3, 3, 2).fixed_view::<3, 3>(0, 0).into_owned();
        let bits = |m: &[f64]| m.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(gemm(&a, &x).as_slice()), bits((a * x).as_slice()));
        assert_eq!(
            bits(gemm_tn(&a, &k).as_slice()),
            bits((a.transpose() * k).as_slice())
        );
        let ek = gemm_tn(&a, &k);
        assert_eq!(
            bits(gemm(&ek, &a).as_slice()),
            bits((a.transpose() * k * a).as_slice())
        );
    }
}
