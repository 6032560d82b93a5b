//! The PNG figures, read back with a PNG decoder: every curve is drawn.

use super::*;

/// Pixels of exactly this colour.
fn pixels(image: &(u32, u32, Vec<u8>), colour: [u8; 3]) -> usize {
    image.2.chunks(3).filter(|p| *p == colour).count()
}

#[test]
fn figures_are_drawn_with_every_curve() {
    let _serial = serial();
    let dir = scratch("viewer-png");
    let scenario = Scenario::load(&shortened("harmonic-steer", 12.0, &dir)).unwrap();
    let columns = Arc::new(Columns::new(&scenario));
    let mut sink = PlotSink::new(&scenario, &columns, &dir);
    run(&scenario, &columns, &mut [&mut sink]);
    // Curves per figure: 4 tractor wheels, 3 units, 2 hitches.
    for (file, curves) in [(plots::FIG6, 4), (plots::FIG7, 3), (plots::HITCH, 2)] {
        let image = decode(&dir.join(file));
        assert_eq!((image.0, image.1), (plots::WIDTH, plots::HEIGHT), "{file}");
        for (i, colour) in plots::PALETTE.iter().enumerate() {
            let n = pixels(&image, *colour);
            if i < curves {
                // A legend swatch is about 50 pixels; a curve across a panel thousands.
                assert!(n > 1000, "{file}: curve {i} ({colour:?}) has {n} pixels");
            } else {
                assert!(
                    n < 50,
                    "{file}: colour {i} is not a curve here, has {n} pixels"
                );
            }
        }
        let white = pixels(&image, [255, 255, 255]);
        assert!(
            white > image.2.len() / 3 / 2,
            "{file}: mostly background ({white} white pixels)"
        );
        // Text and axes: dark grey to black pixels, anti-aliased glyphs included.
        let dark = image
            .2
            .chunks(3)
            .filter(|p| p.iter().all(|c| *c < 100))
            .count();
        assert!(dark > 5000, "{file}: {dark} dark pixels (text, axes)");
    }
}
