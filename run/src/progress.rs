//! A progress bar on the terminal while a run goes: simulated time, steps per second
//! and the real-time factor, redrawn in place at most ten times a second on stderr.
//! Silent when stderr is not a terminal (CI, pipes, files) or when asked to be quiet.

use std::io::{IsTerminal, Write};
use std::time::{Duration, Instant};

/// Time between redraws.
const REDRAW: Duration = Duration::from_millis(100);
/// Width of the bar in characters.
const BAR: usize = 30;

/// The progress of one run.
pub struct Progress {
    duration: f64,
    out: Option<Box<dyn Write + Send>>,
    began: Instant,
    last_draw: Option<Instant>,
    t: f64,
    steps: u64,
}

impl Progress {
    /// A bar for a run of `duration` simulated seconds; silent if `quiet` or if stderr
    /// is not a terminal.
    pub fn new(duration: f64, quiet: bool) -> Progress {
        let out: Option<Box<dyn Write + Send>> = (!quiet && std::io::stderr().is_terminal())
            .then(|| Box::new(std::io::stderr()) as Box<dyn Write + Send>);
        Self::to(duration, out)
    }

    fn to(duration: f64, out: Option<Box<dyn Write + Send>>) -> Progress {
        Progress {
            duration,
            out,
            began: Instant::now(),
            last_draw: None,
            t: 0.0,
            steps: 0,
        }
    }

    /// Whether anything is drawn.
    pub fn is_visible(&self) -> bool {
        self.out.is_some()
    }

    /// The run reached simulated time `t` after `steps` steps; redraws if due.
    pub fn update(&mut self, t: f64, steps: u64) {
        self.t = t;
        self.steps = steps;
        if self.out.is_none() {
            return;
        }
        let now = Instant::now();
        if self.last_draw.is_none_or(|l| now - l >= REDRAW) {
            self.last_draw = Some(now);
            self.draw(now, false);
        }
    }

    /// Draws the final state and ends the line.
    pub fn finish(&mut self) {
        if self.out.is_some() {
            self.draw(Instant::now(), true);
            self.out = None;
        }
    }

    fn draw(&mut self, now: Instant, last: bool) {
        let elapsed = (now - self.began).as_secs_f64();
        let text = line(self.t, self.duration, self.steps, elapsed);
        if let Some(out) = &mut self.out {
            // Carriage return and erase-to-end redraw the line in place; errors on a
            // terminal that went away are of no consequence to the run.
            let _ = write!(out, "\r{text}\x1b[K{}", if last { "\n" } else { "" });
            let _ = out.flush();
        }
    }
}

impl Drop for Progress {
    fn drop(&mut self) {
        self.finish();
    }
}

/// The text of the bar: `[#####·····]  t = 12.3 / 60.0 s  41% | 2345 steps/s | 23.4× real time`.
fn line(t: f64, duration: f64, steps: u64, elapsed: f64) -> String {
    let fraction = if duration > 0.0 {
        (t / duration).clamp(0.0, 1.0)
    } else {
        1.0
    };
    let filled = (fraction * BAR as f64).round() as usize;
    let bar: String = "#".repeat(filled) + &"·".repeat(BAR - filled);
    let (rate, factor) = if elapsed > 0.0 {
        (steps as f64 / elapsed, t / elapsed)
    } else {
        (0.0, 0.0)
    };
    format!(
        "[{bar}] t = {t:.1} / {duration:.1} s {:>3.0}% | {rate:.0} steps/s | {factor:.1}× real time",
        100.0 * fraction
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::{Arc, Mutex};

    #[test]
    fn line_shows_time_rate_and_real_time_factor() {
        let l = line(15.0, 60.0, 1500, 2.0);
        assert!(
            l.starts_with(&format!("[{}{}]", "#".repeat(8), "·".repeat(22))),
            "{l}"
        );
        assert!(l.contains("t = 15.0 / 60.0 s"), "{l}");
        assert!(l.contains(" 25%"), "{l}");
        assert!(l.contains("750 steps/s"), "{l}");
        assert!(l.contains("7.5× real time"), "{l}");
        assert!(line(70.0, 60.0, 1, 1.0).contains("100%"));
    }

    /// A shared buffer standing in for the terminal.
    #[derive(Clone, Default)]
    struct Screen(Arc<Mutex<Vec<u8>>>);

    impl Write for Screen {
        fn write(&mut self, b: &[u8]) -> std::io::Result<usize> {
            self.0.lock().unwrap().extend_from_slice(b);
            Ok(b.len())
        }
        fn flush(&mut self) -> std::io::Result<()> {
            Ok(())
        }
    }

    #[test]
    fn redraws_are_rate_limited_and_finish_ends_the_line() {
        let screen = Screen::default();
        let mut p = Progress::to(10.0, Some(Box::new(screen.clone())));
        for i in 0..10_000u64 {
            p.update(i as f64 * 1e-3, i);
        }
        p.finish();
        p.update(9.0, 1);
        let text = String::from_utf8(screen.0.lock().unwrap().clone()).unwrap();
        let draws = text.matches('\r').count();
        // A tight loop of 10 000 updates takes well under a second: the first draw,
        // perhaps a few timed ones, and the final one.
        assert!((2..=12).contains(&draws), "{draws} draws");
        assert!(text.ends_with("real time\x1b[K\n"), "{text:?}");
        assert!(text.contains("t = 10.0 / 10.0 s") || text.contains("t = 9.99"));
        assert!(!Progress::new(10.0, true).is_visible());
    }
}
