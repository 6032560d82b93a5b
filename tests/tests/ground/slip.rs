//! Tyres that slip over the wire (issue #22): on every shipped slip scenario the
//! distributed run (each node building its tyres and soil from its `Configure`) equals
//! the in-process run byte for byte, in the exact and in the macro coupling.

use super::{assert_same, run_distributed, run_in_process};
use agritrain_tests::*;

#[test]
fn slip_runs_are_the_same_in_both_modes_and_couplings() {
    let dir = scratch("slip-modes");
    for name in ["side-slope-slip", "headland-turn", "soft-soil-draft"] {
        let case = dir.join(name);
        std::fs::create_dir_all(&case).unwrap();
        let path = shortened(name, 1.0, &case);
        let a = run_in_process(&path, case.join("ref"));
        let b = run_distributed(&path, case.join("dist"));
        assert_same(&a, &b);
        let text = text(&path).replacen(
            "[run]\n",
            "[run]\ncoupling = \"macro\"\nmacro_step = 0.025\n",
            1,
        );
        let macro_path = case.join("macro.toml");
        std::fs::write(&macro_path, text).unwrap();
        let a = run_in_process(&macro_path, case.join("macro-ref"));
        let b = run_distributed(&macro_path, case.join("macro-dist"));
        assert_same(&a, &b);
    }
}
