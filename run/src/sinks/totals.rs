//! The train-wide values of one output instant (energies, powers, works, the energy
//! balance against E(0)), from which the [`Columns`](super::Columns) table reads its
//! totals.

use dynamics::{Powers, UnitSample};

/// Power channels, in [`dynamics::PowerChannel`] order.
const CHANNELS: usize = Powers::COUNT;

/// A wheel speed ω [rad/s] in revolutions per minute.
pub fn rpm(omega: f64) -> f64 {
    omega * 60.0 / std::f64::consts::TAU
}

/// The train-wide values of one instant: sums over the units, in train order.
#[derive(Debug, Clone, PartialEq)]
pub struct Totals {
    /// E = kinetic + potential + spring [J], and its parts.
    pub energy: f64,
    pub kinetic: f64,
    pub potential: f64,
    pub spring: f64,
    /// Power [W] and work [J] of each channel.
    pub power: [f64; CHANNELS],
    pub work: [f64; CHANNELS],
    /// E(t) − E(0) − Σ work [J]: zero up to the integration error.
    pub balance: f64,
    /// Wall time minus paced time at this instant [s] (a paced run's `lateness`).
    pub lateness: f64,
    /// Each trailer's signed lateral offset from the tractor's path [m], in train order
    /// behind the tractor ([`Track`](super::track::Track)).
    pub lateral_offset: Vec<f64>,
}

impl Totals {
    /// The totals of `samples`; `e0` is E(0), or `None` at the first instant (which
    /// defines it).
    pub(super) fn new(samples: &[UnitSample], e0: Option<f64>) -> Totals {
        let sum = |f: &dyn Fn(&UnitSample) -> f64| samples.iter().map(f).sum::<f64>();
        let energy = sum(&|s| s.energy());
        let e0 = e0.unwrap_or(energy);
        let powers: Vec<[f64; CHANNELS]> = samples.iter().map(|s| s.powers.to_array()).collect();
        let works: Vec<[f64; CHANNELS]> = samples.iter().map(|s| s.work.to_array()).collect();
        let power = std::array::from_fn(|k| powers.iter().map(|p| p[k]).sum());
        let work: [f64; CHANNELS] = std::array::from_fn(|k| works.iter().map(|p| p[k]).sum());
        let mut total_work = 0.0;
        for w in work {
            total_work += w;
        }
        Totals {
            energy,
            kinetic: sum(&|s| s.kinetic),
            potential: sum(&|s| s.potential),
            spring: sum(&|s| s.spring),
            power,
            work,
            balance: energy - e0 - total_work,
            lateness: 0.0,
            lateral_offset: Vec::new(),
        }
    }
}
