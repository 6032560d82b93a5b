//! SIGINT and SIGTERM end a run as a failure would: the loop stops at the next step, the
//! nodes are stopped, and summary.json (completed = false, with the reason) and the
//! figures are written; the process then exits 130 or 143. The handler only records the
//! signal (an atomic store is all a signal handler may safely do). A run that is stuck
//! where it cannot look (inside a library call that never returns) still ends: a second
//! signal exits at once, and so does the process [`GRACE`] after the first.

use std::sync::atomic::{AtomicI32, Ordering};

static SIGNAL: AtomicI32 = AtomicI32::new(0);

/// How long after the first signal the process ends whatever it is doing.
pub const GRACE: std::time::Duration = std::time::Duration::from_secs(20);

extern "C" fn record(signal: libc::c_int) {
    if SIGNAL.swap(signal, Ordering::SeqCst) != 0 {
        // SAFETY: _exit is async-signal-safe.
        unsafe { libc::_exit(128 + signal) }
    }
}

/// Catch SIGINT and SIGTERM from now on (the `coordinator` binary does, tests do not).
pub fn install() {
    let handler = record as extern "C" fn(libc::c_int) as libc::sighandler_t;
    // SAFETY: `record` is async-signal-safe (one atomic store) and lives for the program.
    unsafe {
        libc::signal(libc::SIGINT, handler);
        libc::signal(libc::SIGTERM, handler);
    }
    std::thread::Builder::new()
        .name("interrupt-grace".into())
        .spawn(|| loop {
            std::thread::sleep(std::time::Duration::from_millis(100));
            if let Some(s) = received() {
                std::thread::sleep(GRACE);
                eprintln!(
                    "error: still running {} s after {}; exiting without finishing",
                    GRACE.as_secs(),
                    name(s)
                );
                std::process::exit(i32::from(exit_code(s)));
            }
        })
        .ok();
}

/// The signal received, if any.
pub fn received() -> Option<i32> {
    match SIGNAL.load(Ordering::SeqCst) {
        0 => None,
        s => Some(s),
    }
}

/// An error if a signal was received: the run must stop.
pub fn check() -> anyhow::Result<()> {
    match received() {
        None => Ok(()),
        Some(s) => anyhow::bail!("interrupted by {}", name(s)),
    }
}

/// The exit code for a run ended by signal `s` (128 + s: 130 for SIGINT, 143 for SIGTERM).
pub fn exit_code(s: i32) -> u8 {
    u8::try_from(128 + s).unwrap_or(1)
}

fn name(s: i32) -> &'static str {
    match s {
        libc::SIGINT => "SIGINT",
        libc::SIGTERM => "SIGTERM",
        _ => "a signal",
    }
}
