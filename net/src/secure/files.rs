//! The files of an identity folder, and reading and writing them with the permissions
//! they need: private files (key, token) readable by their owner only.

use anyhow::Context;
use std::path::{Path, PathBuf};

/// The run's CA certificate (public; every participant trusts it).
pub const CA: &str = "ca.pem";
/// The participant's certificate (public).
pub const CERT: &str = "cert.pem";
/// The participant's private key (owner only).
pub const KEY: &str = "key.pem";
/// The run token, 64 hex digits (owner only).
pub const TOKEN: &str = "token";
/// The number of units the certificates were made for (public).
pub const UNITS: &str = "units";

/// What an identity folder holds, for error messages.
const HOLDS: &str = "an identity folder made by `coordinator certs` holds ca.pem, cert.pem, key.pem, token and units";

/// A file of an identity folder; the error names it.
pub fn read(dir: &Path, name: &str) -> anyhow::Result<Vec<u8>> {
    let path = dir.join(name);
    match std::fs::read(&path) {
        Ok(bytes) => Ok(bytes),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            anyhow::bail!("{} is missing ({HOLDS})", path.display())
        }
        Err(e) => Err(e).with_context(|| format!("{} cannot be read", path.display())),
    }
}

/// A private file of an identity folder: refused if its group or others may access it.
pub fn read_private(dir: &Path, name: &str) -> anyhow::Result<Vec<u8>> {
    let bytes = read(dir, name)?;
    check_private(&dir.join(name))?;
    Ok(bytes)
}

#[cfg(unix)]
fn check_private(path: &Path) -> anyhow::Result<()> {
    use std::os::unix::fs::PermissionsExt;
    let mode = std::fs::metadata(path)
        .with_context(|| format!("{} cannot be read", path.display()))?
        .permissions()
        .mode();
    anyhow::ensure!(
        mode & 0o077 == 0,
        "{} is open to its group or others (mode {:04o}); it must be private to its owner: chmod 600 {}",
        path.display(),
        mode & 0o7777,
        path.display()
    );
    Ok(())
}

#[cfg(not(unix))]
fn check_private(_path: &Path) -> anyhow::Result<()> {
    Ok(())
}

/// A UTF-8 text file of an identity folder.
pub fn read_text(dir: &Path, name: &str, private: bool) -> anyhow::Result<String> {
    let bytes = if private {
        read_private(dir, name)?
    } else {
        read(dir, name)?
    };
    String::from_utf8(bytes)
        .map_err(|_| anyhow::anyhow!("{} is not text", dir.join(name).display()))
}

/// Write a new file (it must not exist) with permission bits `mode`.
pub fn create(path: &Path, bytes: &[u8], mode: u32) -> anyhow::Result<()> {
    use std::io::Write;
    let mut options = std::fs::OpenOptions::new();
    options.write(true).create_new(true);
    #[cfg(unix)]
    {
        use std::os::unix::fs::OpenOptionsExt;
        options.mode(mode);
    }
    #[cfg(not(unix))]
    let _ = mode;
    let mut f = options
        .open(path)
        .with_context(|| format!("creating {}", path.display()))?;
    f.write_all(bytes)
        .and_then(|_| f.sync_all())
        .with_context(|| format!("writing {}", path.display()))
}

/// Make a new folder (it must not exist) open to its owner only.
pub fn create_dir(path: &Path) -> anyhow::Result<PathBuf> {
    let mut builder = std::fs::DirBuilder::new();
    #[cfg(unix)]
    {
        use std::os::unix::fs::DirBuilderExt;
        builder.mode(0o700);
    }
    builder
        .create(path)
        .with_context(|| format!("creating {}", path.display()))?;
    Ok(path.to_path_buf())
}
