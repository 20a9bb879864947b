//! The progress bar on stderr of the long commands (`sim`, `render`, `figure`, `bench`,
//! `equilibrium`): one [`indicatif`] style for all of them.
//!
//! A bar starts hidden and is drawn only once its work has lasted a second, so short runs
//! (and the tests) stay silent; with `quiet` it is never drawn. Once drawn it ticks by itself
//! (elapsed time, spinner) between updates. All methods take `&self`, so the parallel figure
//! jobs can share one bar.

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

/// How long a run lasts before its bar is drawn.
const SHOW_AFTER: Duration = Duration::from_secs(1);

/// How often a drawn bar redraws by itself.
const TICK: Duration = Duration::from_millis(250);

/// A progress bar (or, without a total, a spinner) on stderr: `LABEL [elapsed] bar
/// POS/LEN UNIT (eta) MESSAGE`.
pub struct Progress {
    bar: ProgressBar,
    started: Instant,
    quiet: bool,
    shown: AtomicBool,
}

impl Progress {
    /// A bar over `total` items of `unit` (e.g. `"steps"`, `"frames"`, `"runs"`) labelled
    /// `label`.
    pub fn bar(total: u64, unit: &str, label: &str, quiet: bool) -> Self {
        let progress = Progress::hidden(Some(total), quiet);
        progress.set_bar_style(unit, label);
        progress
    }

    /// A spinner for work of unknown length, labelled `label` (the message says how far it
    /// has got).
    pub fn spinner(label: &str, quiet: bool) -> Self {
        let progress = Progress::hidden(None, quiet);
        if let Ok(style) =
            ProgressStyle::with_template("{spinner} {prefix} [{elapsed_precise}] {msg}")
        {
            progress.bar.set_style(style);
        }
        progress.bar.set_prefix(label.to_owned());
        progress
    }

    fn hidden(total: Option<u64>, quiet: bool) -> Self {
        Progress {
            bar: ProgressBar::with_draw_target(total, ProgressDrawTarget::hidden()),
            started: Instant::now(),
            quiet,
            shown: AtomicBool::new(false),
        }
    }

    fn set_bar_style(&self, unit: &str, label: &str) {
        let template = format!(
            "{{prefix}} [{{elapsed_precise}}] {{wide_bar}} {{pos}}/{{len}} {unit} (eta {{eta}}) {{msg}}"
        );
        if let Ok(style) = ProgressStyle::with_template(&template) {
            self.bar.set_style(style);
        }
        self.bar.set_prefix(label.to_owned());
    }

    /// Starts over as a bar over `total` items of `unit` labelled `label` (e.g. `render`:
    /// the simulated steps, then the frames drawn); the elapsed time keeps running.
    pub fn restart(&self, total: u64, unit: &str, label: &str) {
        self.set_bar_style(unit, label);
        self.bar.set_length(total);
        self.bar.set_position(0);
        self.bar.set_message("");
        self.reveal();
    }

    /// Draws the bar once the run has lasted [`SHOW_AFTER`] (never with `quiet`).
    fn reveal(&self) {
        if !self.quiet
            && self.started.elapsed() >= SHOW_AFTER
            && !self.shown.swap(true, Ordering::AcqRel)
        {
            self.bar.set_draw_target(ProgressDrawTarget::stderr());
            self.bar.enable_steady_tick(TICK);
        }
    }

    /// Sets the position (items done); the length grows to it if the total was short.
    pub fn set(&self, position: u64) {
        if self.bar.length().is_some_and(|len| position > len) {
            self.bar.set_length(position);
        }
        self.bar.set_position(position);
        self.reveal();
    }

    /// One more item done.
    pub fn inc(&self) {
        self.bar.inc(1);
        if let Some(len) = self.bar.length()
            && self.bar.position() > len
        {
            self.bar.set_length(self.bar.position());
        }
        self.reveal();
    }

    /// The text after the bar (what runs now).
    pub fn message(&self, message: impl Into<String>) {
        self.bar.set_message(message.into());
        self.reveal();
    }

    /// Removes the bar from the terminal.
    pub fn finish(&self) {
        self.bar.finish_and_clear();
    }
}

impl Drop for Progress {
    fn drop(&mut self) {
        if !self.bar.is_finished() {
            self.bar.finish_and_clear();
        }
    }
}
