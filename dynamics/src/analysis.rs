//! Post-processing of time series: fluctuation and period over the steady part, as the
//! paper reports them (docs/model.md §7). The slice functions ([`peak_to_peak`],
//! [`period`]) are built on the running forms ([`Range`], [`Crossings`]), which take
//! one sample at a time and serialise bit for bit, so that a run can keep its
//! statistics in bounded memory and resume them from a checkpoint.

use serde::{Deserialize, Serialize};

/// Hysteresis of the crossing count, as a fraction of the series' range: noise at the
/// mean does not count as crossings.
pub const HYSTERESIS: f64 = 0.05;

/// Peak-to-peak range max − min (zero for an empty series).
pub fn peak_to_peak(x: &[f64]) -> f64 {
    let mut r = Range::default();
    for &v in x {
        r.push(v);
    }
    r.peak_to_peak()
}

/// Mean period from the upward crossings of the mean, linearly interpolated; `None`
/// with fewer than two crossings.
pub fn period(t: &[f64], x: &[f64]) -> Option<f64> {
    let n = x.len().min(t.len());
    if n < 3 {
        return None;
    }
    let mut c = Crossings::about_mean(&x[..n]);
    for (&t, &x) in t.iter().zip(x) {
        c.push(t, x);
    }
    c.mean_period()
}

/// The running minimum and maximum of a series (NaN samples are passed over, as by
/// `f64::min` and `f64::max`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Range {
    #[serde(with = "crate::exact")]
    lo: f64,
    #[serde(with = "crate::exact")]
    hi: f64,
    /// Whether a sample came at all.
    any: bool,
}

impl Default for Range {
    fn default() -> Self {
        Range {
            lo: f64::INFINITY,
            hi: f64::NEG_INFINITY,
            any: false,
        }
    }
}

impl Range {
    pub fn push(&mut self, v: f64) {
        self.lo = self.lo.min(v);
        self.hi = self.hi.max(v);
        self.any = true;
    }

    /// max − min of the samples so far; zero before the first.
    pub fn peak_to_peak(&self) -> f64 {
        if self.any {
            self.hi - self.lo
        } else {
            0.0
        }
    }
}

/// The upward crossings of a level, fed one sample at a time: a crossing is counted
/// where the series passes from below the level to at or above it, once it has been
/// below `level − band` since the last one (the hysteresis), and timed by linear
/// interpolation between the two samples.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Crossings {
    #[serde(with = "crate::exact")]
    level: f64,
    #[serde(with = "crate::exact")]
    band: f64,
    armed: bool,
    /// The previous sample: its time and its value less the level.
    #[serde(with = "crate::exact")]
    prev: Option<(f64, f64)>,
    count: u64,
    /// Times of the first and the latest crossing (meaningful once counted).
    #[serde(with = "crate::exact")]
    first: f64,
    #[serde(with = "crate::exact")]
    last: f64,
}

impl Crossings {
    /// Crossings of `level` with a hysteresis `band` (both in the series' unit).
    pub fn new(level: f64, band: f64) -> Crossings {
        Crossings {
            level,
            band,
            armed: false,
            prev: None,
            count: 0,
            first: 0.0,
            last: 0.0,
        }
    }

    /// Crossings of the mean of `x`, with a band of [`HYSTERESIS`] times its range:
    /// the level and band of [`period`].
    pub fn about_mean(x: &[f64]) -> Crossings {
        let mean = x.iter().sum::<f64>() / x.len() as f64;
        Crossings::new(mean, HYSTERESIS * peak_to_peak(x))
    }

    /// The next sample, at time `t`.
    pub fn push(&mut self, t: f64, x: f64) {
        let b = x - self.level;
        if let Some((t0, a)) = self.prev {
            if b < -self.band {
                self.armed = true;
            }
            if self.armed && a < 0.0 && b >= 0.0 {
                let at = t0 + (t - t0) * (-a / (b - a));
                if self.count == 0 {
                    self.first = at;
                }
                self.last = at;
                self.count += 1;
                self.armed = false;
            }
        }
        self.prev = Some((t, b));
    }

    /// Crossings counted so far.
    pub fn count(&self) -> u64 {
        self.count
    }

    /// The level crossed.
    pub fn level(&self) -> f64 {
        self.level
    }

    /// Mean time between the first and the latest crossing; `None` before two.
    pub fn mean_period(&self) -> Option<f64> {
        (self.count >= 2).then(|| (self.last - self.first) / (self.count - 1) as f64)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn period_and_range_of_a_sine() {
        let t: Vec<f64> = (0..6000).map(|i| i as f64 * 0.01).collect();
        let x: Vec<f64> = t
            .iter()
            .map(|t| 3.0 + 0.5 * (0.5 * t + 0.3).sin() + 0.05 * (1.5 * t).sin())
            .collect();
        let p = period(&t, &x).unwrap();
        assert!((p - 4.0 * std::f64::consts::PI).abs() < 0.02, "{p}");
        assert!((peak_to_peak(&x) - 1.0).abs() < 0.11);
        assert_eq!(period(&t, &vec![1.0; 6000]), None);
        assert_eq!(peak_to_peak(&[]), 0.0);
        assert_eq!(peak_to_peak(&[f64::NAN, 2.0, f64::NAN, -1.0]), 3.0);
    }

    /// The crossing loop as it stood before the running forms (commit 3fd6266), kept
    /// here as the reference the new [`period`] must reproduce to the bit.
    fn period_before(t: &[f64], x: &[f64]) -> Option<f64> {
        let n = x.len().min(t.len());
        if n < 3 {
            return None;
        }
        let mean = x[..n].iter().sum::<f64>() / n as f64;
        let band = 0.05 * peak_to_peak(&x[..n]);
        let mut crossings = Vec::new();
        let mut armed = false;
        for i in 1..n {
            let (a, b) = (x[i - 1] - mean, x[i] - mean);
            if b < -band {
                armed = true;
            }
            if armed && a < 0.0 && b >= 0.0 {
                crossings.push(t[i - 1] + (t[i] - t[i - 1]) * (-a / (b - a)));
                armed = false;
            }
        }
        if crossings.len() < 2 {
            return None;
        }
        Some((crossings[crossings.len() - 1] - crossings[0]) / (crossings.len() - 1) as f64)
    }

    #[test]
    fn running_crossings_give_the_slice_period_to_the_bit() {
        // Noisy oscillations of several lengths, periods and noise levels, with t and x
        // of unequal length too.
        let mut seed = 0x2545_f491_4f6c_dd1d_u64;
        let mut noise = move || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let mut counted = 0;
        for case in 0..60 {
            let n = 3 + case * 97;
            let w = 0.2 + 0.05 * case as f64;
            let t: Vec<f64> = (0..n + case % 3).map(|i| 20.0 + i as f64 * 0.05).collect();
            let x: Vec<f64> = (0..n)
                .map(|i| (w * t[i]).sin() + 0.3 * (case % 4) as f64 * noise())
                .collect();
            let (now, before) = (period(&t, &x), period_before(&t, &x));
            assert_eq!(
                now.map(f64::to_bits),
                before.map(f64::to_bits),
                "case {case}"
            );
            counted += usize::from(now.is_some());
        }
        assert!(counted > 50, "most cases have a period: {counted}");
    }

    #[test]
    fn state_resumes_exactly_through_json() {
        let mut whole = Crossings::new(0.1, 0.05);
        let mut range = Range::default();
        for i in 0..500 {
            let (t, x) = (i as f64 * 0.037, (i as f64 * 0.21).sin());
            whole.push(t, x);
            range.push(x);
            if i == 250 {
                let c: Crossings =
                    serde_json::from_str(&serde_json::to_string(&whole).unwrap()).unwrap();
                let r: Range =
                    serde_json::from_str(&serde_json::to_string(&range).unwrap()).unwrap();
                assert_eq!((c, r), (whole, range));
            }
        }
        assert!(whole.count() > 10);
        let json = serde_json::to_string(&Range::default()).unwrap();
        assert_eq!(
            serde_json::from_str::<Range>(&json).unwrap(),
            Range::default()
        );
    }
}
