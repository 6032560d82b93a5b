//! Two network namespaces joined by a veth pair (10.77.0.1/24 and 10.77.0.2/24), as two
//! hosts for tests across a real network link. Needs root and `ip netns`; everything made
//! here (the namespaces and the processes started in them) is removed on drop.

use std::path::Path;
use std::process::{Child, Command};
use std::sync::atomic::{AtomicU32, Ordering};

/// The address of each side.
pub const ADDRESSES: [&str; 2] = ["10.77.0.1", "10.77.0.2"];

/// The pair of namespaces, and the processes started in them.
pub struct Pair {
    names: [String; 2],
    children: Vec<Child>,
}

fn ip(args: &[&str]) -> Result<(), String> {
    let out = Command::new("ip")
        .args(args)
        .output()
        .map_err(|e| format!("`ip` cannot be run: {e}"))?;
    if out.status.success() {
        Ok(())
    } else {
        Err(format!(
            "`ip {}` failed: {}",
            args.join(" "),
            String::from_utf8_lossy(&out.stderr).trim()
        ))
    }
}

fn is_root() -> bool {
    use std::os::unix::fs::MetadataExt;
    std::fs::metadata("/proc/self").is_ok_and(|m| m.uid() == 0)
}

impl Pair {
    /// Make a fresh pair, named uniquely for this process; `Err` says why it cannot be
    /// made here (not root, no `ip netns`), for the test to print and skip.
    pub fn new() -> Result<Pair, String> {
        if !is_root() {
            return Err("network namespaces need root".into());
        }
        static NEXT: AtomicU32 = AtomicU32::new(0);
        let n = NEXT.fetch_add(1, Ordering::Relaxed);
        let stem = format!("at{}x{n}", std::process::id());
        let pair = Pair {
            names: [format!("{stem}a"), format!("{stem}b")],
            children: Vec::new(),
        };
        // Drop removes what was made even if a step fails.
        for name in &pair.names {
            ip(&["netns", "add", name])?;
        }
        let veth = [format!("{stem}va"), format!("{stem}vb")];
        let (a, b) = (&pair.names[0], &pair.names[1]);
        ip(&[
            "link", "add", &veth[0], "netns", a, "type", "veth", "peer", "name", &veth[1], "netns",
            b,
        ])?;
        for side in 0..2 {
            let ns = &pair.names[side];
            let address = format!("{}/24", ADDRESSES[side]);
            ip(&["-n", ns, "addr", "add", &address, "dev", &veth[side]])?;
            ip(&["-n", ns, "link", "set", &veth[side], "up"])?;
            ip(&["-n", ns, "link", "set", "lo", "up"])?;
        }
        Ok(pair)
    }

    /// The name of side `side`'s namespace (under /var/run/netns).
    pub fn name(&self, side: usize) -> &str {
        &self.names[side]
    }

    /// A command that runs `program` inside side `side` (0 or 1).
    pub fn command(&self, side: usize, program: &Path) -> Command {
        let mut c = Command::new("ip");
        c.args(["netns", "exec", &self.names[side]]).arg(program);
        c
    }

    /// Take side `side`'s end of the link down (`up = false`) or up again: an outage
    /// between the two hosts.
    pub fn set_link(&self, side: usize, up: bool) -> Result<(), String> {
        let stem = self.names[0].strip_suffix('a').unwrap_or(&self.names[0]);
        let veth = format!("{stem}v{}", ["a", "b"][side]);
        let state = if up { "up" } else { "down" };
        ip(&["-n", &self.names[side], "link", "set", &veth, state])
    }

    /// Keep a started process (it is killed when the pair is dropped); its number for
    /// [`Pair::child`].
    pub fn adopt(&mut self, child: Child) -> usize {
        self.children.push(child);
        self.children.len() - 1
    }

    /// The `i`-th adopted process.
    pub fn child(&mut self, i: usize) -> &mut Child {
        &mut self.children[i]
    }
}

impl Drop for Pair {
    fn drop(&mut self) {
        for c in &mut self.children {
            let _ = c.kill();
            let _ = c.wait();
        }
        for name in &self.names {
            let _ = ip(&["netns", "del", name]);
        }
    }
}
