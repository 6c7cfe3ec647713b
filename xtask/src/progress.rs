//! Progress bars on stderr, hidden with `--quiet` or when stderr is not a terminal.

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
