//! The progress bar with an ETA that `eval` and `sweep` print on stderr.

use std::io::IsTerminal;

/// Prints progress lines: redrawn in place on a terminal, one line each otherwise.
pub struct ProgressBar {
    tty: bool,
    quiet: bool,
}

impl ProgressBar {
    /// A bar that prints nothing when `quiet` (e.g. under `--json`).
    pub fn new(quiet: bool) -> ProgressBar {
        ProgressBar {
            tty: std::io::stderr().is_terminal(),
            quiet,
        }
    }

    /// `done` of `total` finished, `run_now` of them by this run in `elapsed_s`; `last` describes the latest.
    pub fn show(&self, done: usize, total: usize, run_now: usize, elapsed_s: f64, last: &str) {
        if self.quiet {
            return;
        }
        let eta = if run_now > 0 && done < total {
            let per = elapsed_s / run_now as f64;
            format!(", ETA {:.0} s", per * (total - done) as f64)
        } else {
            String::new()
        };
        let width = 30;
        let filled = (width * done).checked_div(total).unwrap_or(width);
        let bar = format!("{}{}", "#".repeat(filled), "-".repeat(width - filled));
        if self.tty {
            eprint!("\r\x1b[2K[{bar}] {done}/{total}{eta}{last}");
            if done == total {
                eprintln!();
            }
        } else {
            eprintln!("[{bar}] {done}/{total}{eta}{last}");
        }
    }
}
