//! The identities of a secure run (`--secure`, docs/security.md): the coordinator's own,
//! and, when it starts the nodes itself, the unit folders beside it that `coordinator
//! certs` made (DIR/coordinator → DIR/unit-0 …), handed to the nodes one each.

use net::secure::{Identity, Who};
use std::path::{Path, PathBuf};

/// Check that `dir` holds the coordinator's identity, made for at least `units` units.
pub fn coordinator(dir: &Path, units: usize) -> anyhow::Result<Identity> {
    let me = Identity::load(dir)?;
    anyhow::ensure!(
        me.who() == Who::Coordinator,
        "--secure {}: this is {}'s identity, not the coordinator's (DIR/coordinator)",
        dir.display(),
        me.who()
    );
    anyhow::ensure!(
        units <= me.units() as usize,
        "the scenario has {units} units but the certificates of {} were made for {}; make new ones with `coordinator certs DIR --units {units} --force`",
        dir.display(),
        me.units()
    );
    Ok(me)
}

/// The identity folders of units 0 … units-1 beside the coordinator's, each checked to
/// be that unit's and of the same run.
pub fn unit_folders(me: &Identity, units: usize) -> anyhow::Result<Vec<PathBuf>> {
    let parent = me.dir().parent().unwrap_or(me.dir());
    (0..units as u32)
        .map(|i| {
            let dir = parent.join(Who::Unit(i).folder());
            let unit = Identity::load(&dir).map_err(|e| {
                e.context(format!(
                    "starting the nodes here with --secure needs the unit folders beside {} (or run with --no-spawn)",
                    me.dir().display()
                ))
            })?;
            anyhow::ensure!(
                unit.who() == Who::Unit(i),
                "{} holds {}'s identity, not unit {i}'s",
                dir.display(),
                unit.who()
            );
            anyhow::ensure!(
                unit.same_run(me),
                "{} belongs to another run than {} (another CA)",
                dir.display(),
                me.dir().display()
            );
            Ok(dir)
        })
        .collect()
}
