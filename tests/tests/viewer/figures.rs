//! The PNG figures, read back with a PNG decoder: every curve is drawn, each unit's in its
//! colour and each wheel's in the palette's, the steady part shaded where it should be,
//! the second wheel of an axle dashed, and the paper comparison's bars.

use super::*;
use ::figures::UNIT_COLOURS;

type Image = (u32, u32, Vec<u8>);

/// Pixels of exactly this colour; in the plots (`Some(true)`: left of the legend
/// strips), the legends (`Some(false)`) or anywhere (`None`).
fn pixels(image: &Image, colour: [u8; 3], plots: Option<bool>) -> usize {
    let legend = (image.0 - plots::LEGEND) as usize;
    (image.2.chunks(3).enumerate())
        .filter(|(i, p)| {
            *p == colour && plots.is_none_or(|inside| (i % (image.0 as usize) < legend) == inside)
        })
        .count()
}

/// The share of the columns between the first and the last holding `colour` that hold
/// it: about 1 for a solid curve, less for a dashed one.
fn coverage(image: &Image, colour: [u8; 3]) -> f64 {
    let w = image.0 as usize;
    let mut columns = vec![false; w];
    for (i, p) in image.2.chunks(3).enumerate() {
        if p == colour {
            columns[i % w] = true;
        }
    }
    let legend = w - plots::LEGEND as usize;
    let held: Vec<usize> = (0..legend).filter(|&x| columns[x]).collect();
    let (Some(first), Some(last)) = (held.first(), held.last()) else {
        return 0.0;
    };
    held.len() as f64 / (last - first + 1) as f64
}

/// Curves of `drawn` in the plots and the legends, in thousands and tens of pixels; the
/// colours of `absent` (scarcely: anti-aliased text may hit one) nowhere.
fn curves(file: &str, image: &Image, drawn: &[[u8; 3]], absent: &[[u8; 3]]) {
    for colour in drawn {
        let n = pixels(image, *colour, Some(true));
        // A curve across a panel is thousands of pixels.
        assert!(n > 1000, "{file}: the curve in {colour:?} has {n} pixels");
        let n = pixels(image, *colour, Some(false));
        assert!(n > 30, "{file}: the legend of {colour:?} has {n} pixels");
    }
    for colour in absent {
        let n = pixels(image, *colour, None);
        assert!(
            n < 50,
            "{file}: {colour:?} is no curve here, has {n} pixels"
        );
    }
}

/// Text and axes: dark grey to black pixels, anti-aliased glyphs included.
fn text(file: &str, image: &Image) {
    let dark = (image.2.chunks(3))
        .filter(|p| p.iter().all(|c| *c < 100))
        .count();
    assert!(dark > 5000, "{file}: {dark} dark pixels (text, axes)");
}

#[test]
fn figures_are_drawn_with_every_curve() {
    let _serial = serial();
    let dir = scratch("viewer-png");
    let scenario = Scenario::load(&shortened("harmonic-steer", 12.0, &dir)).unwrap();
    let columns = Arc::new(Columns::new(&scenario));
    let mut sink = PlotSink::new(&scenario, &columns, &dir);
    run(&scenario, &columns, &mut [&mut sink]);
    // Units and wheels, less the greys that anti-aliased text is made of.
    let units = &UNIT_COLOURS[..7];
    let wheels = &plots::PALETTE[..6];
    // Per figure: the colours of its curves and the others of units and wheels, and
    // whether the steady part is shaded.
    let figures = [
        (
            plots::FIG6,
            &wheels[..4],
            [&wheels[4..], units].concat(),
            true,
        ),
        (
            plots::FIG7,
            &units[..3],
            [&units[3..], wheels].concat(),
            true,
        ),
        (
            plots::BODY,
            &units[..3],
            [&units[3..], wheels].concat(),
            false,
        ),
        (
            plots::HITCH,
            &units[1..3],
            [&units[..1], &units[3..], wheels].concat(),
            false,
        ),
    ];
    for (file, drawn, absent, shaded) in figures {
        let image = decode(&dir.join(file));
        assert_eq!((image.0, image.1), (plots::WIDTH, plots::HEIGHT), "{file}");
        curves(file, &image, drawn, &absent);
        let all = (image.0 * image.1) as usize;
        let band = pixels(&image, plots::STEADY_BAND, None);
        // From t = 6 s of 12: about half of each plot.
        if shaded {
            assert!(band > all / 5, "{file}: the steady part has {band} pixels");
        } else {
            assert!(band < all / 100, "{file}: shaded ({band} pixels)");
        }
        let white = pixels(&image, [255, 255, 255], None);
        assert!(
            white + band > all / 2,
            "{file}: mostly background ({white} white pixels, {band} shaded)"
        );
        text(file, &image);
    }

    // Fig. 6: of each axle's pair, which lie on each other in a straight run, the first
    // is solid and the second dashed, so that both show.
    let image = decode(&dir.join(plots::FIG6));
    for (solid, dashed) in [(0, 1), (2, 3)] {
        let (s, d) = (
            coverage(&image, wheels[solid]),
            coverage(&image, wheels[dashed]),
        );
        assert!(
            s > 0.95 && d < 0.9,
            "wheel {solid} covers {s}, wheel {dashed} {d}"
        );
    }

    // The paper comparison: a bar per unit and wheel in its colour (the paper's beside
    // them pale), no curve's colour else.
    let image = decode(&dir.join(plots::PAPER));
    assert_eq!((image.0, image.1), (plots::WIDTH, plots::HEIGHT));
    for colour in units[..3].iter().chain(&wheels[..4]) {
        let n = pixels(&image, *colour, None);
        assert!(
            n > 1000,
            "{}: the bars of {colour:?} have {n} pixels",
            plots::PAPER
        );
    }
    text(plots::PAPER, &image);
}
