//! Explicit Runge–Kutta integration of each unit's state: fixed-step RK4 and adaptive
//! Dormand–Prince 5(4) with error control (Hairer, Nørsett & Wanner, *Solving ODEs I*,
//! §II.4–II.5, Table 5.2).
//!
//! Each unit integrates its own state with [`UnitIntegrator`]; the stages are coupled
//! only through the chain evaluation in between. The step-size decision needs one
//! global error norm, combined from each unit's [`ErrorSum`] in chain order, so a
//! distributed run decides exactly as the single-process run does.

use super::layout::Layout;
use serde::{Deserialize, Serialize};

/// Integration method.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Method {
    /// Classical fourth-order Runge–Kutta, fixed step.
    Rk4,
    /// Dormand–Prince 5(4), adaptive step with FSAL.
    Dopri5,
}

/// A Butcher tableau.
#[derive(Debug)]
pub struct Tableau {
    pub c: &'static [f64],
    /// Lower-triangular `a[s][j]`, j < s.
    pub a: &'static [&'static [f64]],
    pub b: &'static [f64],
    /// Error weights b − b̂ of the embedded method, if any.
    pub e: Option<&'static [f64]>,
    /// Whether the last stage is evaluated at the new state (first same as last).
    pub fsal: bool,
    /// Order of the solution, and of the error estimate's exponent.
    pub order: u32,
    /// The method's dense output (a continuous extension over the step), if any.
    pub dense: Option<Dense>,
}

/// A continuous extension y(t + θh) of a step, from its stage rates.
#[derive(Debug, Clone, Copy)]
pub enum Dense {
    /// Classical RK4's own cubic, y0 + h Σ b_j(θ) k_j with b1 = θ − 3θ²/2 + 2θ³/3,
    /// b2 = b3 = θ² − 2θ³/3, b4 = −θ²/2 + 2θ³/3 (Hairer I, §II.6): order 3, C¹ across
    /// steps, exact at both ends.
    Rk4Cubic,
    /// Dormand and Prince's of order 4, with the weights d_j of its last term.
    Dopri5(&'static [f64]),
}

impl Tableau {
    pub fn stages(&self) -> usize {
        self.c.len()
    }
}

/// Classical RK4.
pub static RK4: Tableau = Tableau {
    c: &[0.0, 0.5, 0.5, 1.0],
    a: &[&[], &[0.5], &[0.0, 0.5], &[0.0, 0.0, 1.0]],
    b: &[1.0 / 6.0, 1.0 / 3.0, 1.0 / 3.0, 1.0 / 6.0],
    e: None,
    fsal: false,
    order: 4,
    dense: Some(Dense::Rk4Cubic),
};

/// Weights of Dormand–Prince's 5th-order solution, also the last row of its `a`.
const DOPRI5_B: &[f64] = &[
    35.0 / 384.0,
    0.0,
    500.0 / 1113.0,
    125.0 / 192.0,
    -2187.0 / 6784.0,
    11.0 / 84.0,
    0.0,
];

/// Dormand–Prince 5(4).
pub static DOPRI5: Tableau = Tableau {
    c: &[0.0, 1.0 / 5.0, 3.0 / 10.0, 4.0 / 5.0, 8.0 / 9.0, 1.0, 1.0],
    a: &[
        &[],
        &[1.0 / 5.0],
        &[3.0 / 40.0, 9.0 / 40.0],
        &[44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0],
        &[
            19372.0 / 6561.0,
            -25360.0 / 2187.0,
            64448.0 / 6561.0,
            -212.0 / 729.0,
        ],
        &[
            9017.0 / 3168.0,
            -355.0 / 33.0,
            46732.0 / 5247.0,
            49.0 / 176.0,
            -5103.0 / 18656.0,
        ],
        // FSAL: the last stage is evaluated at the new state (its zero weight is skipped).
        DOPRI5_B,
    ],
    b: DOPRI5_B,
    e: Some(&[
        71.0 / 57600.0,
        0.0,
        -71.0 / 16695.0,
        71.0 / 1920.0,
        -17253.0 / 339200.0,
        22.0 / 525.0,
        -1.0 / 40.0,
    ]),
    fsal: true,
    order: 5,
    // Hairer's DOPRI5 (dense output coefficients d1 … d7).
    dense: Some(Dense::Dopri5(&[
        -12715105075.0 / 11282082432.0,
        0.0,
        87487479700.0 / 32700410799.0,
        -10690763975.0 / 1880347072.0,
        701980252875.0 / 199316789632.0,
        -1453857185.0 / 822651844.0,
        69997945.0 / 29380423.0,
    ])),
};

impl Method {
    pub fn tableau(self) -> &'static Tableau {
        match self {
            Method::Rk4 => &RK4,
            Method::Dopri5 => &DOPRI5,
        }
    }
}

/// One unit's state and stage storage.
#[derive(Clone, Debug)]
pub struct UnitIntegrator {
    y: Vec<f64>,
    ys: Vec<f64>,
    k: Vec<Vec<f64>>,
    /// Whether k[0] holds the rate at the current state (FSAL, or an output evaluation).
    k0_valid: bool,
    /// The last accepted step of a method with dense output: the state before it and
    /// its size (its stage rates are still in `k` until the next step).
    /// Kept allocated from step to step (RK4 copies into it on every step).
    y_before: Vec<f64>,
    before_h: Option<f64>,
}

/// A unit's contribution to the global error norm: Σ (err_i / sc_i)² over n components.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ErrorSum {
    pub sum_sq: f64,
    pub n: usize,
}

impl ErrorSum {
    /// Combine contributions (in chain order) into the RMS norm of Hairer's (4.11).
    pub fn norm(parts: impl IntoIterator<Item = ErrorSum>) -> f64 {
        let (s, n) = parts
            .into_iter()
            .fold((0.0, 0), |(s, n), p| (s + p.sum_sq, n + p.n));
        (s / n.max(1) as f64).sqrt()
    }
}

impl UnitIntegrator {
    pub fn new(y: Vec<f64>, stages: usize) -> Self {
        let n = y.len();
        Self {
            ys: y.clone(),
            y,
            k: vec![vec![0.0; n]; stages],
            k0_valid: false,
            y_before: Vec::new(),
            before_h: None,
        }
    }

    /// The committed state.
    pub fn state(&self) -> &[f64] {
        &self.y
    }

    /// Whether stage 0's rate at the committed state is already known.
    pub fn has_rate(&self) -> bool {
        self.k0_valid
    }

    /// The rate at the committed state, if known (FSAL, or an output evaluation): part of
    /// what a checkpoint holds, since the next step uses it instead of evaluating it.
    pub fn rate(&self) -> Option<&[f64]> {
        self.k0_valid.then(|| self.k[0].as_slice())
    }

    /// Continue from a checkpoint: its state and, if it had one, its rate there.
    pub fn resumed(y: Vec<f64>, rate: Option<Vec<f64>>, stages: usize) -> Self {
        let mut me = Self::new(y, stages);
        if let Some(k0) = rate {
            debug_assert_eq!(k0.len(), me.y.len());
            me.k[0] = k0;
            me.k0_valid = true;
        }
        me
    }

    /// The state at which stage `s` is evaluated: y + h Σ_j a_sj k_j.
    pub fn stage_state(&mut self, tab: &Tableau, s: usize, h: f64) -> &[f64] {
        if s == 0 {
            return &self.y;
        }
        self.ys.copy_from_slice(&self.y);
        for (j, &a) in tab.a[s].iter().enumerate() {
            if a != 0.0 {
                for (y, k) in self.ys.iter_mut().zip(&self.k[j]) {
                    *y += h * a * k;
                }
            }
        }
        &self.ys
    }

    /// Storage for stage `s`'s rate.
    pub fn stage_rate(&mut self, s: usize) -> &mut [f64] {
        if s == 0 {
            self.k0_valid = true;
        }
        // Another evaluation's rates: the last step's dense output is gone.
        self.before_h = None;
        &mut self.k[s]
    }

    /// Error estimate of the step just computed (embedded methods only).
    pub fn error(&self, tab: &Tableau, h: f64, tol: &Tolerance, layout: &Layout) -> ErrorSum {
        let Some(e) = tab.e else {
            return ErrorSum::default();
        };
        let mut out = ErrorSum::default();
        for i in 0..self.y.len() {
            if !layout.controls_error(i) {
                continue;
            }
            let mut ynew = self.y[i];
            let mut err = 0.0;
            for (j, k) in self.k.iter().enumerate() {
                ynew += h * tab.b[j] * k[i];
                err += h * e[j] * k[i];
            }
            let sc = tol.atol + tol.rtol * self.y[i].abs().max(ynew.abs());
            out.sum_sq += (err / sc).powi(2);
            out.n += 1;
        }
        out
    }

    /// Commit the step: y ← y + h Σ b_j k_j.
    pub fn advance(&mut self, tab: &Tableau, h: f64) {
        let last = tab.stages() - 1;
        if tab.fsal {
            // The last stage was evaluated at the new state.
            let ys = self.stage_state_owned(tab, last, h);
            let old = std::mem::replace(&mut self.y, ys);
            self.k.swap(0, last);
            self.k0_valid = true;
            if tab.dense.is_some() {
                self.y_before = old;
                self.before_h = Some(h);
            }
        } else {
            if tab.dense.is_some() {
                self.y_before.clone_from(&self.y);
                self.before_h = Some(h);
            }
            for (j, &b) in tab.b.iter().enumerate() {
                for (y, k) in self.y.iter_mut().zip(&self.k[j]) {
                    *y += h * b * k;
                }
            }
            self.k0_valid = false;
        }
    }

    fn stage_state_owned(&mut self, tab: &Tableau, s: usize, h: f64) -> Vec<f64> {
        self.stage_state(tab, s, h).to_vec()
    }

    /// The size of the last accepted step, while its dense output is at hand (until the
    /// next step's stages overwrite its rates).
    pub fn last_h(&self) -> Option<f64> {
        self.before_h
    }

    /// Dense output of the last accepted step at θ ∈ [0, 1] of it, into `out`; none when
    /// the method has none or another evaluation came since.
    ///
    /// Dormand–Prince: the continuous extension of order 4 (Hairer I, §II.6, and the
    /// coefficients of Hairer's DOPRI5 code), y(θ) = y0 + θ(Δ + (1 − θ)(B + θ(Δ − h k7 − B
    /// + (1 − θ) R))) with Δ = y1 − y0, B = h k1 − Δ, R = h Σ d_j k_j. RK4: [`Dense::Rk4Cubic`].
    pub fn dense(&self, tab: &Tableau, theta: f64, out: &mut [f64]) -> Option<()> {
        let (y0, h) = (&self.y_before, self.before_h?);
        match tab.dense? {
            Dense::Rk4Cubic => {
                let (t2, t3) = (theta * theta, theta * theta * theta);
                let b = [
                    theta - 1.5 * t2 + t3 * (2.0 / 3.0),
                    t2 - t3 * (2.0 / 3.0),
                    t2 - t3 * (2.0 / 3.0),
                    -0.5 * t2 + t3 * (2.0 / 3.0),
                ];
                for (i, o) in out.iter_mut().enumerate() {
                    let sum: f64 = (0..4).map(|j| b[j] * self.k[j][i]).sum();
                    *o = y0[i] + h * sum;
                }
            }
            Dense::Dopri5(d) => {
                let last = tab.stages() - 1;
                // After the step k[0] holds k7 (the rate at the new state) and k[last] k1.
                let k = |j: usize, i: usize| match j {
                    0 => self.k[last][i],
                    j if j == last => self.k[0][i],
                    j => self.k[j][i],
                };
                for (i, o) in out.iter_mut().enumerate() {
                    let delta = self.y[i] - y0[i];
                    let b = h * k(0, i) - delta;
                    let c = delta - h * k(last, i) - b;
                    let r: f64 = h * (0..=last).map(|j| d[j] * k(j, i)).sum::<f64>();
                    *o = y0[i]
                        + theta * (delta + (1.0 - theta) * (b + theta * (c + (1.0 - theta) * r)));
                }
            }
        }
        Some(())
    }
}

/// Error tolerances of the adaptive method.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Tolerance {
    pub rtol: f64,
    pub atol: f64,
}

impl Default for Tolerance {
    fn default() -> Self {
        Self {
            rtol: 1e-6,
            atol: 1e-8,
        }
    }
}

/// Step-size controller (Hairer I, (4.12) and (4.13)).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Controller {
    pub h_min: f64,
    pub h_max: f64,
}

/// What the controller decided about a step.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Decision {
    pub accept: bool,
    /// Step for the next attempt.
    pub h_next: f64,
}

impl Controller {
    /// The decision on a step of h from every unit's part of the error, in chain order
    /// (the one place it is made, in process and distributed alike), and the norm;
    /// a method without an error estimate accepts every step as it is.
    pub fn judge(
        &self,
        tab: &Tableau,
        parts: impl IntoIterator<Item = ErrorSum>,
        h: f64,
    ) -> (Decision, f64) {
        if tab.e.is_none() {
            return (
                Decision {
                    accept: true,
                    h_next: h,
                },
                0.0,
            );
        }
        let err = ErrorSum::norm(parts);
        (self.decide(tab, err, h), err)
    }

    pub fn decide(&self, tab: &Tableau, err: f64, h: f64) -> Decision {
        let exponent = 1.0 / tab.order as f64;
        let factor = if err == 0.0 {
            5.0
        } else if err.is_nan() {
            0.2
        } else {
            (0.9 * err.powf(-exponent)).clamp(0.2, 5.0)
        };
        let accept = err <= 1.0 || h <= self.h_min;
        let factor = if accept { factor } else { factor.min(1.0) };
        Decision {
            accept,
            // min then max rather than clamp: no panic even if h_max < h_min.
            h_next: (h * factor).min(self.h_max).max(self.h_min),
        }
    }
}
