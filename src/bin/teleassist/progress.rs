//! The command line's progress bars and worker pools: one bar style for every long command
//! (what it counts, elapsed, ETA) and one way to build a rayon pool from `--threads`.

use indicatif::{ProgressBar, ProgressStyle};

use crate::CliError;

/// A bar over `len` items of `unit` (trials, runs, folds), with a message slot in front.
pub fn bar(len: u64, unit: &str) -> ProgressBar {
    let bar = ProgressBar::new(len);
    let template = format!("{{msg}} {{bar:40}} {{pos}}/{{len}} {unit}, {{elapsed}} (ETA {{eta}})");
    if let Ok(style) = ProgressStyle::with_template(&template) {
        bar.set_style(style);
    }
    bar
}

/// A spinner with `message` for work that has no count.
pub fn spinner(message: String) -> ProgressBar {
    let spinner = ProgressBar::new_spinner();
    spinner.set_message(message);
    spinner.enable_steady_tick(std::time::Duration::from_millis(200));
    spinner
}

/// A pool of `threads` workers (all cores when `None`); `--threads 0` is an error.
pub fn pool(threads: Option<usize>) -> Result<rayon::ThreadPool, CliError> {
    if threads == Some(0) {
        return Err(CliError::argument(
            "--threads",
            0,
            "expected at least 1 thread",
        ));
    }
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads.unwrap_or(0))
        .build()
        .map_err(|e| CliError::argument("--threads", threads.unwrap_or(0), e))
}
