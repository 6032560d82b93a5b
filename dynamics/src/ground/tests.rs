//! Checks of the ground against closed forms and independent computations; each
//! tolerance says why it is what it is.

use super::prng::SplitMix64;
use super::*;
use nalgebra::Vector3;

fn plane_data(a: f64, b: f64, x0: f64, y0: f64, h: f64, n: usize) -> GridData {
    // Row 0 north: row r is at Y = y0 + (n − r − ½) h.
    let mut values = Vec::new();
    for r in 0..n {
        for c in 0..n {
            let (x, y) = (x0 + (c as f64 + 0.5) * h, y0 + ((n - r) as f64 - 0.5) * h);
            values.push(a * x + b * y);
        }
    }
    GridData {
        ncols: n,
        nrows: n,
        xllcorner: x0,
        yllcorner: y0,
        cellsize: h,
        nodata: None,
        values,
    }
}

#[test]
fn plane_matches_its_closed_form() {
    let g = Ground::plane(5.0, -8.0).unwrap();
    let (a, b) = (5f64.to_radians().tan(), (-8f64).to_radians().tan());
    for &(x, y) in &[(0.0, 0.0), (12.5, -3.0), (-40.0, 71.0)] {
        let h: f64 = g.height(x, y).unwrap();
        assert!((h - (a * x + b * y)).abs() < 1e-13, "height {h}");
        // The normal is a unit vector orthogonal to both tangents (1, 0, a), (0, 1, b):
        // independent of the formula n = (−a, −b, 1)/√(1 + a² + b²). Rounding: 1e-15.
        let n: Vector3<f64> = g.normal(x, y).unwrap();
        assert!((n.norm() - 1.0).abs() < 1e-15);
        assert!(n.dot(&Vector3::new(1.0, 0.0, a)).abs() < 1e-15);
        assert!(n.dot(&Vector3::new(0.0, 1.0, b)).abs() < 1e-15);
        assert!(n.z > 0.0);
    }
}

#[test]
fn slopes_at_or_beyond_45_degrees_are_refused() {
    for (g, c) in [(45.0, 0.0), (0.0, -50.0), (f64::NAN, 0.0), (40.0, 40.0)] {
        let e = Ground::plane(g, c).unwrap_err();
        assert!(e.to_string().contains("45"), "{e}");
    }
    assert!(Ground::plane(44.9, 0.0).is_ok());
    assert!(Ground::fall_line(10.0, 45.0).is_err());
}

#[test]
fn fall_line_descends_along_its_direction() {
    let p = Plane::fall_line(30.0, 12.0).unwrap();
    let (a, b) = p.slopes();
    let t = 12f64.to_radians().tan();
    let (s, c) = 30f64.to_radians().sin_cos();
    // Steepest descent along (cos φ, sin φ) with slope tan σ (rounding through atan/tan).
    assert!(
        (a + t * c).abs() < 1e-15 && (b + t * s).abs() < 1e-15,
        "{a} {b}"
    );
}

#[test]
fn a_grid_sampled_from_a_plane_is_the_plane() {
    // Catmull–Rom reproduces polynomials to degree two: the plane exactly, up to the
    // rounding of heights of some metres (1e-12 m, gradients 1e-12).
    let (a, b) = (0.12, -0.07);
    let g = Ground::grid(plane_data(a, b, -20.3, -11.1, 0.7, 60)).unwrap();
    let mut rng = SplitMix64::new(3);
    for _ in 0..500 {
        let x = -18.0 + 36.0 * rng.unit();
        let y = -9.0 + 36.0 * rng.unit();
        let h: f64 = g.height(x, y).unwrap();
        let (hx, hy): (f64, f64) = g.gradient(x, y).unwrap();
        assert!((h - (a * x + b * y)).abs() < 1e-12, "({x}, {y}): {h}");
        assert!(
            (hx - a).abs() < 1e-12 && (hy - b).abs() < 1e-12,
            "{hx} {hy}"
        );
    }
}

fn random_grid(seed: u64, n: usize) -> Grid {
    let mut rng = SplitMix64::new(seed);
    Grid::new(GridData {
        ncols: n,
        nrows: n,
        xllcorner: 0.0,
        yllcorner: 0.0,
        cellsize: 2.0,
        nodata: None,
        values: (0..n * n).map(|_| rng.unit() - 0.5).collect(),
    })
    .unwrap()
}

#[test]
fn the_grid_is_c1_across_cell_edges() {
    // At an edge the two cells' polynomials meet: t = 1 of one and t = 0 of the next.
    // Value and gradient agree to rounding (1e-12 for samples of order one); the second
    // derivative across the edge does jump (so the comparison can tell).
    let g = random_grid(7, 12);
    let mut rng = SplitMix64::new(11);
    let mut jump = 0.0f64;
    for i in 2..8 {
        for j in 2..8 {
            let t = rng.unit();
            let l = g.in_cell(i - 1, j, 1.0, t);
            let r = g.in_cell(i, j, 0.0, t);
            let (below, above) = (g.in_cell(i, j - 1, t, 1.0), g.in_cell(i, j, t, 0.0));
            for k in 0..3 {
                assert!((l[k] - r[k]).abs() < 1e-12, "x edge {i}: {l:?} {r:?}");
                assert!((below[k] - above[k]).abs() < 1e-12, "y edge {j}");
            }
            // Second derivative in x by differences of the gradient just inside each cell.
            let e = 1e-4;
            let l2 = (l[1] - g.in_cell(i - 1, j, 1.0 - e, t)[1]) / (e * 2.0);
            let r2 = (g.in_cell(i, j, e, t)[1] - r[1]) / (e * 2.0);
            jump = jump.max((l2 - r2).abs());
        }
    }
    assert!(jump > 1e-3, "the second derivative should jump: {jump}");
}

#[test]
fn the_grid_gradient_is_the_derivative_of_its_height() {
    // Central differences of step 1e-6 m: error O(h²) plus rounding 1e-16/1e-6: 1e-8.
    let g = Ground::Grid {
        grid: random_grid(5, 10),
        roughness: None,
    };
    for &(x, y) in &[(4.1, 5.3), (9.99, 12.0), (6.0, 6.0)] {
        let (hx, hy): (f64, f64) = g.gradient(x, y).unwrap();
        let e = 1e-6;
        let fx = (g.height(x + e, y).unwrap() - g.height(x - e, y).unwrap()) / (2.0 * e);
        let fy = (g.height(x, y + e).unwrap() - g.height(x, y - e).unwrap()) / (2.0 * e);
        assert!((hx - fx).abs() < 1e-8 && (hy - fy).abs() < 1e-8);
    }
}

#[test]
fn points_off_the_grid_or_by_nodata_are_errors() {
    let mut d = plane_data(0.0, 0.0, 0.0, 0.0, 1.0, 8);
    d.nodata = Some(-9999.0);
    d.values[0] = -9999.0; // row 0 (north), column 0: at X = 0.5, Y = 7.5
    let g = Ground::grid(d).unwrap();
    assert!(g.height(4.0, 4.0).is_ok());
    let e = g.height(1.7, 6.2).unwrap_err().to_string();
    assert!(
        e.contains("NODATA") && e.contains("1.7") && e.contains("6.2"),
        "{e}"
    );
    let e = g.height(0.9, 4.0).unwrap_err().to_string();
    assert!(e.contains("off the grid") && e.contains("0.9"), "{e}");
    assert!(g.height(4.0, 6.6).is_err()); // above the last covered Y, 6.5
}

#[test]
fn roughness_has_its_class_variance() {
    // The variance of the surface, a spatial mean over 40 000 random points of a 5 km
    // square, against the closed form (π/2) G_d(n0) n0² (1/κ_lo − 1/κ_hi). Statistical
    // tolerance: the sample variance's relative standard deviation is about
    // √(2/40 000) = 0.7 %, and cross terms of harmonics averaged over 5 km (55 of the
    // longest wavelengths) add about as much: 4 % is more than four standard deviations.
    for (class, seed) in [(IsoClass::B, 1), (IsoClass::D, 2), (IsoClass::A, 99)] {
        let g = Ground::rough(class, seed);
        let mut rng = SplitMix64::new(1000 + seed);
        let n = 40_000;
        let (mut s1, mut s2) = (0.0, 0.0);
        for _ in 0..n {
            let (x, y) = (5000.0 * rng.unit(), 5000.0 * rng.unit());
            let h: f64 = g.height(x, y).unwrap();
            s1 += h;
            s2 += h * h;
        }
        let mean = s1 / n as f64;
        let var = s2 / n as f64 - mean * mean;
        let want = Rough::band_variance(class);
        assert!(
            (var / want - 1.0).abs() < 0.04,
            "{class:?}: variance {var:e} against {want:e}"
        );
    }
    // The class steps are ×4 in G_d(n0).
    assert_eq!(IsoClass::C.reference_psd(), 256e-6);
    assert_eq!(IsoClass::H.reference_psd(), 262_144e-6);
}

#[test]
fn roughness_is_deterministic_and_seeded() {
    let (a, b, c) = (
        Ground::rough(IsoClass::C, 5),
        Ground::rough(IsoClass::C, 5),
        Ground::rough(IsoClass::C, 6),
    );
    let mut diff = 0.0f64;
    for k in 0..100 {
        let (x, y) = (k as f64 * 1.37, 3.0 - k as f64 * 0.71);
        let (ha, hb, hc): (f64, f64, f64) = (
            a.height(x, y).unwrap(),
            b.height(x, y).unwrap(),
            c.height(x, y).unwrap(),
        );
        assert_eq!(ha.to_bits(), hb.to_bits());
        diff = diff.max((ha - hc).abs());
    }
    assert!(diff > 1e-3, "another seed, another surface: {diff}");
    assert_eq!(a.canonical_bytes(), b.canonical_bytes());
    assert_ne!(a.canonical_bytes(), c.canonical_bytes());
}

#[test]
fn roughness_gradient_is_the_derivative_of_its_height() {
    let g = Ground::plane(3.0, 4.0)
        .unwrap()
        .with_roughness(IsoClass::E, 8);
    let e = 1e-5;
    for &(x, y) in &[(1.0, 2.0), (-30.0, 17.5)] {
        let (hx, hy): (f64, f64) = g.gradient(x, y).unwrap();
        let fx = (g.height(x + e, y).unwrap() - g.height(x - e, y).unwrap()) / (2.0 * e);
        let fy = (g.height(x, y + e).unwrap() - g.height(x, y - e).unwrap()) / (2.0 * e);
        // Step 1e-5 m: truncation κ'·e² ≈ 1e-9 for class E, rounding 1e-16/1e-5.
        assert!(
            (hx - fx).abs() < 1e-8 && (hy - fy).abs() < 1e-8,
            "{hx} {fx}"
        );
    }
}

#[test]
fn contact_on_a_plane_is_the_distance_to_it() {
    let g = Ground::plane(-6.0, 9.0).unwrap();
    let c = Vector3::new(3.0, -2.0, 1.4);
    let k = g.contact(&c).unwrap();
    let h0: f64 = g.height(c.x, c.y).unwrap();
    let n: Vector3<f64> = g.normal(0.0, 0.0).unwrap();
    // Distance to a plane through the origin: (Z − H(X, Y)) n_z (rounding 1e-15).
    assert!((k.distance - (c.z - h0) * n.z).abs() < 1e-15);
    assert!((k.direction - n).norm() < 1e-15);
    let hp: f64 = g.height(k.point.x, k.point.y).unwrap();
    assert!((hp - k.point.z).abs() < 1e-14, "the foot lies on the plane");
}

#[test]
fn contact_on_a_curved_surface_is_near_the_true_foot() {
    // The true distance is the minimum over the surface of |C − S(p)|, found here by a
    // dense search then a pattern search, independent of the iteration. Bound
    // (docs/model.md §11) after two evaluations: ½ κ³ d⁴ tan²θ (1 + κ d), κ and tan θ
    // bounds of the curvature and the slope.
    let g = Ground::plane(8.0, 0.0)
        .unwrap()
        .with_roughness(IsoClass::C, 4);
    let c = Vector3::new(10.0, 5.0, 0.95 + 10.0 * 8f64.to_radians().tan());
    let k = g.contact(&c).unwrap();
    let dist = |x: f64, y: f64| {
        let h: f64 = g.height(x, y).unwrap();
        (c - Vector3::new(x, y, h)).norm()
    };
    let mut best = (f64::MAX, 0.0, 0.0);
    for i in 0..=400 {
        for j in 0..=100 {
            let (x, y) = (c.x - 0.4 + i as f64 * 0.002, c.y - 0.1 + j as f64 * 0.002);
            let d = dist(x, y);
            if d < best.0 {
                best = (d, x, y);
            }
        }
    }
    let (mut x, mut y, mut s) = (best.1, best.2, 0.002);
    for _ in 0..60 {
        for (dx, dy) in [(s, 0.0), (-s, 0.0), (0.0, s), (0.0, -s)] {
            if dist(x + dx, y + dy) < dist(x, y) {
                x += dx;
                y += dy;
            }
        }
        s *= 0.7;
    }
    let truth = dist(x, y);
    // Local curvature bound: the largest |∂²H| at the foot by differences of the
    // gradient (step 1e-4 m), times 2 for both directions; local slope |∇H|.
    let (hx, hy): (f64, f64) = g.gradient(x, y).unwrap();
    let e = 1e-4;
    let gp = |dx: f64, dy: f64| -> (f64, f64) { g.gradient(x + dx, y + dy).unwrap() };
    let (xx, xy) = (
        (gp(e, 0.0).0 - gp(-e, 0.0).0) / (2.0 * e),
        (gp(0.0, e).0 - gp(0.0, -e).0) / (2.0 * e),
    );
    let yy = (gp(0.0, e).1 - gp(0.0, -e).1) / (2.0 * e);
    let kappa = 2.0 * xx.abs().max(xy.abs()).max(yy.abs());
    let tan = (hx * hx + hy * hy).sqrt();
    let d = truth;
    let bound = 0.5 * kappa.powi(3) * d.powi(4) * tan * tan * (1.0 + kappa * d);
    let err = (k.distance - truth).abs();
    eprintln!("contact error {err:e}, bound {bound:e} (κ ≤ {kappa}, tan θ ≤ {tan})");
    assert!(
        err <= bound,
        "{} against {truth}: bound {bound:e}",
        k.distance
    );
    // ∇d against central differences of the iteration's own distance (1e-7).
    let e = 1e-6;
    for i in 0..3 {
        let mut cp = c;
        let mut cm = c;
        cp[i] += e;
        cm[i] -= e;
        let fd = (g.contact(&cp).unwrap().distance - g.contact(&cm).unwrap().distance) / (2.0 * e);
        assert!(
            (k.direction[i] - fd).abs() < 1e-7,
            "{i}: {} {fd}",
            k.direction[i]
        );
    }
    assert!(k.direction.dot(&k.normal) > 1.0 - 1e-4);
}

#[test]
fn serde_round_trips_every_kind() {
    let grounds = [
        Ground::Flat,
        Ground::plane(2.0, -3.0).unwrap(),
        Ground::plane(2.0, -3.0)
            .unwrap()
            .with_roughness(IsoClass::B, 9),
        // Dyadic samples: JSON writes them exactly (the wire format, bincode, keeps bits).
        Ground::grid(plane_data(0.25, 0.5, 0.0, 0.0, 1.0, 6)).unwrap(),
        Ground::rough(IsoClass::F, 77),
    ];
    for g in &grounds {
        let s = serde_json::to_string(g).unwrap();
        let back: Ground = serde_json::from_str(&s).unwrap();
        assert_eq!(&back, g, "{s}");
        let (h0, h1): (f64, f64) = (g.height(2.5, 2.5).unwrap(), back.height(2.5, 2.5).unwrap());
        assert_eq!(h0.to_bits(), h1.to_bits());
        assert_eq!(g.canonical_bytes(), back.canonical_bytes());
    }
    let all: Vec<Vec<u8>> = grounds.iter().map(Ground::canonical_bytes).collect();
    for i in 0..all.len() {
        for j in 0..i {
            assert_ne!(all[i], all[j]);
        }
    }
    let bad = r#"{"plane":{"plane":{"grade":50.0,"cross":0.0},"roughness":null}}"#;
    assert!(serde_json::from_str::<Ground>(bad).is_err());
}

const ASC: &str = "ncols 4
nrows 5
xllcorner 100.0
YLLCENTER 200.5
cellsize 1.0
NODATA_value -9999
1 2 3 4
5 6 7 8

9 10 11 12
13 14 15 16
17 18 19 -9999
";

#[test]
fn asc_reads_its_header_and_rows() {
    let d = parse_asc(ASC).unwrap();
    assert_eq!((d.ncols, d.nrows), (4, 5));
    assert_eq!((d.xllcorner, d.yllcorner, d.cellsize), (100.0, 200.0, 1.0));
    assert_eq!(d.nodata, Some(-9999.0));
    assert_eq!(d.values[0], 1.0);
    assert_eq!(d.values[19], -9999.0);
    let g = Grid::new(d).unwrap();
    // Row 0 is north: column 1 of row 1 (from the north; row 3 from the south) is 6.
    assert_eq!(g.in_cell(1, 2, 0.0, 1.0)[0], 6.0);
    assert_eq!(g.in_cell(1, 1, 1.0, 0.0)[0], 15.0);
}

fn asc_error(text: &str) -> (usize, String) {
    match parse_asc(text) {
        Err(GroundError::Asc { line, reason }) => (line, reason),
        other => panic!("expected an .asc error, got {other:?}"),
    }
}

#[test]
fn asc_errors_name_the_line_and_the_fault() {
    let with = |from: &str, to: &str| ASC.replacen(from, to, 1);
    let cases: [(String, usize, &str); 11] = [
        (with("5 6 7 8", "5 6 7"), 8, "3 values"),
        (with("5 6 7 8", "5 6 7 8 9"), 8, "more than ncols"),
        (with("10 11", "NaN 11"), 10, "not a finite number"),
        (with("10 11", "ten 11"), 10, "'ten' is not a number"),
        (with("cellsize 1.0", "cellsize 0"), 5, "must be positive"),
        (with("cellsize 1.0", "cellsize -2"), 5, "must be positive"),
        (with("cellsize 1.0\n", ""), 6, "lacks 'cellsize'"),
        (with("ncols 4", "ncols 4000000"), 2, "too large"),
        (with("ncols 4", "ncols 2"), 1, "at least 4"),
        (with("17 18 19 -9999\n", ""), 11, "4 data rows"),
        (format!("{ASC}1 2 3 4\n"), 13, "more data rows"),
    ];
    for (text, line, what) in cases {
        let (l, r) = asc_error(&text);
        assert!(r.contains(what), "line {l}: {r} (wanted '{what}')");
        assert_eq!(l, line, "{r}");
    }
    let (l, r) = asc_error(&with("nrows 5", "rows 5"));
    assert!(l == 2 && r.contains("unknown header key"), "{l} {r}");
}

#[test]
fn the_expanded_surface_has_the_exact_first_derivatives() {
    // The run's fast path (one f64 evaluation with the Hessian, expanded in the dual part)
    // against the surface evaluated in dual numbers throughout: the same values and first
    // derivatives to rounding (1e-12), for every kind with curvature.
    use num_dual::Dual64;
    let grounds = [
        Ground::Grid {
            grid: random_grid(9, 12),
            roughness: Some(Rough::new(IsoClass::D, 2)),
        },
        Ground::plane(5.0, 1.0)
            .unwrap()
            .with_roughness(IsoClass::E, 4),
    ];
    for g in &grounds {
        for &(x, y, dx, dy) in &[(7.3, 8.1, 1.0, 0.0), (9.9, 5.2, 0.3, -0.8)] {
            let (xd, yd) = (Dual64::new(x, dx), Dual64::new(y, dy));
            let (a, b) = (g.surface(xd, yd), g.surface_expanded(xd, yd));
            for k in 0..3 {
                assert!((a[k].re - b[k].re).abs() < 1e-12, "{k}: {a:?} {b:?}");
                assert!((a[k].eps - b[k].eps).abs() < 1e-12 * a[k].eps.abs().max(1.0));
            }
        }
    }
}

#[test]
fn roughness_profiles_have_the_iso_spectrum() {
    // The structure function of a profile along X, D(Δ) = E[(H(x + Δ) − H(x))²]
    // = 2 ∫ G_d(n) (1 − cos 2πnΔ) dn, against its closed form for ISO's G_d over the
    // band (quadrature here): the check that the isotropic 2-D surface has ISO's profile
    // spectrum. Tolerance: 4 % for the band's ends (a profile also sees harmonics at
    // κ cos θ below the lowest band; computed for this band: ≤ 2 % at Δ = 1–2 m) plus
    // three standard deviations of the mean over 48 seeds, estimated from their spread.
    let class = IsoClass::B;
    let g0 = class.reference_psd();
    let hi = Rough::band_high();
    let closed = |delta: f64| {
        let (a, b, n) = (BAND_LOW.ln(), hi.ln(), 20_000);
        let step = (b - a) / n as f64;
        (0..n)
            .map(|i| {
                let f = (a + (i as f64 + 0.5) * step).exp();
                (1.0 - (2.0 * std::f64::consts::PI * f * delta).cos()) / f * step
            })
            .sum::<f64>()
            * 2.0
            * g0
            * N0
            * N0
    };
    for delta in [1.0, 2.0] {
        let seeds = 48;
        let per: Vec<f64> = (0..seeds)
            .map(|seed| {
                let r = Rough::new(class, seed);
                let mut rng = SplitMix64::new(500 + seed);
                let n = 3000;
                (0..n)
                    .map(|_| {
                        let (x, y) = (5000.0 * rng.unit(), 5000.0 * rng.unit());
                        let d = r.surface2(x + delta, y)[0] - r.surface2(x, y)[0];
                        d * d
                    })
                    .sum::<f64>()
                    / n as f64
            })
            .collect();
        let mean = per.iter().sum::<f64>() / seeds as f64;
        let var = per.iter().map(|d| (d - mean).powi(2)).sum::<f64>() / (seeds - 1) as f64;
        let sigma = (var / seeds as f64).sqrt();
        let want = closed(delta);
        let tol = 0.04 * want + 3.0 * sigma;
        eprintln!("Δ = {delta} m: D {mean:e} ± {sigma:e}, closed form {want:e}");
        assert!(
            (mean - want).abs() < tol,
            "Δ = {delta}: {mean:e} against {want:e}"
        );
        assert!(
            3.0 * sigma < 0.1 * want,
            "too few samples to tell: σ = {sigma:e}"
        );
    }
}
