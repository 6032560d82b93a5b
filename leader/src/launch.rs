//! Starting node processes for a local run: the coordinator launches one node binary
//! per unit and stops them at the end. They link over unix sockets in a folder only
//! this user can enter ([`PrivateDir`]), never an open TCP port, and get the run token
//! in their environment (docs/security.md).

use net::claim::{RunToken, TOKEN_ENV};
use proto::Role;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};

/// What a spawned node proves itself with: the run token, and its `--secure` identity
/// folder if the run is secure.
#[derive(Clone, Copy)]
pub struct Credentials<'a> {
    pub token: &'a RunToken,
    pub secure: Option<&'a Path>,
}

/// A folder of mode 0700 for the sockets of a local run, removed when dropped.
#[derive(Debug)]
pub struct PrivateDir {
    path: PathBuf,
}

impl PrivateDir {
    pub fn new() -> anyhow::Result<Self> {
        use std::os::unix::fs::DirBuilderExt;
        let path = std::env::temp_dir().join(format!("agritrain-{:016x}", net::random_id()));
        std::fs::DirBuilder::new()
            .mode(0o700)
            .create(&path)
            .map_err(|e| anyhow::anyhow!("creating the private folder {}: {e}", path.display()))?;
        Ok(Self { path })
    }

    /// The zenoh endpoint of a unix socket named `name` in this folder.
    pub fn endpoint(&self, name: &str) -> String {
        format!(
            "unixsock-stream/{}",
            self.path.join(format!("{name}.sock")).display()
        )
    }
}

impl Drop for PrivateDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.path);
    }
}

/// Node processes started by this coordinator; killed when dropped.
#[derive(Default)]
pub struct Children {
    procs: Vec<(String, Child)>,
    /// Where each node's stderr goes (`<name>.log`); the terminal if `None`. The
    /// coordinator reports what matters: a node's own lines would come first and blame
    /// the wrong party.
    pub log_dir: Option<PathBuf>,
    /// The transport lease the nodes use, if not their default.
    pub lease: Option<std::time::Duration>,
    /// The nodes' spin budget, if not their default.
    pub spin: Option<std::time::Duration>,
    /// Whether the nodes use zenoh's low-latency transport (as the coordinator does).
    pub lowlatency: bool,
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
    /// holding `token`, with the identity folder `secure` if given. A node listens
    /// beside the coordinator: on a unix socket in the same private folder, or on a
    /// loopback port (TLS with `secure`).
    pub fn spawn(
        &mut self,
        dir: &Path,
        role: Role,
        id: u64,
        endpoints: &[String],
        name: &str,
        credentials: Credentials,
    ) -> anyhow::Result<()> {
        let Credentials { token, secure } = credentials;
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
        let listen = match endpoints
            .iter()
            .find_map(|e| e.strip_prefix("unixsock-stream/"))
        {
            Some(sock) if secure.is_none() => {
                let folder = Path::new(sock).parent().unwrap_or(Path::new("/tmp"));
                format!(
                    "unixsock-stream/{}",
                    folder.join(format!("{id:016x}.sock")).display()
                )
            }
            _ if secure.is_some() => "tls/127.0.0.1:0".to_string(),
            _ => "tcp/127.0.0.1:0".to_string(),
        };
        cmd.env(TOKEN_ENV, token.to_hex());
        if let Some(lease) = self.lease {
            cmd.arg("--lease").arg(lease.as_secs_f64().to_string());
        }
        if let Some(spin) = self.spin {
            cmd.arg("--spin-us").arg(spin.as_micros().to_string());
        }
        if self.lowlatency {
            cmd.arg("--lowlatency");
        }
        cmd.args([
            "--listen",
            &listen,
            "--id",
            &format!("{id:016x}"),
            "--wait",
            "60",
        ]);
        cmd.stdin(Stdio::null());
        if let Some(dir) = &self.log_dir {
            std::fs::create_dir_all(dir)
                .map_err(|e| anyhow::anyhow!("creating {}: {e}", dir.display()))?;
            let log = dir.join(format!("{name}.log"));
            let file = run::folder::create_file(&log)?;
            cmd.stderr(file);
        }
        // Its own process group: a Ctrl-C at the terminal reaches the coordinator only,
        // which stops the nodes through the protocol and writes what it has.
        std::os::unix::process::CommandExt::process_group(&mut cmd, 0);
        never_outlive(&mut cmd);
        let child = cmd
            .spawn()
            .map_err(|e| anyhow::anyhow!("starting {}: {e}", exe.display()))?;
        self.procs.push((name.to_string(), child));
        Ok(())
    }

    /// The first child that has exited, with its status.
    pub fn exited(&mut self) -> Option<(String, std::process::ExitStatus)> {
        self.exited_but(|_| false)
    }

    /// The first child that has exited, of those that `known` does not already explain.
    pub fn exited_but(
        &mut self,
        known: impl Fn(&str) -> bool,
    ) -> Option<(String, std::process::ExitStatus)> {
        self.procs
            .iter_mut()
            .filter(|(n, _)| !known(n))
            .find_map(|(n, c)| c.try_wait().ok().flatten().map(|s| (n.clone(), s)))
    }

    /// Whether the child of unit `name` is still running (`None`: not started here).
    pub fn running(&mut self, name: &str) -> Option<bool> {
        self.procs
            .iter_mut()
            .find(|(n, _)| n == name)
            .map(|(_, c)| matches!(c.try_wait(), Ok(None)))
    }

    /// Kill the child of unit `name` now (it is frozen or unreachable).
    pub fn kill(&mut self, name: &str) {
        for (n, c) in &mut self.procs {
            if n == name {
                let _ = c.kill();
                let _ = c.wait();
            }
        }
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

/// The pause between two node processes started: at most 50 a second, so that a long
/// train's start does not swamp the machine.
pub const SPAWN_INTERVAL: std::time::Duration = std::time::Duration::from_millis(20);

/// A spawned node never outlives the coordinator, however it ends (SIGKILL included):
/// the kernel sends it SIGKILL when the thread that started it ends
/// (`PR_SET_PDEATHSIG`); one whose parent ended before that took effect exits at once.
fn never_outlive(cmd: &mut Command) {
    let parent = std::process::id() as libc::pid_t;
    let on_death = move || -> std::io::Result<()> {
        // SAFETY: only async-signal-safe system calls between fork and exec.
        unsafe {
            if libc::prctl(
                libc::PR_SET_PDEATHSIG,
                libc::SIGKILL as libc::c_ulong,
                0,
                0,
                0,
            ) != 0
            {
                return Err(std::io::Error::last_os_error());
            }
            if libc::getppid() != parent {
                libc::_exit(1);
            }
        }
        Ok(())
    };
    // SAFETY: the closure allocates nothing and calls only prctl, getppid and _exit.
    unsafe {
        std::os::unix::process::CommandExt::pre_exec(cmd, on_death);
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
