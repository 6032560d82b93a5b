//! Starting node processes for a local run: the coordinator launches one node binary
//! per unit, as zenoh peers on loopback, and stops them at the end.

use proto::Role;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};

/// Node processes started by this coordinator; killed when dropped.
#[derive(Default)]
pub struct Children {
    procs: Vec<(String, Child)>,
}

/// Where the node binaries are: beside the running executable (cargo puts every
/// binary of the workspace in one folder), or `AGRITRAIN_BIN_DIR`.
pub fn bin_dir() -> PathBuf {
    if let Some(d) = std::env::var_os("AGRITRAIN_BIN_DIR") {
        return PathBuf::from(d);
    }
    let exe = std::env::current_exe().unwrap_or_default();
    let dir = exe.parent().map(Path::to_path_buf).unwrap_or_default();
    // Test executables live one level down, in deps/.
    if dir.ends_with("deps") {
        dir.parent().map(Path::to_path_buf).unwrap_or(dir)
    } else {
        dir
    }
}

impl Children {
    /// Start the node binary for `role` with node id `id`, connecting to `endpoints`,
    /// with the identity folder `secure` if given.
    pub fn spawn(
        &mut self,
        dir: &Path,
        role: Role,
        id: u64,
        endpoints: &[String],
        name: &str,
        secure: Option<&Path>,
    ) -> anyhow::Result<()> {
        let exe = dir.join(role.binary());
        anyhow::ensure!(
            exe.exists(),
            "{} not found in {} (build it with `cargo build --release --bins`, or set AGRITRAIN_BIN_DIR)",
            role.binary(),
            dir.display()
        );
        let mut cmd = Command::new(&exe);
        for e in endpoints {
            cmd.arg("--connect").arg(e);
        }
        if let Some(identity) = secure {
            cmd.arg("--secure").arg(identity);
        }
        let listen = if secure.is_some() {
            "tls/127.0.0.1:0"
        } else {
            "tcp/127.0.0.1:0"
        };
        cmd.args([
            "--listen",
            listen,
            "--id",
            &format!("{id:016x}"),
            "--wait",
            "60",
        ]);
        cmd.stdin(Stdio::null());
        let child = cmd
            .spawn()
            .map_err(|e| anyhow::anyhow!("starting {}: {e}", exe.display()))?;
        self.procs.push((name.to_string(), child));
        Ok(())
    }

    /// The first child that has exited, with its status.
    pub fn exited(&mut self) -> Option<(String, std::process::ExitStatus)> {
        self.procs
            .iter_mut()
            .find_map(|(n, c)| c.try_wait().ok().flatten().map(|s| (n.clone(), s)))
    }

    /// Wait up to `grace` for every child to exit by itself, then kill the rest.
    pub fn shutdown(&mut self, grace: std::time::Duration) {
        let until = std::time::Instant::now() + grace;
        for (_, c) in &mut self.procs {
            while std::time::Instant::now() < until {
                if let Ok(Some(_)) = c.try_wait() {
                    break;
                }
                std::thread::sleep(std::time::Duration::from_millis(10));
            }
            let _ = c.kill();
            let _ = c.wait();
        }
        self.procs.clear();
    }

    /// Process ids, by unit name (for fault-injection tests).
    pub fn pids(&self) -> Vec<(String, u32)> {
        self.procs
            .iter()
            .map(|(n, c)| (n.clone(), c.id()))
            .collect()
    }
}

impl Drop for Children {
    fn drop(&mut self) {
        for (_, c) in &mut self.procs {
            let _ = c.kill();
            let _ = c.wait();
        }
    }
}
