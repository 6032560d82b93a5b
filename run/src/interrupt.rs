//! SIGINT and SIGTERM end a run as a failure would: the loop stops at the next step, the
//! nodes are stopped, and summary.json (completed = false, with the reason) and the
//! figures are written; the process then exits 130 or 143. The handler only records the
//! signal (an atomic store is all a signal handler may safely do).

use std::sync::atomic::{AtomicI32, Ordering};

static SIGNAL: AtomicI32 = AtomicI32::new(0);

extern "C" fn record(signal: libc::c_int) {
    SIGNAL.store(signal, Ordering::SeqCst);
}

/// Catch SIGINT and SIGTERM from now on (the `coordinator` binary does, tests do not).
pub fn install() {
    let handler = record as extern "C" fn(libc::c_int) as libc::sighandler_t;
    // SAFETY: `record` is async-signal-safe (one atomic store) and lives for the program.
    unsafe {
        libc::signal(libc::SIGINT, handler);
        libc::signal(libc::SIGTERM, handler);
    }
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
