//! A TCP relay that holds every byte back by a fixed delay in each direction: the link
//! latency between two hosts, for tests across network namespaces on a kernel without
//! the `netem` qdisc. It runs in threads that have entered a namespace (`setns`), so it
//! listens there and reaches the other host over the veth link.

use std::io::{Read, Write};
use std::net::{Shutdown, SocketAddr, TcpListener, TcpStream};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{mpsc, Arc};
use std::thread;
use std::time::{Duration, Instant};

/// A running relay; stops accepting when dropped (open connections end with their peers).
pub struct Relay {
    stop: Arc<AtomicBool>,
}

impl Relay {
    /// Listen on `listen` inside network namespace `netns` (its name under
    /// /var/run/netns; `None`: this one) and forward each connection to `target`, every
    /// chunk delayed by `delay` on its way in either direction.
    pub fn start(
        netns: Option<&str>,
        listen: SocketAddr,
        target: SocketAddr,
        delay: Duration,
    ) -> Result<Relay, String> {
        let stop = Arc::new(AtomicBool::new(false));
        let (ready, bound) = mpsc::channel();
        let netns = netns.map(str::to_owned);
        let flag = stop.clone();
        thread::spawn(move || {
            let listener = netns
                .as_deref()
                .map_or(Ok(()), enter)
                .and_then(|()| TcpListener::bind(listen).map_err(|e| format!("bind {listen}: {e}")))
                .and_then(|l| {
                    l.set_nonblocking(true).map_err(|e| e.to_string())?;
                    Ok(l)
                });
            let listener = match listener {
                Ok(l) => {
                    let _ = ready.send(Ok(()));
                    l
                }
                Err(e) => {
                    let _ = ready.send(Err(e));
                    return;
                }
            };
            while !flag.load(Ordering::Relaxed) {
                match listener.accept() {
                    Ok((client, _)) => {
                        // Threads started here stay in this thread's namespace.
                        thread::spawn(move || connect(client, target, delay));
                    }
                    Err(_) => thread::sleep(Duration::from_millis(10)),
                }
            }
        });
        bound
            .recv_timeout(Duration::from_secs(10))
            .map_err(|_| "the relay did not start".to_string())??;
        Ok(Relay { stop })
    }
}

impl Drop for Relay {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
    }
}

/// Move the calling thread into network namespace `name`.
fn enter(name: &str) -> Result<(), String> {
    let path = format!("/var/run/netns/{name}");
    let file = std::fs::File::open(&path).map_err(|e| format!("{path}: {e}"))?;
    use std::os::fd::AsRawFd;
    // SAFETY: setns on an open namespace file descriptor affects only this thread.
    let r = unsafe { libc::setns(file.as_raw_fd(), libc::CLONE_NEWNET) };
    if r != 0 {
        return Err(format!("setns {path}: {}", std::io::Error::last_os_error()));
    }
    Ok(())
}

fn connect(client: TcpStream, target: SocketAddr, delay: Duration) {
    let Ok(server) = TcpStream::connect_timeout(&target, Duration::from_secs(5)) else {
        return;
    };
    for s in [&client, &server] {
        let _ = s.set_nodelay(true);
    }
    let (c2, s2) = match (client.try_clone(), server.try_clone()) {
        (Ok(c), Ok(s)) => (c, s),
        _ => return,
    };
    thread::spawn(move || pump(c2, s2, delay));
    pump(server, client, delay);
}

/// Copy `from` to `to`, each chunk written `delay` after it was read.
fn pump(mut from: TcpStream, mut to: TcpStream, delay: Duration) {
    let (tx, rx) = mpsc::channel::<(Instant, Vec<u8>)>();
    let writer = thread::spawn(move || {
        for (due, bytes) in rx {
            wait_until(due);
            if to.write_all(&bytes).is_err() {
                break;
            }
        }
        let _ = to.shutdown(Shutdown::Write);
    });
    let mut buf = vec![0u8; 64 * 1024];
    loop {
        match from.read(&mut buf) {
            Ok(0) | Err(_) => break,
            Ok(n) => {
                if tx
                    .send((Instant::now() + delay, buf[..n].to_vec()))
                    .is_err()
                {
                    break;
                }
            }
        }
    }
    drop(tx);
    let _ = writer.join();
}

/// Sleep until shortly before `due`, then spin: sleeps overshoot by tens of µs.
fn wait_until(due: Instant) {
    const SPIN: Duration = Duration::from_micros(80);
    let now = Instant::now();
    if due > now + SPIN {
        thread::sleep(due - now - SPIN);
    }
    while Instant::now() < due {
        std::hint::spin_loop();
    }
}
