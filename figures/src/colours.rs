//! The colours of every figure and of the viewer: one per unit, the same everywhere, and
//! a palette for the series within a panel (wheels, components). Both are colour-blind
//! safe: the units' are Okabe and Ito's eight ("Color Universal Design", 2008), the
//! series' Paul Tol's "bright" scheme (SRON/EPS/TN/09-002), each told apart under the
//! common forms of colour blindness.

/// Each unit's colour in train order: the tractor blue, the hopper orange, the seeder
/// bluish green, then vermillion, reddish purple, sky blue, yellow and grey (Okabe–Ito;
/// its black is left out, the viewer's labels being dark).
pub const UNIT_COLOURS: [[u8; 3]; 8] = [
    [0, 114, 178],
    [230, 159, 0],
    [0, 158, 115],
    [213, 94, 0],
    [204, 121, 167],
    [86, 180, 233],
    [240, 228, 66],
    [128, 128, 128],
];

/// Series colours within a panel, in order (Tol's bright: blue, red, green, yellow, cyan,
/// purple, grey): the first wheel or component of a panel is drawn in the first.
pub const PALETTE: [[u8; 3]; 7] = [
    [68, 119, 170],
    [238, 102, 119],
    [34, 136, 51],
    [204, 187, 68],
    [102, 204, 238],
    [170, 51, 119],
    [187, 187, 187],
];

/// The units' colours by name, in [`UNIT_COLOURS`]'s order, for keys written out.
pub const UNIT_COLOUR_NAMES: [&str; 8] = [
    "blue",
    "orange",
    "green",
    "vermillion",
    "purple",
    "sky blue",
    "yellow",
    "grey",
];

/// The name of unit `i`'s colour.
pub fn unit_colour_name(i: usize) -> &'static str {
    UNIT_COLOUR_NAMES[i % UNIT_COLOUR_NAMES.len()]
}

/// The colour of unit `i` (train order).
pub fn unit_colour(i: usize) -> [u8; 3] {
    UNIT_COLOURS[i % UNIT_COLOURS.len()]
}

/// The colour of series `i` of a panel.
pub fn series_colour(i: usize) -> [u8; 3] {
    PALETTE[i % PALETTE.len()]
}
