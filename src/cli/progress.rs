//! Progress of long runs on stderr, the one helper every command uses: an indicatif bar (or
//! spinner) when stderr is a terminal, else one plain line every [`PLAIN_EVERY`] with the count,
//! the rate and the time left, so a batch job's log shows that a run is alive.

use std::io::IsTerminal;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Mutex;
use std::time::{Duration, Instant};

/// How often the plain (not-a-terminal) form prints a line.
pub const PLAIN_EVERY: Duration = Duration::from_secs(10);

/// A progress display for `total` items (or an open-ended spinner).
pub struct Progress {
    what: String,
    total: Option<u64>,
    done: AtomicU64,
    bar: Option<indicatif::ProgressBar>,
    plain: Option<Mutex<Plain>>,
}

struct Plain {
    start: Instant,
    last: Instant,
    message: String,
}

impl Progress {
    /// A bar for `total` items called `what` ("designs", "trials").
    pub fn bar(total: u64, what: &str) -> Self {
        Self::new(Some(total), what, std::io::stderr().is_terminal())
    }

    /// A spinner for a run of unknown length, described by [`Progress::message`].
    pub fn spinner(what: &str) -> Self {
        Self::new(None, what, std::io::stderr().is_terminal())
    }

    fn new(total: Option<u64>, what: &str, terminal: bool) -> Self {
        let (bar, plain) = if terminal {
            let pb = match total {
                Some(n) => {
                    let pb = indicatif::ProgressBar::new(n);
                    pb.set_style(
                        indicatif::ProgressStyle::with_template(
                            "{msg} [{bar:40}] {pos}/{len} ({per_sec}, {eta} left)",
                        )
                        .expect("valid template")
                        .progress_chars("=> "),
                    );
                    pb.set_message(what.to_string());
                    pb
                }
                None => {
                    let pb = indicatif::ProgressBar::new_spinner();
                    pb.set_style(
                        indicatif::ProgressStyle::with_template("{spinner} {msg} [{elapsed}]")
                            .expect("valid template"),
                    );
                    pb
                }
            };
            (Some(pb), None)
        } else {
            let now = Instant::now();
            let plain = Plain {
                start: now,
                last: now,
                message: String::new(),
            };
            (None, Some(Mutex::new(plain)))
        };
        Self {
            what: what.to_string(),
            total,
            done: AtomicU64::new(0),
            bar,
            plain,
        }
    }

    /// `k` more items done.
    pub fn inc(&self, k: u64) {
        let done = self.done.fetch_add(k, Ordering::Relaxed) + k;
        match &self.bar {
            Some(pb) => pb.inc(k),
            None => self.maybe_print(done),
        }
    }

    /// `done` items done in all.
    pub fn set_position(&self, done: u64) {
        self.done.store(done, Ordering::Relaxed);
        match &self.bar {
            Some(pb) => pb.set_position(done),
            None => self.maybe_print(done),
        }
    }

    /// The spinner's text (the state of an open-ended run).
    pub fn message(&self, text: String) {
        match &self.bar {
            Some(pb) => {
                pb.set_message(text);
                pb.tick();
            }
            None => {
                if let Some(p) = &self.plain {
                    p.lock().expect("progress lock").message = text;
                }
                self.maybe_print(self.done.load(Ordering::Relaxed));
            }
        }
    }

    /// Remove the bar (the plain form has nothing to remove).
    pub fn finish(&self) {
        if let Some(pb) = &self.bar {
            pb.finish_and_clear();
        }
    }

    fn maybe_print(&self, done: u64) {
        let Some(plain) = &self.plain else { return };
        let Ok(mut p) = plain.try_lock() else { return };
        let now = Instant::now();
        if now.duration_since(p.last) < PLAIN_EVERY {
            return;
        }
        p.last = now;
        let elapsed = now.duration_since(p.start).as_secs_f64();
        eprintln!(
            "{}",
            plain_line(&self.what, done, self.total, elapsed, &p.message)
        );
    }
}

/// One plain progress line: `progress: designs 120000/1000000 (12.0%), 1.20e4/s, elapsed 10 s,
/// 1 min 13 s left`, or for a spinner `progress: optimise, elapsed 10 s: <message>`.
pub fn plain_line(
    what: &str,
    done: u64,
    total: Option<u64>,
    elapsed: f64,
    message: &str,
) -> String {
    match total {
        Some(total) => {
            let rate = if elapsed > 0.0 {
                done as f64 / elapsed
            } else {
                0.0
            };
            let left = if rate > 0.0 && done <= total {
                format!("{} left", duration((total - done) as f64 / rate))
            } else {
                "time left unknown".to_string()
            };
            let share = if total > 0 {
                100.0 * done as f64 / total as f64
            } else {
                100.0
            };
            format!(
                "progress: {what} {done}/{total} ({share:.1}%), {rate:.3e}/s, elapsed {}, {left}",
                duration(elapsed)
            )
        }
        None if message.is_empty() => format!("progress: {what}, elapsed {}", duration(elapsed)),
        None => format!("progress: {what}, elapsed {}: {message}", duration(elapsed)),
    }
}

/// Seconds as "42 s", "3 min 05 s" or "2 h 07 min".
fn duration(secs: f64) -> String {
    let s = secs.round().max(0.0) as u64;
    if s < 60 {
        format!("{s} s")
    } else if s < 3600 {
        format!("{} min {:02} s", s / 60, s % 60)
    } else {
        format!("{} h {:02} min", s / 3600, (s % 3600) / 60)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn plain_lines_give_count_rate_and_time_left() {
        assert_eq!(
            plain_line("designs", 250, Some(1000), 10.0, ""),
            "progress: designs 250/1000 (25.0%), 2.500e1/s, elapsed 10 s, 30 s left"
        );
        assert_eq!(
            plain_line("designs", 0, Some(1000), 10.0, ""),
            "progress: designs 0/1000 (0.0%), 0.000e0/s, elapsed 10 s, time left unknown"
        );
        assert_eq!(
            plain_line("optimise", 0, None, 125.0, "run 1 generation 3"),
            "progress: optimise, elapsed 2 min 05 s: run 1 generation 3"
        );
        assert_eq!(duration(7322.0), "2 h 02 min");
    }

    #[test]
    fn plain_form_counts_without_a_terminal() {
        let p = Progress::new(Some(10), "trials", false);
        p.inc(3);
        p.inc(4);
        assert_eq!(p.done.load(Ordering::Relaxed), 7);
        p.set_position(9);
        assert_eq!(p.done.load(Ordering::Relaxed), 9);
        assert!(p.bar.is_none());
        p.finish();
    }
}
