//! Bad input against the real `coordinator` binary (issue #14): every case exits 1 or
//! 2 within 5 s, without a panic, with one error naming the file, the key, the line
//! and the reason; bad input (exit 2) writes no output folder.

use agritrain_tests::*;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

/// How a case's scenario is made.
enum Input {
    /// `scenarios/straight.toml` with the first `from` replaced by `to`.
    Edit(&'static str, &'static str),
    /// The text of `scenarios/straight.toml`, changed by a function.
    Text(fn(&str) -> String),
    /// Bytes made from the text of `scenarios/straight.toml`.
    Bytes(fn(&str) -> Vec<u8>),
    /// A path as it is (a device, a file that does not exist).
    Path(&'static str),
    /// A directory, a FIFO.
    Dir,
    Fifo,
}

/// One bad input and what its error must say.
struct Case {
    name: &'static str,
    input: Input,
    flags: &'static [&'static str],
    /// 2 for bad input, 1 for a run that fails.
    code: i32,
    /// The key the error names, if the error has one.
    key: Option<&'static str>,
    /// Text in the scenario on the line the error names (`file:line:`), if any.
    at: Option<&'static str>,
    reason: &'static str,
    /// Whether the error names the scenario file (not for a bad flag).
    names_file: bool,
}

/// An edit of the shipped scenario that is bad input: its key, where, why.
const fn edit(
    name: &'static str,
    from: &'static str,
    to: &'static str,
    key: &'static str,
    at: &'static str,
    reason: &'static str,
) -> Case {
    Case {
        name,
        input: Input::Edit(from, to),
        flags: &[],
        code: 2,
        key: Some(key),
        at: Some(at),
        reason,
        names_file: true,
    }
}

/// A case with command-line flags.
const fn with_flags(case: Case, flags: &'static [&'static str]) -> Case {
    Case { flags, ..case }
}

/// A case without a key or a line in the file.
const fn whole(name: &'static str, input: Input, code: i32, reason: &'static str) -> Case {
    Case {
        name,
        input,
        flags: &[],
        code,
        key: None,
        at: None,
        reason,
        names_file: true,
    }
}

const TRACTOR_MASS: &str = "mass = 13500.0";
const STEP: &str = "step = 0.01 ";

// One case a line: a table reads best unwrapped.
#[rustfmt::skip]
fn cases() -> Vec<Case> {
    vec![
        // [run]
        edit("negative duration", "duration = 30.0", "duration = -30.0", "run.duration", "duration", "positive"),
        edit("NaN duration", "duration = 30.0", "duration = nan", "run.duration", "duration", "positive"),
        edit("infinite duration", "duration = 30.0", "duration = inf", "run.duration", "duration", "positive"),
        edit("duration 1e12", "duration = 30.0", "duration = 1e12", "run.duration", "duration", "--max-steps"),
        edit("duration as a string", "duration = 30.0", "duration = \"20\"", "run.duration", "duration", "invalid type"),
        edit("step 1e-300", STEP, "step = 1e-300 ", "run.step", "step =", "smallest step"),
        edit("negative step", STEP, "step = -0.01 ", "run.step", "step =", "positive"),
        edit("zero step", STEP, "step = 0.0 ", "run.step", "step =", "positive"),
        edit("step not dividing the duration", STEP, "step = 0.035 ", "run.duration", "duration", "whole number"),
        edit("output_interval below the step", "output_interval = 0.05", "output_interval = 0.001", "run.output_interval", "output_interval", "shorter than the step"),
        edit("integrator euler", "integrator = \"rk4\"", "integrator = \"euler\"", "run.integrator", "integrator", "unknown variant"),
        edit("integrator as a number", "integrator = \"rk4\"", "integrator = 4", "run.integrator", "integrator", "wanted string"),
        edit("unknown key in [run]", "[run]", "[run]\ntolerance = 1", "run.tolerance", "tolerance", "unknown field"),
        edit("negative checkpoint interval", "integrator = \"rk4\"", "integrator = \"rk4\"\ncheckpoint_every = -5", "run.checkpoint_every", "checkpoint_every", "invalid value"),
        edit("fractional checkpoint interval", "integrator = \"rk4\"", "integrator = \"rk4\"\ncheckpoint_every = 2.5", "run.checkpoint_every", "checkpoint_every", "invalid type"),
        edit("unknown coupling", "integrator = \"rk4\"", "integrator = \"rk4\"\ncoupling = \"loose\"", "run.coupling", "coupling", "unknown variant"),
        edit("macro coupling without its step", "integrator = \"rk4\"", "integrator = \"rk4\"\ncoupling = \"macro\"", "run.macro_step", "[run]", "needs the macro step"),
        edit("macro step in exact coupling", "integrator = \"rk4\"", "integrator = \"rk4\"\nmacro_step = 0.05", "run.macro_step", "macro_step", "is for coupling"),
        edit("macro load in exact coupling", "integrator = \"rk4\"", "integrator = \"rk4\"\nmacro_load = \"hold\"", "run.macro_load", "macro_load", "is for coupling"),
        edit("unknown macro load", "integrator = \"rk4\"", "integrator = \"rk4\"\ncoupling = \"macro\"\nmacro_step = 0.05\nmacro_load = \"cubic\"", "run.macro_load", "macro_load", "unknown variant"),
        edit("negative macro step", "integrator = \"rk4\"", "integrator = \"rk4\"\ncoupling = \"macro\"\nmacro_step = -0.05", "run.macro_step", "macro_step", "positive"),
        edit("NaN macro step", "integrator = \"rk4\"", "integrator = \"rk4\"\ncoupling = \"macro\"\nmacro_step = nan", "run.macro_step", "macro_step", "positive"),
        edit("macro step below the step", "integrator = \"rk4\"", "integrator = \"rk4\"\ncoupling = \"macro\"\nmacro_step = 0.005", "run.macro_step", "macro_step", "shorter than the step"),
        edit("macro step not whole steps", "integrator = \"rk4\"", "integrator = \"rk4\"\ncoupling = \"macro\"\nmacro_step = 0.015", "run.macro_step", "macro_step", "whole number of steps"),
        edit("macro step of too many steps", "integrator = \"rk4\"", "integrator = \"rk4\"\ncoupling = \"macro\"\nmacro_step = 200.0", "run.macro_step", "macro_step", "more than the 10000"),
        edit("output not whole macro steps", "integrator = \"rk4\"", "integrator = \"rk4\"\ncoupling = \"macro\"\nmacro_step = 0.02", "run.output_interval", "output_interval", "whole number of macro steps"),
        edit("max_step below the floor", "integrator = \"rk4\"", "integrator = \"dopri5\"\nmax_step = 1e-12", "run.max_step", "max_step", "smallest step"),
        edit("negative rtol", "integrator = \"rk4\"", "integrator = \"dopri5\"\nrtol = -1.0", "run.rtol", "rtol", "positive"),
        edit("atol 1e-300", "integrator = \"rk4\"", "integrator = \"dopri5\"\natol = 1e-300", "run.atol", "atol", "tighter than the arithmetic"),
        edit("NaN atol", "integrator = \"rk4\"", "integrator = \"dopri5\"\natol = nan", "run.atol", "atol", "positive"),
        edit("adaptive steps beyond the limit", "integrator = \"rk4\"", "integrator = \"dopri5\"\nmax_step = 1e-6", "run.duration", "duration", "at least 30000000 steps"),
        edit("step given twice", STEP, "step = 0.01\nstep = 0.02 ", "run.step", "step = 0.02", "duplicate key"),
        with_flags(edit("steps beyond --max-steps", "duration = 30.0", "duration = 30.0", "run.duration", "duration", "--max-steps"), &["--max-steps", "100"]),
        with_flags(edit("rows beyond --max-rows", "duration = 30.0", "duration = 30.0", "run.output_interval", "output_interval", "--max-rows"), &["--max-rows", "100"]),
        Case { key: Some("run"), ..whole("missing [run]", Input::Text(without_run), 2, "missing field `run`") },
        // [start]
        edit("speed 100", "speed = 3.0", "speed = 100", "start.speed", "speed = ", "50 m/s"),
        edit("negative speed", "speed = 3.0", "speed = -1.0", "start.speed", "speed = ", "speed from 0"),
        edit("NaN speed", "speed = 3.0", "speed = nan", "start.speed", "speed = ", "speed from 0"),
        edit("huge set speed", "speed = 3.0", "speed = 3.0\nset_speed = 1e300", "start.set_speed", "set_speed = ", "1e300"),
        edit("infinite x", "x = 0.0", "x = inf", "start.x", "x = inf", "from -10000000 to 10000000 m"),
        edit("heading 1e12", "heading = 0.0", "heading = 1e12", "start.heading", "heading", "from -6.28"),
        edit("NaN heading", "heading = 0.0", "heading = nan", "start.heading", "heading", "NaN must be"),
        edit("equilibrium as a number", "equilibrium = true", "equilibrium = 1", "start.equilibrium", "equilibrium = ", "invalid type"),
        edit("missing speed", "speed = 3.0", "#", "start.speed", "[start]", "missing field"),
        edit("unknown key in [start]", "[start]", "[start]\nz = 1.0", "start.z", "z = 1.0", "unknown field"),
        // [steering]
        edit("steering beyond 60°", "angle = 0.0", "angle = 1.2", "steering.angle", "angle", "60"),
        edit("NaN steering", "angle = 0.0", "angle = nan", "steering.angle", "angle", "finite"),
        edit("unknown law", "law = \"constant\"", "law = \"spiral\"", "steering.law", "law", "unknown variant"),
        edit("a value of another law", "law = \"constant\"", "law = \"harmonic\"", "steering.angle", "angle", "not a value of law"),
        edit("table times going back", "law = \"constant\"\nangle = 0.0", "law = \"table\"\npoints = [[1.0, 0.0], [0.5, 0.1]]", "steering.points", "points", "increase"),
        edit("empty table", "law = \"constant\"\nangle = 0.0", "law = \"table\"\npoints = []", "steering.points", "points", "at least one point"),
        // [steering] input and the articulated tractor (scenarios/articulated-turn.toml)
        edit("θ naming a steered tractor", "law = \"constant\"", "input = \"theta\"\nlaw = \"constant\"", "steering.input", "input", "cannot steer a steered tractor"),
        edit("unknown steering input", "law = \"constant\"", "input = \"phi\"\nlaw = \"constant\"", "steering.input", "input", "unknown variant"),
        artic("ψ naming an articulated tractor", Input::Text(artic_psi), "steering.input", "input", "cannot steer an articulated tractor"),
        artic("θ at 45°", Input::Text(artic_theta_45), "steering.angle", "angle = ", "the limit is below 45°"),
        artic("θ beyond 45°", Input::Text(artic_theta_60), "steering.angle", "angle = ", "|θ| reaches 60.0°"),
        artic("hinge behind the rear axle", Input::Text(artic_hinge_behind), "unit[0] (tractor).hinge_ahead_of_rear_axle", "hinge_ahead", "outside the wheelbase"),
        artic("hinge ahead of the front axle", Input::Text(artic_hinge_ahead), "unit[0] (tractor).hinge_ahead_of_rear_axle", "hinge_ahead", "outside the wheelbase"),
        artic("rear half-frame without mass", Input::Text(artic_rear_massless), "unit[0] (tractor).rear_frame.mass", "rear_frame", "positive"),
        artic("front half-frame of negative mass", Input::Text(artic_front_negative), "unit[0] (tractor).front_frame.mass", "front_frame", "positive"),
        artic("no driven axle named", Input::Text(artic_driven_none), "unit[0] (tractor).driven", "driven", "unknown variant"),
        // [forces], [output]
        edit("force switch as a string", "drive = true", "drive = \"yes\"", "forces.drive", "drive = ", "invalid type"),
        edit("unknown force", "[forces]", "[forces]\nmagic = true", "forces.magic", "magic", "unknown field"),
        edit("steady_from past the end", "steady_from = 20.0", "steady_from = 100.0", "output.steady_from", "steady_from", "within the run"),
        edit("negative steady_from", "steady_from = 20.0", "steady_from = -1.0", "output.steady_from", "steady_from", "within the run"),
        // The tractor.
        edit("negative mass", TRACTOR_MASS, "mass = -13500.0", "unit[0] (tractor).mass", "mass = -", "positive"),
        edit("NaN mass", TRACTOR_MASS, "mass = nan", "unit[0] (tractor).mass", "mass = nan", "positive"),
        edit("mass beyond any machine", TRACTOR_MASS, "mass = 1e300", "unit[0] (tractor).mass", "mass = 1e300", "beyond any machine"),
        edit("a wheel a kilometre out", "wheel_y = [1.5, -1.5]", "wheel_y = [1.5, -1e3]", "unit[1] (hopper).wheel_y", "wheel_y = [1.5, -1e3]", "at most 100 m"),
        edit("mass as a list", TRACTOR_MASS, "mass = [1,2]", "unit[0] (tractor).mass", "mass = [1,2]", "invalid type"),
        edit("mass as a string", TRACTOR_MASS, "mass = \"heavy\"", "unit[0] (tractor).mass", "mass = \"heavy\"", "invalid type"),
        edit("inertia of two values", "inertia = [12000.0, 35000.0, 35000.0]", "inertia = [12000.0, 35000.0]", "unit[0] (tractor).inertia", "inertia", "invalid length"),
        edit("negative inertia", "inertia = [12000.0, 35000.0, 35000.0]", "inertia = [12000.0, -35000.0, 35000.0]", "unit[0] (tractor).inertia", "inertia", "Jy"),
        edit("zero wheelbase", "wheelbase = 3.05", "wheelbase = 0.0", "unit[0] (tractor).wheelbase", "wheelbase = 0.0", "positive"),
        edit("negative track", "track = 1.93", "track = -1.93", "unit[0] (tractor).track", "track = -", "positive"),
        edit("infinite CM height", "cm_height = 1.25", "cm_height = inf", "unit[0] (tractor).cm_height", "cm_height = inf", "finite"),
        edit("zero front radius", "radius = 0.80", "radius = 0.0", "unit[0] (tractor).front_tyre.radius", "front_tyre", "positive"),
        edit("negative rear radius", "radius = 1.00", "radius = -1.0", "unit[0] (tractor).rear_tyre.radius", "rear_tyre", "positive"),
        edit("negative stiffness", "stiffness = 600e3", "stiffness = -600e3", "unit[0] (tractor).front_tyre.stiffness", "front_tyre", "positive"),
        edit("NaN damping", "damping = 4e3, rolling_resistance = 0.08, axial_inertia = 120.0", "damping = nan, rolling_resistance = 0.08, axial_inertia = 120.0", "unit[0] (tractor).rear_tyre.damping", "rear_tyre", "≥ 0"),
        edit("unknown tyre key", "radius = 1.00,", "radius = 1.00, colour = 2,", "unit[0] (tractor).rear_tyre.colour", "rear_tyre", "unknown field"),
        edit("zero integral gain", "ki = 5e3", "ki = 0.0", "unit[0] (tractor).drive.ki", "drive = {", "positive"),
        edit("negative power", "max_power = 257e3", "max_power = -1.0", "unit[0] (tractor).drive.max_power", "drive = {", "positive"),
        edit("unknown tractor key", TRACTOR_MASS, "mass = 13500.0\nmas = 1.0", "unit[0] (tractor).mas", "mas = 1.0", "unknown field"),
        edit("syntax error", "wheelbase = 3.05", "wheelbase = = 3.05", "unit[0].wheelbase", "wheelbase", "invalid"),
        edit("unterminated string", "name = \"straight\"", "name = \"straight", "name", "name =", "invalid"),
        // The ground (issue #21): a slope the model does not take, a key of another kind, a
        // missing grid file, a start off the grid.
        edit("a cross slope of 45°", "[run]", "[ground]\nkind = \"plane\"\ncross = 45.0\n\n[run]", "ground.cross", "cross = 45.0", "45°"),
        edit("a grade of NaN", "[run]", "[ground]\nkind = \"plane\"\ngrade = nan\n\n[run]", "ground.grade", "grade = nan", "not a slope"),
        edit("a grid key on a plane", "[run]", "[ground]\nkind = \"plane\"\nfile = \"x.asc\"\n\n[run]", "ground.file", "file = \"x.asc\"", "not a key of ground kind"),
        edit("an unknown ground key", "[run]", "[ground]\nkind = \"plane\"\ncolour = 1\n\n[run]", "ground.colour", "colour = 1", "unknown field"),
        edit("an unknown ground kind", "[run]", "[ground]\nkind = \"moon\"\n\n[run]", "ground.kind", "kind = \"moon\"", "unknown variant"),
        edit("a grid file that is not there", "[run]", "[ground]\nkind = \"grid\"\nfile = \"nowhere.asc\"\n\n[run]", "ground.file", "file = \"nowhere.asc\"", "nowhere.asc"),
        edit("an ISO class beyond H", "[run]", "[ground]\nkind = \"rough\"\nclass = \"Z\"\n\n[run]", "ground.class", "class = \"Z\"", "A to H"),
        // Tyres that slip (issue #22): a law's parameter out of its range, a key of another
        // law, a unit the train lacks, soil out of D497's range or under rolling tyres.
        edit("a friction coefficient of zero", "[run]", "[tyres]\ncontact = \"slip\"\nlaw = \"linear\"\nrelaxation_length = 0.5\ncornering_stiffness = 1e5\nlongitudinal_stiffness = 2e5\nmu = 0.0\n\n[run]", "tyres.mu", "mu = 0.0", "> 0"),
        edit("a negative cornering stiffness", "[run]", "[tyres]\ncontact = \"slip\"\nlaw = \"linear\"\nrelaxation_length = 0.5\ncornering_stiffness = -1e5\nlongitudinal_stiffness = 2e5\nmu = 0.8\n\n[run]", "tyres.cornering_stiffness", "cornering_stiffness = -1e5", "> 0"),
        edit("a negative relaxation length", "[run]", "[tyres]\ncontact = \"slip\"\nlaw = \"linear\"\nrelaxation_length = -0.5\ncornering_stiffness = 1e5\nlongitudinal_stiffness = 2e5\nmu = 0.8\n\n[run]", "tyres.relaxation_length", "relaxation_length = -0.5", "≥ 0"),
        edit("a Magic Formula C beyond 2", "[run]", "[tyres]\ncontact = \"slip\"\nlaw = \"magic\"\nrelaxation_length = 0.5\nx = { b = 10.0, c = 2.5, mu = 0.8 }\ny = { b = 8.0, c = 1.3, mu = 0.7 }\n\n[run]", "tyres.x.c", "x = { b = 10.0, c = 2.5", "between 1 and 2"),
        edit("a linear key under the Magic Formula", "[run]", "[tyres]\ncontact = \"slip\"\nlaw = \"magic\"\nrelaxation_length = 0.5\nmu = 0.8\n\n[run]", "tyres.mu", "mu = 0.8", "not a key of law = \"magic\""),
        edit("a tyre law without its stiffness", "[run]", "[tyres]\ncontact = \"slip\"\nlaw = \"linear\"\nrelaxation_length = 0.5\ncornering_stiffness = 1e5\nmu = 0.8\n\n[run]", "tyres.longitudinal_stiffness", "[tyres]", "missing"),
        edit("tyres for a unit the train lacks", "[run]", "[tyres]\ncontact = \"slip\"\nlaw = \"linear\"\nrelaxation_length = 0.5\ncornering_stiffness = 1e5\nlongitudinal_stiffness = 2e5\nmu = 0.8\n[tyres.unit.trolley]\nmu = 0.5\n\n[run]", "tyres.unit.trolley", "[tyres.unit.trolley]", "no unit of the train"),
        edit("an unknown tyres key", "[run]", "[tyres]\ncontact = \"slip\"\nlaw = \"linear\"\nrelaxation_length = 0.5\ncornering_stiffness = 1e5\nlongitudinal_stiffness = 2e5\nmu = 0.8\ncolour = 1\n\n[run]", "tyres.colour", "colour = 1", "unknown field"),
        edit("a cone index beyond D497", "[run]", "[ground]\ncone_index = 9e9\n\n[tyres]\ncontact = \"slip\"\nlaw = \"linear\"\nrelaxation_length = 0.5\ncornering_stiffness = 1e5\nlongitudinal_stiffness = 2e5\nmu = 0.8\n\n[run]", "ground.cone_index", "cone_index = 9e9", "ASABE D497"),
        edit("soil under rolling tyres", "[run]", "[ground]\ncone_index = 600e3\n\n[run]", "ground.cone_index", "cone_index = 600e3", "contact = \"slip\""),
        edit("a driven tyre on soil without its size", "[run]", "[ground]\ncone_index = 600e3\n\n[tyres]\ncontact = \"slip\"\nlaw = \"linear\"\nrelaxation_length = 0.5\ncornering_stiffness = 1e5\nlongitudinal_stiffness = 2e5\nmu = 0.8\n\n[run]", "tyres.size", "[tyres]", "needs its tyre's size"),
        Case { key: Some("start.x"), at: Some("x = -500.0"), ..whole("a start off the grid", Input::Text(off_the_grid), 2, "off the ground") },
        // Names are identifiers (issue #26 item 9): a run folder or a node log outside its folder, a CSV header split.
        edit("a name that climbs out of runs/", "name = \"straight\"", "name = \"../../x\"", "name", "name = \"../../x\"", "only letters, digits"),
        edit("an absolute name", "name = \"straight\"", "name = \"/tmp/x\"", "name", "name = \"/tmp/x\"", "only letters, digits"),
        edit("a name of dots", "name = \"straight\"", "name = \"..\"", "name", "name = \"..\"", "holds `..`"),
        edit("a unit name with a path", "name = \"seeder\"", "name = \"../seeder\"", "unit[2].name", "name = \"../seeder\"", "only letters, digits"),
        edit("a unit name with a comma", "name = \"seeder\"", "name = \"see,der\"", "unit[2].name", "name = \"see,der\"", "only letters, digits"),
        edit("a unit name with a newline", "name = \"seeder\"", "name = \"see\\nder\"", "unit[2].name", "name = \"see\\nder\"", "only letters, digits"),
        // The trailers.
        edit("tyre compressed past its radius", "stiffness = 1000e3", "stiffness = 1e3", "unit[1] (hopper).tyre.stiffness", "stiffness = 1e3", "compressed"),
        edit("axle at the hitch", "hitch_to_axle = 4.5", "hitch_to_axle = 0.0", "unit[1] (hopper).hitch_to_axle", "hitch_to_axle = 0.0", "axle sits at the hitch"),
        edit("no wheels", "wheel_y = [1.5, -1.5]", "wheel_y = []", "unit[1] (hopper).wheel_y", "wheel_y = []", "at least one wheel"),
        edit("a wheel at a string", "wheel_y = [1.5, -1.5]", "wheel_y = [1.5, \"a\"]", "unit[1] (hopper).wheel_y", "wheel_y = [1.5, \"a\"]", "invalid type"),
        edit("negative draft width", "width = 12.2", "width = -12.2", "unit[2] (seeder).draft.width", "draft = {", "≥ 0"),
        Case { key: Some("unit[3] (seeder2).kind"), at: Some("[[unit]]\npreset = \"jd-8345r\""), ..whole("a second tractor", Input::Text(second_tractor), 2, "only the first unit") },
        edit("unknown kind", "kind = \"trailer\"                 # John Deere 1840 air drill", "kind = \"plough\"", "unit[2] (seeder).kind", "kind = \"plough\"", "unknown kind"),
        edit("unknown node", "name = \"seeder\"", "name = \"seeder\"\nnode = \"planter\"", "unit[2] (seeder).node", "node =", "unknown node"),
        edit("two units of one name", "name = \"seeder\"", "name = \"hopper\"", "unit[2] (hopper).name", "name = \"hopper\"\nkind = \"trailer\"                 # John Deere 1840 air drill", "two units"),
        edit("a source of no parameter", "\"draft.tool_height\" = \"(a)\"", "\"draft.tool_height\" = \"(a)\"\ncolour = \"x\"", "unit[2] (seeder).source.colour", "colour = \"x\"", "names no parameter"),
        Case { key: Some("unit"), ..whole("no units", Input::Text(without_units), 2, "missing field `unit`") },
        // Not UTF-8.
        Case { key: Some("start.speed"), at: Some("speed = "), ..whole("bad UTF-8 in a value", Input::Bytes(bad_utf8_in_speed), 2, "not UTF-8") },
        Case { at: Some("# Straight"), ..whole("bad UTF-8 first", Input::Bytes(bad_utf8_first), 2, "byte 0xff at byte offset 0") },
        // Files that are not a small regular file.
        whole("/dev/zero", Input::Path("/dev/zero"), 2, "character device"),
        whole("a directory", Input::Dir, 2, "directory"),
        whole("a FIFO", Input::Fifo, 2, "FIFO"),
        whole("a 2 MiB file", Input::Bytes(two_mib), 2, "--max-scenario-bytes"),
        Case { flags: &["--max-scenario-bytes", "100"], ..whole("beyond --max-scenario-bytes", Input::Edit("name", "name"), 2, "more than the limit of 100") },
        whole("a file that does not exist", Input::Path("/nonexistent/agritrain.toml"), 2, "cannot read"),
        Case { key: Some("run"), ..whole("an empty file", Input::Text(|_| String::new()), 2, "missing field `run`") },
        // Bad flags.
        flag("--max-steps 0", &["--max-steps", "0"], "--max-steps"),
        flag("--max-steps abc", &["--max-steps", "abc"], "--max-steps"),
        flag("--max-rows=-1", &["--max-rows=-1"], "--max-rows"),
        flag("--max-scenario-bytes 0", &["--max-scenario-bytes", "0"], "--max-scenario-bytes"),
        flag("--step-timeout nan", &["--step-timeout", "nan"], "--step-timeout"),
        flag("--rerun bogus", &["--rerun", "bogus"], "rerun"),
        // Runs that fail: exit 1, the reason named.
        whole("a diverging run", Input::Text(diverging), 1, "diverged"),
        Case { flags: &["--max-steps", "40"], ..whole("an adaptive run beyond --max-steps", Input::Edit("integrator = \"rk4\"", "integrator = \"dopri5\"\nmax_step = 1.0\nrtol = 1e-10"), 1, "more than 40 steps") },
    ]
}

/// A bad flag: exit 2, the flag named, the scenario itself fine.
const fn flag(name: &'static str, flags: &'static [&'static str], reason: &'static str) -> Case {
    Case {
        flags,
        names_file: false,
        ..whole(name, Input::Edit("name", "name"), 2, reason)
    }
}

/// Steps of 0.5 s: RK4 is unstable on the tyres' springs.
fn diverging(text: &str) -> String {
    text.replacen("step = 0.01 ", "step = 0.5 ", 1).replacen(
        "output_interval = 0.05",
        "output_interval = 0.5",
        1,
    )
}

/// The shipped field's grid under `scenarios/straight.toml`, the start 500 m off it.
fn off_the_grid(text: &str) -> String {
    let asc = concat!(env!("CARGO_MANIFEST_DIR"), "/../scenarios/field-dem.asc");
    text.replacen(
        "[run]",
        &format!("[ground]\nkind = \"grid\"\nfile = \"{asc}\"\n\n[run]"),
        1,
    )
    .replacen("x = 0.0", "x = -500.0", 1)
}

fn second_tractor(text: &str) -> String {
    format!("{text}\n[[unit]]\npreset = \"jd-8345r\"\n")
}

/// A bad edit of `scenarios/articulated-turn.toml` (made by `input`): its key, where, why.
const fn artic(
    name: &'static str,
    input: Input,
    key: &'static str,
    at: &'static str,
    reason: &'static str,
) -> Case {
    Case {
        key: Some(key),
        at: Some(at),
        ..whole(name, input, 2, reason)
    }
}

/// `scenarios/articulated-turn.toml` with the first `from` replaced by `to`.
fn articulated(from: &str, to: &str) -> String {
    let base = text(&scenario("articulated-turn"));
    assert!(
        base.contains(from),
        "`{from}` is not in articulated-turn.toml"
    );
    base.replacen(from, to, 1)
}

fn artic_psi(_: &str) -> String {
    articulated("input = \"theta\"", "input = \"psi\"")
}

fn artic_theta_45(_: &str) -> String {
    articulated("angle = 0.25 ", "angle = 0.7853981633974483 ")
}

fn artic_theta_60(_: &str) -> String {
    articulated("angle = 0.25 ", "angle = 1.0471975511965976 ")
}

fn artic_hinge_behind(_: &str) -> String {
    articulated(
        "hinge_ahead_of_rear_axle = 1.93",
        "hinge_ahead_of_rear_axle = -0.2",
    )
}

fn artic_hinge_ahead(_: &str) -> String {
    articulated(
        "hinge_ahead_of_rear_axle = 1.93",
        "hinge_ahead_of_rear_axle = 3.86",
    )
}

fn artic_rear_massless(_: &str) -> String {
    articulated("rear_frame = { mass = 10000.0", "rear_frame = { mass = 0.0")
}

fn artic_front_negative(_: &str) -> String {
    articulated(
        "front_frame = { mass = 12000.0",
        "front_frame = { mass = -12000.0",
    )
}

fn artic_driven_none(_: &str) -> String {
    articulated("driven = \"both\"", "driven = \"none\"")
}

fn without_run(text: &str) -> String {
    let a = text.find("[run]").unwrap();
    let b = text.find("[start]").unwrap();
    format!("{}{}", &text[..a], &text[b..])
}

fn without_units(text: &str) -> String {
    text[..text.find("[[unit]]").unwrap()].to_string()
}

fn bad_utf8_in_speed(text: &str) -> Vec<u8> {
    let mut b = text.as_bytes().to_vec();
    let i = text.find("speed = 3.0").unwrap() + "speed = ".len();
    b[i] = 0xe9;
    b
}

fn bad_utf8_first(text: &str) -> Vec<u8> {
    let mut b = vec![0xff];
    b.extend_from_slice(text.as_bytes());
    b
}

fn two_mib(text: &str) -> Vec<u8> {
    let mut b = text.as_bytes().to_vec();
    b.extend(std::iter::repeat_n(b'#', 2 << 20));
    b
}

/// The scenario path of a case in `dir`, made; and the text of the file (for lines).
fn make(case: &Case, dir: &Path, base: &str) -> (PathBuf, Option<String>) {
    let path = dir.join(format!("{}.toml", case.name.replace([' ', '/'], "-")));
    let write = |bytes: &[u8]| std::fs::write(&path, bytes).unwrap();
    let text = match &case.input {
        Input::Edit(from, to) => {
            assert!(
                base.contains(from),
                "{}: `{from}` is not in the scenario",
                case.name
            );
            Some(base.replacen(from, to, 1))
        }
        Input::Text(f) => Some(f(base)),
        Input::Bytes(f) => {
            let bytes = f(base);
            write(&bytes);
            return (path, Some(String::from_utf8_lossy(&bytes).into_owned()));
        }
        Input::Path(p) => return (PathBuf::from(p), None),
        Input::Dir => {
            std::fs::create_dir_all(&path).unwrap();
            return (path, None);
        }
        Input::Fifo => {
            let c = std::ffi::CString::new(path.to_str().unwrap()).unwrap();
            // SAFETY: a valid NUL-terminated path; mkfifo only creates the node.
            assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o600) }, 0, "mkfifo");
            return (path, None);
        }
    };
    let text = text.unwrap();
    write(text.as_bytes());
    (path, Some(text))
}

/// Runs one case; returns what is wrong with its outcome, if anything.
fn check(case: &Case, dir: &Path, base: &str, bin: &Path) -> Option<String> {
    let (path, text) = make(case, dir, base);
    let out = dir.join(format!("{}-out", case.name.replace([' ', '/'], "-")));
    let began = Instant::now();
    let mut child = Command::new(bin)
        .arg("run")
        .arg(&path)
        .args(["--in-process", "--quiet", "--rerun", "off", "--out"])
        .arg(&out)
        .args(case.flags)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        if began.elapsed() > Duration::from_secs(5) {
            let _ = child.kill();
            let _ = child.wait();
            return Some(format!("{}: still running after 5 s", case.name));
        }
        std::thread::sleep(Duration::from_millis(10));
    };
    let mut stderr = String::new();
    std::io::Read::read_to_string(&mut child.stderr.take().unwrap(), &mut stderr).unwrap();
    let mut wrong = Vec::new();
    if status.code() != Some(case.code) {
        wrong.push(format!("exit code {:?}, not {}", status.code(), case.code));
    }
    if stderr.contains("panicked") {
        wrong.push("panicked".into());
    }
    if !stderr.contains(case.reason) {
        wrong.push(format!("no reason `{}`", case.reason));
    }
    let file = path.display().to_string();
    if case.names_file && !stderr.contains(&file) {
        wrong.push(format!("no file `{file}`"));
    }
    if let Some(key) = case.key {
        if !stderr.contains(&format!(": {key}")) {
            wrong.push(format!("no key `{key}`"));
        }
    }
    if let Some(needle) = case.at {
        let text = text.as_deref().unwrap_or_default();
        let i = text.find(needle).expect("the needle is in the scenario");
        let line = text[..i].matches('\n').count() + 1;
        if !stderr.contains(&format!("{file}:{line}:")) {
            wrong.push(format!("no line {line}"));
        }
    }
    if case.code == 2 && out.exists() {
        wrong.push("bad input wrote an output folder".into());
    }
    (!wrong.is_empty()).then(|| format!("{}: {} — stderr: {stderr}", case.name, wrong.join(", ")))
}

/// The whole table, on a few threads (each case runs its own short process).
#[test]
fn bad_input_gets_a_clear_error_and_no_panic() {
    let cases = cases();
    assert!(cases.len() >= 60, "{} cases", cases.len());
    let bin = binaries().join("coordinator");
    let base = text(&scenario("straight"));
    let dir = scratch("bad-input");
    let next = AtomicUsize::new(0);
    let failures: Vec<String> = std::thread::scope(|s| {
        let workers: Vec<_> = (0..4)
            .map(|_| {
                s.spawn(|| {
                    let mut found = Vec::new();
                    while let Some(case) = cases.get(next.fetch_add(1, Ordering::Relaxed)) {
                        found.extend(check(case, &dir, &base, &bin));
                    }
                    found
                })
            })
            .collect();
        workers
            .into_iter()
            .flat_map(|w| w.join().unwrap())
            .collect()
    });
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
