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

/// A grid far larger than one message (400 × 300 samples: a configuration document of
/// 1.37 MB, against a message's 1 MiB and the low-latency transport's 64 KiB batch)
/// travels in parts (docs/protocol.md, "Configure in parts"): over the low-latency
/// transport the distributed run equals the in-process one byte for byte.
#[test]
fn a_large_grid_travels_in_parts_over_the_low_latency_transport() {
    let dir = scratch("ground-parts");
    let (nc, nr, cell) = (400usize, 300usize, 1.0);
    let mut asc = format!(
        "ncols {nc}\nnrows {nr}\nxllcorner -50.0\nyllcorner -150.0\ncellsize {cell}\nNODATA_value -9999\n"
    );
    for j in 0..nr {
        let y = -150.0 + (nr - 1 - j) as f64 * cell + 0.5 * cell;
        let row: Vec<String> = (0..nc)
            .map(|i| {
                let x = -50.0 + i as f64 * cell + 0.5 * cell;
                format!("{:.6}", 100.0 + 0.4 * (x / 23.0).sin() * (y / 17.0).cos())
            })
            .collect();
        asc.push_str(&row.join(" "));
        asc.push('\n');
    }
    std::fs::write(dir.join("large.asc"), asc).unwrap();
    let path = shortened("field-dem", 0.6, &dir);
    let text = text(&path);
    let file = text.lines().find(|l| l.starts_with("file = ")).unwrap();
    let large = format!("file = {:?}", dir.join("large.asc").display().to_string());
    std::fs::write(&path, text.replacen(file, &large, 1)).unwrap();
    let s = scenario::Scenario::load(&path).unwrap();
    let doc = leader::lockstep::unit_config(&s, s.models().remove(0))
        .to_document()
        .unwrap();
    assert!(doc.len() > proto::codec::MAX_MESSAGE, "{} bytes", doc.len());
    let a = run_in_process(&path, dir.join("ref"));
    let b = super::run_distributed_lowlatency(&path, dir.join("dist"));
    assert_same(&a, &b);
}
