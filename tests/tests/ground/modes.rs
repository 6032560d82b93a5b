//! The ground over the wire (issue #21): on every shipped ground scenario the distributed
//! run (each node building its world from its `Configure`) equals the in-process run byte
//! for byte, in the exact and in the macro coupling.

use super::{assert_same, run_distributed, run_in_process};
use agritrain_tests::*;

#[test]
fn ground_runs_are_the_same_in_both_modes_and_couplings() {
    let dir = scratch("ground-modes");
    for name in ["side-slope", "uphill", "rough-field", "field-dem"] {
        let case = dir.join(name);
        std::fs::create_dir_all(&case).unwrap();
        let path = shortened(name, 1.5, &case);
        let a = run_in_process(&path, case.join("ref"));
        let b = run_distributed(&path, case.join("dist"));
        assert_same(&a, &b);
        // The macro coupling, 50 ms macro steps.
        let text = text(&path).replacen(
            "[run]\n",
            "[run]\ncoupling = \"macro\"\nmacro_step = 0.05\n",
            1,
        );
        let macro_path = case.join("macro.toml");
        std::fs::write(&macro_path, text).unwrap();
        let a = run_in_process(&macro_path, case.join("macro-ref"));
        let b = run_distributed(&macro_path, case.join("macro-dist"));
        assert_same(&a, &b);
    }
}
