//! Progress on stderr: bars on a terminal (hidden with `--quiet`), and for long studies a
//! plain line in batch logs.

use std::io::IsTerminal;

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

/// A progress bar of `len` steps, or a hidden one.
pub fn bar(show: bool, len: u64, what: &str) -> ProgressBar {
    let pb = ProgressBar::new(len);
    if show && std::io::stderr().is_terminal() {
        pb.set_draw_target(ProgressDrawTarget::stderr());
        if let Ok(style) =
            ProgressStyle::with_template("{prefix:>12} [{bar:40}] {pos}/{len} {elapsed_precise}")
        {
            pb.set_style(style.progress_chars("=> "));
        }
        pb.set_prefix(what.to_owned());
    } else {
        pb.set_draw_target(ProgressDrawTarget::hidden());
    }
    pb
}

/// The progress of a long study: on a terminal a bar with units done / total, the rate and
/// the time left; otherwise (a batch job's log) the same as a plain line every
/// [`PLAIN_EVERY_S`] seconds; nothing with `show = false` (`--quiet`).
pub struct Study {
    bar: ProgressBar,
    plain: Option<Plain>,
}

/// Seconds between the plain progress lines of a batch job.
pub const PLAIN_EVERY_S: f64 = 10.0;

struct Plain {
    what: String,
    total: u64,
    done: std::sync::atomic::AtomicU64,
    start: std::time::Instant,
    last: std::sync::Mutex<f64>,
}

impl Plain {
    fn line(&self, done: u64) -> String {
        let t = self.start.elapsed().as_secs_f64();
        let rate = done as f64 / t.max(1e-9);
        let left = (self.total - done.min(self.total)) as f64 / rate.max(1e-12);
        format!(
            "{}: {done}/{} ({:.0} %), {rate:.2} units/s, {t:.1} s elapsed, {left:.0} s left",
            self.what,
            self.total,
            100.0 * done as f64 / self.total.max(1) as f64,
        )
    }
}

/// A [`Study`] progress of `len` units.
pub fn study(show: bool, len: u64, what: &str) -> Study {
    let terminal = std::io::stderr().is_terminal();
    let pb = ProgressBar::new(len);
    let mut plain = None;
    if show && terminal {
        pb.set_draw_target(ProgressDrawTarget::stderr());
        if let Ok(style) = ProgressStyle::with_template(
            "{prefix:>12} [{bar:40}] {pos}/{len} {per_sec} {elapsed_precise}, {eta} left",
        ) {
            pb.set_style(style.progress_chars("=> "));
        }
        pb.set_prefix(what.to_owned());
    } else {
        pb.set_draw_target(ProgressDrawTarget::hidden());
        if show {
            plain = Some(Plain {
                what: what.to_owned(),
                total: len,
                done: 0.into(),
                start: std::time::Instant::now(),
                last: std::sync::Mutex::new(0.0),
            });
        }
    }
    Study { bar: pb, plain }
}

impl Study {
    /// One more unit done.
    pub fn inc(&self) {
        self.bar.inc(1);
        if let Some(p) = &self.plain {
            let done = p.done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
            let t = p.start.elapsed().as_secs_f64();
            if let Ok(mut last) = p.last.try_lock() {
                if t - *last >= PLAIN_EVERY_S {
                    *last = t;
                    eprintln!("{}", p.line(done));
                }
            }
        }
    }

    /// Clears the bar; a batch job's log gets the final count.
    pub fn finish(&self) {
        self.bar.finish_and_clear();
        if let Some(p) = self.plain.as_ref().filter(|p| p.total > 0) {
            let done = p.done.load(std::sync::atomic::Ordering::Relaxed);
            eprintln!("{}", p.line(done));
        }
    }
}
