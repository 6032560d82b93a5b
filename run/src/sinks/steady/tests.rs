use super::*;
use dynamics::{peak_to_peak, period};

/// A deterministic uniform noise in [−0.5, 0.5).
fn noise(seed: u64) -> impl FnMut() -> f64 {
    let mut s = seed;
    move || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    }
}

/// Rows as the summary sees them: from t = 20 s every 0.05 s, `series` noisy
/// oscillations about different means, with different periods.
fn rows(n: usize, series: usize) -> (Vec<f64>, Vec<Vec<f64>>) {
    let mut u = noise(0x9e37_79b9_7f4a_7c15);
    let t: Vec<f64> = (0..n).map(|i| 20.0 + 0.05 * i as f64).collect();
    let x = (0..series)
        .map(|k| {
            let w = 0.5 + 0.3 * k as f64;
            t.iter()
                .map(|t| k as f64 + (w * t).sin() + 0.1 * (3.1 * t).sin() + 0.02 * u())
                .collect()
        })
        .collect();
    (t, x)
}

fn feed(s: &mut Steady, t: &[f64], x: &[Vec<f64>], range: std::ops::Range<usize>) {
    for i in range {
        s.push(t[i], x.iter().map(|xs| xs[i]));
    }
}

/// Every statistic as bits, for comparing to the bit.
fn bits(s: &Steady) -> Vec<(u64, Option<u64>)> {
    (0..s.series())
        .map(|i| (s.peak_to_peak(i).to_bits(), s.period(i).map(f64::to_bits)))
        .collect()
}

#[test]
fn within_the_budget_every_statistic_is_the_slice_one() {
    let (t, x) = rows(EXACT_ROWS, 2);
    let mut s = Steady::new(2);
    assert_eq!(bits(&s), vec![(0.0f64.to_bits(), None); 2]);
    let mut done = 0;
    for upto in [1, 2, 3, 1000, 77_777, EXACT_ROWS] {
        feed(&mut s, &t, &x, done..upto);
        done = upto;
        let slices: Vec<_> = x
            .iter()
            .map(|xs| {
                let p = period(&t[..upto], &xs[..upto]);
                (peak_to_peak(&xs[..upto]).to_bits(), p.map(f64::to_bits))
            })
            .collect();
        assert_eq!(bits(&s), slices, "after {upto} rows");
        assert!(s.is_exact());
    }
    assert!(s.period(1).is_some());
    // The next row is the first one past the budget.
    s.push(1e9, [0.0, 1.0]);
    assert!(!s.is_exact());
    assert_eq!(s.rows(), EXACT_ROWS as u64 + 1);
}

/// Past the budget the period is the one of the crossings of the first rows' mean.
/// The bound of the module's note, 2·|m_B − m| / (s_min·(n − 1)), is computed here from
/// the series itself: m and m_B its whole and first-rows means, n its crossings of m,
/// s_min the least slope of a rising chord between samples that brackets both levels
/// (a lower bound on the slopes at the crossings that move). 1e-9 s is left for the
/// rounding of crossing times near t = 26 000 s (an ulp there is 4e-12 s).
///
/// The series is the harmonic scenario's shape (a 4π s oscillation, a harmonic, a
/// little noise) with its frequency modulated by ±10 % over 3000 s, so that the mean
/// period depends on which crossings are counted: leaving out those of the first rows
/// (not replaying them) would be off by far more than the bound.
#[test]
fn long_series_period_is_within_the_stated_bound() {
    let n = 4 * EXACT_ROWS;
    let mut u = noise(7);
    let t: Vec<f64> = (0..n).map(|i| 20.0 + 0.05 * i as f64).collect();
    let (w, depth, modulation) = (0.5, 0.1, 3000.0);
    let k = std::f64::consts::TAU / modulation;
    let x: Vec<f64> = t
        .iter()
        .map(|t| {
            let phase = w * t + 0.3 + w * depth / k * (1.0 - (k * t).cos());
            3.0 + 0.5 * phase.sin() + 0.05 * (3.0 * phase).sin() + 0.002 * u()
        })
        .collect();
    let mut s = Steady::new(1);
    for (&t, &v) in t.iter().zip(&x) {
        s.push(t, [v]);
    }
    assert!(!s.is_exact());
    assert_eq!(s.peak_to_peak(0).to_bits(), peak_to_peak(&x).to_bits());

    let exact = period(&t, &x).unwrap();
    let streamed = s.period(0).unwrap();
    let mean = |x: &[f64]| x.iter().sum::<f64>() / x.len() as f64;
    let (m, m_b) = (mean(&x), mean(&x[..EXACT_ROWS]));
    let mut all = Crossings::about_mean(&x);
    for (&t, &v) in t.iter().zip(&x) {
        all.push(t, v);
    }
    let (lo, hi) = (m.min(m_b), m.max(m_b));
    let s_min = x
        .windows(2)
        .filter(|w| w[0] < hi && w[1] >= lo && w[1] > w[0])
        .map(|w| (w[1] - w[0]) / 0.05)
        .fold(f64::INFINITY, f64::min);
    let bound = 2.0 * (m_b - m).abs() / (s_min * (all.count() - 1) as f64);
    let error = (streamed - exact).abs();
    println!(
        "period {streamed} s against {exact} s: off by {error:e} s, bound {bound:e} s \
         (m_B − m = {:e}, s_min = {s_min}, {} crossings)",
        m_b - m,
        all.count()
    );
    assert!(
        error <= bound + 1e-9,
        "off by {error:e} s, bound {bound:e} s"
    );
    // Without the first rows' crossings the period is another one.
    let mut later = Crossings::about_mean(&x[..EXACT_ROWS]);
    for (&t, &v) in t.iter().zip(&x).skip(EXACT_ROWS) {
        later.push(t, v);
    }
    let missed = (later.mean_period().unwrap() - exact).abs();
    println!("without the first rows' crossings: off by {missed:e} s");
    assert!(
        missed > 100.0 * (bound + 1e-9),
        "{missed:e} against {bound:e}"
    );
}

#[test]
fn resumes_from_json_to_the_same_result() {
    let (budget, n) = (1000, 4000);
    let (t, x) = rows(n, 3);
    let mut whole = Steady::with_budget(3, budget);
    feed(&mut whole, &t, &x, 0..n);
    assert!(!whole.is_exact() && whole.period(2).is_some());
    // Halfway, and at the edges of the phases: before, at and after the change.
    for cut in [0, 500, budget - 1, budget, budget + 1, n / 2] {
        let mut first = Steady::with_budget(3, budget);
        feed(&mut first, &t, &x, 0..cut);
        let json = serde_json::to_string(&first).unwrap();
        let mut resumed: Steady = serde_json::from_str(&json).unwrap();
        assert_eq!(resumed, first, "restored at row {cut}");
        feed(&mut resumed, &t, &x, cut..n);
        assert_eq!(resumed, whole, "resumed at row {cut}");
        assert_eq!(bits(&resumed), bits(&whole), "resumed at row {cut}");
    }
}

#[test]
#[should_panic(expected = "a row of 1 values for 2 series")]
fn a_short_row_is_refused() {
    Steady::new(2).push(0.0, [1.0]);
}
