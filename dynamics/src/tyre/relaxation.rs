//! First-order relaxation of a slip (docs/model.md §12): the tyre builds up its force
//! over a rolled distance σ, the relaxation length,
//!
//!   σ ḋ + |v_x| d = |v_x| s,
//!
//! d the slip the force law sees, s the slip of the kinematics, v_x the centre's forward
//! speed. In distance rolled x it is dd/dx = (s − d)/σ: the force lags the slip by σ
//! whatever the speed, and at a standstill d holds, so that low speeds stay well posed.

use crate::scalar::Scalar;

/// ḋ of a relaxed slip `relaxed` towards the kinematic slip `slip`, rolling at forward
/// speed `forward` [m/s] with relaxation length `length` [m] (0: no lag, d = s, which
/// a caller takes instead of integrating).
pub fn relaxation_rate<T: Scalar>(relaxed: T, slip: T, forward: T, length: f64) -> T {
    forward.abs() * (slip - relaxed) / T::c(length)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// At constant speed and slip the relaxed slip approaches it as 1 − e^(−x/σ) in the
    /// distance x rolled (RK4 in small steps, to 1e-9).
    #[test]
    fn the_relaxed_slip_follows_the_exponential_of_the_distance_rolled() {
        let (v, s, sigma, h) = (3.0, 0.05, 0.6, 1e-3);
        let mut d = 0.0;
        let f = |d: f64| relaxation_rate(d, s, v, sigma);
        for k in 1..=2000 {
            let (k1, k2) = (f(d), f(d + 0.5 * h * f(d)));
            let k3 = f(d + 0.5 * h * k2);
            let k4 = f(d + h * k3);
            d += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
            let x = v * k as f64 * h;
            assert!(
                (d - s * (1.0 - (-x / sigma).exp())).abs() < 1e-9,
                "at x = {x}"
            );
        }
        assert_eq!(relaxation_rate(0.02, s, 0.0, sigma), 0.0, "holds at rest");
    }
}
