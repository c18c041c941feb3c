//! Progress bars on stderr (indicatif): the bar of a command, its style, and the
//! [`Ticker`] that many worker threads can tick cheaply.

use std::sync::atomic::{AtomicU64, Ordering};

use indicatif::{ProgressBar, ProgressStyle};

/// A bar of `total` `unit`s, hidden when `quiet`.
pub fn progress(total: u64, quiet: bool, unit: &str) -> ProgressBar {
    if quiet {
        return ProgressBar::hidden();
    }
    let pb = ProgressBar::new(total);
    pb.set_style(style(&format!(
        "{{msg}} [{{bar:40}}] {{pos}}/{{len}} {unit} ({{elapsed}})"
    )));
    pb
}

/// The bars' look with another `template`.
pub fn style(template: &str) -> ProgressStyle {
    ProgressStyle::with_template(template)
        .expect("valid template")
        .progress_chars("=> ")
}

/// Counts events from many threads and moves a progress bar now and then: a bar update
/// takes a lock and may redraw, and one per physics command from every worker serialized
/// the workers (a vetting ran at 97 % CPU on two cores instead of 190 %).
pub struct Ticker {
    // A handle on the caller's bar (indicatif bars are shared handles).
    pb: ProgressBar,
    count: AtomicU64,
}

impl Ticker {
    pub fn new(pb: &ProgressBar) -> Self {
        Ticker {
            pb: pb.clone(),
            count: AtomicU64::new(0),
        }
    }

    pub fn reset(&self) {
        self.count.store(0, Ordering::Relaxed);
    }

    pub fn tick(&self) {
        let n = self.count.fetch_add(1, Ordering::Relaxed) + 1;
        if n % 50 == 0 {
            self.pb.set_position(n);
        }
    }
}
