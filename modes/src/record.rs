//! `modes.rrd`: the analysis for the rerun viewer, on a `speed` timeline (the speed in
//! mm/s): at each speed the root locus as labelled points (real part [1/s], frequency
//! [Hz]) and each oscillatory mode's damping ratio under `damping_ratio/<name>`.

use dynamics::modes::Analysis;
use std::collections::BTreeMap;
use std::path::Path;

/// Save the analysis to `path`.
pub fn save(path: &Path, name: &str, analyses: &[Analysis]) -> anyhow::Result<()> {
    let rec = rerun::RecordingStreamBuilder::new("agritrain")
        .recording_name(format!("modes of {name}"))
        .save(path)?;
    for a in analyses {
        rec.set_time_sequence("speed", (a.speed * 1000.0).round() as i64);
        rec.log("speed", &rerun::Scalars::single(a.speed))?;
        let shown: Vec<_> = a.modes.iter().filter(|m| !m.neutral).collect();
        rec.log(
            "root_locus",
            &rerun::Points2D::new(shown.iter().map(|m| (m.re as f32, m.frequency as f32)))
                .with_labels(shown.iter().map(|m| m.name.clone())),
        )?;
        let mut damping: BTreeMap<String, Vec<f64>> = BTreeMap::new();
        for m in shown.iter().filter(|m| m.im > 0.0) {
            damping
                .entry(path_part(&m.name))
                .or_default()
                .push(m.damping);
        }
        for (part, values) in damping {
            rec.log(
                format!("damping_ratio/{part}"),
                &rerun::Scalars::new(values),
            )?;
        }
    }
    rec.flush_blocking()?;
    Ok(())
}

/// A mode's name as one entity path part: letters and digits kept, the rest `_`.
fn path_part(name: &str) -> String {
    name.chars()
        .map(|c| if c.is_alphanumeric() { c } else { '_' })
        .collect()
}
