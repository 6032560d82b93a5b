use super::*;

/// Two curves: a noisy oscillation, and a constant with one-row spikes.
fn rows(n: usize) -> Vec<(f64, [f64; 2])> {
    let mut s = 0x853c_49e6_748f_ea9b_u64;
    (0..n)
        .map(|i| {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            let u = (s >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
            let t = 0.05 * i as f64;
            let spike = if i % 7919 == 4321 {
                5.0 + i as f64 * 1e-4
            } else {
                0.0
            };
            (t, [(0.5 * t).sin() + 0.1 * u, 1.0 + spike])
        })
        .collect()
}

fn feed(d: &mut Decimated, rows: &[(f64, [f64; 2])]) {
    for (t, v) in rows {
        d.push(*t, *v);
    }
}

#[test]
fn a_run_of_at_most_points_rows_is_drawn_whole() {
    let input = rows(POINTS);
    let mut d = Decimated::new(2);
    for (n, (t, v)) in input.iter().enumerate() {
        d.push(*t, *v);
        if n % 997 == 0 || n + 1 == POINTS {
            for c in 0..2 {
                let whole: Vec<Point> = input[..=n]
                    .iter()
                    .enumerate()
                    .map(|(row, (t, v))| Point {
                        row: row as u64,
                        t: *t,
                        v: v[c],
                    })
                    .collect();
                assert_eq!(d.points(c), whole, "curve {c} after {} rows", n + 1);
            }
        }
    }
    assert_eq!(d.rows(), POINTS as u64);
}

#[test]
fn a_long_run_keeps_every_bucket_extreme_and_both_ends() {
    let n = 25 * POINTS + 123;
    let input = rows(n);
    let mut d = Decimated::new(2);
    for (i, (t, v)) in input.iter().enumerate() {
        d.push(*t, *v);
        if i % 997 == 0 {
            let m = d.points(0).len();
            assert!(m <= POINTS + 2, "{m} points after {} rows", i + 1);
        }
    }
    let k = d.k as usize;
    assert!(k > 1);
    for c in 0..2 {
        let points = d.points(c);
        // Between POINTS/4 and POINTS/2 buckets, two points each where the values vary
        // (the noisy curve); one where they do not (the flat one, between its spikes).
        let fewest = if c == 0 { POINTS / 2 } else { POINTS / 4 };
        assert!(
            (fewest..=POINTS + 2).contains(&points.len()),
            "curve {c}: {} points",
            points.len()
        );
        assert!(points.windows(2).all(|w| w[0].row < w[1].row));
        assert_eq!(points[0].row, 0);
        assert_eq!(points.last().unwrap().row, n as u64 - 1);
        // Every point is a row as it came.
        for p in &points {
            let (t, v) = input[p.row as usize];
            assert_eq!((p.t, p.v), (t, v[c]));
        }
        // Every block of k rows shows its least and greatest value.
        for (b, block) in input.chunks(k).enumerate() {
            let span = (b * k) as u64..((b + 1) * k) as u64;
            let drawn: Vec<f64> = points
                .iter()
                .filter(|p| span.contains(&p.row))
                .map(|p| p.v)
                .collect();
            let lo = block.iter().map(|r| r.1[c]).fold(f64::INFINITY, f64::min);
            let hi = block
                .iter()
                .map(|r| r.1[c])
                .fold(f64::NEG_INFINITY, f64::max);
            assert!(drawn.contains(&lo) && drawn.contains(&hi), "block {b}");
        }
    }
    // The one-row spikes of the second curve all survive.
    let spikes = d.points(1).iter().filter(|p| p.v > 2.0).count();
    assert_eq!(spikes, (0..n).filter(|i| i % 7919 == 4321).count());
}

#[test]
fn resumes_from_json_to_the_same_curves() {
    let n = 9 * POINTS + 77;
    let input = rows(n);
    let mut whole = Decimated::new(2);
    feed(&mut whole, &input);
    // Halfway, and on either side of the first merges.
    for cut in [n / 2, POINTS - 1, POINTS, POINTS + 1, 3 * POINTS] {
        let mut first = Decimated::new(2);
        feed(&mut first, &input[..cut]);
        let json = serde_json::to_string(&first).unwrap();
        let mut resumed: Decimated = serde_json::from_str(&json).unwrap();
        assert_eq!(resumed, first, "restored at row {cut}");
        feed(&mut resumed, &input[cut..]);
        assert_eq!(resumed, whole, "resumed at row {cut}");
        assert_eq!(resumed.points(0), whole.points(0));
    }
}

#[test]
fn a_nan_hides_no_extreme() {
    let mut d = Decimated::new(1);
    for (i, v) in [f64::NAN, 2.0, -1.0, f64::NAN].into_iter().enumerate() {
        d.push(i as f64, [v]);
    }
    // One-row buckets: all four points.
    assert_eq!(d.points(0).len(), 4);
    let mut e = Extremes::of(Point {
        row: 0,
        t: 0.0,
        v: f64::NAN,
    });
    for (row, v) in [(1, 2.0), (2, -1.0), (3, f64::NAN)] {
        e.merge(Extremes::of(Point { row, t: 0.0, v }));
    }
    assert_eq!((e.lo.v, e.hi.v), (-1.0, 2.0));
}
