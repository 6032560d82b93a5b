//! `cargo bench -p run --bench call -- SCENARIO N`: N in-process runs of a scenario as a
//! Rust program makes them (a folder, its `scenario.toml`, the engine, the run with the
//! CSV and the summary, `summary.json` read back), each timed from the folder's creation
//! to the summary read. One line per run: `rust <seconds>`. The Python package's call
//! (`agritrain.run(s, out=…)`) does the same and more; bench/python-overhead.py sets the
//! two side by side.

use std::path::PathBuf;
use std::time::Instant;

fn main() -> anyhow::Result<()> {
    // `cargo bench` passes `--bench` first; the rest is ours.
    let args: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| a != "--bench")
        .collect();
    let [path, n] = &args[..] else {
        anyhow::bail!("usage: cargo bench -p run --bench call -- SCENARIO N");
    };
    let n: usize = n.parse()?;
    let scenario = scenario::Scenario::load(path.as_ref())?;
    let root = std::env::temp_dir().join(format!("agritrain-bench-call-{}", std::process::id()));
    for k in 0..n {
        let dir: PathBuf = root.join(k.to_string());
        let began = Instant::now();
        std::fs::create_dir_all(&dir)?;
        run::folder::write_file(&dir.join("scenario.toml"), scenario.text.as_bytes())?;
        let mut engine = run::InProcess::new(&scenario)?;
        let outcome = run::run_with(&scenario, &dir, &mut engine, run::RunSetup::quiet())?;
        let summary = std::fs::read_to_string(dir.join(run::sinks::SUMMARY))?;
        let took = began.elapsed().as_secs_f64();
        anyhow::ensure!(outcome.report.rows > 0 && !summary.is_empty());
        println!("rust {took:.6}");
        std::fs::remove_dir_all(&dir)?;
    }
    let _ = std::fs::remove_dir_all(&root);
    Ok(())
}
