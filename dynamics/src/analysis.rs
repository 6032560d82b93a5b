//! Post-processing of time series: fluctuation and period over the steady part, as the
//! paper reports them (docs/model.md §7).

/// Peak-to-peak range max − min (zero for an empty series).
pub fn peak_to_peak(x: &[f64]) -> f64 {
    if x.is_empty() {
        return 0.0;
    }
    let (lo, hi) = x
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| {
            (lo.min(v), hi.max(v))
        });
    hi - lo
}

/// Mean period from the upward crossings of the mean, linearly interpolated; `None`
/// with fewer than two crossings.
pub fn period(t: &[f64], x: &[f64]) -> Option<f64> {
    let n = x.len().min(t.len());
    if n < 3 {
        return None;
    }
    let mean = x[..n].iter().sum::<f64>() / n as f64;
    // Hysteresis of 5 % of the range keeps noise at the mean from counting as crossings.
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
    }
}
