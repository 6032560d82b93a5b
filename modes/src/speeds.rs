//! The speeds of an analysis: `--speeds FROM:TO:STEP` [m/s], every one a speed the model
//! takes, at most [`MAX_SPEEDS`] of them.

use dynamics::MAX_SPEED;

/// Most speeds one analysis takes.
pub const MAX_SPEEDS: usize = 10_000;

/// `FROM:TO:STEP` as the speeds FROM, FROM + STEP, … up to TO (within a millionth of a
/// step), or what is wrong with it.
pub fn parse(text: &str) -> anyhow::Result<Vec<f64>> {
    let parts: Vec<&str> = text.split(':').collect();
    let [from, to, step] = parts[..] else {
        anyhow::bail!("--speeds takes FROM:TO:STEP in m/s (e.g. 1:15:0.5), not `{text}`");
    };
    let num = |what: &str, s: &str| -> anyhow::Result<f64> {
        let v: f64 = s
            .trim()
            .parse()
            .map_err(|_| anyhow::anyhow!("--speeds: {what} `{s}` is not a number"))?;
        anyhow::ensure!(v.is_finite(), "--speeds: {what} `{s}` is not finite");
        Ok(v)
    };
    let (from, to, step) = (num("FROM", from)?, num("TO", to)?, num("STEP", step)?);
    anyhow::ensure!(
        from > 0.0 && to <= MAX_SPEED,
        "--speeds: the speeds must lie above 0 and at most {MAX_SPEED} m/s, not {from} to {to}"
    );
    anyhow::ensure!(to >= from, "--speeds: TO ({to}) is below FROM ({from})");
    anyhow::ensure!(step > 0.0, "--speeds: STEP must be above 0, not {step}");
    let n = ((to - from) / step + 1e-6).floor();
    anyhow::ensure!(
        n < MAX_SPEEDS as f64,
        "--speeds: {from}:{to}:{step} is {} speeds, more than {MAX_SPEEDS}",
        n + 1.0
    );
    Ok((0..=n as usize).map(|k| from + k as f64 * step).collect())
}

/// Without `--speeds`: 30 speeds from a tenth of the scenario's speed `v` to twice it
/// (at least 0.1 m/s, at most the model's limit).
pub fn around(v: f64) -> Vec<f64> {
    let lo = (0.1 * v).max(0.1);
    let hi = (2.0 * v).clamp(lo, MAX_SPEED);
    (0..30).map(|k| lo + (hi - lo) * k as f64 / 29.0).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_parse_and_bad_ones_are_named() {
        assert_eq!(parse("1:2:0.5").unwrap(), vec![1.0, 1.5, 2.0]);
        assert_eq!(parse("3:3:1").unwrap(), vec![3.0]);
        assert_eq!(parse("1:2:0.3").unwrap().len(), 4);
        for (bad, says) in [
            ("1:2", "FROM:TO:STEP"),
            ("a:2:1", "FROM `a`"),
            ("0:2:1", "above 0"),
            ("1:60:1", "at most 50"),
            ("2:1:1", "below FROM"),
            ("1:2:0", "STEP must be above 0"),
            ("1:2:-1", "STEP must be above 0"),
            ("1:2:NaN", "not finite"),
            ("0.001:50:0.000001", "more than 10000"),
        ] {
            let e = parse(bad).unwrap_err().to_string();
            assert!(e.contains(says), "{bad}: {e}");
        }
        let a = around(3.0);
        assert_eq!(a.len(), 30);
        assert!((a[0] - 0.3).abs() < 1e-12 && (a[29] - 6.0).abs() < 1e-12);
    }
}
