//! The run folder: where a run writes its files. A new run gets a folder of its own,
//! created exclusively (two runs started in the same second get two folders); a folder
//! that holds a run is written into only when asked (`--force`) or resumed; and no file
//! of a run is written through a symbolic link.

use anyhow::Context;
use scenario::Scenario;
use std::fs::{File, OpenOptions};
use std::io::ErrorKind;
use std::os::unix::fs::OpenOptionsExt;
use std::path::{Path, PathBuf};

/// The files whose presence says that a folder holds a run.
pub const RUN_FILES: [&str; 5] = [
    "timeseries.csv",
    "checkpoint.bin",
    "summary.json",
    "scenario.toml",
    "recording.rrd",
];

/// How many folders of one name and second are tried (`-2`, `-3`, …) before giving up.
const SAME_SECOND: u32 = 1000;

/// Where a run writes: a new folder under `runs/` named after the scenario and time,
/// unless given.
pub fn run_dir(scenario: &Scenario, out: Option<&Path>) -> PathBuf {
    match out {
        Some(p) => p.to_path_buf(),
        None => default_dir(&scenario.name),
    }
}

/// `runs/<name>-<UTC time>`.
fn default_dir(name: &str) -> PathBuf {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    PathBuf::from("runs").join(format!("{name}-{}", timestamp(secs)))
}

/// Create the folder of a new run named `name`. Without `out`: a new folder under `runs/`,
/// made exclusively (`-2`, `-3`, … when another run took the name in the same second).
/// With `out`: that folder, created if missing; if it holds a run already
/// ([`RUN_FILES`]), refused unless `force`, in which case that run's files are removed
/// first (a symbolic link among them is removed, never followed).
pub fn create(name: &str, out: Option<&Path>, force: bool) -> anyhow::Result<PathBuf> {
    create_under(Path::new("."), name, out, force)
}

/// [`create`], with the default folder under `root/runs/`.
fn create_under(
    root: &Path,
    name: &str,
    out: Option<&Path>,
    force: bool,
) -> anyhow::Result<PathBuf> {
    match out {
        None => {
            let base = match root {
                r if r == Path::new(".") => default_dir(name),
                r => r.join(default_dir(name)),
            };
            let parent = base.parent().unwrap_or(Path::new("."));
            std::fs::create_dir_all(parent)
                .with_context(|| format!("creating {}", parent.display()))?;
            for k in 1..=SAME_SECOND {
                let dir = match k {
                    1 => base.clone(),
                    k => PathBuf::from(format!("{}-{k}", base.display())),
                };
                match std::fs::create_dir(&dir) {
                    Ok(()) => return Ok(dir),
                    Err(e) if e.kind() == ErrorKind::AlreadyExists => continue,
                    Err(e) => return Err(e).with_context(|| format!("creating {}", dir.display())),
                }
            }
            anyhow::bail!(
                "{}: {SAME_SECOND} runs of this name started within one second; give the folder with --out",
                base.display()
            )
        }
        Some(dir) => {
            match std::fs::symlink_metadata(dir) {
                Err(e) if e.kind() == ErrorKind::NotFound => {
                    std::fs::create_dir_all(dir)
                        .with_context(|| format!("creating {}", dir.display()))?;
                    return Ok(dir.to_path_buf());
                }
                Err(e) => return Err(e).with_context(|| dir.display().to_string()),
                Ok(m) if !m.is_dir() => anyhow::bail!(
                    "{}: --out must be a folder, and this is {}",
                    dir.display(),
                    if m.file_type().is_symlink() {
                        "a symbolic link"
                    } else {
                        "a file"
                    }
                ),
                Ok(_) => {}
            }
            let held: Vec<&str> = RUN_FILES
                .into_iter()
                .filter(|f| std::fs::symlink_metadata(dir.join(f)).is_ok())
                .collect();
            if !held.is_empty() {
                anyhow::ensure!(
                    force,
                    "{} holds a run already ({}): continue it with `coordinator resume {}`, choose another --out, or give --force to replace it",
                    dir.display(),
                    held.join(", "),
                    dir.display()
                );
                for path in replaced(dir)? {
                    std::fs::remove_file(&path)
                        .with_context(|| format!("removing {} (--force)", path.display()))?;
                }
            }
            Ok(dir.to_path_buf())
        }
    }
}

/// The files of a run in `dir` that `--force` removes: [`RUN_FILES`] and the recordings
/// of its resumptions (`recording.<k>.rrd`).
fn replaced(dir: &Path) -> anyhow::Result<Vec<PathBuf>> {
    let mut files = Vec::new();
    for entry in std::fs::read_dir(dir).with_context(|| dir.display().to_string())? {
        let name = entry?.file_name();
        let name = name.to_string_lossy();
        let recording = name.starts_with("recording.") && name.ends_with(".rrd");
        if recording || RUN_FILES.contains(&name.as_ref()) {
            files.push(dir.join(name.as_ref()));
        }
    }
    files.sort();
    Ok(files)
}

/// Create (or truncate) a file of the run for writing and reading back (a rewind hashes
/// what it keeps), never through a symbolic link: a link at `path` is an error naming it.
pub fn create_file(path: &Path) -> anyhow::Result<File> {
    let mut options = OpenOptions::new();
    options.read(true).write(true).create(true).truncate(true);
    open_no_follow(&mut options, path).with_context(|| format!("creating {}", path.display()))
}

/// Open an existing file of the run to read and write it, never through a symbolic link.
pub fn open_file(path: &Path) -> anyhow::Result<File> {
    open_no_follow(OpenOptions::new().read(true).write(true), path)
        .with_context(|| format!("opening {} to continue it", path.display()))
}

fn open_no_follow(options: &mut OpenOptions, path: &Path) -> anyhow::Result<File> {
    match options.custom_flags(libc::O_NOFOLLOW).open(path) {
        Ok(f) => Ok(f),
        Err(e) if e.raw_os_error() == Some(libc::ELOOP) => anyhow::bail!(
            "it is a symbolic link, and a run writes its files only in its own folder"
        ),
        Err(e) => Err(e.into()),
    }
}

/// Write a whole file of the run, never through a symbolic link.
pub fn write_file(path: &Path, bytes: &[u8]) -> anyhow::Result<()> {
    use std::io::Write;
    create_file(path)?
        .write_all(bytes)
        .with_context(|| format!("writing {}", path.display()))
}

/// UTC time as YYYYMMDD-HHMMSS (civil-from-days, H. Hinnant's algorithm).
fn timestamp(secs: u64) -> String {
    let days = (secs / 86_400) as i64;
    let rem = secs % 86_400;
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!(
        "{y:04}{m:02}{d:02}-{:02}{:02}{:02}",
        rem / 3600,
        rem / 60 % 60,
        rem % 60
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(what: &str) -> PathBuf {
        let dir =
            std::env::temp_dir().join(format!("agritrain-folder-{what}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    /// Runs started together never share a folder (issue #26 item 10).
    #[test]
    fn runs_started_in_one_second_get_folders_of_their_own() {
        let root = scratch("second");
        let dirs: Vec<PathBuf> = (0..5)
            .map(|_| create_under(&root, "harmonic-steer", None, false).unwrap())
            .collect();
        let mut unique = dirs.clone();
        unique.sort();
        unique.dedup();
        assert_eq!(unique.len(), dirs.len(), "{dirs:?}");
        assert!(dirs.iter().all(|d| d.starts_with(root.join("runs"))));
    }

    /// `--out` into a folder that holds a run is refused unless forced; forced, the old
    /// run's files go (a link among them removed, its target untouched).
    #[test]
    fn a_folder_holding_a_run_is_refused_unless_forced() {
        let root = scratch("force");
        let out = root.join("run");
        assert_eq!(create_under(&root, "x", Some(&out), false).unwrap(), out);
        // An empty folder, or one of other files, is taken.
        std::fs::write(out.join("notes.txt"), "mine").unwrap();
        create_under(&root, "x", Some(&out), false).unwrap();
        std::fs::write(out.join("timeseries.csv"), "t\n0\n").unwrap();
        std::fs::write(out.join("recording.1.rrd"), "r").unwrap();
        let target = root.join("precious");
        std::fs::write(&target, "keep").unwrap();
        std::os::unix::fs::symlink(&target, out.join("summary.json")).unwrap();
        let err = format!(
            "{:#}",
            create_under(&root, "x", Some(&out), false).unwrap_err()
        );
        assert!(
            err.contains("holds a run already") && err.contains("--force"),
            "{err}"
        );
        assert!(
            err.contains("timeseries.csv") && err.contains("summary.json"),
            "{err}"
        );
        assert!(
            out.join("timeseries.csv").exists(),
            "a refusal removes nothing"
        );
        create_under(&root, "x", Some(&out), true).unwrap();
        for gone in ["timeseries.csv", "summary.json", "recording.1.rrd"] {
            assert!(std::fs::symlink_metadata(out.join(gone)).is_err(), "{gone}");
        }
        assert_eq!(
            std::fs::read_to_string(out.join("notes.txt")).unwrap(),
            "mine"
        );
        assert_eq!(std::fs::read_to_string(&target).unwrap(), "keep");
        // A file where the folder should be.
        let file = root.join("file");
        std::fs::write(&file, "").unwrap();
        let err = format!(
            "{:#}",
            create_under(&root, "x", Some(&file), true).unwrap_err()
        );
        assert!(err.contains("must be a folder"), "{err}");
    }

    /// A file of the run is never written through a symbolic link.
    #[test]
    fn no_file_is_written_through_a_link() {
        let root = scratch("link");
        let target = root.join("elsewhere.csv");
        std::fs::write(&target, "theirs").unwrap();
        let link = root.join("timeseries.csv");
        std::os::unix::fs::symlink(&target, &link).unwrap();
        for err in [
            create_file(&link).map(drop).unwrap_err(),
            open_file(&link).map(drop).unwrap_err(),
            write_file(&link, b"ours").unwrap_err(),
        ] {
            let err = format!("{err:#}");
            assert!(
                err.contains("symbolic link") && err.contains("timeseries.csv"),
                "{err}"
            );
        }
        assert_eq!(std::fs::read_to_string(&target).unwrap(), "theirs");
        write_file(&root.join("plain.csv"), b"ours").unwrap();
        assert_eq!(
            std::fs::read_to_string(root.join("plain.csv")).unwrap(),
            "ours"
        );
    }
}
